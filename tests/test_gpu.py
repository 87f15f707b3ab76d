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


def test_the_context_is_made_without_a_library_search_and_with_one_where_sonames_fail():
    """No ldconfig subprocess (find_library) while the context is made; a system whose GL
    libraries have other names still gets one, through glcontext's own search."""
    spy = ("import subprocess; spawned = []; real = subprocess.Popen.__init__\n"
           "def init(self, *a, **k): spawned.append(a[0]); real(self, *a, **k)\n"
           "subprocess.Popen.__init__ = init\n"
           "from playground.engine import gpu; gpu.context(); print(spawned)")
    picky = ("import moderngl; real = moderngl.create_standalone_context\n"
             "def make(**kw):\n"
             "    if kw.get('libgl'): raise Exception('libGL.so.1 not loaded')\n"
             "    return real(**kw)\n"
             "moderngl.create_standalone_context = make\n"
             "from playground.engine import gpu; print(gpu.context().info['GL_RENDERER'])")
    run = [subprocess.run([sys.executable, "-c", c], capture_output=True, text=True, timeout=60)
           for c in (spy, picky)]
    assert [r.returncode for r in run] == [0, 0], [r.stderr for r in run]
    assert run[0].stdout.strip() == "[]"
    assert run[1].stdout.strip() == gpu.info()["renderer"]


def test_quick_compiles_only_before_the_context_and_never_over_the_users_choice(monkeypatch):
    """GALLIVM_PERF=nopt is asked for before a context exists (the driver reads it then), a
    value the user set — empty too — is kept, and a process with a context is left alone."""
    import os
    import subprocess
    import sys
    from playground.engine import gpu
    code = ("import os; from playground.engine import gpu; gpu.quick_compiles(); "
            "print(repr(os.environ.get('GALLIVM_PERF')))")
    for preset, want in ((None, "'nopt'"), ("", "''"), ("no_quad_lod", "'no_quad_lod'")):
        env = {k: v for k, v in os.environ.items() if k != "GALLIVM_PERF"}
        if preset is not None:
            env["GALLIVM_PERF"] = preset
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True).stdout.strip()
        assert out == want, preset
    gpu.context()
    monkeypatch.delenv("GALLIVM_PERF", raising=False)
    gpu.quick_compiles()
    assert "GALLIVM_PERF" not in os.environ
