"""The one check code path: ``playground check``, pytest and the grader all call :func:`check`.

Order: run the student's Python in a child process (while this process creates the GL context and
reads the references), then the lesson's numeric checks on what the student built, then one image
check per scene against the committed reference.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import gpu, lessons, references, sandbox
from .compare import attach_flip, compare
from .passes import ShaderError, Source


class StudentError(ValueError):
    """Something the student must fix; the message is shown as is."""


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


@dataclass
class Verdict:
    lesson: str
    submission: str
    checks: list[Check]
    messages: list[str] = field(default_factory=list)
    seconds: float = 0.0
    renderer: dict = field(default_factory=dict)
    log: str = ""                    # what the student's Python printed (last 4000 characters)

    @property
    def passed(self) -> bool:
        return bool(self.checks) and all(c.passed for c in self.checks) and not self.messages

    @property
    def score(self) -> float:
        return float(sum(c.score for c in self.checks))

    @property
    def max_score(self) -> float:
        return float(sum(c.max_score for c in self.checks))

    def to_dict(self) -> dict:
        return {"lesson": self.lesson, "submission": self.submission, "passed": self.passed,
                "score": self.score, "max_score": self.max_score, "seconds": self.seconds,
                "messages": self.messages, "renderer": self.renderer, "student_output": self.log,
                "checks": [c.to_dict() for c in self.checks]}


def messages(fn, *args, shader: str | None = None) -> list[str]:
    """Run one part of a lesson's numeric check: its messages, or the StudentError that stopped
    it as one message; with ``shader`` (the student's GLSL file), a compile error too."""
    try:
        return list(fn(*args))
    except StudentError as exc:
        return [str(exc)]
    except ShaderError as exc:
        if shader is None:
            raise
        return [f"{shader} does not compile:\n{exc}"]


def numeric_check(name: str, msgs: list[str], points, kind: str = "numeric") -> Check:
    """Pass when there is nothing to say; repeated messages are shown once, in order."""
    return Check(name, kind, "fail" if msgs else "pass", float(points), list(dict.fromkeys(msgs)))


class Context:
    """What a lesson's ``numeric_checks`` and ``render`` see of a submission."""

    def __init__(self, lesson, submission: Path, run: sandbox.StudentRun, missing: list[str]):
        self.lesson, self.submission, self.run, self.missing = lesson, submission, run, missing
        self.stats: dict = {}        # scene name -> what render() built (tables, bytes, passes)
        self._failed_glsl: dict = {}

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
        a = a.astype(np.float64)
        if not np.isfinite(a).all():
            i = int(np.argmin(np.isfinite(a).reshape(len(a), -1).all(axis=1)))
            raise StudentError(f"{what} contains NaN or Inf (first at index {i}): look for a "
                               "division by zero or a power of a negative number.")
        return a


def _file_check(lesson, submission: Path) -> tuple[Check | None, list[str]]:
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


def check(lesson, submission, out_dir: Path | None = None, with_flip: bool = True,
          started: "sandbox.Handle | None | bool" = False, pictures: str = "all") -> Verdict:
    """Check a submission folder against a lesson's references; never raises for student errors.

    ``started`` is the child from :func:`sandbox.start_for` if the caller started it early
    (``False``: start it here). ``pictures="failed"`` writes pictures (and computes FLIP, which
    informs but never decides) only for images that do not pass — the grader's choice, since
    most of a class passes most images; verdicts are the same either way.
    """
    t0 = time.perf_counter()
    if isinstance(lesson, str):
        lesson = lessons.get(lesson)
    submission = Path(submission)
    checks: list[Check] = []
    file_check, missing = _file_check(lesson, submission)
    if file_check:
        checks.append(file_check)
    scenes = [lesson.scene(n) for n in lesson.scenes]
    handle = sandbox.start_for(lesson, submission) if started is False else started
    ctx = Context(lesson, submission, None, missing)
    mod = lesson.module()
    try:
        # Everything that does not depend on the student's Python overlaps with the child's
        # work, the lesson's early checks (a shader probe) included.
        refs = references.load(lesson)
        from . import render as render_mod
        gpu.context()
        early = mod.early_checks(ctx) if hasattr(mod, "early_checks") else []
    finally:
        run = sandbox.wait(handle) if handle else sandbox.StudentRun()   # never leave it running
    missing_py = [f for f in lesson.student_files if f.endswith(".py") and f in missing]
    if missing_py and not run.fatal:
        # one reason, not one "was not computed" per call
        run.fatal = (f"not checked: {', '.join(missing_py)} "
                     f"{'is' if len(missing_py) == 1 else 'are'} missing (see the files check).")
    ctx.run = run
    checks += mod.numeric_checks(ctx) + early
    for sc in scenes:
        # the n·l / n·v buffer only serves the diagnosis of a failing image: made on demand
        aux = (lambda sc=sc: render_mod.aux_buffer(sc))
        checks.append(_image_check(lesson, mod, sc, ctx, refs.get(sc.name), aux, out_dir,
                                   with_flip, pictures))
    return Verdict(lesson.id, str(submission), checks, seconds=time.perf_counter() - t0,
                   renderer=gpu.info(), log=run.log)


def render_submission(lesson, submission, scenes) -> dict:
    """Render scenes with a submission's files (the solution for references and figures).

    Raises StudentError or ShaderError with the first problem; used where a picture is wanted and
    a partial result is no use.
    """
    submission = Path(submission)
    file_check, missing = _file_check(lesson, submission)
    if file_check:
        raise StudentError(file_check.messages[0])
    py = [f for f in lesson.student_files if f.endswith(".py")]
    run = sandbox.run(lesson, submission, scenes, py) if py else sandbox.StudentRun()
    if run.fatal:
        raise StudentError(run.fatal)
    ctx = Context(lesson, submission, run, [])
    mod = lesson.module()
    return {sc.name: mod.render(sc, ctx) for sc in scenes}


def _image_check(lesson, mod, sc, ctx, ref, aux, out_dir, with_flip, pictures="all") -> Check:
    pts = float(lesson.points.get("image", 1))
    name = f"image: {sc.name}"
    try:
        img = mod.render(sc, ctx)
    except (StudentError, ShaderError) as exc:
        return Check(name, "image", "fail", pts, [f"not rendered: {exc}"])
    if ref is None:
        return Check(name, "image", "fail", pts, [
            f"no reference image for scene {sc.name}: run `playground refs {lesson.id}`."])
    res = compare(img, ref, lesson.tolerance_for(sc.name), aux, with_flip=False)
    wanted = pictures == "all" or (pictures == "failed" and res.status != "pass")
    if with_flip and wanted:
        attach_flip(res, img, ref)
    figures = dict(res.figures, **({"render": ctx.stats[sc.name]} if sc.name in ctx.stats else {}))
    check_ = Check(name, "image", res.status, pts, list(res.hints), figures)
    if out_dir is not None and wanted:
        from .report import write_compare
        check_.images = write_compare(Path(out_dir), sc.name, img, ref, res,
                                      lesson.tolerance_for(sc.name))
    return check_
