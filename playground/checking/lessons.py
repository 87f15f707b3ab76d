"""Lesson discovery and metadata. A lesson is a folder; see the README, section "Lesson format"."""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

from . import scene as scene_mod

REPO = Path(__file__).resolve().parent.parent
DEFAULT_TOLERANCE = {"fail": 0.02, "fail_percent": 0.5, "hard_fail": 0.25, "warn": 0.01,
                     "warn_percent": 0.5, "neighbourhood": 1}


class LessonError(ValueError):
    pass


@dataclass
class Lesson:
    id: str
    title: str
    order: int
    path: Path
    student_files: list[str]
    scenes: list[str]
    tolerance: dict
    points: dict
    time_limit: float = 20.0
    memory_limit_mb: int = 4096
    meta: dict = field(default_factory=dict)

    @property
    def reference_dir(self) -> Path:
        return self.path / "reference"

    @property
    def solution_dir(self) -> Path:
        return self.path / "solution"

    def scene(self, name: str) -> scene_mod.Scene:
        return scene_mod.load(self.path / "scenes" / f"{name}.toml")

    def tolerance_for(self, scene_name: str) -> dict:
        tol = dict(DEFAULT_TOLERANCE)
        tol.update({k: v for k, v in self.tolerance.items() if not isinstance(v, dict)})
        tol.update(self.tolerance.get(scene_name, {}))
        return tol

    def module(self, stem: str = "lesson"):
        """The lesson's own code, loaded once per process: ``lesson.py`` (student calls, numeric
        checks, render passes), or with ``stem`` another file of the folder (``bench``,
        ``figures``); None if that optional file does not exist."""
        name = f"playground_{stem}_{self.id.replace('-', '_')}"
        if name not in sys.modules:
            path = self.path / f"{stem}.py"
            if stem != "lesson" and not path.is_file():
                return None
            spec = importlib.util.spec_from_file_location(name, path)
            mod = importlib.util.module_from_spec(spec)
            sys.modules[name] = mod
            spec.loader.exec_module(mod)
        return sys.modules[name]

    def solution_hash(self) -> str:
        h = hashlib.sha256()
        for name in self.student_files:
            p = self.solution_dir / name
            h.update(name.encode() + b"\0" + (p.read_bytes() if p.is_file() else b"<missing>"))
        return h.hexdigest()


def root() -> Path:
    """Where lessons live: $PLAYGROUND_LESSONS, else the repository's ``lessons/`` folder."""
    env = os.environ.get("PLAYGROUND_LESSONS")
    return Path(env) if env else REPO / "lessons"


def load(path: Path) -> Lesson:
    meta_path = path / "lesson.toml"
    try:
        meta = scene_mod.tomllib.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, scene_mod.tomllib.TOMLDecodeError) as exc:
        raise LessonError(f"{meta_path}: cannot read lesson metadata ({exc})") from None
    missing = [k for k in ("id", "title", "student_files", "scenes") if k not in meta]
    if missing:
        raise LessonError(f"{meta_path}: missing keys {missing}")
    return Lesson(id=meta["id"], title=meta["title"], order=int(meta.get("order", 99)), path=path,
                  student_files=list(meta["student_files"]), scenes=list(meta["scenes"]),
                  tolerance=dict(meta.get("tolerance", {})), points=dict(meta.get("points", {})),
                  time_limit=float(meta.get("time_limit", 20.0)),
                  memory_limit_mb=int(meta.get("memory_limit_mb", 4096)), meta=meta)


def all_lessons() -> list[Lesson]:
    base = root()
    found = [load(p) for p in sorted(base.iterdir()) if (p / "lesson.toml").is_file()] \
        if base.is_dir() else []
    return sorted(found, key=lambda l: (l.order, l.id))


def get(lesson_id: str) -> Lesson:
    for lesson in all_lessons():
        if lesson.id == lesson_id:
            return lesson
    known = ", ".join(l.id for l in all_lessons()) or "none"
    raise LessonError(f"no lesson {lesson_id!r} under {root()} (known: {known}); "
                      "`playground list` shows them")
