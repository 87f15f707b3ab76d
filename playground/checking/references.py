"""Committed reference images: half-float EXR per scene plus ``reference/meta.json``.

The metadata records the renderer the references were made on and a hash of the solution files, so
a stale reference (solution edited, references not re-made) is caught by the test suite.
"""
from __future__ import annotations

import datetime
import json

import numpy as np

from ..engine import gpu, images


def path(lesson, scene_name: str):
    return lesson.reference_dir / f"{scene_name}.exr"


_LOADED: dict = {}


def load(lesson) -> dict:
    """Scene name -> reference image (float32, (H, W, C)); scenes without a file are absent.
    Read once per process and file version (the grader's forked children inherit them)."""
    files = [(n, path(lesson, n)) for n in lesson.scenes if path(lesson, n).is_file()]
    key = tuple((str(p), p.stat().st_mtime_ns) for _, p in files)
    if key not in _LOADED:
        _LOADED[key] = {n: images.read(p) for n, p in files}
        for img in _LOADED[key].values():
            img.setflags(write=False)       # shared by every check of the process
    return dict(_LOADED[key])


def meta(lesson) -> dict:
    p = lesson.reference_dir / "meta.json"
    return json.loads(p.read_text()) if p.is_file() else {}


def make(lesson, only_missing: bool = False, only_failed: bool = False) -> list[tuple[str, str]]:
    """Re-render references from the lesson's solution; returns (scene, what happened) pairs."""
    from .submission import render_submission
    from .compare import compare
    names = list(lesson.scenes)
    if only_missing:
        names = [n for n in names if not path(lesson, n).is_file()]
    scenes = [lesson.scene(n) for n in names]
    rendered = render_submission(lesson, lesson.solution_dir, scenes) if scenes else {}
    old = load(lesson)
    done = []
    for name, img in rendered.items():
        if not np.isfinite(img).all():
            raise ValueError(f"solution render of {lesson.id}/{name} has NaN/Inf; not writing it")
        if only_failed and name in old:
            if compare(img, old[name], lesson.tolerance_for(name), with_flip=False).status != "fail":
                done.append((name, "kept (passes)"))
                continue
        if name in old and old[name].shape == img.shape and \
                np.array_equal(old[name], img.astype(np.float16).astype(np.float32)):
            done.append((name, "kept (identical)"))   # the same half floats: no new bytes
            continue
        images.write(path(lesson, name), img, half=True)
        done.append((name, "written"))
    before = meta(lesson)
    m = {**before, "lesson": lesson.id, "solution_sha256": lesson.solution_hash(),
         "renderer": gpu.info(), "format": "OpenEXR half float, linear, top row first"}
    m["scenes"] = {k: v for k, v in m.get("scenes", {}).items() if k in lesson.scenes}
    for name, what in done:
        if what == "written":
            m["scenes"][name] = {"file": path(lesson, name).name,
                                 "size": list(rendered[name].shape[1::-1])}
    if m == before and all(what.startswith("kept") for _, what in done):
        return done                     # nothing new: the files and their date stay as they were
    m["made"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    lesson.reference_dir.mkdir(parents=True, exist_ok=True)
    (lesson.reference_dir / "meta.json").write_text(json.dumps(m, indent=2) + "\n")
    return done
