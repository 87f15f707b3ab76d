"""Child-process side of :mod:`playground.sandbox`: import the student's files and make the calls."""
from __future__ import annotations

import importlib.util
import json
import sys
import traceback
import types
from pathlib import Path


def _limits(job):
    try:
        import resource
        mem = int(job["memory_limit_mb"]) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (mem, mem))
        cpu = int(job["cpu_limit_s"]) + 1
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu))
    except (ImportError, ValueError, OSError):
        pass


def student_error(exc: BaseException, submission: Path, what: str) -> str:
    """One paragraph naming the student's file and line, without the checker's own frames."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if Path(f.filename).resolve().is_relative_to(submission)]
    if isinstance(exc, SyntaxError) and exc.filename:
        where = f"{Path(exc.filename).name}:{exc.lineno}"
        return f"{where}: syntax error in your code ({exc.msg}). Fix the line and check again."
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno} in {frames[-1].name}" \
        if frames else what
    if isinstance(exc, MemoryError):
        return f"{where}: {what} ran out of memory (limit reached). Build smaller arrays."
    return f"{where}: {what} raised {type(exc).__name__}: {exc}"


def main(job_path: str) -> None:
    job = json.loads(Path(job_path).read_text())
    out, submission = Path(job["out"]), Path(job["submission"])
    progress = open(out / "progress.jsonl", "a", buffering=1)

    def record(**rec):
        progress.write(json.dumps(rec) + "\n")

    _limits(job)
    import numpy as np
    from playground import scene as scene_mod

    spec = importlib.util.spec_from_file_location("lesson_code", Path(job["lesson_dir"]) / "lesson.py")
    lesson = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lesson)

    sys.path.insert(0, str(submission))
    student = types.SimpleNamespace()
    for name in job["files"]:
        stem = Path(name).stem
        try:
            mspec = importlib.util.spec_from_file_location(stem, submission / name)
            mod = importlib.util.module_from_spec(mspec)
            sys.modules[stem] = mod
            mspec.loader.exec_module(mod)
            setattr(student, stem, mod)
        except BaseException as exc:  # noqa: BLE001 - anything the student's import does
            record(event="fatal", message=student_error(exc, submission, f"importing {name}"))
            record(event="finished")
            return

    count = [0]

    def call(key: str, module: str, function: str, *args, **kwargs):
        label = f"{function}({', '.join(_short(a) for a in args)})"
        record(event="start", key=key, call=label)
        fn = getattr(getattr(student, module, None), function, None)
        if not callable(fn):
            record(event="error", key=key, message=f"{module}.py has no function {function}(); "
                   "keep the starter file's function names and signatures.")
            return None
        try:
            value = fn(*args, **kwargs)
            arr = np.asarray(value)
            if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number)
                                           or arr.dtype == bool):
                raise TypeError(f"it returned {type(value).__name__}, not a numeric numpy array")
        except TypeError as exc:
            record(event="error", key=key, message=student_error(exc, submission, label))
            return None
        except BaseException as exc:  # noqa: BLE001
            record(event="error", key=key, message=student_error(exc, submission, label))
            return None
        count[0] += 1
        fname = f"out{count[0]}.npy"
        np.save(out / fname, arr, allow_pickle=False)
        record(event="done", key=key, file=fname)
        return arr

    for sd in job["scenes"]:
        lesson.compute(student, scene_mod.from_dict(sd, sd["name"]), call)
    record(event="finished")


def _short(a) -> str:
    shape = getattr(a, "shape", None)
    if shape is not None and len(shape) > 0:
        return f"<array {'×'.join(map(str, shape))}>"
    return repr(a)


if __name__ == "__main__":
    main(sys.argv[1])
