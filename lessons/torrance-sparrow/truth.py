"""Lesson torrance-sparrow, the truth: T1 = F·D and T2 = G/(π cos β), the texture coordinates and
the shading in float64, from ``playground.optics.brdf``, and the mistakes students make, each
modelled so that a hint can name the one a wrong result looks like. numpy only, no GL.

A hint names a mistake only when its model explains the student's result within a stated bound
and clearly better than any other model (``playground.checking.diagnosis.name_mistake``); otherwise the check gives the
numbers and the inputs that produced them.
"""
from __future__ import annotations

import functools

import numpy as np

from playground.checking.answers import recorded
from playground.checking.diagnosis import combine_material
from playground.engine.camera import normalize
from playground.optics import brdf

from .calls import grid, rows_at


# ---- float64 truth -----------------------------------------------------------------------------


def _kept(fn):
    """A table truth made once a process per argument, read-only: a check asks for each table
    while the student's child runs (checks.early_checks) and again to judge it, and a grader
    asks for the same few for every student (1024² entries: 8 MB, a few ms each)."""
    made = functools.lru_cache(maxsize=8)(fn)

    @functools.wraps(fn)
    def kept(*args):
        table = made(*args)
        table.setflags(write=False)
        return table
    kept.cache_info, kept.cache_clear = made.cache_info, made.cache_clear
    return kept


@recorded
@_kept
def t1_truth(m, eta, size):
    c = grid(size)
    return brdf.t1(c[:, None], c[None, :], m, eta)


@recorded
def t1_row_truth(m, eta, size, cos_theta):
    """T1 of ``size`` entries an axis at one cos θ, as a bilinear lookup reads it: the (1, size)
    row the renderer uploads where cos θ is constant (passes.collapse_t1), from the two rows it
    needs — not from the size² table (4M entries for the shader probe's 2048)."""
    c = grid(size)
    i0, i1, w = rows_at(cos_theta, size)
    rows = brdf.t1(c[[i0, i1]][:, None], c[None, :], m, eta)
    return (rows[0] * (1 - w) + rows[1] * w)[None, :]


@recorded
@_kept
def t2_truth(m, size):
    c = grid(size)
    return brdf.t2(c[:, None], c[None, :], m)


@recorded
def coords_truth(n, l, v, mistake=None):
    """(cos θ, cos δ, cos α, cos β) per row; the mistakes the texcoords check can name."""
    n = np.asarray(n, dtype=np.float64)
    l = np.broadcast_to(l, n.shape)
    v = np.broadcast_to(v, n.shape)
    if mistake == "v_first":
        v = np.broadcast_to(v[:1], n.shape)
    if mistake == "v_z":
        v = np.broadcast_to([0.0, 0.0, 1.0], n.shape)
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
    if mistake == "theta_delta_swapped":
        ct, cd = cd, ct
    out = np.stack([ct, cd, ca, cb], axis=-1)
    if mistake == "pairs_swapped":
        out = out[..., [2, 3, 0, 1]]
    if mistake == "clamped":
        out = np.clip(out, 0.0, 1.0)
    return out


COORD_MISTAKES = {
    "unnormalised": "normalise the normals first: they need not have unit length.",
    "light_reversed": "the light vector points the wrong way: l already points towards the light.",
    "h_unnormalised": "the half vector is not normalised: h = (l + v)/|l + v|.",
    "f_by_nv": "cos θ (the Fresnel angle) is h·l, not n·v: F depends on the angle between the "
               "light and the microfacet normal h.",
    "g_by_nh": "cos α is n·l, not n·h: G depends on the light and view directions, not on h.",
    "alpha_beta_swapped": "cos α (n·l) and cos β (n·v) are swapped: the order is "
                          "(cos θ, cos δ, cos α, cos β).",
    "theta_delta_swapped": "cos θ (h·l) and cos δ (n·h) are swapped: the order is "
                           "(cos θ, cos δ, cos α, cos β).",
    "pairs_swapped": "your columns are (cos α, cos β, cos θ, cos δ): T1's pair comes first, "
                     "(cos θ, cos δ, cos α, cos β).",
    "clamped": "your cosines are clamped to [0, 1]: return them as they are (negative below the "
               "horizon); the texture's clamp to its edge does the rest, and clamped values "
               "interpolate differently across a triangle.",
    "v_first": "you use one view direction for every vertex (view_dirs[0]?): each vertex has its "
               "own v, a row of view_dirs.",
    "v_z": "you assume v = (0, 0, 1): use view_dirs, the direction to the viewer at each vertex.",
}


def _table_uv(c, size):
    """The texture coordinate that puts cosine c on its texel's centre along an axis of
    ``size`` texels (texel i is exact at c_i = i/(size − 1))."""
    return (np.asarray(c) * (size - 1) + 0.5) / size


def _lookup_uv(table, s, t):
    """GL_LINEAR + GL_CLAMP_TO_EDGE at texture coordinates (s, t) on a table whose texel (i, j)
    is centred at ((i + 0.5)/W, (j + 0.5)/H); a table one texel wide is constant along s."""
    w, h = table.shape
    x = np.clip(np.asarray(s) * w - 0.5, 0, w - 1)
    y = np.clip(np.asarray(t) * h - 0.5, 0, h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = x - x0, y - y0
    return ((table[x0, y0] * (1 - fx) + table[x1, y0] * fx) * (1 - fy)
            + (table[x0, y1] * (1 - fx) + table[x1, y1] * fx) * fy)


def _lookup2(table, c1, c2):
    """The table at cosines (c1, c2), looked up as the lesson asks (texel centres)."""
    w, h = table.shape
    return _lookup_uv(table, _table_uv(c1, w), _table_uv(c2, h))


# hard-coded table sizes a shader may assume, and the size mix-ups between the two tables
_FIXED = {"size_128": 128, "size_256": 256, "size_1024": 1024}


@recorded
def shade_truth(n, l, v, t1, t2, mat, mistake=None):
    """L = k_a + L_i (k_d max(cos α, 0) + k_s T1 T2) with the tables looked up as GL does; with
    ``mistake``, what a shader with that mistake returns (the names of SHADER_MISTAKES)."""
    cmist = mistake if mistake in COORD_MISTAKES else None
    coords = coords_truth(n, l, v, cmist)
    ct, cd, ca, cb = np.moveaxis(coords, -1, 0)
    (w1, h1), (w2, h2) = t1.shape, t2.shape
    sizes = {"t1_uses_t2_size": ((w2, h2), (w2, h2)), "t2_uses_t1_size": ((w1, h1), (w1, h1)),
             "sizes_swapped": ((w2, h2), (w1, h1))}
    (a1, b1), (a2, b2) = sizes.get(mistake, ((w1, h1), (w2, h2)))
    if mistake in _FIXED:
        a1 = b1 = a2 = b2 = _FIXED[mistake]
    uv = lambda c, size: _table_uv(c, size)               # noqa: E731
    if mistake == "half_texel":                          # u = c, no texel-centre mapping
        uv = lambda c, size: c                           # noqa: E731
    s1, u1 = uv(ct, a1), uv(cd, b1)
    s2, u2 = uv(ca, a2), uv(cb, b2)
    # one table's lookup swapped alone is a different picture from both swapped: model each
    if mistake in ("lookup_transposed", "t1_lookup_swapped"):
        s1, u1 = uv(cd, a1), uv(ct, b1)
    if mistake in ("lookup_transposed", "t2_lookup_swapped"):
        s2, u2 = uv(cb, a2), uv(ca, b2)
    spec = _lookup_uv(t1, s1, u1) * _lookup_uv(t2, s2, u2)
    spec = np.where((ca > 0) & (cb > 0), spec, 0.0) * (mistake != "no_specular")
    spec = spec * {"spec_times_pi": np.pi, "spec_over_pi": 1 / np.pi}.get(mistake, 1.0)
    if mistake == "spec_times_ca":
        spec = spec * np.maximum(ca, 0)
    diff = ca if mistake == "unclamped_diffuse" else np.maximum(ca, 0)
    return combine_material(mat, diff, spec, mistake)


# A lookup that misses the texel centres: u = c and a hard-coded size are one mistake with one
# fix (the probe's tables cannot always tell them apart).
TEXEL_HINT = ("your table lookup is off by up to half a texel: with GL_LINEAR, cosine c sits at "
              "u = (c (N - 1) + 0.5) / N, with N from u_t1_size or u_t2_size, the size of the "
              "table you are given (no hard-coded N; the probe's tables are {sizes}).")
SIZE_MIX_HINT = ("each table has its own size: u_t1 is looked up with u_t1_size, u_t2 with "
                 "u_t2_size (the probe's tables are {sizes}; T1 may arrive as a single row, "
                 "1 × N).")

SHADER_MISTAKES = {
    # the coordinate mistakes a shader can make too (swapping θ and δ is t1_lookup_swapped there)
    **{k: v for k, v in COORD_MISTAKES.items()
       if k not in ("unnormalised", "clamped", "theta_delta_swapped", "pairs_swapped", "v_first")},
    "unnormalised": "the interpolated normal is shorter than 1 between vertices: normalize(n).",
    "no_specular": "there is no highlight: add u_light_color * u_specular * T1 * T2.",
    "half_texel": TEXEL_HINT,
    **{k: TEXEL_HINT for k in _FIXED},
    "t1_uses_t2_size": SIZE_MIX_HINT,
    "t2_uses_t1_size": SIZE_MIX_HINT,
    "sizes_swapped": SIZE_MIX_HINT,
    "lookup_transposed": "the tables are looked up with their coordinates swapped: u_t1 takes "
                         "(cos θ, cos δ) as (s, t), u_t2 takes (cos α, cos β).",
    "t1_lookup_swapped": "u_t1 is looked up with its coordinates swapped: it takes (cos θ, cos δ) "
                         "as (s, t).",
    "t2_lookup_swapped": "u_t2 is looked up with its coordinates swapped: it takes (cos α, cos β) "
                         "as (s, t).",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
    "spec_times_ca": "your highlight is multiplied by cos α = n·l: in the π form T1·T2 is the "
                     "whole ratio L_o/L_i, with no extra cosine (that belongs to the modern f).",
    "spec_times_pi": "your highlight is π times too bright: T1·T2 already is the π form.",
    "spec_over_pi": "your highlight is π times too dark: T1·T2 already is the π form, with no "
                    "further 1/π.",
    "light_white": "the light's colour is missing: multiply by u_light_color (the probe's light is "
                   "coloured).",
    "light_diffuse_only": "only the diffuse term is multiplied by u_light_color; the highlight is "
                          "lit by the same light: u_light_color * (k_d ... + k_s T1 T2).",
    "light_specular_only": "only the highlight is multiplied by u_light_color; the diffuse term "
                           "is lit by the same light: u_light_color * (k_d max(n·l, 0) + ...).",
    "ambient_lit": "the ambient term is multiplied by u_light_color: k_a is added unlit, "
                   "L = k_a + L_i (...).",
    "kd_ks_swapped": "u_diffuse and u_specular are swapped: k_d multiplies max(n·l, 0), k_s the "
                     "tables' product.",
    "no_ks": "the highlight is not multiplied by u_specular (k_s; the probe's is not 1).",
}

# one channel of a colour used for all three (u_specular.r where u_specular is meant)
SHADER_MISTAKES.update({
    f"one_channel:{key}:{i}": f"u_{key} is a colour, but yours uses one of its channels "
                              f"(.{'rgb'[i]}) for all three: use the whole vec3."
    for key in ("ambient", "diffuse", "specular", "light_color") for i in range(3)})


# ---- the tables' modelled mistakes: hint -> the table that mistake gives, at a size -----------
def _t1_at(ci, cj, m, eta):
    """F(c_i) D(c_j) on any cosine grids, 0 where D's cosine is not positive."""
    f = brdf.fresnel_dielectric(np.clip(ci, 0, 1), eta)
    d = np.where(cj > 0, brdf.beckmann(np.clip(cj, 1e-12, 1), m), 0.0)
    return np.outer(f, d)


def _t2_at(ci, cj, m):
    return np.where((ci[:, None] > 0) & (cj[None, :] > 0),
                    brdf.t2(np.clip(ci, 1e-12, 1)[:, None], np.clip(cj, 1e-12, 1)[None, :], m), 0)


def _grids(size):
    """The wrong cosine grids students build: (hint, c)."""
    return [
        ("your table covers cosines in [-1, 1]; both axes here cover [0, 1], "
         "c = np.linspace(0, 1, size) (a negative cosine clamps to the edge texel, which is 0).",
         np.linspace(-1.0, 1.0, size)),
        ("your last entry is not for c = 1: the entries run from 0 to 1 inclusive, "
         "c = np.linspace(0, 1, size) (not endpoint=False or np.arange).",
         np.linspace(0.0, 1.0, size, endpoint=False)),
        ("your table is indexed by angle (np.cos(np.linspace(...))): it is indexed by the cosines "
         "themselves, c = np.linspace(0, 1, size).",
         [np.cos(np.linspace(np.pi / 2, 0, size)), np.cos(np.linspace(0, np.pi / 2, size))]),
    ]


@recorded
def t1_mistakes(m, eta):
    def models(size):
        c = grid(size)
        f, d = brdf.fresnel_dielectric(c, eta), brdf.beckmann(c, m)
        schlick = brdf.fresnel_schlick(c, ((eta - 1) / (eta + 1)) ** 2)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            bare = np.where(c > 0, np.exp(-(1 - c * c) / np.maximum(c * c, 1e-300) / (m * m)), 0)
        found = {
            "T1 is 1/π of F·D: that D/π is the modern normalisation; the paper's π form keeps "
            "D = exp(-tan²δ/m²)/(m² cos⁴δ) and puts the π in T2.": np.outer(f, d) / np.pi,
            "D is not normalised: D = exp(-tan²δ/m²) / (m² cos⁴δ), with the 1/(m² cos⁴δ) factor.":
                np.outer(f, bare),
            "D lacks the 1/cos⁴δ: D = exp(-tan²δ/m²) / (m² cos⁴δ).": np.outer(f, bare / m ** 2),
            "you used Schlick's approximation for F; this lesson asks for the exact Fresnel "
            "equations (unpolarised, index η).": np.outer(schlick, d),
            "F is not a constant: it is F(cos θ), the exact Fresnel reflectance at each entry's "
            "cos θ = c_i (yours looks like F at normal incidence everywhere).":
                np.outer(np.full(size, f[-1]), d),
            "your table is transposed: T1[i, j] is for cos θ = c_i (rows) and cos δ = c_j.":
                np.outer(f, d).T,
        }
        if eta != 1.5:
            found[f"your F ignores the eta argument: this table is for η = {eta:g}, yours looks "
                  "like η = 1.5."] = np.outer(brdf.fresnel_dielectric(c, 1.5), d)
        for hint, cs in _grids(size):
            found[hint] = [_t1_at(x, x, m, eta) for x in (cs if isinstance(cs, list) else [cs])]
        return found
    return models


@recorded
def t2_mistakes(m):
    def models(size):
        c = grid(size)
        g1 = brdf.smith_schlick_g1(c, m)
        t2 = brdf.t2(c[:, None], c[None, :], m)
        k = m * np.sqrt(2 / np.pi)
        edge = t2.copy()
        edge[:, 0] = g1 / (np.pi * k)              # the division-free form, not zeroed at cos β = 0
        found = {
            "T2 = G/(4 cos β) is the modern microfacet normalisation; the paper's π form is "
            "G/(π cos β) (and then T1 has no 1/π).": t2 * np.pi / 4,
            "T2 lacks the 1/π: T2 = G/(π cos β).": t2 * np.pi,
            "your table is transposed (or divided by cos α): T2[i, j] is G/(π c_j) for cos α = "
            "c_i (rows) and cos β = c_j.": t2.T,
            "T2 is G alone: divide by π cos β.": np.outer(g1, g1) * (c[None, :] > 0),
            "T2 must be 0 where cos β = 0 (entries [i, 0]): there G1(cos α)/(π (cos β (1 - k) "
            "+ k)) is G1(cos α)/(π k), not 0; with the edge at 0, a viewer below the horizon "
            "sees no highlight.": edge,
            "Smith–Schlick's k is m √(2/π), not m.": _t2_k(c, m, m),
        }
        for hint, cs in _grids(size):
            found[hint] = [_t2_at(x, x, m) for x in (cs if isinstance(cs, list) else [cs])]
        return found
    return models


def _t2_k(c, m, k):
    """T2 with Smith–Schlick's k replaced by ``k``."""
    g1 = lambda x: x / (x * (1 - k) + k)                 # noqa: E731
    t = g1(c)[:, None] / (np.pi * (c[None, :] * (1 - k) + k))
    t[0, :] = 0.0
    t[:, 0] = 0.0
    return t
