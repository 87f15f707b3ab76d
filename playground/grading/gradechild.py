"""One student for ``playground grade``: check each lesson, print each verdict as one JSON line.

A fresh process (fresh EGL context, reused for all of this student's lessons); the student's
Python runs one level further down, in the sandbox, whose output never reaches this stdout.
Each verdict is flushed as soon as it is made, so a lesson that hangs costs only itself and the
lessons after it.
"""
import json
import sys
from pathlib import Path


GRADE_CHILD_MEMORY = 8 << 30   # address space: the GL driver, numpy and what students return


def main(student_dir: str, out_dir: str, *lesson_ids: str) -> int:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (GRADE_CHILD_MEMORY, GRADE_CHILD_MEMORY))
    from ..checking import checker, lessons, sandbox
    zygote = sandbox.Zygote()                 # before any GL: it forks the sandbox children
    for lesson_id in lesson_ids:
        folder = Path(student_dir) / lesson_id
        lesson = lessons.get(lesson_id)
        verdict = checker.check(lesson, folder, Path(out_dir) / lesson_id,
                                started=sandbox.start_for(lesson, folder, zygote),
                                pictures="failed")
        sys.stdout.write(json.dumps(verdict.to_dict(), default=str) + "\n")
        sys.stdout.flush()
    zygote.close()
    return 0


def preload(lesson_ids) -> None:
    """In the grader's zygote: everything a grade child needs before it creates its GL context
    (no context, no driver threads here), so each forked child starts in milliseconds."""
    import flip_evaluator  # noqa: F401
    import moderngl  # noqa: F401
    import OpenImageIO  # noqa: F401
    from ..checking import checker, compare, lessons, report  # noqa: F401
    from ..engine import render  # noqa: F401
    for lesson_id in lesson_ids:
        lesson = lessons.get(lesson_id)
        for hook in ("compute", "numeric_checks", "render"):
            lesson.hook(hook)                  # its code imported once, for every child
        for name in lesson.scenes:
            lesson.scene(name)
        prepare = lesson.hook("prepare")     # the lesson's own truth (numpy only), made once
        if prepare:
            prepare()
        # not references.load(): reading images starts OpenImageIO's thread pool, and a
        # forked child inherits a pool whose threads it does not have


def run(job_path: str) -> None:
    """A grade child forked by the grader's zygote: the job says what to grade; verdict lines
    go to this process's stdout, which the zygote pointed at a file of the grader's."""
    import os
    import tempfile
    job = json.loads(Path(job_path).read_text())
    os.environ.update(job["env"])
    tempfile.tempdir = None                    # TMPDIR changed: let tempfile look again
    main(job["student_dir"], job["out_dir"], *job["lessons"])


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
