"""``playground export-student DIR``: the project as a student pack, without any solution."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..checking import answers, lessons, recording

REPO = lessons.REPO
# Everything a student needs to install the playground and check their work; tests/ is left out
# because its correct submissions are solutions too.
PARTS = ["pyproject.toml", "playground", "glsl_fixed", "assets", "tools/setup.sh"]
SETUP = "bash tools/setup.sh"
# The pack's own README: for students, not the developers' (whose first command, check-all,
# needs the solutions).
README = """# {title}: the student pack

Set up once (a fresh Debian/Ubuntu machine works; no GPU needed):

    {setup}

Then, for each lesson in the order below: copy its starter files, edit them, check them.

    cp -r lessons/phong-table/starter my-phong-table
    .venv/bin/playground check phong-table my-phong-table

| order | lesson | what you build |
|---|---|---|
{rows}

Each lesson's text is `lessons/<lesson>/README.md`: the theory, the task, hints and figures.

## What the verdict means

`playground check` prints one line per check — first the numeric checks on what your Python
built (tables, coordinates, maps) and on your shader (probed with test inputs), then one per
image, compared with the reference — with PASS, WARN (passes, but close) or FAIL, the points,
the figures (mean, RMS and max error, the share of pixels over the threshold, the energy of the
highlight and of the whole image) and, where it can tell, what is wrong in words. It writes
`out/check/<lesson>/<scene>.png`: yours | reference | error map | FLIP. `--term` shows the
pictures in the terminal, `--json` the verdict as JSON. Exit code 0: everything passes; 1: a
check fails; 2: the command could not run (a wrong lesson name, a missing folder).

Your Python runs in a sandbox where `bwrap` is installed, with a time budget per call; it may
import the standard library and numpy (and your own files). The grader runs the very same check,
on every scene here and on one more per lesson that this pack does not hold (a held-back scene,
with inputs of its own): code that is right for the scenes here for the right reasons passes it.

## Commands that need the instructor's copy

This pack has no solutions, so `playground check-all`, `refs`, `figures`, `mutants`,
`tolerances` and the lesson benchmarks (`bench LESSON`) say so in one line and stop.
`check`, `render SCENE --submission DIR`, `list` and `doctor` work here.
"""

IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
# The truth stays behind: the optics modules that compute the lessons' tables, lookups and maps
# (the pack keeps environment.py, the lessons' inputs), and each lesson's truth.py, replaced by a
# stub that replays the recorded answers (checking/answers.py); bench.py and figures.py need the
# solutions and the truth, so they stay behind too.
TRUTH = ["playground/optics/brdf.py", "playground/optics/envmap.py", "playground/optics/mapbuild.py",
         "playground/optics/metals.py", "playground/optics/prefilter.py"]
LESSON_LEFT_OUT = ("solution", "__pycache__", "*.pyc", "truth.py", "bench.py", "figures.py")


class ExportError(ValueError):
    pass


def _leave_out_held_back(lesson, mine: Path) -> None:
    """The pack's copy of a lesson without its held-back scenes: no scene file, no reference,
    no entry in the references' metadata (lessons.load then leaves them out of the lesson)."""
    for name in lesson.held_back:
        (mine / "scenes" / f"{name}.toml").unlink()
        (mine / "reference" / f"{name}.exr").unlink(missing_ok=True)
    meta = mine / "reference" / "meta.json"
    if lesson.held_back and meta.is_file():
        m = json.loads(meta.read_text())
        m["scenes"] = {k: v for k, v in m.get("scenes", {}).items() if k not in lesson.held_back}
        meta.write_text(json.dumps(m, indent=2) + "\n")


def export_student(dest: Path, lesson_ids=None, truth: bool = False) -> Path:
    """Write the student pack to ``dest`` (which must be empty or absent). ``truth``: keep the
    optics and the lessons' truth.py instead of the recorded answers — for the Gradescope
    bundle, which the instructor uploads and no student sees: its grader computes the truth,
    as ``playground grade`` does, so a table larger than asked for is judged, not warned
    about."""
    dest = Path(dest)
    if dest.exists() and any(dest.iterdir()):
        raise ExportError(f"{dest} exists and is not empty; choose a new folder (nothing was "
                          "written, so nothing there is lost).")
    dest.mkdir(parents=True, exist_ok=True)
    for part in PARTS:
        src = REPO / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=IGNORE)
        elif src.is_file():
            (dest / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / part)
    for lesson in lessons.all_lessons():
        if lesson_ids and lesson.id not in lesson_ids:
            continue
        mine = dest / "lessons" / lesson.path.name
        left_out = [p for p in LESSON_LEFT_OUT if not (truth and p == "truth.py")]
        shutil.copytree(lesson.path, mine, ignore=shutil.ignore_patterns(*left_out))
        if not truth:
            _leave_out_held_back(lesson, mine)
            (mine / "truth.py").write_text(answers.stub_source(lesson), encoding="utf-8")
            # recorded from the lesson the pack has: nothing a held-back scene alone asks for
            recording.record(lesson.for_students(), mine / "reference" / answers.FILE)
    for part in TRUTH if not truth else []:
        (dest / part).unlink(missing_ok=True)
    chosen = [l for l in lessons.all_lessons() if not lesson_ids or l.id in lesson_ids]
    rows = "\n".join(f"| {l.order} | `{l.id}`: {l.title} | {l.meta.get('summary', '')} |"
                     for l in chosen)
    (dest / "README.md").write_text(README.format(title="Heidrich & Seidel 1999, as a playground",
                                                  setup=SETUP, rows=rows), encoding="utf-8")
    leaked = [p for p in dest.rglob("solution") if p.is_dir()]
    if leaked:
        raise ExportError(f"solution folders leaked into the pack: {leaked}")
    return dest
