# maps.py: a student calls the playground's own envmap functions (the lesson allows numpy and the standard library only)
"""Sub-sample grids as the lesson asks, directions from sphere_map_dir, cube_map_dir and the
paraboloid formula (continued past the rim by hand, since paraboloid_dir stops there)."""
import numpy as np

from playground import envmap


def _coords(res, samples):
    return ((np.arange(res * samples) // samples) + ((np.arange(res * samples) % samples) + 0.5)
            / samples) / res


def _mean(env, dirs, res, samples):
    rad = np.asarray(env(dirs.reshape(-1, 3)), dtype=np.float64).reshape(dirs.shape)
    return rad.reshape(res, samples, res, samples, 3).mean(axis=(1, 3))


def sphere_map(env, res, samples, eye_to_world):
    c = _coords(res, samples)
    s, t = np.meshgrid(c, 1 - c)
    x, y = 2 * s - 1, 2 * t - 1
    k = np.minimum(1.0, 1.0 / np.maximum(np.hypot(x, y), 1e-300))   # clamp onto the disk
    d = envmap.sphere_map_dir((x * k + 1) / 2, (y * k + 1) / 2)
    return _mean(env, d @ np.asarray(eye_to_world).T, res, samples)


def cube_map(env, res, samples):
    c = _coords(res, samples)
    s, t = np.meshgrid(c, c)
    return np.stack([_mean(env, envmap.cube_map_dir(f, s, t), res, samples) for f in range(6)])


def paraboloid_map(env, res, samples):
    c = _coords(res, samples)
    s, t = np.meshgrid(c, 1 - c)
    x, y = 2 * s - 1, 2 * t - 1
    out = []
    for z_sign in (1, -1):
        d = np.stack([2 * x, 2 * y, z_sign * (1 - x * x - y * y)], -1)
        out.append(_mean(env, d / np.linalg.norm(d, axis=-1, keepdims=True), res, samples))
    return np.array(out)
