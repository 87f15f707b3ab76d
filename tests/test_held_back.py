"""Held-back scenes: graded, never shown. Every lesson holds one back, its inputs asked of the
student's code by no other scene and no probe, and the student pack leaves it out (test_pack.py
shows the pack has neither the scene nor its reference nor the answers to its inputs)."""
import shutil

import numpy as np
import pytest

from playground import bench
from playground.checking import lessons


@pytest.mark.parametrize("lesson", lessons.all_lessons(), ids=lambda l: l.id)
def test_every_lesson_holds_a_scene_back_with_its_reference(lesson):
    assert lesson.held_back and set(lesson.held_back) <= set(lesson.scenes)
    for name in lesson.held_back:
        assert (lesson.path / "scenes" / f"{name}.toml").is_file()
        assert (lesson.reference_dir / f"{name}.exr").is_file()
    students = lesson.for_students()
    assert students.scenes == [n for n in lesson.scenes if n not in lesson.held_back]
    assert students.held_back == []


@pytest.mark.parametrize("lesson", [l for l in lessons.all_lessons()
                                    if any(f.endswith(".py") for f in l.student_files)],
                         ids=lambda l: l.id)
def test_a_held_back_scene_asks_the_students_code_what_nothing_else_asks(lesson):
    """The student's Python, run for the scenes the pack has and for all: the held-back scene
    adds calls of its own, with outputs no visible scene or probe asked for, so no recorded
    answer in the pack stands in for them."""
    visible = [lesson.scene(n) for n in lesson.for_students().scenes]
    everything = [lesson.scene(n) for n in lesson.scenes]
    shown = bench._solution_context(lesson, visible).run.outputs
    graded = bench._solution_context(lesson, everything).run.outputs
    assert set(shown) < set(graded), lesson.id
    seen = list(shown.values())
    new = [graded[k] for k in set(graded) - set(shown)]
    assert any(not any(a.shape == b.shape and np.allclose(a, b) for b in seen) for a in new)


def test_a_lesson_without_the_held_back_file_leaves_the_scene_out(tmp_path):
    """As in the student pack: the scene is not part of the lesson there, and naming a scene
    that the lesson does not have is an error."""
    src = lessons.get("phong-table")
    mine = tmp_path / "phong-table"
    shutil.copytree(src.path, mine, ignore=shutil.ignore_patterns("figures", "reference"))
    (mine / "scenes" / f"{src.held_back[0]}.toml").unlink()
    copy = lessons.load(mine)
    assert copy.scenes == src.for_students().scenes and copy.held_back == []
    toml = mine / "lesson.toml"
    toml.write_text(toml.read_text().replace(f'held_back = ["{src.held_back[0]}"]',
                                             'held_back = ["no_such_scene"]'))
    with pytest.raises(lessons.LessonError, match="held_back names scenes that are not in"):
        lessons.load(mine)
