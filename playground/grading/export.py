"""``playground export-student DIR``: the project as a student pack, without any solution."""
from __future__ import annotations

import shutil
from pathlib import Path

from ..checking import lessons

REPO = lessons.REPO
# Everything a student needs to install the playground and check their work; tests/ is left out
# because its correct submissions are solutions too.
PARTS = ["pyproject.toml", "README.md", "playground", "glsl_fixed", "assets", "tools/setup.sh"]
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


class ExportError(ValueError):
    pass


def export_student(dest: Path, lesson_ids=None) -> Path:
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
        shutil.copytree(lesson.path, dest / "lessons" / lesson.path.name,
                        ignore=shutil.ignore_patterns("solution", "__pycache__", "*.pyc"))
    leaked = [p for p in dest.rglob("solution") if p.is_dir()]
    if leaked:
        raise ExportError(f"solution folders leaked into the pack: {leaked}")
    return dest
