"""Lesson envmaps, the truth: the reference maps (float64, from
:func:`playground.optics.mapbuild.build`, cached), the reflection vector and the lookups' (s, t) in
float64, and the mistakes students make, each modelled so that a hint can name the one a wrong
result looks like. numpy only."""
from __future__ import annotations

import functools

import numpy as np

from playground.optics import envmap, mapbuild

from .calls import env_function, eye_to_world, map_spec


# ---- the scene's map -----------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)        # the scenes' maps and the mistake models' variants
def _truth(kind, res, samples, env, e2w, guard=True):
    m = mapbuild.build(kind, env_function({"environment": env}), res, samples, guard,
                       np.array(e2w).reshape(3, 3))
    m.setflags(write=False)              # shared by every caller
    return m


def truth(scene, **variant) -> np.ndarray:
    """The map the scene should get, from :func:`playground.optics.mapbuild.build` (cached, read-only);
    ``variant`` overrides [map] keys, or gives ``guard`` or ``e2w`` (eye_to_world)."""
    s = {**map_spec(scene), **{k: v for k, v in variant.items() if k not in ("guard", "e2w")}}
    e2w = variant.get("e2w", eye_to_world(scene))
    return _truth(s["kind"], int(s["res"]), int(s["samples"]), s["environment"],
                  tuple(np.asarray(e2w).ravel()), variant.get("guard", True))


POINT = ("your texels are point samples at the texel centres (nearest-neighbour resampling): "
         "each texel must be the mean of samples × samples sub-samples inside it. Point samples "
         "alias the thin grid lines and make the sun's edge jagged.")
ROWS = ("your rows are upside down: for 2D maps row 0 is the top row, t = 1.")


def map_mistakes(scene) -> dict:
    """hint -> function giving the map that mistake would produce."""
    kind, ref = map_spec(scene)["kind"], lambda **v: truth(scene, **v)
    common = {POINT: lambda: ref(samples=1)}
    if kind == "paraboloid":
        return {
            "past the rim your map is black: continue the paraboloid formula past x² + y² = 1 "
            "(the guard band). Bilinear taps at the rim read those texels; black there draws a "
            "dark ring along the seam.": lambda: ref(guard=False),
            "your back half is mirrored: both halves use (x, y) = (2s − 1, 2t − 1) with the "
            "same r_x, r_y (the lesson's convention), so a rim direction has the same (s, t) in "
            "both.": lambda: np.stack([ref()[0], ref()[1][:, ::-1]]),
            "your halves are swapped: half 0 is the front, r_z ≥ 0 (the r_z sign convention).":
                lambda: ref()[::-1],
            "your back half equals the front half: the back half has r_z = −(1 − x² − y²)/(1 + "
            "x² + y²), i.e. it uses 1 − r_z, not 1 + r_z.": lambda: np.stack([ref()[0]] * 2),
            ROWS: lambda: ref()[:, ::-1], **common}
    if kind == "cube":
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
            "sc = −r_z).": lambda: ref()[:, :, ::-1], **common}
    return {
        "your sphere map is made for the world's +z axis, not for the scene's view: turn each "
        "eye-space direction into the world with eye_to_world before calling env (a sphere map "
        "is valid for one view only).": lambda: ref(e2w=np.eye(3)),
        "you rotated with the inverse of eye_to_world (its transpose): eye-space directions go "
        "to the world as eye_to_world @ d.": lambda: ref(e2w=eye_to_world(scene).T),
        ROWS: lambda: ref()[::-1], **common}


# ---- the lookups of lookup.frag ------------------------------------------------------------------
def reflect_truth(n, v, mistake=None):
    d = np.sum(n * v, -1, keepdims=True)
    return {None: 2 * d * n - v, "neg": v - 2 * d * n, "swapped": n - 2 * d * v,
            "no_two": d * n - v}[mistake]


def paraboloid_truth(r, mistake=None):
    z = np.abs(r[:, 2])
    back = r[:, 2] < 0
    den = 1 + (r[:, 2] if mistake == "one_plus_rz" else z)
    k = 1.0 if mistake == "no_half" else 0.5
    with np.errstate(divide="ignore", invalid="ignore"):     # 1 + r_z = 0 at r = −z
        st = k * r[:, :2] / den[:, None] + 0.5
    if mistake == "back_mirrored":
        st[back, 0] = 1 - st[back, 0]
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    half = back if mistake != "sign_flipped" else ~back
    return np.concatenate([st, half[:, None].astype(float)], -1)


def sphere_truth(r, mistake=None):
    if mistake is None:
        return np.stack(envmap.sphere_map_coords(r), -1)
    z = r[:, 2] - 1 if mistake == "minus" else r[:, 2] + 1
    m = np.sqrt(r[:, 0] ** 2 + r[:, 1] ** 2 + z ** 2) * (1 if mistake == "no_two" else 2)
    st = r[:, :2] / np.where(m > 0, m, 1)[:, None] + 0.5
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    return st


REFLECT_MISTAKES = {
    "neg": "reflect_dir returns −r, the direction behind the surface: r = 2(n·v)n − v for v "
           "pointing away from the surface (GLSL's reflect(I, N) wants I = −v: reflect(-v, n)).",
    "swapped": "reflect_dir mirrors n about v: the arguments of GLSL's reflect are (I, N), the "
               "normal second: reflect(-v, n).",
    "no_two": "reflect_dir lacks the factor 2: r = 2(n·v)n − v.",
}
PARABOLOID_MISTAKES = {
    "back_mirrored": "paraboloid_st mirrors the back half (s → 1 − s): in this lesson both halves "
                     "use (r_x, r_y) unchanged, so the seam circle has the same (s, t) on both.",
    "sign_flipped": "paraboloid_st picks the wrong half: half 0 (front) is r_z ≥ 0 — the r_z sign "
                    "convention is flipped.",
    "one_plus_rz": "paraboloid_st divides by 1 + r_z for both halves: the back half needs 1 − r_z, "
                   "i.e. 1 + |r_z|.",
    "no_half": "paraboloid_st lacks the factor ½: (s, t) = ½ (r_x, r_y)/(1 + |r_z|) + ½.",
    "t_flipped": "paraboloid_st flips t: t = ½ r_y/(1 + |r_z|) + ½, with t = 1 at the top (+y).",
}
SPHERE_MISTAKES = {
    "minus": "sphere_st uses r_z − 1: GL's sphere map has m = 2 sqrt(r_x² + r_y² + (r_z + 1)²), "
             "centred on r = +z (towards the viewer).",
    "no_two": "sphere_st lacks the factor 2 in m = 2 sqrt(r_x² + r_y² + (r_z + 1)²).",
    "t_flipped": "sphere_st flips t: t = r_y/m + ½.",
}
