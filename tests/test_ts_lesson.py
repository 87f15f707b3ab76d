"""Realistic student submissions for torrance-sparrow: each wrong one fails with the fitting hint,
each correct one (done differently from the reference solution) passes.

The submissions live in tests/submissions/torrance-sparrow/<name>/; each is the reference solution
with one change in one file.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, get, student_module, submission_tests
from playground.checking import lessons
from playground.checking.mutants import read_correct

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "torrance-sparrow"
LESSON = lessons.get("torrance-sparrow")
NUMERIC = ("t1", "t2", "texcoords", "shader")

# name -> {numeric check that must fail: a word of its hint}. One check per mistake, except
# pi_vs_4_form: the modern normalisation moves a factor between the two tables (T1 gets 1/π, T2 gets
# 1/4 for 1/π), so both tables are wrong and both t1 and t2 fail, each naming its own half.
WRONG = {
    "pi_vs_4_form": {"t1": "D/π is the modern normalisation",
                     "t2": "G/(4 cos β) is the modern microfacet normalisation"},
    "d_not_normalised": {"t1": "D is not normalised"},
    "schlick_fresnel": {"t1": "Schlick's approximation"},
    "t1_transposed": {"t1": "your table is transposed"},
    "t2_transposed": {"t2": "your table is transposed"},
    "cos_beta_unguarded": {"t2": "G/(π cos β) is 0/0"},
    "g_uses_nh": {"texcoords": "cos α is n·l, not n·h"},
    "f_by_nv": {"texcoords": "h·l, not n·v"},
    "unnormalised_normals": {"texcoords": "normalise the normals"},
    "shader_half_texel": {"shader": "half a texel"},
    "shader_no_normalize": {"shader": "normalize(n)"},
    "shader_lookup_swapped": {"shader": "u_t1 is looked up with its coordinates swapped"},
    "shader_t2_lookup_swapped": {"shader": "u_t2 is looked up with its coordinates swapped"},
    "shader_lookups_swapped": {"shader": "the tables are looked up with their coordinates swapped"},
    "shader_no_specular": {"shader": "no highlight"},
    # blind spots of probes that never varied an input (issue 11), and the hints they get
    "shader_light_color_ignored": {"shader": "light's colour is missing"},
    "shader_specular_ignored": {"shader": "not multiplied by u_specular"},
    "shader_t2_size_for_both": {"shader": "each table has its own size"},
    "shader_size_256": {"shader": "no hard-coded N"},
    "shader_spec_times_cos_alpha": {"shader": "multiplied by cos α"},
    "shader_diffuse_one_channel": {"shader": "uses one of its channels (.r)"},
    "t2_edge_not_zero": {"t2": "T2 must be 0 where cos β = 0"},
    "g1_k_equals_m": {"t2": "k is m √(2/π), not m"},
    "t1_size_ignored_256": {"t1": "fewer than the 1024 × 1024 asked for"},
    "t1_eta_ignored": {"t1": "ignores the eta argument"},
    "texcoords_first_view": {"texcoords": "one view direction for every vertex"},
    "texcoords_clamped": {"texcoords": "clamped to [0, 1]"},
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("shader_no_specular", "image: torus_m010", "at the highlight"),
    ("cos_beta_unguarded", "image: torus_m030", "NaN"),
    ("cos_beta_unguarded", "image: torus_m030_two_pass", "NaN"),
    # Schlick and exact Fresnel part only towards grazing incidence: the grazing scene shows it
    ("schlick_fresnel", "image: sphere_m030_grazing", "darker"),
]

# the correct-but-different submissions: tests/submissions/<lesson>/CORRECT, which
# `playground mutants` reads too
CORRECT = read_correct(SUBMISSIONS)

verdict = Verdicts(LESSON).get       # one check per folder for the whole module

# listed, one file changed, reference passes, starter fails, image hints, correct ones pass
globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS,
                                  starter_hint=("shader", "no highlight")))


@pytest.mark.parametrize("name", sorted(WRONG))
def test_wrong_submission_fails_with_fitting_hint(name):
    v = verdict(SUBMISSIONS / name)
    assert not v.passed
    for check_name, keyword in WRONG[name].items():
        c = get(v, check_name)
        assert not c.passed, check_name
        # every table / probe the mistake shows in is recognised, not just one of them
        assert c.messages and all(keyword in m for m in c.messages), c.messages
    # One mistake in one place: the other numeric checks still pass, so the student looks where
    # the mistake is.
    others = {n: get(v, n).messages for n in NUMERIC
              if n not in WRONG[name] and not get(v, n).passed}
    assert not others, others


def test_big_tables_really_ignore_the_size():
    # The premise of the big_tables case: the engine takes any square table of at least the size
    # asked for and judges it against the truth at its own size (a smaller one fails:
    # tests/test_ts_bad_input.py).
    mod = student_module(SUBMISSIONS / "big_tables", "ts.py")
    for size in (16, 128):
        assert mod.t1_table(0.3, 1.5, size).shape == (2 * size, 2 * size)
        assert mod.t2_table(0.3, size).shape == (2 * size, 2 * size)
    shapes = {tuple(c.figures["render"]["t2_texels"])
              for c in verdict(SUBMISSIONS / "big_tables").checks if c.kind == "image"}
    calls = LESSON.module("calls")
    sizes = {2 * calls.table_size(LESSON.scene(n)) for n in LESSON.scenes}
    assert shapes == {(s, s) for s in sizes}         # rendered with the tables as given


def test_analytic_shader_really_ignores_the_tables():
    code = "\n".join(line.split("//")[0] for line in
                     (SUBMISSIONS / "analytic_shader" / "ts.frag").read_text().splitlines())
    assert "u_t1" not in code and "u_t2" not in code
    assert "u_roughness" in code and "u_eta" in code


# --- issue 11: the probes vary every input (the starter and the scenes: lesson_helpers) -------


def test_probes_vary_every_input():
    """Every input the student's code reads takes a non-default, distinct value in some probe."""
    calls, checks = LESSON.module("calls"), LESSON.module("checks")
    scenes = [LESSON.scene(n) for n in LESSON.scenes]
    common = {128, 256, 1024}
    scene_sizes = {LESSON.module("calls").table_size(sc) for sc in scenes}
    assert calls.T1_PROBE[2] != calls.T2_PROBE[1]
    assert not {calls.T1_PROBE[2], calls.T2_PROBE[1]} & (common | scene_sizes)
    assert calls.T1_PROBE[1] not in {float(sc.material.get("eta", 1.5)) for sc in scenes}
    runs = checks.probe_runs()
    shapes = [(t1.shape, t2.shape) for _, _, _, _, t1, t2 in runs]
    assert any(s1[0] == 1 for s1, _ in shapes)                    # T1 as one row, 1 × N
    for s1, s2 in shapes:
        assert s1[1] != s2[1] and not {s1[1], s2[1]} & common      # T1 and T2 sizes differ
    mat = checks.PROBE_MATERIAL
    colours = [tuple(mat[k]) for k in ("ambient", "diffuse", "specular", "light_color")]
    assert len(set(colours)) == 4 and all(len(set(c)) == 3 for c in colours)   # coloured
    channels = [x for c in colours for x in c]      # no channel 1 or shared: a white light, a
    assert len(set(channels)) == 12 and 1.0 not in channels   # k_s = 1, one channel all tell
    assert max(mat["light_color"]) > 1 and mat["specular"] != [1.0, 1.0, 1.0]
    _, n, l, v, _, _ = runs[0]
    assert len(np.unique(np.round(l, 6), axis=0)) >= 4
    assert len(np.unique(np.round(v, 6), axis=0)) > len(v) // 2               # v per row
    assert np.any(np.all(np.isclose(l, -v), axis=1))                           # l = −v
    lengths = np.linalg.norm(n, axis=1)
    assert lengths.min() < 0.9 and lengths.max() > 1.1                         # unnormalised n


def test_shader_no_gate_really_has_no_branch():
    code = (SUBMISSIONS / "shader_no_gate" / "ts.frag").read_text()
    assert "if (" not in code and "> 0.0 &&" not in code


def test_the_pack_carries_no_shader_to_copy():
    """Outside solution/ (left out of the student pack) no GLSL file defines shade(), but the
    starter's: no solution, or a solution plus a few uniforms, to copy."""
    found = [p.relative_to(LESSON.path) for p in LESSON.path.rglob("*")
             if p.suffix in (".glsl", ".frag", ".vert") and "vec3 shade(" in p.read_text()
             and p.relative_to(LESSON.path).parts[0] not in ("solution", "starter")]
    assert not found


def test_the_solutions_fresnel_is_exact_and_finite_past_the_critical_angle():
    """The solution's own fresnel(): NaN for η < 1 past the critical angle (g² < 0) before."""
    import numpy as np
    from playground.optics import brdf
    sol = student_module(LESSON.solution_dir, "ts.py")
    c = np.linspace(0.0, 1.0, 2001)
    for eta in (1 / 1.5, 0.5, 1.33, 1.5, 2.4):
        f = sol.fresnel(c, eta)
        assert np.isfinite(f).all(), eta
        assert np.allclose(f, brdf.fresnel_dielectric(c, eta), atol=1e-12), eta


def test_the_table_truth_is_made_while_the_child_runs_once_and_read_only():
    """Every table truth a check judges with is made by early_checks (while the student's child
    still works), once a process: the numeric checks find each made, the values brdf's on the
    grid, and the kept arrays cannot be written."""
    from playground.checking import checker
    from playground.optics import brdf
    truth, calls, checks = (LESSON.module(m) for m in ("truth", "calls", "checks"))
    requests = calls.table_requests([LESSON.scene(n) for n in LESSON.scenes])
    # the probe's one-row T1 (run B) is made from its two rows alone (t1_row_truth)
    probe = {"t1": {(checks.PROBE_M, checks.PROBE_ETA, checks.PROBE_A_SIZES[0])},
             "t2": {(checks.PROBE_M, checks.PROBE_A_SIZES[1]),
                    (checks.PROBE_M, checks.PROBE_B_SIZES[1])}}
    for fn in (truth.t1_truth, truth.t2_truth):
        fn.cache_clear()
    assert checker.check(LESSON, LESSON.solution_dir, None, with_flip=False).passed
    for which, fn in (("t1", truth.t1_truth), ("t2", truth.t2_truth)):
        asked = {args for w, _, args in requests if w == which}
        info = fn.cache_info()
        # made once each (the shader probe's too), and found made by the numeric checks
        assert info.misses == len(asked | probe[which]) and info.hits >= len(asked), info
        table = fn(*sorted(asked)[0])
        assert not table.flags.writeable and fn(*sorted(asked)[0]) is table
    m, eta, size = sorted(a for w, _, a in requests if w == "t1")[0]
    c = np.linspace(0.0, 1.0, size)
    np.testing.assert_array_equal(truth.t1_truth(m, eta, size),
                                  brdf.t1(c[:, None], c[None, :], m, eta))


def test_a_one_row_t1_is_the_collapsed_table():
    """t1_row_truth (the shader probe's one-row T1, from two rows) is what collapsing the whole
    table gives, bit for bit, at cos θ on a texel, between two and at the ends."""
    truth, passes = LESSON.module("truth"), LESSON.module("passes")
    for ct in (0.0, 0.37, 0.5, 0.8123, 1.0):
        np.testing.assert_array_equal(truth.t1_row_truth(0.3, 1.45, 65, ct),
                                      passes.collapse_t1(truth.t1_truth(0.3, 1.45, 65), ct))


def test_a_check_reads_and_validates_each_scene_once(monkeypatch):
    """The checker and the lesson's hooks share the Context's scenes: one validated load of each
    scene a check (the early and numeric checks had each loaded them all again)."""
    from playground.checking import checker
    from playground.checking.lessons import Lesson
    loads = []
    real = Lesson.scene
    monkeypatch.setattr(Lesson, "scene", lambda self, name, validate=True: (
        loads.append(name) if validate else None) or real(self, name, validate))
    assert checker.check(LESSON, LESSON.solution_dir, None, with_flip=False).passed
    assert sorted(loads) == sorted(LESSON.scenes)
