"""Lesson phong-table, the truth: the table, the texture coordinates and the shading in float64,
and the mistakes students make, each modelled so that a hint can name the one a wrong result
looks like. numpy only."""
from __future__ import annotations

import numpy as np

from playground.engine.camera import normalize


def table_truth(exponent, size):
    return np.maximum(np.linspace(-1.0, 1.0, size), 0.0) ** exponent


def cosine(n, l, v, model):
    """Phong r·v (r = 2(n·l)n − l) or Blinn n·h, for unit row vectors."""
    nl = np.sum(n * l, axis=-1)
    if model == "phong":
        return np.sum((2 * nl[..., None] * n - l) * v, axis=-1)
    return np.sum(n * normalize(l + v), axis=-1)


def texcoords_truth(n, l, v, model):
    return np.where(np.sum(n * l, axis=-1) > 0, cosine(n, l, v, model), -1.0)


def table_lookup(table, c):
    """What GL_LINEAR with texel-centre addressing returns for cosine c (texel i at c_i)."""
    size = len(table)
    x = np.clip((np.asarray(c) + 1) / 2 * (size - 1), 0, size - 1)
    return np.interp(x, np.arange(size), table)


def shade_truth(n, l, v, model, table, mat, mistake=None):
    n = np.asarray(n, dtype=np.float64)
    nn = n if mistake == "no_normalize" else normalize(n)
    if mistake == "light_reversed":
        l = -l
    nl = np.sum(nn * l, axis=-1)
    m = {"model_swapped": "blinn" if model == "phong" else "phong"}.get(mistake, model)
    c = cosine(nn, l, v, m)
    if mistake == "reflect_sign":
        c = -c
    if mistake == "h_unnormalized" and model == "blinn":
        c = np.sum(nn * (l + v), axis=-1)
    size = len(table)
    if mistake == "half_texel":                  # u = (c + 1) / 2, no texel-centre mapping
        c = np.clip(c * size / (size - 1), -1, 1)
    if mistake == "angle_index":                 # u = acos(c) / π
        u = np.arccos(np.clip(c, -1, 1)) / np.pi
        c = (u - 0.5) * 2 * size / (size - 1)
    spec = table_lookup(table, c) * (mistake != "no_specular")
    if mistake != "no_gate":
        spec = np.where(nl > 0, spec, 0.0)
    diff = nl if mistake == "unclamped_diffuse" else np.maximum(nl, 0)
    g = lambda k: np.asarray(mat[k], dtype=np.float64)   # noqa: E731
    return g("ambient") + g("light_color") * (g("diffuse") * diff[..., None]
                                              + g("specular") * spec[..., None])


SHADER_MISTAKES = {
    "no_specular": "there is no highlight: add u_light_color * u_specular * T(c), with T looked up "
                   "in u_table.",
    "no_normalize": "the interpolated normal is shorter than 1 between vertices: normalize(n) "
                    "before using it.",
    "light_reversed": "the light vector points the wrong way: l already points from the surface "
                      "towards the light.",
    "half_texel": "your lookup is off by half a texel: with GL_LINEAR, c = -1 sits at the centre "
                  "of texel 0, u = 0.5/N, and c = +1 at u = 1 - 0.5/N, so "
                  "u = (0.5 (c + 1)(N - 1) + 0.5) / N.",
    "no_gate": "there is a highlight where n·l <= 0: the light is below the horizon there, so "
               "the specular term must be 0.",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
    "reflect_sign": "the reflected vector has the wrong sign: GLSL's reflect(I, n) expects I "
                    "pointing towards the surface, so r = reflect(-l, n).",
    "model_swapped": "Phong and Blinn-Phong are swapped: u_model 0 is Phong (r·v), 1 is "
                     "Blinn-Phong (n·h).",
    "h_unnormalized": "the half vector is not normalised: h = normalize(l + v).",
    "angle_index": "you index the table by the angle (acos) instead of by the cosine itself.",
}


ANGLE_HINT = ("your table is indexed by the angle, but the texture coordinate is the cosine "
               "itself: entry i holds max(c_i, 0)^n at c_i = -1 + 2i/(N-1), not cos(θ_i)^n.")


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
    ]
    return found


def texcoord_mistakes(n, l, v, model) -> dict:
    """Hint -> the texture coordinates that mistake gives, for the same inputs."""
    other = "blinn" if model == "phong" else "phong"
    nl = np.sum(n * l, axis=-1)
    preds = {
        "the light vector points the wrong way: l already points towards the light.":
            texcoords_truth(n, -l, v, model),
        f"you computed the {other} cosine where {model} was asked (model argument).":
            texcoords_truth(n, l, v, other),
        "where n·l <= 0 the coordinate must be -1 (the table's zero end); yours lets the "
        "highlight leak over the horizon.": cosine(n, l, v, model),
        "the reflected vector has the wrong sign: r = 2(n·l)n - l.":
            np.where(nl > 0, -cosine(n, l, v, model), -1.0),
        "the half vector is not normalised: h = (l + v) / |l + v|.":
            np.where(nl > 0, np.sum(n * (l + v), axis=-1), -1.0),
    }
    return preds
