"""Analytic reflectance in float64 numpy: the truth the Torrance–Sparrow lesson is checked against.

Conventions: unit vectors point away from the surface (n, l towards the light, v towards the
viewer), h = (l + v)/|l + v|; cos α = n·l, cos β = n·v, cos δ = n·h, cos θ = h·l. Functions take
cosines or arrays of row vectors (…, 3) and broadcast. The exception is :func:`refract`, which
keeps GLSL's convention (its incident direction travels towards the surface).

Two normalisations, named:

* the paper's **π form** (Heidrich & Seidel 1999, after Cook–Torrance), returned by
  :func:`torrance_sparrow`:  L_o / L_i = F(cos θ) · D(cos δ) · G(cos α, cos β) / (π cos β), with the
  Beckmann D = exp(−tan²δ / m²) / (m² cos⁴δ), whose ∫ D cos δ dω over the hemisphere is π;
* the **modern microfacet BRDF**, :func:`microfacet_brdf`:  f = F · G · D̂ / (4 cos α cos β) with
  D̂ = D / π (∫ D̂ cos δ dω = 1), so that L_o / L_i = f · cos α.

The π form is 4× the modern one: torrance_sparrow = 4 · microfacet_brdf · cos α.
"""
from __future__ import annotations

import math

import numpy as np


def _dot(a, b):
    return np.sum(np.asarray(a, dtype=np.float64) * np.asarray(b, dtype=np.float64), axis=-1)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-300)


def half_vector(l, v):
    """(l + v)/|l + v|; for l = −v, where h is undefined, the zero vector (so every cosine is 0)."""
    return _unit(np.asarray(l, dtype=np.float64) + np.asarray(v, dtype=np.float64))


def fresnel_dielectric_sp(cos_theta, eta):
    """(R_s, R_p): reflectance of s- and p-polarised light at a dielectric interface.

    ``eta`` = n_transmitted / n_incident (1.5 for glass in air). Total internal reflection
    (eta < 1 past the critical angle) gives 1.
    """
    c = np.clip(np.abs(np.asarray(cos_theta, dtype=np.float64)), 0.0, 1.0)
    eta = np.asarray(eta, dtype=np.float64)
    sin2_t = (1.0 - c * c) / (eta * eta)
    tir = (sin2_t >= 1.0) & (eta < 1.0)       # only from the denser side
    ct = np.sqrt(np.clip(1.0 - sin2_t, 0.0, 1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = ((c - eta * ct) / (c + eta * ct)) ** 2
        rp = ((eta * c - ct) / (eta * c + ct)) ** 2
    # 0/0 only at grazing incidence: total reflection, except for η = 1 (no interface at all)
    none = np.abs(eta - 1.0) < 1e-12
    rs = np.where(tir, 1.0, np.where(none, 0.0, np.nan_to_num(rs, nan=1.0)))
    rp = np.where(tir, 1.0, np.where(none, 0.0, np.nan_to_num(rp, nan=1.0)))
    return rs, rp


def fresnel_dielectric(cos_theta, eta):
    """Exact unpolarised Fresnel reflectance, (R_s + R_p)/2; 0.04 at normal incidence for η = 1.5."""
    rs, rp = fresnel_dielectric_sp(cos_theta, eta)
    return 0.5 * (rs + rp)


def refract(d, n, eta):
    """GLSL's refract(I, N, eta), in float64 over (…, 3): the unit refracted direction, or the zero
    vector under total internal reflection.

    The one exception to "directions point away from the surface": like GLSL, ``d`` is the unit
    incident direction travelling *towards* the surface and ``n`` the unit normal on d's side
    (d·n ≤ 0). ``eta`` = n_incident / n_transmitted, the inverse of :func:`fresnel_dielectric`'s:
    from air into glass refract takes 1/1.5 where fresnel_dielectric takes 1.5. With c = n·d
    and k = 1 − eta²(1 − c²): 0 where k < 0, else eta·d − (eta·c + √k)·n.
    """
    d = np.asarray(d, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)[..., None]
    # clamped: a cosine of unit vectors is rounded slightly past ±1, and c² > 1 is not a direction
    c = np.clip(_dot(n, d), -1.0, 1.0)[..., None]
    k = 1.0 - eta * eta * (1.0 - c * c)
    t = eta * d - (eta * c + np.sqrt(np.maximum(k, 0.0))) * n
    return np.where(k < 0.0, 0.0, t)


def fresnel_conductor(cos_theta, n, k):
    """Exact unpolarised Fresnel reflectance of a conductor with complex index n + ik (per channel:
    pass arrays for RGB). Uses the complex form of the same equations as the dielectric."""
    # c below 1e-150 is grazing to double precision; above it c² is not denormal, whose complex
    # division overflows
    c = np.clip(np.abs(np.asarray(cos_theta, dtype=np.float64)), 1e-150, 1.0)
    eta = np.asarray(n, dtype=np.float64) + 1j * np.asarray(k, dtype=np.float64)
    if eta.ndim:
        c = c[..., None]              # a per-channel index adds a trailing channel axis
    ct = np.sqrt(1.0 - (1.0 - c * c) / (eta * eta))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = np.abs((c - eta * ct) / (c + eta * ct)) ** 2
        rp = np.abs((eta * c - ct) / (eta * c + ct)) ** 2
    # 0/0 only at grazing incidence onto an index of exactly 1 (no interface): no reflection
    return 0.5 * (np.nan_to_num(rs, nan=0.0) + np.nan_to_num(rp, nan=0.0))


def fresnel_schlick(cos_theta, f0):
    """Schlick's approximation F0 + (1 − F0)(1 − cos θ)^5."""
    c = np.clip(np.asarray(cos_theta, dtype=np.float64), 0.0, 1.0)
    return f0 + (1.0 - f0) * (1.0 - c) ** 5


def beckmann(cos_delta, m):
    """Beckmann distribution, Cook–Torrance normalisation: exp(−tan²δ/m²)/(m² cos⁴δ); 0 for
    cos δ ≤ 0. Its ∫ D cos δ dω over the hemisphere is π."""
    c = np.asarray(cos_delta, dtype=np.float64)
    m = np.asarray(m, dtype=np.float64)
    pos = c > 0.0
    cc = np.where(pos, np.minimum(c, 1.0), 1.0)
    # in logarithms: c² and c⁴ underflow for c ≲ 1e-80 (0/0 = NaN), where D is 0 by far
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        tan2 = (1.0 - cc * cc) / (cc * cc)
        d = np.exp(-tan2 / (m * m) - 2.0 * np.log(m) - 4.0 * np.log(cc))
    return np.where(pos, d, 0.0)


def smith_schlick_k(m):
    """Schlick's fit of the Smith shadowing to Beckmann roughness: k = m·√(2/π)."""
    return np.asarray(m, dtype=np.float64) * np.sqrt(2.0 / np.pi)


def smith_schlick_g1(c, m):
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    k = smith_schlick_k(m)
    return c / (c * (1.0 - k) + k)


def smith_schlick_g(cos_alpha, cos_beta, m):
    """G(cos α, cos β) = G1(cos α)·G1(cos β), G1(c) = c/(c(1−k) + k): depends on α and β only,
    which is what makes the split into T1(cos θ, cos δ)·T2(cos α, cos β) exact."""
    return smith_schlick_g1(cos_alpha, m) * smith_schlick_g1(cos_beta, m)


_ERFC = np.frompyfunc(math.erfc, 1, 1)


def smith_beckmann_lambda(c, m):
    """Smith's Λ for the Beckmann distribution, exact (the erf form): with a = c/(m√(1 − c²)),
    Λ = (exp(−a²)/(a√π) − erfc(a))/2; 0 at normal incidence, → ∞ at grazing."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    m = np.asarray(m, dtype=np.float64)
    s = np.sqrt(np.maximum(1.0 - c * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        a = np.where(s > 0, c / (m * s), np.inf)
        lam = 0.5 * (np.exp(-a * a) / (a * np.sqrt(np.pi)) - np.asarray(_ERFC(a), dtype=np.float64))
    lam = np.where(a > 26.0, 0.0, lam)        # exp(−a²) underflows: Λ is 0 to double precision
    return np.where(c > 0, np.maximum(lam, 0.0), np.inf)


def smith_beckmann_g1(c, m):
    """The exact Smith masking of Beckmann microfacets, G1 = 1/(1 + Λ): like Schlick's fit it
    depends on one cosine only, so T1·T2 stays an exact split with it."""
    lam = smith_beckmann_lambda(c, m)
    return np.where(np.isfinite(lam), 1.0 / (1.0 + lam), 0.0)


def smith_beckmann_g1_over_c(c, m):
    """G1(c)/c without dividing by c: finite as c → 0, where it tends to 2√π/m (for T2)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    m = np.asarray(m, dtype=np.float64)
    s = np.sqrt(np.maximum(1.0 - c * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        a = np.where(s > 0, c / (m * s), np.inf)
        # 1/(c(1 + Λ)) with cΛ = (c/2)(exp(−a²)/(a√π) − erfc(a)) and c/a = m s
        c_lam = 0.5 * (m * s * np.exp(-a * a) / np.sqrt(np.pi) - c * np.asarray(_ERFC(a), dtype=np.float64))
    c_lam = np.where(a > 26.0, 0.0, np.maximum(c_lam, 0.0))
    return 1.0 / (c + c_lam)


def vcavity_g(n, l, v):
    """Cook–Torrance's V-cavity shadowing, min(1, 2(n·h)(n·v)/(v·h), 2(n·h)(n·l)/(v·h)): it
    depends on h too, so it does not split into tables of (cos α, cos β) — for comparison."""
    n, l, v = _unit(n), _unit(l), _unit(v)
    h = half_vector(l, v)
    nh, nv, nl, vh = _dot(n, h), _dot(n, v), _dot(n, l), _dot(v, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.minimum(1.0, np.minimum(2 * nh * nv / vh, 2 * nh * nl / vh))
    return np.where((nl > 0) & (nv > 0) & (vh > 0), np.clip(g, 0.0, 1.0), 0.0)


def t2_exact(cos_alpha, cos_beta, m):
    """T2 with the exact Smith G: G1(α) G1(β)/(π cos β); 0 where cos α ≤ 0 or cos β ≤ 0."""
    a = np.asarray(cos_alpha, dtype=np.float64)
    b = np.asarray(cos_beta, dtype=np.float64)
    ok = (a > 0.0) & (b > 0.0)
    val = smith_beckmann_g1(a, m) * smith_beckmann_g1_over_c(np.where(ok, b, 1.0), m) / np.pi
    return np.where(ok, val, 0.0)


def t1(cos_theta, cos_delta, m, eta):
    """The paper's first table: F(cos θ)·D(cos δ)."""
    return fresnel_dielectric(cos_theta, eta) * beckmann(cos_delta, m)


def t2(cos_alpha, cos_beta, m):
    """The paper's second table: G(cos α, cos β)/(π cos β); 0 where cos α ≤ 0 or cos β ≤ 0.

    With Smith–Schlick G it stays finite as cos β → 0 (G1(β)/cos β → 1/k) but exceeds 1 for
    small m, which an 8-bit table cannot hold."""
    a = np.asarray(cos_alpha, dtype=np.float64)
    b = np.asarray(cos_beta, dtype=np.float64)
    k = smith_schlick_k(m)
    # G1(β)/cos β written without the division by cos β, so cos β → 0 is exact. Each factor
    # on its own argument's shape, 0 (an infinite denominator) where its cosine is not
    # positive: a table on a grid (a column of cos α, a row of cos β) is one division
    g1 = np.where(a > 0.0, smith_schlick_g1(a, m), 0.0)
    den = np.where(b > 0.0, np.pi * (b * (1.0 - k) + k), np.inf)
    return g1 / den


def cosines(n, l, v):
    """(cos α, cos β, cos δ, cos θ) for unit row vectors; h = 0 where l = −v."""
    h = half_vector(l, v)
    return _dot(n, l), _dot(n, v), _dot(n, h), _dot(h, l)


def torrance_sparrow(n, l, v, m, eta):
    """L_o / L_i in the paper's π form: F·D·G/(π cos β); 0 where cos α ≤ 0 or cos β ≤ 0."""
    ca, cb, cd, ct = cosines(_unit(n), _unit(l), _unit(v))
    return t1(ct, cd, m, eta) * t2(ca, cb, m)


def microfacet_brdf(n, l, v, m, eta):
    """The modern BRDF f = F·G·D̂/(4 cos α cos β), D̂ = D/π; 0 below either horizon."""
    ca, cb, cd, ct = cosines(_unit(n), _unit(l), _unit(v))
    ok = (ca > 0) & (cb > 0)
    k = smith_schlick_k(m)
    a, b = np.where(ok, np.clip(ca, 0.0, 1.0), 1.0), np.where(ok, np.clip(cb, 0.0, 1.0), 1.0)
    # G1(c)/c = 1/(c(1 − k) + k): no division by 4 cos α cos β, which underflows to 0 at grazing
    g_over = 1.0 / ((a * (1.0 - k) + k) * (b * (1.0 - k) + k))
    f = fresnel_dielectric(ct, eta) * beckmann(cd, m) / np.pi * g_over / 4.0
    return np.where(ok, f, 0.0)
