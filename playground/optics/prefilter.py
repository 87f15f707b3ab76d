"""Prefiltered environment maps in float64: the normalised Phong lobe, the brute-force filter
(the truth every fast method is measured against) and Ramamoorthi–Hanrahan's nine spherical
harmonics for the diffuse lobe. No GL.

A prefiltered map holds, for every direction ``r`` it is looked up with,

    P_n(r) = ∫ L(ω) · (n + 1)/(2π) · max(ω·r, 0)^n dω,

the radiance a glossy lobe of exponent ``n`` about ``r`` gathers (the lobe integrates to 1 over
the sphere). n = 1 is the cosine lobe, P_1(n) = E(n)/π: the radiance of a white Lambertian
surface; n → ∞ approaches the mirror map; n = 0 is the mean over the hemisphere about r.

Maps are those of :mod:`.envmap` (layouts, texel order) and filtering happens on the sphere of
directions: a source texel counts with its exact solid angle wherever it lies, so neither the
paraboloid's seam nor a cube's edges exist for the filter. Outputs are laid out like
:func:`.mapbuild.build`'s: a paraboloid output holds the guard band past its rim.
"""
from __future__ import annotations

import numpy as np

from . import envmap, mapbuild

KINDS = ("paraboloid", "cube")
NEGLIGIBLE = 1e-18            # lobe weights below this fraction of the peak are below float64's
CHUNK = 1 << 22               # weights per block (memory bound for any resolution)


def phong_lobe(c, n) -> np.ndarray:
    """(n + 1)/(2π) · max(c, 0)^n: the normalised Phong lobe at the cosine ``c`` to its axis."""
    c = np.maximum(np.asarray(c, dtype=np.float64), 0.0)
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(c > 0, c ** n, 0.0)
    return (n + 1) / (2 * np.pi) * w


def _kind(radiance, who):
    a = np.asarray(radiance, dtype=np.float64)
    if a.ndim != 4 or a.shape[0] not in (2, 6) or a.shape[1] != a.shape[2]:
        raise ValueError(f"{who}: the source must be a paraboloid (2, res, res, C) or a cube "
                         f"(6, res, res, C) map, got shape {a.shape}")
    if not np.isfinite(a).all() or (a < 0).any():
        raise ValueError(f"{who}: the source map holds NaN, Inf or negative radiance")
    return ("paraboloid" if a.shape[0] == 2 else "cube"), a


def source_texels(radiance):
    """(dirs (M, 3), solid angles (M,), radiance (M, C)) of a map's texels that see the sphere:
    every cube texel; the paraboloid texels inside the rim (partial ones with the part inside),
    not the guard band, which repeats the other half."""
    kind, a = _kind(radiance, "source_texels")
    res = a.shape[1]
    omega = envmap.texel_solid_angles(kind, res)
    dirs, _ = envmap.texel_dirs(kind, res)
    keep = omega > 0
    return dirs[keep], omega[keep], a[keep]


def output_dirs(kind, res) -> np.ndarray:
    """The direction of every output texel centre, shaped like the map + (3,); a paraboloid's
    guard band continues its formula past the rim (so a bilinear lookup there is seamless)."""
    if kind not in KINDS:
        raise ValueError(f"output kind must be one of {KINDS}, got {kind!r}")
    d, _ = mapbuild.sample_dirs(kind, int(res), samples=1, guard=True)
    return d[..., 0, :]


def _power(c, n):
    """c ** n for c in (0, 1]: repeated squaring for integer n (exact, fast), else exp·log."""
    if float(n).is_integer() and 0 <= n <= 1 << 20:
        k, out, base = int(n), np.ones_like(c), c.copy()
        while k:
            if k & 1:
                out *= base
            k >>= 1
            if k:
                base *= base
        return out
    return np.exp(n * np.log(c))


def brute_force(radiance, exponent, out_kind="paraboloid", out_res=None, axis_dirs=None,
                lobe=None, solid_angle=True) -> np.ndarray:
    """The prefiltered map P_n of a source map, every output texel the sum over **all** source
    texels of L_t · lobe(ω_t·r) · Ω_t (exact solid angles), divided by Σ lobe · Ω_t: the
    discrete lobe integrates to exactly 1, so a constant environment stays exactly constant.

    ``lobe(c)`` replaces the Phong lobe, ``solid_angle=False`` counts every texel alike (modelled
    mistakes). Weights below
    :data:`NEGLIGIBLE` of the lobe's peak are skipped: they change no float64 digit. With
    ``axis_dirs`` (..., 3) the result is at those directions instead of a map's texels.
    Returns float64, shaped like the output map (or ``axis_dirs``) + (C,).
    """
    dirs, omega, L = source_texels(radiance)
    omega = omega if solid_angle else np.ones_like(omega)
    if not np.isfinite(float(exponent)) or float(exponent) < 0:
        raise ValueError(f"brute_force: the exponent must be finite and >= 0, got {exponent!r}")
    if axis_dirs is None:
        axis_dirs = output_dirs(out_kind, out_res or np.shape(radiance)[1])
    return _sum_over((dirs, omega, L), exponent, axis_dirs, lobe)


# ---- spherical harmonics (Ramamoorthi & Hanrahan 2001) ------------------------------------------
def sh9_basis(d) -> np.ndarray:
    """The nine real spherical harmonics up to l = 2 at unit directions (..., 3) -> (..., 9)."""
    d = envmap.directions(d)
    x, y, z = np.moveaxis(d, -1, 0)
    k0, k1 = 0.5 / np.sqrt(np.pi), np.sqrt(3 / (4 * np.pi))
    k2, k20, k22 = 0.5 * np.sqrt(15 / np.pi), 0.25 * np.sqrt(5 / np.pi), 0.25 * np.sqrt(15 / np.pi)
    return np.stack([k0 * np.ones_like(x), k1 * y, k1 * z, k1 * x, k2 * x * y, k2 * y * z,
                     k20 * (3 * z * z - 1), k2 * x * z, k22 * (x * x - y * y)], -1)


SH9_BAND = np.array([np.pi] + [2 * np.pi / 3] * 3 + [np.pi / 4] * 5)   # Â_l of the cosine lobe


def sh9_coefficients(radiance) -> np.ndarray:
    """The nine coefficients L_lm of a map (9, C): the projection Σ L_t Y_lm(ω_t) Ω_t over its
    texels (exact solid angles), taken as the weighted least-squares fit (BᵀΩB)⁻¹ BᵀΩ L so that
    whatever lies in the nine functions' span — a constant, a linear gradient — is reproduced
    exactly, not up to the texel grid's quadrature error (2e-3 of Y_20 for a 32² paraboloid)."""
    dirs, omega, L = source_texels(radiance)
    b = sh9_basis(dirs)
    return np.linalg.solve(b.T @ (b * omega[:, None]), b.T @ (L * omega[:, None]))


def sh9_diffuse(coefficients, normals) -> np.ndarray:
    """E(n)/π from nine coefficients (the prefiltered map of n = 1): Σ Â_l L_lm Y_lm(n) / π.
    Ramamoorthi and Hanrahan bound the error of dropping l > 2 at 9 % and state an average
    under 3 % for typical lighting; the lesson's bench measures it."""
    return sh9_basis(normals) @ (SH9_BAND[:, None] * np.asarray(coefficients)) / np.pi


# ---- the hierarchical (pyramid) method ----------------------------------------------------------
def lobe_width(exponent) -> float:
    """The lobe's rms angle (radians) about its axis, √(2/(n + 2)) (small-angle, exact enough
    to choose a level by); the cosine lobe's is taken as 1."""
    return min(1.0, float(np.sqrt(2.0 / (float(exponent) + 2.0))))


def pyramid_level(exponent, res, texels_per_width=3.0) -> int:
    """The coarsest source level whose texels (4·2^L/res radians at a paraboloid's centre) are
    at most 1/``texels_per_width`` of the lobe's rms angle."""
    level = int(np.floor(np.log2(lobe_width(exponent) * res / (4.0 * texels_per_width))))
    return int(np.clip(level, 0, int(np.log2(res)) - 1))


def pyramid(radiance, exponent, out_kind="paraboloid", out_res=None, level=None,
            texels_per_width=3.0, axis_dirs=None) -> np.ndarray:
    """P_n as :func:`brute_force`, summed over 2^L × 2^L blocks of source texels instead of the
    texels: each block its solid-angle weighted mean radiance at its solid-angle weighted mean
    direction, with the block's solid angle. The level comes from the lobe's width
    (:func:`pyramid_level`): a wide lobe sums 4^L times fewer terms; a narrow one needs level 0,
    where this is the brute force (the benchmark measures where it pays). A constant map stays
    constant (the weights are normalised the same way). ``axis_dirs`` as for
    :func:`brute_force`."""
    kind, a = _kind(radiance, "pyramid")
    res = a.shape[1]
    level = pyramid_level(exponent, res, texels_per_width) if level is None else int(level)
    g = 1 << level
    omega = envmap.texel_solid_angles(kind, res)[..., None]
    dirs, _ = envmap.texel_dirs(kind, res)
    k = res // g

    def blocks(x):
        return x.reshape(a.shape[0], k, g, k, g, x.shape[-1]).sum(axis=(2, 4)).reshape(-1, x.shape[-1])
    w = blocks(omega)[:, 0]
    keep = w > 0
    lw, d = blocks(a * omega)[keep], blocks(dirs * omega)[keep]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    coarse = (d, w[keep], lw / w[keep, None])
    if axis_dirs is None:
        axis_dirs = output_dirs(out_kind, out_res or res)
    return _sum_over(coarse, exponent, axis_dirs)


# ---- a wide lobe at few texels ------------------------------------------------------------------
def output_res(exponent, res, texels_per_width=2.25, step=8) -> int:
    """The smallest side, a multiple of ``step`` (at least 16, at most ``res``), whose texels
    (4/side radians at a paraboloid's centre) are at most 1/``texels_per_width`` of the lobe's
    rms angle: the map of a wide lobe varies slowly enough to be filtered at a few texels and
    resampled (:func:`resample`), whose error falls as the fourth power of the texel; at 2.25
    texels a width it stays well under the 1 % of the lesson's target (``playground bench
    glossy``'s sized rows measure the whole method)."""
    side = int(np.ceil(4.0 * texels_per_width / lobe_width(exponent) / step)) * step
    return int(min(res, max(16, side)))


def sized(exponent, res, samples=256, most=1024) -> tuple[int, int]:
    """(output side, sample count) of filtered importance sampling at the lobe's size: the side
    :func:`output_res`, and ``samples`` (what a full-size map takes) times the side's reduction,
    rounded down to a power of two (the Hammersley set is then a (0, m, 2)-net), at most
    ``most``: a coarser texel spends part of what it saves on a less noisy estimate."""
    side = output_res(exponent, res)
    k = samples * res / side
    return side, int(min(most, 1 << int(np.floor(np.log2(k)))))


def _cubic_weights(src, dst) -> np.ndarray:
    """(dst, src) Catmull–Rom weights from a grid of ``src`` texel centres to one of ``dst`` on
    the same interval, the edge texels repeated past the edge."""
    x = (np.arange(dst) + 0.5) * src / dst - 0.5
    i = np.floor(x).astype(int)
    f = (x - i)[:, None]
    w = np.hstack([((-0.5 * f + 1) * f - 0.5) * f, (1.5 * f - 2.5) * f * f + 1,
                   ((-1.5 * f + 2) * f + 0.5) * f, (0.5 * f - 0.5) * f * f])
    m = np.zeros((dst, src))
    cols = np.clip(i[:, None] + np.arange(-1, 3), 0, src - 1)
    np.add.at(m, (np.repeat(np.arange(dst), 4), cols.ravel()), w.ravel())
    return m


def resample(halves, res) -> np.ndarray:
    """A paraboloid map (2, r, r, C), guard band included, at another side ``res``: each half
    interpolated on its texel grid by Catmull–Rom cubics (separable; exact for a constant and,
    away from the edges, for quadratics of the texel coordinates), negatives from the
    cubics' overshoot clipped to 0. The guard band makes each half's grid continuous across its
    rim. For a prefiltered map, smooth on the scale of its lobe: the error falls as the fourth
    power of the texel over the lobe's width (``playground bench glossy`` measures it)."""
    a = np.asarray(halves, dtype=np.float64)
    if a.ndim != 4 or a.shape[0] != 2 or a.shape[1] != a.shape[2]:
        raise ValueError(f"resample: a paraboloid map is (2, res, res, C), got shape {a.shape}")
    m = _cubic_weights(a.shape[1], int(res))
    rows_cols = m @ np.moveaxis(a, -1, 1) @ m.T          # (2, C, res, res): rows, then columns
    return np.maximum(np.moveaxis(rows_cols, 1, -1), 0.0)


def _sum_over(texels, exponent, axis_dirs, lobe=None) -> np.ndarray:
    """Σ L_t lobe(ω_t·r) Ω_t / Σ lobe Ω_t over ``texels`` = (dirs, solid angles, radiance)."""
    dirs, omega, L = texels
    n = float(exponent)
    r = envmap.directions(axis_dirs)
    shape, r = r.shape[:-1], r.reshape(-1, 3)
    cmin = NEGLIGIBLE ** (1.0 / n) if n > 0 and lobe is None else 0.0
    out = np.empty((len(r), L.shape[-1]))
    rows = max(1, CHUNK // len(dirs))
    lw = L * omega[:, None]
    for a in range(0, len(r), rows):
        c = r[a:a + rows] @ dirs.T
        if lobe is not None:
            w = np.asarray(lobe(c), dtype=np.float64)
        else:
            w = np.zeros_like(c)
            m = c > cmin
            w[m] = _power(c[m], n)
        out[a:a + rows] = (w @ lw) / (w @ omega)[:, None]
    return out.reshape(shape + (L.shape[-1],))
