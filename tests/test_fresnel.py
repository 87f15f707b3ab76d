"""Fresnel, refraction and metals (playground.optics.brdf, .metals) against closed forms, textbook
values, GLSL's own refract() and the refractiveindex.info tables in ../shared/data."""
import numpy as np
import pytest

from playground.optics import brdf, metals

RNG = np.random.default_rng(7)
CRIT = np.arcsin(1 / 1.5)                 # critical angle inside glass, 41.81°


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def incident(n_rays, max_deg=90.0):
    """Unit directions travelling towards the surface z = 0 from above (d·n ≤ 0 for n = +z), at
    incidence angles up to max_deg."""
    th = np.radians(RNG.uniform(0, max_deg, n_rays))
    ph = RNG.uniform(0, 2 * np.pi, n_rays)
    return -np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)


# ---- dielectric Fresnel --------------------------------------------------------------------------
@pytest.mark.parametrize("eta", [1.5, 2.0])
def test_normal_incidence_is_closed_form(eta):
    r0 = ((eta - 1) / (eta + 1)) ** 2                  # 0.04 for glass, 1/9 for η = 2
    assert brdf.fresnel_dielectric(1.0, eta) == pytest.approx(r0, abs=1e-15)
    assert brdf.fresnel_dielectric(1.0, 1 / eta) == pytest.approx(r0, abs=1e-15)   # from inside


@pytest.mark.parametrize("eta", [1.5, 2.0, 1 / 1.5])
def test_brewster_angle_has_no_p_reflection(eta):
    rs, rp = brdf.fresnel_dielectric_sp(np.cos(np.arctan(eta)), eta)
    assert rp == pytest.approx(0.0, abs=1e-15) and rs > 0.05


def test_critical_angle_from_inside():
    assert np.degrees(CRIT) == pytest.approx(41.81, abs=0.005)
    beyond = np.cos(CRIT + np.array([1e-9, 1e-3, 0.1, 0.5, np.pi / 2 - CRIT]))
    assert np.all(brdf.fresnel_dielectric(beyond, 1 / 1.5) == 1.0)
    assert brdf.fresnel_dielectric(np.cos(CRIT - 1e-3), 1 / 1.5) < 1.0
    # continuous: 1 − F falls to 0 like √ε as the angle θc − ε reaches it (coefficient ≈ 8.7)
    eps = 10.0 ** -np.arange(2, 13)
    gap = 1 - brdf.fresnel_dielectric(np.cos(CRIT - eps), 1 / 1.5)
    assert np.all(gap > 0) and np.all(np.diff(gap) < 0) and np.all(gap < 10 * np.sqrt(eps))


def test_no_interface_no_bending_no_reflection():
    c = np.linspace(0, 1, 101)
    assert np.all(brdf.fresnel_dielectric(c, 1.0) == 0.0)
    d = incident(500)
    np.testing.assert_allclose(brdf.refract(d, [0, 0, 1], 1.0), d, rtol=0, atol=1e-14)


@pytest.mark.parametrize("eta", [1.5, 2.0, 1 / 1.5])
def test_grazing_incidence_reflects_everything(eta):
    assert brdf.fresnel_dielectric(0.0, eta) == 1.0
    assert brdf.fresnel_dielectric(1e-9, eta) > 1 - 1e-7
    assert brdf.fresnel_conductor(0.0, 0.2, 3.0) == pytest.approx(1.0, abs=1e-12)


def test_cosines_slightly_outside_the_range_stay_finite():
    c = np.array([-1 - 1e-12, -1e-12, 1e-12, 1 + 1e-12])
    for eta in (1.5, 1 / 1.5, 1.0):
        f = brdf.fresnel_dielectric(c, eta)
        assert np.all(np.isfinite(f)) and np.all((f >= 0) & (f <= 1))
    np.testing.assert_allclose(brdf.fresnel_dielectric(c[[0, 3]], 1.5), 0.04, atol=1e-12)
    assert np.all(np.isfinite(brdf.fresnel_conductor(c, 0.2, 3.0)))
    f = metals.fresnel_rgb(c, "gold")
    assert f.shape == (4, 3) and np.all(np.isfinite(f))


@pytest.mark.parametrize("eta", [1.5, 2.4, 1 / 1.5, 1 / 2.4])
def test_conductor_without_absorption_is_the_dielectric(eta):
    c = np.linspace(0, 1, 1001)           # from inside (eta < 1) this crosses the critical angle
    np.testing.assert_allclose(brdf.fresnel_conductor(c, eta, 0.0), brdf.fresnel_dielectric(c, eta),
                               rtol=0, atol=1e-13)


@pytest.mark.parametrize("eta", [1.5, 2.4, 1 / 1.5])
def test_reflected_plus_transmitted_is_one(eta):
    """T from the transmitted amplitudes t_s, t_p (eta = n2/n1), not as 1 − R."""
    ci = np.linspace(1e-6, 1, 2001)
    sin2_t = (1 - ci ** 2) / eta ** 2
    ok = sin2_t < 1                        # beyond the critical angle nothing is transmitted
    ci = ci[ok]
    ct = np.sqrt(1 - sin2_t[ok])
    ts = 2 * ci / (ci + eta * ct)
    tp = 2 * ci / (eta * ci + ct)
    t = (eta * ct / ci) * (ts ** 2 + tp ** 2) / 2
    np.testing.assert_allclose(brdf.fresnel_dielectric(ci, eta) + t, 1.0, rtol=0, atol=1e-12)
    assert np.all(brdf.fresnel_dielectric(np.linspace(0, 1, 2001)[~ok], eta) == 1.0)


# ---- refract -------------------------------------------------------------------------------------
@pytest.mark.parametrize("eta", [1 / 1.5, 1 / 1.33, 1.5, 2.0])
def test_refract_obeys_snell_and_stays_in_the_plane(eta):
    n = unit(RNG.normal(size=(2000, 3)))
    d = unit(RNG.normal(size=(2000, 3)))
    d = np.where(np.sum(d * n, axis=-1, keepdims=True) > 0, -d, d)   # d travels towards n's side
    t = brdf.refract(d, n, eta)
    sin_i = np.linalg.norm(np.cross(d, n), axis=-1)
    tir = eta * sin_i > 1
    tt, nn, dd = t[~tir], n[~tir], d[~tir]
    sin_t = np.linalg.norm(np.cross(tt, nn), axis=-1)
    np.testing.assert_allclose(sin_t, eta * sin_i[~tir], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(tt, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(tt * np.cross(dd, nn), axis=-1), 0.0, atol=1e-12)
    assert np.all(np.sum(tt * nn, axis=-1) <= 0)                    # it goes through the surface
    assert np.all(t[tir] == 0.0)
    assert tir.any() == (eta > 1)


def test_refract_total_internal_reflection_and_edges():
    z = np.array([0.0, 0.0, 1.0])
    th = CRIT + np.array([-1e-6, 1e-6])
    d = -np.stack([np.sin(th), 0 * th, np.cos(th)], axis=-1)
    t = brdf.refract(d, z, 1.5)                                     # from inside glass
    assert np.all(t[1] == 0.0) and abs(t[0, 2]) < 2e-3 and np.linalg.norm(t[0]) == pytest.approx(1)
    np.testing.assert_allclose(brdf.refract(-z, z, 1 / 1.5), -z, atol=1e-15)   # normal incidence
    np.testing.assert_array_equal(brdf.refract([1.0, 0, 0], z, 1.5), 0.0)      # grazing, TIR
    # unit vectors whose cosine rounds past ±1, and grazing from outside: finite
    odd = np.array([[0, 0, -1 - 1e-12], [1 + 1e-12, 0, 0], [1, 0, 1e-12], [1, 0, -1e-12]])
    for eta in (1 / 1.5, 1.0, 1.5):
        assert np.all(np.isfinite(brdf.refract(odd, z, eta)))


def test_refract_broadcasts():
    d = incident(20).reshape(4, 5, 3)
    eta = np.linspace(0.5, 2.0, 5)
    t = brdf.refract(d, [0, 0, 1], eta)
    assert t.shape == (4, 5, 3)
    np.testing.assert_array_equal(t[2, 3], brdf.refract(d[2, 3], [0, 0, 1], eta[3]))


PROBE = """
uniform sampler2D u_d;
uniform sampler2D u_n;
uniform float u_eta;
out vec4 frag_color;
void main() {
    ivec2 i = ivec2(gl_FragCoord.xy);
    frag_color = vec4(refract(texelFetch(u_d, i, 0).xyz, texelFetch(u_n, i, 0).xyz, u_eta), 1.0);
}
"""


def test_refract_matches_glsl(ctx):
    from playground.engine import render
    from playground.engine.passes import Pass, Pipeline, Sampler, Source, Target, Texture, run
    pipe = Pipeline((render.FULLSCREEN_VERT,), (Source("refract_probe.frag", PROBE),))
    n = unit(RNG.normal(size=(256, 3))).astype(np.float32)
    d = unit(RNG.normal(size=(256, 3)))
    d = np.where(np.sum(d * n, axis=-1, keepdims=True) > 0, -d, d).astype(np.float32)
    for eta in (1 / 1.5, 1.0, 1.5, 2.0):
        eta32 = float(np.float32(eta))
        want = brdf.refract(d, n, eta32)      # of the float32 inputs the GPU sees
        k = 1 - eta32 ** 2 * (1 - np.sum(d.astype(np.float64) * n, axis=-1) ** 2)
        far = np.abs(k) > 1e-3                # near k = 0, √k magnifies float32 rounding
        td, tn, target = Texture(d[None]), Texture(n[None]), Target(len(d), 1, depth=False)
        try:
            run(Pass(pipe, target, render.fullscreen_quad(), depth_test=False,
                     uniforms={"u_eta": eta32},
                     textures={"u_d": (td, Sampler("nearest")), "u_n": (tn, Sampler("nearest"))}))
            got = target.read()[0, :, :3].astype(np.float64)
        finally:
            for obj in (td, tn, target):
                obj.release()
        assert far.sum() > 200 and (eta <= 1 or (k[far] < 0).any())
        np.testing.assert_allclose(got[far], want[far], rtol=0, atol=1e-5)


# ---- metals --------------------------------------------------------------------------------------
def test_shared_tables_load(shared_data):
    au = metals.load_nk(shared_data / "Au_Johnson1972_nk.yml")
    cu = metals.load_nk(shared_data / "Cu_Johnson1972_nk.yml")
    for t in (au, cu):
        assert len(t.wavelength_um) == 49 and np.all(np.diff(t.wavelength_um) > 0)
        assert t.wavelength_um[0] == 0.1879 and t.wavelength_um[-1] == 1.937
    i = np.flatnonzero(au.wavelength_um == 0.5209)[0]
    assert (au.n[i], au.k[i]) == (0.62, 2.081)                      # a row of the file, as printed


@pytest.mark.parametrize("name, file", [("gold", "Au_Johnson1972_nk.yml"),
                                        ("copper", "Cu_Johnson1972_nk.yml")])
def test_builtin_metals_match_the_tables(shared_data, name, file):
    """The built-in values are the tables at RGB_WAVELENGTHS_NM, rounded to 3 decimals."""
    n, k = metals.rgb_nk(metals.load_nk(shared_data / file))
    bn, bk = metals.metal_nk(name)
    np.testing.assert_allclose(bn, n, atol=5e-4 + 1e-12)
    np.testing.assert_allclose(bk, k, atol=5e-4 + 1e-12)


def test_interpolation_is_linear_in_wavelength_and_bounded(tmp_path):
    p = tmp_path / "toy.yml"
    p.write_text("DATA:\n  - type: tabulated nk\n    data: |\n        0.4 1.0 2.0\n"
                 "        0.5 2.0 4.0\n        0.7 0.5 1.0\n")
    t = metals.load_nk(p)
    n, k = metals.nk_at(t, [400, 450, 500, 600, 700])
    np.testing.assert_allclose(n, [1.0, 1.5, 2.0, 1.25, 0.5])
    np.testing.assert_allclose(k, [2.0, 3.0, 4.0, 2.5, 1.0])
    for bad in (399.0, 701.0, np.nan):
        with pytest.raises(ValueError, match="toy.yml.*outside"):
            metals.nk_at(t, bad)
    assert metals.RGB_WAVELENGTHS_NM == (630.0, 532.0, 467.0)
    np.testing.assert_array_equal(metals.rgb_nk(t), metals.nk_at(t, [630, 532, 467]))
    p.write_text(p.read_text().replace("0.4 1.0 2.0", "0.47 1.0 2.0"))
    with pytest.raises(ValueError, match="toy.yml: 467 nm is outside the table's 470–700 nm"):
        metals.rgb_nk(metals.load_nk(p))                            # blue falls off the table


def test_metal_reflectance():
    for name in ("gold", "copper"):                                 # warm
        r, g, b = metals.f0_rgb(name)
        assert r > g > b
    assert np.all(metals.f0_rgb("silver") > 0.9)
    np.testing.assert_allclose(metals.f0_rgb("aluminium"), 0.9, atol=0.03)
    np.testing.assert_array_equal(metals.f0_rgb("Aluminum"), metals.f0_rgb("aluminium"))
    for name, (n, k) in metals.METALS.items():                      # closed-form F0
        n, k = np.array(n), np.array(k)
        f0 = ((n - 1) ** 2 + k ** 2) / ((n + 1) ** 2 + k ** 2)
        np.testing.assert_allclose(metals.f0_rgb(name), f0, rtol=1e-12)
        np.testing.assert_array_equal(metals.f0_rgb((n, k)), metals.f0_rgb(name))
    c = np.linspace(0, 1, 11)
    f = metals.fresnel_rgb(c, "gold")
    assert f.shape == (11, 3)
    np.testing.assert_allclose(f[0], 1.0, atol=1e-12)
    np.testing.assert_array_equal(f[:, 1], brdf.fresnel_conductor(c, *metals.METALS["gold"])[:, 1])
    glass = brdf.fresnel_dielectric(c, 1.5)[:, None]
    np.testing.assert_allclose(metals.fresnel_rgb(c, ([1.5] * 3, [0.0] * 3)),
                               np.repeat(glass, 3, axis=1), atol=1e-13)


@pytest.mark.parametrize("metal", ["tin", ([1.0, 2.0], [1, 1, 1]), ([0.2] * 3, [np.nan] * 3),
                                   ([-0.2] * 3, [3.0] * 3), 3.0, None])
def test_bad_metals_are_value_errors(metal):
    with pytest.raises(ValueError):
        metals.metal_nk(metal)


ROWS = "        0.4 1.0 2.0\n        0.5 1.1 2.2\n"
BAD_FILES = {
    "empty": "",
    "formula": "DATA:\n  - type: formula 2\n    coefficients: 0 1 2\n",
    "two entries": "DATA:\n  - type: tabulated n\n    data: |\n" + ROWS + "  - type: tabulated k\n"
                   "    data: |\n" + ROWS,
    "no block": "DATA:\n  - type: tabulated nk\n    data: 0.4 1.0 2.0\n",
    "two columns": "DATA:\n  - type: tabulated nk\n    data: |\n        0.4 1.0\n" + ROWS,
    "words": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.6 one 2.0\n",
    "nan": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.6 nan 2.0\n",
    "inf": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.6 1.0 inf\n",
    "negative k": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.6 1.0 -2\n",
    "decreasing": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.45 1.0 2.0\n",
    "repeated": "DATA:\n  - type: tabulated nk\n    data: |\n" + ROWS + "        0.5 1.0 2.0\n",
    "one row": "DATA:\n  - type: tabulated nk\n    data: |\n        0.4 1.0 2.0\nSPECS:\n  x: 1\n",
}


@pytest.mark.parametrize("case", [*BAD_FILES, "binary", "missing", "directory"])
def test_bad_files_are_one_line_value_errors_naming_the_file(tmp_path, case):
    p = tmp_path / f"bad_{case.replace(' ', '_')}.yml"
    if case in BAD_FILES:
        p.write_text(BAD_FILES[case])
    elif case == "binary":
        p.write_bytes(b"\xff\xfe\x00garbage\x9c")
    elif case == "directory":
        p.mkdir()
    with pytest.raises(ValueError) as e:
        metals.load_nk(p)
    assert str(p) in str(e.value) and "\n" not in str(e.value)


def test_a_block_ends_where_it_is_dedented(tmp_path):
    p = tmp_path / "specs.yml"
    p.write_text("REFERENCES: |\n    x\nDATA:\n  - type: 'tabulated nk'\n    data: |\n" + ROWS +
                 "\n        0.6 1.2 2.4\nSPECS:\n    temperature: 293\n")
    t = metals.load_nk(p)
    np.testing.assert_array_equal(t.wavelength_um, [0.4, 0.5, 0.6])
