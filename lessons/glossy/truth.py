"""Lesson glossy, the truth: the normalised Phong lobe, its sampling and mip level in float64,
the brute-force prefiltered maps (``playground.optics.prefilter``), the scenes' source map and
Fresnel table, and the mistakes students make, each modelled so that a hint can name the one a
wrong result looks like. No GL.
"""
from __future__ import annotations

import hashlib

import numpy as np

from playground.checking.answers import recorded
from playground.engine.cache import cached, environment_map
from playground.optics import brdf, environment
from playground.optics import prefilter as pf

def _environment(name):
    """The playground's environments by name: "soft_sun" (the scenes'), "default" (the probe's,
    with its small, sharp sun)."""
    return {"soft_sun": environment.soft_sun_environment,
            "default": environment.default_environment}[name]


@recorded
def source_map(name, res):
    """The source paraboloid (2, res, res, 3) of environment ``name``, box-filtered (2 × 2
    sub-samples a texel), float32, guard band included; read-only, kept on disk
    (:func:`playground.engine.cache.environment_map`)."""
    return environment_map("paraboloid", _environment(name), int(res), samples=2)


@recorded
def fresnel_table(eta, size):
    """F(c) of the dielectric at c_i = i/(size − 1): the table fresnel_table() reads."""
    return brdf.fresnel_dielectric(np.linspace(0.0, 1.0, int(size)), float(eta)).astype(np.float32)


# ---- the lobe, its samples and their mip level ---------------------------------------------------
def _lobe(c, n):
    return pf.phong_lobe(c, n)


@recorded
def lobe_truth(c, n):
    return _lobe(c, n)


@recorded(missing=dict)
def lobe_mistakes(c, n) -> dict:
    cp = np.maximum(c, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        raw = np.where(cp > 0, cp ** n, 0.0)
    return {
        "your lobe is not normalised: a lobe that gathers light must integrate to 1 over the "
        "sphere, (n + 1)/(2π) · cos^n.": [raw, raw / np.pi, raw / (2 * np.pi)],
        "your normalisation is (n + 2)/(2π), Blinn's for a lobe weighted by cos θ again; this "
        "lobe is not, (n + 1)/(2π).": (n + 2) / (2 * np.pi) * raw,
        "your lobe is negative behind its axis: max(c, 0)^n, 0 where c <= 0.":
            (n + 1) / (2 * np.pi) * np.sign(c) * np.abs(c) ** n,
        "the exponent is off by one: (n + 1)/(2π) · cos^n.":
            [(n + 1) / (2 * np.pi) * np.where(cp > 0, cp ** (n + 1), 0.0),
             n / (2 * np.pi) * np.where(cp > 0, cp ** np.maximum(n - 1, 0), 0.0)],
    }


def _sample(u, n, p=None):
    p = n + 1 if p is None else p
    c = u[:, 0] ** (1.0 / p)
    s = np.sqrt(np.maximum(1 - c * c, 0.0))
    phi = 2 * np.pi * u[:, 1]
    return np.stack([s * np.cos(phi), s * np.sin(phi), c], -1)


@recorded
def sample_truth(u, n):
    return _sample(u, n)


@recorded(missing=dict)
def sample_mistakes(u, n) -> dict:
    half = _sample(u, n)            # Blinn's half-vector density taken for the lobe's own
    c = half[:, 2]
    tilt = np.stack([2 * c * half[:, 0], 2 * c * half[:, 1], 2 * c * c - 1], -1)
    uni = np.stack([u[:, 0], u[:, 1]], -1)
    return {
        "your cos θ is u.x^(1/n): the lobe's density is (n + 1)/(2π) cos^n, whose cumulative "
        "distribution gives cos θ = u.x^(1/(n + 1)).": _sample(u, n, np.maximum(n, 1e-6)),
        "your directions are spread uniformly (cos θ = u.x), not with the lobe's density, "
        "cos θ = u.x^(1/(n + 1)).": _sample(uni, n, 1.0),
        "sin θ and cos θ are swapped: the lobe's axis is +z, so z = cos θ.":
            _sample(u, n)[:, [2, 1, 0]] * np.array([1, 1, 1]),
        "φ covers half the circle: φ = 2π u.y.": _sample(np.stack([u[:, 0], u[:, 1] / 2], -1), n),
        "your sample is the half vector h of a lobe about h, reflected: the lobe here is about "
        "the reflection vector itself, so the sample is the direction.": tilt,
    }


def _lod(pdf, count, omega, scale=0.5, sign=1):
    with np.errstate(divide="ignore"):
        return np.maximum(scale * sign * np.log2(1.0 / (count * pdf * omega)), 0.0)


@recorded
def lod_truth(pdf, count, omega):
    return _lod(pdf, count, omega)


@recorded(missing=dict)
def lod_mistakes(pdf, count, omega) -> dict:
    with np.errstate(divide="ignore"):
        return {
            "your level is log2 of the solid-angle ratio: a level-L texel covers 4^L level-0 "
            "texels, so L = ½ log2(Ω_sample/Ω_texel).": _lod(pdf, count, omega, scale=1.0),
            "your ratio is upside down: Ω_sample/Ω_texel, the sample's share 1/(count·pdf) over "
            "the texel's solid angle.": _lod(pdf, count, omega, sign=-1),
            "the sample count is missing: each of count samples stands for 1/(count·pdf) sr.":
                _lod(pdf, 1, omega),
            "your level leaves out the texel's solid angle: it is the ratio of two solid "
            "angles, the sample's 1/(count·pdf) and the texel's texel_omega.":
                _lod(pdf, count, 1.0),
            "your level goes below 0: clamp it, max(L, 0) (there is no level finer than 0).":
                0.5 * np.log2(1.0 / (count * pdf * omega)),
        }


MIRROR_EXPONENT = 1e5          # a lobe narrower than a source texel: the mirror map


# ---- the prefiltered maps ------------------------------------------------------------------------
@recorded
def prefiltered_truth(environment_name, source_res, exponent, kind, res):
    """The brute-force map P_n: every source texel with its exact solid angle (float64), kept
    on disk (seconds to compute, the same every time)."""
    return cached("glossy-brute-force", _key(environment_name, source_res, exponent, kind, res),
                  lambda: pf.brute_force(source_map(environment_name, source_res), exponent,
                                         kind, res))


_DIGESTS: dict = {}


def _key(environment_name, source_res, exponent, kind, res, **more) -> dict:
    """The cache key of a brute-force map: the source by its texels' digest (a change of the
    environment or of the map builder is a new key), the lobe, the map and the method."""
    name = (environment_name, int(source_res))
    if name not in _DIGESTS:
        _DIGESTS[name] = hashlib.sha256(source_map(*name).tobytes()).hexdigest()
    return {"source": [environment_name, int(source_res), _DIGESTS[name]], "lobe": "phong",
            "exponent": float(exponent), "kind": kind, "res": int(res), "method": "brute-force",
            "version": 1, **more}


@recorded(missing=dict)
def prefilter_mistakes(environment_name, source_res, exponent, kind, res) -> dict:
    """Hint -> the map that mistake makes (float64), for the same source and lobe."""
    src = source_map(environment_name, source_res)
    n = float(exponent)

    def bf(name, **kw):
        e = kw.pop("n", n)
        return cached("glossy-brute-force", _key(environment_name, source_res, e, kind, res,
                                                 mistake=name),
                      lambda: pf.brute_force(src, e, kind, res, **kw))

    # a lobe sampled about the half vector h and reflected, d = reflect(-r, h): cos^n of half
    # the angle to r, times the Jacobian 1/(4 h·r) of that reflection
    half = lambda c: np.sqrt((1 + np.clip(c, -1, 1)) / 2) ** max(n - 1, 0.0)  # noqa: E731
    return {
        "your lobe is cos^n of the wrong angle: of the angle between the sample and r itself "
        "(a lobe about the half vector, reflected, is twice as wide): the sample is the "
        "direction, d = l.x·u + l.y·v + l.z·r.": bf("half angle", lobe=half),
        "your exponent is off by an order of magnitude: u_exponent is n itself.":
            [bf("x10", n=n * 10), bf("/10", n=n / 10)],
        "each source texel counts alike: weight it by its solid angle (paraboloid texels "
        "differ by 4× between the centre and the rim).": bf("no solid angle", solid_angle=False),
        "your map is the mirror map: prefilter() must gather the lobe about r, u_samples "
        "samples of it, not look up r alone.": bf("mirror", n=MIRROR_EXPONENT),
    }


# ---- the shader ----------------------------------------------------------------------------------
# shade() is judged against shade_given() (checks.py) in the probe's analytic maps
SHADER_MISTAKES = {
    "transmit_along_r": "your transmission looks along the mirror vector r: transmission looks "
                        "along the refracted direction t = refract(-v, n, 1/η) (or -v through a "
                        "thin plate).",
    "weights_swapped": "F and 1 - F are swapped: F weights the glossy reflection, 1 - F what lies "
                       "below it.",
    "additive": "what lies below is not weighted by 1 - F: what is reflected does not also pass "
                "through or reach the diffuse layer, L = F·G(r) + (1 - F)·below.",
    "no_fresnel": "there is no Fresnel weighting: L = F·G(r) + (1 - F)·below with F from "
                  "fresnel_table(n·v).",
    "eta_not_inverted": "refract() takes n_near / n_far: refract(-v, n, 1.0 / u_eta), since u_eta "
                        "is n_far / n_near.",
    "thin_ignored": "u_thin is ignored: through a thin plate the light leaves parallel to how it "
                    "came, so the transmission looks along -v.",
    "albedo_ignored": "u_albedo is ignored: the diffuse term below the coat is u_albedo · "
                      "diffuse(n).",
    "diffuse_along_r": "the diffuse map is looked up along r: it is indexed by the normal n.",
    "reflect_along_n": "the glossy reflection is looked up along n: it is indexed by the "
                       "reflection vector r = reflect(-v, n).",
    "reflect_sign": "the reflection vector has the wrong sign: r = reflect(-v, n) = 2(n·v)n - v.",
}
