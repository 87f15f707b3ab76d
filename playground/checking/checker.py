"""The one check code path: ``playground check``, pytest and the grader all call :func:`check`.

Order: run the student's Python in a child process (while this process creates the GL context and
reads the references), then the lesson's numeric checks on what the student built, then one image
check per scene against the committed reference.
"""
from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path


from ..engine import gpu
from . import lessons, references, sandbox
from .answers import AnswerMissing
from .compare import attach_flip, compare
from ..engine.passes import ShaderError
from .submission import Check, Context, StudentError, check_files


@dataclass
class Verdict:
    lesson: str
    submission: str
    checks: list[Check]
    messages: list[str] = field(default_factory=list)
    seconds: float = 0.0
    renderer: dict = field(default_factory=dict)
    log: str = ""                    # what the student's Python printed (last 4000 characters)
    # where the check's time went: phase -> seconds, in order (`playground check --timings`)
    timings: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return bool(self.checks) and all(c.passed for c in self.checks) and not self.messages

    @property
    def score(self) -> float:
        return float(sum(c.score for c in self.checks))

    @property
    def max_score(self) -> float:
        return float(sum(c.max_score for c in self.checks))

    def _repr_html_(self) -> str:
        """The verdict as an HTML table (Jupyter shows it): one row per check, its status,
        points and messages; everything the student's code could have put there escaped."""
        from html import escape
        colour = {"pass": "#2e7d32", "warn": "#b26a00", "fail": "#c62828"}
        rows = "".join(
            f"<tr><td style='color:{colour.get(c.status, '#000')}'><b>{c.status.upper()}</b>"
            f"</td><td>{escape(c.name)}</td><td>{c.score:g}/{c.max_score:g}</td><td>"
            + "<br>".join(escape(m) for m in c.messages) + "</td></tr>" for c in self.checks)
        head = (f"<b>{escape(self.lesson)}</b>: {'PASS' if self.passed else 'FAIL'}, score "
                f"{self.score:g}/{self.max_score:g}")
        notes = "".join(f"<p>{escape(m)}</p>" for m in self.messages)
        return (f"<div><p>{head}</p>{notes}<table><tr><th></th><th>check</th><th>points</th>"
                f"<th>what it says</th></tr>{rows}</table></div>")

    def to_dict(self) -> dict:
        return {"lesson": self.lesson, "submission": self.submission, "passed": self.passed,
                "score": self.score, "max_score": self.max_score, "seconds": self.seconds,
                "messages": self.messages, "renderer": self.renderer, "student_output": self.log,
                "timings": self.timings, "checks": [c.to_dict() for c in self.checks]}


def check(lesson, submission, out_dir: Path | None = None, with_flip: bool = True,
          started: "sandbox.Handle | None | bool" = False, pictures: str = "all") -> Verdict:
    """Check a submission folder against a lesson's references; never raises for student errors.

    ``started`` is the child from :func:`sandbox.start_for` if the caller started it early, or
    a :class:`sandbox.Remote` whose run the grader hands over (``False``: start it here). ``pictures="failed"`` writes pictures (and computes FLIP, which
    informs but never decides) only for images that do not pass — the grader's choice, since
    most of a class passes most images; verdicts are the same either way.
    """
    t0 = time.perf_counter()
    lap = _Laps()
    if isinstance(lesson, str):
        lesson = lessons.get(lesson)
    submission = Path(submission)
    checks: list[Check] = []
    file_check, missing = check_files(lesson, submission)
    if file_check:
        checks.append(file_check)
    ctx = Context(lesson, submission, None, missing)
    scenes = ctx.scenes
    handle = sandbox.start_for(lesson, submission) if started is False else started
    try:
        # Everything that does not depend on the student's Python overlaps with the child's
        # work, the lesson's early checks (a shader probe) included.
        lap("the submission's files and the scenes read")
        refs = references.load(lesson)
        lap("references read (OpenImageIO imported at the first)")
        from ..engine import render as render_mod
        gpu.context()
        lap("GL context (moderngl imported, the context made)")
        early_checks = lesson.hook("early_checks")
        early = _unless_unrecorded(early_checks, ctx) if early_checks else []
        lap("early checks (while the child runs)")
    finally:
        run = handle.wait() if handle else sandbox.StudentRun()   # never leave it running
    lap("waited for the student's Python")
    missing_py = [f for f in lesson.student_files if f.endswith(".py") and f in missing]
    if missing_py and not run.fatal:
        # one reason, not one "was not computed" per call
        run.fatal = (f"not checked: {', '.join(missing_py)} "
                     f"{'is' if len(missing_py) == 1 else 'are'} missing (see the files check).")
    ctx.run = run
    checks += _unless_unrecorded(lesson.hook("numeric_checks"), ctx) + early
    lap("numeric checks")
    pending: list = []
    writer = _Writer()
    try:
        for sc in scenes:
            # the n·l / n·v buffer only serves the diagnosis of a failing image: made on demand
            aux = (lambda sc=sc: render_mod.aux_buffer(sc))
            checks.append(_image_check(lesson, sc, ctx, refs.get(sc.name), aux, out_dir,
                                       with_flip, pictures, writer, pending))
        lap(f"{len(scenes)} scenes drawn and compared")
    finally:
        writer.close()                            # every picture asked for is written
    lap("the pictures' tail")
    for check_, written in pending:
        check_.images = written.result()          # a write that failed raises here, as before
    return Verdict(lesson.id, str(submission), checks, seconds=time.perf_counter() - t0,
                   renderer=gpu.info(), log=run.log, timings=lap.phases)


class _Laps:
    """Seconds between calls, each named for what was done since the one before."""

    def __init__(self):
        self.phases: dict = {}
        self._last = time.perf_counter()

    def __call__(self, what: str) -> None:
        now = time.perf_counter()
        self.phases[what] = round(now - self._last, 4)
        self._last = now


class _Writer:
    """One thread that writes a check's pictures, in the order given, while the next scene
    renders (OpenImageIO lets go of the GIL): 10–15 % of a check had been PNG and EXR writing.
    Not concurrent.futures, whose import brings logging's: 10–12 ms of every check.

    A scene's pictures take about as long as its render and comparison, so the thread is
    still behind when the last scene is compared: :meth:`close` then writes what is left
    beside it, taking jobs from the same queue (the pictures are files of their own)."""

    def __init__(self):
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._work, name="check-pictures", daemon=True)
        self._thread.start()

    @staticmethod
    def _run(job) -> None:
        written, fn, args = job
        try:
            written.value = fn(*args)
        except BaseException as exc:          # raised by result(), in the check's thread
            written.error = exc

    def _work(self) -> None:
        while (job := self._jobs.get()) is not None:
            self._run(job)

    def submit(self, fn, *args) -> "_Written":
        written = _Written()
        self._jobs.put((written, fn, args))
        return written

    def close(self) -> None:
        while True:                           # each job is taken once, by one of the two
            try:
                job = self._jobs.get_nowait()
            except queue.Empty:
                break
            self._run(job)
        self._jobs.put(None)
        self._thread.join()


class _Written:
    value, error = None, None

    def result(self):
        if self.error is not None:
            raise self.error
        return self.value


def _unless_unrecorded(hook, ctx) -> list[Check]:
    """A lesson's checks; in a student pack whose recorded answers lack an input the lesson
    fixes (a pack exported before its lesson changed), one line saying so instead of a
    traceback. Per-call gaps (a larger table than asked for) are warned about in the check."""
    try:
        return hook(ctx)
    except AnswerMissing as exc:
        return [Check("numeric", "numeric", "fail", 0.0, [str(exc)])]


def _image_check(lesson, sc, ctx, ref, aux, out_dir, with_flip, pictures, writer,
                 pending: list) -> Check:
    pts = float(lesson.points.get("image", 1))
    name = f"image: {sc.name}"
    try:
        img = lesson.hook("render")(sc, ctx)
    except (StudentError, ShaderError) as exc:
        return Check(name, "image", "fail", pts, [f"not rendered: {exc}"])
    if ref is None:
        return Check(name, "image", "fail", pts, [
            f"no reference image for scene {sc.name}: run `playground refs {lesson.id}`."])
    res = compare(img, ref, lesson.tolerance_for(sc.name), aux, with_flip=False)
    wanted = pictures == "all" or (pictures == "failed" and res.status != "pass")
    if with_flip and wanted and res.status != "pass":
        # FLIP informs and never decides: it is worth its 45 ms only where something is off
        attach_flip(res, img, ref)
    figures = dict(res.figures, **({"render": ctx.stats[sc.name]} if sc.name in ctx.stats else {}))
    check_ = Check(name, "image", res.status, pts, list(res.hints), figures)
    if out_dir is not None and wanted:
        from .report import write_compare
        pending.append((check_, writer.submit(write_compare, Path(out_dir), sc.name, img, ref,
                                              res, lesson.tolerance_for(sc.name))))
    return check_
