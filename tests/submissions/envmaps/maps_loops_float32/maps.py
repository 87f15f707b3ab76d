# maps.py: a correct variant: loops over the sub-sample offsets, float32 throughout
"""One sub-sample offset at a time, accumulated in float32."""
import numpy as np


def _accumulate(env, res, samples, dirs_of):
    acc = None
    for a in range(samples):
        for b in range(samples):
            j = (np.arange(res, dtype=np.float32) + (b + 0.5) / samples) / res   # s of column j
            i = (np.arange(res, dtype=np.float32) + (a + 0.5) / samples) / res   # offset of row i
            d = dirs_of(*np.meshgrid(j, i)).astype(np.float32)
            rad = np.asarray(env(d.reshape(-1, 3)), dtype=np.float32).reshape(d.shape)
            acc = rad if acc is None else acc + rad
    return acc / np.float32(samples * samples)


def _unit(d):
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sphere_map(env, res, samples, eye_to_world):
    m = np.asarray(eye_to_world, dtype=np.float32)

    def dirs(s, i):
        x, y = 2 * s - 1, 1 - 2 * i                     # row offset i: t = 1 - i
        rho = np.maximum(np.hypot(x, y), 1.0)
        x, y = x / rho, y / rho
        nz = np.sqrt(np.maximum(0, 1 - x * x - y * y))
        r = np.stack([2 * nz * x, 2 * nz * y, 2 * nz * nz - 1], -1)
        return _unit(r) @ m.T
    return _accumulate(env, res, samples, dirs)


FACES = [((1, 0, 0), (0, 0, -1), (0, -1, 0)), ((-1, 0, 0), (0, 0, 1), (0, -1, 0)),
         ((0, 1, 0), (1, 0, 0), (0, 0, 1)), ((0, -1, 0), (1, 0, 0), (0, 0, -1)),
         ((0, 0, 1), (1, 0, 0), (0, -1, 0)), ((0, 0, -1), (-1, 0, 0), (0, -1, 0))]


def cube_map(env, res, samples):
    out = []
    for ma, sc, tc in FACES:
        ma, sc, tc = (np.array(v, np.float32) for v in (ma, sc, tc))
        out.append(_accumulate(env, res, samples, lambda s, t: _unit(
            ma + (2 * s - 1)[..., None] * sc + (2 * t - 1)[..., None] * tc)))
    return np.stack(out)


def paraboloid_map(env, res, samples):
    halves = []
    for sign in (1, -1):
        def dirs(s, i):
            x, y = 2 * s - 1, 1 - 2 * i
            rho2 = x * x + y * y
            return _unit(np.stack([2 * x, 2 * y, sign * (1 - rho2)], -1))
        halves.append(_accumulate(env, res, samples, dirs))
    return np.stack(halves)
