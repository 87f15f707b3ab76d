"""Realistic envmaps submissions: each wrong one fails with the fitting hint, each correct one
(done differently from the reference solution) passes.

The submissions live in tests/submissions/envmaps/<name>/; each is the reference solution with one
change in one file.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from lesson_helpers import Verdicts, get, submission_tests
from playground.checking import lessons
from playground.checking.mutants import read_correct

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
    "maps_via_playground": {"sphere_map": "does not allow", "cube_map": "does not allow",
                            "paraboloid_map": "does not allow"},
    # the rim: texels the rim cuts and those past it (a sphere map's are checked on their own)
    "maps_sphere_rim_black": {"sphere_map": "past the rim your sphere map is black"},
    "maps_paraboloid_rim_clamped": {"paraboloid_map": "repeats the rim's direction"},
    # inputs only the probes vary: the sample count, the size, an odd size
    "maps_cube_samples_fixed": {"cube_map": "use the samples argument"},
    "maps_sphere_res_fixed": {"sphere_map": "must have shape (40, 40, 3)"},
    "maps_paraboloid_odd_res": {"paraboloid_map": "right for maps.paraboloid_map("
                                                  "default_environment, 64, 2)"},
    # one face, one channel order, one matrix transposed
    "maps_cube_one_face": {"cube_map": "face −Y (face 3) is upside down"},
    "maps_paraboloid_bgr": {"paraboloid_map": "reverse order (B, G, R)"},
    "maps_sphere_transposed_view": {"sphere_map": "inverse of eye_to_world"},
    # the front half's denominator (the hint once named the back half's), r_z − 1
    "shader_paraboloid_front": {"lookup": "the front half (r_z ≥ 0) needs 1 + r_z"},
    "shader_sphere_minus": {"lookup": "uses r_z − 1"},
}

# (submission, image check, a word of its hint): what the picture comparison says on its own
IMAGE_HINTS = [
    ("maps_no_guard", "image: paraboloid_seam", "largest difference"),
    ("shader_reflect_sign", "image: mirror_cube", "largest difference"),
]

# the correct-but-different submissions: tests/submissions/<lesson>/CORRECT, which
# `playground mutants` reads too
CORRECT = read_correct(SUBMISSIONS)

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


def test_subtle_mistakes_fail_their_map_check_only():
    """Mistakes confined to the rim, one sample count or one size pass every image (too small to
    see, or a size no scene uses): only the map check, with its probes and rim texels, sees them."""
    for name in ("maps_sphere_rim_black", "maps_cube_samples_fixed", "maps_paraboloid_odd_res",
                 "maps_paraboloid_rim_clamped"):
        v = verdict(SUBMISSIONS / name)
        assert all(c.passed for c in v.checks if c.name.startswith("image")), \
            (name, [c.name for c in v.checks if not c.passed])


def test_hint_names_a_mistake_only_when_it_explains_the_output(tmp_path):
    """The front half wrong in a way no model has: the numbers, with where the error lies (the
    front half), not the back half's model (1 − r_z), which fits half the inputs only."""
    import shutil
    from lesson_helpers import checker, messages
    sub = tmp_path / "front_mirrored"
    shutil.copytree(LESSON.solution_dir, sub)
    frag = sub / "lookup.frag"
    frag.write_text(frag.read_text().replace(
        "    return vec3(0.5 * r.xy / (1.0 + abs(r.z)) + 0.5, back);",
        "    vec2 st = 0.5 * r.xy / (1.0 + abs(r.z)) + 0.5;\n"
        "    if (back < 0.5) st.x = 1.0 - st.x;\n    return vec3(st, back);"))
    msg = messages(checker.check(LESSON, sub, out_dir=None, with_flip=False), "lookup")
    assert "all of them with r_z ≥ 0 (the front half)" in msg, msg
    assert "1 − r_z" not in msg and "back half" not in msg, msg


def test_probes_vary_every_input_of_the_builders():
    """Every value a builder reads takes, in some call, a value no scene gives it: sizes that
    differ between the kinds, from the scenes' and from 64 and 256 (odd ones too), 3 × 3
    sub-samples, the probes' environment and a sphere-map view no scene has; and each probe tells
    the sample count the scenes use from its own."""
    calls, truth = LESSON.module("calls"), LESSON.module("truth")
    scenes = [calls.map_spec(LESSON.scene(n)) for n in LESSON.scenes]
    probes = calls.probes_for([LESSON.scene(n) for n in LESSON.scenes])
    specs = [calls.map_spec(p) for p in probes]
    assert sorted(s["kind"] for s in specs) == ["cube", "paraboloid", "sphere"]
    res = [s["res"] for s in specs]
    assert len(set(res)) == 3 and not set(res) & ({s["res"] for s in scenes} | {64, 128, 256})
    assert any(r % 2 for r in res)
    assert all(s["samples"] not in {sc["samples"] for sc in scenes} for s in specs)
    assert all(s["environment"] == "probe" for s in specs)
    sphere = next(p for p in probes if calls.map_spec(p)["kind"] == "sphere")
    views = [calls.eye_to_world(LESSON.scene(n)) for n in LESSON.scenes]
    e2w = calls.eye_to_world(sphere)
    assert all(np.abs(e2w - v).max() > 0.5 for v in views + [np.eye(3)])
    assert np.abs(e2w - e2w.T).max() > 0.5                  # its transpose is another view
    check = LESSON.module("checks")
    for p in probes:
        assert check.map_score(truth.truth(p, samples=2), truth.truth(p)) > 5, p
        assert check.map_score(truth.truth(p, environment="default"), truth.truth(p)) > 5, p
