"""The playground from Python, in a notebook's three lines — render, check, show:

    from playground import api
    api.render("lessons/phong-table/scenes/torus_phong_n5.toml")      # shows itself in Jupyter
    api.check("phong-table", "my-phong")                              # the verdict, as a table

``render`` returns a :class:`Picture` (the linear float image in ``.array``; Jupyter shows it as
an sRGB PNG), ``check`` the very :class:`~playground.checking.checker.Verdict` that
``playground check`` prints (shown as an HTML table), ``show`` makes a Picture of any image.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np


class Picture:
    """A linear image (H, W, C) that Jupyter displays (sRGB-encoded PNG, its alpha dropped)."""

    def __init__(self, array, label: str = ""):
        self.array = np.asarray(array, dtype=np.float32)
        self.label = label

    def _repr_png_(self) -> bytes:
        from .engine import images
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "picture.png"
            images.write(path, self.array)
            return path.read_bytes()

    def __repr__(self) -> str:
        return f"Picture({self.label or 'image'}, {self.array.shape[1]}×{self.array.shape[0]})"


def render(scene, submission=None, settings=()) -> Picture:
    """A scene file rendered with the lesson's solution (or ``submission``'s files);
    ``settings``: ``"table.key=value"`` changes, as ``playground render --set``."""
    from .checking import lessons
    from .checking.submission import render_submission
    sc = lessons.load_scene(scene, settings)
    lesson = lessons.get(sc.technique)
    source = Path(submission) if submission else lesson.require_solution("api.render")
    return Picture(render_submission(lesson, source, [sc])[sc.name], sc.name)


def check(lesson_id: str, submission, pictures: str | None = None):
    """The check of ``playground check``: a Verdict (pictures written under ``pictures``)."""
    from .checking.checker import check as run_check
    return run_check(lesson_id, Path(submission), Path(pictures) if pictures else None)


def show(image, label: str = "") -> Picture:
    return Picture(image, label)
