"""`playground mutants LESSON`: the lesson's solution, starter and submissions through the one check
path, as a caught/passed table per submission and per check."""
import json
import shutil
import subprocess
import sys

import pytest

from playground.checking import lessons, mutants

LESSON = lessons.get("phong-table")


def pg(*args):
    r = subprocess.run([sys.executable, "-m", "playground", *map(str, args)], capture_output=True,
                       text=True, timeout=300)
    assert "Traceback" not in r.stdout + r.stderr, r.stdout + r.stderr
    return r


@pytest.fixture(scope="module")
def result():
    return mutants.run(LESSON)


def test_read_correct(tmp_path):
    (tmp_path / "CORRECT").write_text("# comment\nalpha   # the first\n\n  beta\n")
    assert mutants.read_correct(tmp_path) == ["alpha", "beta"]
    assert mutants.read_correct(tmp_path / "none") == []


def test_correct_names_folders_that_exist(tmp_path):
    (tmp_path / "alpha").mkdir()
    (tmp_path / "CORRECT").write_text("alpha\ngone\n")
    with pytest.raises(lessons.LessonError, match="gone"):
        mutants.entries(LESSON, tmp_path)


def test_every_lesson_names_its_correct_submissions():
    for lesson in lessons.all_lessons():
        folder = mutants.submissions_dir(lesson)
        correct = mutants.read_correct(folder)
        assert correct, f"{folder}/CORRECT names no correct submission"
        assert all((folder / n).is_dir() for n in correct), correct


def test_phong_table_discriminates(result):
    subs = {s["name"]: s for s in result["submissions"]}
    assert subs["(solution)"]["correct"] and subs["(solution)"]["verdict"] == "passed"
    assert not subs["(starter)"]["correct"] and subs["(starter)"]["verdict"] == "caught"
    # the starter fails every check (issue #11: it scores nothing)
    assert subs["(starter)"]["score"] == 0
    assert len(subs["(starter)"]["failed_checks"]) == len(result["checks"])
    correct = set(mutants.read_correct(mutants.submissions_dir(LESSON)))
    assert {n for n, s in subs.items() if s["correct"]} == correct | {"(solution)"}
    assert result["wrong"] == len(subs) - len(correct) - 1
    assert result["ok"], [s for s in result["submissions"] if not s["as_expected"]]
    assert result["wrong_caught"] == result["wrong"]
    assert result["correct_passed"] == result["correct"]
    # per check: how many wrong submissions it catches, and no correct one fails
    for name, c in result["checks"].items():
        assert c["catches"] == sum(name in s["failed_checks"] for s in subs.values()
                                   if not s["correct"])
        assert c["fails_correct"] == 0, name
        assert c["catches"] > 0, f"{name} discriminates nothing"    # issue #11, item 3
    text = mutants.table(result)
    assert f"wrong caught {result['wrong']}/{result['wrong']}, correct passed " in text
    assert "image: sphere_phong_n30_vertex" in text


def test_cli_json_and_exit_codes(tmp_path):
    r = pg("mutants", "phong-table", "--json", "--submissions",
           mutants.submissions_dir(LESSON))
    assert r.returncode == 0, r.stdout + r.stderr
    v = json.loads(r.stdout)
    assert v["lesson"] == "phong-table" and v["ok"] is True
    assert {"submissions", "checks", "wrong_caught", "wrong", "correct_passed",
            "correct"} <= set(v)
    # a "wrong" submission that is the solution passes: exit code 1, and the table says so
    shutil.copytree(LESSON.solution_dir, tmp_path / "not_really_wrong")
    r = pg("mutants", "phong-table", "--submissions", tmp_path)
    assert r.returncode == 1
    assert "not_really_wrong" in r.stdout and "wrong but passed" in r.stdout
    assert "wrong caught 1/2, correct passed 1/1" in r.stdout
    assert pg("mutants", "phong-table", "--submissions", tmp_path / "none").returncode == 2
