"""Lesson refraction, the checks: the student's three GLSL functions on the GPU, each against
float64 truth on inputs no scene contains (total internal reflection, grazing incidence,
η = 1, indices on both sides of every scene's), and the renders against the references.

Hints name a mistake only when its model explains the result within 2× the tolerance and better
than every other model (diagnosis.name_mistake); otherwise the numbers, with the inputs.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import model as model_of
from playground.checking.diagnosis import probe_message
from playground.checking.submission import Check, messages, numeric_check
from playground.engine.camera import normalize

from .passes import probe
from .truth import (SHADER_MISTAKES, fresnel_mistakes, fresnel_truth, refract_mistakes,
                    refract_truth)

TOL = {"refract": 2e-4, "fresnel": 2e-4, "shade": 2e-3}
ETAS = (1.5, 2.0, 1.33, 1 / 1.5, 1 / 1.33, 1.0, 2.4, 1 / 2.4)
SHADE_ETAS = (1.62, 0.8)              # neither a scene's; the second with total internal reflection
PROBE_SIZE = 256


def probe_inputs():
    """(v, n, eta) rows: unit n and v with n·v >= 0; per row one of ETAS; 16 grazing rows
    (n·v < 0.02), 4 head-on, and for every η < 1 rows just past and just short of the critical
    angle (k = ∓1e-3, clear of float32's rounding there)."""
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)))
    t = normalize(np.cross(n, rng.normal(size=(PROBE_SIZE, 3))))
    c = rng.uniform(0.0, 1.0, PROBE_SIZE)
    eta = np.array(ETAS)[np.arange(PROBE_SIZE) % len(ETAS)]
    c[:16] = rng.uniform(0.0, 0.02, 16)
    c[16:20] = 1.0
    below = np.flatnonzero((eta < 1) & (np.arange(PROBE_SIZE) >= 20))[:24]
    for j, i in enumerate(below):          # sin²θ = η²(1 - k): k = 1e-3 inside, -1e-3 past
        k = 1e-3 if j % 2 else -1e-3
        c[i] = np.sqrt(1 - eta[i] ** 2 * (1 - k))
    v = c[:, None] * n + np.sqrt(1 - c * c)[:, None] * t
    return v, n, eta


def _rows(v, n, eta, i) -> str:
    return (f"v = {np.round(v[i], 3)}, n = {np.round(n[i], 3)}, eta = {eta[i]:.4g} "
            f"(n·v = {np.dot(v[i], n[i]):.4f})")


def _judge(ctx, which, name, truth, mistakes, v, n, eta, fix) -> list[str]:
    got = probe(ctx, which, v, n, eta)
    if which == 1:
        got = got[:, 0]
    if not np.isfinite(got).all():
        i = int(np.argmin(np.isfinite(got).reshape(len(got), -1).all(axis=1)))
        return [f"refraction.frag: {name} returns NaN/Inf for {_rows(v, n, eta, i)}: {fix}"]
    msg, _ = probe_message(got.reshape(len(got), -1), truth.reshape(len(got), -1), TOL[name],
                           2 * TOL[name], lambda: {h: [np.reshape(p, (len(got), -1)) for p in
                                                       (m if isinstance(m, list) else [m])]
                                                   for h, m in (mistakes() or {}).items()},
                           lambda i: _rows(v, n, eta, i), digits=5)
    return [f"refraction.frag: {name}: {msg}"] if msg else []


def _refract_messages(ctx):
    v, n, eta = probe_inputs()
    return _judge(ctx, 0, "refract", refract_truth(v, n, eta),
                  lambda: model_of(refract_mistakes, v, n, eta), v, n, eta,
                  "sqrt() of a negative k? Under total internal reflection (k < 0) return vec3(0.0).")


def _fresnel_messages(ctx):
    v, n, eta = probe_inputs()
    c = np.sum(v * n, -1)
    return _judge(ctx, 1, "fresnel", fresnel_truth(c, eta),
                  lambda: model_of(fresnel_mistakes, c, eta), v, n, eta,
                  "under total internal reflection (k <= 0) F is 1, before any sqrt().")


def probe_radiance(d):
    """The probe's environment, uniforms.glsl's under PROBE (NaN along a zero vector)."""
    d = np.asarray(d, float)
    x, y, z = np.moveaxis(d, -1, 0)
    out = np.stack([1.2 + 0.8 * x + 0.3 * y * z, 0.9 + 0.6 * y - 0.2 * x * x,
                    0.7 + 0.5 * z + 0.25 * x * y], -1)
    return np.where((np.sum(d * d, -1) < 0.25)[..., None], np.nan, out)


def shade_given(n, v, t, f, mistake=None):
    """What shade(n, v) returns in the probe's environment when refract_dir() gave ``t`` and
    fresnel() gave ``f`` (K,): F·L(r) + (1 − F)·L(t), or L(r) where t is the zero vector (total
    internal reflection); with ``mistake``, shade() with that mistake (SHADER_MISTAKES)."""
    r = 2 * np.sum(n * v, -1, keepdims=True) * n - v
    t = -t if mistake == "t_sign" else t
    r = -r if mistake == "reflect_sign" else r
    f = np.asarray(f, float)[:, None]
    tir = ~np.any(t != 0, axis=-1, keepdims=True)
    lr = probe_radiance(r)
    with np.errstate(invalid="ignore"):
        lt = probe_radiance(np.where(tir, r, t))            # never looked up where t = 0
        out = {"no_fresnel": lt, "weights_swapped": (1 - f) * lr + f * lt,
               "additive": f * lr + lt, "reflection_only": f * lr,
               "transmission_only": (1 - f) * lt}.get(mistake, f * lr + (1 - f) * lt)
    return np.where(tir, lr, out)


def _shade_messages(ctx):
    """shade() judged on top of the student's own refract_dir() and fresnel(), run on the same
    rows: a mistake in those two fails their checks, not this one, too."""
    v, n, _ = probe_inputs()
    c = np.sum(v * n, -1)
    msgs = []
    for e in SHADE_ETAS:
        eta = np.full(len(v), e)
        t, f = probe(ctx, 0, v, n, eta), probe(ctx, 1, v, n, eta)[:, 0]
        exact = refract_truth(v, n, eta), fresnel_truth(c, eta)
        if not (np.isfinite(t).all() and np.isfinite(f).all()):
            t, f = exact                     # theirs are NaN somewhere: the refract check says so
        given = shade_given(n, v, t, f)

        def mistakes(t=t, f=f, e=e):
            preds = {}
            for mistake, hint in SHADER_MISTAKES.items():
                if mistake == "eta_inverted":
                    inv = np.full(len(v), 1 / e)
                    ti, fi = model_of(refract_truth, v, n, inv), model_of(fresnel_truth, c, inv)
                    if ti is not None and fi is not None:
                        preds[hint] = [shade_given(n, v, ti, fi), shade_given(n, v, ti, f)]
                    continue
                preds.setdefault(hint, []).append(shade_given(n, v, t, f, mistake))
            return preds
        msgs += _judge(ctx, 2, "shade", given, mistakes, v, n, eta,
                       "a lookup along a zero vector? Under total internal reflection look up "
                       "the reflected direction only.")
    return msgs


def early_checks(ctx) -> list[Check]:
    """All of this lesson's checks but the images: GLSL probes, no student Python."""
    pts = ctx.lesson.points
    return [numeric_check(name, messages(fn, ctx, shader="refraction.frag"),
                          pts.get(name, 2), kind="shader")
            for name, fn in (("refract", _refract_messages), ("fresnel", _fresnel_messages),
                             ("shade", _shade_messages))]


def numeric_checks(ctx) -> list[Check]:
    return []                       # no Python part: every check is a GLSL probe (early_checks)
