# maps.py: a student clamps the paraboloid's guard band onto the rim, as for a sphere map
"""Environment maps built by filtered resampling.

Every function gets ``env``, a function of directions: ``env(dirs)`` takes an (N, 3) array of unit
directions (y up, pointing away from the surface, towards what is seen) and returns (N, 3) linear
radiance. Each texel is the mean of ``samples × samples`` sub-samples on a regular grid inside the
texel: sub-sample (a, b) of texel (row i, column j) sits at s = (j + (b + ½)/samples)/res and
(for 2D maps, top row first) t = 1 − (i + (a + ½)/samples)/res.
"""
import numpy as np


def _grid(res, samples):
    """Sub-sample coordinates of texel k along one axis, (res, samples)."""
    return (np.arange(res)[:, None] + (np.arange(samples)[None, :] + 0.5) / samples) / res


def _average(env, dirs, res, samples):
    """env at dirs (res·samples, res·samples, 3) -> (res, res, 3), the mean over each texel."""
    rad = np.asarray(env(dirs.reshape(-1, 3)), dtype=np.float64).reshape(dirs.shape)
    return rad.reshape(res, samples, res, samples, 3).mean(axis=(1, 3))


def _st(res, samples):
    c = _grid(res, samples).ravel()
    return np.meshgrid(c, c[::-1])          # s along columns, t = 1 at the top row


def sphere_map(env, res, samples, eye_to_world):
    """GL_SPHERE_MAP for one view: (res, res, 3), top row first. ``eye_to_world`` (3 × 3) takes
    eye-space directions (the camera looks down −z) to the world, where ``env`` is defined."""
    s, t = _st(res, samples)
    x, y = 2 * s - 1, 2 * t - 1
    rho = np.hypot(x, y)
    scale = np.where(rho > 1, 1 / np.maximum(rho, 1e-300), 1.0)   # past the rim: the rim (−z)
    x, y = x * scale, y * scale
    nz = np.sqrt(np.maximum(1 - x * x - y * y, 0))
    n = np.stack([x, y, nz], -1)                           # the mirror ball's normal ...
    r = 2 * nz[..., None] * n - np.array([0, 0, 1.0])      # ... reflects v = +z (eye space)
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    return _average(env, r @ np.asarray(eye_to_world, float).T, res, samples)


# faces +X, -X, +Y, -Y, +Z, -Z: direction = major axis + sc * (2s - 1) + tc * (2t - 1)
MAJOR = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
SC = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [1, 0, 0], [1, 0, 0], [-1, 0, 0]], float)
TC = np.array([[0, -1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, -1, 0], [0, -1, 0]], float)


def cube_map(env, res, samples):
    """Six faces (6, res, res, 3) in GL order, each face's row i at t = (i + ½)/res: GL takes
    the first row of a cube face as t = 0, so the rows are NOT flipped."""
    c = 2 * _grid(res, samples).ravel() - 1
    sc, tc = np.meshgrid(c, c)                             # row index runs with t
    faces = []
    for f in range(6):
        d = MAJOR[f] + sc[..., None] * SC[f] + tc[..., None] * TC[f]
        faces.append(_average(env, d / np.linalg.norm(d, axis=-1, keepdims=True), res, samples))
    return np.stack(faces)


def paraboloid_map(env, res, samples):
    """Dual paraboloid map (2, res, res, 3): half 0 looks along +z, half 1 along −z, both with
    the same (x, y) = (2s − 1, 2t − 1), top row first. The formula is continued past the rim
    (x² + y² > 1) into the other hemisphere: the guard band that bilinear filtering reads."""
    s, t = _st(res, samples)
    x, y = 2 * s - 1, 2 * t - 1
    rho2 = x * x + y * y
    k = 1 / np.sqrt(np.maximum(rho2, 1.0))                # past the rim: the rim
    x, y, rho2 = x * k, y * k, np.minimum(rho2, 1.0)
    halves = []
    for sign in (1.0, -1.0):
        d = np.stack([2 * x, 2 * y, sign * (1 - rho2)], -1) / (1 + rho2)[..., None]
        halves.append(_average(env, d, res, samples))
    return np.stack(halves)
