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


def test_t2_on_a_grid_is_the_closed_form_at_every_entry():
    """T2 of a column of cos α and a row of cos β (a table, made as one division) is the
    closed form G1(α)/(π (cos β (1 − k) + k)) entry by entry, +0 where either cosine is not
    positive, exactly as the same function of full arrays."""
    c = np.linspace(-0.2, 1.0, 37)
    grid = brdf.t2(c[:, None], c[None, :], 0.23)
    a, b = np.meshgrid(c, c, indexing="ij")
    np.testing.assert_array_equal(grid, brdf.t2(a, b, 0.23))
    k = 0.23 * np.sqrt(2 / np.pi)
    want = np.where((a > 0) & (b > 0), np.clip(a, 0, 1) / (np.clip(a, 0, 1) * (1 - k) + k)
                    / (np.pi * (b * (1 - k) + k)), 0.0)
    np.testing.assert_allclose(grid, want, rtol=1e-14, atol=0)
    assert not np.signbit(grid).any()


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


# ---- hard cases: every function finite, and continuous where it is defined ----------------------
HARD_COSINES = np.array([-1 - 1e-12, -1.0, -0.5, -1e-300, 0.0, 5e-324, 1e-300, 1e-160, 1e-100,
                         1e-80, 1e-40, 1e-10, 1e-4, 0.3, 0.5, 0.9, 1 - 1e-16, 1.0, 1 + 1e-12])
HARD_M = np.array([1e-6, 1e-3, 0.05, 0.3, 1.0])
HARD_ETA = np.array([0.5, 1 / 1.5, 1.0, 1.5, 2.5])


def test_analytic_functions_are_finite_on_hard_cases():
    c, m, eta = np.meshgrid(HARD_COSINES, HARD_M, HARD_ETA, indexing="ij")
    for name, value in [
        ("fresnel_dielectric", brdf.fresnel_dielectric(c, eta)),
        ("fresnel_schlick", brdf.fresnel_schlick(c, 0.04)),
        *[(f"fresnel_conductor {n} {k}", brdf.fresnel_conductor(c, n, k))
          for n, k in ((1.0, 0.0), (0.5, 0.0), (0.2, 3.5), (1.5, 1e-9))],
        ("beckmann", brdf.beckmann(c, m)),
        ("smith_schlick_g", brdf.smith_schlick_g(c, c[::-1], m)),
        ("t1", brdf.t1(c, c[::-1], m, eta)),
        ("t2", brdf.t2(c, c[::-1], m)),
    ]:
        assert np.isfinite(value).all(), (name, c[~np.isfinite(value)][:5])
        assert (value >= 0).all(), name


def test_grazing_vectors_give_finite_brdfs():
    """The measured NaN: n = z, l = (1, 0, 1e-100), v = (0, 1, 1e-100) (cos δ ≈ 7e-101)."""
    n = np.array([0.0, 0.0, 1.0])
    for tiny in (1e-100, 1e-200, 5e-324, 0.0):
        l, v = np.array([1.0, 0.0, tiny]), np.array([0.0, 1.0, tiny])
        for m in HARD_M:
            for eta in HARD_ETA:
                ts = brdf.torrance_sparrow(n, l, v, m, eta)
                mf = brdf.microfacet_brdf(n, l, v, m, eta)
                assert np.isfinite(ts) and np.isfinite(mf) and ts >= 0 and mf >= 0, (tiny, m, eta)


def test_beckmann_is_continuous_down_to_zero():
    """D(c) in logarithms agrees with the direct formula where that is exact, and falls to 0
    smoothly: no jump anywhere on a fine grid of c down to denormal values."""
    for m in HARD_M:
        c = np.geomspace(1e-300, 1.0, 20000)
        d = brdf.beckmann(c, m)
        with np.errstate(all="ignore"):
            direct = np.exp(-(1 - c * c) / (c * c * m * m)) / (m * m * c ** 4)
        ok = np.isfinite(direct) & (direct > 1e-250) & (direct < 1e250)
        assert np.allclose(d[ok], direct[ok], rtol=1e-9), m
        peak = min(1.0, 1 / (m * np.sqrt(2)))        # d ln D / dc = 0 at c² = 1/(2m²)
        assert (np.diff(d[c <= peak]) >= 0).all()      # rises to its peak, no jump on the way
        assert d[0] == 0.0


def test_fresnel_is_continuous_across_the_critical_angle():
    for eta in (1 / 1.5, 0.5):
        crit = np.sqrt(1 - eta * eta)           # cos θ at the critical angle from inside
        inside = brdf.fresnel_dielectric(crit - np.array([1e-12, 1e-9, 1e-6]), eta)
        assert (inside == 1.0).all()                    # total internal reflection
        gaps = 1 - brdf.fresnel_dielectric(crit + np.array([1e-14, 1e-12, 1e-9, 1e-6]), eta)
        assert (np.diff(gaps) > 0).all() and gaps[0] < 1e-4   # F → 1 as θ → the critical angle


def test_microfacet_brdf_is_the_textbook_form_where_that_is_well_conditioned():
    rng = np.random.default_rng(11)
    n = np.tile([0.0, 0.0, 1.0], (500, 1))
    l = rng.normal(size=(500, 3)) + [0, 0, 1.5]
    v = rng.normal(size=(500, 3)) + [0, 0, 1.5]
    for m in (0.1, 0.3, 0.6):
        ca, cb, cd, ct = brdf.cosines(n, l / np.linalg.norm(l, axis=1, keepdims=True),
                                      v / np.linalg.norm(v, axis=1, keepdims=True))
        ok = (ca > 1e-3) & (cb > 1e-3)
        textbook = (brdf.fresnel_dielectric(ct, 1.5) * brdf.smith_schlick_g(ca, cb, m)
                    * brdf.beckmann(cd, m) / np.pi / (4 * ca * cb))
        assert np.allclose(brdf.microfacet_brdf(n, l, v, m, 1.5)[ok], textbook[ok], rtol=1e-12)


# ---- exact Smith shadowing for Beckmann, and the V-cavity -------------------------------------
@pytest.mark.parametrize("m,theta_o", [(0.1, 1.55), (0.3, 1.0), (0.3, 1.4), (0.6, 1.55)])
def test_exact_smith_g1_is_the_visible_normal_normalisation(m, theta_o):
    """Independent truth, by quadrature of D alone: Smith's G1(o) is the factor that makes the
    visible projected microfacet area equal the macro-surface's, G1(o) ∫ ⟨o, h⟩⁺ D(h)/π dω_h =
    cos θ_o (D/π has unit projected area, since ∫ D cos δ dω = π)."""
    from scipy import integrate
    o = np.array([np.sin(theta_o), 0.0, np.cos(theta_o)])

    def f(phi, th):
        h = np.array([np.sin(th) * np.cos(phi), np.sin(th) * np.sin(phi), np.cos(th)])
        return max(0.0, o @ h) * float(brdf.beckmann(np.cos(th), m)) / np.pi * np.sin(th)
    area, _ = integrate.dblquad(f, 0, min(np.pi / 2, np.arctan(9 * m)), 0, 2 * np.pi,
                                epsabs=1e-10, epsrel=1e-8)
    assert float(brdf.smith_beckmann_g1(np.cos(theta_o), m)) == pytest.approx(
        np.cos(theta_o) / area, rel=1e-6)


def test_exact_smith_g1_limits_and_the_finite_t2():
    c = np.concatenate([[0.0, 5e-324, 1e-300, 1e-12], np.linspace(1e-3, 1, 400)])
    for m in HARD_M:
        g = brdf.smith_beckmann_g1(c, m)
        assert np.isfinite(g).all() and (np.diff(g) >= -1e-15).all() and g[-1] == 1.0
        over = brdf.smith_beckmann_g1_over_c(c, m)
        assert np.isfinite(over).all()
        assert over[0] == pytest.approx(2 * np.sqrt(np.pi) / m, rel=1e-12)   # c → 0
        assert np.allclose(over[4:] * c[4:], g[4:], rtol=1e-12)
        t2 = brdf.t2_exact(c[:, None], c[None, :], m)
        assert np.isfinite(t2).all() and (t2[0] == 0).all() and (t2[:, 0] == 0).all()
    # where Schlick's fit is close to it, and where it is not (grazing, rough)
    c = np.linspace(0.05, 1, 200)
    assert np.abs(brdf.smith_schlick_g1(c, 0.1) - brdf.smith_beckmann_g1(c, 0.1)).max() > 0.3
    assert np.abs(brdf.smith_schlick_g1(c[c > 0.5], 0.1)
                  - brdf.smith_beckmann_g1(c[c > 0.5], 0.1)).max() < 0.08


def test_vcavity_g_is_cook_torrances():
    n = np.array([0.0, 0.0, 1.0])
    assert brdf.vcavity_g(n, n, n) == 1.0                   # normal incidence: no shadowing
    v = np.array([np.sin(1.4), 0.0, np.cos(1.4)])
    # l = n: h halfway, n·h = v·h = cos 0.7, so the masking term is 2 n·v = 2 cos 1.4
    assert brdf.vcavity_g(n, n, v) == pytest.approx(2 * np.cos(1.4), rel=1e-12)
    assert brdf.vcavity_g(n, v, n) == pytest.approx(2 * np.cos(1.4), rel=1e-12)   # shadowing
    assert brdf.vcavity_g(n, n, -v) == 0.0                  # viewer below the surface
    rng = np.random.default_rng(5)
    g = brdf.vcavity_g(np.tile(n, (1000, 1)), rng.normal(size=(1000, 3)), rng.normal(size=(1000, 3)))
    assert ((g >= 0) & (g <= 1)).all()


def test_t1_resolution_follows_the_lobe_width():
    """The study behind the lesson's resolution table (bench.resolution): on the 1999 uniform
    cos δ axis, linear interpolation errs by about h²/8 · |D''| with D ≈ D(1) exp(−2(1 − c)/m²)
    near the peak, i.e. h²/(2 m⁴) of the peak, so a budget e needs N ≈ 1/(m² √(2e)) entries; an
    axis in x = tan δ / m, where D is a Gaussian times a slowly varying factor, needs the same
    few entries at every m."""
    from playground.checking import lessons
    bench = lessons.get("torrance-sparrow").module("bench")
    for m in (0.05, 0.1):
        n = bench.entries_for(m, "uniform cos δ (1999)", 0.01)
        assert 0.75 < n * m * m * np.sqrt(2 * 0.01) < 1.1, (m, n)
        assert bench.table_error(m, "uniform cos δ (1999)", n) <= 0.01 < \
            bench.table_error(m, "uniform cos δ (1999)", n - 1)
    adaptive = [bench.entries_for(m, "x = tan δ / m", 0.01) for m in (0.05, 0.1, 0.3, 0.5)]
    assert max(adaptive) <= 24 and max(adaptive) - min(adaptive) <= 6, adaptive
    # the three axes agree on what they tabulate: every one is exact at its own samples
    for axis, (to_c, _) in bench.AXES.items():
        assert bench.table_error(0.3, axis, 4097) < 1e-5, axis


def test_a_scene_sized_by_its_error_budget_gets_enough_entries_and_not_many_more():
    """[table] error = e sizes a scene's tables for its m (calls.entries_for_error, the closed
    form above): the measured error of that many entries is within e, and the count is at most
    twice the fewest that would do."""
    from playground.checking import lessons
    lesson = lessons.get("torrance-sparrow")
    bench, calls = lesson.module("bench"), lesson.module("calls")
    for m in (0.05, 0.1, 0.2, 0.3, 0.5):
        for e in (0.01, 0.005, 0.001):
            n = calls.entries_for_error(m, e)
            assert bench.table_error(m, "uniform cos δ (1999)", n) <= e, (m, e, n)
            assert n <= 2 * bench.entries_for(m, "uniform cos δ (1999)", e), (m, e, n)
    sc = lesson.scene("torus_m010")
    assert calls.entries_for_error(0.1, sc.table["error"]) == 1001
    assert calls.table_size(sc) == 1024          # the next power of two
