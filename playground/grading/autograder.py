"""A Gradescope autograder: ``playground autograder-bundle`` writes it, Gradescope runs it.

The zip is the student pack (no solutions, no tests) with the truth the pack leaves out (the
bundle is uploaded by the instructor; its grader computes the truth) plus ``setup.sh`` (system EGL/Mesa and this
project into a virtual environment) and ``run_autograder``, which calls :func:`run`: the
submission is graded with the same grade child and check code as ``playground grade``, and
``results/results.json`` is written in Gradescope's format. Paths follow Gradescope's
``/autograder`` layout; ``AUTOGRADER_ROOT`` moves it (the tests use a temporary folder).
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

SETUP = """#!/usr/bin/env bash
# Gradescope runs this once when the autograder image is built.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends python3 python3-venv python3-pip \\
    libegl1 libegl-mesa0 libgl1-mesa-dri bubblewrap
python3 -m venv /autograder/venv
/autograder/venv/bin/pip install -q /autograder/source
# compile every lesson's pipelines once into a Mesa shader cache each grading starts from (a
# cold cache costs a fifth to a third of a check); grading works without it
PLAYGROUND_LESSONS=/autograder/source/lessons PYTHONPATH=/autograder/source \
    /autograder/venv/bin/python -m playground.grading.autograder --warm /autograder || true
"""

RUN = """#!/usr/bin/env bash
# Gradescope runs this for every submission: grade /autograder/submission into
# /autograder/results/results.json.
set -euo pipefail
ROOT="${AUTOGRADER_ROOT:-/autograder}"
PY="${AUTOGRADER_PYTHON:-$ROOT/venv/bin/python}"
export PLAYGROUND_LESSONS="$ROOT/source/lessons" PYTHONPATH="$ROOT/source"
exec "$PY" -m playground.grading.autograder "$ROOT"
"""


def build(out_zip: Path, lesson_ids=None) -> Path:
    from .export import export_student
    out_zip = Path(out_zip)
    with tempfile.TemporaryDirectory() as tmp:
        # with the truth: the bundle is the instructor's upload, no student sees it
        pack = export_student(Path(tmp) / "pack", lesson_ids, truth=True)
        (pack / "setup.sh").write_text(SETUP)
        (pack / "run_autograder").write_text(RUN)
        out_zip.parent.mkdir(parents=True, exist_ok=True)
        part = out_zip.with_name(out_zip.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(pack.rglob("*")):
                if p.is_file():
                    info = zipfile.ZipInfo(str(p.relative_to(pack)))
                    info.external_attr = (0o755 if p.name in ("setup.sh", "run_autograder")
                                          else 0o644) << 16
                    info.compress_type = zipfile.ZIP_DEFLATED
                    z.writestr(info, p.read_bytes())
        part.replace(out_zip)
    return out_zip


WARM_CACHE = "mesa-shader-cache"       # under the autograder root, made by setup.sh


def warm(root: Path) -> int:
    """setup.sh's last step: the Mesa shader cache every grading copies privately (the lessons'
    starters checked once; the fixed-function and probe pipelines are the same for everyone)."""
    from ..checking import lessons
    from .grade import warm_shader_cache
    folder = Path(root) / WARM_CACHE
    folder.mkdir(parents=True, exist_ok=True)
    return 0 if warm_shader_cache(lessons.all_lessons(), folder, os.cpu_count() or 1) else 1


def run(root: Path) -> int:
    """Grade ``root/submission`` (lesson folders, or one lesson's files at the top when the
    bundle holds a single lesson) into ``root/results/results.json``."""
    from ..checking import bwrap, lessons
    from .grade import grade_student
    from .gradeoutput import gradescope
    root = Path(root)
    chosen = lessons.all_lessons()
    submission = root / "submission"
    with tempfile.TemporaryDirectory() as tmp:
        student = submission
        if len(chosen) == 1 and not (submission / chosen[0].id).is_dir():
            # files uploaded at the top level: a lesson folder of the regular files alone
            student = Path(tmp) / "student"
            (student / chosen[0].id).mkdir(parents=True)
            for p in submission.iterdir() if submission.is_dir() else []:
                if p.is_file() and not p.is_symlink():
                    shutil.copyfile(p, student / chosen[0].id / p.name)
        # bubblewrap where the container allows it; otherwise the container alone isolates
        # the submission, and results.json says so
        why = bwrap.problem()
        seed = root / WARM_CACHE
        verdicts = grade_student("submission", student, chosen, Path(tmp) / "out", None,
                                 sandboxed=why is None,
                                 shader_seed=seed if seed.is_dir() and any(seed.iterdir())
                                 else None)
    results = gradescope(verdicts, {l.id: l for l in chosen})
    results["output"] += "\nisolation: " + (
        "bubblewrap sandbox" if why is None else
        f"the Gradescope container alone (bubblewrap cannot run here: {why})")
    out = root / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--warm"]:
        sys.exit(warm(Path(sys.argv[2] if len(sys.argv) > 2 else "/autograder")))
    sys.exit(run(Path(sys.argv[1] if len(sys.argv) > 1 else "/autograder")))
