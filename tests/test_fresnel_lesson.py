"""Lesson fresnel: realistic student submissions — each wrong one fails with the fitting hint,
each correct one (done differently from the reference solution) passes — and the lesson's own
claims: the 1999 two passes agree with the per-pixel path, the probes vary every input, the
scenes' data are the playground's metals.

The submissions live in tests/submissions/fresnel/<name>/; each is the reference solution with
one change in one file.
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, get, submission_tests
from playground.checking import lessons, submission
from playground.checking.mutants import read_correct
from playground.optics import brdf, metals

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "fresnel"
LESSON = lessons.get("fresnel")
NUMERIC = ("dielectric", "conductor", "blend", "shader")

# name -> (the one numeric check that must fail, a word of its hint)
WRONG = {
    "eta_inverted": ("dielectric", "1/η"),
    "schlick_dielectric": ("dielectric", "Schlick"),
    "angle_indexed": ("dielectric", "indexed by the angle"),
    "endpoint_false": ("dielectric", "endpoint=False"),
    "dielectric_size_256": ("dielectric", "not the 64 asked for"),
    "metal_k_ignored": ("conductor", "ignores k"),
    "metal_nk_swapped": ("conductor", "n and k are swapped"),
    "metal_bgr": ("conductor", "wrong order"),
    "metal_srgb_table": ("conductor", "gamma-encoded"),
    "blend_variants_swapped": ("blend", "swapped"),
    "blend_add_one_one": ("blend", "makes L = Lm + Ld"),
    "glsl_no_normalize": ("shader", "normalize(n)"),
    "glsl_variants_swapped": ("shader", "variants are swapped"),
    "glsl_always_blend": ("shader", "ignore u_variant"),
    "glsl_reflect_sign": ("shader", "reflect(-v, n)"),
    "glsl_no_texel_centres": ("shader", "half a texel"),
    "glsl_size_256": ("shader", "no hard-coded N"),
    "glsl_f_scalar": ("shader", "one channel (.r)"),
    "glsl_f_twice": ("shader", "applied twice"),
    "glsl_radiance_for_diffuse": ("shader", "env_irradiance(n)"),
}
# s_polarised_only changes the helper both tables share: both table checks fail, each naming it
BOTH_TABLES = "s_polarised_only"

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("glsl_f_scalar", "image: gold_torus", "more light"),
    ("metal_k_ignored", "image: gold_torus", "less light"),
    ("eta_inverted", "image: eta2_torus_blend", "brighter at the highlight"),
    # the dark diffuse base of a metal lost to a swapped blend: caught by the energy alone
    ("blend_variants_swapped", "image: fixed_copper_torus", "less light"),
]

CORRECT = read_correct(SUBMISSIONS)
verdict = Verdicts(LESSON).get

globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC,
                                  wrong={**WRONG, BOTH_TABLES: None}, correct=CORRECT,
                                  image_hints=IMAGE_HINTS, hints=WRONG,
                                  starter_hint=("dielectric", "expected")))



def test_one_polarisation_is_named_in_both_tables():
    v = verdict(SUBMISSIONS / BOTH_TABLES)
    for name in ("dielectric", "conductor"):
        assert any("one polarisation" in m for m in get(v, name).messages)


def test_probes_vary_every_input():
    """Every input the student's code reads takes a non-default, distinct value in some probe."""
    calls, checks = LESSON.module("calls"), LESSON.module("checks")
    scenes = [LESSON.scene(n) for n in LESSON.scenes]
    scene_sizes = {calls.table_size(sc) for sc in scenes}
    probe_sizes = {s for _, s in calls.DIELECTRIC_PROBES} | {s for *_, s in calls.CONDUCTOR_PROBES}
    assert not probe_sizes & (scene_sizes | {256}) and max(probe_sizes) > max(scene_sizes)
    assert any(s & (s - 1) for s in probe_sizes)                         # not powers of two
    etas = {e for e, _ in calls.DIELECTRIC_PROBES}
    scene_etas = {sc.material["eta"] for sc in scenes if sc.material["kind"] == "dielectric"}
    assert min(etas) < min(scene_etas) and max(etas) > max(scene_etas)
    for n, k, _ in calls.CONDUCTOR_PROBES:                               # coloured, all distinct
        assert len(set(n)) == 3 and len(set(k)) == 3 and not set(n) & set(k)
    shader_sizes = [s for *_, s in checks.PROBE_TABLES.values()]
    assert len(set(shader_sizes)) == 2 and not set(shader_sizes) & {256, *scene_sizes}
    assert len(set(checks.PROBE_DIFFUSE)) == 3
    n, v = checks.probe_inputs()
    lengths = np.linalg.norm(n, axis=1)
    assert lengths.min() < 0.9 and lengths.max() > 1.1                   # unnormalised n
    cos = np.sum(n / lengths[:, None] * v, axis=1)
    assert (cos < 0).sum() >= 8 and (np.abs(cos) < 0.05).sum() >= 16     # silhouettes, grazing


def test_scene_metals_are_the_playgrounds():
    """The scenes carry n and k as numbers (the student's sandbox has no optics); they are the
    playground's measured gold and copper."""
    for name, metal in (("gold_torus", "gold"), ("fixed_copper_torus", "copper")):
        m = LESSON.scene(name).material
        n, k = metals.metal_nk(metal)
        assert np.allclose(m["n"], n) and np.allclose(m["k"], k)


def test_tables_against_textbook_values():
    """The solution's tables: R(0°) = ((η−1)/(η+1))² (0.04 for glass, 1/9 for η = 2), F(0) = 1,
    the conductor's F0 = ((n−1)² + k²)/((n+1)² + k²), and k = 0 the dielectric."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("sol", LESSON.solution_dir / "fresnel.py")
    sol = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sol)
    t = sol.dielectric_table(1.5, 33)
    assert t[-1] == pytest.approx(0.04, abs=1e-12) and t[0] == pytest.approx(1.0, abs=1e-9)
    assert sol.dielectric_table(2.0, 5)[-1] == pytest.approx(1 / 9, abs=1e-12)
    n, k = metals.metal_nk("gold")
    assert np.allclose(sol.conductor_table(n, k, 9)[-1], metals.f0_rgb("gold"), atol=1e-12)
    assert np.allclose(sol.conductor_table((1.5,) * 3, (0.0,) * 3, 65)[:, 0],
                       brdf.fresnel_dielectric(np.linspace(0, 1, 65), 1.5), atol=1e-9)


def _pixel_and_fixed(name):
    sc = LESSON.scene(name)
    px = copy.deepcopy(sc)
    px.render["path"], px.name = "pixel", name + "_pixel"
    out = submission.render_submission(LESSON, LESSON.solution_dir, [sc, px])
    return out[name], out[px.name]


@pytest.mark.parametrize("name", ["fixed_glass_sphere_blend", "fixed_copper_torus"])
def test_1999_passes_agree_with_the_pixel_path(name):
    """The two fixed passes (diffuse, then the mirror blended over it with the named factors)
    against the same scene per pixel: measured 0.12 % and 0.06 % apart in energy, a median
    pixel 0.13 % apart; what differs is the per-vertex reflection and cosine, interpolated
    across each triangle (up to 14 % at the 95th percentile on the copper torus)."""
    fixed, pixel = _pixel_and_fixed(name)
    assert np.isfinite(fixed).all() and np.isfinite(pixel).all()
    cov = (fixed[..., 3] > 0) & (pixel[..., 3] > 0)
    a, b = fixed[..., :3][cov], pixel[..., :3][cov]
    assert abs(a.sum() / b.sum() - 1) < 0.005
    rel = np.abs(a - b).max(axis=1) / np.maximum(b.max(axis=1), 1e-3)
    assert np.median(rel) < 0.005


def test_the_two_variants_differ_where_fresnel_says():
    """Variant blend takes (1 − F)·Ld off variant add: near zero head-on for glass (F = 0.04),
    most at the rim."""
    add, blend = (submission.render_submission(LESSON, LESSON.solution_dir, [LESSON.scene(n)])[n]
                  for n in ("glass_sphere_add", "glass_sphere_blend"))
    diff = (add - blend)[..., :3].sum(-1)
    assert diff.min() > -1e-3                       # add is never darker
    h, w = diff.shape
    centre, rim = diff[h // 2 - 3:h // 2 + 3, w // 2 - 3:w // 2 + 3].mean(), diff.max()
    assert centre < 0.1 * rim


def test_white_furnace_shows_f_against_float64():
    """In the white furnace without its diffuse term the image is F: the solution's 256-entry
    table against the exact float64 term at the rasteriser's own normals (the benchmark's F
    error, as a test): within 1e-4 everywhere, grazing rim included; and the benchmark's
    float64 image (analytic environment, E/π by quadrature) matches the GPU's light to 1 %."""
    bench = LESSON.module("bench")
    sc = copy.deepcopy(LESSON.scene("glass_sphere_blend"))
    sc.table["size"] = 256
    out = submission.render_submission(LESSON, LESSON.solution_dir, [sc])
    white = submission.render_lesson_view(LESSON, LESSON.solution_dir, [sc], "fresnel")[sc.name]
    img, f, c = bench.truth(sc, (128, 4))
    cov = (img[..., 3] > 0) & (out[sc.name][..., 3] > 0)
    assert np.abs(white[..., 0] - f)[cov].max() < 1e-4
    assert (c[cov] < 0.1).any()                                # the rim is in it
    gpu = out[sc.name][..., :3][cov]
    assert abs(gpu.sum() / img[..., :3][cov].sum() - 1) < 0.01
