"""Helpers shared by the per-lesson submission tests (test_phong_lesson.py, test_ts_lesson.py) and
the broken-input tests (test_bad_input.py, test_ts_bad_input.py).

Everything that depends on the lesson takes the lesson object, so each test file keeps only what is
specific to its lesson: its submissions, the hints it expects, its one-off edits.
"""
from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path

import pytest

from playground.checking import checker, submission


# --- verdicts and checks ------------------------------------------------------------------------

class Verdicts:
    """One check per folder for the whole module (a check costs about a second)."""

    def __init__(self, lesson):
        self.lesson = lesson
        self._cache: dict[Path, checker.Verdict] = {}

    def get(self, folder: Path) -> checker.Verdict:
        if folder not in self._cache:
            self._cache[folder] = checker.check(self.lesson, folder, out_dir=None, with_flip=False)
        return self._cache[folder]


def get(v: checker.Verdict, name: str) -> submission.Check:
    found = [c for c in v.checks if c.name == name]
    assert found, f"no check {name!r} in {[c.name for c in v.checks]}"
    return found[0]


def passed(v: checker.Verdict, name: str) -> bool:
    return next(c for c in v.checks if c.name == name).passed


def failures(v: checker.Verdict) -> list[tuple[str, list[str]]]:
    """The failed checks with their messages: what an assertion on ``v.passed`` should show."""
    return [(c.name, c.messages) for c in v.checks if not c.passed]


def run_check(lesson, folder) -> checker.Verdict:
    """Check ``folder`` afresh (no cache: each broken copy is checked once) and insist it fails."""
    v = checker.check(lesson, folder, out_dir=None, with_flip=False)
    assert not v.passed
    return v


def messages(v: checker.Verdict, name: str) -> str:
    """The messages of check ``name``, which must have failed and said why."""
    c = get(v, name)
    assert not c.passed, f"{name} passed"
    assert c.messages, f"{name} failed without a message"
    return "\n".join(c.messages)


def glsl_files_named(msg: str) -> set[str]:
    """The shader files a message points at with ``file:line``."""
    return set(re.findall(r"([\w./-]+\.(?:frag|glsl|vert)):\d+", msg))


def pixel_path_scenes(lesson) -> list[str]:
    """The lesson's scenes rendered per pixel, i.e. by the student's fragment shader."""
    return [n for n in lesson.scenes if lesson.scene(n).render.get("path", "pixel") == "pixel"]


# --- submissions --------------------------------------------------------------------------------

def submission_names(submissions: Path) -> set[str]:
    return {p.name for p in submissions.iterdir() if p.is_dir()}


def _body(path: Path) -> list[str]:
    return path.read_text().splitlines()[1:]         # the first line is the file's title comment


def changed_files(lesson, submission: Path) -> list[str]:
    """The student files in which ``submission`` differs from the lesson's reference solution."""
    return [f for f in lesson.student_files
            if _body(submission / f) != _body(lesson.solution_dir / f)]


def student_module(folder: Path, filename: str):
    """Import ``folder/filename`` as a module of its own, apart from the checker."""
    spec = importlib.util.spec_from_file_location(f"student_{folder.name}", folder / filename)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def submission_tests(lesson, submissions: Path, verdict, *, numeric, wrong, correct, image_hints,
                     starter_hint, hints=None) -> dict:
    """The tests every lesson's suite of realistic submissions has, as ``{name: test function}``.

    A test module puts them among its globals (``globals().update(...)``), so pytest collects them
    there under their usual names. What differs between lessons comes in as arguments:
    ``submissions`` the folder of submissions, ``verdict`` the module's cached check, ``numeric``
    the lesson's numeric checks, ``wrong`` / ``correct`` the wrong and correct submissions by name,
    ``image_hints`` (submission, image check, a word of its hint) and ``starter_hint``
    (check, a word of its hint) for what the untouched starter is told; ``hints`` (name ->
    (the one numeric check that must fail, a word of its hint)) for a lesson whose wrong
    submissions each fail one numeric check.
    """
    names = sorted(set(wrong) | set(correct))

    def test_every_submission_is_listed():
        assert submission_names(submissions) == set(wrong) | set(correct)

    @pytest.mark.parametrize("name", names)
    def test_submission_differs_from_solution_in_one_file(name):
        changed = changed_files(lesson, submissions / name)
        assert len(changed) == 1, changed

    def test_reference_solution_passes():
        v = verdict(lesson.solution_dir)
        assert v.passed, failures(v)
        assert v.score == v.max_score > 0

    def test_starter_fails():
        v = verdict(lesson.path / "starter")
        assert not v.passed
        for name in numeric:
            assert not get(v, name).passed, name
        check_name, keyword = starter_hint
        assert any(keyword in m for m in get(v, check_name).messages)

    @pytest.mark.parametrize("name,image,keyword", image_hints)
    def test_image_hint(name, image, keyword):
        c = get(verdict(submissions / name), image)
        assert not c.passed
        assert any(keyword in m for m in c.messages), c.messages

    @pytest.mark.parametrize("name", correct)
    def test_correct_submission_passes(name):
        v = verdict(submissions / name)
        assert v.passed, failures(v)

    @pytest.mark.parametrize("scene", lesson.scenes)
    def test_every_scene_fails_for_a_wrong_submission(scene):
        """No scene is there for nothing: its image check fails for at least one modelled
        mistake (a scene that discriminates nothing is replaced). That the starter fails every
        check is tests/test_energy.py's, for every lesson."""
        assert any(not get(verdict(submissions / w), f"image: {scene}").passed for w in wrong)

    @pytest.mark.parametrize("name", sorted(hints or {}))
    def test_wrong_submission_fails_with_fitting_hint(name):
        check_name, keyword = hints[name]
        v = verdict(submissions / name)
        c = get(v, check_name)
        assert not v.passed and not c.passed
        assert c.messages and any(keyword in m for m in c.messages), c.messages
        # One mistake in one place: the other numeric checks still pass, so the student looks
        # where the mistake is.
        others = {n: get(v, n).messages for n in numeric if n != check_name and not get(v, n).passed}
        assert not others, others

    tests = [test_every_submission_is_listed, test_submission_differs_from_solution_in_one_file,
             test_reference_solution_passes, test_starter_fails, test_image_hint,
             test_correct_submission_passes, test_every_scene_fails_for_a_wrong_submission]
    return {f.__name__: f for f in tests + ([test_wrong_submission_fails_with_fitting_hint]
                                           if hints else [])}


# --- broken copies of the reference solution ----------------------------------------------------

def copy_solution(lesson, tmp_path: Path) -> Path:
    """A copy of the lesson's reference solution in tmp_path, for a test to break one thing in."""
    dest = tmp_path / "submission"
    shutil.copytree(lesson.solution_dir, dest)
    return dest


def edit(path: Path, old: str, new: str) -> int:
    """Replace the one occurrence of ``old``; returns the 1-based line where it started."""
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} not found once in {path}"
    path.write_text(text.replace(old, new))
    return text[:text.index(old)].count("\n") + 1


def full_marks(lesson_id: str) -> float:
    """The most a submission of the lesson scores, from its lesson.toml as the grader has it:
    every check's points once and the image points once per scene, held-back scenes included."""
    from playground.checking import lessons
    lesson = lessons.get(lesson_id)
    points = dict(lesson.points)
    return float(sum(v for k, v in points.items() if k != "image")
                 + points.get("image", 1) * len(lesson.scenes))
