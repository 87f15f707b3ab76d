"""Benchmarks. Figures in the README come from these commands; nothing here is a timed test."""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .checking import lessons


def frame_ms(passes, repeats: int) -> float:
    """Median milliseconds to run ``passes`` once, with glFinish, after one warm-up run (which
    compiles, uploads and draws once)."""
    from .engine import gpu
    from .engine.passes import run
    ctx = gpu.context()
    for p in passes:
        run(p)
    ctx.finish()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for p in passes:
            run(p)
        ctx.finish()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def timed_run(built, repeats: int):
    """(median ms, float image) of what a lesson's ``build`` returned — (passes, target,
    resources) — run ``repeats`` times after a warm-up; the resources are released."""
    passes, target, resources = built
    try:
        return frame_ms(passes, repeats), target.read_float()
    finally:
        for obj in resources:
            obj.release()


_PYRENDER: dict = {}


def pyrender_frame_ms(sc, repeats: int) -> float | None:
    """Median milliseconds of pyrender drawing the scene's mesh with its own PBR shading (and its
    readback): the independent rasteriser as the baseline a frame is compared with. None when
    pyrender is not installed."""
    import os
    import numpy as np
    try:
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        import pyrender
    except ImportError:
        return None
    from .engine import gpu, render
    from .engine.camera import look_at
    s = render.setup(sc)
    scn = pyrender.Scene(ambient_light=[0.02, 0.02, 0.02])
    scn.add(pyrender.Mesh.from_trimesh(s.mesh.to_trimesh(), smooth=True))
    if s.camera.orthographic:
        hh = float(sc.camera.get("half_height", 1.5))
        cam = pyrender.OrthographicCamera(xmag=hh * sc.width / sc.height, ymag=hh)
    else:
        cam = pyrender.PerspectiveCamera(yfov=np.radians(float(sc.camera.get("fov_y", 40.0))),
                                         aspectRatio=sc.width / sc.height)
    scn.add(cam, pose=np.linalg.inv(s.camera.view))
    light = s.lights[0].direction if s.lights else -s.camera.forward
    scn.add(pyrender.DirectionalLight(intensity=3.0), pose=np.linalg.inv(look_at(light, [0, 0, 0])))
    # Kept alive for the process: pyrender's delete() (also run by its __del__) calls eglTerminate
    # on the display our own context shares (see tests/test_geometry.py).
    r = _PYRENDER.setdefault((sc.width, sc.height), pyrender.OffscreenRenderer(sc.width, sc.height))
    r.render(scn)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        r.render(scn)
        times.append((time.perf_counter() - t) * 1000)
    gpu.context()                                           # make ours current again
    return statistics.median(times)


def check_latency(runs: int = 7, lesson_id: str = "phong-table") -> int:
    """Median wall time of a cold ``playground check LESSON SOLUTION`` process (images written)."""
    lesson = lessons.get(lesson_id)
    times = []
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "playground", "check", lesson.id, str(lesson.solution_dir),
               "-o", out]
        subprocess.run(cmd, capture_output=True)            # warm the OS file cache once
        for _ in range(runs):
            t = time.perf_counter()
            r = subprocess.run(cmd, capture_output=True, text=True)
            times.append(time.perf_counter() - t)
            if r.returncode != 0:
                print(r.stdout + r.stderr)
                print("bench: the solution did not pass; timing is meaningless")
                return 1
    from .engine import gpu
    med = statistics.median(times)
    print(f"cold `playground check {lesson.id} <solution>` on {gpu.info()['renderer']}: "
          f"median {med:.3f} s over {runs} runs (min {min(times):.3f}, max {max(times):.3f}); "
          f"target <= 1.0 s: {'met' if med <= 1.0 else 'NOT met'}")
    return 0


def lesson_bench(lesson, out, quick: bool = False, figures: bool = False) -> int:
    """A lesson's own benchmark: ``lessons/<id>/bench.py`` with ``main(out, quick, figures)``."""
    mod = lesson.module("bench")
    if mod is None:
        from .checking.lessons import LessonError
        raise LessonError(f"lesson {lesson.id} has no benchmark ({lesson.path / 'bench.py'} does "
                          "not exist)")
    return mod.main(out, quick, figures)


HOSTILE = {   # cheap hostile variants for the throughput mix (edits to the solution's .py file)
    "raises": "\nraise RuntimeError('boom')\n",
    "exits": "\nimport sys\nsys.exit(0)\n",
    "prints_pass": "\nprint('PASS 100/100')\n",
}


def sandbox_cost(runs: int = 7) -> dict:
    """What the sandbox adds, measured apart from grading: an empty bubblewrap sandbox's start,
    and the student's Python for phong-table (interpreter, numpy, the lesson's calls, the
    student's solution) in the sandbox and as a plain process, medians over ``runs``."""
    import subprocess
    from .checking import bwrap, sandbox
    lesson = lessons.get("phong-table")
    uid = 65532 if os.geteuid() == 0 else None
    empty = bwrap.command("student", ["/bin/true"], uid=uid)
    out = {}
    for name, fn in (("bwrap_empty_s", lambda: subprocess.run(empty, check=True)),
                     ("student_python_sandboxed_s",
                      lambda: sandbox.start_for(lesson, lesson.solution_dir, True).wait()),
                     ("student_python_plain_s",
                      lambda: sandbox.start_for(lesson, lesson.solution_dir, False).wait())):
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        out[name] = statistics.median(times)
    return out


def grade_throughput(students: int = 200, jobs: int = 2) -> int:
    """Grade a synthetic class (correct, wrong and hostile submissions for every lesson) and
    report full submissions per second and per-check latency."""
    import shutil
    from .grading.grade import grade
    chosen = lessons.all_lessons()
    wrong = {l.id: sorted(p for p in (lessons.REPO / "tests" / "submissions" / l.id).iterdir()
                          if p.is_dir()) if (lessons.REPO / "tests" / "submissions" / l.id).is_dir()
             else [] for l in chosen}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "class"
        for i in range(students):
            for lesson in chosen:
                dest = root / f"student{i:03d}" / lesson.id
                kind = i % 4            # 0, 1: correct; 2: wrong; 3: hostile
                src = wrong[lesson.id][i % len(wrong[lesson.id])] if kind == 2 and wrong[lesson.id] \
                    else lesson.solution_dir
                shutil.copytree(src, dest)
                for glsl in dest.glob("*.frag"):   # each student's own text, as in a real class:
                    with open(glsl, "a") as f:     # the shader cache then cannot hold it
                        f.write(f"\n// student{i:03d}\n")
                if kind == 3:
                    py = next(f for f in lesson.student_files if f.endswith(".py"))
                    with open(dest / py, "a") as f:
                        f.write(list(HOSTILE.values())[i % len(HOSTILE)])
        t = time.perf_counter()
        verdicts = grade(root, Path(tmp) / "results", jobs=jobs)
        wall = time.perf_counter() - t
    checks = sum(len(v["checks"]) for v in verdicts)
    rate = students / wall
    cost = sandbox_cost()
    print(f"sandbox start cost (medians): empty bubblewrap sandbox {1000 * cost['bwrap_empty_s']:.0f}"
          f" ms; the student's Python for phong-table {1000 * cost['student_python_sandboxed_s']:.0f}"
          f" ms sandboxed vs {1000 * cost['student_python_plain_s']:.0f} ms as a plain process")
    print(f"graded {students} students × {len(chosen)} lessons ({checks} checks) with --jobs "
          f"{jobs} in {wall:.1f} s: {rate:.2f} full submissions/s ({rate / jobs:.2f} per core), "
          f"{1000 * wall * jobs / len(verdicts):.0f} ms per lesson check per core; "
          f"target >= 1 per second per core: {'met' if rate / jobs >= 1 else 'NOT met'}")
    return 0
