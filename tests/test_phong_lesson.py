"""Realistic student submissions for phong-table: each wrong one fails with the fitting hint, each
correct one (done differently from the reference solution) passes.

The submissions live in tests/submissions/phong-table/<name>/; each is the reference solution with
one change in one file.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from lesson_helpers import Verdicts, get, student_module, submission_tests
from playground.checking import lessons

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
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("unclamped_negative", "image: torus_phong_n5", "negative"),
    ("unclamped_diffuse", "image: sphere_phong_n20_grazing", "negative"),
    ("no_specular", "image: sphere_phong_n100", "at the highlight"),
    ("no_specular", "image: sphere_phong_n20_grazing", "darker"),
]

CORRECT = ["float64_table", "table_2048", "analytic_shader"]

verdict = Verdicts(LESSON).get       # one check per folder for the whole module

# listed, one file changed, reference passes, starter fails, image hints, correct ones pass
globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS,
                                  starter_hint=("table", "should be 1")))


@pytest.mark.parametrize("name", sorted(WRONG))
def test_wrong_submission_fails_with_fitting_hint(name):
    check_name, keyword = WRONG[name]
    v = verdict(SUBMISSIONS / name)
    assert not v.passed
    c = get(v, check_name)
    assert not c.passed
    assert c.messages and any(keyword in m for m in c.messages), c.messages
    # One mistake in one place: the other numeric checks still pass, so the student looks where
    # the mistake is.
    others = {n: get(v, n).messages for n in NUMERIC if n != check_name and not get(v, n).passed}
    assert not others, others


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
    # The premise of the table_2048 case: the engine accepts any table length >= 2.
    mod = student_module(SUBMISSIONS / "table_2048", "phong.py")
    assert {len(mod.phong_table(e, s)) for e, s in ((5.0, 1024), (30.0, 256))} == {2048}


def test_analytic_shader_really_ignores_the_table():
    code = "\n".join(line.split("//")[0] for line in
                     (SUBMISSIONS / "analytic_shader" / "phong.frag").read_text().splitlines())
    assert "u_table" not in code and "u_exponent" in code
