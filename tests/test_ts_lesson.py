"""Realistic student submissions for torrance-sparrow: each wrong one fails with the fitting hint,
each correct one (done differently from the reference solution) passes.

The submissions live in tests/submissions/torrance-sparrow/<name>/; each is the reference solution
with one change in one file.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from lesson_helpers import Verdicts, get, student_module, submission_tests
from playground.checking import lessons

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
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("shader_no_specular", "image: torus_m010", "at the highlight"),
    ("cos_beta_unguarded", "image: torus_m030", "NaN"),
    ("cos_beta_unguarded", "image: torus_m030_two_pass", "NaN"),
    # Schlick and exact Fresnel part only towards grazing incidence: the grazing scene shows it
    ("schlick_fresnel", "image: sphere_m030_grazing", "darker"),
]

CORRECT = ["float64_alt", "big_tables", "analytic_shader"]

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
    # The premise of the big_tables case: the engine takes any square table of at least 2×2 and
    # judges it against the truth at its own size.
    mod = student_module(SUBMISSIONS / "big_tables", "ts.py")
    for size in (16, 128):
        assert mod.t1_table(0.3, 1.5, size).shape == (2 * size, 2 * size)
        assert mod.t2_table(0.3, size).shape == (2 * size, 2 * size)
    shapes = {tuple(c.figures["render"]["t2_texels"])
              for c in verdict(SUBMISSIONS / "big_tables").checks if c.kind == "image"}
    sizes = {2 * int(LESSON.scene(n).table.get("size", 128)) for n in LESSON.scenes}
    assert shapes == {(s, s) for s in sizes}         # rendered with the tables as given


def test_analytic_shader_really_ignores_the_tables():
    code = "\n".join(line.split("//")[0] for line in
                     (SUBMISSIONS / "analytic_shader" / "ts.frag").read_text().splitlines())
    assert "u_t1" not in code and "u_t2" not in code
    assert "u_roughness" in code and "u_eta" in code
