"""Lesson refraction, the truth: the transmitted direction, the Fresnel reflectance and the
single-interface shading in float64, the scenes' environment map, and the mistakes students
make, each modelled so that a hint can name the one a wrong result looks like. No GL.

Directions point away from the surface: ``v`` towards the viewer, ``t`` into the far side;
``eta`` = n_far / n_near (1.5 for glass seen from air, 1/1.33 for water seen from below), which
is ``brdf.fresnel_dielectric``'s ``eta`` and the inverse of GLSL's ``refract()``'s.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import recorded
from playground.engine.camera import normalize
from playground.optics import brdf


def _refract(v, n, eta):
    return brdf.refract(-np.asarray(v, float), np.asarray(n, float), 1.0 / np.asarray(eta, float))


def _reflect(v, n):
    return 2 * np.sum(n * v, -1, keepdims=True) * n - v


@recorded
def refract_truth(v, n, eta):
    """(K, 3): t for each row, the zero vector under total internal reflection."""
    return _refract(v, n, eta)


@recorded(missing=dict)
def refract_mistakes(v, n, eta) -> dict:
    """Hint -> what refract_dir() returns with that mistake, for the same rows."""
    t = _refract(v, n, eta)
    tir = ~np.any(t != 0, axis=-1, keepdims=True)
    return {
        "your eta is inverted: refract_dir's eta is n_far / n_near (1.5 from air into glass); "
        "GLSL's refract(I, N, eta) takes the inverse, n_near / n_far.": _refract(v, n, 1 / eta),
        "your t points back out of the surface: it points away from the surface into the far "
        "side, -v/η + (c/η - sqrt(k)) n.": -t,
        "under total internal reflection (k < 0) return vec3(0.0), not the reflected "
        "direction: the caller decides what to look up.": np.where(tir, _reflect(v, n), t),
        "you pass v where GLSL's refract() wants the incident direction, which travels towards "
        "the surface: refract(-v, n, 1.0 / eta).":
            brdf.refract(np.asarray(v, float), n, 1.0 / np.asarray(eta, float)),
        "your normal is on the wrong side: n is on v's side (n·v >= 0); GLSL's refract() wants "
        "it against the incident direction, which -v is.":
            brdf.refract(-np.asarray(v, float), -np.asarray(n, float), 1.0 / np.asarray(eta, float)),
    }


@recorded
def fresnel_truth(c, eta):
    """(K,): the exact unpolarised reflectance; 1 under total internal reflection."""
    return brdf.fresnel_dielectric(c, eta)


@recorded(missing=dict)
def fresnel_mistakes(c, eta) -> dict:
    rs, rp = brdf.fresnel_dielectric_sp(c, eta)
    f0 = ((eta - 1) / (eta + 1)) ** 2
    exact = brdf.fresnel_dielectric(c, eta)
    tir = (1 - (1 - c * c) / (eta * eta)) <= 0
    return {
        "your F is Schlick's approximation; the lesson asks for the exact (R_s + R_p)/2, which "
        "also knows total internal reflection (Schlick does not).": brdf.fresnel_schlick(c, f0),
        "your F is one polarisation only: unpolarised light is the mean (R_s + R_p)/2.": [rs, rp],
        "your eta is inverted: fresnel's eta is n_far / n_near, as refract_dir's.":
            brdf.fresnel_dielectric(c, 1 / eta),
        "under total internal reflection F is 1 (everything is reflected); yours is 0 there.":
            np.where(tir, 0.0, exact),
    }


# ---- the shader ----------------------------------------------------------------------------------
# shade() builds on the student's own refract_dir() and fresnel(), so its check composes what
# those returned (checks.py: shade_given) and these hints name what shade() itself does wrong.
SHADER_MISTAKES = {
    "no_fresnel": "there is no reflection: weight the reflection by F and the refraction by "
                  "1 - F, L = F·L(r) + (1 - F)·L(t).",
    "weights_swapped": "F and 1 - F are swapped: F weights the reflected direction r, 1 - F the "
                       "transmitted t.",
    "additive": "the refraction is not weighted by 1 - F: what is reflected does not also pass "
                "through, L = F·L(r) + (1 - F)·L(t).",
    "reflection_only": "there is no refraction: add (1 - F)·L(t).",
    "transmission_only": "there is no reflection: add F·L(r) with r = reflect(-v, n).",
    "eta_inverted": "shade() refracts with 1/u_eta: u_eta already is n_far / n_near, the eta "
                    "refract_dir() and fresnel() take.",
    "t_sign": "the refracted lookup uses -t: t already points away from the surface into the "
              "far side, the direction to look along.",
    "reflect_sign": "the reflected vector has the wrong sign: r = reflect(-v, n) = 2(n·v)n - v.",
}


# ---- the scenes' environment ---------------------------------------------------------------------
@recorded
def environment_cube(res):
    """The scenes' environment (``environment.soft_sun_environment``) as a cube map (res², 2 × 2
    sub-samples per texel, float32)."""
    from playground.engine.cache import environment_map
    from playground.optics import environment
    return environment_map("cube", environment.soft_sun_environment, int(res), samples=2)
