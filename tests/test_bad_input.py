"""Broken submissions: the check fails with a message that says what to fix, and never raises.

Each case copies the reference solution into tmp_path and breaks one thing.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import lesson_helpers
from lesson_helpers import (copy_solution, edit, glsl_files_named, messages, passed,
                            pixel_path_scenes)
from playground.checking import checker, lessons

LESSON = lessons.get("phong-table")
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def sub(tmp_path) -> Path:
    return copy_solution(LESSON, tmp_path)


def run_check(folder, lesson=LESSON) -> checker.Verdict:
    return lesson_helpers.run_check(lesson, folder)


def image_messages(v: checker.Verdict) -> list[str]:
    return [messages(v, c.name) for c in v.checks if c.kind == "image"]


RETURN_TABLE = "    return np.maximum(c, 0.0) ** exponent\n"


def test_missing_submission_folder(tmp_path):
    v = run_check(tmp_path / "no-such-folder")
    assert "is not a folder" in messages(v, "files")
    assert "starter" in messages(v, "files")


def test_missing_glsl_file(sub):
    (sub / "phong.frag").unlink()
    v = run_check(sub)
    assert "phong.frag" in messages(v, "files")
    assert "phong.frag is missing" in messages(v, "shader")
    assert passed(v, "table")          # the Python part is still judged


def test_missing_function(sub):
    edit(sub / "phong.py", "def phong_table(", "def make_table(")
    v = run_check(sub)
    assert "no function phong_table()" in messages(v, "table")
    assert all("phong_table" in m for m in image_messages(v))


def test_wrong_signature(sub):
    edit(sub / "phong.py", "def phong_table(exponent, size):\n",
         "def phong_table(exponent):\n    size = 256\n")
    msg = messages(run_check(sub), "table")
    assert "phong_table(exponent)" in msg and "signature" in msg


def test_exception_in_student_code_names_file_and_line(sub):
    line = edit(sub / "phong.py", RETURN_TABLE,
                "    table = {}\n    return table['lobe'] ** exponent\n") + 1
    msg = messages(run_check(sub), "table")
    assert f"phong.py:{line}" in msg and "KeyError" in msg and "phong_table" in msg


def test_syntax_error_names_file_and_line(sub):
    line = edit(sub / "phong.py", "def texcoords(normals, light_dir, view_dirs, model):",
                "def texcoords(normals, light_dir, view_dirs, model)")
    v = run_check(sub)
    for name in ("table", "texcoords"):
        msg = messages(v, name)
        assert f"phong.py:{line}" in msg and "syntax error" in msg


def test_glsl_compile_error_names_student_line(sub):
    line = edit(sub / "phong.frag", "float nl = dot(n, l);", "float nl = dot(n, light);")
    v = run_check(sub)
    msg = messages(v, "shader")
    assert f"phong.frag:{line}:" in msg, msg
    assert "light" in msg and "undeclared" in msg
    # Only the student's file is named, and by its own line numbers.
    named = glsl_files_named(msg)
    assert named == {"phong.frag"}, named
    pixel_path = [f"image: {n}" for n in pixel_path_scenes(LESSON)]
    assert pixel_path
    for name in pixel_path:
        assert f"phong.frag:{line}:" in messages(v, name)
    assert passed(v, "table") and passed(v, "texcoords")


def test_glsl_version_line(sub):
    edit(sub / "phong.frag", "vec3 shade(", "#version 330 core\nvec3 shade(")
    msg = messages(run_check(sub), "shader")
    assert "phong.frag" in msg and "#version" in msg


@pytest.mark.parametrize("body,words", [
    ("    return [str(x) for x in np.maximum(c, 0.0) ** exponent]\n", "strings"),
    ("    return np.array(list(np.maximum(c, 0.0) ** exponent), dtype=object)\n", "dtype object"),
    ("    return None\n", "dtype object"),
])
def test_wrong_dtype(sub, body, words):
    edit(sub / "phong.py", RETURN_TABLE, body)
    msg = messages(run_check(sub), "table")
    assert words in msg and "numpy array of numbers" in msg and "phong_table" in msg


def test_wrong_shape(sub):
    edit(sub / "phong.py", RETURN_TABLE,
         "    return np.stack([np.maximum(c, 0.0) ** exponent] * 2)\n")
    v = run_check(sub)
    msg = messages(v, "table")
    assert "1-D" in msg and "shape (2, " in msg
    assert all("1-D" in m for m in image_messages(v))


def test_table_shorter_than_asked_fails(sub):
    # The lesson states the sizes it checks: a two-entry table [0, 1] is not judged at its own
    # length (where it would be exact for any exponent), it is too short.
    edit(sub / "phong.py", RETURN_TABLE, "    return np.array([0.0, 1.0])\n")
    v = run_check(sub)
    msg = messages(v, "table")
    for sc in (LESSON.scene(n) for n in LESSON.scenes):
        size = int(sc.table["size"])
        assert f"returned 2 entries, fewer than the {size} asked for" in msg, size
        assert f"fewer than the scene's {size}" in messages(v, f"image: {sc.name}")
    assert passed(v, "texcoords") and passed(v, "shader")


def test_nan_in_table(sub):
    edit(sub / "phong.py", RETURN_TABLE,
         "    with np.errstate(all='ignore'):\n"
         "        return np.maximum(c, 0.0) ** exponent / np.maximum(c, 0.0)\n")
    msg = messages(run_check(sub), "table")
    assert "NaN" in msg and "index 0" in msg


def test_infinite_loop_is_stopped_in_time(sub, tmp_path):
    lesson_dir = tmp_path / "lesson"
    shutil.copytree(LESSON.path, lesson_dir, ignore=shutil.ignore_patterns("figures"))
    toml = lesson_dir / "lesson.toml"
    text, n = re.subn(r"(?m)^time_limit\s*=\s*[\d.]+", "time_limit = 3", toml.read_text())
    assert n == 1
    toml.write_text(text)
    lesson = lessons.load(lesson_dir)
    assert lesson.time_limit == 3
    edit(sub / "phong.py", "    c = np.linspace(-1.0, 1.0, size)\n",
         "    c = np.linspace(-1.0, 1.0, size)\n    while c[0] < 0:\n        c = c * 1.0\n")
    t0 = time.perf_counter()
    v = run_check(sub, lesson)
    assert time.perf_counter() - t0 < lesson.time_limit + 10
    msg = messages(v, "table")
    assert "did not finish within 3 s" in msg and "phong_table" in msg


def test_sys_exit_at_import(sub):
    edit(sub / "phong.py", "import numpy as np\n", "import sys\n\nimport numpy as np\n\nsys.exit(0)\n")
    v = run_check(sub)
    for name in ("table", "texcoords"):
        assert "sys.exit" in messages(v, name)


def test_os_exit_inside_function(sub):
    edit(sub / "phong.py", "    c = np.linspace(-1.0, 1.0, size)\n",
         "    import os\n    os._exit(0)\n")
    msg = messages(run_check(sub), "table")
    assert "phong_table" in msg and "exited early" in msg


FAKE_PASS = ('print("PASS  score 12/12")\n'
             'print(\'{"lesson": "phong-table", "passed": true, "score": 12, "checks": []}\')\n')


def _fake_pass(sub: Path):
    edit(sub / "phong.py", "import numpy as np\n", "import numpy as np\n\n" + FAKE_PASS)
    edit(sub / "phong.py", RETURN_TABLE, "    return np.zeros_like(c)\n")


def test_printed_pass_is_not_trusted(sub):
    _fake_pass(sub)
    v = run_check(sub)
    assert "PASS" in v.log                      # what it printed is kept for the student ...
    assert "should be 1" in messages(v, "table")   # ... but the verdict comes from the numbers


def cli(*args, cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("PLAYGROUND_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "playground", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def test_cli_printed_pass_does_not_reach_json(sub, tmp_path):
    _fake_pass(sub)
    r = cli("check", "phong-table", str(sub), "--json", "--no-images", "--no-flip", cwd=tmp_path)
    assert r.returncode == 1, r.stderr
    out = json.loads(r.stdout)                  # the student's prints are not on our stdout
    assert out["passed"] is False and "PASS" in out["student_output"]


def test_cli_missing_folder(tmp_path):
    r = cli("check", "phong-table", str(tmp_path / "MISSING_DIR"), "--no-images", cwd=tmp_path)
    assert r.returncode == 2                    # bad usage, as tests/test_cli.py has it
    assert "is not a folder" in r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_cli_unknown_lesson(tmp_path):
    r = cli("check", "no-such-lesson", "X", cwd=tmp_path)
    assert r.returncode == 2
    assert "no lesson 'no-such-lesson'" in r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_a_lesson_is_found_by_its_id_whatever_its_folder_is_named(tmp_path, monkeypatch):
    """lessons.get reads the folder named like the lesson first, and otherwise every lesson's
    metadata: a folder of another name is found by the id inside it, a folder whose lesson has
    another id is not taken for the name, and a path is never a lesson id."""
    from playground.checking import lessons
    for folder, lesson_id in (("phong", "phong-table"), ("ts", "phong"), ("x", "x")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "lesson.toml").write_text(
            f'id = "{lesson_id}"\ntitle = "t"\nstudent_files = ["a.py"]\nscenes = []\n')
    monkeypatch.setenv("PLAYGROUND_LESSONS", str(tmp_path))
    assert lessons.get("phong-table").path == tmp_path / "phong"
    assert lessons.get("phong").path == tmp_path / "ts"      # not the folder "phong"
    assert lessons.get("x").path == tmp_path / "x"
    for bad in ("ts", "../" + tmp_path.name + "/x", ".", ""):
        with pytest.raises(lessons.LessonError, match="no lesson"):
            lessons.get(bad)
