"""Environment-map parametrisations in float64 numpy: the truth a future environment-map lesson
(Heidrich & Seidel 1999, after their 1998 paraboloid maps) is checked against.

Conventions (those of the README, plus what each map needs):

* Right-handed, **y up**; the camera looks down **−z**. A direction ``r`` (..., 3) is the direction
  in which the environment is seen, pointing *away* from the surface (e.g. the reflection vector
  :func:`reflect` returns). It need not be unit length: every ``*_coords`` normalises it first.
  A zero or non-finite direction raises ``ValueError`` (there is no sensible texel for it).
* ``(s, t)`` are GL texture coordinates in [0, 1]; an inverse ``*_dir`` accepts values up to 1e-9
  outside its domain (rounding) and clamps them back, anything further raises ``ValueError``.
* Texel layout of the arrays :func:`texel_solid_angles`, :func:`texel_anisotropy` and
  :func:`texel_dirs` return (texel centres at (k + ½)/n):

  - ``"sphere"`` (res, res) and ``"paraboloid"`` (2, res, res): images top row first, as every 2D
    texture of the project, so row i has t = 1 − (i + ½)/res, column j has s = (j + ½)/res;
  - ``"cube"`` (6, res, res), faces +X, −X, +Y, −Y, +Z, −Z: row i has **t = (i + ½)/res**, because
    GL's cube-face images have t = 0 at the first row uploaded (see :func:`cube_faces_to_gl`).
    A face shown top row first is then the face seen from outside the cube, upright for the side
    faces;
  - ``"latlong"`` (res, 2·res): u = (j + ½)/(2·res) left to right, v = (i + ½)/res top to bottom.

Maps (each function's docstring has the details):

* **sphere map** — OpenGL's GL_SPHERE_MAP in eye space; valid only for the view it was made for.
  It is the Lambert azimuthal *equal-area* projection about +z: disk radius = sin(θ/2).
* **cube map** — the OpenGL spec's face table; the gnomonic projection onto six faces.
* **dual paraboloid** — Heidrich & Seidel's view-independent map; the stereographic projection
  (conformal): x = r_x / (1 + |r_z|).
* **lat-long** (equirectangular) — u = ½ + atan2(r_x, −r_z)/(2π), v = θ/π with θ the angle from +y.
"""
from __future__ import annotations

import numpy as np

# directions, lat-long coordinates and the inverses' tolerance live with the environments (the
# student pack holds those, but no map truth)
from .environment import _TOL, _st, directions, latlong_coords, latlong_dir  # noqa: F401

KINDS = ("sphere", "cube", "paraboloid", "latlong")

# Cube faces +X, −X, +Y, −Y, +Z, −Z (the OpenGL spec's table): r = ma·_MA + sc·_SC + tc·_TC for a
# point on the unit cube, and sc = r·_SC, tc = r·_TC, since the three rows are orthonormal.
_MA = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
_SC = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [1, 0, 0], [1, 0, 0], [-1, 0, 0]], float)
_TC = np.array([[0, -1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, -1, 0], [0, -1, 0]], float)


# --- inputs ------------------------------------------------------------------------------------

def _unit_square(s, t, who):
    s, t = _st(s, t, who)
    if (np.minimum(s, t) < -_TOL).any() or (np.maximum(s, t) > 1 + _TOL).any():
        raise ValueError(f"{who}: (s, t) must lie in [0, 1]; got values in "
                         f"[{min(s.min(), t.min()):.6g}, {max(s.max(), t.max()):.6g}]")
    return np.clip(s, 0.0, 1.0), np.clip(t, 0.0, 1.0)


def _disk(s, t, who, clamp=False):
    """(s, t) in the disk of centre (½, ½) and radius ½ -> (x, y) = (2s − 1, 2t − 1) in the unit
    disk. Points outside raise, or with ``clamp`` move radially onto the rim (used to pad texels
    whose centre lies outside, so that filtering near the rim sees rim values, not black)."""
    s, t = _st(s, t, who)
    x, y = 2.0 * s - 1.0, 2.0 * t - 1.0
    rho = np.hypot(x, y)
    if not clamp and (rho > 1.0 + _TOL).any():
        raise ValueError(f"{who}: (s, t) must lie in the map's disk (centre (0.5, 0.5), radius "
                         f"0.5); the farthest point given is {rho.max() / 2:.6g} from the centre")
    k = np.where(rho > 1.0, 1.0 / np.where(rho > 1.0, rho, 1.0), 1.0)
    return x * k, y * k


def _index(i, n, who):
    i = np.asarray(i)
    if not np.all(np.isfinite(i)) or np.any(i != np.round(i)) or np.any((i < 0) | (i >= n)):
        raise ValueError(f"{who}: index must be an integer in 0..{n - 1}, got {np.unique(i)[:6]}")
    return i.astype(np.int64)


# --- reflection ----------------------------------------------------------------------------------

def reflect(v, n) -> np.ndarray:
    """The mirror direction r = 2(n·v)n − v, for v pointing *towards the viewer* and n outwards
    (all vectors away from the surface); unit v and n give a unit r.

    GLSL's ``reflect(I, N)`` = I − 2(N·I)N takes the *incident* vector I = −v, pointing towards the
    surface: reflect(−v, n) in GLSL is this function's reflect(v, n). Passing v to GLSL's reflect
    gives −r, the direction behind the surface, a classic sign error.
    """
    v, n = np.asarray(v, dtype=np.float64), np.asarray(n, dtype=np.float64)
    return 2.0 * np.sum(n * v, axis=-1, keepdims=True) * n - v


# --- the four maps -----------------------------------------------------------------------------

def sphere_map_coords(r):
    """(s, t) of GL_SPHERE_MAP for a reflection vector ``r`` in **eye space** (the viewer looks
    down −z): m = 2·sqrt(r_x² + r_y² + (r_z + 1)²), s = r_x/m + ½, t = r_y/m + ½.

    The map is the picture of a mirror ball seen from far along +z, so it is valid only for the
    view it was made for: after the camera turns, r must be taken to the old eye space, and the
    directions behind the ball (r near −z) are squeezed into the rim. The centre (½, ½) is
    r = +z; the rim is r = −z, the singular point: r = −z exactly returns the rim point (1, ½)
    (the limit approached from +x). Near −z, r_z + 1 is computed as (r_x² + r_y²)/(1 − r_z), so
    directions just off −z still land on the rim in their own azimuth.
    """
    r = directions(r)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    rxy = np.hypot(x, y)
    q = np.where(z >= 0.0, 1.0 + z, rxy * rxy / np.where(z >= 0.0, 1.0, 1.0 - z))  # = r_z + 1
    m = 2.0 * np.hypot(rxy, q)
    singular = m == 0.0
    m = np.where(singular, 1.0, m)
    s = np.where(singular, 1.0, np.clip(x / m + 0.5, 0.0, 1.0))
    t = np.where(singular, 0.5, np.clip(y / m + 0.5, 0.0, 1.0))
    return s, t


def _sphere_dir(x, y):
    rho2 = np.minimum(x * x + y * y, 1.0)
    nz = np.sqrt(1.0 - rho2)                    # the mirror ball's normal (x, y, nz) ...
    r = np.stack([2 * nz * x, 2 * nz * y, 1.0 - 2.0 * rho2], axis=-1)   # ... reflects v = +z
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def sphere_map_dir(s, t):
    """The eye-space direction of sphere-map coordinates (s, t), inside the disk of radius ½
    about (½, ½): the reflection of v = +z about the ball normal (2s − 1, 2t − 1, n_z). The whole
    rim maps to r = −z."""
    return _sphere_dir(*_disk(s, t, "sphere_map_dir"))


def cube_map_coords(r):
    """(face, s, t) exactly as the OpenGL spec's cube-map table: the major axis picks the face
    (+X, −X, +Y, −Y, +Z, −Z = 0..5), then s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2 with
    +X: sc = −r_z, tc = −r_y;  −X: sc = +r_z, tc = −r_y;  +Y: sc = +r_x, tc = +r_z;
    −Y: sc = +r_x, tc = −r_z;  +Z: sc = +r_x, tc = −r_y;  −Z: sc = −r_x, tc = −r_y.

    Ties between major axes (cube edges and corners, |r_x| = |r_y| etc.) are resolved x over y over
    z, so (1, 1, 0) is on +X and (1, 1, 1) on +X at (s, t) = (0, 0). GL lets the implementation
    choose there; both choices give the same direction, on the shared edge.
    """
    r = directions(r)
    a = np.abs(r)
    axis = np.where((a[..., 0] >= a[..., 1]) & (a[..., 0] >= a[..., 2]), 0,
                    np.where(a[..., 1] >= a[..., 2], 1, 2))
    ma = np.take_along_axis(r, axis[..., None], axis=-1)[..., 0]
    face = 2 * axis + (ma < 0)
    sc = np.sum(r * _SC[face], axis=-1) / np.abs(ma)
    tc = np.sum(r * _TC[face], axis=-1) / np.abs(ma)
    return face, np.clip((sc + 1) / 2, 0.0, 1.0), np.clip((tc + 1) / 2, 0.0, 1.0)


def cube_map_dir(face, s, t):
    """The unit direction of (face, s, t), the inverse of :func:`cube_map_coords`."""
    s, t = _unit_square(s, t, "cube_map_dir")
    face = _index(face, 6, "cube_map_dir")
    face, s, t = np.broadcast_arrays(face, s, t)
    r = _MA[face] + (2 * s - 1)[..., None] * _SC[face] + (2 * t - 1)[..., None] * _TC[face]
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def cube_faces(faces) -> np.ndarray:
    """Six face images as a float32 (6, res, res, C) array, C in 1..4; ValueError otherwise."""
    a = np.asarray(faces, dtype=np.float32)
    if a.ndim == 3:
        a = a[..., None]
    if a.ndim != 4 or a.shape[0] != 6 or a.shape[1] != a.shape[2] or not 1 <= a.shape[3] <= 4:
        raise ValueError(f"cube faces must be (6, res, res[, 1..4]), got shape {np.shape(faces)}")
    return a


def cube_faces_to_gl(faces) -> bytes:
    """Six face images (6, res, res[, C]) in this module's cube layout -> the bytes for moderngl:

        ctx.texture_cube((res, res), C, cube_faces_to_gl(faces), dtype="f4")

    Faces in GL order +X, −X, +Y, −Y, +Z, −Z, each **row 0 first and not flipped**: GL's cube-face
    images have t = 0 at the first row uploaded, and row i of a face here is t = (i + ½)/res. This
    differs from :class:`playground.engine.passes.Texture`, which flips a top-row-first 2D image so that
    its top row is t = 1. A face image read from a file (top row first, the usual cube-face
    convention) is uploaded as it is.
    """
    return np.ascontiguousarray(cube_faces(faces)).tobytes()


def paraboloid_coords(r):
    """(half, s, t) of the dual paraboloid map: half 0 (front) for r_z ≥ 0, half 1 (back) for
    r_z < 0; the rim r_z = 0 (also −0.0) belongs to the **front** half. Each half is the mirror
    f(x, y) = ½ − ½(x² + y²) seen along its axis: (s, t) = ½·(r_x, r_y)/(1 + |r_z|) + ½.

    Orientation: **both halves use the same (r_x, r_y)**, not a mirrored back half. A rim direction
    then has the same (s, t) in both halves, so the seam is one circle parametrised alike on each
    side (filtering or blending across it needs no remapping), and the back half shown top row
    first is the unmirrored view of the camera looking down −z (right = +x, up = +y).
    """
    r = directions(r)
    k = 0.5 / (1.0 + np.abs(r[..., 2]))
    return (r[..., 2] < 0).astype(np.int64), r[..., 0] * k + 0.5, r[..., 1] * k + 0.5


def _paraboloid_dir(half, x, y):
    rho2 = np.minimum(x * x + y * y, 1.0)
    z = (1.0 - rho2) * (1 - 2 * half)
    r = np.stack([2 * x, 2 * y, z], axis=-1) / (1.0 + rho2)[..., None]
    return r / np.linalg.norm(r, axis=-1, keepdims=True)


def paraboloid_dir(half, s, t):
    """The unit direction of (half, s, t), (s, t) inside the disk of radius ½ about (½, ½):
    r = (2x, 2y, ±(1 − x² − y²))/(1 + x² + y²) with (x, y) = (2s − 1, 2t − 1), + for the front."""
    x, y = _disk(s, t, "paraboloid_dir")
    half, x, y = np.broadcast_arrays(_index(half, 2, "paraboloid_dir"), x, y)
    return _paraboloid_dir(half, x, y)


# --- texel grids ---------------------------------------------------------------------------------

def _res(kind, res):
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if int(res) != res or res < 1:
        raise ValueError(f"res must be a positive integer, got {res!r}")
    return int(res)


def _centres(n):
    return (np.arange(n) + 0.5) / n


def texel_dirs(kind, res):
    """(dirs, inside): the direction at every texel centre, shaped like the map + (3,), and a mask
    of the texels whose centre lies in the map's domain. For sphere and paraboloid maps, a centre
    outside the disk gets the direction of the nearest rim point (padding for filtering)."""
    res = _res(kind, res)
    c = _centres(res)
    if kind == "cube":
        d = cube_map_dir(np.arange(6)[:, None, None], c[None, None, :], c[None, :, None])
        return d, np.ones(d.shape[:-1], bool)
    if kind == "latlong":
        d = latlong_dir(_centres(2 * res)[None, :], c[:, None])
        return d, np.ones(d.shape[:-1], bool)
    s, t = np.broadcast_arrays(c[None, :], c[::-1, None])          # top row first: t = 1 at row 0
    inside = (2 * s - 1) ** 2 + (2 * t - 1) ** 2 <= 1.0
    x, y = _disk(s, t, "texel_dirs", clamp=True)
    if kind == "sphere":
        return _sphere_dir(x, y), inside
    return np.stack([_paraboloid_dir(h, x, y) for h in (0, 1)]), np.stack([inside, inside])


def _arc_in_rect(x0, x1, y0, y1):
    """Angle (radians) of the unit circle inside the rectangles [x0, x1] × [y0, y1]: cut the circle
    where it crosses the four edge lines and keep the pieces whose midpoint is inside."""
    def crossings(c, f, g):
        ok = np.abs(c) <= 1
        a = f(np.clip(c, -1, 1))
        return [np.where(ok, a, 0.0), np.where(ok, g(a), 0.0)]

    def other(a):                                      # sin is symmetric about π/2
        return np.pi - a

    cut = (crossings(x0, np.arccos, np.negative) + crossings(x1, np.arccos, np.negative)
           + crossings(y0, np.arcsin, other) + crossings(y1, np.arcsin, other))
    a = np.sort(np.stack(cut, -1) % (2 * np.pi), axis=-1)
    a = np.concatenate([np.zeros_like(a[..., :1]), a, np.full_like(a[..., :1], 2 * np.pi)], -1)
    mid = (a[..., 1:] + a[..., :-1]) / 2
    inside = ((np.cos(mid) >= x0[..., None]) & (np.cos(mid) <= x1[..., None])
              & (np.sin(mid) >= y0[..., None]) & (np.sin(mid) <= y1[..., None]))
    return np.sum(np.diff(a, axis=-1) * inside, axis=-1)


def _disk_solid_angles(res, line, rim):
    """Exact solid angle of every texel of a disk map (res, res), top row first.

    In disk coordinates (x, y) = (2s − 1, 2t − 1) the area element is f(ρ) dx dy, radially
    symmetric, so dω = d(G(ρ) dφ) with G(ρ) = ∫₀^ρ f ρ' dρ', and by Green's theorem a region's
    solid angle is ∮ G(ρ) dφ around its boundary: over each texel edge inside the disk that is the
    closed form ``line(c, a, b)`` (edge on the line at offset c, from a to b along it), over the
    rim arcs inside the texel G(1)·(arc angle) = ``rim``·(arc angle). Partial texels are exact too.
    """
    e = 2.0 * np.arange(res + 1) / res - 1.0
    x0, x1 = np.broadcast_arrays(e[None, :-1], e[None, 1:], np.zeros((res, 1)))[:2]
    y1, y0 = np.broadcast_arrays(e[::-1][:-1, None], e[::-1][1:, None], np.zeros((1, res)))[:2]

    def edge(c, a, b):               # the part of an edge inside the disk, then its closed form
        h = np.sqrt(np.maximum(1.0 - c * c, 0.0))
        a, b = np.maximum(a, -h), np.minimum(b, h)
        return np.where(b > a, line(c, a, b), 0.0)

    # counter-clockwise: right edge up, top edge leftwards, left edge down, bottom edge rightwards
    omega = edge(x1, y0, y1) - edge(x0, y0, y1) + edge(y1, x0, x1) - edge(y0, x0, x1)
    near = np.clip(0.0, x0, x1) ** 2 + np.clip(0.0, y0, y1) ** 2
    far = np.maximum(x0 * x0, x1 * x1) + np.maximum(y0 * y0, y1 * y1)
    cut = (near < 1.0) & (far > 1.0)                   # only these texels contain rim arcs
    omega[cut] += rim * _arc_in_rect(x0[cut], x1[cut], y0[cut], y1[cut])
    return omega, far <= 1.0


def _sphere_line(c, a, b):
    return 2.0 * c * (b - a)         # f = 4 (equal area), G = 2ρ²


def _paraboloid_line(c, a, b):
    k = np.sqrt(1.0 + c * c)         # f = 4/(1 + ρ²)² (stereographic), G = 2ρ²/(1 + ρ²)
    return 2.0 * c / k * (np.arctan(b / k) - np.arctan(a / k))


def _solid_angles(kind, res):
    """(per-texel solid angles, mask of texels wholly inside the map's domain)."""
    res = _res(kind, res)
    if kind == "cube":
        # the solid angle of [0, x] × [0, y] on the face z = 1 is atan(xy / sqrt(1 + x² + y²))
        e = 2.0 * np.arange(res + 1) / res - 1.0
        x, y = e[None, :], e[:, None]
        a = np.arctan2(x * y, np.sqrt(1.0 + x * x + y * y))
        face = a[1:, 1:] - a[1:, :-1] - a[:-1, 1:] + a[:-1, :-1]
        return np.broadcast_to(face, (6, res, res)).copy(), np.ones((6, res, res), bool)
    if kind == "latlong":
        th = np.pi * np.arange(res + 1) / res
        # cos θ0 − cos θ1, as a product: no cancellation in the thin bands at the poles
        band = 2.0 * np.sin((th[1:] + th[:-1]) / 2) * np.sin((th[1:] - th[:-1]) / 2)
        omega = np.broadcast_to((np.pi / res * band)[:, None], (res, 2 * res)).copy()
        return omega, np.ones_like(omega, bool)
    if kind == "sphere":
        return _disk_solid_angles(res, _sphere_line, 2.0)
    omega, full = _disk_solid_angles(res, _paraboloid_line, 1.0)
    return np.stack([omega, omega]), np.stack([full, full])


def texel_solid_angles(kind, res) -> np.ndarray:
    """Exact solid angle (sr) of every texel, shaped like the map (see the module docstring):
    cube (6, res, res), paraboloid (2, res, res), sphere (res, res), latlong (res, 2·res).

    Cube: the arctan formula of the texel's four corners. Lat-long: Δφ·(cos θ0 − cos θ1). Sphere
    and paraboloid: Green's theorem with closed-form edge integrals (see ``_disk_solid_angles``);
    texels outside the disk are 0 and texels cut by the rim get exactly the part inside.
    """
    return _solid_angles(kind, res)[0]


def texels_inside(kind, res) -> np.ndarray:
    """Mask of the texels wholly inside the map's domain, shaped like the map: every texel of a
    cube or lat-long map; the texels of a sphere or paraboloid map that the rim does not cut."""
    return _solid_angles(kind, res)[1]


def texel_anisotropy(kind, res) -> np.ndarray:
    """Ratio of the singular values of the Jacobian d(direction)/d(texel coordinates) at each texel
    centre (1 = a round footprint), shaped like the map, 0 where the centre is outside the disk.

    Texel coordinates are (s, t) scaled so that a texel is square: (s, t) itself for the square
    maps, (2u, v) for lat-long. Closed forms, with (x, y) = (2s − 1, 2t − 1), ρ² = x² + y²:
    cube (gnomonic) sqrt(1 + ρ²); paraboloid (stereographic, conformal) 1; sphere (equal-area)
    1/(1 − ρ²), unbounded at the rim; lat-long 1/sin θ, unbounded at the poles.
    """
    res = _res(kind, res)
    c = 2.0 * _centres(res) - 1.0
    rho2 = c[None, :] ** 2 + c[:, None] ** 2
    if kind == "cube":
        return np.broadcast_to(np.sqrt(1.0 + rho2), (6, res, res)).copy()
    if kind == "latlong":
        return np.broadcast_to(1.0 / np.sin(np.pi * _centres(res))[:, None], (res, 2 * res)).copy()
    if kind == "sphere":
        return np.where(rho2 < 1.0, 1.0 / np.where(rho2 < 1.0, 1.0 - rho2, 1.0), 0.0)
    return np.broadcast_to(np.where(rho2 <= 1.0, 1.0, 0.0), (2, res, res)).copy()


def sampling_stats(kind, res) -> dict:
    """How evenly a map of ``res`` samples the sphere of directions.

    Returns ``total_solid_angle`` (4π up to rounding), ``solid_angle_ratio`` (max/min texel solid
    angle over the texels wholly inside the map's domain: all texels of cube and lat-long maps, the
    texels of sphere and paraboloid maps that the rim does not cut, since a cut texel can be
    arbitrarily small), ``min_solid_angle``/``max_solid_angle`` (over those texels),
    ``max_anisotropy`` (max of :func:`texel_anisotropy`), ``texels`` (texels with a non-zero solid
    angle) and ``partial_texels`` (those the rim cuts). Disk maps need res ≥ 3 so that some texel
    lies wholly inside the disk.
    """
    omega, full = _solid_angles(kind, res)
    if not full.any():
        raise ValueError(f"sampling_stats: a {kind} map of res={res} has no texel wholly inside "
                         "its disk; use res >= 3")
    lo, hi = omega[full].min(), omega[full].max()
    return {"kind": kind, "res": int(res), "total_solid_angle": float(omega.sum()),
            "solid_angle_ratio": float(hi / lo), "min_solid_angle": float(lo),
            "max_solid_angle": float(hi),
            "max_anisotropy": float(texel_anisotropy(kind, res).max()),
            "texels": int((omega > 0).sum()), "partial_texels": int(((omega > 0) & ~full).sum())}
