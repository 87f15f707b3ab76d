"""Building environment maps from an environment by filtered resampling (float64 numpy).

``env`` is any function of directions, ``env(dirs (N, 3)) -> radiance (N, 3)``: the procedural
:func:`playground.optics.environment.default_environment`, or a lat-long image through
:func:`playground.optics.environment.latlong_env`. Each texel is the **box filter** of ``env`` over the texel's square in (s, t):
the mean of ``samples × samples`` sub-samples at ((i + (a + ½)/samples)/res). That is the filter a
texture lookup assumes (a texel stands for its footprint, not for its centre), and it cannot ring:
its weights are positive, so a texel lies between the smallest and the largest radiance it covers,
and a bright sun stays a bright, non-negative blob. ``samples = 1`` is point sampling — the
nearest-neighbour resampling whose aliasing the lessons show.

Layouts and conventions are those of :mod:`playground.optics.envmap`; past the rim of a disk map:

* paraboloid: a **guard band**. The paraboloid formula r = (2x, 2y, ±(1 − ρ²))/(1 + ρ²) goes on
  past the rim ρ = 1 into the other hemisphere, so every texel of the square holds the direction it
  would have if the mirror went on. Bilinear taps outside the disk then read what lies just behind
  the rim, and the seam between the halves disappears. ``guard=False`` leaves black there, the way
  a map without one is stored;
* sphere: the whole rim is the one direction −z (eye space), which texels past it repeat.
"""
from __future__ import annotations

import numpy as np

from . import envmap

CHUNK = 1 << 18              # sub-samples per call of env: bounded memory for any resolution


def _sub(res, samples):
    """Sub-sample coordinates along one axis, (res, samples): texel i, sub-sample a."""
    return (np.arange(res)[:, None] + (np.arange(samples)[None, :] + 0.5) / samples) / res


def sample_dirs(kind, res, samples=3, guard=True):
    """(dirs, valid): the sub-sample directions, shaped like the map + (samples², 3), and which of
    them see the environment (False: past the rim of a paraboloid map without guard band)."""
    res, samples = envmap._res(kind, res), int(samples)
    if samples < 1:
        raise ValueError(f"samples must be a positive integer, got {samples!r}")
    c = _sub(res, samples).ravel()                                 # (res·samples,)
    k = samples
    if kind == "cube":                          # row i: t = (i + ½)/res (GL's first row is t = 0)
        s, t = c[None, None, :], c[None, :, None]
        d = envmap.cube_map_dir(np.arange(6)[:, None, None], s, t)            # (6, R, R, 3)
        d = d.reshape(6, res, k, res, k, 3).transpose(0, 1, 3, 2, 4, 5)
        return d.reshape(6, res, res, k * k, 3), np.ones((6, res, res, k * k), bool)
    if kind == "latlong":
        u = _sub(2 * res, samples).ravel()
        d = envmap.latlong_dir(u[None, :], c[:, None])
        d = d.reshape(res, k, 2 * res, k, 3).transpose(0, 2, 1, 3, 4)
        return d.reshape(res, 2 * res, k * k, 3), np.ones((res, 2 * res, k * k), bool)
    s, t = np.broadcast_arrays(c[None, :], c[::-1, None])          # top row first: t = 1 at row 0
    x, y = 2 * s - 1, 2 * t - 1
    rho2 = x * x + y * y
    if kind == "sphere":
        x, y = envmap._disk(s, t, "sample_dirs", clamp=True)
        d = envmap._sphere_dir(x, y)[None]
        valid = np.ones(rho2.shape, bool)[None]
    else:
        z = 1.0 - rho2                                             # not clamped: the guard band
        d = np.stack([np.stack([2 * x, 2 * y, h * z], -1) for h in (1.0, -1.0)])
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        valid = np.broadcast_to(rho2 <= 1.0 if not guard else np.ones(rho2.shape, bool), d.shape[:-1])
    n = d.shape[0]
    d = d.reshape(n, res, k, res, k, 3).transpose(0, 1, 3, 2, 4, 5).reshape(n, res, res, k * k, 3)
    valid = np.ascontiguousarray(valid).reshape(n, res, k, res, k).transpose(0, 1, 3, 2, 4)
    valid = valid.reshape(n, res, res, k * k)
    return (d[0], valid[0]) if kind == "sphere" else (d, valid)


def evaluate(env, dirs) -> np.ndarray:
    """``env`` at directions (..., 3) in chunks -> float64 (..., 3); ValueError when env returns
    the wrong shape, NaN/Inf or negative radiance."""
    flat = dirs.reshape(-1, 3)
    out = np.empty((len(flat), 3))
    name = getattr(env, "__name__", "env")
    for a in range(0, len(flat), CHUNK):
        v = np.asarray(env(flat[a:a + CHUNK]), dtype=np.float64)
        if v.shape != (min(CHUNK, len(flat) - a), 3):
            raise ValueError(f"{name}(dirs) must return radiance of shape (N, 3) for N directions; "
                             f"got {v.shape} for N = {min(CHUNK, len(flat) - a)}")
        if not np.isfinite(v).all() or (v < 0).any():
            raise ValueError(f"{name}(dirs) returned NaN, Inf or negative radiance; an environment "
                             "must be finite and non-negative")
        out[a:a + CHUNK] = v
    return out.reshape(dirs.shape)


def build(kind, env, res, samples=3, guard=True, eye_to_world=None) -> np.ndarray:
    """The map of ``kind`` ("sphere", "cube", "paraboloid", "latlong") at ``res``, float32, shaped
    (res, res, 3), (6, res, res, 3), (2, res, res, 3) or (res, 2·res, 3).

    ``eye_to_world`` (3 × 3) rotates the map's own frame into the world: a sphere map is made for
    the eye space of one view (its columns are the camera's right, up and backward vectors); a cube
    or paraboloid map may be rotated too. None: the world frame.
    """
    d, valid = sample_dirs(kind, res, samples, guard)
    if eye_to_world is not None:
        m = np.asarray(eye_to_world, dtype=np.float64)
        if m.shape != (3, 3) or not np.isfinite(m).all():
            raise ValueError(f"eye_to_world must be a finite 3 × 3 matrix, got shape {m.shape}")
        d = d @ m.T
    value = np.zeros(d.shape)
    value[valid] = evaluate(env, d[valid])
    return value.mean(axis=-2).astype(np.float32)


def irradiance_at(radiance, normals, group: int = 2) -> np.ndarray:
    """E(n)/π of a cube map at unit ``normals`` (K, 3), float64 (K, C): Σ L_t max(n·ω_t, 0) Ω_t / π
    over the map's own texels (exact solid angles), summed in ``group`` × ``group`` blocks, each
    at its solid-angle weighted mean direction (see :func:`irradiance` for the error of that)."""
    radiance = np.asarray(radiance, dtype=np.float64)
    n = radiance.shape[1]
    if radiance.shape[0] != 6 or radiance.shape[2] != n or n % group:
        raise ValueError(f"irradiance needs a cube map (6, res, res, C) with res divisible by "
                         f"{group}, got shape {radiance.shape}")
    dirs, _ = envmap.texel_dirs("cube", n)
    w = envmap.texel_solid_angles("cube", n)[..., None]
    k = n // group

    def grouped(a):
        c = a.shape[-1]
        return a.reshape(6, k, group, k, group, c).sum(axis=(2, 4)).reshape(-1, c)
    lw, d = grouped(radiance * w), grouped(dirs * w)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    return np.concatenate([np.maximum(nrm[i:i + 512] @ d.T, 0.0) @ lw
                           for i in range(0, len(nrm), 512)]) / np.pi


def irradiance(radiance, res: int, group: int = 2) -> np.ndarray:
    """A cube map's irradiance over π at the texel centres of a res² cube, (6, res, res, 3)
    float32: E(n)/π = Σ L_t max(n·ω_t, 0) Ω_t / π over the map's own texels (exact solid angles,
    float64), so a white Lambertian surface under the map has radiance E/π, lit by the very
    light the map reflects. The texels are summed in ``group`` × ``group`` blocks, each at its
    solid-angle weighted mean direction: for group 2, 12× faster than texel by texel and within
    0.2 % of it on the lessons' environment; a constant map stays constant within 0.05 %."""
    normals, _ = envmap.texel_dirs("cube", int(res))
    out = irradiance_at(radiance, normals, group)
    return out.reshape(normals.shape[:-1] + (np.shape(radiance)[-1],)).astype(np.float32)
