"""References: made by the code in the repo, reproduced by every solution here, robust to the
differences another rasteriser or driver would make."""
import copy

import numpy as np
import pytest

from playground.checking import checker, compare, lessons, references, submission
from playground.engine import scene

LESSONS = lessons.all_lessons()


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_references_are_current(lesson):
    meta = references.meta(lesson)
    assert meta["solution_sha256"] == lesson.solution_hash(), (
        f"lessons/{lesson.id}/solution changed since its references were made: "
        f"run `playground refs {lesson.id}`")
    assert sorted(meta["scenes"]) == sorted(lesson.scenes)
    for name in lesson.scenes:
        ref = references.load(lesson)[name]
        sc = lesson.scene(name)
        assert ref.shape[:2] == (sc.height, sc.width) and np.isfinite(ref).all()


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_solution_reproduces_references(lesson):
    v = checker.check(lesson, lesson.solution_dir, with_flip=False)
    assert v.passed, [c.messages for c in v.checks if not c.passed]
    assert v.score == v.max_score > 0


def _shifted(lesson, name, offset):
    sc = lesson.scene(name)
    d = copy.deepcopy(sc.to_dict())
    d["camera"]["pixel_offset"] = offset
    return scene.from_dict(d, name, sc.path)


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_another_rasteriser_still_passes(lesson):
    """Half-pixel edge shifts plus 1-LSB (8-bit) noise, as another Mesa or a GPU would give."""
    rng = np.random.default_rng(7)
    scenes = [_shifted(lesson, n, [0.5, -0.5]) for n in lesson.scenes]
    rendered = submission.render_submission(lesson, lesson.solution_dir, scenes)
    refs = references.load(lesson)
    for name, img in rendered.items():
        noisy = img + rng.choice([-1, 0, 1], size=img.shape) / 255.0
        res = compare.compare(noisy, refs[name], lesson.tolerance_for(name), with_flip=False)
        assert res.status != "fail", (name, res.figures)
        # and the same tolerances do fail a visibly different image
        worse = compare.compare(img * 1.15, refs[name], lesson.tolerance_for(name),
                                with_flip=False)
        assert worse.status == "fail", (name, worse.figures)


def test_remaking_references_keeps_identical_files(tmp_path):
    """`playground refs` after a change that renders the same half floats writes no new bytes,
    not even a new date in meta.json (the repository stays lean, `git status` clean); the
    metadata records the solution it was made from, and a changed solution updates it."""
    import shutil
    src = lessons.get("phong-table")
    copy_dir = tmp_path / "phong-table"
    shutil.copytree(src.path, copy_dir, ignore=shutil.ignore_patterns("figures"))
    lesson = lessons.load(copy_dir)
    # made once here first: the committed files' half floats came from another machine's driver,
    # and two drivers need not agree bit for bit (Mesa 25.0 moves a few of phong-table's)
    references.make(lesson)
    before = {p.name: p.read_bytes() for p in lesson.reference_dir.glob("*.exr")}
    meta = lesson.reference_dir / "meta.json"
    made = meta.read_bytes()
    done = dict(references.make(lesson))
    assert set(done.values()) == {"kept (identical)"}, done
    assert {p.name: p.read_bytes() for p in lesson.reference_dir.glob("*.exr")} == before
    assert meta.read_bytes() == made
    assert references.meta(lesson)["solution_sha256"] == lesson.solution_hash()
    with open(lesson.solution_dir / "phong.py", "a") as f:
        f.write("\n# a comment: the same pictures, another solution\n")
    references.make(lesson)
    assert references.meta(lesson)["solution_sha256"] == lesson.solution_hash()
    assert meta.read_bytes() != made
