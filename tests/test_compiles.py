"""A check compiles each program once where it can. llvmpipe compiles a fragment program again for
every state of the textures its samplers see — format, filter, wrap, mip levels, and whether each
size is a power of two — and a program's sampler left unbound sees unit 0's texture. After an
edit of the student's file every such compile is LLVM's work again (40–100 ms each here), so a
lesson's draws of one program may differ in texture state only where the lesson means them to
(an 8-bit table against a float one, a mip-mapped map), never in a size's power-of-two-ness
alone, nor in which samplers are bound.
"""
from __future__ import annotations

import sys
from collections import defaultdict

import pytest

from playground.checking import checker, lessons
from playground.engine import passes


def _pot(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0


def _state(p: passes.Pass) -> tuple:
    """Per bound sampler, in name order: its name and what a compile depends on, the sizes'
    power-of-two-ness last."""
    out = []
    for name, binding in sorted(p.textures.items()):
        tex, sampler = binding if isinstance(binding, tuple) else (binding, passes.Sampler())
        gl = tex.gl
        out.append((name, type(tex).__name__, gl.dtype, gl.components, sampler.filter,
                    sampler.wrap, tuple(_pot(int(x)) for x in gl.size)))
    return tuple(out)


@pytest.fixture(scope="module")
def draws():
    """lesson id -> [(pipeline, texture state)] of every draw of its solution's check."""
    found: dict = defaultdict(list)
    real = passes.run
    current = {}

    def recording(p):
        found[current["lesson"]].append((p.pipeline, _state(p)))
        return real(p)

    patched = []
    for lesson in lessons.all_lessons():
        for stem in ("passes", "checks", "calls"):
            lesson.module(stem)                        # loaded, so its `run` can be replaced
    for mod in list(sys.modules.values()):
        if getattr(mod, "run", None) is real:
            patched.append(mod)
            mod.run = recording
    try:
        for lesson in lessons.all_lessons():
            current["lesson"] = lesson.id
            assert checker.check(lesson, lesson.solution_dir, out_dir=None, with_flip=False).passed
    finally:
        for mod in patched:
            mod.run = real
    return found


@pytest.mark.parametrize("lesson_id", [l.id for l in lessons.all_lessons()])
def test_no_program_is_compiled_again_for_a_size_or_an_unbound_sampler(draws, lesson_id):
    by_program = defaultdict(set)
    for pipeline, state in draws[lesson_id]:
        by_program[pipeline].add(state)
    assert by_program, "the check drew nothing"
    for pipeline, states in by_program.items():
        where = pipeline.fragment[-1].name
        bound = {tuple(s[0] for s in state) for state in states}
        assert len(bound) == 1, f"{where}: draws bind different samplers: {sorted(bound)}"
        sizes_aside = {tuple(s[:-1] for s in state) for state in states}
        assert len(sizes_aside) == len(states), \
            f"{where}: compiled again only because a size is or is not a power of two: {states}"
