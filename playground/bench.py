"""Benchmarks. Figures in the README come from these commands; nothing here is a timed test."""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time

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
