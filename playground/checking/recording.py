"""Record a lesson's truth answers for the student pack (see :mod:`.answers`): the checks run on
the solution, the starter and every submission in ``tests/submissions/LESSON`` — right and wrong
outputs, so that the truth and every mistake model a check consults are reached — with every
recorded call kept."""
from __future__ import annotations

from pathlib import Path

from . import answers, checker, lessons, mutants


def corpus(lesson) -> list[Path]:
    """The submissions the answers are recorded from: those ``playground mutants`` runs."""
    return [e.folder for e in mutants.entries(lesson) if e.folder.is_dir()]


def record(lesson, dest: Path) -> Path:
    """Record the answers and write them to ``dest`` (the pack's copy of the lesson's
    reference/answers.npz)."""
    lesson.require_solution("export-student")
    subs = corpus(lesson)
    with answers.recording() as rec:
        for sub in subs:
            checker.check(lesson, sub, None, with_flip=False, pictures="none")
    return rec.save(dest, {"lesson": lesson.id, "solution_sha256": lesson.solution_hash(),
                           "submissions": [str(p.relative_to(lessons.REPO)) for p in subs]})

