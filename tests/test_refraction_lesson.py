"""Lesson refraction: realistic student submissions — each wrong one fails with the fitting hint,
each correct one (done differently from the reference solution) passes — and the lesson's own
claims: Snell's law by hand agrees with GLSL's refract() and float64, the critical angle, no
lookup along a zero vector, and how far the single interface is from the exact path.

The submissions live in tests/submissions/refraction/<name>/; each is the reference solution
with one change.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, get, submission_tests
from playground.checking import lessons
from playground.checking.mutants import read_correct
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.engine import images
from playground.optics import brdf

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "refraction"
LESSON = lessons.get("refraction")
NUMERIC = ("refract", "fresnel", "shade")

# name -> (the one GLSL check that must fail, a word of its hint)
WRONG = {
    "refract_builtin_eta_not_inverted": ("refract", "eta is inverted"),
    "refract_sign": ("refract", "points back out"),
    "refract_tir_reflects": ("refract", "return vec3(0.0)"),
    "refract_builtin_v_not_negated": ("refract", "refract(-v, n, 1.0 / eta)"),
    "refract_builtin_normal_flipped": ("refract", "wrong side"),
    "fresnel_schlick": ("fresnel", "Schlick"),
    "fresnel_s_only": ("fresnel", "one polarisation"),
    "fresnel_tir_zero": ("fresnel", "F is 1"),
    "fresnel_eta_inverted": ("fresnel", "eta is inverted"),
    "shade_no_fresnel": ("shade", "no reflection"),
    "shade_weights_swapped": ("shade", "swapped"),
    "shade_additive": ("shade", "not weighted by 1 - F"),
    "shade_t_sign": ("shade", "uses -t"),
    "shade_eta_inverted": ("shade", "1/u_eta"),
    "shade_reflect_sign": ("shade", "wrong sign"),
    "shade_tir_unhandled": ("shade", "zero vector"),
}
# NaN from sqrt(k < 0) in refract_dir() reaches shade() too, which says so with the same cause
NAN = {"refract_tir_unchecked": ("refract", "sqrt() of a negative k")}

IMAGE_HINTS = [
    ("shade_no_fresnel", "image: sphere_eta15", "less light"),
    ("fresnel_schlick", "image: snells_window", "light"),
]

CORRECT = read_correct(SUBMISSIONS)
verdict = Verdicts(LESSON).get

globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC,
                                  wrong={**WRONG, **NAN}, correct=CORRECT,
                                  image_hints=IMAGE_HINTS, hints=WRONG,
                                  starter_hint=("refract", "expected")))



def test_nan_from_an_unchecked_square_root_is_named():
    v = verdict(SUBMISSIONS / "refract_tir_unchecked")
    assert any("sqrt() of a negative k" in m for m in get(v, "refract").messages)
    assert any("NaN" in m for m in get(v, "shade").messages)


def test_probes_vary_every_input():
    checks = LESSON.module("checks")
    v, n, eta = checks.probe_inputs()
    c = np.sum(v * n, -1)
    assert np.allclose(np.linalg.norm(v, axis=1), 1) and c.min() >= 0
    assert {1.0} < set(np.round(eta, 6)) and (eta < 1).sum() > 40 and (eta > 1.9).sum() > 40
    tir = (1 - (1 - c * c) / eta ** 2) < 0
    assert tir.sum() >= 12 and (c < 0.02).sum() >= 16 and (c > 1 - 1e-9).sum() >= 4
    scene_etas = {LESSON.scene(s).material["eta"] for s in LESSON.scenes}
    assert not set(checks.SHADE_ETAS) & scene_etas and min(checks.SHADE_ETAS) < 1


def _ctx(folder):
    return Context(LESSON, folder, StudentRun(), [])


def test_snell_by_hand_agrees_with_glsl_refract_and_float64():
    """The solution's refract_dir() and GLSL's own refract() (the refract_builtin submission)
    on the probe's rows, against each other (float32 on the GPU) and against float64."""
    probe, checks = LESSON.module("passes").probe, LESSON.module("checks")
    v, n, eta = checks.probe_inputs()
    mine = probe(_ctx(LESSON.solution_dir), 0, v, n, eta)
    glsl = probe(_ctx(SUBMISSIONS / "refract_builtin"), 0, v, n, eta)
    exact = brdf.refract(-v, n, 1 / eta)
    assert np.abs(mine - glsl).max() < 1e-5 and np.abs(mine - exact).max() < 5e-5   # float32
    tir = ~exact.any(axis=1)
    assert tir.sum() >= 12 and not mine[tir].any()                  # exactly zero under TIR
    assert np.allclose(np.linalg.norm(mine[~tir], axis=1), 1, atol=1e-5)
    # Snell: η sin θ_t = sin θ_i, and t stays in the plane of v and n
    sin_i = np.linalg.norm(np.cross(n, v), axis=1)[~tir]
    sin_t = np.linalg.norm(np.cross(-n, mine), axis=1)[~tir]
    assert np.allclose(eta[~tir] * sin_t, sin_i, atol=1e-5)
    assert np.abs(np.sum(np.cross(n, v) * mine, axis=1)).max() < 1e-5


def test_critical_angle_from_inside_glass():
    """From inside glass (η = 1/1.5) total internal reflection starts at arcsin(1/1.5) =
    41.81°: F = 1 and t = 0 just past it, F < 1 and t ≠ 0 just short of it, on the GPU."""
    probe = LESSON.module("passes").probe
    theta = np.radians(np.degrees(np.arcsin(1 / 1.5)) + np.array([-0.05, 0.05]))
    n = np.tile([0.0, 0.0, 1.0], (2, 1))
    v = np.stack([np.sin(theta), 0 * theta, np.cos(theta)], 1)
    ctx = _ctx(LESSON.solution_dir)
    t, f = probe(ctx, 0, v, n, 1 / 1.5), probe(ctx, 1, v, n, 1 / 1.5)[:, 0]
    assert np.degrees(np.arcsin(1 / 1.5)) == pytest.approx(41.81, abs=0.005)
    assert t[0].any() and f[0] < 1 and not t[1].any() and f[1] == 1.0


def test_eta_one_neither_bends_nor_reflects():
    probe, checks = LESSON.module("passes").probe, LESSON.module("checks")
    v, n, _ = checks.probe_inputs()
    ctx = _ctx(LESSON.solution_dir)
    assert np.abs(probe(ctx, 0, v, n, 1.0) + v).max() < 1e-4       # t = -v (float32 at grazing)
    assert np.abs(probe(ctx, 1, v, n, 1.0)).max() < 1e-3   # F = 0 (float32: 4e-4 at grazing, 0/0)


def _refs(a, b):
    x, y = (images.read(LESSON.reference_dir / f"{s}.exr") for s in (a, b))
    cov = (x[..., 3] > 0) & (y[..., 3] > 0)
    rel = np.abs(x - y)[..., :3].max(-1) / np.maximum(y[..., :3].max(-1), 1e-3)
    return x, y, cov, rel


def test_single_interface_against_the_exact_path():
    """Where the paper's approximation is good enough (the lesson text's figures): on the glass
    sphere within a fifth of the radius of the centre, a median 6 % from the exact path; over
    the whole sphere 44 % and 45 % too little light (the exact ball lens turns the view upside
    down and gathers the sun); through the slab, which the exact path crosses without bending,
    62 % too little light at 45° and 13 % straight on."""
    x, y, cov, rel = _refs("sphere_eta15", "sphere_exact_eta15")
    assert np.isfinite(x).all() and np.isfinite(y).all()
    h, w = rel.shape
    yy, xx = np.mgrid[:h, :w]
    centre = cov & (np.hypot(xx - w / 2 + 0.5, yy - h / 2 + 0.5) < 10)
    assert np.median(rel[centre]) < 0.1 and np.median(rel[cov]) > 0.3
    assert x[..., :3][cov].sum() < 0.7 * y[..., :3][cov].sum()
    x, y, cov, rel = _refs("slab_tilted_single", "slab_tilted_exact")
    assert x[..., :3][cov].sum() < 0.5 * y[..., :3][cov].sum()
    x, y, cov, rel = _refs("slab_straight_single", "slab_straight_exact")
    assert 0.8 * y[..., :3][cov].sum() < x[..., :3][cov].sum() < 0.95 * y[..., :3][cov].sum()


def test_a_changed_signature_is_named_not_a_compile_error_elsewhere(tmp_path):
    """A student who drops fresnel()'s eta gets the signature the starter declares and theirs,
    from the one check every lesson's GLSL goes through (Context.glsl_with)."""
    from lesson_helpers import copy_solution, edit, messages, run_check
    folder = copy_solution(LESSON, tmp_path)
    from playground.checking import checker
    assert checker.check(LESSON, folder, None, with_flip=False).passed   # complete, then edited
    edit(folder / "refraction.frag", "float fresnel(float c, float eta)", "float fresnel(float c)")
    msg = messages(run_check(LESSON, folder), "refract")
    assert "must define `float fresnel(float c, float eta)`" in msg
    assert "yours is `float fresnel(float c)`" in msg


@pytest.mark.parametrize("name", ["sphere_exact_eta15", "slab_tilted_exact", "slab_straight_exact",
                                  "sphere_eta15"])
def test_float64_tracer_agrees_with_the_gpu(name):
    """The benchmark's float64 truth (the same paths in numpy through the analytic environment)
    against the GPU's (through its 64² cube map): the median pixel within 2 % (measured 1.1 %,
    0.01 %, 0.02 %, 0.02 %) and the light within 2 % (0.6 %, 0.1 %, 1.2 %, 1.4 %); what differs
    is the map's blur of the sky's thin grid lines."""
    sc = LESSON.scene(name)
    ref = LESSON.module("bench").truth(sc)
    img = LESSON.module("passes").render(sc, Context(LESSON, LESSON.solution_dir, StudentRun(), []))
    assert np.isfinite(ref).all() and np.isfinite(img).all()
    cov = (img[..., 3] > 0) & (ref[..., 3] > 0)
    a, b = img[..., :3][cov], ref[..., :3][cov]
    assert np.median(np.abs(a - b).max(-1) / np.maximum(b.max(-1), 1e-3)) < 0.02
    assert abs(a.sum() / b.sum() - 1) < 0.02


@pytest.mark.parametrize("name", ["slab_straight_exact", "slab_tilted_exact"])
@pytest.mark.parametrize("depth", [1, 2, 3, 8])
def test_slab_exits_sum_what_the_general_loop_traces(name, depth):
    """exact_main.frag sums a slab's exits face by face and looks the environment up twice; the
    general loop (exit_hit() at every inner meeting, which still knows the slab) looks it up at
    every hit. The same image, to float32 rounding, at every depth."""
    import copy
    import dataclasses
    from playground.engine import render as rnd
    sc = copy.deepcopy(LESSON.scene(name))
    sc.extra.setdefault("trace", {})["depth"] = depth
    ctx = Context(LESSON, LESSON.solution_dir, StudentRun(), [])
    passes, target, own = LESSON.module("passes").build(sc, ctx)
    main = passes[0].pipeline.fragment[-1]
    assert main.text.count("if (u_object == 1) {") == 1, "exact_main.frag's slab branch moved"
    loop = dataclasses.replace(main, text=main.text.replace("if (u_object == 1) {", "if (false) {"))
    general = dataclasses.replace(passes[0].pipeline,
                                  fragment=passes[0].pipeline.fragment[:-1] + (loop,))
    summed = rnd.run_passes((passes, target, own))
    passes, target, own = LESSON.module("passes").build(sc, ctx)
    traced = rnd.run_passes(([dataclasses.replace(passes[0], pipeline=general)], target, own))
    assert np.isfinite(summed).all() and np.isfinite(traced).all()
    assert (summed[..., 3] > 0).mean() > 0.5                        # the slab fills the view
    rel = np.abs(summed - traced).max(-1) / np.maximum(np.abs(traced).max(-1), 1e-3)
    assert rel.max() < 1e-4, f"depth {depth}: closed form and loop differ by {rel.max():.2e}"
