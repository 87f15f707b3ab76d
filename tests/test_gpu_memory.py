"""Every GL object a render makes has an owner that releases it: rendering each lesson's scenes
again and again leaves no texture, target or geometry behind (the 1999 vertex paths uploaded
the student's texture coordinates as new buffers on every render, 190 MB after 300 renders,
measured), and the process's memory stays flat."""
from __future__ import annotations

import os

import pytest

from playground.checking import lessons, sandbox
from playground.checking.submission import Context
from playground.engine import passes


def resident_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.parametrize("lesson_id", [l.id for l in lessons.all_lessons()])
def test_rendering_again_and_again_keeps_memory_flat(lesson_id):
    lesson = lessons.get(lesson_id)
    scenes = [lesson.scene(n) for n in lesson.scenes]
    py = [f for f in lesson.student_files if f.endswith(".py")]
    run = sandbox.run(lesson, lesson.solution_dir, scenes, py)
    ctx = Context(lesson, lesson.solution_dir, run, [])
    render = lesson.hook("render")
    for _ in range(10):                      # warm up: shader caches, cached meshes
        for sc in scenes:
            render(sc, ctx)
    before, live = resident_mib(), passes.live_objects()
    rounds = 40
    for _ in range(rounds):
        for sc in scenes:
            render(sc, ctx)
    assert passes.live_objects() == live, f"{lesson_id}: GL objects left by its renders"
    grown = resident_mib() - before
    # measured: without releasing the per-render geometry, phong-table grew 5.8 MiB and
    # torrance-sparrow 38.5 MiB over these renders (with it, 0.2 and 0.03 MiB); the bound is
    # loose, since malloc may keep the student's freed 8 MB tables in its heap
    assert grown < 48, f"{lesson_id}: {grown:.1f} MiB more after {rounds * len(scenes)} renders"
