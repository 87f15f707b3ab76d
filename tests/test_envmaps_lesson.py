"""Realistic envmaps submissions: each wrong one fails with the fitting hint, each correct one
(done differently from the reference solution) passes.

The submissions live in tests/submissions/envmaps/<name>/; each is the reference solution with one
change in one file.
"""
from __future__ import annotations

from pathlib import Path

from lesson_helpers import Verdicts, get, submission_tests
from playground.checking import lessons

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "envmaps"
LESSON = lessons.get("envmaps")
NUMERIC = ("sphere_map", "cube_map", "paraboloid_map", "lookup")

# name -> {check that must fail: a word of its hint}
WRONG = {
    "shader_back_mirrored": {"lookup": "mirrors the back half"},
    "shader_rz_sign_flipped": {"lookup": "sign convention is flipped"},
    "shader_one_plus_rz": {"lookup": "divides by 1 + r_z for both halves"},
    "shader_reflect_sign": {"lookup": "the direction behind the surface"},
    "shader_reflect_args": {"lookup": "mirrors n about v"},
    "shader_sphere_singular": {"lookup": "singular point"},
    "maps_back_mirrored": {"paraboloid_map": "back half is mirrored"},
    "maps_no_guard": {"paraboloid_map": "guard band"},
    "maps_nearest": {"sphere_map": "nearest-neighbour", "cube_map": "nearest-neighbour",
                     "paraboloid_map": "nearest-neighbour"},
    "maps_cube_face_order": {"cube_map": "GL's is +X, −X, +Y, −Y, +Z, −Z"},
    "maps_cube_upside_down": {"cube_map": "upside down"},
    "maps_sphere_world_view": {"sphere_map": "not for the scene's view"},
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("maps_no_guard", "image: paraboloid_seam", "largest difference"),
    ("shader_reflect_sign", "image: mirror_cube", "largest difference"),
]

CORRECT = ["glsl_alternatives", "maps_via_playground", "maps_loops_float32"]

verdict = Verdicts(LESSON).get

globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS,
                                  starter_hint=("lookup", "expected")))


def test_each_wrong_submission_fails_exactly_its_checks():
    """The hint is the fitting one, and the other numeric checks still pass: a mistake in the
    lookup shader does not blame the maps, and the other way round."""
    for name, expected in WRONG.items():
        v = verdict(SUBMISSIONS / name)
        for check, keyword in expected.items():
            c = get(v, check)
            assert not c.passed, (name, check)
            assert any(keyword in m for m in c.messages), (name, c.messages)
        for check in set(NUMERIC) - set(expected):
            assert get(v, check).passed, (name, check, get(v, check).messages)


def test_wrong_maps_fail_the_scenes_that_use_them():
    """Every scene whose map a wrong builder makes fails its image check; the others pass."""
    kinds = {"maps_back_mirrored": "paraboloid", "maps_cube_face_order": "cube",
             "maps_cube_upside_down": "cube", "maps_sphere_world_view": "sphere"}
    calls = LESSON.module("calls")
    for name, kind in kinds.items():
        v = verdict(SUBMISSIONS / name)
        for scene in LESSON.scenes:
            uses = calls.map_spec(LESSON.scene(scene))["kind"] == kind
            assert get(v, f"image: {scene}").passed != uses, (name, scene)


def test_no_guard_band_shows_at_the_seam():
    """A map without guard band fails the magnified seam, the scene made to show it (elsewhere
    the dark ring is a pixel wide, below the image tolerance, and the map check names it)."""
    v = verdict(SUBMISSIONS / "maps_no_guard")
    assert not get(v, "image: paraboloid_seam").passed
    assert get(v, "image: cube_edge").passed
