"""Lesson phong-table, the truth: the table, the texture coordinates and the shading in float64,
and the mistakes students make, each modelled so that a hint can name the one a wrong result
looks like. numpy only.

A hint names a mistake only when its model explains the student's result within a stated bound
and clearly better than any other model (``playground.checking.diagnosis.name_mistake``); otherwise the check gives the
numbers and the inputs that produced them.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import recorded
from playground.checking.diagnosis import combine_material
from playground.engine.camera import normalize


# ---- the table --------------------------------------------------------------------------------
@recorded
def table_truth(exponent, size):
    return np.maximum(np.linspace(-1.0, 1.0, size), 0.0) ** exponent


def _srgb_encode(x):
    x = np.clip(x, 0.0, None)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def _srgb_decode(x):
    x = np.clip(x, 0.0, None)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


ANGLE_HINT = ("your table is indexed by the angle, but the texture coordinate is the cosine "
              "itself: entry i holds max(c_i, 0)^n at c_i = -1 + 2i/(N-1), not cos(θ_i)^n.")
GAMMA_HINT = ("your table is gamma-encoded (sRGB or ^(1/2.2)), so it falls off like "
              "cos^{fit}: a table holds linear values, max(c, 0)^n itself; sRGB belongs only "
              "where 8-bit images are written.")
DECODE_HINT = ("your table is gamma-decoded (sRGB to linear, or ^2.2), so it falls off like "
               "cos^{fit}: the lobe max(c, 0)^n already is linear; store it as it is.")


@recorded(missing=list)
def table_mistakes(exponent, size, truth):
    """(hint, candidate tables) for the whole-table mistakes students make."""
    cosines = [np.cos(np.linspace(a, b, size))
               for a, b in ((0, np.pi), (np.pi, 0), (0, np.pi / 2), (np.pi / 2, 0))]
    found = [(ANGLE_HINT, [np.maximum(x, 0) ** exponent for x in cosines])]
    if float(exponent).is_integer():     # cos(θ)^n without the clamp is only real for whole n
        found.append((ANGLE_HINT + " Clamp with max(c, 0) before the power, too: entries for "
                      "negative cosines must be 0.", [x ** exponent for x in cosines[:2]]))
    found += [
        ("your table runs backwards: entry 0 is for c = -1, the last for c = +1.", [truth[::-1]]),
        ("your sample positions are texel centres; here entry i is for c_i = -1 + 2i/(N-1) "
         "exactly (np.linspace(-1, 1, N)).",
         [np.maximum(-1 + (2 * np.arange(size) + 1) / size, 0) ** exponent]),
        ("your last entry is not for c = +1: the entries run from c = -1 to c = +1 inclusive, "
         "c_i = -1 + 2i/(N-1) (np.linspace(-1, 1, N), not endpoint=False or np.arange).",
         [np.maximum(np.linspace(-1.0, 1.0, size, endpoint=False), 0) ** exponent]),
        ("your table covers c in [0, 1] only: it covers [-1, 1], entry i is for "
         "c_i = -1 + 2i/(N-1), and the first half (c < 0) is 0.",
         [np.linspace(0.0, 1.0, size) ** exponent]),
        (GAMMA_HINT.format(fit=f"{exponent / 2.2:.3g}"),
         [_srgb_encode(truth), truth ** (1 / 2.2), truth ** (1 / 2.4)]),
        (DECODE_HINT.format(fit=f"{exponent * 2.2:.3g}"),
         [_srgb_decode(truth), truth ** 2.2, truth ** 2.4]),
    ]
    return found


# ---- texture coordinates ----------------------------------------------------------------------
def _cosine(n, l, v, model):
    """Phong r·v (r = 2(n·l)n − l) or Blinn n·h, for unit row vectors."""
    nl = np.sum(n * l, axis=-1)
    if model == "phong":
        return np.sum((2 * nl[..., None] * n - l) * v, axis=-1)
    return np.sum(n * normalize(l + v), axis=-1)


@recorded
def texcoords_truth(n, l, v, model):
    return np.where(np.sum(n * l, axis=-1) > 0, _cosine(n, l, v, model), -1.0)


@recorded(missing=dict)
def texcoord_mistakes(n, l, v, model) -> dict:
    """Hint -> the texture coordinates that mistake gives, for the same inputs."""
    other = "blinn" if model == "phong" else "phong"
    nl = np.sum(n * l, axis=-1)
    c = _cosine(n, l, v, model)
    truth = np.where(nl > 0, c, -1.0)
    v0 = np.broadcast_to(np.asarray(v)[:1], np.shape(v))
    vz = np.broadcast_to([0.0, 0.0, 1.0], np.shape(v))
    return {
        "the light vector points the wrong way: l already points towards the light.":
            texcoords_truth(n, -l, v, model),
        f"you computed the {other} cosine where {model} was asked (model argument).":
            texcoords_truth(n, l, v, other),
        "your coordinate has a value where n·l <= 0: there it must be -1 (the table's zero "
        "end), or the highlight leaks over the horizon.": c,
        "where n·l <= 0 the coordinate must be -1, the table's zero end; yours is 0 there, "
        "which the 1999 path interpolates towards the lit vertices.": np.where(nl > 0, c, 0.0),
        "your gate uses n·v; the highlight's horizon is the light's: -1 where n·l <= 0.":
            np.where(np.sum(n * v, axis=-1) > 0, c, -1.0),
        "the reflected vector has the wrong sign: r = 2(n·l)n - l.": np.where(nl > 0, -c, -1.0),
        "the half vector is not normalised: h = (l + v) / |l + v|.":
            np.where(nl > 0, np.sum(n * (l + v), axis=-1), -1.0),
        "your coordinates are mapped into [0, 1] ((c + 1)/2): return the cosine c itself, in "
        "[-1, 1]; the texture matrix maps it onto the table.": (truth + 1) / 2,
        "your cosines are clamped to [0, 1]: return them as they are, in [-1, 1] (the table "
        "is 0 for c < 0; clamped values interpolate differently across a triangle).":
            np.where(nl > 0, np.clip(c, 0, 1), -1.0),
        "you use one view direction for every vertex (view_dirs[0]?): each vertex has its own "
        "v, a row of view_dirs.": texcoords_truth(n, l, v0, model),
        "you assume v = (0, 0, 1): use view_dirs, the direction to the viewer at each vertex.":
            texcoords_truth(n, l, vz, model),
    }


# ---- the shader --------------------------------------------------------------------------------
def _texel_u(c, size):
    """The texture coordinate that puts cosine c on its texel's centre in an N-entry table."""
    return (0.5 * (np.asarray(c) + 1) * (size - 1) + 0.5) / size


def _lookup_u(table, u):
    """What GL_LINEAR with GL_CLAMP_TO_EDGE returns at texture coordinate u (texel i's centre
    is at u = (i + 0.5)/N)."""
    size = len(table)
    x = np.clip(np.asarray(u) * size - 0.5, 0, size - 1)
    return np.interp(x, np.arange(size), table)


def _table_lookup(table, c):
    """The table at cosine c, looked up as the lesson asks (texel centres)."""
    return _lookup_u(table, _texel_u(c, len(table)))


@recorded
def shade_truth(n, l, v, model, table, mat, mistake=None):
    """L = k_a + L_light (k_d max(n·l, 0) + k_s T(c)), T looked up in ``table`` as GL does; with
    ``mistake``, what a shader with that mistake returns (the names of SHADER_MISTAKES)."""
    n = np.asarray(n, dtype=np.float64)
    nn = n if mistake == "no_normalize" else normalize(n)
    if mistake == "light_reversed":
        l = -l
    nl = np.sum(nn * l, axis=-1)
    m = {"model_swapped": "blinn" if model == "phong" else "phong"}.get(mistake, model)
    c = _cosine(nn, l, v, m)
    if mistake == "reflect_sign" and m == "phong":
        c = -c
    if mistake == "h_unnormalized" and model == "blinn":
        c = np.sum(nn * (l + v), axis=-1)
    size = len(table)
    u = {"half_texel": lambda: (c + 1) / 2,               # no texel-centre mapping
         "angle_index": lambda: np.arccos(np.clip(c, -1, 1)) / np.pi,
         "no_remap": lambda: c,                           # the cosine used as u
         "size_256": lambda: _texel_u(c, 256),            # a hard-coded table size
         "size_1024": lambda: _texel_u(c, 1024),
         }.get(mistake, lambda: _texel_u(c, size))()
    spec = _lookup_u(table, u) * (mistake != "no_specular")
    if mistake == "double_exponent":
        spec = spec ** float(mat["exponent"])
    if mistake == "spec_times_nl":
        spec = spec * np.maximum(nl, 0)
    if mistake == "gate_nv":
        spec = np.where(np.sum(nn * v, axis=-1) > 0, spec, 0.0)
    elif mistake != "no_gate":
        spec = np.where(nl > 0, spec, 0.0)
    diff = nl if mistake == "unclamped_diffuse" else np.maximum(nl, 0)
    return combine_material(mat, diff, spec, mistake)


# A lookup that misses the texel centres by a fraction of a texel: u = (c + 1)/2 and a
# hard-coded N are one mistake with one fix (the probe's tables cannot tell them apart).
TEXEL_HINT = ("your lookup is off by up to half a texel: with GL_LINEAR, c = -1 sits at the "
              "centre of texel 0, u = 0.5/N, and c = +1 at u = 1 - 0.5/N, so "
              "u = (0.5 (c + 1)(N - 1) + 0.5) / N with N = u_table_size, the size of the table "
              "you are given (the probe's has {size} entries: no hard-coded N).")

SHADER_MISTAKES = {
    "no_specular": "there is no highlight: add u_light_color * u_specular * T(c), with T looked up "
                   "in u_table.",
    "no_normalize": "the interpolated normal is shorter than 1 between vertices: normalize(n) "
                    "before using it.",
    "light_reversed": "the light vector points the wrong way: l already points from the surface "
                      "towards the light.",
    "half_texel": TEXEL_HINT,
    "size_256": TEXEL_HINT,
    "size_1024": TEXEL_HINT,
    "no_remap": "you look the table up at u = c: the table covers c in [-1, 1] over u in "
                "[0, 1], so u = (0.5 (c + 1)(N - 1) + 0.5) / N.",
    "no_gate": "there is a highlight where n·l <= 0: the light is below the horizon there, so "
               "the specular term must be 0.",
    "gate_nv": "your highlight is gated by n·v; the horizon that matters is the light's: no "
               "highlight where n·l <= 0.",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
    "reflect_sign": "the reflected vector has the wrong sign: GLSL's reflect(I, n) expects I "
                    "pointing towards the surface, so r = reflect(-l, n).",
    "model_swapped": "Phong and Blinn-Phong are swapped: u_model 0 is Phong (r·v), 1 is "
                     "Blinn-Phong (n·h).",
    "h_unnormalized": "the half vector is not normalised: h = normalize(l + v).",
    "angle_index": "you index the table by the angle (acos) instead of by the cosine itself.",
    "double_exponent": "the table already holds max(c, 0)^n: raising its value to u_exponent "
                       "again applies the exponent twice.",
    "spec_times_nl": "your highlight is multiplied by n·l: the lesson's model adds "
                     "k_s T(c) unweighted, L = k_a + L_light (k_d max(n·l, 0) + k_s T(c)).",
    "light_white": "the light's colour is missing: multiply by u_light_color (the probe's "
                   "light is coloured and brighter than 1).",
    "light_diffuse_only": "only the diffuse term is multiplied by u_light_color; the highlight "
                          "is lit by the same light: u_light_color * (k_d ... + k_s T(c)).",
    "light_specular_only": "only the highlight is multiplied by u_light_color; the diffuse term "
                           "is lit by the same light: u_light_color * (k_d max(n·l, 0) + ...).",
    "ambient_lit": "the ambient term is multiplied by u_light_color: k_a is added unlit, "
                   "L = k_a + L_light (...).",
    "kd_ks_swapped": "u_diffuse and u_specular are swapped: k_d multiplies max(n·l, 0), k_s the "
                     "table.",
    "no_ks": "the highlight is not multiplied by u_specular (k_s).",
}

# one channel of a colour used for all three (u_specular.r where u_specular is meant)
SHADER_MISTAKES.update({
    f"one_channel:{key}:{i}": f"u_{key} is a colour, but yours uses one of its channels "
                              f"(.{'rgb'[i]}) for all three: use the whole vec3."
    for key in ("ambient", "diffuse", "specular", "light_color") for i in range(3)})
