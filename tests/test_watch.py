"""`playground watch`: a save is checked again in the same warm process; a broken shader names
the student's file and line and keeps the last render that worked; it stops cleanly."""
import os
import shutil
import signal
import subprocess
import sys
import time

from playground.checking import lessons

LESSON = lessons.get("phong-table")


def _start(tmp_path, *extra):
    sub = tmp_path / "mine"
    shutil.copytree(LESSON.solution_dir, sub)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "playground", "watch", LESSON.id, str(sub),
                             "-o", str(tmp_path / "out"), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True)
    return sub, proc


def _until(proc, text, seen, timeout=120):
    """Read the watcher's output until a line holds ``text``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if not line:
            raise AssertionError("watch ended early:\n" + "".join(seen))
        seen.append(line)
        if text in line:
            return line
    raise AssertionError(f"no {text!r} within {timeout} s:\n" + "".join(seen))


def test_watch_rechecks_on_save_through_a_broken_shader_and_back(tmp_path):
    sub, proc = _start(tmp_path, "--max-runs", "3", "--term")
    seen = []
    try:
        _until(proc, "[watch] first check: PASS", seen)
        good = (sub / "phong.frag").read_text()
        time.sleep(0.3)
        (sub / "phong.frag").write_text(good.replace("vec3 shade(", "vec3 shade(garbage"))
        _until(proc, "[watch] after phong.frag: FAIL", seen)
        text = "".join(seen)
        assert "phong.frag does not compile" in text and "phong.frag:2:" in text   # file:line
        assert "(the last render that worked)" in text          # the preview kept the good one
        time.sleep(0.3)
        (sub / "phong.frag").write_text(good)
        _until(proc, "[watch] after phong.frag: PASS", seen)
        assert proc.wait(timeout=60) == 0                        # --max-runs 3: done
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_ctrl_c_stops_watch_cleanly(tmp_path):
    sub, proc = _start(tmp_path)
    seen = []
    try:
        _until(proc, "[watch] first check: PASS", seen)
        os.killpg(proc.pid, signal.SIGINT)
        rest = proc.communicate(timeout=30)[0]
        assert proc.returncode == 0 and "Traceback" not in "".join(seen) + rest
        # nothing of it is left: no process of its session
        out = subprocess.run(["ps", "-o", "pid=", "-s", str(proc.pid)], capture_output=True,
                             text=True).stdout.split()
        assert out == [], out
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_a_watched_folder_that_goes_away_stops_the_watch_in_one_line(tmp_path):
    sub, proc = _start(tmp_path)
    seen = []
    try:
        _until(proc, "[watch] first check: PASS", seen)
        shutil.rmtree(sub)
        rest = proc.communicate(timeout=60)[0]
        assert proc.returncode == 1 and "is gone (deleted or moved): stopped" in rest, rest
        assert "Traceback" not in rest
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
