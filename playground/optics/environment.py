"""Environments: a procedural default defined as a function of direction, and lat-long images.

Directions follow the README's conventions (y up, pointing away from the surface, towards what is
seen); radiance is linear RGB, float64 from the functions here.

The default environment is built to make mistakes visible, not to look real: an 8 × 16 checker in
latitude × longitude, each longitude column its own hue, with thin dark grid lines every 22.5°
(latitude lines from the pole, longitude lines at ±11.25° from −z and every 22.5° on, so that none
lies on a map's seam), so that a wrong orientation, a mirrored map, distortion and seams all show,
over a sky that brightens
towards +y, a darker ground below the horizon and one small, very bright sun.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

_TOL = 1e-9            # how far outside its domain an inverse accepts (s, t) before it raises


def directions(r) -> np.ndarray:
    """``r`` as float64 unit vectors (..., 3); ValueError for a wrong shape, NaN/Inf or zero."""
    a = np.asarray(r, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != 3:
        raise ValueError(f"directions must be an array of shape (..., 3), got shape {a.shape}")
    bad = ~np.isfinite(a).all(axis=-1)
    if bad.any():
        raise ValueError(f"{int(bad.sum())} direction(s) contain NaN or Inf, the first at index "
                         f"{tuple(int(i) for i in np.argwhere(bad)[0])}; an environment map has "
                         "no texel for them. Check the normals and view vectors they came from.")
    big = np.max(np.abs(a), axis=-1, keepdims=True)   # scale first: |r| may over- or underflow
    if (big == 0).any():
        raise ValueError(f"{int((big == 0).sum())} direction(s) are the zero vector, the first at "
                         f"index {tuple(int(i) for i in np.argwhere(big[..., 0] == 0)[0])}; a zero "
                         "normal or a reflection of v = −n gives no direction to look up.")
    a = a / big
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _st(s, t, who):
    s, t = np.broadcast_arrays(np.asarray(s, dtype=np.float64), np.asarray(t, dtype=np.float64))
    if not (np.isfinite(s).all() and np.isfinite(t).all()):
        raise ValueError(f"{who}: texture coordinates contain NaN or Inf")
    return s, t


def latlong_coords(r):
    """(u, v) of an equirectangular (lat-long) map, image coordinates: u = ½ + atan2(r_x, −r_z)/(2π)
    in [0, 1), so the image centre is −z (the camera's default view), +x is to its right (u = ¾)
    and the seam u = 0 ≡ 1 is +z, behind the viewer; v = θ/π with θ the angle from +y, so v = 0 is
    the top row (+y) and v = 1 the bottom (−y). As a GL texture (top row first) t = 1 − v.
    At the poles (r_x = r_z = 0) u is undefined and returned as ½.
    """
    return _latlong_uv(directions(r))


def _latlong_uv(r):
    """:func:`latlong_coords` of unit vectors that :func:`directions` has made (the environment
    functions': validating and normalising them twice was a sixth of their time)."""
    rxz = np.hypot(r[..., 0], r[..., 2])
    u = np.where(rxz > 0, (0.5 + np.arctan2(r[..., 0], -r[..., 2]) / (2 * np.pi)) % 1.0, 0.5)
    return u, np.arctan2(rxz, r[..., 1]) / np.pi        # atan2, not acos: exact near the poles


def latlong_dir(u, v):
    """The unit direction of lat-long (u, v); u is periodic (any finite value), v in [0, 1]."""
    u, v = _st(u, v, "latlong_dir")
    if (v < -_TOL).any() or (v > 1 + _TOL).any():
        raise ValueError(f"latlong_dir: v must lie in [0, 1], got [{v.min():.6g}, {v.max():.6g}]")
    theta, phi = np.pi * np.clip(v, 0.0, 1.0), 2 * np.pi * (u - 0.5)
    return np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)

SUN_DIRECTION = np.array([np.sin(np.radians(30)) * np.cos(np.radians(35)), np.sin(np.radians(35)),
                          -np.cos(np.radians(30)) * np.cos(np.radians(35))])
"""Towards the sun: 35° above the horizon, 30° to the right (+x) of the −z view direction."""
SUN_RADIUS_DEG = 1.5          # about three times the real sun, so that small maps still resolve it
SUN_RADIANCE = np.array([500.0, 480.0, 440.0])
SKY_HORIZON = np.array([0.60, 0.70, 0.85])
SKY_ZENITH = np.array([0.90, 1.20, 2.00])
GROUND = np.array([0.30, 0.24, 0.18])
CELLS = (8, 16)               # checker cells in latitude (from +y) and longitude (from −z)
LINE_DEG = 0.4                # grid line half-width, as an angle on the sphere
NEGATIVE_FLOOR = 1e-3         # negatives this small are always compression noise, set to 0 ...
NEGATIVE_RELATIVE = 0.02      # ... and so are those within 2 % of the brightest texel around them


class EnvironmentMapError(ValueError):
    """A lat-long image that was read but cannot be used; the message names the file and the fix.
    Reading the file is :func:`playground.engine.images.load_latlong`'s part (this wing does no
    I/O), whose ImageError covers files that cannot be read at all."""


def _hues(n):
    """n distinct, moderately saturated colours around the hue circle (mean about 1)."""
    h = np.arange(n)[:, None] / n + np.array([0.0, -1 / 3, 1 / 3])
    return 0.75 + 0.25 * np.cos(2 * np.pi * h)


def default_environment(dirs) -> np.ndarray:
    """Linear radiance (..., 3) of the default environment in the directions ``dirs`` (..., 3).

    Everything is strictly positive and finite; the sun (radiance :data:`SUN_RADIANCE`, a disk of
    :data:`SUN_RADIUS_DEG` around :data:`SUN_DIRECTION`) is the only value above about 2.
    """
    d = directions(dirs)
    y = d[..., 1]
    sky = SKY_HORIZON + (SKY_ZENITH - SKY_HORIZON) * np.sqrt(np.clip(y, 0.0, 1.0))[..., None]
    ground = GROUND * (0.8 + 0.2 * np.clip(-y, 0.0, 1.0))[..., None]    # lighter towards the nadir
    base = np.where((y >= 0.0)[..., None], sky, ground)

    u, v = _latlong_uv(d)
    n_lat, n_lon = CELLS
    # longitude cells are offset by half a cell, so that no grid line lies on a map's own seam:
    # the paraboloid rim (r_z = 0 is longitude ±90°), the cube's side edges (±45°, ±135°), −z
    u = (u + 0.5 / n_lon) % 1.0
    theta, phi = np.pi * v, 2 * np.pi * u
    i_lat = np.minimum((v * n_lat).astype(int), n_lat - 1)
    i_lon = np.minimum((u * n_lon).astype(int), n_lon - 1)
    checker = np.where((i_lat + i_lon) % 2 == 0, 1.0, 0.55)[..., None] * _hues(n_lon)[i_lon]

    # angular distance to the nearest grid line: latitude lines directly, longitude lines measured
    # on the sphere (Δφ·sin θ), so the lines are equally thin everywhere
    dlat = np.abs(theta - np.round(theta / (np.pi / n_lat)) * (np.pi / n_lat))
    dlon = np.abs(phi - np.round(phi / (2 * np.pi / n_lon)) * (2 * np.pi / n_lon)) * np.sin(theta)
    line = np.minimum(dlat, dlon) < np.radians(LINE_DEG)
    radiance = base * np.where(line[..., None], 0.15, checker)

    sun = np.sum(d * SUN_DIRECTION, axis=-1) >= np.cos(np.radians(SUN_RADIUS_DEG))
    return np.where(sun[..., None], SUN_RADIANCE, radiance)


SOFT_SUN_SIGMA_DEG = 2.5


def soft_sun_environment(dirs) -> np.ndarray:
    """:func:`default_environment` with its sun spread into a Gaussian lobe of σ = 2.5° about
    :data:`SUN_DIRECTION`, of the same power (radiance 500 over the 1.5° disk): the environment
    of the lessons whose mirrors show the sun as a glint of a few pixels (fresnel, refraction),
    where half a pixel of camera shift moved the disk's glint in and out of view (energy
    tolerances up to 97 %; the lobe's are 1–4 %). Under the old disk the sky is the default's
    3.5° further towards the zenith (the nearest grid line across that way is 10° off, so that
    is the same checker cell)."""
    d = directions(dirs)
    cos = np.clip(d @ SUN_DIRECTION, -1.0, 1.0)
    axis = np.cross(SUN_DIRECTION, [0.0, 1.0, 0.0])
    axis /= np.linalg.norm(axis)
    away = d * np.cos(np.radians(3.5)) + np.cross(axis, d) * np.sin(np.radians(3.5))
    inside = cos >= np.cos(np.radians(SUN_RADIUS_DEG + 0.1))
    sky = default_environment(np.where(inside[..., None], away, d))
    sigma = np.radians(SOFT_SUN_SIGMA_DEG)
    power = SUN_RADIANCE * 2 * np.pi * (1 - np.cos(np.radians(SUN_RADIUS_DEG)))
    lobe = np.exp(-np.arccos(cos) ** 2 / (2 * sigma ** 2)) / (2 * np.pi * sigma ** 2)
    return sky + lobe[..., None] * power


def _local_max(a):
    """Maximum over each texel's 3 × 3 neighbourhood (wrapping in u, edge rows repeated)."""
    p = np.pad(np.pad(a, ((1, 1), (0, 0)), mode="edge"), ((0, 0), (1, 1)), mode="wrap")
    h, w = a.shape
    return np.max([p[i:i + h, j:j + w] for i in range(3) for j in range(3)], axis=0)


def _where(mask, limit=5):
    pos = [f"(row {r}, column {c})" for r, c in np.argwhere(mask)[:limit]]
    more = int(mask.sum()) - len(pos)
    return ", ".join(pos) + (f" and {more} more" if more > 0 else "")


def latlong_image(img, path) -> np.ndarray:
    """An image read from ``path`` (H, W, C) as a lat-long (equirectangular, 2:1) environment:
    float32 (H, W, 3) linear radiance, top row first (row 0 is +y, see
    :func:`latlong_coords`). ``path`` only names the file in messages.

    Raises :class:`EnvironmentMapError` for a wrong aspect ratio, a wrong channel count, NaN/Inf texels or
    clearly negative radiance, each with how many texels and where.

    Small negatives are set to 0: lossy EXR compression (DWAA/DWAB, B44) leaves them in real maps,
    mostly in one channel of a dark, saturated texel. "Small" is down to −1e-3, or down to 2 % of
    the brightest value in the texel's 3 × 3 neighbourhood, since a lossy codec's error grows with
    the signal around it: Blender's DWAB-compressed ``interior.exr`` has values down to −0.0033,
    at most 0.72 % of their neighbourhood peak, which a fixed −1e-3 would wrongly reject.
    """
    path = Path(path)
    img = np.asarray(img, dtype=np.float32)
    if img.ndim == 2:
        img = img[:, :, None]
    h, w, c = img.shape
    if c not in (1, 3, 4):
        raise EnvironmentMapError(
            f"{path}: an environment map needs RGB (or grey) channels, this file has {c}. Save it "
            "as an RGB EXR or HDR.")
    if w != 2 * h:
        raise EnvironmentMapError(
            f"{path}: a lat-long (equirectangular) map must be exactly twice as wide as high, this "
            f"one is {w}×{h} ({w / h:.3g}:1). A 1:1 image is probably a sphere map, a paraboloid "
            "half or a single cube face, a 4:3 or 3:4 one a cube cross; convert it to an "
            "equirectangular panorama (e.g. 2048×1024), or crop a panorama that has a border.")
    rgb = np.repeat(img, 3, axis=2) if c == 1 else img[..., :3].copy()
    bad = ~np.isfinite(rgb).all(axis=-1)
    if bad.any():
        raise EnvironmentMapError(
            f"{path}: {int(bad.sum())} texel(s) hold NaN or Inf, at {_where(bad)}; every lookup "
            "or filter that touches them spreads NaN. Repair the file, e.g. "
            "`oiiotool in.exr --fixnan box3 -o out.exr`, or re-export it from its source.")
    tol = np.maximum(NEGATIVE_FLOOR, NEGATIVE_RELATIVE * _local_max(rgb.max(axis=-1)))
    neg = (rgb < -tol[..., None]).any(axis=-1)
    if neg.any():
        raise EnvironmentMapError(
            f"{path}: {int(neg.sum())} texel(s) have clearly negative radiance (lowest "
            f"{float(rgb[neg].min()):.6g}), at {_where(neg)}. Radiance cannot be negative; the "
            f"small negatives lossy EXR compression leaves (down to −{NEGATIVE_FLOOR:g}, or "
            f"{NEGATIVE_RELATIVE:.0%} of the brightest neighbouring texel) are set to 0, these are "
            "more. Clamp the file (`oiiotool in.exr --clamp:min=0 -o out.exr`) or re-export it "
            "without the filter or colour conversion that made them.")
    return np.maximum(rgb, 0.0)


def sample_latlong(image, dirs) -> np.ndarray:
    """Bilinear lookup of a lat-long image (H, W[, C]), top row first, in the directions ``dirs``
    (..., 3) -> (..., C) float64. Wraps around in u (the seam at +z is seamless), clamps in v
    (rows beyond the first and last texel centre repeat the edge row, as GL_CLAMP_TO_EDGE)."""
    img = np.asarray(image, dtype=np.float64)
    if img.ndim == 2:
        img = img[:, :, None]
    if img.ndim != 3:
        raise ValueError(f"a lat-long image must be (H, W[, C]), got shape {np.shape(image)}")
    h, w = img.shape[:2]
    u, v = latlong_coords(dirs)
    x = u * w - 0.5                              # texel centres at (j + ½)/W
    y = np.clip(v * h - 0.5, 0.0, h - 1.0)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0 = x0.astype(np.int64) % w
    x1 = (x0 + 1) % w
    y0 = y0.astype(np.int64)
    y1 = np.minimum(y0 + 1, h - 1)
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bottom = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return top * (1 - fy) + bottom * fy


def latlong_env(image):
    """An environment function that looks a lat-long image up bilinearly (see
    :func:`sample_latlong`)."""
    img = np.asarray(image, dtype=np.float64)

    def latlong(dirs):
        return sample_latlong(img, dirs)[..., :3]
    return latlong


# Lat-long images made for other renderers put other directions at the image centre and other
# rows at the poles. Each convention here is taken from that renderer's own code, and converts
# to this project's (−z at the centre, +x to its right, rows at θ = π (j + ½)/H from +y):
#   mitsuba  Mitsuba 3, src/emitters/envmap.cpp: direction_to_uv(d) = (atan2(d.x, −d.z)/2π,
#            acos(d.y)/π); columns at (j + ½)/W, rows from pole to pole at v = j/(H − 1):
#            +z at the centre.
#   threejs  three.js, equirectUv(dir) = (atan(dir.z, dir.x)/2π + ½, asin(dir.y)/π + ½) on a
#            flipY texture: columns and rows at (j + ½)/W, (j + ½)/H; +x at the centre.
LATLONG_CONVENTIONS = ("playground", "mitsuba", "threejs")


def to_playground(image, convention: str) -> np.ndarray:
    """A lat-long image (H, W, C) in ``convention`` (see LATLONG_CONVENTIONS) resampled into
    this project's: a whole-column turn (exact when W is a multiple of 4), and for Mitsuba its
    pole-to-pole rows interpolated onto row centres."""
    img = np.asarray(image)
    if convention == "playground":
        return img
    if convention not in LATLONG_CONVENTIONS:
        raise ValueError(f"unknown lat-long convention {convention!r}; known: "
                         f"{', '.join(LATLONG_CONVENTIONS)}")
    h, w = img.shape[:2]
    # u here = u there + ½ (Mitsuba) or + ¼ (three.js): column j here is j − shift there
    shift = w / 2 if convention == "mitsuba" else w / 4
    x = (np.arange(w) - shift) % w
    x0 = np.floor(x).astype(np.int64)
    fx = (x - x0)[None, :, None] if img.ndim == 3 else (x - x0)[None, :]
    cols = img[:, x0] * (1 - fx) + img[:, (x0 + 1) % w] * fx
    if convention != "mitsuba":
        return cols.astype(img.dtype)
    y = (np.arange(h) + 0.5) / h * (h - 1)          # this row's θ on Mitsuba's row grid
    y0 = np.minimum(np.floor(y).astype(np.int64), h - 2)
    fy = (y - y0)[:, None, None] if img.ndim == 3 else (y - y0)[:, None]
    return (cols[y0] * (1 - fy) + cols[y0 + 1] * fy).astype(img.dtype)
