"""The grader's one sandbox a student (:class:`playground.checking.zygote.Zygote`): each lesson's
Python runs in a fresh fork of an interpreter that has run no student code, and nothing one
lesson's code leaves (processes, files in /tmp and /dev/shm, patched modules) reaches the next
lesson's. A lesson whose code ends the zygote, or runs out of time, costs only itself."""
from __future__ import annotations

import dataclasses
import os
import shutil
import time

import numpy as np
import pytest

from playground.checking import bwrap, lessons, sandbox, zygote

LESSON = lessons.get("phong-table")
MODES = [False] + ([True] if bwrap.problem() is None else [])
SOLUTION_PY = (LESSON.solution_dir / "phong.py").read_text()

# at import, before the solution: what a hostile lesson leaves behind
LEAVES = '''
import os, sys, time, numpy as np
for folder in ("/tmp", "/dev/shm"):
    try:
        open(os.path.join(folder, "left-by-the-last-lesson"), "w").write("x")
    except OSError:
        pass
if os.fork() == 0:                       # a daemon, in a session of its own
    os.setsid()
    if os.fork() == 0:
        open(os.path.join(os.environ["HOME"], "daemon.pid"), "w").write(str(os.getpid()))
        time.sleep(120)
    os._exit(0)
np.linspace = lambda *a, **k: np.zeros(3)            # numpy patched for whoever comes next
sys.modules["phong_helper"] = "patched"
time.sleep(0.3)                           # the daemon has written its pid
'''
# at import, before the solution: what the next lesson must not find
FINDS = '''
import os, sys, numpy as np
found = []
if os.environ.get("HOME") == "/tmp":     # in the sandbox: its own PID namespace and /tmp
    mine = {1, os.getpid(), os.getppid()}
    found += [p for p in os.listdir("/proc") if p.isdigit() and int(p) not in mine]
    found += [f for f in ("/tmp/left-by-the-last-lesson", "/dev/shm/left-by-the-last-lesson")
              if os.path.exists(f)]
    try:                                 # the zygote is undumpable: not even its own uid
        open(f"/proc/{os.getppid()}/mem", "rb").close()
        found.append("the zygote's memory")
    except OSError:
        pass
if np.linspace(0, 1, 5).shape != (5,) or "phong_helper" in sys.modules:
    found.append("patched numpy or modules")
if found:
    raise RuntimeError(f"left by the last lesson: {found}")
'''


def submission(folder, name, prefix=""):
    dest = folder / name
    dest.mkdir(parents=True)
    for f in LESSON.student_files:
        if (LESSON.solution_dir / f).is_file():
            shutil.copy(LESSON.solution_dir / f, dest / f)
    (dest / "phong.py").write_text(prefix + SOLUTION_PY)
    return dest


@pytest.fixture
def folder(tmp_path):
    tmp_path.chmod(0o711)                  # as the grader's work folder: the sandbox uid reads
    return tmp_path


def plain_run(sub):
    return sandbox.start_for(LESSON, sub, False).wait()


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_nothing_of_one_lesson_reaches_the_next(folder, sandboxed):
    hostile, good = submission(folder, "a", LEAVES), submission(folder, "b", FINDS)
    with zygote.Zygote(folder, [LESSON], sandboxed) as z:
        first = z.run(LESSON, hostile)
        home = z.home
        assert first.fatal is None and not first.errors, (first.fatal, first.errors)
        if home is not None:               # outside a sandbox: the daemon was killed and reaped
            pid = int((home / "daemon.pid").read_text())
            with pytest.raises(ProcessLookupError):
                os.kill(pid, 0)
        again = z.run(LESSON, good)
        assert again.fatal is None and not again.errors, (again.fatal, again.errors, again.log)
        assert z.proc is not None          # the same zygote served both
    # the same results as a child of its own
    alone = plain_run(good)
    assert set(again.outputs) == set(alone.outputs) and again.outputs
    for key, arr in alone.outputs.items():
        np.testing.assert_array_equal(again.outputs[key], arr)


SIGNALS_THE_ZYGOTE = """
import os, signal
for sig in (signal.SIGSTOP, signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
    try:
        os.kill(os.getppid(), sig)
    except OSError:
        pass
import time
time.sleep(0.2)
"""


@pytest.mark.skipif(True not in MODES, reason="bubblewrap cannot run here")
def test_code_in_the_sandbox_cannot_stop_or_end_the_zygote(folder):
    """In the sandbox the zygote is its PID namespace's init: no signal from inside reaches it
    (SIGINT, which Python handles, it ignores), so the lesson runs on and so does the zygote."""
    signals, good = submission(folder, "a", SIGNALS_THE_ZYGOTE), submission(folder, "b")
    with zygote.Zygote(folder, [LESSON], True) as z:
        first = z.run(LESSON, signals)
        proc = z.proc
        assert first.fatal is None and not first.errors and first.outputs, first
        again = z.run(LESSON, good)
        assert again.fatal is None and again.outputs and z.proc is proc


def test_outside_a_sandbox_code_that_ends_the_zygote_costs_only_its_lesson(folder):
    kills = submission(folder, "a", SIGNALS_THE_ZYGOTE.replace("time.sleep(0.2)",
                                                              "time.sleep(30)"))
    good = submission(folder, "b")
    with zygote.Zygote(folder, [LESSON], False) as z:
        t = time.perf_counter()
        first = z.run(LESSON, kills)
        assert time.perf_counter() - t < 10, "the zygote's end was not noticed at once"
        assert first.fatal and not first.outputs, first
        assert "ended the checker's process" in first.fatal, first.fatal
        again = z.run(LESSON, good)           # a new zygote
        assert again.fatal is None and not again.errors and again.outputs


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_a_lesson_out_of_time_costs_only_itself(folder, sandboxed):
    short = dataclasses.replace(LESSON, time_limit=2.0)
    hangs = submission(folder, "a", "import time\ntime.sleep(60)\n")
    good = submission(folder, "b")
    with zygote.Zygote(folder, [short], sandboxed) as z:
        t = time.perf_counter()
        server = _zygote_pid(z.start().proc.pid)
        first = z.run(short, hangs)
        assert time.perf_counter() - t < 10           # not the 60 s it sleeps
        assert first.fatal and "did not finish within 2 s" in first.fatal, first.fatal
        assert not _alive(server), "the zygote that ran out of time is still running"
        again = z.run(short, good)
        assert again.fatal is None and not again.errors and again.outputs


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_a_closed_zygote_leaves_nothing(folder, sandboxed):
    sub = submission(folder, "a", LEAVES)
    z = zygote.Zygote(folder, [LESSON], sandboxed)
    z.run(LESSON, sub)
    proc, home = z.proc, z.home
    server = _zygote_pid(proc.pid)
    z.close()
    assert proc.poll() is not None and z.proc is None
    assert home is None or not home.exists()
    assert not _alive(server), "the zygote outlived close()"
    assert z.run(LESSON, submission(folder, "b", FINDS)).outputs   # usable again after
    z.close()


def _zygote_pid(pid: int) -> int:
    """The fork server's pid here: the process itself (no sandbox) or bwrap's child."""
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        kids = [int(k) for t in os.listdir(f"/proc/{pid}/task")
                for k in open(f"/proc/{pid}/task/{t}/children").read().split()]
        cmd = open(f"/proc/{pid}/cmdline", "rb").read()
        if b"forkserver" in cmd and b"bwrap" not in cmd.split(b"\0")[0]:
            return pid
        if kids:
            return kids[0]
        time.sleep(0.01)
    raise AssertionError("no zygote found")


def _alive(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")
