"""What a lesson's code sees of one submission: the :class:`Context` its ``numeric_checks`` and
``render`` get, the :class:`Check` they return, :class:`StudentError` for what the student must
fix, and :func:`render_submission` for a picture from a submission's files (references, figures,
``playground render``). Both :mod:`.checker` and :mod:`.references` build on it.
"""
from __future__ import annotations

import functools
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..engine.passes import ShaderError, Source
from . import sandbox
from .answers import AnswerMissing

_SIGNED: set = set()             # (GLSL text, signatures) that glsl_with() found complete


class StudentError(ValueError):
    """Something the student must fix; the message is shown as is."""


class Unchecked(str):
    """A message that a part could not be checked here: the student pack holds recorded answers
    for the inputs the lesson asks about (answers.AnswerMissing), not for all. The check warns
    (it passes, flagged); the grader, which computes the truth, decides."""


@dataclass
class Check:
    name: str
    kind: str                        # "files", "numeric", "shader" or "image"
    status: str                      # "pass", "warn" or "fail"
    max_score: float
    messages: list[str] = field(default_factory=list)
    figures: dict = field(default_factory=dict)
    images: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return self.status != "fail"

    @property
    def score(self) -> float:
        return self.max_score if self.passed else 0.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(passed=self.passed, score=self.score)
        return d


def messages(fn, *args, shader: str | None = None) -> list[str]:
    """Run one part of a lesson's numeric check: its messages, or the StudentError that stopped
    it as one message; with ``shader`` (the student's GLSL file), a compile error too."""
    try:
        return list(fn(*args))
    except StudentError as exc:
        return [str(exc)]
    except AnswerMissing as exc:
        return [Unchecked(exc)]
    except ShaderError as exc:
        if shader is None:
            raise
        return [f"{shader} does not compile:\n{exc}"]


def numeric_check(name: str, msgs: list[str], points, kind: str = "numeric") -> Check:
    """Pass when there is nothing to say; repeated messages are shown once, in order, and
    messages that say the same of several calls (``"t1_table(0.1, 1024): <the same>"``) once,
    naming the other calls."""
    status = "fail" if any(not isinstance(m, Unchecked) for m in msgs) else \
        "warn" if msgs else "pass"
    return Check(name, kind, status, float(points), group_messages(msgs))


_CALL = re.compile(r"^(\w+\([^()]*\)): (.+)$", re.S)


def group_messages(msgs: list[str]) -> list[str]:
    out: dict[str, list[str]] = {}                  # message (or its part after the call) -> calls
    for m in dict.fromkeys(msgs):
        match = _CALL.match(m)
        call, rest = match.groups() if match else (None, m)
        out.setdefault(rest, []).append(call)
    grouped = []
    for rest, calls in out.items():
        named = [c for c in calls if c]
        if not named:
            grouped.append(rest)
            continue
        more = named[1:]
        tail = (f" (the same for {', '.join(more[:3])}" + (f" and {len(more) - 3} more"
                if len(more) > 3 else "") + ")") if more else ""
        grouped.append(f"{named[0]}: {rest}{tail}")
    return grouped


class Context:
    """What a lesson's ``numeric_checks`` and ``render`` see of a submission."""

    def __init__(self, lesson, submission: Path, run: sandbox.StudentRun, missing: list[str]):
        self.lesson, self.submission, self.run, self.missing = lesson, submission, run, missing
        self.stats: dict = {}        # scene name -> what render() built (tables, bytes, passes)
        self._failed_glsl: dict = {}

    @functools.cached_property
    def scenes(self) -> list:
        """The lesson's scenes in its order, validated: read once a check, for the checker and
        every hook that asks (each had read and validated them again)."""
        return [self.lesson.scene(n) for n in self.lesson.scenes]

    def output(self, key: str, what: str) -> np.ndarray:
        """A student call's result, or StudentError saying why there is none."""
        if self.run.fatal:
            raise StudentError(self.run.fatal)
        if key in self.run.errors:
            raise StudentError(self.run.errors[key])
        if key not in self.run.outputs:
            raise StudentError(f"{what} was not computed (its file is missing or failed to load).")
        return self.run.outputs[key]

    def glsl(self, name: str) -> Source:
        path = self.submission / name
        if not path.is_file():
            raise StudentError(f"{path} is missing: copy it from the lesson's starter/ folder.")
        return Source(name, path.read_text(encoding="utf-8", errors="replace"))

    def glsl_with(self, name: str, signatures: dict) -> Source:
        """The student's GLSL file ``name``, once each function of ``signatures`` (name ->
        (return type, "type arg, ...")) is there as the starter declares it: a changed
        signature would otherwise fail to compile in the lesson's own GLSL that calls it, with
        an error pointing at a file the student never saw."""
        src = self.glsl(name)
        key = (src.text, tuple(signatures.items()))
        if key in _SIGNED:               # render() asks on every call; the text decides
            return src
        code = re.sub(r"//[^\n]*|/\*.*?\*/", " ", src.text, flags=re.S)
        for fn, (ret, args) in signatures.items():
            params = r"\s*,\s*".join(rf"(?:in\s+)?{a.split()[0]}\s+\w+" for a in args.split(","))
            if not re.search(rf"\b{ret}\s+{fn}\s*\(\s*{params}\s*\)", code):
                found = re.search(rf"\b(\w+)\s+{fn}\s*\(([^)]*)\)", code)
                yours = f"yours is `{found[1]} {fn}({found[2].strip()})`" if found else \
                    "it is not there"
                raise StudentError(f"{name} must define `{ret} {fn}({args})` as in the starter "
                                   f"file; {yours}.")
        if len(_SIGNED) >= 64:
            _SIGNED.clear()
        _SIGNED.add(key)
        return src

    def numeric(self, arr, what: str, ndim: int, length: int | None = None,
                max_entries: int = 1 << 24) -> np.ndarray:
        """Validate a returned array: numeric, shape, size, finite. Returns float64."""
        a = np.asarray(arr)
        if a.dtype.kind not in "fiub":
            raise StudentError(f"{what} must be a numeric array, got dtype {a.dtype}.")
        if a.ndim != ndim or (length is not None and a.shape[0] != length):
            want = f"{ndim}-D" + (f" with {length} entries" if length is not None else "")
            raise StudentError(f"{what} must be a {want} array; yours has shape {a.shape}.")
        if a.size > max_entries:
            raise StudentError(f"{what} has {a.size} entries, more than the {max_entries} a "
                               "texture here may hold; return a smaller array.")
        a = a.astype(np.float64, copy=False)     # the student's (read-only) float64 as it is
        if not np.isfinite(a).all():
            i = int(np.argmin(np.isfinite(a).reshape(len(a), -1).all(axis=1)))
            raise StudentError(f"{what} contains NaN or Inf (first at index {i}): look for a "
                               "division by zero or a power of a negative number.")
        return a


def check_files(lesson, submission: Path) -> tuple[Check | None, list[str]]:
    if not submission.is_dir():
        return Check("files", "files", "fail", 0.0, [
            f"{submission} is not a folder. Pass the folder that holds your "
            f"{', '.join(lesson.student_files)} (start from a copy of lessons/{lesson.id}/starter/)."]), \
            list(lesson.student_files)
    missing = [f for f in lesson.student_files if not (submission / f).is_file()]
    if missing:
        return Check("files", "files", "fail", 0.0, [
            f"missing in {submission}: {', '.join(missing)}. Copy them from lessons/{lesson.id}/"
            "starter/ and edit them there."]), missing
    return None, []


def submission_context(lesson, submission, scenes) -> Context:
    """A submission's files run for ``scenes`` (its Python in the sandbox): the Context a lesson's
    passes render with. Raises StudentError with the first problem."""
    submission = Path(submission)
    file_check, missing = check_files(lesson, submission)
    if file_check:
        raise StudentError(file_check.messages[0])
    py = [f for f in lesson.student_files if f.endswith(".py")]
    run = sandbox.run(lesson, submission, scenes, py) if py else sandbox.StudentRun()
    if run.fatal:
        raise StudentError(run.fatal)
    return Context(lesson, submission, run, [])


def render_submission(lesson, submission, scenes) -> dict:
    """Render scenes with a submission's files (the solution for references and figures).

    Raises StudentError or ShaderError with the first problem; used where a picture is wanted and
    a partial result is no use.
    """
    ctx = submission_context(lesson, submission, scenes)
    render = lesson.hook("render")
    return {sc.name: render(sc, ctx) for sc in scenes}


def lesson_views(lesson) -> dict:
    """A lesson's own debug views, ``VIEWS`` in its passes.py: name -> (what it shows,
    ``fn(scene, ctx) -> (H, W, 3)`` display colours in [0, 1]) — what the student's code makes
    of the scene (a term, a vector, a table), where the engine's views show its inputs."""
    mod = lesson.module("passes")
    return dict(getattr(mod, "VIEWS", {})) if mod else {}


def render_view(render, **render_keys):
    """A lesson view that is the scene rendered by the lesson's ``render`` with its ``[render]``
    table changed (``output="normal"`` …: a debug mode of the lesson's own shader)."""
    import copy

    def view(scene, ctx):
        sc = copy.deepcopy(scene)
        sc.render.update(render_keys)
        return render(sc, ctx)[..., :3]
    return view


def render_lesson_view(lesson, submission, scenes, name) -> dict:
    """Scene name -> lesson view ``name`` of it, made with the submission's code."""
    ctx = submission_context(lesson, submission, scenes)
    fn = lesson_views(lesson)[name][1]
    return {sc.name: np.clip(np.nan_to_num(np.asarray(fn(sc, ctx), dtype=np.float32)[..., :3],
                                           nan=1.0), 0.0, 1.0) for sc in scenes}
