"""The Gradescope bundle: no solution inside, and its run_autograder grades a submission in a
simulated /autograder layout (AUTOGRADER_ROOT points it at a temporary folder)."""
import json
import os
import shutil
import subprocess
import sys
import zipfile

import pytest

from playground.grading import autograder
from playground.checking import lessons
from lesson_helpers import full_marks

FULL = full_marks("phong-table")  # phong-table's points, every scene's image included

LESSON = lessons.get("phong-table")
SUBMISSIONS = lessons.REPO / "tests" / "submissions" / "phong-table"


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    out = tmp_path_factory.mktemp("bundle") / "autograder.zip"
    autograder.build(out, ["phong-table"])
    return out


def test_bundle_contents(bundle):
    with zipfile.ZipFile(bundle) as z:
        names = z.namelist()
        assert "setup.sh" in names and "run_autograder" in names
        assert z.getinfo("run_autograder").external_attr >> 16 & 0o111
        assert "lessons/phong-table/reference/torus_phong_n5.exr" in names
        assert not any("solution" in n.split("/") for n in names)
        assert not any(n.startswith("tests/") for n in names)
        assert not any(n.startswith("lessons/torrance-sparrow") for n in names)
        solutions = {p.read_bytes() for p in LESSON.solution_dir.iterdir()}
        assert not any(z.read(n) in solutions for n in names)
        # the instructor's upload carries the truth (its grader computes it, like `grade`),
        # not the student pack's recorded answers
        assert "playground/optics/brdf.py" in names and "playground/optics/mapbuild.py" in names
        assert z.read("lessons/phong-table/truth.py") == (LESSON.path / "truth.py").read_bytes()
        assert not any(n.endswith("answers.npz") for n in names)
        setup = z.read("setup.sh").decode()
        assert "libegl1" in setup and "libgl1-mesa-dri" in setup and "pip install" in setup
        assert "bubblewrap" in setup


def _run(bundle, tmp_path, files_from, warm=False, **env_extra):
    root = tmp_path / "autograder"
    with zipfile.ZipFile(bundle) as z:
        z.extractall(root / "source")
    if warm:                                  # setup.sh's last step, as Gradescope runs it
        r = subprocess.run([sys.executable, "-m", "playground.grading.autograder", "--warm",
                            str(root)], capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, PLAYGROUND_LESSONS=str(root / "source" / "lessons"),
                                    PYTHONPATH=str(root / "source")))
        assert r.returncode == 0, r.stdout + r.stderr
        assert any((root / autograder.WARM_CACHE).rglob("*")), "no shader cache was made"
    shutil.copytree(files_from, root / "submission")
    env = dict(os.environ, AUTOGRADER_ROOT=str(root), AUTOGRADER_PYTHON=sys.executable,
               **env_extra)
    env.pop("PYTHONPATH", None)
    r = subprocess.run([shutil.which("bash"), str(root / "source" / "run_autograder")], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads((root / "results" / "results.json").read_text())


def test_run_autograder_grades_a_correct_submission(bundle, tmp_path):
    res = _run(bundle, tmp_path, LESSON.solution_dir, warm=True)
    assert res["score"] == sum(t["max_score"] for t in res["tests"]) == FULL
    for t in res["tests"]:
        assert set(t) >= {"name", "number", "score", "max_score", "output", "visibility", "status"}
        assert t["status"] == "passed" and t["visibility"] in {"visible", "hidden",
                                                               "after_due_date", "after_published"}
    assert res["execution_time"] > 0
    assert "isolation: bubblewrap sandbox" in res["output"]


def test_run_autograder_says_when_the_container_alone_isolates(bundle, tmp_path):
    """No bubblewrap in the container (here: none on PATH): graded all the same, and
    results.json says what isolated the submission."""
    res = _run(bundle, tmp_path, LESSON.solution_dir, PATH="/nonexistent")
    assert res["score"] == FULL
    assert "isolation: the Gradescope container alone" in res["output"]
    assert "bubblewrap is not installed" in res["output"]


def test_run_autograder_grades_a_wrong_submission(bundle, tmp_path):
    res = _run(bundle, tmp_path, SUBMISSIONS / "wrong_exponent")
    table = next(t for t in res["tests"] if t["name"] == "phong-table: table")
    assert table["status"] == "failed" and table["score"] == 0 and "exponent" in table["output"]
    assert 0 < res["score"] < FULL


def test_visibility_and_numbers_come_from_lesson_metadata():
    """[visibility] in lesson.toml sets each Gradescope test's visibility, by check name or
    kind ("image" for all image checks); unknown values fall back to visible."""
    from types import SimpleNamespace

    from playground.grading.gradeoutput import gradescope
    lesson = SimpleNamespace(id="x", order=3, meta={"visibility": {
        "table": "hidden", "image": "after_due_date", "shader": "nonsense"}})
    checks = [{"name": n, "passed": p, "score": s, "max_score": 1.0, "messages": [], "status": st}
              for n, p, s, st in (("table", True, 1.0, "pass"), ("shader", False, 0.0, "fail"),
                                  ("image: a", True, 1.0, "pass"))]
    res = gradescope([{"lesson": "x", "score": 2.0, "max_score": 3.0, "seconds": 0.5,
                       "checks": checks}], {"x": lesson})
    vis = {t["name"]: t["visibility"] for t in res["tests"]}
    assert vis == {"x: table": "hidden", "x: shader": "visible", "x: image: a": "after_due_date"}
    assert [t["number"] for t in res["tests"]] == ["3.1", "3.2", "3.3"]
    assert res["score"] == 2.0 and [t["status"] for t in res["tests"]] == ["passed", "failed",
                                                                           "passed"]
