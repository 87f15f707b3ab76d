"""Run a student's Python in a child process: in bubblewrap (:mod:`.bwrap`) where it is available,
with time, CPU, memory and file-size limits.

The child (:mod:`.child`) imports the student's modules and the lesson's ``calls.py``; every
student call's result crosses back as one frame on a pipe (:mod:`.frames`: a length-prefixed
header, then the array's raw bytes with its declared dtype and shape), read here with caps, so a
call that hangs or crashes costs only itself and the calls after it. Nothing the child prints is
trusted, and no file it could have written is ever opened.
"""
from __future__ import annotations

import contextlib
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

from . import ONE_BLAS_THREAD, bwrap, frames

PACKAGE_PARENT = Path(__file__).resolve().parents[2]
MAX_FILE_BYTES = 4 << 20          # a student file larger than this is not copied (nor read)
LOG_CHARS = 4000                  # what is kept of the student's printed output (the end)
SPARE_UID_BASE = 61000            # as root, each sandbox runs as an unused uid of its own
NPROC = 64                        # processes (threads) that uid may have


@dataclass
class StudentRun:
    outputs: dict = field(default_factory=dict)     # key -> np.ndarray
    errors: dict = field(default_factory=dict)      # key -> one-paragraph message
    fatal: str | None = None                        # the whole run failed (import error, timeout)
    log: str = ""                                   # what the student's code printed
    seconds: float = 0.0

    def send(self, stream) -> None:
        """Write this run as frames (the grader hands it to its grade child this way)."""
        frames.write(stream, {"event": "run", "errors": self.errors, "fatal": self.fatal,
                              "log": self.log, "seconds": self.seconds,
                              "keys": list(self.outputs)})
        for key, arr in self.outputs.items():
            frames.write_array(stream, {"event": "output", "key": key}, arr)
        frames.write(stream, {"event": "end"})
        stream.flush()

    @classmethod
    def receive(cls, stream) -> "StudentRun":
        head = frames.read(stream)
        if head is None or head[0].get("event") != "run":
            raise frames.FrameError("expected a student run")
        h = head[0]
        run = cls(errors=dict(h["errors"]), fatal=h["fatal"], log=h["log"], seconds=h["seconds"])
        while (f := frames.read(stream)) is not None and f[0].get("event") == "output":
            if f[1] is not None:
                f[1].setflags(write=False)
            run.outputs[f[0]["key"]] = f[1]
        return run


class Handle:
    """A running child: :func:`wait` collects it."""

    def __init__(self, proc, workdir: Path, timeout: float, reader: "frames.Reader", log, uid,
                 own_uid=None, held=None):
        self.proc, self.workdir, self.timeout, self.reader, self.log = proc, workdir, timeout, \
            reader, log
        self.started, self.uid = time.perf_counter(), uid
        self.own_uid = own_uid          # a spare uid taken for this child alone: given back
        self.held = held                # (lesson, submission): started ahead, waiting for release
        self.retry = None               # start()'s arguments where bubblewrap was only tried
        # a handle dropped without wait() or cancel() (an error between start and wait), or
        # left at the interpreter's exit: its child is ended and its folder removed all the same
        self._abandoned = weakref.finalize(self, _abandoned, proc, workdir)

    def release(self) -> "Handle":
        """A child started ahead (``start(..., hold=True)``: interpreter and numpy loaded, the
        student's files not read): copy the submission as it is now and let it go; its time
        limit counts from here."""
        lesson, submission = self.held
        copy = copy_submission(lesson, submission, self.workdir / "submission")
        job = json.loads((self.workdir / "job.json").read_text())
        job["files"] = [f for f in job["files"] if (copy / f).is_file()]
        (self.workdir / "job.json").write_text(json.dumps(job))
        self.held, self.started = None, time.perf_counter()
        try:
            self.proc.stdin.write(b"go\n")
            self.proc.stdin.close()
        except OSError:
            pass                        # it ended while held: wait() says how
        return self

    def cancel(self) -> None:
        """End a child that was never released (a watch that stops), leaving nothing."""
        self._abandoned.detach()
        _kill(self.proc)
        if self.own_uid is not None:
            release_uid(self.own_uid)
        self.reader.finish()
        self.log.finish()
        shutil.rmtree(self.workdir, ignore_errors=True)

    def wait(self) -> StudentRun:
        return wait(self)


class Remote:
    """A child the grader ran: its run arrives on ``stream`` (the grade child's stdin)."""

    def __init__(self, stream):
        self.stream = stream

    def wait(self) -> StudentRun:
        try:
            return StudentRun.receive(self.stream)
        except (frames.FrameError, OSError, ValueError) as exc:
            return StudentRun(fatal=f"the grader did not hand over your Python's results ({exc}).")


def start_for(lesson, submission: Path, sandboxed: bool | None = None, hold: bool = False):
    """Start the child for a submission's Python files that exist, or return None. Light on
    imports (no numpy), so ``playground check`` can start it before anything else. ``hold``:
    start it ahead and keep it waiting (``watch``: the next save only releases it)."""
    submission = Path(submission)
    # held: the files are read at release, so every Python file the lesson names is asked for
    py = python_files(lesson, submission, every=hold)
    if not py:
        return None
    return start(lesson, submission, child_scenes(lesson), py, sandboxed, hold=hold)


def python_files(lesson, submission: Path, every: bool = False) -> list[str]:
    """The lesson's Python files that the submission has (``every``: all it names)."""
    return [f for f in lesson.student_files if f.endswith(".py")
            and (every or (Path(submission) / f).is_file())]


def child_scenes(lesson) -> list:
    """The lesson's scenes as the child gets them: unvalidated, since validating imports the GL
    stack and the check validates the same files itself."""
    return [lesson.scene(n, validate=False) for n in lesson.scenes]


def child_env(**extra) -> dict:
    """This process's environment for a new interpreter that must import this package (the
    unsandboxed child, benchmarks and tests)."""
    env = dict(os.environ, **extra)          # extra may hold PYTHONPATH too (the Gradescope run)
    path = [str(PACKAGE_PARENT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(path))
    return env


def copy_submission(lesson, submission: Path, dest: Path) -> Path:
    """The student's own files only, copied without following links: nothing else of the
    folder, no symbolic links or special files (the files check reports them), nothing
    oversized. Readable by the sandbox uid; nobody can write the copy but its owner."""
    dest.mkdir(parents=True, exist_ok=True)
    os.chmod(dest, 0o755)
    for name in lesson.student_files:
        data = read_capped(Path(submission) / name, MAX_FILE_BYTES)
        if data is not None:
            (dest / name).write_bytes(data)
            os.chmod(dest / name, 0o644)
    return dest


def read_capped(path: Path, limit: int) -> bytes | None:
    """A regular file's bytes, or None: never follows a link, never blocks on a FIFO or device,
    never reads past ``limit``."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        import stat
        if not stat.S_ISREG(st.st_mode) or st.st_size > limit:
            return None
        with os.fdopen(fd, "rb", closefd=False) as f:
            return f.read(limit + 1)[:limit]
    finally:
        os.close(fd)


_uids: set = set()
_uids_lock = threading.Lock()


def take_uid():
    """As root, an unused uid for one sandbox (none that another of ours or any process uses),
    so that RLIMIT_NPROC binds and sandboxes never share an owner; None otherwise. Give it back
    with :func:`release_uid`."""
    if os.geteuid() != 0:
        return None
    with _uids_lock:
        running = {_owner(p) for p in os.listdir("/proc") if p.isdigit()}
        uid = next(u for u in range(SPARE_UID_BASE, SPARE_UID_BASE + 4000)
                   if u not in _uids and u not in running)
        _uids.add(uid)
        return uid


def release_uid(uid) -> None:
    with _uids_lock:
        _uids.discard(uid)


@contextlib.contextmanager
def spare_uid():
    """:func:`take_uid` for the length of a ``with`` block."""
    uid = take_uid()
    try:
        yield uid
    finally:
        release_uid(uid)


def _owner(pid: str):
    try:
        return os.stat(f"/proc/{pid}").st_uid
    except OSError:
        return None


def start(lesson, submission: Path, scenes, py_files, sandboxed: bool | None = None,
          uid=None, hold: bool = False) -> Handle:
    """Start the child. ``sandboxed``: True (bubblewrap; the caller checked
    :func:`bwrap.problem`), False (a plain process: a student's own machine without
    bubblewrap, or ``--no-sandbox``), None (bubblewrap where it works). ``uid``: as root, the
    uid to run as (default: a spare one for this child's lifetime)."""
    # None: bubblewrap where it works, found out by trying the real sandbox (wait() falls back
    # to a plain process if it could not start), not by a probe sandbox before every check
    fallback = sandboxed is None and not hold and shutil.which("bwrap") is not None
    if sandboxed is None:
        sandboxed = fallback or bwrap.problem() is None
    own_uid = take_uid() if sandboxed and uid is None else None
    uid = own_uid if own_uid is not None else uid
    workdir = Path(tempfile.mkdtemp(prefix="playground-student-"))
    os.chmod(workdir, 0o755)
    copy = workdir / "submission"
    if not hold:                    # held: Handle.release copies it, as it is then
        copy_submission(lesson, submission, copy)
    job = _job(lesson, copy, [f for f in py_files if hold or (copy / f).is_file()], scenes, uid)
    (workdir / "job.json").write_text(json.dumps(job))
    os.chmod(workdir / "job.json", 0o644)
    argv = [sys.executable, "-m", "playground.checking.child", str(workdir / "job.json")] + \
        (["--hold"] if hold else [])
    results_r, results_w = os.pipe()
    frames.widen(results_w)
    log_r, log_w = os.pipe()
    if sandboxed:
        ro = [workdir, lesson.path / "calls.py", lesson.path / "scenes",
              *_scene_files(scenes)]
        cmd = bwrap.command("student", argv, ro=[p for p in ro if os.path.exists(p)],
                            env={"HOME": "/tmp", "PLAYGROUND_RESULTS_FD": str(results_w)},
                            uid=uid)
        env = None
    else:
        cmd = argv
        env = child_env(**ONE_BLAS_THREAD, PYTHONDONTWRITEBYTECODE="1", HOME=str(workdir),
                        MPLBACKEND="Agg", PLAYGROUND_RESULTS_FD=str(results_w))
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE if hold else subprocess.DEVNULL,
                                stdout=log_w, stderr=log_w,
                                cwd="/tmp" if sandboxed else workdir, env=env,
                                pass_fds=(results_w,), start_new_session=True)
    except OSError:
        for fd in (results_r, log_r):
            os.close(fd)
        release_uid(own_uid)
        shutil.rmtree(workdir, ignore_errors=True)
        raise
    finally:
        os.close(results_w)
        os.close(log_w)
    reader = frames.Reader(os.fdopen(results_r, "rb", buffering=0))
    log = frames.Tail(os.fdopen(log_r, "rb", buffering=0), LOG_CHARS)
    h = Handle(proc, workdir, lesson.time_limit, reader, log, uid, own_uid,
               held=(lesson, Path(submission)) if hold else None)
    h.retry = (lesson, submission, scenes, py_files) if fallback else None
    return h


def _job(lesson, copy: Path, files, scenes, uid) -> dict:
    """What the child reads: where the lesson's calls and the student's files are, the
    scenes, and the limits."""
    return {"lesson_dir": str(lesson.path), "submission": str(copy), "files": list(files),
            "scenes": [s.to_dict() for s in scenes], "memory_limit_mb": lesson.memory_limit_mb,
            "cpu_limit_s": lesson.time_limit + 1, "nproc": NPROC if uid is not None else None,
            "call_time_limit": lesson.call_time_limit, "imports": list(lesson.imports)}


def _scene_files(scenes) -> list[Path]:
    """Files a scene names that the lesson's calls may read (a lat-long environment)."""
    out = []
    for sc in scenes:
        env = (getattr(sc, "extra", {}) or {}).get("map", {}).get("environment")
        if isinstance(env, str) and env != "default":
            out.append(Path(env))
    return out


def _wait(proc, timeout: float) -> bool:
    """Wait for the child; False on timeout. A pidfd wakes us the moment it exits, where
    Popen.wait(timeout) would poll in sleeps of up to 50 ms."""
    if hasattr(os, "pidfd_open"):
        try:
            fd = os.pidfd_open(proc.pid)
        except OSError:
            fd = None
        if fd is not None:
            try:
                ready, _, _ = select.select([fd], [], [], timeout)
            finally:
                os.close(fd)
            if not ready:
                return False
    try:
        proc.wait(timeout=timeout)
        return True
    except subprocess.TimeoutExpired:
        return False


def _kill(proc) -> None:
    """End the child and everything it started: the process group here; in bubblewrap the PID
    namespace goes with it (--die-with-parent), so a setsid() fork chain ends too."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def _abandoned(proc, workdir) -> None:
    if proc.poll() is None:          # never reaped: its pid cannot be another process's yet
        _kill(proc)
    shutil.rmtree(workdir, ignore_errors=True)


def wait(h: Handle) -> StudentRun:
    try:
        timed_out = not _wait(h.proc, max(0.1, h.timeout - (time.perf_counter() - h.started)))
    finally:
        _kill(h.proc)                # also on Ctrl-C while waiting: nothing outlives the check
    if h.own_uid is not None:
        release_uid(h.own_uid)
    seconds = time.perf_counter() - h.started
    records = h.reader.finish()
    log = h.log.finish()
    shutil.rmtree(h.workdir, ignore_errors=True)
    h._abandoned.detach()
    if h.retry and not records and h.proc.returncode and bwrap.problem():
        # bubblewrap could not make the sandbox here (it ran nothing): a plain process, as the
        # probe would have chosen (a student's own machine; the grader never gets here)
        return wait(start(*h.retry, sandboxed=False))
    return _outcome(records, h.reader.problem, log, seconds, timed_out, h.proc.returncode,
                    h.timeout)


def _outcome(records, problem, log, seconds, timed_out, code, timeout) -> StudentRun:
    """The run that a child's result frames, its printed output and its end tell."""
    run = StudentRun(log=log, seconds=seconds)
    pending = None
    for rec, arr in records:
        event = rec["event"]
        if event == "start":
            pending = rec
        elif event == "done":
            if arr is not None:
                arr.setflags(write=False)    # shared by every check that reads it, unchanged
                run.outputs[rec["key"]] = arr
            else:
                call = pending["call"] if pending else rec["key"]
                run.errors[rec["key"]] = f"{call} returned something that is not a numeric " \
                                         f"array ({rec.get('problem', 'unreadable')})."
            pending = None
        elif event == "error":
            run.errors[rec["key"]] = rec["message"]
            pending = None
        elif event == "fatal":
            run.fatal = rec["message"]
    if problem and run.fatal is None:
        run.fatal = problem
    finished = any(r["event"] == "finished" for r, _ in records)
    if timed_out:
        culprit = f" while running {pending['call']}" if pending else ""
        run.fatal = (f"Your Python code did not finish within {timeout:g} s{culprit}: "
                     "look for an infinite loop or a very slow Python loop (use numpy arrays).")
    elif pending is not None and run.fatal is None:
        why = {-9: "it was killed (memory limit, or a signal)",
               -11: "it crashed (segmentation fault)",
               -int(signal.SIGXCPU): f"it used up its CPU time (limit {timeout + 2:g} s)",
               -int(signal.SIGXFSZ): "it wrote a file over the size limit (256 MiB)",
               0: "it exited early (sys.exit or os._exit in your code?)"}.get(
            code, f"the process ended with code {code}")
        run.fatal = f"Your Python code stopped during {pending['call']}: {why}."
    elif run.fatal is None and not finished:
        last = run.log.strip().splitlines()[-1] if run.log.strip() else ""
        if "Traceback" in run.log and not any(r["event"] == "start" for r, _ in records):
            run.fatal = (f"The checker's child process failed before calling your code ({last}). "
                         "This is a bug in the playground, not in your submission: report it.")
        else:
            run.fatal = ("Your Python code ended the checker's process before it finished "
                         f"(exit code {code}); do not call sys.exit() or "
                         "os._exit(), and keep memory use below the limit.")
    return run


def run(lesson, submission: Path, scenes, py_files) -> StudentRun:
    return wait(start(lesson, submission, scenes, py_files))
