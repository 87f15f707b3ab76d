"""playground.optics.brdf against closed forms, textbook values and numerical quadrature (scipy)."""
import numpy as np
import pytest
from scipy import integrate

from playground.optics import brdf

RNG = np.random.default_rng(42)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hemisphere(n):
    v = unit(RNG.normal(size=(n, 3)))
    v[:, 2] = np.abs(v[:, 2])
    return v


def test_fresnel_textbook_values():
    assert brdf.fresnel_dielectric(1.0, 1.5) == pytest.approx(0.04, abs=1e-12)
    brewster = np.arctan(1.5)
    assert np.degrees(brewster) == pytest.approx(56.31, abs=0.01)
    rs, rp = brdf.fresnel_dielectric_sp(np.cos(brewster), 1.5)
    assert rp == pytest.approx(0.0, abs=1e-15) and rs > 0.1
    assert brdf.fresnel_dielectric(0.0, 1.5) == 1.0                 # grazing
    # total internal reflection from inside glass past the critical angle (41.81°)
    crit = np.arcsin(1 / 1.5)
    assert brdf.fresnel_dielectric(np.cos(crit + 0.01), 1 / 1.5) == 1.0
    assert brdf.fresnel_dielectric(np.cos(crit - 0.01), 1 / 1.5) < 1.0


def test_fresnel_matches_cook_torrance_g_form():
    """An independent formula (Cook & Torrance 1982): g² = η² − 1 + c²."""
    c = np.linspace(0.001, 1, 500)
    for eta in (1.1, 1.5, 2.4):
        g = np.sqrt(eta ** 2 - 1 + c ** 2)
        f = 0.5 * (g - c) ** 2 / (g + c) ** 2 * (1 + ((c * (g + c) - 1) / (c * (g - c) + 1)) ** 2)
        np.testing.assert_allclose(brdf.fresnel_dielectric(c, eta), f, rtol=1e-12, atol=1e-15)


def test_fresnel_eta_to_one_vanishes():
    c = np.linspace(0, 1, 101)
    assert np.all(brdf.fresnel_dielectric(c, 1.0) == 0.0)
    # η → 1: F → 0 except towards grazing, where F → 1 for any η ≠ 1
    assert brdf.fresnel_dielectric(c[50:], 1.0 + 1e-6).max() < 1e-11
    assert brdf.fresnel_dielectric(0.0, 1.0 + 1e-6) == 1.0


def test_conductor_fresnel():
    n, k = np.array([0.2, 0.5, 1.3]), np.array([3.5, 2.4, 1.8])
    normal = ((n - 1) ** 2 + k ** 2) / ((n + 1) ** 2 + k ** 2)
    np.testing.assert_allclose(brdf.fresnel_conductor(1.0, n, k), normal, rtol=1e-12)
    c = np.linspace(0.01, 1, 50)
    np.testing.assert_allclose(brdf.fresnel_conductor(c, 1.5, 0.0), brdf.fresnel_dielectric(c, 1.5),
                               rtol=1e-10)
    assert brdf.fresnel_conductor(c, n, k).shape == (50, 3)


def test_schlick_end_points_and_closeness():
    assert brdf.fresnel_schlick(1.0, 0.04) == pytest.approx(0.04)
    assert brdf.fresnel_schlick(0.0, 0.04) == pytest.approx(1.0)
    c = np.linspace(0, 1, 200)
    assert np.abs(brdf.fresnel_schlick(c, 0.04) - brdf.fresnel_dielectric(c, 1.5)).max() < 0.05


@pytest.mark.parametrize("m", [0.01, 0.1, 0.3, 0.5, 1.0])
def test_beckmann_normalisation_is_pi(m):
    """∫ D cos δ dω = 2π ∫ D(cos δ) cos δ sin δ dδ = π (quadrature with the peak resolved)."""
    f = lambda d: brdf.beckmann(np.cos(d), m) * np.cos(d) * np.sin(d)   # noqa: E731
    val, _ = integrate.quad(f, 0, np.pi / 2, points=[m / 4, m, 3 * m], limit=500)
    assert 2 * np.pi * val == pytest.approx(np.pi, rel=1e-6)


def test_beckmann_edges():
    assert brdf.beckmann(1.0, 0.2) == pytest.approx(1 / 0.04)
    assert np.all(brdf.beckmann(np.array([0.0, -0.5]), 0.2) == 0.0)
    d = brdf.beckmann(np.linspace(-1, 1, 1001), 0.01)                  # m → 0: no overflow, no NaN
    assert np.isfinite(d).all() and d.max() == pytest.approx(1e4)


def test_smith_schlick():
    k = brdf.smith_schlick_k(0.3)
    assert k == pytest.approx(0.3 * np.sqrt(2 / np.pi))
    assert brdf.smith_schlick_g(1.0, 1.0, 0.3) == pytest.approx(1.0)
    assert brdf.smith_schlick_g(0.0, 1.0, 0.3) == 0.0
    c = 0.37
    assert brdf.smith_schlick_g1(c, 0.3) == pytest.approx(c / (c * (1 - k) + k))


def test_t2_is_finite_at_grazing_view():
    a = np.linspace(0.01, 1, 20)
    k = brdf.smith_schlick_k(0.1)
    limit = brdf.smith_schlick_g1(a, 0.1) / (np.pi * k)
    np.testing.assert_allclose(brdf.t2(a, 1e-15, 0.1), limit, rtol=1e-12)
    assert brdf.t2(0.5, 0.0, 0.1) == 0.0 and brdf.t2(0.0, 0.5, 0.1) == 0.0
    assert limit.max() > 1.0            # what an 8-bit table cannot hold


def test_pi_form_is_four_times_modern():
    n = np.tile([0.0, 0.0, 1.0], (500, 1))
    l, v = hemisphere(500), hemisphere(500)
    ts = brdf.torrance_sparrow(n, l, v, 0.3, 1.5)
    modern = brdf.microfacet_brdf(n, l, v, 0.3, 1.5) * l[:, 2]
    np.testing.assert_allclose(ts, 4 * modern, rtol=1e-12)
    assert ts.max() > 0


def test_reciprocity():
    n = np.tile([0.0, 0.0, 1.0], (500, 1))
    l, v = hemisphere(500), hemisphere(500)
    for m in (0.1, 0.5):
        f_lv = brdf.torrance_sparrow(n, l, v, m, 1.5) / l[:, 2]
        f_vl = brdf.torrance_sparrow(n, v, l, m, 1.5) / v[:, 2]
        np.testing.assert_allclose(f_lv, f_vl, rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(brdf.microfacet_brdf(n, l, v, m, 1.5),
                                   brdf.microfacet_brdf(n, v, l, m, 1.5), rtol=1e-12, atol=1e-300)


def test_hard_cases_no_nan():
    n = np.array([0.0, 0.0, 1.0])
    v = unit(np.array([0.3, 0.1, 0.9]))
    cases = {"l = -v": -v, "grazing light": unit(np.array([1.0, 0.0, 0.0])),
             "light below": unit(np.array([0.2, 0.0, -0.5]))}
    for name, l in cases.items():
        for m in (0.01, 1.0):
            for eta in (1.0, 1.0 + 1e-9, 1.5):
                val = brdf.torrance_sparrow(n, l, v, m, eta)
                assert np.isfinite(val), name
                if name != "l = -v":
                    assert val == 0.0, name           # at or below the horizon: exactly 0
    assert brdf.torrance_sparrow(n, -v, v, 0.3, 1.5) == 0.0
