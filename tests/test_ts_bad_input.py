"""Broken torrance-sparrow submissions: the check fails with a message that says what to fix, and
never raises.

Each case copies the reference solution into tmp_path and breaks one thing.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import lesson_helpers
from lesson_helpers import (copy_solution, edit, glsl_files_named, messages, passed,
                            pixel_path_scenes)
from playground.checking import checker, lessons

LESSON = lessons.get("torrance-sparrow")
NUMERIC = ("t1", "t2", "texcoords", "shader")
PIXEL_PATH = pixel_path_scenes(LESSON)
PATH_1999 = [n for n in LESSON.scenes if n not in PIXEL_PATH]     # these use texcoords, not ts.frag


@pytest.fixture
def sub(tmp_path) -> Path:
    return copy_solution(LESSON, tmp_path)


def run_check(folder) -> checker.Verdict:
    return lesson_helpers.run_check(LESSON, folder)


def table_sizes() -> set[int]:
    return {LESSON.module("calls").table_size(LESSON.scene(n)) for n in LESSON.scenes}


def test_assumptions():
    assert PIXEL_PATH and PATH_1999


def test_t1_table_1d(sub):
    edit(sub / "ts.py", "    return fresnel(c, eta)[:, None] * beckmann(c, m)[None, :]\n",
         "    return fresnel(c, eta) * beckmann(c, m)\n")
    v = run_check(sub)
    msg = messages(v, "t1")
    assert "t1_table" in msg and "must be a 2-D array" in msg
    for size in table_sizes():
        assert f"shape ({size},)" in msg, size
    for name in LESSON.scenes:                      # every path needs T1
        img = messages(v, f"image: {name}")
        assert "not rendered" in img and "2-D" in img
    assert all(passed(v, n) for n in ("t2", "texcoords", "shader"))


def test_table_smaller_than_asked_fails(sub):
    # The lesson states the sizes it checks: a 2 × 2 T1 is not judged at its own size, it is too
    # small, for the scenes (whose images are then not rendered) and for the probe.
    edit(sub / "ts.py", "    return fresnel(c, eta)[:, None] * beckmann(c, m)[None, :]\n",
         "    c = c[[0, -1]]\n    return fresnel(c, eta)[:, None] * beckmann(c, m)[None, :]\n")
    v = run_check(sub)
    msg = messages(v, "t1")
    for size in table_sizes() | {LESSON.module("calls").T1_PROBE[2]}:
        assert f"returned 2 × 2 entries, fewer than the {size} × {size} asked for" in msg, size
    for name in LESSON.scenes:
        size = LESSON.module("calls").table_size(LESSON.scene(name))
        assert f"fewer than the scene's {size} × {size}" in messages(v, f"image: {name}")
    assert all(passed(v, n) for n in ("t2", "texcoords", "shader"))


def test_non_square_table(sub):
    edit(sub / "ts.py", "    t[:, 0] = 0.0\n    return t\n",
         "    t[:, 0] = 0.0\n    return t[:, ::2]\n")
    v = run_check(sub)
    msg = messages(v, "t2")
    assert "must be square" in msg
    for size in table_sizes():
        assert f"({size}, {(size + 1) // 2})" in msg, size           # t[:, ::2]
    assert all(passed(v, n) for n in ("t1", "texcoords", "shader"))


def test_texcoords_three_columns(sub):
    edit(sub / "ts.py", "cos(h, l), cos(n, h), cos(n, l), cos(n, v)]",
         "cos(h, l), cos(n, h), cos(n, l)]")
    v = run_check(sub)
    msg = messages(v, "texcoords")
    shapes = re.findall(r"must have shape \((\d+), 4\); yours has \((\d+), 3\)", msg)
    assert shapes and all(a == b for a, b in shapes), msg
    for name in PATH_1999:
        img = messages(v, f"image: {name}")
        assert "not rendered" in img and "shape" in img
    for name in PIXEL_PATH:                         # the per-pixel path does not use texcoords
        assert passed(v, f"image: {name}"), name
    assert all(passed(v, n) for n in ("t1", "t2", "shader"))


def test_glsl_compile_error_names_student_line(sub):
    line = edit(sub / "ts.frag", "float ca = dot(n, l)", "float ca = dot(n, light)")
    v = run_check(sub)
    msg = messages(v, "shader")
    assert "does not compile" in msg
    assert f"ts.frag:{line}:" in msg, msg
    assert "light" in msg and "undeclared" in msg
    # Only the student's file is named, and by its own line numbers.
    named = glsl_files_named(msg)
    assert named == {"ts.frag"}, named
    for name in PIXEL_PATH:
        assert f"ts.frag:{line}:" in messages(v, f"image: {name}")
    for name in PATH_1999:                          # the 1999 paths use fixed-function stages
        assert passed(v, f"image: {name}"), name
    assert all(passed(v, n) for n in ("t1", "t2", "texcoords"))


def test_exception_in_t2_table_names_file_and_line(sub):
    line = edit(sub / "ts.py", "    t[0, :] = 0.0\n", "    t[size, :] = 0.0\n")
    v = run_check(sub)
    msg = messages(v, "t2")
    assert f"ts.py:{line} in t2_table" in msg and "IndexError" in msg, msg
    for name in LESSON.scenes:
        img = messages(v, f"image: {name}")
        assert "not rendered" in img and f"ts.py:{line}" in img
    assert all(passed(v, n) for n in ("t1", "texcoords", "shader"))
