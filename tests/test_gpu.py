"""The headless context: it works here, and when it cannot work it says why and what to install."""
import os
import subprocess
import sys

from playground.engine import gpu


def test_context_and_info(ctx):
    info = gpu.info()
    assert info["float_targets"] and info["renderer"]
    assert gpu.context() is ctx                      # one context per process


def _broken(*args):
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent/egl_vendor.json")
    return subprocess.run([sys.executable, "-m", "playground", *args], capture_output=True,
                          text=True, env=env, timeout=60)


def test_doctor_explains_missing_egl():
    r = _broken("doctor")
    assert r.returncode == 1
    assert "apt-get install libegl1 libgl1-mesa-dri" in r.stdout
    assert "libEGL:" in r.stdout and "__EGL_VENDOR_LIBRARY_FILENAMES" in r.stdout
    assert "Traceback" not in r.stdout + r.stderr


def test_check_without_egl_is_one_paragraph_exit_2():
    r = _broken("check", "phong-table", "lessons/phong-table/solution", "--no-images")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") <= 1 and "tried moderngl backend 'egl'" in r.stderr
