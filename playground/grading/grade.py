"""``playground grade``: a whole class, one isolated process per student.

Each student is checked by ``python -m playground.grading.gradechild`` — a fresh process with a fresh
EGL context (shared by that student's lessons), a wall-clock limit, no inherited file
descriptors and a private temporary folder — which runs the very same
:func:`playground.checking.checker.check` as ``playground check``; the student's Python runs one level
further down, in the sandbox, forked by a zygote. This process only reads the JSON verdict lines
the grade child prints and the pictures it wrote, and writes every result file itself, into a
staging folder that replaces the results only when everything is written.
"""
from __future__ import annotations

import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..checking import lessons as lessons_mod
from ..checking import sandbox
from ..checking.sandbox import MAX_FILE_BYTES, PACKAGE_PARENT
from .ids import display_name, safe_id


class GradeError(ValueError):
    pass


def failed_verdict(lesson, student: str, message: str, seconds: float = 0.0) -> dict:
    """Every check of the lesson at zero, with one reason (timeout, missing folder, …)."""
    names = [k for k in lesson.points if k != "image"] + [f"image: {s}" for s in lesson.scenes]
    checks = [{"name": n, "kind": "image" if n.startswith("image") else "numeric",
               "status": "fail", "passed": False, "score": 0.0,
               "max_score": float(lesson.points.get("image" if n.startswith("image") else n, 1)),
               "messages": [message], "figures": {}, "images": {}} for n in names]
    return {"student": student, "lesson": lesson.id, "passed": False,
            "score": 0.0, "max_score": sum(c["max_score"] for c in checks), "seconds": seconds,
            "messages": [message], "checks": checks, "student_output": ""}


_uids: set = set()                # the sandbox uids of the grade children running now
_uids_lock = threading.Lock()


def _take_uid():
    """A sandbox uid for one grade child (None unless root): none that another of ours uses,
    and if possible none that any process runs as."""
    if os.geteuid() != 0:
        return None
    with _uids_lock:
        free = [sandbox.SANDBOX_UID_BASE + (os.getpid() + i) % 1000 for i in range(1000)]
        free = [u for u in free if u not in _uids]
        uid = next((u for u in free if not sandbox.uid_running(u)), free[0])
        _uids.add(uid)
        return uid


def _submission_problems(folder: Path, lesson) -> str | None:
    if folder.is_symlink():
        return f"{folder.name} is a symbolic link, not a folder: submit the files themselves."
    if not folder.is_dir():
        return f"no folder {lesson.id}/ in the submission: nothing was handed in for this lesson."
    for name in lesson.student_files:
        p = folder / name
        if p.is_symlink():
            return f"{name} is a symbolic link: submit the file itself."
        if p.is_file() and p.stat().st_size > MAX_FILE_BYTES:
            return (f"{name} is {p.stat().st_size} bytes, over the {MAX_FILE_BYTES} byte limit "
                    "for a submitted file.")
    return None


def make_zygote(lessons) -> sandbox.Zygote:
    """The process that forks grade children with everything imported and these lessons loaded
    (a fresh GL context is still made by each child): most of a new interpreter's start-up is
    paid once per grader instead of once per student."""
    return sandbox.Zygote("playground.grading.gradechild:run", preload="playground.grading.gradechild:preload",
                          preload_args=[[l.id for l in lessons]], fresh=True)


def grade_student(student: str, folder: Path, lessons: list, out_dir: Path,
                  timeout: float | None, zygote: sandbox.Zygote | None = None) -> list[dict]:
    """All lessons of one student in one grade child; a verdict per lesson, always."""
    verdicts, todo = {}, []
    for lesson in lessons:
        problem = (f"the student folder {display_name(folder.name)} is a symbolic link, not a "
                   "folder: nothing in it was graded." if folder.is_symlink() else
                   _submission_problems(folder / lesson.id, lesson))
        if problem:
            verdicts[lesson.id] = failed_verdict(lesson, student, problem)
        else:
            todo.append(lesson)
    if todo:
        own = zygote is None
        zygote = zygote or make_zygote(todo)
        try:
            verdicts.update(_run_child(student, folder, todo, out_dir, timeout, zygote))
        finally:
            if own:
                zygote.close()
    for v in verdicts.values():
        # the folder name exactly (a str with surrogate escapes if it is not UTF-8: the HTML
        # report and the result files make it safe), and the id that names its result files;
        # a display name (U+FFFD for bad bytes) would give two such students one name
        v["student"], v["id"] = student, safe_id(student)
    return [verdicts[l.id] for l in lessons]


def _run_child(student, folder, todo, out_dir, timeout, zygote) -> dict:
    t0 = time.monotonic()
    limit = timeout or sum(l.time_limit + 30 for l in todo)
    work = Path(tempfile.mkdtemp(prefix="playground-grade-"))
    # The child's temporary folders (the sandbox's, with the student's files) go in here, so
    # they are removed with it even when the child is killed; the sandbox uid must be able to
    # pass through (not list) it to reach its own folder.
    os.chmod(work, 0o711)
    uid = _take_uid()
    env = {**({"PLAYGROUND_SANDBOX_UID": str(uid)} if uid is not None else {}),
           "PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(work), "TMPDIR": str(work),
           "PYTHONPATH": str(PACKAGE_PARENT), "PYTHONDONTWRITEBYTECODE": "1",
           "PLAYGROUND_LESSONS": str(lessons_mod.root()), "OPENBLAS_NUM_THREADS": "1",
           # llvmpipe's render threads only contend with the other jobs on small images
           "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS", "0"),
           **{k: v for k, v in os.environ.items() if k.startswith(("EGL", "__EGL", "MESA",
                                                                    "LIBGL", "GALLIUM", "LP_",
                                                                    "OPENBLAS_CORETYPE"))}}
    job = {"student_dir": str(folder), "out_dir": str(work / "out"),
           "lessons": [l.id for l in todo], "env": env}
    (work / "job.json").write_text(json.dumps(job))
    # forked by the zygote (imports and lessons already loaded), in a session of its own; its
    # stdout — one verdict line per lesson, flushed as each is made — goes to verdicts.jsonl
    proc = zygote.spawn(work / "job.json", work, work / "verdicts.jsonl")
    got = {}
    try:
        try:
            proc.wait(timeout=max(0.0, t0 + limit - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()
        for line in (work / "verdicts.jsonl").read_bytes().splitlines():
            try:
                v = json.loads(line.decode("utf-8"))
            except (ValueError, UnicodeDecodeError):
                continue                       # a traceback's lines, if the child crashed
            lesson = next((l for l in todo if isinstance(v, dict) and v.get("lesson") == l.id), None)
            if lesson is not None and lesson.id not in got:
                _keep_pictures(v, work / "out", out_dir / lesson.id)
                got[lesson.id] = v
    finally:
        if proc.returncode is None:
            try:
                os.killpg(proc.pid, 9)
            except ProcessLookupError:
                pass
            proc.wait()
        # The student's code runs in its own session as the sandbox uid: killing the grade
        # child's process group does not reach it (time.sleep(10**6) would outlive us), and a
        # killed child never ran its own clean-up. Only then may the uid serve another child.
        sandbox.kill_uid(uid)
        with _uids_lock:
            _uids.discard(uid)
        shutil.rmtree(work, ignore_errors=True)
    timed_out = time.monotonic() - t0 >= limit
    for lesson in todo:
        if lesson.id not in got:
            why = (f"grading stopped after {limit:g} s while checking {lesson.id}: a shader that "
                   "never finishes (an endless loop in GLSL?) or code that hangs."
                   if timed_out else f"the grader's child process ended without a verdict "
                   f"(exit code {proc.returncode}).")
            got[lesson.id] = failed_verdict(lesson, student, why, time.monotonic() - t0)
            timed_out = False          # only the lesson in progress timed out; say so once
    return got


def _keep_pictures(v: dict, produced: Path, dest: Path) -> None:
    """Copy the pictures the child wrote next to the results; drop any other path."""
    for c in v.get("checks", []):
        for key, src in list(c.get("images", {}).items()):
            s = Path(src)
            if s.is_file() and not s.is_symlink() and s.resolve().is_relative_to(produced.resolve()):
                dest.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(s, dest / s.name)
                c["images"][key] = str(dest / s.name)
            else:
                del c["images"][key]


def _progress(total: int):
    """A tqdm bar on a terminal, plain lines otherwise (CI logs, pipes)."""
    if sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=total, unit="student", file=sys.stderr)
        return lambda text: (bar.set_postfix_str(text, refresh=False), bar.update(1))
    done = [0]

    def line(text):
        done[0] += 1
        print(f"[{done[0]}/{total}] {text}", file=sys.stderr, flush=True)
    return line


def grade(submissions: Path, results: Path, lesson_ids=None, jobs: int = 1,
          timeout: float | None = None) -> list[dict]:
    submissions, results = Path(submissions), Path(results)
    if not submissions.is_dir():
        raise GradeError(f"{submissions} is not a folder of student folders")
    if results.resolve().is_relative_to(submissions.resolve()):
        raise GradeError(f"the results folder {results} must not be inside {submissions}")
    chosen = [lessons_mod.get(i) for i in lesson_ids] if lesson_ids else lessons_mod.all_lessons()
    students = sorted(p.name for p in submissions.iterdir() if p.is_dir() or p.is_symlink())
    results.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix="playground-results-", dir=results.parent))
    tick = _progress(len(students))

    # one zygote per worker, made here in the main thread before any worker exists (a fork
    # while other threads run could inherit a held lock)
    zygotes = queue.Queue()
    for _ in range(max(1, jobs)):
        zygotes.put(make_zygote(chosen))

    def one(student):
        zygote = zygotes.get()
        try:
            vs = grade_student(student, submissions / student, chosen,
                               staging / "students" / safe_id(student), timeout, zygote)
        finally:
            zygotes.put(zygote)
        tick(f"{display_name(student)}: " + ", ".join(f"{v['lesson']} {v['score']:g}/"
                                                      f"{v['max_score']:g}" for v in vs))
        return vs

    try:
        with ThreadPoolExecutor(max(1, jobs)) as pool:
            verdicts = [_relative(v, staging) for vs in pool.map(one, students) for v in vs]
        from .gradeoutput import write_all
        write_all(staging, verdicts, chosen)
        # the staged results replace earlier ones only once everything is written
        for p in staging.iterdir():
            dest = results / p.name
            if dest.is_dir() and not dest.is_symlink():
                shutil.rmtree(dest)
            elif dest.exists() or dest.is_symlink():
                dest.unlink()
            p.rename(dest)
    finally:
        shutil.rmtree(staging, ignore_errors=True)     # also when writing failed half-way
        while not zygotes.empty():
            zygotes.get().close()
    return verdicts


def _relative(verdict: dict, base: Path) -> dict:
    """Picture paths relative to the results folder, so it can be zipped and moved."""
    for c in verdict["checks"]:
        for k, path in c.get("images", {}).items():
            c["images"][k] = str(Path(path).relative_to(base))
    return verdict
