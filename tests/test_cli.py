"""The command line as a user meets it: exit codes, JSON schema, files written, no tracebacks."""
import json
import subprocess
import sys

import numpy as np
import pytest

from playground.engine import images
from playground.checking import lessons

SOLUTION = lessons.get("phong-table").solution_dir
SCENE = lessons.get("phong-table").path / "scenes" / "torus_phong_n5.toml"


def pg(*args, cwd=None):
    r = subprocess.run([sys.executable, "-m", "playground", *map(str, args)], capture_output=True,
                       text=True, cwd=cwd, timeout=120)
    assert "Traceback" not in r.stdout + r.stderr, r.stdout + r.stderr
    return r


def test_list_and_doctor():
    r = pg("list")
    assert r.returncode == 0 and "phong-table" in r.stdout
    r = pg("doctor")
    assert r.returncode == 0
    assert "renderer" in r.stdout and "mesa_version" in r.stdout and "seamless_cube_map" in r.stdout
    assert "float readback     ok" in r.stdout


def test_check_json_schema_and_pictures(tmp_path):
    r = pg("check", "phong-table", SOLUTION, "--json", "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    v = json.loads(r.stdout)
    assert v["lesson"] == "phong-table" and v["passed"] is True
    assert v["score"] == v["max_score"] == 12
    names = [c["name"] for c in v["checks"]]
    assert names[:3] == ["table", "texcoords", "shader"]
    img = next(c for c in v["checks"] if c["kind"] == "image")
    for key in ("mean", "rms", "max", "max_at", "percent_over_fail", "flip_mean"):
        assert key in img["figures"]
    pic = images.read(img["images"]["compare"])
    sc = lessons.get("phong-table").scene(img["name"].split(": ")[1])
    assert pic.shape[1] > 3 * sc.width                  # yours | reference | error | FLIP


def test_check_failure_exit_code_and_text(tmp_path):
    r = pg("check", "phong-table", lessons.get("phong-table").path / "starter", "-o", tmp_path)
    assert r.returncode == 1
    assert "FAIL" in r.stdout and "T(c = 1.0) should be 1" in r.stdout


def test_bad_usage_exit_2():
    assert pg("check", "no-such-lesson", SOLUTION).returncode == 2
    assert pg("frobnicate").returncode == 2
    r = pg("render", "missing.toml", "-o", "x.png")
    assert r.returncode == 2 and "missing.toml" in r.stderr


@pytest.mark.parametrize("ext", ["exr", "png"])
def test_render_any_scene(tmp_path, ext):
    out = tmp_path / f"torus.{ext}"
    r = pg("render", SCENE, "-o", out)
    assert r.returncode == 0, r.stderr
    img = images.read(out)
    assert img.shape[:2] == (128, 128) and img.max() > 0.5
    if ext == "exr":
        ref = images.read(lessons.get("phong-table").reference_dir / "torus_phong_n5.exr")
        assert np.abs(img[..., :3] - ref[..., :3]).max() < 2e-3


def test_render_own_scene_with_perspective_camera(tmp_path):
    text = SCENE.read_text().replace('projection = "orthographic"', 'projection = "perspective"\n'
                                     'fov_y = 35.0').replace("width = 128", "width = 160")
    (tmp_path / "mine.toml").write_text(text)
    r = pg("render", tmp_path / "mine.toml", "-o", tmp_path / "mine.exr")
    assert r.returncode == 0, r.stderr
    assert images.read(tmp_path / "mine.exr").shape[:2] == (128, 160)


def test_export_student_pack_has_no_solutions(tmp_path):
    dest = tmp_path / "pack"
    r = pg("export-student", dest)
    assert r.returncode == 0, r.stderr
    assert (dest / "lessons" / "phong-table" / "starter" / "phong.py").is_file()
    assert (dest / "lessons" / "phong-table" / "reference" / "torus_phong_n5.exr").is_file()
    assert (dest / "playground" / "checking" / "checker.py").is_file() and (dest / "glsl_fixed").is_dir()
    assert not list(dest.rglob("solution")) and not (dest / "tests").exists()
    # the pack checks a submission on its own
    r = subprocess.run([sys.executable, "-m", "playground", "check", "phong-table",
                        SOLUTION, "--no-images"], capture_output=True, text=True, cwd=dest,
                       env={"PYTHONPATH": str(dest), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stdout + r.stderr
    # and a second export into the same folder is refused without touching it
    r = pg("export-student", dest)
    assert r.returncode == 2 and "not empty" in r.stderr
