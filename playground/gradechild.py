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
    from . import checker, lessons, sandbox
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


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
