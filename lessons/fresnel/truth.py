"""Lesson fresnel, the truth: the Fresnel tables, the blend factors, the shading and the
environment maps in float64, and the mistakes students make, each modelled so that a hint can
name the one a wrong result looks like. No GL.

A hint names a mistake only when its model explains the student's result within a stated bound
and clearly better than any other model (``playground.checking.diagnosis.name_mistake``);
otherwise the check gives the numbers and the inputs that produced them.
"""
from __future__ import annotations

import hashlib

import numpy as np

from playground.checking.answers import recorded
from playground.engine.camera import normalize
from playground.optics import brdf

from .calls import GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_SRC_ALPHA


def _cosines(size, endpoint=True):
    return np.linspace(0.0, 1.0, int(size), endpoint=endpoint)


# ---- the tables ----------------------------------------------------------------------------------
@recorded
def dielectric_truth(eta, size):
    """F(c_i), c_i = i/(N − 1): light from outside (index 1) onto a dielectric of index eta."""
    return brdf.fresnel_dielectric(_cosines(size), eta)


@recorded
def conductor_truth(n, k, size):
    """(N, 3): per RGB channel, F(c_i) of a conductor with complex index n + ik."""
    return brdf.fresnel_conductor(_cosines(size), np.asarray(n, float), np.asarray(k, float))


def _srgb_encode(x):
    x = np.clip(x, 0.0, None)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def _conductor_sp(c, n, k):
    """(R_s, R_p) of a conductor, (N, 3) each."""
    c = np.clip(np.asarray(c, float), 1e-150, 1.0)[:, None]
    eta = np.asarray(n, float) + 1j * np.asarray(k, float)
    ct = np.sqrt(1.0 - (1.0 - c * c) / (eta * eta))
    return (np.abs((c - eta * ct) / (c + eta * ct)) ** 2,
            np.abs((eta * c - ct) / (eta * c + ct)) ** 2)


def _sampling_mistakes(fn, size):
    """The table evaluated at the wrong cosines: (hint, candidates) pairs, for any F(c)."""
    theta = np.linspace(0.0, np.pi / 2, size)
    return [
        (SAMPLING_HINTS["angle"], [fn(np.cos(theta)), fn(np.cos(theta[::-1]))]),
        (SAMPLING_HINTS["reversed"], [fn(_cosines(size))[::-1]]),
        (SAMPLING_HINTS["endpoint"], [fn(_cosines(size, endpoint=False))]),
        (SAMPLING_HINTS["centres"], [fn((np.arange(size) + 0.5) / size)]),
        (SAMPLING_HINTS["signed"], [fn(np.abs(np.linspace(-1.0, 1.0, size)))]),
    ]


SAMPLING_HINTS = {
    "angle": "your table is indexed by the angle, but the texture coordinate is the cosine "
             "itself: entry i holds F(c_i) at c_i = i/(N-1), not F(cos θ_i) at evenly spaced θ_i.",
    "reversed": "your table runs backwards: entry 0 is for c = 0 (grazing, F = 1), the last for "
                "c = 1 (head-on).",
    "endpoint": "your last entry is not for c = 1: the entries run from c = 0 to c = 1 "
                "inclusive, c_i = i/(N-1) (numpy.linspace(0, 1, N), not endpoint=False).",
    "centres": "your sample positions are texel centres; here entry i is for c_i = i/(N-1) "
               "exactly (numpy.linspace(0, 1, N)): the shader puts the texel centres on them.",
    "signed": "your table covers c in [-1, 1]; this one covers [0, 1] only (n·v of a visible "
              "surface), c_i = i/(N-1).",
}
SRGB_HINT = ("your table is gamma-encoded (sRGB): a table holds linear reflectances; sRGB "
             "belongs only where 8-bit images are written.")


@recorded(missing=list)
def dielectric_mistakes(eta, size):
    """(hint, candidate tables) for the whole-table mistakes students make."""
    c = _cosines(size)
    f = brdf.fresnel_dielectric(c, eta)
    f0 = ((eta - 1) / (eta + 1)) ** 2
    rs, rp = brdf.fresnel_dielectric_sp(c, eta)
    return [
        ("you used 1/η: that is light arriving from inside the glass, with total internal "
         "reflection past the critical angle; here light comes from outside (index 1) onto "
         f"index η = {eta:g}.", [brdf.fresnel_dielectric(c, 1 / eta)]),
        ("your table is Schlick's approximation F0 + (1 - F0)(1 - c)^5; the lesson asks for the "
         "exact unpolarised Fresnel reflectance (R_s + R_p)/2 (Schlick is the benchmark's cheap "
         "alternative).", [brdf.fresnel_schlick(c, f0)]),
        ("your table is one polarisation only: unpolarised light is the mean (R_s + R_p)/2.",
         [rs, rp]),
        ("your table holds the transmitted part 1 - F; the mirror term is weighted by the "
         "reflected part F.", [1 - f]),
        ("your table is F0 = ((η - 1)/(η + 1))² at every angle: F rises to 1 towards grazing "
         "incidence (c = 0).", [np.full(size, f0)]),
        (SRGB_HINT, [_srgb_encode(f)]),
    ] + _sampling_mistakes(lambda x: brdf.fresnel_dielectric(x, eta), size)


@recorded(missing=list)
def conductor_mistakes(n, k, size):
    """(hint, candidate tables (N, 3)) for the whole-table mistakes students make."""
    n, k = np.asarray(n, float), np.asarray(k, float)
    c = _cosines(size)
    f = brdf.fresnel_conductor(c, n, k)
    f0 = ((n - 1) ** 2 + k ** 2) / ((n + 1) ** 2 + k ** 2)
    rs, rp = _conductor_sp(c, n, k)
    grey = brdf.fresnel_conductor(c, n.mean(), k.mean())[:, None] * np.ones(3)
    return [
        ("your table ignores k, the extinction coefficient: a metal's index is complex, "
         "n + ik, and k is what makes it reflect so much.",
         [np.stack([brdf.fresnel_dielectric(c, x) for x in n], -1)]),
        ("your table is Schlick's approximation with F0 = ((n-1)² + k²)/((n+1)² + k²); the lesson "
         "asks for the exact conductor Fresnel reflectance.",
         [brdf.fresnel_schlick(c[:, None], f0)]),
        ("n and k are swapped: the index is n + ik with n the real part (the first argument).",
         [brdf.fresnel_conductor(c, k, n)]),
        ("your channels are in the wrong order: n[0], k[0] are red, n[2], k[2] blue.",
         [f[:, ::-1]]),
        ("your table is grey: each RGB channel has its own n and k.", [grey]),
        ("your table is one polarisation only: unpolarised light is the mean (R_s + R_p)/2.",
         [rs, rp]),
        (SRGB_HINT, [_srgb_encode(f)]),
    ] + _sampling_mistakes(lambda x: brdf.fresnel_conductor(x, n, k), size)


# ---- the blend factors of the 1999 passes ---------------------------------------------------------
@recorded
def blend_truth(variant):
    """glBlendFunc (src, dst) of the mirror pass, whose fragment is (Lm, F), over the diffuse
    pass: F·Lm + Ld, or F·Lm + (1 − F)·Ld."""
    return (GL_SRC_ALPHA, GL_ONE if variant == "add" else GL_ONE_MINUS_SRC_ALPHA)


# ---- the shader ----------------------------------------------------------------------------------
# The probe's environment, the same functions as probe_env.glsl: smooth, different in every
# channel and odd in every axis, so that a lookup along −r, v or n instead of r shows, and the
# irradiance distinct from the radiance, so that one in place of the other shows.
def _probe_radiance(r):
    x, y, z = np.moveaxis(np.asarray(r, float), -1, 0)
    return np.stack([1.2 + 0.8 * x + 0.3 * y * z, 0.9 + 0.6 * y - 0.2 * x * x,
                     0.7 + 0.5 * z + 0.25 * x * y], -1)


def _probe_irradiance(n):
    x, y, z = np.moveaxis(np.asarray(n, float), -1, 0)
    return np.stack([0.5 + 0.3 * y, 0.4 + 0.2 * x, 0.6 - 0.25 * z], -1)


def _lookup_u(table, u):
    """The (N, 3) table at texture coordinate u as GL_LINEAR, GL_CLAMP_TO_EDGE reads it."""
    x = np.clip(np.asarray(u) * len(table) - 0.5, 0, len(table) - 1)
    return np.stack([np.interp(x, np.arange(len(table)), table[:, i]) for i in range(3)], -1)


@recorded
def shade_truth(n, v, table, diffuse, variant, mistake=None):
    """What shade(n, v) returns in the probe (its analytic environment), (K, 3); with
    ``mistake``, what a shader with that mistake returns (the names of SHADER_MISTAKES)."""
    n = np.asarray(n, float)
    table = np.asarray(table, float)
    nn = n if mistake == "no_normalize" else normalize(n)
    c = np.sum(nn * v, -1)
    if mistake == "abs_cosine":
        c = np.abs(c)
    size = len(table)
    u = {"no_centres": lambda: np.clip(c, 0, 1),
         "size_256": lambda: (np.clip(c, 0, 1) * 255 + 0.5) / 256, "reversed": lambda: 1 - np.clip(c, 0, 1),
         "angle": lambda: np.arccos(np.clip(c, 0, 1)) / (np.pi / 2)}.get(
        mistake, lambda: (np.clip(c, 0, 1) * (size - 1) + 0.5) / size)()
    f = _lookup_u(table, u)
    if mistake == "one_channel":
        f = f[:, :1] * np.ones(3)
    if mistake == "f_squared":
        f = f * f
    if mistake == "f_squared_mirror":               # F·F·Lm, the diffuse weight left as it was
        lm_weight = f * f
    r = 2 * np.sum(nn * v, -1, keepdims=True) * nn - v
    seen = {"reflect_sign": -r, "no_reflect": v, "normal_lookup": nn}.get(mistake, r)
    lm = _probe_radiance(seen)
    irr = _probe_irradiance(r if mistake == "irradiance_of_r" else nn)
    if mistake == "radiance_for_diffuse":
        irr = _probe_radiance(nn)
    ld = irr * (1.0 if mistake == "no_kd" else np.asarray(diffuse, float))
    blend = (variant == "blend") != (mistake == "variants_swapped")
    blend = {"always_add": False, "always_blend": True}.get(mistake, blend)
    if mistake == "f_squared_mirror":
        return lm_weight * lm + ((1 - f) * ld if blend else ld)
    if mistake == "f_on_both":
        return f * (lm + ld)
    if mistake == "weights_swapped":
        return (1 - f) * lm + (f * ld if blend else ld)
    return f * lm + ((1 - f) * ld if blend else ld)


SHADER_MISTAKES = {
    "no_normalize": "the interpolated normal is shorter than 1 between vertices: normalize(n) "
                    "before using it.",
    "abs_cosine": "your F uses |n·v|: where n·v < 0 (a silhouette's interpolated normals) clamp "
                  "the cosine to 0 (grazing, F = 1).",
    "no_centres": "your lookup is off by up to half a texel: c = 0 sits at the centre of texel 0, "
                  "u = 0.5/N, and c = 1 at u = 1 - 0.5/N, so u = (c (N - 1) + 0.5)/N with "
                  "N = u_fresnel_size, the size of the table you are given (no hard-coded N).",
    "size_256": "your lookup is off by a fraction of a texel: u = (c (N - 1) + 0.5)/N with "
                "N = u_fresnel_size, the size of the table you are given (the probe's is not 256: "
                "no hard-coded N).",
    "reversed": "your lookup runs backwards: entry 0 of u_fresnel is for c = 0 (grazing).",
    "angle": "you index the table by the angle (acos) instead of by the cosine n·v itself.",
    "one_channel": "your F is one channel (.r) for all three: a metal's F is coloured, use .rgb.",
    "f_squared": "F is applied twice: the table already holds the reflectance.",
    "f_squared_mirror": "F is applied twice: the table already holds the reflectance.",
    "reflect_sign": "the reflected vector has the wrong sign: GLSL's reflect(I, n) wants I "
                    "towards the surface, so r = reflect(-v, n).",
    "no_reflect": "the mirror term looks up the environment along v: look it up along the "
                  "reflected direction r = reflect(-v, n).",
    "normal_lookup": "the mirror term looks up the environment along n: look it up along the "
                     "reflected direction r = reflect(-v, n).",
    "irradiance_of_r": "the diffuse term looks up the irradiance along r: diffuse light depends "
                       "on the normal only, env_irradiance(n).",
    "radiance_for_diffuse": "the diffuse term uses env_radiance(n), the light from one "
                            "direction: use env_irradiance(n), the light from the hemisphere.",
    "no_kd": "the diffuse term is not multiplied by u_diffuse (k_d): Ld = k_d · env_irradiance(n).",
    "variants_swapped": "the two variants are swapped: u_variant 0 is L = F·Lm + Ld, 1 is "
                        "L = F·Lm + (1 - F)·Ld.",
    "always_add": "you ignore u_variant and always add: with u_variant 1 the diffuse term is "
                  "weighted by 1 - F, L = F·Lm + (1 - F)·Ld.",
    "always_blend": "you ignore u_variant and always weight the diffuse term by 1 - F: with "
                    "u_variant 0 it is added unweighted, L = F·Lm + Ld.",
    "f_on_both": "F weights the diffuse term too: only the mirror term is F·Lm.",
    "weights_swapped": "F and 1 - F are swapped: the mirror term is F·Lm, the weight of the "
                       "diffuse term (u_variant 1) is 1 - F.",
}


# ---- the scenes' environment ---------------------------------------------------------------------
@recorded
def environment_cubes(res, irradiance_res):
    """The scenes' environment (``environment.soft_sun_environment``) as a cube map (res², 2 × 2
    sub-samples per texel, float32) and its irradiance over π (irradiance_res²,
    ``mapbuild.irradiance``)."""
    from playground.engine.cache import cached, code_digest, environment_map
    from playground.optics import environment, mapbuild
    radiance = environment_map("cube", environment.soft_sun_environment, int(res), samples=2)
    # kept beside the radiance it is made from, keyed by its texels
    key = {"radiance": hashlib.sha256(radiance.tobytes()).hexdigest(), "res": int(irradiance_res),
           "code": code_digest(mapbuild)}
    return radiance, cached("irradiance-map", key,
                            lambda: mapbuild.irradiance(radiance, int(irradiance_res)))
