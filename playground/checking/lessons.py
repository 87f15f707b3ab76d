"""Lesson discovery and metadata. A lesson is a folder; see the README, section "Lesson format"."""
from __future__ import annotations

import hashlib
import importlib
import os
import sys
import types
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..engine import scene as scene_mod

REPO = Path(__file__).resolve().parents[2]
# The image check's thresholds (the README, "How checks decide"). The energy tolerances are
# relative; a lesson sets its own from shifted re-renders of its solution (`playground
# tolerances LESSON`), these defaults only serve a lesson that has not measured yet.
DEFAULT_TOLERANCE = {"fail": 0.02, "fail_percent": 0.5, "hard_fail": 0.25, "warn": 0.01,
                     "warn_percent": 0.5, "neighbourhood": 1,
                     "energy_highlight": 0.05, "energy_object": 0.05,
                     "energy_highlight_percent": 5.0}


# A lesson's Python files and their fixed roles (the README's "Lesson format" gives the contracts):
ROLES = {
    "calls": "runs beside the student's code, in its sandbox: which student functions to call "
             "with which inputs (the probes); imports no truth",
    "truth": "the float64 truth and the modelled mistakes; no GL",
    "passes": "what the GL does: the passes of one scene",
    "scene_format": "optional: the scene tables and keys the lesson reads, as schema types "
                    "(SCENE_TABLES); loaded only where a scene file is validated",
    "checks": "the checks on what the student built",
    "bench": "optional: the lesson's benchmark",
    "figures": "optional: composite figures for the lesson text and the slides",
}
HOOKS = {"compute": "calls", "render": "passes", "numeric_checks": "checks",
         "early_checks": "checks"}
OPTIONAL_HOOKS = {"early_checks"}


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
    call_time_limit: float = 5.0     # seconds for one student call (the whole run: time_limit)
    imports: tuple = ("numpy",)      # what student code may import besides the standard library
    meta: dict = field(default_factory=dict)

    # lesson.toml's held_back: scenes the student pack leaves out, with their references and the
    # answers to their inputs — graded, never shown, so no recorded answer stands in for the
    # student's code
    @property
    def held_back(self) -> list:
        """The held-back scenes this copy holds (none in the student pack)."""
        return [n for n in self.meta.get("held_back", []) if n in self.scenes]

    @property
    def not_here(self) -> list:
        """The held-back scenes this copy does not hold (in the student pack: all of them)."""
        return [n for n in self.meta.get("held_back", []) if n not in self.scenes]

    def for_students(self) -> "Lesson":
        """The lesson as the student pack has it: without its held-back scenes."""
        return replace(self, scenes=[n for n in self.scenes if n not in self.held_back])

    @property
    def reference_dir(self) -> Path:
        return self.path / "reference"

    @property
    def solution_dir(self) -> Path:
        return self.path / "solution"

    def scene(self, name: str, validate: bool = True) -> scene_mod.Scene:
        """Scene ``name`` of the lesson, validated against its schema; ``validate=False`` skips
        that for a caller that only hands the scene on and whose check validates it anyway (the
        student's child, started before anything heavy is imported).

        A text that passed is remembered (:func:`playground.engine.cache.mark`), keyed by the
        file's text, the engine's schema and the lesson's scene_format.py, and is not validated
        again: the schema's msgspec and its first validations are 20–25 ms of a cold check.
        An edited scene file, or an edited schema, is a new key."""
        path = self.path / "scenes" / f"{name}.toml"
        if not validate:
            return scene_mod.load(path, None)
        from ..engine import cache
        data, text = scene_mod.load_raw(path)
        key = {"scene": text, "format": self._format_digest()}
        if cache.marked("valid-scenes", key):
            return scene_mod.from_dict(data, path.stem, path, None, text)
        scene = scene_mod.from_dict(data, path.stem, path, self.scene_tables(), text)
        cache.mark("valid-scenes", key)
        return scene

    def _format_digest(self) -> str:
        """A digest of the code that decides whether a scene file of this lesson is valid: the
        files are read once a process for each size and time they have, not once a scene."""
        from ..engine import cache
        return cache.files_digest((Path(scene_mod.__file__).with_name("schema.py"),
                                   self.path / "scene_format.py"))

    def scene_tables(self) -> dict:
        """The scene tables and keys this lesson adds to the schema (``SCENE_TABLES`` in its
        scene_format.py; see :mod:`playground.engine.schema`)."""
        mod = self.module("scene_format")
        return dict(getattr(mod, "SCENE_TABLES", {})) if mod else {}

    def tolerance_for(self, scene_name: str) -> dict:
        tol = dict(DEFAULT_TOLERANCE)
        tol.update({k: v for k, v in self.tolerance.items() if not isinstance(v, dict)})
        tol.update(self.tolerance.get(scene_name, {}))
        return tol

    @property
    def package(self) -> str:
        """The name the lesson's folder is imported under (see :meth:`module`)."""
        return "playground_lesson_" + "".join(c if c.isalnum() else "_" for c in self.id)

    def module(self, stem: str):
        """One of the lesson's Python files (see :data:`ROLES`), loaded once per process as
        ``playground_lesson_<id>.<stem>``: the folder is a package of its own, so the files import
        each other relatively (``from .truth import shade_truth``). None if the file does not
        exist."""
        if not (self.path / f"{stem}.py").is_file():
            return None
        package = self.package
        if package not in sys.modules:
            pkg = types.ModuleType(package, f"lesson {self.id}")
            pkg.__path__ = [str(self.path)]
            sys.modules[package] = pkg
        return importlib.import_module(f"{package}.{stem}")

    def hook(self, name: str):
        """A hook of :data:`HOOKS` from the file that holds it, or None where the lesson has
        none (only ``early_checks`` is optional)."""
        mod = self.module(HOOKS[name])
        fn = getattr(mod, name, None) if mod is not None else None
        if fn is None and name not in OPTIONAL_HOOKS:
            raise LessonError(f"{self.path / (HOOKS[name] + '.py')}: lesson {self.id} has no "
                              f"{name}(); see the README, section \"Lesson format\".")
        return fn

    def require_solution(self, command: str) -> Path:
        """The solution folder, or LessonError in one line where there is none (a student
        pack): ``command`` is what the user ran, named in the message."""
        if not self.solution_dir.is_dir():
            raise LessonError(f"`playground {command}` needs the instructor's copy of the "
                              f"playground: {self.solution_dir} does not exist (a student pack "
                              f"holds no solutions). Check your work with `playground check "
                              f"{self.id} YOUR_FOLDER`.")
        return self.solution_dir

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
    held_back = list(meta.get("held_back", []))
    if set(held_back) - set(meta["scenes"]):
        raise LessonError(f"{meta_path}: held_back names scenes that are not in scenes: "
                          f"{sorted(set(held_back) - set(meta['scenes']))}")
    # the student pack has no file of a held-back scene (export-student leaves them out)
    scenes = [n for n in meta["scenes"]
              if n not in held_back or (path / "scenes" / f"{n}.toml").is_file()]
    return Lesson(id=meta["id"], title=meta["title"], order=int(meta.get("order", 99)), path=path,
                  student_files=list(meta["student_files"]), scenes=scenes,
                  tolerance=dict(meta.get("tolerance", {})), points=dict(meta.get("points", {})),
                  time_limit=float(meta.get("time_limit", 20.0)),
                  memory_limit_mb=int(meta.get("memory_limit_mb", 4096)),
                  call_time_limit=float(meta.get("call_time_limit", 5.0)),
                  imports=tuple(meta.get("imports", ["numpy"])), meta=meta)


def load_scene(path, settings=()) -> "scene_mod.Scene":
    """Any scene file (a lecturer's own, a figure's), validated against the schema of the lesson
    it names: unknown tables and keys, wrong types and values are errors (SceneError).
    ``settings``: ``table.key=value`` changes applied first (``--set``), validated the same."""
    name = scene_mod.technique(path)
    if not isinstance(name, str):
        raise scene_mod.SceneError(f"{path}: needs 'technique = \"<lesson id>\"' naming the "
                                   "lesson whose code shades it (see `playground list`)")
    try:
        lesson = get(name)
    except LessonError as exc:
        raise scene_mod.SceneError(f"{path}: technique = {name!r}: {exc}") from None
    if not settings:
        return scene_mod.load(path, lesson.scene_tables())
    data, _ = scene_mod.load_raw(Path(path))
    data = scene_mod.apply_settings(data, settings)
    return scene_mod.from_dict(data, Path(path).stem, Path(path), lesson.scene_tables())


def all_lessons() -> list[Lesson]:
    base = root()
    found = [load(p) for p in sorted(base.iterdir()) if (p / "lesson.toml").is_file()] \
        if base.is_dir() else []
    return sorted(found, key=lambda l: (l.order, l.id))


def get(lesson_id: str) -> Lesson:
    # the folder of that name first: reading every lesson's metadata to find one was 6 ms of
    # each check, before the student's child could start
    plain_name = Path(lesson_id).name == lesson_id and lesson_id not in ("", ".", "..")
    folder = root() / lesson_id
    if plain_name and (folder / "lesson.toml").is_file():
        lesson = load(folder)
        if lesson.id == lesson_id:
            return lesson
    for lesson in all_lessons():
        if lesson.id == lesson_id:
            return lesson
    known = ", ".join(l.id for l in all_lessons()) or "none"
    raise LessonError(f"no lesson {lesson_id!r} under {root()} (known: {known}); "
                      "`playground list` shows them")
