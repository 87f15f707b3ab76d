"""One student for ``playground grade``: check each lesson, print each verdict as one JSON line.

The grade child runs in bubblewrap's ``gl`` profile (see :mod:`playground.checking.bwrap`): it
compiles and renders the student's GLSL, so it gets no more than a check needs — the package,
the lessons without their solutions, the GL driver, the grader's copy of this student's files
and a folder for pictures. The student's Python never runs here: the grader runs it in a sandbox
of its own and hands each lesson's results over on stdin (:class:`sandbox.Remote`), while this
process makes its GL context and runs the early checks. Each verdict is flushed as soon as it is
made, so a lesson that hangs costs only itself and the lessons after it.
"""
import json
import sys
from pathlib import Path

# address space: the GL driver, numpy and the student's arrays; also what a hostile shader
# (a preprocessor bomb) may take before the driver's allocation fails
GRADE_CHILD_MEMORY = 2 << 30


def main(job_path: str) -> int:
    import resource
    job = json.loads(Path(job_path).read_text())
    resource.setrlimit(resource.RLIMIT_AS, (GRADE_CHILD_MEMORY, GRADE_CHILD_MEMORY))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if job.get("nproc"):
        resource.setrlimit(resource.RLIMIT_NPROC, (job["nproc"], job["nproc"]))
    _private_shader_cache()
    from ..engine.gpu import quick_compiles
    quick_compiles()                      # each student's GLSL is new to the driver
    from ..checking import checker, lessons, sandbox
    runs = sys.stdin.buffer
    for lesson_id in job["lessons"]:
        lesson = lessons.get(lesson_id)
        verdict = checker.check(lesson, Path(job["student_dir"]) / lesson_id,
                                Path(job["out_dir"]) / lesson_id, started=sandbox.Remote(runs),
                                pictures="failed", with_flip=bool(job.get("flip")))
        sys.stdout.write(json.dumps(verdict.to_dict(), default=str) + "\n")
        sys.stdout.flush()
    return 0


def _private_shader_cache() -> None:
    """Start from the grader's warm shader cache (read-only here), copied into this process's
    own temporary folder: Mesa needs to write to its cache, and nothing written here reaches
    the next student. Before the GL context exists, which reads the variable."""
    import os
    import shutil
    import tempfile
    seed = os.environ.pop("PLAYGROUND_SHADER_SEED", "")
    mine = os.path.join(tempfile.gettempdir(), "mesa-shader-cache")
    if seed and os.path.isdir(seed):
        try:
            shutil.copytree(seed, mine, dirs_exist_ok=True)
        except OSError:
            return
        os.environ["MESA_SHADER_CACHE_DIR"] = mine


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
