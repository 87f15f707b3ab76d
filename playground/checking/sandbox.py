"""Run a student's Python in a child process with time and memory limits.

The child (``playground.checking.child``) imports the student's modules and the lesson's ``compute``; every
student call writes its result to its own file as soon as it returns, so a call that hangs or
crashes costs only itself and the calls after it. The parent reads arrays back and judges them;
nothing the child prints is trusted.
"""
from __future__ import annotations

import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

PACKAGE_PARENT = Path(__file__).resolve().parents[2]


@dataclass
class StudentRun:
    outputs: dict = field(default_factory=dict)     # key -> np.ndarray
    errors: dict = field(default_factory=dict)      # key -> one-paragraph message
    fatal: str | None = None                        # the whole run failed (import error, timeout)
    log: str = ""                                   # what the student's code printed
    seconds: float = 0.0


class Handle:
    def __init__(self, proc, workdir: Path, timeout: float, started: float, uid=None):
        self.proc, self.workdir, self.timeout, self.started = proc, workdir, timeout, started
        self.uid = uid


def start_for(lesson, submission: Path, zygote: "Zygote | None" = None):
    """Start the child for a submission's Python files that exist, or return None. Light on
    imports (no numpy), so ``playground check`` can start it before anything else."""
    submission = Path(submission)
    py = [f for f in lesson.student_files if f.endswith(".py") and (submission / f).is_file()]
    if not py:
        return None
    return start(lesson, submission, [lesson.scene(n) for n in lesson.scenes], py, zygote)


MAX_FILE_BYTES = 4 << 20          # a student file larger than this is not copied (nor read)
SANDBOX_UID_BASE = 61000          # when run as root, student code runs as an unused uid of its own


def child_env(**extra) -> dict:
    """This process's environment for a new interpreter that must import this package."""
    path = [str(PACKAGE_PARENT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                                    if p]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(path), **extra)


class Zygote:
    """A helper process with numpy and the checker already imported that forks one child per
    job: about 10 ms instead of a new interpreter's 0.25 s of CPU, which is what a grader
    checking many lessons in one process pays most for. Create it before the GL context exists:
    forking a process that has driver threads is unsafe. Jobs run one at a time."""

    def __init__(self, target: str = "playground.checking.child:main", preload: str | None = None,
                 preload_args=(), fresh: bool = False):
        """``target`` ("module:function") runs in each forked child with the job's path;
        ``preload`` ("module:function", called with ``preload_args``) runs once in the zygote,
        so that every child inherits what it loaded. ``fresh`` starts the zygote as a new
        interpreter instead of a fork of this process: needed where this process may already
        have a GL context or other threads (the grader inside a test run, say)."""
        req_r, self.req = os.pipe()
        self.rep, rep_w = os.pipe()
        self.proc = None
        if fresh:
            env = child_env(OPENBLAS_NUM_THREADS="1")
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "playground.checking.sandbox", str(req_r), str(rep_w), target,
                 preload or "", json.dumps(list(preload_args))],
                pass_fds=(req_r, rep_w), stdin=subprocess.DEVNULL, env=env,
                start_new_session=True)
            self.pid = self.proc.pid
        else:
            # imported here so that forks inherit them
            from . import child  # noqa: F401
            from ..engine import scene  # noqa: F401
            import numpy  # noqa: F401
            self.pid = os.fork()
            if self.pid == 0:                          # the zygote
                _zygote_main(req_r, rep_w, target, preload, preload_args)
        os.close(req_r)
        os.close(rep_w)
        self.replies = os.fdopen(self.rep, "rb", buffering=0)

    def spawn(self, job: Path, workdir: Path, log: Path) -> "_Forked":
        os.write(self.req, f"{job}\t{workdir}\t{log}\n".encode())
        return _Forked(int(self._line()), self)

    def _line(self) -> str:
        out = b""
        while not out.endswith(b"\n"):
            ch = self.replies.read(1)
            if not ch:
                raise RuntimeError("the sandbox zygote died")
            out += ch
        return out.decode().strip()

    def close(self):
        os.close(self.req)
        self.replies.close()
        if self.proc is not None:
            self.proc.wait()
        else:
            os.waitpid(self.pid, 0)


def _zygote_main(req_r, rep_w, target, preload, preload_args):
    # keep only our two pipe ends: a sibling zygote's request pipe held open here would keep
    # that zygote from ever seeing its end (fork ignores close-on-exec)
    lo, hi = min(req_r, rep_w), max(req_r, rep_w)
    os.closerange(3, lo)
    os.closerange(lo + 1, hi)
    os.closerange(hi + 1, 1 << 16)
    if preload:
        import importlib
        module, function = preload.split(":")
        getattr(importlib.import_module(module), function)(*preload_args)
    _serve(req_r, rep_w, target)


def _serve(req_r: int, rep_w: int, target: str):
    """The zygote's loop: fork a child per request, report its pid, then its exit status."""
    import importlib
    import traceback
    requests = os.fdopen(req_r, "rb")
    for line in requests:
        job, workdir, log = line.decode().rstrip("\n").split("\t")
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                os.setsid()
                fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
                null = os.open(os.devnull, os.O_RDONLY)
                os.dup2(null, 0)
                os.dup2(fd, 1)
                os.dup2(fd, 2)
                os.closerange(3, 1 << 16)
                os.chdir(workdir)
                os.environ["HOME"] = workdir
                # closefd=False: the objects these replace may wrap fd 1 and 2 too (a zygote's
                # child forking again); collecting them must not close the new log
                sys.stdout = os.fdopen(1, "w", buffering=1, closefd=False)
                sys.stderr = os.fdopen(2, "w", buffering=1, closefd=False)
                module, function = target.split(":")
                getattr(importlib.import_module(module), function)(job)
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:  # noqa: BLE001 - report it in the log, like an interpreter
                traceback.print_exc()
            finally:
                os._exit(code)
        os.write(rep_w, f"{pid}\n".encode())
        _, status = os.waitpid(pid, 0)
        code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        os.write(rep_w, f"{code}\n".encode())
    os._exit(0)


class _Forked:
    """A zygote's child, with the part of Popen's interface that wait() and _kill() use."""

    def __init__(self, pid: int, zygote: Zygote):
        self.pid, self.zygote, self.returncode = pid, zygote, None

    def wait(self, timeout=None):
        if self.returncode is None:
            if timeout is not None:
                ready, _, _ = select.select([self.zygote.rep], [], [], timeout)
                if not ready:
                    raise subprocess.TimeoutExpired("sandbox", timeout)
            self.returncode = int(self.zygote._line())
        return self.returncode


def start(lesson, submission: Path, scenes, py_files, zygote: Zygote | None = None) -> Handle:
    workdir = Path(tempfile.mkdtemp(prefix="playground-student-"))
    # The child sees a copy of the student's own files only: nothing else of the submission
    # folder, no symbolic links (they are reported by the files check), nothing oversized.
    copy = workdir / "submission"
    copy.mkdir()
    for name in lesson.student_files:
        src = Path(submission) / name
        if src.is_file() and not src.is_symlink() and src.stat().st_size <= MAX_FILE_BYTES:
            shutil.copyfile(src, copy / name)
    uid = sandbox_uid()
    job = {"lesson_dir": str(lesson.path), "submission": str(copy),
           "files": [f for f in py_files if (copy / f).is_file()],
           "scenes": [s.to_dict() for s in scenes], "out": str(workdir), "uid": uid,
           "hide": _hidden_paths() if uid is not None else [],
           "memory_limit_mb": lesson.memory_limit_mb, "cpu_limit_s": lesson.time_limit + 1}
    (workdir / "job.json").write_text(json.dumps(job))
    if zygote is not None:
        proc = zygote.spawn(workdir / "job.json", workdir, workdir / "log.txt")
        return Handle(proc, workdir, lesson.time_limit, time.perf_counter(), uid)
    env = child_env(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONDONTWRITEBYTECODE="1",
                    HOME=str(workdir), MPLBACKEND="Agg")
    log = open(workdir / "log.txt", "wb")
    proc = subprocess.Popen([sys.executable, "-m", "playground.checking.child", str(workdir / "job.json")],
                            stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                            cwd=workdir, env=env, close_fds=True, start_new_session=True)
    log.close()
    return Handle(proc, workdir, lesson.time_limit, time.perf_counter(), uid)


def sandbox_uid():
    """The unused uid this process's student code runs as (None unless root). The grader names
    one per grade child ($PLAYGROUND_SANDBOX_UID) so that students graded at the same time never
    share one: with pid % 1000 two could, and then one student's code could kill the other's or
    write into its work folder. A lone ``playground check`` derives one from its pid."""
    if os.geteuid() != 0:
        return None
    named = os.environ.get("PLAYGROUND_SANDBOX_UID", "")
    return int(named) if named.isdigit() else SANDBOX_UID_BASE + os.getpid() % 1000


def uid_running(uid) -> bool:
    """Whether any process runs as this uid."""
    return any(p.isdigit() and _owner(p) == uid for p in os.listdir("/proc"))


def _hidden_paths() -> list[str]:
    """What student code must not read: every lesson's solution/ and the repository's tests/
    (its correct submissions are solutions too)."""
    from . import lessons
    root = lessons.root()
    found = [p for p in root.glob("*/solution") if p.is_dir()] if root.is_dir() else []
    tests = PACKAGE_PARENT / "tests"
    return [str(p) for p in found + ([tests] if tests.is_dir() else [])]


def _kill(proc, uid=None, keep=None):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()
    kill_uid(uid, keep)


def kill_uid(uid, keep=None) -> None:
    """SIGKILL every process of a sandbox uid: what escaped the process group (setsid, a fork
    storm) still runs as that uid. Also used by the grader when it had to kill a grade child,
    whose own clean-up then never ran."""
    if uid is None:
        return
    for _ in range(20):                # until none is left: one may fork while we kill
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit() and _owner(p) == uid]
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if not pids:
            break
        time.sleep(0.05)
    # and what it left in the shared temporary folders, which the next student on this uid
    # could otherwise read
    for tmp in ("/tmp", "/var/tmp", "/dev/shm"):
        try:
            entries = list(os.scandir(tmp))
        except OSError:
            continue
        for e in entries:
            try:
                if e.stat(follow_symlinks=False).st_uid != uid or (
                        keep is not None and os.path.realpath(e.path) == os.path.realpath(keep)):
                    continue                   # the job's own folder is read, then removed
                if e.is_dir(follow_symlinks=False):
                    shutil.rmtree(e.path, ignore_errors=True)
                else:
                    os.unlink(e.path)
            except OSError:
                pass


def _owner(pid: str):
    try:
        return os.stat(f"/proc/{pid}").st_uid
    except OSError:
        return None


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


def wait(h: Handle) -> StudentRun:
    import numpy as np
    run = StudentRun()
    timed_out = not _wait(h.proc, max(0.1, h.timeout - (time.perf_counter() - h.started)))
    _kill(h.proc, h.uid, h.workdir)     # also ends anything the student's code left running
    run.seconds = time.perf_counter() - h.started
    try:
        run.log = (h.workdir / "log.txt").read_bytes()[-4000:].decode("utf-8", "replace")
        lines = (h.workdir / "progress.jsonl").read_text(errors="replace").splitlines()
    except OSError:
        lines = []
    records = _records(lines)
    pending = None
    for rec in records:
        if rec["event"] == "start":
            pending = rec
        elif rec["event"] == "done":
            try:
                run.outputs[rec["key"]] = np.load(_output_file(h.workdir, rec["file"]),
                                                  allow_pickle=False)
            except (OSError, ValueError) as exc:
                # a "done" record names no call (rec["call"] was a KeyError here): the start does
                call = pending["call"] if pending else rec["key"]
                run.errors[rec["key"]] = f"{call} returned something that is not a numeric " \
                                         f"array ({exc})."
            pending = None
        elif rec["event"] == "error":
            run.errors[rec["key"]] = rec["message"]
            pending = None
        elif rec["event"] == "fatal":
            run.fatal = rec["message"]
    if timed_out:
        culprit = f" while running {pending['call']}" if pending else ""
        run.fatal = (f"Your Python code did not finish within {h.timeout:g} s{culprit}: "
                     "look for an infinite loop or a very slow Python loop (use numpy arrays).")
    elif pending is not None and run.fatal is None:
        code = h.proc.returncode
        why = {-9: "it was killed (memory or CPU limit)", -11: "it crashed (segmentation fault)",
               0: "it exited early (sys.exit or os._exit in your code?)"}.get(
            code, f"the process ended with code {code}")
        run.fatal = f"Your Python code stopped during {pending['call']}: {why}."
    elif run.fatal is None and not any(r["event"] == "finished" for r in records):
        last = run.log.strip().splitlines()[-1] if run.log.strip() else ""
        if "Traceback" in run.log and not any(r["event"] == "start" for r in records):
            run.fatal = (f"The checker's child process failed before calling your code ({last}). "
                         "This is a bug in the playground, not in your submission: report it.")
        else:
            run.fatal = ("Your Python code ended the checker's process before it finished "
                         f"(exit code {h.proc.returncode}); do not call sys.exit() or "
                         "os._exit(), and keep memory use below the limit.")
    shutil.rmtree(h.workdir, ignore_errors=True)
    return run


_FIELDS = {"start": ("key", "call"), "done": ("key", "file"), "error": ("key", "message"),
           "fatal": ("message",), "finished": ()}


def _records(lines) -> list[dict]:
    """The child's progress records. The file is writable by the student's code, so a line that
    is not a well-formed record is skipped rather than trusted (one bad line used to discard
    them all, and a record without "event" crashed the checker)."""
    out = []
    for line in lines:
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if (isinstance(rec, dict) and isinstance(rec.get("event"), str) and rec["event"] in _FIELDS
                and all(isinstance(rec.get(k), str) for k in _FIELDS[rec["event"]])):
            out.append(rec)
    return out


def _output_file(workdir: Path, name: str) -> Path:
    """A result file named in a record: a regular file directly in the work folder, or
    ValueError. The checker reads it as root: a name such as /dev/watchdog, a FIFO (which would
    block forever) or a symbolic link out of the folder must not be opened."""
    import stat
    path = workdir / name
    if "/" in name or name in ("", ".", "..") or not stat.S_ISREG(os.lstat(path).st_mode):
        raise ValueError(f"{name!r} is not a result file")
    return path


def run(lesson, submission: Path, scenes, py_files) -> StudentRun:
    return wait(start(lesson, submission, scenes, py_files))


if __name__ == "__main__":     # a fresh zygote: Zygote(fresh=True)
    _zygote_main(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4] or None,
                 json.loads(sys.argv[5]))
