"""Lesson envmaps, the truth: the reference maps (float64, from
:func:`playground.optics.mapbuild.build`, cached), the reflection vector and the lookups' (s, t) in
float64, and the mistakes students make, each modelled so that a hint can name the one a wrong
result looks like. numpy only."""
from __future__ import annotations

import functools

import numpy as np

from playground.checking.answers import recorded
from playground.engine.cache import environment_map
from playground.optics import envmap, mapbuild

from .calls import env_function, eye_to_world, map_spec


# ---- the scene's map -----------------------------------------------------------------------------
@recorded
def rim_texels(res) -> np.ndarray:
    """A sphere map's rim texels: those the rim cuts and those wholly past it."""
    return ~envmap.texels_inside("sphere", res)


@functools.lru_cache(maxsize=64)        # the scenes' and probes' maps and the mistakes' variants
def _truth(kind, res, samples, env, e2w, guard=True, rim=""):
    e2w = np.array(e2w).reshape(3, 3)
    if rim:
        m = _rim_variant(kind, res, samples, env_function({"environment": env}), e2w, rim)
        m.setflags(write=False)          # shared by every caller
        return m
    # kept on disk too (an analytic environment's: its code is the key)
    return environment_map(kind, env_function({"environment": env}), res, samples, guard, e2w)


def _sub_sample_rho2(res, samples) -> np.ndarray:
    """x² + y² of every sub-sample of a disk map, (res, res, samples²) in
    :func:`playground.optics.mapbuild.sample_dirs`' layout ((x, y) = (2s − 1, 2t − 1), row 0 at
    t = 1; sub-sample a·samples + b is row a, column b of the texel's grid)."""
    c = (np.arange(res)[:, None] + (np.arange(samples)[None, :] + 0.5) / samples) / res
    x = 2 * c - 1                                     # s of column j, sub-column b
    y = 1 - 2 * c                                     # t of row i, sub-row a (top row first)
    return (y[:, None, :, None] ** 2 + x[None, :, None, :] ** 2).reshape(res, res, samples ** 2)


def _rim_variant(kind, res, samples, env, e2w, rim):
    """The disk maps as two mistakes build them past the rim: ``black`` (sub-samples past the rim
    are 0: a paraboloid without guard band, a sphere map that leaves its rim texels partly
    black) and ``clamp`` (a paraboloid whose sub-samples past the rim take the rim's direction,
    as a sphere map does, instead of going on into the other hemisphere)."""
    d, _ = mapbuild.sample_dirs(kind, res, samples)
    past = _sub_sample_rho2(res, samples) > 1.0
    if kind == "paraboloid":
        past = np.broadcast_to(past, d.shape[:-1])
        if rim == "clamp":
            d = d.copy()
            rxy = np.linalg.norm(d[..., :2], axis=-1, keepdims=True)
            rim_dir = d[..., :2] / np.maximum(rxy, 1e-300)       # 0 only at the centre, inside
            d[..., :2] = np.where(past[..., None], rim_dir, d[..., :2])
            d[..., 2] = np.where(past, 0.0, d[..., 2])
    value = mapbuild.evaluate(env, d @ e2w.T)
    if rim == "black":
        value = np.where(past[..., None], 0.0, value)
    return value.mean(axis=-2).astype(np.float32)


@recorded
def truth(scene, **variant) -> np.ndarray:
    """The map the scene (or probe) should get, from :func:`playground.optics.mapbuild.build`
    (cached, read-only); ``variant`` overrides [map] keys, or gives ``guard``, ``rim`` ("black",
    "clamp": see :func:`_rim_variant`) or ``e2w`` (eye_to_world)."""
    s = {**map_spec(scene), **{k: v for k, v in variant.items() if k not in ("guard", "e2w", "rim")}}
    e2w = variant.get("e2w", eye_to_world(scene))
    return _truth(s["kind"], int(s["res"]), int(s["samples"]), s["environment"],
                  tuple(np.asarray(e2w).ravel()), variant.get("guard", True), variant.get("rim", ""))


POINT = ("your texels are point samples at the texel centres (nearest-neighbour resampling): "
         "each texel must be the mean of samples × samples sub-samples inside it. Point samples "
         "alias the thin grid lines and make the sun's edge jagged.")
ROWS = ("your rows are upside down: for 2D maps row 0 is the top row, t = 1.")
COLUMNS = ("your map is mirrored left to right: column 0 is s = 0, i.e. x = 2s − 1 = −1 on the "
           "left.")
CLIPPED = ("your map is clipped to 1: environment maps hold HDR radiance (the default "
           "environment's sun is 500); keep the float values as env returns them.")
CHANNELS = ("your colour channels are in reverse order (B, G, R): env returns R, G, B and the "
            "map stores them in that order.")
FACE_NAMES = ["+X", "−X", "+Y", "−Y", "+Z", "−Z"]


def _samples_mistakes(scene, ref) -> dict:
    """A builder that uses k × k sub-samples whatever ``samples`` says (k = 1 is point
    sampling, named on its own)."""
    n = int(map_spec(scene)["samples"])
    out = {POINT: lambda: ref(samples=1)} if n != 1 else {}
    for k in (2, 3, 4):
        if k != n:
            out[f"your texels are the mean of {k} × {k} sub-samples, but this call asks for "
                f"samples = {n}: use the samples argument, not a constant."] = \
                (lambda k=k: ref(samples=k))
    return out


def _one_face(ref, f, how):
    m = np.array(ref())
    m[f] = m[f][::-1] if how == "rows" else m[f][:, ::-1]
    return m


@recorded(missing=dict)
def map_mistakes(scene) -> dict:
    """hint -> function giving the map that mistake would produce (for this scene's or probe's
    inputs)."""
    kind, ref = map_spec(scene)["kind"], lambda **v: truth(scene, **v)
    common = {**_samples_mistakes(scene, ref), CHANNELS: lambda: ref()[..., ::-1],
              CLIPPED: lambda: np.minimum(ref(), 1.0)}
    if kind == "paraboloid":
        return {
            "past the rim your map is black: continue the paraboloid formula past x² + y² = 1 "
            "(the guard band). Bilinear taps at the rim read those texels; black there draws a "
            "dark ring along the seam.": lambda: ref(guard=False),
            "past the rim your map repeats the rim's direction (r_z = 0), as a sphere map "
            "would: the paraboloid's guard band continues the formula r = (2x, 2y, ±(1 − x² − "
            "y²))/(1 + x² + y²) past x² + y² = 1, into the other hemisphere, so that bilinear "
            "taps at the rim read what lies just behind it.": lambda: ref(rim="clamp"),
            "your back half is mirrored: both halves use (x, y) = (2s − 1, 2t − 1) with the "
            "same r_x, r_y (the lesson's convention), so a rim direction has the same (s, t) in "
            "both.": lambda: np.stack([ref()[0], ref()[1][:, ::-1]]),
            "your halves are swapped: half 0 is the front, r_z ≥ 0 (the r_z sign convention).":
                lambda: ref()[::-1],
            "your back half equals the front half: the back half has r_z = −(1 − x² − y²)/(1 + "
            "x² + y²), i.e. it uses 1 − r_z, not 1 + r_z.": lambda: np.stack([ref()[0]] * 2),
            "your front half equals the back half: the front half (half 0) has r_z = +(1 − x² − "
            "y²)/(1 + x² + y²).": lambda: np.stack([ref()[1]] * 2),
            ROWS: lambda: ref()[:, ::-1], COLUMNS: lambda: ref()[:, :, ::-1], **common}
    if kind == "cube":
        faces = {}
        for f, name in enumerate(FACE_NAMES):
            faces[f"your face {name} (face {f}) is upside down, the other faces are right: "
                  "check its tc in the GL table."] = lambda f=f: _one_face(ref, f, "rows")
            faces[f"your face {name} (face {f}) is mirrored left to right, the other faces are "
                  "right: check its sc in the GL table."] = lambda f=f: _one_face(ref, f, "cols")
        return {
            "your faces are in the order +X, +Y, +Z, −X, −Y, −Z; GL's is +X, −X, +Y, −Y, +Z, −Z.":
                lambda: ref()[[0, 2, 4, 1, 3, 5]],
            "each pair of faces is swapped (−X before +X …): GL's order is +X, −X, +Y, −Y, +Z, −Z.":
                lambda: ref()[[1, 0, 3, 2, 5, 4]],
            "your +Z and −Z faces are swapped: +Z is the face the default camera looks away "
            "from (it looks down −z).": lambda: ref()[[0, 1, 2, 3, 5, 4]],
            "your faces are upside down: GL's cube faces have t = 0 at the first row, so row i "
            "is t = (i + ½)/res, not top row first.": lambda: ref()[:, ::-1],
            "your faces are mirrored left to right: check sc in the GL table (e.g. +X has "
            "sc = −r_z).": lambda: ref()[:, :, ::-1],
            "your faces are transposed (rows run with s, columns with t): row i is t, column j "
            "is s.": lambda: ref().transpose(0, 2, 1, 3),
            **faces, **common}
    return {
        "your sphere map is made for the world's +z axis, not for the scene's view: turn each "
        "eye-space direction into the world with eye_to_world before calling env (a sphere map "
        "is valid for one view only).": lambda: ref(e2w=np.eye(3)),
        "you rotated with the inverse of eye_to_world (its transpose): eye-space directions go "
        "to the world as eye_to_world @ d.": lambda: ref(e2w=eye_to_world(scene).T),
        "past the rim your sphere map is black: the sub-samples of a texel that lie past the "
        "rim (x² + y² > 1) stand for the rim's one direction, −z in eye space, so the texels "
        "the rim cuts are the mean of both parts, and those wholly past it are env(−z).":
            lambda: ref(rim="black"),
        ROWS: lambda: ref()[::-1], COLUMNS: lambda: ref()[:, ::-1], **common}


# ---- the lookups of lookup.frag ------------------------------------------------------------------
@recorded
def reflect_truth(n, v, mistake=None):
    d = np.sum(n * v, -1, keepdims=True)
    return {None: 2 * d * n - v, "neg": v - 2 * d * n, "swapped": n - 2 * d * v,
            "neg_swapped": 2 * d * v - n, "no_two": d * n - v, "no_v": 2 * d * n,
            "plus_v": 2 * d * n + v}[mistake]


@recorded
def paraboloid_truth(r, mistake=None):
    z = np.abs(r[:, 2])
    back = r[:, 2] < 0
    den = {"one_plus_rz": 1 + r[:, 2], "one_minus_rz": 1 - r[:, 2],
           "one_minus_abs": 1 - z}.get(mistake, 1 + z)
    k = {"no_half": 1.0}.get(mistake, 0.5)
    off = 0.0 if mistake == "no_offset" else 0.5
    with np.errstate(divide="ignore", invalid="ignore"):     # 1 ± r_z = 0 at r = ∓z
        st = k * r[:, :2] / den[:, None] + off
    if mistake == "back_mirrored":
        st[back, 0] = 1 - st[back, 0]
    if mistake == "back_t_mirrored":
        st[back, 1] = 1 - st[back, 1]
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    if mistake == "s_flipped":
        st[:, 0] = 1 - st[:, 0]
    if mistake == "st_swapped":
        st = st[:, ::-1]
    half = back if mistake != "sign_flipped" else ~back
    return np.concatenate([st, half[:, None].astype(float)], -1)


@recorded
def sphere_truth(r, mistake=None):
    if mistake is None:
        return np.stack(envmap.sphere_map_coords(r), -1)
    z = r[:, 2] - 1 if mistake == "minus" else r[:, 2] + 1
    q = r[:, 0] ** 2 + r[:, 1] ** 2 + z ** 2
    m = (q if mistake == "no_sqrt" else np.sqrt(q)) * (1 if mistake == "no_two" else 2)
    st = r[:, :2] / np.where(m > 0, m, 1)[:, None] + (0.0 if mistake == "no_offset" else 0.5)
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    if mistake == "s_flipped":
        st[:, 0] = 1 - st[:, 0]
    if mistake == "st_swapped":
        st = st[:, ::-1]
    return st


REFLECT_MISTAKES = {
    "neg": "reflect_dir returns −r, the direction behind the surface: r = 2(n·v)n − v for v "
           "pointing away from the surface (GLSL's reflect(I, N) wants I = −v: reflect(-v, n)).",
    "swapped": "reflect_dir mirrors n about v: the arguments of GLSL's reflect are (I, N), the "
               "normal second: reflect(-v, n).",
    "neg_swapped": "reflect_dir mirrors n about v (2(n·v)v − n): the normal is the mirror, "
                   "r = 2(n·v)n − v.",
    "no_two": "reflect_dir lacks the factor 2: r = 2(n·v)n − v.",
    "no_v": "reflect_dir leaves out − v: r = 2(n·v)n − v.",
    "plus_v": "reflect_dir adds v instead of subtracting it: r = 2(n·v)n − v.",
}
PARABOLOID_MISTAKES = {
    "back_mirrored": "paraboloid_st mirrors the back half (s → 1 − s): in this lesson both halves "
                     "use (r_x, r_y) unchanged, so the seam circle has the same (s, t) on both.",
    "back_t_mirrored": "paraboloid_st flips t in the back half: both halves use (r_x, r_y) "
                       "unchanged, t = ½ r_y/(1 + |r_z|) + ½.",
    "sign_flipped": "paraboloid_st picks the wrong half: half 0 (front) is r_z ≥ 0 — the r_z sign "
                    "convention is flipped.",
    "one_plus_rz": "paraboloid_st divides by 1 + r_z for both halves: right in the front half, "
                   "but the back half (r_z < 0) needs 1 − r_z, i.e. 1 + |r_z|.",
    "one_minus_rz": "paraboloid_st divides by 1 − r_z for both halves: right in the back half, "
                    "but the front half (r_z ≥ 0) needs 1 + r_z, i.e. 1 + |r_z|.",
    "one_minus_abs": "paraboloid_st divides by 1 − |r_z|: each half's denominator is 1 + |r_z| "
                     "(the paraboloid's focus is at its own pole, not the opposite one).",
    "no_half": "paraboloid_st lacks the factor ½: (s, t) = ½ (r_x, r_y)/(1 + |r_z|) + ½.",
    "no_offset": "paraboloid_st lacks the + ½: (s, t) = ½ (r_x, r_y)/(1 + |r_z|) + ½ maps the "
                 "disk onto [0, 1]².",
    "t_flipped": "paraboloid_st flips t: t = ½ r_y/(1 + |r_z|) + ½, with t = 1 at the top (+y).",
    "s_flipped": "paraboloid_st flips s: s = ½ r_x/(1 + |r_z|) + ½, with s = 1 on the right (+x).",
    "st_swapped": "paraboloid_st swaps s and t: s comes from r_x, t from r_y.",
}
SPHERE_MISTAKES = {
    "minus": "sphere_st uses r_z − 1: GL's sphere map has m = 2 sqrt(r_x² + r_y² + (r_z + 1)²), "
             "centred on r = +z (towards the viewer).",
    "no_two": "sphere_st lacks the factor 2 in m = 2 sqrt(r_x² + r_y² + (r_z + 1)²).",
    "no_sqrt": "sphere_st leaves out the square root: m = 2 sqrt(r_x² + r_y² + (r_z + 1)²).",
    "no_offset": "sphere_st lacks the + ½: (s, t) = (r_x, r_y)/m + ½.",
    "t_flipped": "sphere_st flips t: t = r_y/m + ½.",
    "s_flipped": "sphere_st flips s: s = r_x/m + ½.",
    "st_swapped": "sphere_st swaps s and t: s = r_x/m + ½, t = r_y/m + ½.",
}
