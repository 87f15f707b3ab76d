"""`playground bench --frames` measures what it says (its figures are not asserted: no timed
tests): every scene of a lesson, ours beside the floor and pyrender, finite, in JSON and Markdown."""
import json
import re

import numpy as np
import pytest

from playground import bench
from playground.checking import lessons
from playground.engine import render


def test_frames_measures_every_scene_beside_the_floor(tmp_path):
    lesson = lessons.get("phong-table")
    assert bench.frames(size=32, repeats=2, rounds=1, out=tmp_path, lesson_ids=["phong-table"]) == 0
    data = json.loads((tmp_path / "frames.json").read_text())
    rows = data["rows"]
    assert [r["scene"] for r in rows] == list(lesson.scenes)
    for r in rows:
        for key in ("ms", "floor_ms", "render_ms", "vs_floor", "render_vs_floor"):
            assert np.isfinite(r[key]) and r[key] > 0, (r["scene"], key)
        assert r["passes"] >= 1 and len(r["ms_rounds"]) == 1
        assert r["pyrender_ms"] is None or r["fps_vs_pyrender"] > 0
        # culled where the scene allows it, with the unculled frame timed beside
        culls = render.setup(bench._resized(lesson.scene(r["scene"]), 32)).cull
        assert (r["unculled_ms"] is not None) == culls, r["scene"]
        assert not culls or (np.isfinite(r["unculled_ms"]) and len(r["unculled_rounds"]) == 1)
    assert any(r["unculled_ms"] for r in rows)
    assert data["info"]["size"] == 32 and "renderer" in data["info"]
    table = (tmp_path / "frames.md").read_text()
    assert all(f"| {s} |" in table for s in lesson.scenes)
    assert "scenes within 1.5× their floor" in table and "cull back faces, at " in table
    slow = [r for r in rows if r["fps_vs_pyrender"] and r["fps_vs_pyrender"] < 5]
    assert ("Below 5× pyrender: " in table) == bool(slow)
    assert all(f"phong-table/{r['scene']} (" in table for r in slow)



def test_frames_command_takes_one_lesson(monkeypatch, capsys):
    """`playground bench --frames LESSON` times that lesson's scenes alone (as --shader-cost);
    a lesson that does not exist is named, not timed."""
    from playground import cli
    asked = []
    monkeypatch.setattr(bench, "frames", lambda size, repeats, lesson_ids=None:
                        asked.append((size, repeats, lesson_ids)) or 0)
    assert cli.main(["bench", "--frames", "refraction", "--size", "64"]) == 0
    assert cli.main(["bench", "--frames"]) == 0
    assert asked == [(64, 40, ["refraction"]), (512, 40, None)]
    assert cli.main(["bench", "--frames", "no-such-lesson"]) != 0
    assert "no-such-lesson" in capsys.readouterr().err and len(asked) == 2

def test_scaling_fits_time_against_pixels_and_triangles(tmp_path):
    res = bench.scaling(repeats=2, sizes=(16, 32, 48), triangles=(500, 2000), out=tmp_path)
    assert json.loads((tmp_path / "scaling.json").read_text())["scene"] == res["scene"]
    assert set(res["by_size"]) == {"16", "32", "48"} and len(res["by_triangles"]) == 2
    for who in ("ours", "floor"):
        for key in ("fixed_ms", "ns_per_pixel", "tri_fixed_ms", "us_per_triangle"):
            assert np.isfinite(res[f"{who}_{key}"]), (who, key)
    assert all(v[0] > 0 and v[1] > 0 for v in res["by_size"].values())


@pytest.mark.parametrize("lesson_id", ["fresnel", "refraction"])
def test_lesson_speed_against_error_runs_quick(lesson_id, tmp_path):
    """`playground bench fresnel|refraction --quick`: every variant timed and compared with
    float64 truth, finite, and the orderings the lesson texts state hold at any size: a finer
    table is closer to the exact F, Schlick is off at grazing angles, the exact path converges
    with depth and the single interface is far from it."""
    lesson = lessons.get(lesson_id)
    assert lesson.module("bench").main(tmp_path, quick=True) == 0
    bench_mod = lesson.module("bench")
    rows = (bench_mod.timing(tmp_path, size=96, repeats=2, quadrature=(256, 4))
            if lesson_id == "fresnel" else bench_mod.timing(tmp_path, size=96, repeats=2))
    by = {r["variant"]: r for r in rows}
    assert all(r["ms"] > 0 and np.isfinite(r["mean"]) for r in rows)
    if lesson_id == "fresnel":
        sizes = [by[f"F from a table of {n} (float32)"]["F_max"] for n in (16, 64, 256)]
        assert sizes == sorted(sizes, reverse=True) and sizes[-1] < 1e-3
        assert by["F per pixel, exact"]["F_max"] < 1e-5
        assert by["F per pixel, schlick"]["F_grazing"] > 0.03
    else:
        depth = [r["vs_gpu_exact"] for k, r in by.items() if k.startswith("sphere, exact")]
        assert depth == sorted(depth, reverse=True) and depth[-3] < 1e-3
        assert by["sphere, single interface"]["light"] < -0.3
        assert abs(by["sphere, exact, depth 32 (31 inner reflections)"]["light"]) < 0.02


def test_grade_throughput_runs_a_small_class(capsys):
    """`playground bench --grade-throughput` on four students (correct, correct, wrong,
    hostile) of every lesson, a lesson without Python (refraction) included."""
    assert bench.grade_throughput(students=4, jobs=1) == 0
    out = capsys.readouterr().out
    assert "graded 4 students ×" in out and "per lesson check per core" in out
    # grade()'s own warm-up, as grade() timed it, beside the bench's before it
    warm, first = map(float, re.search(r"warm-up \(.*?\): (\d+\.\d) s \(the bench's own "
                                       r"before it.*?: (\d+\.\d) s\)", out).groups())
    assert 0 < warm and 0 < first
    # a whole submission's Python through one zygote, beside a sandbox a lesson
    lessons_, zygote, apart = re.search(r"a whole submission's Python \((\d+) lessons\) in one "
                                        r"sandbox forking a child a lesson (\d+) ms vs (\d+) ms",
                                        out).groups()
    assert int(lessons_) >= 5 and 0 < int(zygote) and 0 < int(apart)
    assert "nothing started but a fork of the student's sandboxed Python a lesson" in out
    # the per-core bound is the warm check's own CPU: one submission costs some, and the bound
    # is its inverse
    own, bound = map(float, re.search(r"its CPU (\d+\.\d+) s .*?at most (\d+\.\d+) full "
                                      r"submissions/s per core", out).groups())
    assert 0.1 < own and abs(bound - 1 / own) <= 0.01 + 0.01 * bound


def test_bench_all_quick_runs_every_lessons_bench(tmp_path):
    """`playground bench --all --quick`: every lesson has a benchmark, each succeeds and writes
    files, and all.json records the machine and renderer."""
    assert bench.all_benches(tmp_path, quick=True) == 0
    meta = json.loads((tmp_path / "all.json").read_text())
    assert {r["lesson"] for r in meta["runs"]} == {l.id for l in lessons.all_lessons()}
    assert all(r["status"] == "ok" and r["files"] for r in meta["runs"]), meta["runs"]
    assert meta["renderer"]["renderer"] and meta["python"] and meta["quick"] is True


def test_shader_cost_splits_every_scene_and_really_removes_the_lookups(tmp_path):
    """`playground bench --shader-cost`: four finite timings per scene, in JSON and Markdown; and
    for every scene of every lesson the "no sampling" stand-in compiles with no sampler left
    in any of its programs (so its difference from the full frame is the lookups' cost)."""
    from playground import shadercost
    from playground.engine.passes import program
    assert shadercost.shader_cost(size=32, repeats=2, rounds=1, out=tmp_path,
                                  lesson_ids=["phong-table"]) == 0
    rows = json.loads((tmp_path / "shader_cost.json").read_text())["rows"]
    assert [r["scene"] for r in rows] == list(lessons.get("phong-table").scenes)
    assert all(np.isfinite(r[v]) and r[v] > 0 for r in rows for v in shadercost.VARIANTS)
    for lesson in lessons.all_lessons():
        scenes = [bench._resized(lesson.scene(n), 16) for n in lesson.scenes]
        lctx = bench._solution_context(lesson, scenes)
        sampled = 0
        for sc in scenes:
            passes, _, resources = lesson.module("passes").build(sc, lctx)
            try:
                for p in passes:
                    full = program(p.pipeline)
                    bare = program(shadercost._no_sampling(p).pipeline)
                    sampled += sum(name in full for name in p.textures)
                    assert not [name for name in p.textures if name in bare], (lesson.id, sc.name)
            finally:
                for obj in resources:
                    obj.release()
        assert sampled, lesson.id            # the lesson's frames sample: the test could fail


def test_check_latency_against_another_checkout(capsys):
    """--check-latency times each lesson's cold check, alternating with another checkout (here
    the same one) run for run, and prints both and their ratio, after the floor every check
    pays (interpreters, imports, GL context); a folder that is no checkout is told as such."""
    from playground import cli
    assert bench.check_latency(1, ["phong-table"], against=lessons.REPO) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("phong-table"))
    floor = next(line for line in out.splitlines() if line.startswith("floor "))
    assert " s (min " in row and "against" in row and row.endswith("×") and " cpu " in row
    assert " floor + " in row and " floor + " not in floor
    assert " s (min " in floor and "against" in floor and floor.endswith("×")
    assert "floor: Python, numpy, OpenImageIO, moderngl and a GL context" in out
    assert "target <= 0.5 s for every lesson" in out
    assert cli.main(["bench", "--check-latency", "--against", "/nonexistent-checkout"]) == 2
    assert "not a checkout of the playground" in capsys.readouterr().err


def test_check_latency_phases_are_the_checks_own_timings(capsys):
    """--phases: each lesson's row is followed by the medians of the phases its checks printed
    (their --json verdicts' timings), every phase of a check named, in order."""
    assert bench.check_latency(1, ["phong-table"], phases=True) == 0
    out = capsys.readouterr().out.splitlines()
    i = next(i for i, line in enumerate(out) if line.startswith("phong-table"))
    assert out[i + 1].startswith("    phases, medians: before the check")
    names = [part.rsplit(" ", 1)[0] for part in out[i + 1].split(": ", 1)[1].split(" · ")]
    assert names[-3:] == ["numeric checks", f"{len(lessons.get('phong-table').scenes)} scenes "
                          "drawn and compared", "the pictures' tail"]
    assert all(float(part.rsplit(" ", 1)[1]) >= 0 for part in out[i + 1].split(" · "))


def test_check_latency_times_each_process_in_the_users_environment(monkeypatch, capsys):
    """The timed checks start with the environment given (the user's shell's, so each side's
    program sets its own defaults); the floor's process adds the defaults a check sets, where
    that environment lacks them."""
    import subprocess
    seen = []

    def fake_run(cmd, **kw):
        seen.append(("floor" if "-c" in cmd else "check", kw["env"]))
        return subprocess.CompletedProcess(cmd, 0, "", "")
    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    shell = {"PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "3"}
    assert bench.check_latency(1, ["phong-table"], env=shell,
                               floor_env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}) == 0
    capsys.readouterr()
    floors = [e for what, e in seen if what == "floor"]
    checks = [e for what, e in seen if what == "check"]
    assert floors and checks
    assert all(e == {**shell, "OPENBLAS_NUM_THREADS": "1"} for e in floors)
    assert all(e == shell for e in checks)
