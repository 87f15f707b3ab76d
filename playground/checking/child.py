"""Child-process side of :mod:`playground.checking.sandbox`: import the student's files and make the calls."""
from __future__ import annotations

import importlib.util
import json
import os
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
        resource.setrlimit(resource.RLIMIT_FSIZE, (256 << 20, 256 << 20))   # no disk filling
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        if job.get("nproc"):            # a spare uid of its own: its processes, no one else's
            resource.setrlimit(resource.RLIMIT_NPROC, (job["nproc"], job["nproc"]))
    except (ImportError, ValueError, OSError):
        pass


class CallTimeout(BaseException):
    """One student call ran past its own budget (a BaseException: ``except Exception`` in the
    student's code does not swallow it; the timer repeats for ``except BaseException``)."""


def _call_timer(seconds: float):
    """Arm SIGALRM to raise CallTimeout in the student's call after ``seconds``, then every
    0.2 s until disarmed; returns the disarm function. A pure-Python loop stops; a call stuck
    in C code is left to the whole run's limit."""
    import signal

    def fire(signum, frame):
        raise CallTimeout()
    signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds, 0.2)
    return lambda: signal.setitimer(signal.ITIMER_REAL, 0, 0)


def _guard_imports(allowed: set, own: set, submission: Path) -> None:
    """Student code may import the standard library, the lesson's allowed modules and its own
    files, nothing else — the playground's truth least of all. The sandbox holds no truth (its
    absence is what makes that safe); this makes the same rule fail the same way on a student's
    own machine, with a message instead of a puzzling ModuleNotFoundError."""
    import builtins
    real = builtins.__import__
    stdlib = set(getattr(sys, "stdlib_module_names", ())) | set(sys.builtin_module_names)

    def guarded(name, globals=None, locals=None, fromlist=(), level=0):
        here = (globals or {}).get("__file__") or ""
        if level == 0 and here and Path(here).parent == submission:
            top = name.partition(".")[0]
            if top not in allowed | own and top not in stdlib and top != "__future__":
                raise ImportError(
                    f"your code imports {name}, which this lesson does not allow: it may import "
                    f"{', '.join(sorted(allowed - stdlib))} and the standard library. Write the "
                    "function yourself (the checker's own modules are not available to it).",
                    name=name)
        return real(name, globals, locals, fromlist, level)
    builtins.__import__ = guarded


def _name_warnings(submission: Path) -> None:
    """Python's warnings name the student's own file (phong.py:6), not the copy the checker
    made of it in a temporary folder, as errors do."""
    import warnings
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if Path(filename).parent == submission:
            filename = Path(filename).name
        shown(message, category, filename, lineno, file, line)
    warnings.showwarning = show


def student_error(exc: BaseException, submission: Path, what: str) -> str:
    """One paragraph naming the student's file and line, without the checker's own frames."""
    mine = [f for f in traceback.extract_tb(exc.__traceback__)
            if Path(f.filename).resolve().is_relative_to(submission)]
    if isinstance(exc, SyntaxError) and exc.filename:
        where = f"{Path(exc.filename).name}:{exc.lineno}"
        return f"{where}: syntax error in your code ({exc.msg}). Fix the line and check again."
    where = f"{Path(mine[-1].filename).name}:{mine[-1].lineno} in {mine[-1].name}" \
        if mine else what
    if isinstance(exc, MemoryError):
        return f"{where}: {what} ran out of memory (limit reached). Build smaller arrays."
    if isinstance(exc, SystemExit):
        return (f"{where}: {what} called sys.exit({exc.code if exc.code is not None else ''}); "
                "remove it: the checker imports your file and calls its functions itself.")
    return f"{where}: {what} raised {type(exc).__name__}: {exc}"


def main(job_path: str, hold: bool = False) -> None:
    job = json.loads(Path(job_path).read_text())
    # results go back as frames on one pipe (see playground.checking.frames), never as files
    channel = os.fdopen(int(os.environ.pop("PLAYGROUND_RESULTS_FD")), "wb", buffering=0)
    _limits(job)
    run(job, channel, job_path if hold else None)


def run(job: dict, channel, held: str | None = None) -> None:
    """Import the student's files and make the lesson's calls, each result a frame on
    ``channel``. ``held``: the job file of a child started ahead, read again at the go."""
    submission = Path(job["submission"])
    import numpy as np
    from playground.checking import frames
    from playground.engine import scene as scene_mod

    def record(**rec):
        frames.write(channel, rec)

    # Only the lesson's calls.py (its compute() and probe inputs) runs here, loaded on its own:
    # none of the lesson's truth or checks is imported beside the student's code.
    spec = importlib.util.spec_from_file_location("lesson_calls", Path(job["lesson_dir"]) / "calls.py")
    lesson = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lesson)
    if held:                # started ahead (watch): interpreter, numpy and the lesson's calls are
        sys.stdin.readline()    # loaded; wait for the save, whose files are in the copy now
        job = json.loads(Path(held).read_text())

    sys.path.insert(0, str(submission))
    _guard_imports(set(job.get("imports", ["numpy"])), {Path(f).stem for f in job["files"]},
                   submission)
    _name_warnings(submission)
    budget = float(job.get("call_time_limit", 5.0))
    stuck: dict = {}                 # (module, function) -> the call that ran out of time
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

    def call(key: str, module: str, function: str, *args, **kwargs):
        label = f"{function}({', '.join(_short(a) for a in args)})"
        record(event="start", key=key, call=label)
        fn = getattr(getattr(student, module, None), function, None)
        if not callable(fn):
            record(event="error", key=key, message=f"{module}.py has no function {function}(); "
                   "keep the starter file's function names and signatures.")
            return None
        if (module, function) in stuck:   # it would only run out of time again
            record(event="error", key=key, message=f"{module}.py: {label} was not called: "
                   f"{stuck[module, function]} did not finish within {budget:g} s, its own "
                   "time budget (the other functions still ran). Look for an infinite loop or "
                   "a slow Python loop (use numpy arrays).")
            return None
        disarm = _call_timer(budget)
        try:
            value = fn(*args, **kwargs)
            disarm()
        except CallTimeout:
            disarm()
            stuck[module, function] = label
            record(event="error", key=key, message=f"{module}.py: {label} did not finish "
                   f"within {budget:g} s, its own time budget (the other functions still ran): "
                   "look for an infinite loop or a slow Python loop (use numpy arrays).")
            return None
        except TypeError as exc:
            disarm()
            record(event="error", key=key, message=_call_error(exc, fn, submission, module, label))
            return None
        except BaseException as exc:  # noqa: BLE001
            disarm()
            record(event="error", key=key, message=student_error(exc, submission, label))
            return None
        # Judged here, not by the student's code: what came back must be an array of numbers.
        try:
            arr = np.asarray(value)
        except Exception as exc:  # noqa: BLE001 - ragged lists and other odd values
            arr, problem = None, f"{type(value).__name__} that numpy cannot read ({exc})"
        else:
            problem = None
            if arr.dtype == object or arr.dtype.kind == "c" or not (
                    np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
                words = {"U": "strings", "S": "bytes", "O": "Python objects",
                         "c": "complex numbers"}.get(
                    arr.dtype.kind, "values that are not numbers")
                problem = f"{words} (a {type(value).__name__} of dtype {arr.dtype})"
        if problem:
            record(event="error", key=key, message=f"{module}.py: {label} returned {problem}; "
                   "return a numpy array of numbers (float64).")
            return None
        if arr.nbytes > frames.MAX_ARRAY:
            record(event="error", key=key, message=f"{module}.py: {label} returned an array of "
                   f"{arr.size} entries ({arr.nbytes / 2**20:.0f} MiB), too large to hand back "
                   f"(at most {frames.MAX_ARRAY >> 20} MiB); return a smaller array.")
            return None
        arr = arr.astype(np.float64) if arr.dtype.kind == "f" and arr.dtype.itemsize > 8 else arr
        frames.write_array(channel, {"event": "done", "key": key}, arr)
        return arr

    for sd in job["scenes"]:
        lesson.compute(student, scene_mod.from_dict(sd, sd["name"]), call)
    record(event="finished")


def _call_error(exc: TypeError, fn, submission: Path, module: str, label: str) -> str:
    """A TypeError raised by the call itself (no frame in the student's files) means the function's
    parameters differ from the ones the checker passes; say so instead of showing Python's words
    alone."""
    if any(Path(f.filename).resolve().is_relative_to(submission)
           for f in traceback.extract_tb(exc.__traceback__)):
        return student_error(exc, submission, label)
    try:
        import inspect
        yours = f"{fn.__name__}{inspect.signature(fn)}"
    except (TypeError, ValueError):
        yours = f"{getattr(fn, '__name__', 'it')}"
    return (f"{module}.py: the checker calls {label}, but your function is {yours} ({exc}); "
            "keep the starter file's function signatures.")


def _short(a) -> str:
    if callable(a):
        return getattr(a, "__name__", "env")           # e.g. default_environment, not its address
    shape = getattr(a, "shape", None)
    if shape is not None and len(shape) > 0:
        return f"<array {'×'.join(map(str, shape))}>"
    return repr(a)


def leave() -> None:
    """Out as soon as the results are handed back, without the interpreter's teardown (numpy's
    and every module's, which the check waited for: its wait for this process ends when the
    process does, not at the last result): what the student's code printed is flushed first,
    and nothing it registered to run at exit, nor any thread it left running, runs any longer."""
    for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
        try:                              # the student's code may have replaced or closed them
            stream.flush()
        except Exception:  # noqa: BLE001 - nothing left to keep there
            pass
    os._exit(0)


if __name__ == "__main__":
    main(sys.argv[1], hold="--hold" in sys.argv[2:])
    leave()
