"""Realistic student submissions for phong-table: each wrong one fails with the fitting hint, each
correct one (done differently from the reference solution) passes.

The submissions live in tests/submissions/phong-table/<name>/; each is the reference solution with
one change in one file.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, get, student_module, submission_tests
from playground.checking import lessons
from playground.checking.mutants import read_correct

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "phong-table"
LESSON = lessons.get("phong-table")
NUMERIC = ("table", "texcoords", "shader")

# name -> (the one numeric check that must fail, a word of its hint)
WRONG = {
    "wrong_exponent": ("table", "use the exponent argument"),
    "unclamped_negative": ("table", "negative cosines must be 0"),
    "angle_indexed": ("table", "indexed by the angle"),
    "angle_indexed_unclamped": ("table", "indexed by the angle"),
    "half_vector_unnormalised": ("texcoords", "half vector is not normalised"),
    "light_reversed_py": ("texcoords", "wrong way"),
    "reflect_sign_py": ("texcoords", "wrong sign"),
    "no_gate_py": ("texcoords", "n·l <= 0"),
    "model_swapped_py": ("texcoords", "model argument"),
    "missing_normalisation": ("shader", "normalize(n)"),
    "unclamped_diffuse": ("shader", "diffuse term goes negative"),
    "light_reversed": ("shader", "wrong way"),
    "angle_lookup": ("shader", "by the angle (acos)"),
    "half_texel": ("shader", "half a texel"),
    "reflect_sign": ("shader", "reflect(-l, n)"),
    "no_gate": ("shader", "n·l <= 0"),
    "model_swapped": ("shader", "swapped"),
    "no_specular": ("shader", "no highlight"),
    # blind spots of probes that never varied an input (issue 11), and the hints they get
    "light_color_ignored": ("shader", "light's colour is missing"),
    "ambient_lit": ("shader", "ambient term is multiplied by u_light_color"),
    "diffuse_specular_swapped": ("shader", "u_diffuse and u_specular are swapped"),
    "table_size_256_glsl": ("shader", "no hard-coded N"),
    "spec_times_nl": ("shader", "multiplied by n·l"),
    "specular_one_channel": ("shader", "uses one of its channels (.r)"),
    "table_size_ignored_256": ("table", "fewer than the 1024 asked for"),
    "srgb_table": ("table", "gamma-encoded"),
    "table_endpoint_false": ("table", "last entry is not for c = +1"),
    "texcoords_unit_interval": ("texcoords", "mapped into [0, 1]"),
    "texcoords_first_view": ("texcoords", "one view direction for every vertex"),
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("unclamped_negative", "image: torus_phong_n5", "negative"),
    ("unclamped_diffuse", "image: sphere_phong_n20_grazing", "negative"),
    ("no_specular", "image: sphere_phong_n100", "at the highlight"),
    ("no_specular", "image: sphere_phong_n20_grazing", "darker"),
]

# the correct-but-different submissions: tests/submissions/<lesson>/CORRECT, which
# `playground mutants` reads too
CORRECT = read_correct(SUBMISSIONS)

verdict = Verdicts(LESSON).get       # one check per folder for the whole module

# listed, one file changed, reference passes, starter fails, image hints, correct ones pass
globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS, hints=WRONG,
                                  starter_hint=("table", "should be 1")))



@pytest.mark.parametrize("name", ["angle_indexed", "angle_indexed_unclamped"])
def test_recognised_table_mistake_is_named_alone(name):
    # T(1) = 0 and T(-1) = 1 are symptoms of indexing by angle; the hint names the cause only.
    msgs = get(verdict(SUBMISSIONS / name), "table").messages
    assert msgs and all("indexed by the angle" in m for m in msgs), msgs
    assert not any("should be 1" in m for m in msgs)


def test_unclamped_angle_table_is_told_to_clamp_too():
    msgs = get(verdict(SUBMISSIONS / "angle_indexed_unclamped"), "table").messages
    assert all("max(c, 0)" in m for m in msgs), msgs


def test_table_2048_really_ignores_the_size():
    # The premise of the table_2048 case: a table longer than asked for is judged at its own
    # length (a shorter one fails: tests/test_bad_input.py).
    mod = student_module(SUBMISSIONS / "table_2048", "phong.py")
    assert {len(mod.phong_table(e, s)) for e, s in ((5.0, 1024), (30.0, 256))} == {2048}


def test_analytic_shader_really_ignores_the_table():
    code = "\n".join(line.split("//")[0] for line in
                     (SUBMISSIONS / "analytic_shader" / "phong.frag").read_text().splitlines())
    assert "u_table" not in code and "u_exponent" in code


# --- issue 11: the probes vary every input (the starter and the scenes: lesson_helpers) -------


def test_srgb_table_is_not_told_to_use_the_exponent():
    # An sRGB-encoded lobe falls off like cos^(n/2.2); the hint names the gamma, not the exponent.
    msgs = get(verdict(SUBMISSIONS / "srgb_table"), "table").messages
    assert msgs and not any("exponent argument" in m for m in msgs), msgs


def test_unit_interval_and_ungated_coordinates_get_different_hints():
    a = set(get(verdict(SUBMISSIONS / "texcoords_unit_interval"), "texcoords").messages)
    b = set(get(verdict(SUBMISSIONS / "no_gate_py"), "texcoords").messages)
    assert a and b and not a & b


def test_probes_vary_every_input():
    """Every input the student's code reads takes a non-default, distinct value in some probe."""
    calls, checks = LESSON.module("calls"), LESSON.module("checks")
    common = {256, 1024}
    scene_sizes = {calls.table_size(LESSON.scene(n)) for n in LESSON.scenes}
    probe_sizes = {s for _, s in calls.TABLE_PROBES}
    assert probe_sizes - common - scene_sizes and max(probe_sizes) > max(scene_sizes)
    shader_sizes = [s for _, s in checks.PROBE_SHADER.values()]
    assert len(set(shader_sizes)) == len(shader_sizes) and not set(shader_sizes) & common
    mat = checks.PROBE_MATERIAL
    colours = [tuple(mat[k]) for k in ("ambient", "diffuse", "specular", "light_color")]
    assert len(set(colours)) == 4 and all(len(set(c)) == 3 for c in colours)   # coloured
    channels = [x for c in colours for x in c]      # no channel 1 or shared: a white light, a
    assert len(set(channels)) == 12 and 1.0 not in channels   # k_s = 1, one channel all tell
    assert max(mat["light_color"]) > 1                                         # not unit
    for lights in calls.PROBE_LIGHTS.values():
        assert len(lights) >= 2
        n, l, v, scale = calls.probe_inputs(lights)
        assert len(np.unique(np.round(l, 6), axis=0)) >= 2
        assert len(np.unique(np.round(v, 6), axis=0)) > len(v) // 2          # v per vertex
        assert scale.min() < 0.9 and scale.max() > 1.1                       # unnormalised n


def test_a_mistake_the_probe_cannot_tell_apart_names_nothing():
    from playground.checking.diagnosis import name_mistake
    got = np.zeros(4)
    assert name_mistake(got, {"a": np.zeros(4), "b": np.zeros(4)}, 0.01, 1.0) is None
    assert name_mistake(got, {"a": np.zeros(4), "b": np.ones(4)}, 0.01, 1.0) == ("a", 0.0)
    assert name_mistake(got, {"a": np.full(4, 0.02)}, 0.01, 1.0) is None     # outside the bound


def test_the_pack_carries_no_shader_to_copy():
    """Outside solution/ (left out of the student pack) no GLSL file defines shade(), but the
    starter's: no solution, or a solution plus a few uniforms, to copy."""
    found = [p.relative_to(LESSON.path) for p in LESSON.path.rglob("*")
             if p.suffix in (".glsl", ".frag", ".vert") and "vec3 shade(" in p.read_text()
             and p.relative_to(LESSON.path).parts[0] not in ("solution", "starter")]
    assert not found
