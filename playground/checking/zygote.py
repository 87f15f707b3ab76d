"""The grader's sandbox for one student's lessons: one bubblewrap sandbox and one interpreter
with numpy imported (:mod:`.forkserver`, running in it), which forks a fresh child for each
lesson, instead of a sandbox, an interpreter and numpy for each lesson (:func:`.sandbox.start`).
``playground check`` checks one lesson and starts a sandbox of its own."""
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
import time
from pathlib import Path

from . import ONE_BLAS_THREAD, bwrap, frames
from .sandbox import (LOG_CHARS, StudentRun, _job, _kill, _outcome, _scene_files, child_env,
                      child_scenes, python_files, release_uid, take_uid)


class Zygote:
    """One student's sandbox, forking a child a lesson (a new interpreter and numpy had cost
    each lesson about 0.15 s of CPU: a sixth of a graded class's CPU).

    Each lesson's child has run no student code before; once it ends, the fork server kills
    everything else in the sandbox and empties its /tmp and /dev/shm before it reports, so
    nothing of one lesson outlives it, and no other student's files are ever in it. In the
    sandbox the fork server is the PID namespace's init, which the student's code cannot
    signal. A lesson that runs out of time (or, without a sandbox, code that ends the fork
    server) costs this sandbox: the next lesson gets a new one. ``folder`` holds the grader's
    copy of the student's files, one folder a lesson, bound read-only."""

    def __init__(self, folder: Path, lessons: list, sandboxed: bool):
        self.folder, self.lessons, self.sandboxed = Path(folder), list(lessons), sandboxed
        self.proc = self.control = self.uid = self.errors = self.home = self.pidfd = None

    def run(self, lesson, submission: Path) -> StudentRun:
        """The student's Python for ``lesson`` (its files in ``submission``, inside
        ``folder``), as :func:`wait` tells a child's run."""
        submission = Path(submission)
        py = python_files(lesson, submission)
        if not py:
            return StudentRun()
        scenes = child_scenes(lesson)
        results_r, results_w = os.pipe()
        frames.widen(results_w)
        log_r, log_w = os.pipe()
        started = time.perf_counter()
        try:
            sent = self._send(lesson, submission, py, scenes, (results_w, log_w))
        finally:
            os.close(results_w)
            os.close(log_w)
        reader = frames.Reader(os.fdopen(results_r, "rb", buffering=0))
        log = frames.Tail(os.fdopen(log_r, "rb", buffering=0), LOG_CHARS)
        status, child = self._status(started + lesson.time_limit) if sent else (None, None)
        timed_out = status is None and time.perf_counter() - started >= lesson.time_limit
        said = ""
        if status is None:                # out of time, or the zygote ended: a new one next
            if child and not self.sandboxed:  # (in the sandbox its PID namespace ends with it)
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(child, signal.SIGKILL)
            said = self.close()
        printed = log.finish()
        if said.strip() and not timed_out:   # the zygote's own last words (a bug of ours)
            printed += "\n" + said
        return _outcome(reader.finish(), reader.problem, printed,
                        time.perf_counter() - started, timed_out,
                        -9 if status is None else status.get("code"), lesson.time_limit)

    def _send(self, lesson, submission, py, scenes, fds) -> bool:
        """Hand the zygote the lesson's job and pipes; a zygote found gone (killed from
        outside between lessons) is replaced once. False if no zygote took it."""
        import socket
        for _ in range(2):
            if self.proc is None:
                self._start()
            job = json.dumps(_job(lesson, submission, py, scenes, self.uid)).encode()
            try:
                socket.send_fds(self.control, [job], list(fds))
                return True
            except OSError:
                self.close()
        return False

    def _status(self, deadline: float) -> tuple:
        """(the zygote's report that the lesson's child and all it left are gone, or None:
        out of time, or the zygote ended; the child's pid, once the zygote has said it)."""
        child = None
        while (left := deadline - time.perf_counter()) > 0:
            ready, _, _ = select.select([self.control], [], [], left)
            if not ready:
                continue
            try:
                reply = json.loads(self.control.recv(4096) or "null")
            except (OSError, ValueError):
                reply = None
            if not isinstance(reply, dict):
                return None, child
            if "code" in reply:
                return reply, child
            child = reply.get("pid")
        return None, child

    def start(self) -> "Zygote":
        """Start the sandbox now rather than at the first lesson. From the thread that will
        outlive it: bubblewrap's --die-with-parent ends it with the thread that started it."""
        if self.proc is None:
            self._start()
        return self

    def _start(self) -> None:
        import socket
        self.control, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        self.control.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)   # a job a message
        argv = [sys.executable, "-m", "playground.checking.forkserver"]
        env = {"PLAYGROUND_CONTROL_FD": str(theirs.fileno()),
               "PLAYGROUND_ZYGOTE": "sandbox" if self.sandboxed else "plain"}
        info_r = info_w = None
        if self.sandboxed:
            self.uid = take_uid()
            scenes = [sc for l in self.lessons for sc in child_scenes(l)]
            ro = [self.folder, *(p for l in self.lessons for p in (l.path / "calls.py",
                                                                    l.path / "scenes")),
                  *_scene_files(scenes)]
            # the zygote as the PID namespace's init: the student's code cannot end it. Nor
            # can bubblewrap's end as root (its parent-death signal does not reach another
            # uid), so the zygote is ended here, through a pidfd of its pid as bwrap tells it
            info_r, info_w = os.pipe()
            cmd = bwrap.command("student", argv, ro=[p for p in ro if os.path.exists(p)],
                                env={"HOME": "/tmp", **env}, uid=self.uid, init=True,
                                info_fd=info_w)
            env, cwd = None, "/tmp"
        else:
            self.home = Path(tempfile.mkdtemp(prefix="playground-student-"))
            cmd, cwd = argv, self.home
            env = child_env(**ONE_BLAS_THREAD, **env, PYTHONDONTWRITEBYTECODE="1",
                            HOME=str(self.home), MPLBACKEND="Agg")
        try:
            self.proc = subprocess.Popen(
                cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE, cwd=cwd, env=env, start_new_session=True,
                pass_fds=(theirs.fileno(), *([info_w] if info_w is not None else [])))
        except OSError:
            self.close()
            raise
        finally:
            theirs.close()
            if info_w is not None:
                os.close(info_w)
        self.errors = frames.Tail(self.proc.stderr, LOG_CHARS)
        if info_r is not None:
            self.pidfd = _pidfd_of_child(info_r)

    def close(self) -> str:
        """End the sandbox and everything in it (a lesson's check can start another); what
        the zygote itself printed."""
        said = ""
        if self.control is not None:
            self.control.close()
        if self.pidfd is not None:        # first, while bwrap (not yet reaped) holds its pid
            with contextlib.suppress(OSError):
                signal.pidfd_send_signal(self.pidfd, signal.SIGKILL)
                select.select([self.pidfd], [], [], 5)      # readable once it has ended
            os.close(self.pidfd)
        if self.proc is not None:
            _kill(self.proc)
            said = self.errors.finish()
        if self.uid is not None:
            release_uid(self.uid)
        if self.home is not None:
            shutil.rmtree(self.home, ignore_errors=True)
        self.proc = self.control = self.uid = self.errors = self.home = self.pidfd = None
        return said

    def __enter__(self) -> "Zygote":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _pidfd_of_child(info_r: int):
    """A pidfd of the process bwrap started, from its --info-fd (``{"child-pid": N}``), or
    None where bwrap said nothing (it failed: its end then says why)."""
    data = b""
    try:
        while select.select([info_r], [], [], 10)[0] and (chunk := os.read(info_r, 4096)):
            data += chunk
    finally:
        os.close(info_r)
    try:
        return os.pidfd_open(int(json.loads(data)["child-pid"]))
    except (ValueError, KeyError, TypeError, OSError, AttributeError):
        return None


