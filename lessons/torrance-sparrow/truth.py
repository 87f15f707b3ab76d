"""Lesson torrance-sparrow, the truth: T1 = F·D and T2 = G/(π cos β), the texture coordinates and
the shading in float64, from ``playground.optics.brdf``, and the mistakes students make, each
modelled so that a hint can name the one a wrong result looks like. numpy only, no GL."""
from __future__ import annotations

import numpy as np

from playground.optics import brdf
from playground.engine.camera import normalize


# ---- float64 truth -----------------------------------------------------------------------------
def grid(size):
    return np.linspace(0.0, 1.0, size)


def t1_truth(m, eta, size):
    c = grid(size)
    return brdf.t1(c[:, None], c[None, :], m, eta)


def t2_truth(m, size):
    c = grid(size)
    return brdf.t2(c[:, None], c[None, :], m)


def coords_truth(n, l, v, mistake=None):
    """(cos θ, cos δ, cos α, cos β) per row; the mistakes the texcoords check can name."""
    n = np.asarray(n, dtype=np.float64)
    nn = n if mistake == "unnormalised" else normalize(n)
    if mistake == "light_reversed":
        l = -l
    h = (l + v) if mistake == "h_unnormalised" else brdf.half_vector(l, v)
    dot = lambda a, b: np.sum(a * b, axis=-1)            # noqa: E731
    ct, cd, ca, cb = dot(h, l), dot(nn, h), dot(nn, l), dot(nn, v)
    if mistake == "f_by_nv":
        ct = cb
    if mistake == "g_by_nh":
        ca = cd
    if mistake == "alpha_beta_swapped":
        ca, cb = cb, ca
    return np.stack([ct, cd, ca, cb], axis=-1)


COORD_MISTAKES = {
    "unnormalised": "normalise the normals first: they need not have unit length.",
    "light_reversed": "the light vector points the wrong way: l already points towards the light.",
    "h_unnormalised": "the half vector is not normalised: h = (l + v)/|l + v|.",
    "f_by_nv": "cos θ (the Fresnel angle) is h·l, not n·v: F depends on the angle between the "
               "light and the microfacet normal h.",
    "g_by_nh": "cos α is n·l, not n·h: G depends on the light and view directions, not on h.",
    "alpha_beta_swapped": "cos α (n·l) and cos β (n·v) are swapped: the order is "
                          "(cos θ, cos δ, cos α, cos β).",
}


def lookup2(table, c1, c2):
    """GL_LINEAR + GL_CLAMP_TO_EDGE on a table whose texel (i, j) is exact at cosines
    (i/(W-1), j/(H-1)); a table of one texel along an axis is constant along it."""
    w, h = table.shape
    x = np.clip(np.asarray(c1), 0, 1) * (w - 1)
    y = np.clip(np.asarray(c2), 0, 1) * (h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = x - x0, y - y0
    return ((table[x0, y0] * (1 - fx) + table[x1, y0] * fx) * (1 - fy)
            + (table[x0, y1] * (1 - fx) + table[x1, y1] * fx) * fy)


def shade_truth(n, l, v, t1, t2, mat, mistake=None):
    cmist = mistake if mistake in COORD_MISTAKES else None
    ct, cd, ca, cb = np.moveaxis(coords_truth(n, l, v, cmist), -1, 0)
    w1, w2 = t1.shape[0], t2.shape[0]
    if mistake == "half_texel":                 # u = c instead of (c (N-1) + 0.5)/N
        ct, cd = ct * w1 / (w1 - 1) - 0.5 / (w1 - 1), cd * w1 / (w1 - 1) - 0.5 / (w1 - 1)
        ca, cb = ca * w2 / (w2 - 1) - 0.5 / (w2 - 1), cb * w2 / (w2 - 1) - 0.5 / (w2 - 1)
    # one table's lookup swapped alone is a different picture from both swapped: model each
    a1, b1 = (cd, ct) if mistake in ("lookup_transposed", "t1_lookup_swapped") else (ct, cd)
    a2, b2 = (cb, ca) if mistake in ("lookup_transposed", "t2_lookup_swapped") else (ca, cb)
    spec = lookup2(t1, a1, b1) * lookup2(t2, a2, b2)
    lit = (coords_truth(n, l, v, cmist)[..., 2] > 0) & (coords_truth(n, l, v, cmist)[..., 3] > 0)
    spec = np.where(lit, spec, 0.0) * (mistake != "no_specular")
    diff = ca if mistake == "unclamped_diffuse" else np.maximum(ca, 0)
    g = lambda k: np.asarray(mat[k], dtype=np.float64)   # noqa: E731
    return g("ambient") + g("light_color") * (g("diffuse") * diff[..., None]
                                              + g("specular") * spec[..., None])


SHADER_MISTAKES = {
    **{k: v for k, v in COORD_MISTAKES.items() if k != "unnormalised"},
    "unnormalised": "the interpolated normal is shorter than 1 between vertices: normalize(n).",
    "no_specular": "there is no highlight: add u_light_color * u_specular * T1 * T2.",
    "half_texel": "your table lookup is off by half a texel: with GL_LINEAR, cosine c sits at "
                  "u = (c (N - 1) + 0.5) / N.",
    "lookup_transposed": "the tables are looked up with their coordinates swapped: u_t1 takes "
                         "(cos θ, cos δ) as (s, t), u_t2 takes (cos α, cos β).",
    "t1_lookup_swapped": "u_t1 is looked up with its coordinates swapped: it takes (cos θ, cos δ) "
                         "as (s, t).",
    "t2_lookup_swapped": "u_t2 is looked up with its coordinates swapped: it takes (cos α, cos β) "
                         "as (s, t).",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
}


# ---- the tables' modelled mistakes: hint -> the table that mistake gives, at a size -----------
def t1_mistakes(m, eta):
    def models(size):
        c = grid(size)
        f, d = brdf.fresnel_dielectric(c, eta), brdf.beckmann(c, m)
        schlick = brdf.fresnel_schlick(c, ((eta - 1) / (eta + 1)) ** 2)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            bare = np.where(c > 0, np.exp(-(1 - c * c) / np.maximum(c * c, 1e-300) / (m * m)), 0)
        return {
            "T1 is 1/π of F·D: that D/π is the modern normalisation; the paper's π form keeps "
            "D = exp(-tan²δ/m²)/(m² cos⁴δ) and puts the π in T2.": np.outer(f, d) / np.pi,
            "D is not normalised: D = exp(-tan²δ/m²) / (m² cos⁴δ), with the 1/(m² cos⁴δ) factor.":
                np.outer(f, bare),
            "you used Schlick's approximation for F; this lesson asks for the exact Fresnel "
            "equations (unpolarised, index η).": np.outer(schlick, d),
            "your table is transposed: T1[i, j] is for cos θ = c_i (rows) and cos δ = c_j.":
                np.outer(f, d).T,
        }
    return models


def t2_mistakes(m):
    def models(size):
        c = grid(size)
        g1 = brdf.smith_schlick_g1(c, m)
        t2 = brdf.t2(c[:, None], c[None, :], m)
        return {
            "T2 = G/(4 cos β) is the modern microfacet normalisation; the paper's π form is "
            "G/(π cos β) (and then T1 has no 1/π).": t2 * np.pi / 4,
            "T2 lacks the 1/π: T2 = G/(π cos β).": t2 * np.pi,
            "your table is transposed: T2[i, j] is for cos α = c_i (rows) and cos β = c_j.": t2.T,
            "T2 is G alone: divide by π cos β.": np.outer(g1, g1) * (c[None, :] > 0),
        }
    return models
