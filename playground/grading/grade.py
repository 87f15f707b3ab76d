"""``playground grade``: a whole class, one isolated process per student.

Each student is checked by ``python -m playground.grading.gradechild`` — a fresh process with a
fresh EGL context (shared by that student's lessons), a wall-clock limit, no inherited file
descriptors and a private temporary folder — which runs the very same
:func:`playground.checking.checker.check` as ``playground check``. The student's Python runs
apart, in a sandbox of its own per lesson that this process starts, and its results reach the
grade child on its stdin. This process only reads the JSON verdict lines the grade child prints
and the pictures it wrote, and writes every result file itself, into a staging folder that
replaces the results only when everything is written.
"""
from __future__ import annotations

import json
import os
import queue
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..checking import bwrap, frames, sandbox, zygote
from ..checking import lessons as lessons_mod
from ..checking.sandbox import MAX_FILE_BYTES
from ..engine import cache
from .ids import class_ids, display_name, safe_id, terminal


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


def layout(folder: Path, lessons: list) -> tuple[dict, list[str]]:
    """Where each lesson's files are in a student folder, and what the instructor should hear
    about it. A lesson's files are in ``<lesson id>/``; files at the top are taken as one
    lesson's when that folder is missing and their names are student files of that lesson and
    of no other (``phong.py`` at the top is phong-table's). Folders that are no lesson are
    named, with the lesson they look like."""
    import difflib
    sources = {l.id: folder / l.id for l in lessons}
    notes: list[str] = []
    try:
        entries = sorted(os.listdir(folder)) if folder.is_dir() and not folder.is_symlink() else []
    except OSError:
        return sources, notes
    ids = {l.id for l in lessons}
    owners = {}
    for l in lessons:
        for f in l.student_files:
            owners.setdefault(f, set()).add(l.id)
    top = [e for e in entries if (folder / e).is_file()]
    for lesson in lessons:
        mine = [f for f in top if owners.get(f) == {lesson.id}]
        if mine and not (folder / lesson.id).exists():
            sources[lesson.id] = folder
            notes.append(f"{', '.join(mine)} at the top of the folder taken as {lesson.id}/ "
                         f"(files belong in {lesson.id}/)")
    for e in entries:
        if (folder / e).is_dir() and e not in ids:
            like = difflib.get_close_matches(e, sorted(ids), n=1, cutoff=0.5)
            notes.append(f"folder {e}/ is not a lesson and was not graded" +
                         (f": did you mean {like[0]}/?" if like else
                          f" (lessons: {', '.join(sorted(ids))})"))
    stray = [f for f in top if f not in owners]
    if stray:
        notes.append(f"files at the top that belong to no lesson, not graded: {', '.join(stray)}")
    return sources, notes


def grade_student(student: str, folder: Path, lessons: list, out_dir: Path,
                  timeout: float | None, sandboxed: bool = True,
                  shader_seed: Path | None = None, flip: bool = False) -> list[dict]:
    """All lessons of one student in one grade child; a verdict per lesson, always.
    ``sandboxed``: bubblewrap for the student's Python and for the grade child (False: plain
    processes, for ``--no-sandbox`` — results without integrity). ``shader_seed``: a Mesa shader
    cache made by :func:`warm_shader_cache`, which the grade child starts from."""
    verdicts, todo = {}, []
    sources, notes = layout(folder, lessons)
    for lesson in lessons:
        problem = (f"the student folder {display_name(folder.name)} is a symbolic link, not a "
                   "folder: nothing in it was graded." if folder.is_symlink() else
                   _submission_problems(sources[lesson.id], lesson))
        if problem:
            verdicts[lesson.id] = failed_verdict(lesson, student, problem)
        else:
            todo.append(lesson)
    if todo:
        verdicts.update(_run_child(student, sources, todo, out_dir, timeout, bool(sandboxed),
                                   shader_seed, flip))
    for v in verdicts.values():
        v["notes"] = [display_name(n) for n in notes]     # shown in the report and the console
        # the folder name exactly (a str with surrogate escapes if it is not UTF-8: the HTML
        # report and the result files make it safe), and the id that names its result files;
        # a display name (U+FFFD for bad bytes) would give two such students one name
        v["student"], v["id"] = student, safe_id(student)
    return [verdicts[l.id] for l in lessons]


def _lesson_binds(lessons_root: Path) -> list[Path]:
    """What the grade child sees of the lessons: every lesson's files but its solution/."""
    return [p for lesson in sorted(lessons_root.iterdir()) if (lesson / "lesson.toml").is_file()
            for p in sorted(lesson.iterdir()) if p.name not in ("solution", "__pycache__")]


def warm_shader_cache(lessons: list, folder: Path, jobs: int = 1) -> Path | None:
    """A Mesa shader cache with every pipeline of these lessons compiled: each lesson's
    solution (trusted code; the starter where there is none, e.g. in a student pack) checked
    once, in a process of its own, with the cache in ``folder``; the starter too, which fills the
    truth cache (:mod:`playground.engine.cache`: the glossy lesson's brute-force maps and
    mistake models, seconds each) that every grade child then reads. Every grade child starts
    from a private copy of the shader cache — about a sixth less CPU per student (measured with students' own GLSL
    text, README "Speed"), with no channel from one student to the next. None if it failed.

    ``jobs`` lessons are warmed at a time (the grader's ``--jobs``), each lesson's two checks
    one after the other, so that its starter finds the truth its solution's check made. Mesa's
    cache takes the processes' writes side by side, and the truth cache's writes are atomic.

    A starter whose check has filled this truth cache before, with the same lesson and
    playground code (:func:`_starter_key`), is not checked again where there is a solution:
    its truth is there, and it would only compile the starter's programs, which a student's
    own text never meets; unless the cache has let go of old files since
    (:func:`cache.marked`). Only the time is at stake, never a verdict: every entry of the
    truth cache has its own key."""
    env = dict(os.environ, MESA_SHADER_CACHE_DIR=str(folder), PLAYGROUND_CACHE=str(cache.folder()))
    env.pop("MESA_SHADER_CACHE_DISABLE", None)
    code = _code_digest(Path(__file__).resolve().parents[1])       # the playground's, once

    def warm(lesson) -> bool:
        # the starter too: it fails every check, so the mistake models a failing student's
        # hints compare with are made once here and kept in the truth cache (cache.folder())
        # where there is no solution (a student pack) the starter is what fills the shader
        # cache, and it is checked every time
        starter = lesson.path / "starter"
        key = _starter_key(lesson, code) if starter.is_dir() else None
        skip = lesson.solution_dir.is_dir() and key is not None and \
            cache.marked("warm-starters", key, since_pruned=True)
        sources = [p for p in (lesson.solution_dir, starter) if p.is_dir()
                   and not (p == starter and skip)]
        for source in sources:
            try:
                done = subprocess.run([sys.executable, "-m", "playground", "check", lesson.id,
                                       str(source), "--no-images", "--json"],
                                      env=sandbox.child_env(**env), timeout=300,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            except (OSError, subprocess.TimeoutExpired):
                return False
            if source == starter and done.returncode in (0, 1):     # a verdict, not a crash
                cache.mark("warm-starters", key)
        return True

    with ThreadPoolExecutor(max(1, min(jobs, len(lessons)))) as pool:
        if not all(list(pool.map(warm, lessons))):
            return None
    return folder if folder.is_dir() and any(folder.iterdir()) else None


def _starter_key(lesson, playground: str) -> dict:
    """What the truth a lesson's starter check leaves behind depends on: the lesson's code,
    scenes, shaders and starter, and the playground's code (``playground``, its
    :func:`_code_digest`); their README, pictures, references and solution aside."""
    return {"lesson": lesson.id, "code": _code_digest(lesson.path), "playground": playground}


def _code_digest(base: Path) -> str:
    """The digest of the code files under ``base``."""
    return cache.files_digest(sorted(
        p for p in base.rglob("*") if p.suffix in (".py", ".toml", ".glsl", ".frag", ".vert")
        and not {"__pycache__", "solution"} & set(p.relative_to(base).parts) and p.is_file()))


def _start_grade_child(work: Path, job: dict, sandboxed: bool, uid, shader_seed=None):
    argv = [sys.executable, "-m", "playground.grading.gradechild", str(work / "job.json")]
    (work / "job.json").write_text(json.dumps(job))
    os.chmod(work / "job.json", 0o644)
    env = {"HOME": "/tmp", "PLAYGROUND_LESSONS": str(lessons_mod.root()),
           # llvmpipe's render threads only contend with the other jobs on small images
           "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS", "0"),
           **({"PLAYGROUND_SHADER_SEED": str(shader_seed)} if shader_seed else {}),
           # the instructor's choice of LLVM passes, as the warm-up's compiles had it
           **({"GALLIVM_PERF": os.environ["GALLIVM_PERF"]} if "GALLIVM_PERF" in os.environ
              else {})}
    truth_cache = cache.folder()
    if truth_cache.is_dir():          # read only: arrays of the truth, made by trusted runs
        env["PLAYGROUND_CACHE"] = str(truth_cache)
    if sandboxed:
        cmd = bwrap.command("gl", argv, ro=[work / "job.json", work / "in",
                                            *([shader_seed] if shader_seed else []),
                                            *([truth_cache] if truth_cache.is_dir() else []),
                                            *_lesson_binds(lessons_mod.root())],
                            rw=[work / "out"], env=env, uid=uid)
        return subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, start_new_session=True)
    return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True, cwd=work,
                            env=sandbox.child_env(**env, TMPDIR=str(work)))


MAX_VERDICT_LINE = 16 << 20


def _lines(stream, out: queue.Queue) -> None:
    """The grade child's verdict lines, each capped; None at the end."""
    try:
        while line := stream.readline(MAX_VERDICT_LINE + 1):
            out.put(line if len(line) <= MAX_VERDICT_LINE and line.endswith(b"\n") else b"")
    except (OSError, ValueError):
        pass
    out.put(None)


def _run_child(student, sources, todo, out_dir, timeout, sandboxed, shader_seed=None,
               flip=False) -> dict:
    t0 = time.monotonic()
    limit = timeout or sum(l.time_limit + 30 for l in todo)
    work = Path(tempfile.mkdtemp(prefix="playground-grade-"))
    os.chmod(work, 0o711)
    got = {}
    with sandbox.spare_uid() as uid:
        # the grader's own copy of the student's files: what the grade child reads (the
        # student's code, running elsewhere, cannot change it) and what the sandbox copies
        for lesson in todo:
            sandbox.copy_submission(lesson, sources[lesson.id], work / "in" / lesson.id)
        (work / "out").mkdir()
        if uid is not None:
            os.chown(work / "out", uid, uid)
        job = {"student_dir": str(work / "in"), "out_dir": str(work / "out"),
               "lessons": [l.id for l in todo], "nproc": sandbox.NPROC if uid else None,
               "flip": bool(flip)}
        proc = _start_grade_child(work, job, sandboxed, uid, shader_seed)
        frames.widen(proc.stdin.fileno())        # the student's tables cross on it, as below
        errors = frames.Tail(proc.stderr, 4000)
        lines: queue.Queue = queue.Queue()
        threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True).start()
        # one sandbox for the student's Python, forking a child a lesson (zygote.Zygote)
        student_python = zygote.Zygote(work / "in", todo, sandboxed)
        try:
            for lesson in todo:
                # the student's Python runs while the grade child sets up this lesson
                run = student_python.run(lesson, work / "in" / lesson.id)
                try:
                    run.send(proc.stdin)
                except (BrokenPipeError, OSError):
                    break
                try:
                    line = lines.get(timeout=max(0.0, t0 + limit - time.monotonic()))
                except queue.Empty:
                    break
                if line is None:
                    break
                try:
                    v = json.loads(line.decode("utf-8"))
                except (ValueError, UnicodeDecodeError):
                    break
                if isinstance(v, dict) and v.get("lesson") == lesson.id:
                    _keep_pictures(v, work / "out" / lesson.id, out_dir / lesson.id)
                    got[lesson.id] = v
        finally:
            student_python.close()
            try:
                os.killpg(proc.pid, 9)     # bwrap's PID namespace takes everything with it
            except ProcessLookupError:
                pass
            proc.wait()
            log = errors.finish()
            shutil.rmtree(work, ignore_errors=True)
    timed_out = time.monotonic() - t0 >= limit
    for lesson in todo:
        if lesson.id not in got:
            why = (f"grading stopped after {limit:g} s while checking {lesson.id}: a shader that "
                   "never finishes (an endless loop in GLSL?) or code that hangs."
                   if timed_out else "the grader's child process ended without a verdict "
                   f"(exit code {proc.returncode}" + (f"; it said: {log.strip().splitlines()[-1]}"
                                                      if log.strip() else "") + ").")
            got[lesson.id] = failed_verdict(lesson, student, why, time.monotonic() - t0)
            timed_out = False          # only the lesson in progress timed out; say so once
    return got


MAX_PICTURE_BYTES = 64 << 20


def _keep_pictures(v: dict, produced: Path, dest: Path) -> None:
    """Copy the pictures the child wrote next to the results: regular files directly in the
    lesson's own picture folder, read without following links and size-capped; any other path
    a verdict names is dropped."""
    for c in v.get("checks", []):
        images = c.get("images") if isinstance(c.get("images"), dict) else {}
        for key, src in list(images.items()):
            s = Path(str(src))
            ok = s.parent == produced and s.name not in ("", ".", "..") and \
                s.suffix in (".png", ".exr")
            data = sandbox.read_capped(s, MAX_PICTURE_BYTES) if ok else None
            if data is not None:
                dest.mkdir(parents=True, exist_ok=True)
                (dest / s.name).write_bytes(data)
                images[key] = str(dest / s.name)
            else:
                del images[key]


def _progress(total: int):
    """A tqdm bar on a terminal, plain lines otherwise (CI logs, pipes). Each text is made safe
    to print first: a student's name (or message) may hold ESC and other control characters
    that would drive the instructor's terminal."""
    lock = threading.Lock()              # ticks come from the worker threads
    if sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=total, unit="student", file=sys.stderr)

        def step(text):
            with lock:
                bar.set_postfix_str(terminal(text), refresh=False)
                bar.update(1)
        return step
    done = [0]

    def line(text):
        with lock:
            done[0] += 1
            print(f"[{done[0]}/{total}] {terminal(text)}", file=sys.stderr, flush=True)
    return line


# what file managers and unzip leave in a class folder: not students, no row
NOT_STUDENTS = {".DS_Store": stat.S_ISREG, "Thumbs.db": stat.S_ISREG,
                "desktop.ini": stat.S_ISREG, "__MACOSX": stat.S_ISDIR}
_KINDS = ((stat.S_ISREG, "a file"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"))


def _folder_problem(folder: Path) -> str | None:
    """Why a student folder cannot be graded at all (unreadable, not a folder), else None; a
    symbolic link is grade_student's to report."""
    name = display_name(folder.name)
    try:
        mode = folder.lstat().st_mode
        if stat.S_ISLNK(mode):
            return None
        if not stat.S_ISDIR(mode):
            kind = next((k for test, k in _KINDS if test(mode)), "not a folder")
            return (f"the student folder {name} is {kind}, not a folder (one folder per "
                    "lesson inside): nothing was graded.")
        with os.scandir(folder) as entries:       # listing it is what fails when unreadable
            next(entries, None)
    except OSError as exc:
        return (f"the student folder {name} could not be read ({exc.strerror or exc}): nothing "
                "in it was graded. Make it readable (chmod -R u+rwX) and grade again.")
    return None


NO_SANDBOX = ("WARNING: graded with --no-sandbox: the students' code ran as plain processes "
              "with this user's rights and could read or change anything this user can, other "
              "students' files and these results included. These results have no integrity.")


def grade(submissions: Path, results: Path, lesson_ids=None, jobs: int = 1,
          timeout: float | None = None, sandboxed: bool = True, flip: bool = False,
          timings: dict | None = None) -> list[dict]:
    """Grade every student folder in ``submissions`` into ``results``. ``sandboxed=False``
    (``--no-sandbox``) runs without bubblewrap, loudly: see :data:`NO_SANDBOX`. ``flip``: add
    NVIDIA FLIP to the pictures of failed images (``--flip``; off by default: it informs and
    never decides, and it is the largest cost of a wrong submission's check). ``timings``, a
    dict, gets the seconds of the warm-up (``warm_up_s``) that grading a class starts with."""
    if sandboxed and (why := bwrap.problem()):
        raise GradeError(f"cannot grade: {why} Student code must run in a sandbox; to grade "
                         "anyway, without any isolation, pass --no-sandbox.")
    if not sandboxed:
        print(NO_SANDBOX, file=sys.stderr)
    given = Path(submissions)
    # absolute once and for all: the grade children run in folders of their own, where a
    # relative path (`playground grade class/ -o results/`) named nothing
    submissions, results = given.resolve(), Path(results).resolve()
    if not submissions.is_dir():
        raise GradeError(f"{given} is not a folder of student folders")
    if results.is_relative_to(submissions):
        raise GradeError(f"the results folder {results} must not be inside {submissions}")
    chosen = [lessons_mod.get(i) for i in lesson_ids] if lesson_ids else lessons_mod.all_lessons()
    try:
        # every entry is a student (a row, graded or not: a file, an unreadable folder, a link,
        # a name that is not UTF-8), hidden ones included, but for a file manager's litter
        names = os.listdir(submissions)
        skipped = [n for n in names if n in NOT_STUDENTS and
                   NOT_STUDENTS[n]((submissions / n).lstat().st_mode)]
    except OSError as exc:
        raise GradeError(f"cannot read the class folder {given}: {exc.strerror or exc}") from exc
    students = sorted((n for n in names if n not in skipped), key=os.fsencode)
    ids = class_ids(students)            # distinct, also where file systems ignore case
    for n in skipped:
        print(f"note: {terminal(n)} in {terminal(given)} is not a student: skipped",
              file=sys.stderr)
    results.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix="playground-results-", dir=results.parent))
    seed_dir = Path(tempfile.mkdtemp(prefix="playground-shaders-"))
    os.chmod(seed_dir, 0o755)
    t = time.perf_counter()
    seed = warm_shader_cache(chosen, seed_dir, jobs) if len(students) > 1 else None
    if timings is not None:
        timings["warm_up_s"] = time.perf_counter() - t
    tick = _progress(len(students))

    def one(student):
        problem = _folder_problem(submissions / student)
        if problem is None:
            try:
                vs = grade_student(student, submissions / student, chosen,
                                   staging / "students" / ids[student], timeout, sandboxed,
                                   seed, flip)
            except OSError as exc:           # a lesson folder or file inside it unreadable
                where = Path(exc.filename or student)
                if where.is_relative_to(submissions):
                    where = where.relative_to(submissions)
                problem = (f"{display_name(str(where))} could not be read "
                           f"({exc.strerror or exc}): nothing of this student was graded.")
        if problem is not None:
            vs = [failed_verdict(lesson, student, problem) for lesson in chosen]
        for v in vs:
            v["student"], v["id"] = student, ids[student]
            if not sandboxed:
                v["messages"] = [NO_SANDBOX] + list(v.get("messages", []))
        notes = list(dict.fromkeys(n for v in vs for n in v.get("notes", [])))
        tick(f"{student}: " + ", ".join(f"{v['lesson']} {v['score']:g}/{v['max_score']:g}"
                                        for v in vs) + (f" ({problem})" if problem else "")
             + (f" — note: {'; '.join(notes)}" if notes else ""))
        return vs

    try:
        with ThreadPoolExecutor(max(1, jobs)) as pool:
            verdicts = [_relative(v, staging) for vs in pool.map(one, students) for v in vs]
        from .gradeoutput import write_all
        write_all(staging, verdicts, chosen, warning=None if sandboxed else NO_SANDBOX)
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
        shutil.rmtree(seed_dir, ignore_errors=True)
    if not sandboxed:
        print(NO_SANDBOX, file=sys.stderr)             # again, where the summary meets the eye
    return verdicts


def _relative(verdict: dict, base: Path) -> dict:
    """Picture paths relative to the results folder, so it can be zipped and moved."""
    for c in verdict["checks"]:
        for k, path in c.get("images", {}).items():
            c["images"][k] = str(Path(path).relative_to(base))
    return verdict
