"""How the grader reads a student folder it did not expect: folders that are no lesson are named
(with the lesson they look like), files at the top are taken as the one lesson they belong to;
the instructor hears of it in the console and the report. And the result files an instructor
curves with: per-check rows, the report's provenance."""
from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from playground.checking import lessons
from playground.grading.grade import layout
from lesson_helpers import full_marks

FULL = full_marks("phong-table")  # phong-table's points, every scene's image included

PHONG = lessons.get("phong-table")
ALL = lessons.all_lessons()


def test_layout_names_folders_that_are_no_lesson(tmp_path):
    (tmp_path / "phong").mkdir()
    (tmp_path / "notes").mkdir()
    sources, notes = layout(tmp_path, ALL)
    assert sources["phong-table"] == tmp_path / "phong-table"
    assert any("phong/ is not a lesson" in n and "did you mean phong-table/?" in n for n in notes)
    assert any("notes/ is not a lesson" in n and "lessons:" in n for n in notes)


def test_layout_takes_top_level_files_as_their_lesson(tmp_path):
    for f in PHONG.student_files:
        shutil.copyfile(PHONG.solution_dir / f, tmp_path / f)
    (tmp_path / "readme.txt").write_text("hi")
    sources, notes = layout(tmp_path, ALL)
    assert sources["phong-table"] == tmp_path
    assert sources["envmaps"] == tmp_path / "envmaps"          # nothing of it at the top
    assert any("taken as phong-table/" in n for n in notes)
    assert any("belong to no lesson" in n and "readme.txt" in n for n in notes)
    (tmp_path / "phong-table").mkdir()                          # a lesson folder wins
    assert layout(tmp_path, ALL)[0]["phong-table"] == tmp_path / "phong-table"


def test_grading_a_class_with_odd_folders(tmp_path):
    cls = tmp_path / "class"
    shutil.copytree(PHONG.solution_dir, cls / "dave" / "phong")          # misnamed folder
    (cls / "erin").mkdir(parents=True)
    for f in PHONG.student_files:                                        # files at the top
        shutil.copyfile(PHONG.solution_dir / f, cls / "erin" / f)
    r = subprocess.run([sys.executable, "-m", "playground", "grade", str(cls), "-o",
                        str(tmp_path / "out"), "--lessons", "phong-table"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = {line.split(" ", 1)[1].split(":", 1)[0]: line for line in r.stderr.splitlines()
             if line.startswith("[")}
    assert f"phong-table 0/{FULL:g}" in lines["dave"] and "did you mean phong-table/?" in lines["dave"]
    assert f"phong-table {FULL:g}/{FULL:g}" in lines["erin"] and "taken as phong-table/" in lines["erin"]
    page = next((tmp_path / "out" / "report").glob("dave*.html")).read_text()
    assert "did you mean phong-table/?" in page
    index = (tmp_path / "out" / "report" / "index.html").read_text()
    from playground import __version__
    from playground.engine import gpu
    assert f"by playground {__version__} on {gpu.info()['renderer']}" in index
    assert re.search(r"graded \d{4}-\d\d-\d\d \d\d:\d\d UTC", index)
    rows = list(csv.DictReader(open(tmp_path / "out" / "checks.csv", encoding="utf-8")))
    assert len(rows) == 2 * (len(PHONG.points) - 1 + len(PHONG.scenes))
    erin = [r for r in rows if r["student"] == "erin"]
    assert {r["check"] for r in erin} == {"table", "texcoords", "shader"} | \
        {f"image: {s}" for s in PHONG.scenes}
    assert all(float(r["score"]) == float(r["max"]) for r in erin)
    assert Path(tmp_path / "out" / "gradebook.csv").is_file()


def test_grade_children_start_from_a_private_copy_of_a_warm_shader_cache(tmp_path, monkeypatch):
    """The grader compiles every lesson's pipelines once (the solutions, trusted) into a Mesa
    cache; each grade child copies it into its own temporary folder before its GL context
    exists, so what one student's child writes there never reaches the next."""
    from playground.grading import grade as grade_mod, gradechild
    seed = grade_mod.warm_shader_cache([PHONG], tmp_path / "seed")
    assert seed is not None and any(p.is_file() for p in seed.rglob("*"))
    private = tmp_path / "child-tmp"
    private.mkdir()
    monkeypatch.setenv("PLAYGROUND_SHADER_SEED", str(seed))
    monkeypatch.setenv("TMPDIR", str(private))
    monkeypatch.setattr("tempfile.tempdir", None)
    monkeypatch.delenv("MESA_SHADER_CACHE_DIR", raising=False)   # unset again afterwards
    gradechild._private_shader_cache()
    import os
    mine = Path(os.environ["MESA_SHADER_CACHE_DIR"])
    assert mine.is_relative_to(private) and "PLAYGROUND_SHADER_SEED" not in os.environ
    assert sorted(p.relative_to(mine) for p in mine.rglob("*")) == \
        sorted(p.relative_to(seed) for p in seed.rglob("*"))


def test_the_warm_up_checks_lessons_side_by_side_and_a_starter_once_per_code(tmp_path,
                                                                             monkeypatch):
    """With jobs = 2, two lessons are warmed at a time (the warm-up had been most of a small
    class's grading time), each lesson's solution checked before its starter (whose mistake
    models read the truth the solution's check made), every check into the one cache folder. A
    starter checked before with this truth cache and this code is not checked again, but is
    after its lesson's code changes, where its check crashed, and once the cache has let go
    of old files (its truth may be gone); and a check that cannot run fails the whole warm-up,
    as one alone did."""
    import subprocess
    import threading
    import time
    from playground.engine import cache
    from playground.grading import grade as grade_mod
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path / "truth"))
    chosen = lessons.all_lessons()[:4]
    log, running, most, lock, crash = [], [0], [0], threading.Lock(), set()

    def fake_run(argv, env, **kwargs):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
            log.append((argv[4], Path(argv[5]).name))
        assert env["MESA_SHADER_CACHE_DIR"] == str(tmp_path / "seed")
        assert env["PLAYGROUND_CACHE"] == str(cache.folder())
        time.sleep(0.05)
        (tmp_path / "seed" / f"{argv[4]}-{Path(argv[5]).name}").touch()
        with lock:
            running[0] -= 1
        return subprocess.CompletedProcess(argv, 2 if (argv[4], Path(argv[5]).name) in crash
                                           else 1)
    monkeypatch.setattr(grade_mod.subprocess, "run", fake_run)
    (tmp_path / "seed").mkdir()
    crash.add((chosen[3].id, "starter"))
    assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=2) == tmp_path / "seed"
    assert most[0] == 2
    for lesson in chosen:
        assert [source for lid, source in log if lid == lesson.id] == ["solution", "starter"]
    log.clear()
    crash.clear()
    assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=1) is not None
    assert log == [(lesson.id, "solution") for lesson in chosen[:3]] + \
        [(chosen[3].id, "solution"), (chosen[3].id, "starter")]     # it had crashed
    log.clear()
    real = grade_mod._code_digest
    monkeypatch.setattr(grade_mod, "_code_digest",
                        lambda base: real(base) + ("edited" if base == chosen[1].path else ""))
    assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=1) is not None
    assert log == [(lesson.id, "solution") for lesson in chosen[:2]] + \
        [(chosen[1].id, "starter")] + [(lesson.id, "solution") for lesson in chosen[2:]]
    log.clear()
    time.sleep(0.01)
    for volatile in (True, False):   # a student's maps let go: nothing to do; truth: again
        spill = cache.folder() / f"namespace-{volatile}"
        spill.mkdir(parents=True)
        for i in range(cache.ON_DISK):
            (spill / f"{i}.npy").touch()
        cache.cached(spill.name, {"i": "new"}, lambda: np.zeros(2), volatile=volatile)
        assert len(list(spill.iterdir())) == cache.ON_DISK * 3 // 4
        assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=1) is not None
        if volatile:
            assert log == [(lesson.id, "solution") for lesson in chosen]
            log.clear()
    assert log == [(lesson.id, source) for lesson in chosen for source in ("solution",
                                                                           "starter")]

    log.clear()                      # a student pack: no solution, the starter every time
    monkeypatch.setattr(type(chosen[0]), "solution_dir",
                        property(lambda self: self.path / "no-solution-here"))
    assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=1) is not None
    assert log == [(lesson.id, "starter") for lesson in chosen]

    def timing_out(argv, env, **kwargs):
        if argv[4] == chosen[2].id:
            raise subprocess.TimeoutExpired(argv, 300)
        return fake_run(argv, env, **kwargs)
    monkeypatch.setattr(grade_mod.subprocess, "run", timing_out)
    assert grade_mod.warm_shader_cache(chosen, tmp_path / "seed", jobs=2) is None


def test_flip_is_added_to_graded_pictures_only_when_asked(tmp_path):
    """FLIP informs and never decides, and it is the largest cost of a wrong submission's check:
    the grader leaves it out unless `--flip` asks; the verdicts are the same either way."""
    from playground.grading.grade import grade
    wrong = lessons.REPO / "tests" / "submissions" / "phong-table" / "light_reversed"
    shutil.copytree(wrong, tmp_path / "class" / "eve" / "phong-table")
    figures = {}
    for flip in (False, True):
        v = grade(tmp_path / "class", tmp_path / f"out{flip}", ["phong-table"], flip=flip)[0]
        images = [c for c in v["checks"] if c["kind"] == "image" and c["status"] == "fail"]
        assert images and all(c["images"] for c in images)
        figures[flip] = [(c["name"], c["status"], c["figures"].get("flip_mean")) for c in images]
    assert all(f is None for _, _, f in figures[False])
    assert all(isinstance(f, float) for _, _, f in figures[True])
    assert [x[:2] for x in figures[False]] == [x[:2] for x in figures[True]]
