"""The fork server in the student's sandbox, for the grader's :class:`.zygote.Zygote`: one
interpreter a student that has imported numpy and runs no student code, forking a child a lesson
(:func:`.child.run`, with the lesson's limits), and ending everything that child left before the
next. Runs beside the student's code: the standard library and this package's sandboxed parts
only, never the checker."""
from __future__ import annotations

import json
import os
import traceback


def serve() -> None:
    """Import numpy and the child's modules once, then fork a child for each job the grader
    sends on the control socket (the job, and the pipes for its results and its printed
    output); the child has run no student code before, and the zygote runs none. Once the child
    has ended, everything else in the sandbox is killed and its /tmp and /dev/shm emptied before
    the grader hears the exit status: nothing of one lesson's code outlives that lesson. The
    zygote is undumpable, so the student's code (the same uid) can neither ptrace it nor read
    or write its memory, and in the sandbox it is the PID namespace's init, which that code
    cannot stop or kill. (Outside a sandbox it can, which costs it the lesson: the grader
    starts another zygote for the next.)"""
    import signal
    import socket
    control = socket.socket(fileno=int(os.environ.pop("PLAYGROUND_CONTROL_FD")))
    # in the sandbox the zygote is its PID namespace's init (pid 1), to which no process there
    # can send a signal it has no handler for: SIGKILL, SIGSTOP, and SIGINT once ignored
    sandboxed = os.environ.pop("PLAYGROUND_ZYGOTE", "") == "sandbox" and os.getpid() == 1
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _prctl(4, 0)                          # PR_SET_DUMPABLE: no ptrace, no /proc/<pid>/mem
    _prctl(36, 1)                         # PR_SET_CHILD_SUBREAPER: orphans come back here
    # PR_SET_PDEATHSIG again: bwrap's --die-with-parent did not survive setpriv's change of uid
    # (as root), and as the namespace's init this process takes the sandbox with it
    _prctl(1, int(signal.SIGKILL))
    import numpy  # noqa: F401 - what every lesson's child imports first
    from playground.checking import child, frames  # noqa: F401
    from playground.engine import scene  # noqa: F401
    # what bubblewrap made in the sandbox's /tmp (the folders above its binds) stays
    made = {e for folder in ("/tmp", "/dev/shm") for e in _tmpfs_entries(folder)} \
        if sandboxed else set()
    while True:
        try:
            message, fds, _, _ = socket.recv_fds(control, 1 << 20, 2)
        except OSError:
            return
        if not message:                   # the grader is done with this student
            return
        pid = os.fork()
        if pid == 0:                      # the lesson's child: nothing of the zygote's but code
            try:
                control.close()
                signal.signal(signal.SIGINT, signal.default_int_handler)
                _prctl(4, 1)              # dumpable again, as a child of its own sandbox was
                os.setsid()
                results, log = fds
                os.dup2(log, 1)
                os.dup2(log, 2)
                os.close(log)
                job = json.loads(message)
                child._limits(job)
                child.run(job, os.fdopen(results, "wb", buffering=0))
            except BaseException:  # noqa: BLE001 - a bug here must never reach the loop
                traceback.print_exc()
            finally:
                try:
                    child.leave()
                finally:
                    os._exit(1)
        for fd in fds:
            os.close(fd)
        control.send(json.dumps({"pid": pid}).encode())   # what the grader ends without us
        # ended but not reaped: its pid (and its session's id) is nobody else's while we kill
        info = os.waitid(os.P_PID, pid, os.WEXITED | os.WNOWAIT)
        code = info.si_status if info.si_code == os.CLD_EXITED else -info.si_status
        _end_all_but_me(pid, sandboxed)
        if sandboxed:
            for folder in ("/tmp", "/dev/shm"):
                _empty(folder, made)
        control.send(json.dumps({"code": code}).encode())


def _prctl(option: int, value: int) -> None:
    import ctypes
    ctypes.CDLL(None, use_errno=True).prctl(option, value, 0, 0, 0)


def _end_all_but_me(pid: int, sandboxed: bool) -> None:
    """Kill whatever a lesson's child left behind and reap it, the child included. In the
    sandbox's PID namespace, whose init this is, kill(-1) reaches every other process; outside
    it (no sandbox) only the child's session and the orphans it left, which come back to this
    subreaper."""
    import signal
    import time
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        try:
            if sandboxed:
                os.kill(-1, signal.SIGKILL)
            else:
                os.killpg(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        for child in ([] if sandboxed else _my_children()):
            try:
                os.kill(child, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        try:
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass
        except ChildProcessError:         # none left (orphans are this subreaper's to reap)
            break
        time.sleep(0.001)


def _tmpfs_entries(folder: str):
    """Every path under ``folder`` on its own file system (no bind mount below it is entered:
    the grader's copy of the student's files, a checkout or a virtual environment under /tmp)."""
    dev = os.lstat(folder).st_dev
    for entry in os.scandir(folder):
        try:
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if st.st_dev != dev:
            continue
        yield entry.path
        if entry.is_dir(follow_symlinks=False):
            yield from _tmpfs_entries(entry.path)


def _empty(folder: str, made: set) -> None:
    """Remove what a lesson's code wrote on the sandbox's own ``folder`` (a tmpfs), deepest
    first; ``made``, bubblewrap's folders, stays."""
    for path in sorted(set(_tmpfs_entries(folder)) - made, key=len, reverse=True):
        try:
            (os.rmdir if os.path.isdir(path) and not os.path.islink(path) else os.unlink)(path)
        except OSError:
            pass


def _my_children() -> list[int]:
    me, kids = str(os.getpid()), []
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat", "rb") as f:
                    fields = f.read().rsplit(b")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if fields[1].decode() == me:
                kids.append(int(name))
    return kids


if __name__ == "__main__":
    serve()
    os._exit(0)
