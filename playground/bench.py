"""Benchmarks. Figures in the README come from these commands; nothing here is a timed test."""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from . import lessons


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
    from . import gpu
    med = statistics.median(times)
    print(f"cold `playground check {lesson.id} <solution>` on {gpu.info()['renderer']}: "
          f"median {med:.3f} s over {runs} runs (min {min(times):.3f}, max {max(times):.3f}); "
          f"target <= 1.0 s: {'met' if med <= 1.0 else 'NOT met'}")
    return 0


def lesson_bench(lesson, out, quick: bool = False, figures: bool = False) -> int:
    """A lesson's own benchmark: ``lessons/<id>/bench.py`` with ``main(out, quick, figures)``."""
    import importlib.util
    path = lesson.path / "bench.py"
    if not path.is_file():
        from .lessons import LessonError
        raise LessonError(f"lesson {lesson.id} has no benchmark ({path} does not exist)")
    spec = importlib.util.spec_from_file_location(f"bench_{lesson.id.replace('-', '_')}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.main(out, quick, figures)


HOSTILE = {   # cheap hostile variants for the throughput mix (edits to the solution's .py file)
    "raises": "\nraise RuntimeError('boom')\n",
    "exits": "\nimport sys\nsys.exit(0)\n",
    "prints_pass": "\nprint('PASS 100/100')\n",
}


def grade_throughput(students: int = 200, jobs: int = 2) -> int:
    """Grade a synthetic class (correct, wrong and hostile submissions for every lesson) and
    report full submissions per second and per-check latency."""
    import shutil
    from .grade import grade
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
                if kind == 3:
                    py = next(f for f in lesson.student_files if f.endswith(".py"))
                    with open(dest / py, "a") as f:
                        f.write(list(HOSTILE.values())[i % len(HOSTILE)])
        t = time.perf_counter()
        verdicts = grade(root, Path(tmp) / "results", jobs=jobs)
        wall = time.perf_counter() - t
    checks = sum(len(v["checks"]) for v in verdicts)
    rate = students / wall
    print(f"graded {students} students × {len(chosen)} lessons ({checks} checks) with --jobs "
          f"{jobs} in {wall:.1f} s: {rate:.2f} full submissions/s ({rate / jobs:.2f} per core), "
          f"{1000 * wall * jobs / len(verdicts):.0f} ms per lesson check per core; "
          f"target >= 1 per second per core: {'met' if rate / jobs >= 1 else 'NOT met'}")
    return 0
