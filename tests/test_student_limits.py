"""What the student's Python may do, the same in the sandbox and on a student's own machine
without one: import only what the lesson allows, and each call has a time budget of its own, so
an endless loop costs only that call."""
from __future__ import annotations

import os
import shutil

import pytest

from lesson_helpers import edit, get
from playground.checking import bwrap, checker, lessons, sandbox

LESSON = lessons.get("phong-table")
MODES = [False] + ([True] if bwrap.problem() is None else [])


@pytest.fixture
def sub(tmp_path):
    dest = tmp_path / "submission"
    shutil.copytree(LESSON.solution_dir, dest)
    return dest


def check_in(sub, sandboxed: bool):
    return checker.check(LESSON, sub, with_flip=False,
                         started=sandbox.start_for(LESSON, sub, sandboxed))


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
@pytest.mark.parametrize("line", ["from playground import brdf", "import playground.optics.brdf",
                                  "from playground.optics.mapbuild import build",
                                  "import scipy"])
def test_imports_outside_the_allowed_list_fail_with_a_message(sub, sandboxed, line):
    edit(sub / "phong.py", "import numpy as np\n", f"import numpy as np\n{line}\n")
    v = check_in(sub, sandboxed)
    for name in ("table", "texcoords"):
        msg = "\n".join(get(v, name).messages)
        assert not get(v, name).passed and "which this lesson does not allow" in msg, msg
        assert "numpy and the standard library" in msg and "phong.py:3" in msg, msg


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_the_standard_library_and_numpy_stay_allowed(sub, sandboxed):
    edit(sub / "phong.py", "import numpy as np\n",
         "import math, functools, numpy.linalg\nimport numpy as np\n")
    assert check_in(sub, sandboxed).passed


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_an_endless_loop_costs_only_its_own_call(sub, sandboxed):
    edit(sub / "phong.py", "    c = np.linspace(-1.0, 1.0, size)\n",
         "    c = np.linspace(-1.0, 1.0, size)\n    while True:\n        pass\n")
    v = check_in(sub, sandboxed)
    msg = "\n".join(get(v, "table").messages)
    assert not get(v, "table").passed and "its own time budget" in msg, msg
    assert f"within {LESSON.call_time_limit:g} s" in msg
    assert get(v, "texcoords").passed and get(v, "shader").passed      # independent calls


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_warnings_name_the_students_own_file(sub, sandboxed):
    edit(sub / "phong.py", "    c = np.linspace(-1.0, 1.0, size)\n",
         "    c = np.linspace(-1.0, 1.0, size)\n    np.log(np.zeros(1))\n")
    v = check_in(sub, sandboxed)
    assert "phong.py:" in v.log and "RuntimeWarning" in v.log, v.log
    assert "playground-student-" not in v.log and "/tmp" not in v.log, v.log


@pytest.mark.skipif(bwrap.problem() is not None, reason="needs bubblewrap")
def test_an_installed_copy_of_the_package_is_not_in_the_student_sandbox(tmp_path, monkeypatch):
    """pip install without -e (the Gradescope bundle's set-up) puts all of the package — truth
    included — in site-packages, which the sandbox binds for numpy: that copy is covered."""
    import subprocess
    import sys
    site = tmp_path / "lib" / "site-packages"
    (site / "playground" / "optics").mkdir(parents=True)
    (site / "playground" / "optics" / "brdf.py").write_text("def t1(): ...\n")
    monkeypatch.setattr(sys, "path", [*sys.path, str(site)])
    assert site / "playground" in bwrap._installed_copies()
    for p in (tmp_path, tmp_path / "lib", site, site / "playground", site / "playground" / "optics"):
        os.chmod(p, 0o755)
    code = f"import os; print(sorted(os.listdir({str(site / 'playground')!r})))"
    uid = 65531 if os.geteuid() == 0 else None
    # the fake site-packages is on sys.path, so it is bound with the interpreter's libraries
    cmd = bwrap.command("student", [sys.executable, "-S", "-c", code], uid=uid)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_a_child_started_ahead_reads_the_files_as_they_are_when_released(sub, sandboxed):
    """`watch` starts the next save's child ahead (interpreter and numpy loaded, the files not
    read): what it runs is the submission as it is at release — here broken after the start —
    and its time limit counts from then; a child never released is ended, leaving no process
    and no folder behind."""
    held = sandbox.start_for(LESSON, sub, sandboxed, hold=True)
    edit(sub / "phong.py", "    return np.maximum(c, 0.0) ** exponent",
         "    return np.maximum(c, 0.0) ** (exponent + 1)")
    v = checker.check(LESSON, sub, with_flip=False, started=held.release())
    assert not get(v, "table").passed and "use the exponent argument" in \
        " ".join(get(v, "table").messages)
    spare = sandbox.start_for(LESSON, sub, sandboxed, hold=True)
    pid, workdir = spare.proc.pid, spare.workdir
    spare.cancel()
    assert spare.proc.poll() is not None and not workdir.exists()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_check_at_home_falls_back_to_a_plain_process_where_bwrap_cannot_run(sub, tmp_path,
                                                                               monkeypatch):
    """No probe sandbox delays every check: the real one is tried, and where bubblewrap cannot
    make namespaces (here a stand-in that fails as bwrap does) the student's Python runs as a
    plain process, with the same verdict."""
    fake = tmp_path / "bin" / "bwrap"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\n"
                    "exit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    bwrap.problem.cache_clear()
    try:
        v = checker.check(LESSON, sub, with_flip=False, started=sandbox.start_for(LESSON, sub))
        assert v.passed, [c.messages for c in v.checks if not c.passed]
        assert "No permissions" in bwrap.problem()        # asked only once it had failed
    finally:
        bwrap.problem.cache_clear()


def test_a_check_at_home_starts_the_sandbox_without_a_probe_first(sub, monkeypatch):
    """Where bubblewrap is installed the student's Python starts in it at once (the probe cost
    60 ms of every check); the probe runs only to explain a sandbox that did not start."""
    if shutil.which("bwrap") is None or bwrap.problem() is not None:
        pytest.skip("needs a working bubblewrap")
    asked = []
    monkeypatch.setattr(bwrap, "problem", lambda: asked.append(1))
    handle = sandbox.start_for(LESSON, sub)
    assert os.path.basename(handle.proc.args[0]) == "bwrap"
    assert checker.check(LESSON, sub, with_flip=False, started=handle).passed
    assert not asked


def test_a_child_never_waited_for_leaves_nothing(tmp_path):
    """A handle dropped between start and wait (an error in between), or still held when the
    interpreter exits, ends its child and removes its folder all the same."""
    import gc
    import subprocess
    import sys
    from playground.checking import lessons, sandbox
    lesson = lessons.get("phong-table")
    h = sandbox.start_for(lesson, lesson.solution_dir, sandboxed=False)
    proc, workdir = h.proc, h.workdir
    assert workdir.is_dir()
    del h
    gc.collect()
    assert proc.poll() is not None and not workdir.exists()
    code = ("import sys; from playground.checking import lessons, sandbox; "
            "l = lessons.get('phong-table'); h = sandbox.start_for(l, l.solution_dir, "
            "sandboxed=False); print(h.workdir, h.proc.pid, flush=True); sys.exit(3)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    folder, pid = r.stdout.split()
    assert r.returncode == 3 and not __import__("os").path.exists(folder)
    assert not __import__("os").path.exists(f"/proc/{pid}") or \
        open(f"/proc/{pid}/stat").read().split()[2] == "Z"


def test_the_folders_bubblewrap_makes_above_binds_are_opened_and_no_others():
    """As root, bwrap makes the folders above a bind 0700: each of those is made traversable,
    nearest the root first; not "/", not a folder that is itself bound or mounted (a tmpfs),
    nothing under a bind."""
    args = ["--ro-bind", "/usr", "/usr", "--tmpfs", "/tmp", "--ro-bind", "/w/a/b/c", "/w/a/b/c",
            "--bind", "/o", "/tmp/g/out", "--ro-bind", "/x", "/usr/lib/deep/er",
            "--symlink", "usr/lib", "/lib", "--dir", "/w/a"]
    out = bwrap._open_parents(args)
    assert out[0::3] == ["--chmod"] * (len(out) // 3) and set(out[1::3]) == {"0755"}
    opened = out[2::3]
    assert set(opened) == {"/w", "/w/a/b", "/tmp/g"}        # /w/a is a --dir of its own
    assert [p.count("/") for p in opened] == sorted(p.count("/") for p in opened)


@pytest.mark.parametrize("sandboxed", MODES, ids=lambda s: "bwrap" if s else "plain")
def test_the_child_leaves_when_its_results_are_out(sub, sandboxed):
    """The student's process ends without the interpreter's teardown once its results are
    handed back: what the code printed is there, what it registered to run at exit and the
    thread it left running do not run (the check no longer waits for them)."""
    edit(sub / "phong.py", "import numpy as np\n",
         "import numpy as np\nimport atexit, threading, time\nprint('printed at import')\n"
         "atexit.register(lambda: print('AT EXIT'))\n"
         "threading.Thread(target=lambda: (time.sleep(3), print('LATE THREAD'))).start()\n")
    v = check_in(sub, sandboxed)
    assert v.passed and "printed at import" in v.log, v.log
    assert "AT EXIT" not in v.log and "LATE THREAD" not in v.log, v.log
    assert get(v, "table").passed
    # a student's code that leaves sys.stdout something without flush(): still no traceback
    edit(sub / "phong.py", "print('printed at import')\n",
         "print('printed at import')\nimport sys\nsys.stdout = object()\n")
    v = check_in(sub, sandboxed)
    assert v.passed and "printed at import" in v.log and "Traceback" not in v.log, v.log
