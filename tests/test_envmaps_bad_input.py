"""Broken envmaps submissions and inputs: the check fails with a message that says what to fix and
never raises; `playground render --env` rejects bad environment files in one paragraph.

Each case copies the reference solution into tmp_path and breaks one thing.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lesson_helpers
from lesson_helpers import copy_solution, edit, glsl_files_named, messages, passed
from playground.engine import images
from playground.checking import lessons

LESSON = lessons.get("envmaps")
CALLS = LESSON.module("calls")
MAPS = ("sphere_map", "cube_map", "paraboloid_map")


def scenes_of(kind):
    return [n for n in LESSON.scenes if CALLS.map_spec(LESSON.scene(n))["kind"] == kind]


@pytest.fixture
def sub(tmp_path) -> Path:
    return copy_solution(LESSON, tmp_path)


def run_check(folder):
    return lesson_helpers.run_check(LESSON, folder)


def test_glsl_compile_error_names_student_line(sub):
    line = edit(sub / "lookup.frag", "return 2.0 * dot(n, v) * n - v;",
                "return 2.0 * dot(n, view) * n - v;")
    v = run_check(sub)
    msg = messages(v, "lookup")
    assert "does not compile" in msg and f"lookup.frag:{line}:" in msg, msg
    assert glsl_files_named(msg) == {"lookup.frag"}
    for name in LESSON.scenes:
        # the per-pixel path compiles the student's shader; the 1999 path does not use it
        if LESSON.scene(name).render["path"] == "pixel":
            img = messages(v, f"image: {name}")
            assert f"lookup.frag:{line}:" in img and "not rendered" in img
        else:
            assert passed(v, f"image: {name}"), name
    assert all(passed(v, m) for m in MAPS)


def test_exception_in_a_builder_names_file_and_line(sub):
    line = edit(sub / "maps.py", "    halves = []\n", "    halves = []\n    halves[2]\n")
    v = run_check(sub)
    msg = messages(v, "paraboloid_map")
    assert f"maps.py:{line + 1} in paraboloid_map" in msg and "IndexError" in msg, msg
    for name in scenes_of("paraboloid"):
        assert "not rendered" in messages(v, f"image: {name}")
    assert all(passed(v, m) for m in ("sphere_map", "cube_map", "lookup"))
    for name in scenes_of("cube") + scenes_of("sphere"):
        assert passed(v, f"image: {name}"), name


def test_nan_map(sub):
    edit(sub / "maps.py", "    return np.stack(faces)\n",
         "    faces = np.stack(faces)\n    faces[2, 3, 4] = np.nan\n    return faces\n")
    v = run_check(sub)
    msg = messages(v, "cube_map")
    assert "NaN or Inf" in msg and "cube_map" in msg
    for name in scenes_of("cube"):
        assert "not rendered" in messages(v, f"image: {name}")


def test_wrong_shape(sub):
    edit(sub / "maps.py", "    return np.stack(halves)\n", "    return np.concatenate(halves)\n")
    v = run_check(sub)
    msg = messages(v, "paraboloid_map")
    assert "must be a 4-D array" in msg and "(128, 64, 3)" in msg, msg


def test_strings_instead_of_numbers(sub):
    edit(sub / "maps.py", "    return np.stack(halves)\n", "    return [['front'], ['back']]\n")
    v = run_check(sub)
    assert "numpy array of numbers" in messages(v, "paraboloid_map")


def test_lookup_returning_nan_everywhere(sub):
    edit(sub / "lookup.frag", "    float back = r.z < 0.0 ? 1.0 : 0.0;",
         "    float back = r.z < 0.0 ? 1.0 : 0.0;\n    r *= uintBitsToFloat(0x7fc00000u);  // NaN")
    v = run_check(sub)
    assert "NaN/Inf" in messages(v, "lookup")
    for name in scenes_of("paraboloid"):
        if LESSON.scene(name).render["path"] == "pixel":
            assert "NaN" in messages(v, f"image: {name}"), name


def test_missing_lookup_frag(sub):
    (sub / "lookup.frag").unlink()
    v = run_check(sub)
    assert "lookup.frag" in messages(v, "files")
    assert "missing" in messages(v, "lookup")
    assert all(passed(v, m) for m in MAPS)


def _render(*args):
    return subprocess.run([sys.executable, "-m", "playground", "render",
                           str(LESSON.path / "scenes" / "mirror_paraboloid.toml"), *args],
                          capture_output=True, text=True, timeout=120)


def test_render_env_rejects_bad_files(tmp_path):
    square = tmp_path / "square.exr"
    images.write(square, np.ones((8, 8, 3), np.float32))
    nan = tmp_path / "nan.exr"
    a = np.ones((8, 16, 3), np.float32)
    a[1, 2] = np.nan
    images.write(nan, a)
    neg = tmp_path / "negative.exr"
    images.write(neg, np.full((8, 16, 3), -1.0, np.float32))
    junk = tmp_path / "junk.hdr"
    junk.write_bytes(b"not an image")
    out = tmp_path / "out.png"
    for path, words in ((square, "twice as wide"), (nan, "NaN or Inf"), (neg, "negative"),
                        (junk, "junk.hdr"), (tmp_path / "missing.hdr", "missing.hdr")):
        r = _render("-o", str(out), "--env", str(path))
        assert r.returncode == 2, r.stderr
        assert words in r.stderr and str(path.name) in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
    assert not out.exists()


def test_render_env_with_a_real_hdri(shared_data, tmp_path):
    out = tmp_path / "venice.exr"
    r = _render("-o", str(out), "--env", str(shared_data / "venice_sunset_1k.hdr"))
    assert r.returncode == 0, r.stderr
    img = images.read(out)
    cov = img[..., 3] > 0
    assert np.isfinite(img).all() and cov.mean() > 0.5
    default = images.read(LESSON.reference_dir / "mirror_paraboloid.exr")
    assert np.abs(img[cov, :3] - default[cov, :3]).mean() > 0.05    # another environment


def test_changed_signature_is_named_not_the_lessons_glsl(sub):
    """A return type changed from the starter's would fail to compile in the lesson's GLSL that
    calls it; the message names the student's function instead, and only the scenes that call
    it fail."""
    edit(sub / "lookup.frag", "vec3 paraboloid_st(vec3 r) {\n    float back = r.z < 0.0 ? 1.0 : 0.0;\n"
         "    return vec3(0.5 * r.xy / (1.0 + abs(r.z)) + 0.5, back);",
         "vec2 paraboloid_st(vec3 r) {\n    return 0.5 * r.xy / (1.0 + abs(r.z)) + 0.5;")
    v = run_check(sub)
    msg = messages(v, "lookup")
    assert "must define `vec3 paraboloid_st(vec3 r)`" in msg and "`vec2 paraboloid_st(vec3 r)`" in msg
    assert "probe_main" not in msg
    for name in LESSON.scenes:
        sc = LESSON.scene(name)
        if CALLS.map_spec(sc)["kind"] == "paraboloid" and sc.render["path"] == "pixel":
            assert "paraboloid_st" in messages(v, f"image: {name}")
        else:
            assert passed(v, f"image: {name}"), name


def test_in_qualifiers_keep_the_signature(sub):
    """`in` parameter qualifiers are the same signature: the check does not refuse them."""
    edit(sub / "lookup.frag", "vec3 reflect_dir(vec3 n, vec3 v)", "vec3 reflect_dir(in vec3 n, in vec3 v)")
    v = lesson_helpers.checker.check(LESSON, sub, with_flip=False)
    assert v.passed, [(c.name, c.messages) for c in v.checks if not c.passed]


def test_map_of_the_wrong_size_or_channels_says_which(sub):
    """The lesson states the sizes it checks: a map with four channels, or of a size the call did
    not ask for (a constant where res belongs), fails with the shape it must have."""
    edit(sub / "maps.py", "    return np.stack(halves)\n",
         "    m = np.stack(halves)\n    return np.concatenate([m, m[..., :1]], -1)   # RGBA\n")
    edit(sub / "maps.py", "    c = 2 * _grid(res, samples).ravel() - 1\n",
         "    res = 48\n    c = 2 * _grid(res, samples).ravel() - 1\n")
    v = run_check(sub)
    msg = messages(v, "paraboloid_map")
    assert "must have shape (2, 64, 64, 3) (res = 64, RGB); yours has (2, 64, 64, 4)" in msg, msg
    msg = messages(v, "cube_map")
    assert "maps.cube_map(probe_environment, 21, 3) must have shape (6, 21, 21, 3)" in msg, msg
    assert "yours has (6, 48, 48, 3)" in msg and "right for maps.cube_map(default_environment, " \
        "48, 2)" in msg, msg
    assert passed(v, "sphere_map") and passed(v, "lookup")
