"""The energy checks of the image comparison: the light of the brightest pixels and of the whole
image decide too, with tolerances measured from shifted re-renders; and the untouched starter of
every lesson fails every check."""
import re

import numpy as np
import pytest

from playground.checking import checker, lessons, mutants, references, submission
from playground.checking.compare import compare, energy
from playground.checking.lessons import DEFAULT_TOLERANCE

LESSONS = lessons.all_lessons()
TOL = dict(DEFAULT_TOLERANCE, energy_highlight=0.005, energy_object=0.005)


def sphere(h=64, w=64, r=24.0, peak=(40.0, 24.0), n=30, colour=(0.5, 0.3, 0.2), shift=0.0,
           flat=False):
    """A shaded disc with a narrow white highlight: diffuse (constant if ``flat``) + specular (a
    cos^n-like bump), sampled ``shift`` pixels to the right."""
    y, x = np.mgrid[0:h, 0:w] + 0.5
    x = x - shift
    d2 = (x - w / 2) ** 2 + (y - h / 2) ** 2
    inside = d2 < r * r
    img = np.zeros((h, w, 3))
    diffuse = (np.ones_like(d2) if flat else np.clip(1 - d2 / (r * r), 0, 1))[..., None] \
        * np.array(colour)
    spec = np.exp(-((x - peak[0]) ** 2 + (y - peak[1]) ** 2) * n / (r * r))[..., None]
    img[inside] = (diffuse + spec)[inside]
    return img


def dim_highlight(img, factor, share=5.0):
    out = img.copy()
    lum = img.sum(axis=2)
    cov = lum > 0
    out[lum >= np.percentile(lum[cov], 100 - share)] *= factor
    return out


def test_a_dimmed_narrow_highlight_fails_on_energy_alone():
    ref = sphere()
    dimmed = dim_highlight(ref, 0.92)
    loose = dict(TOL, energy_highlight=1.0, energy_object=1.0)   # the per-pixel checks alone
    assert compare(dimmed, ref, loose, with_flip=False).status != "fail"
    res = compare(dimmed, ref, TOL, with_flip=False)
    assert res.status == "fail"
    assert res.figures["energy_highlight"] == pytest.approx(-0.08, abs=0.005)
    msg = res.hints[0]
    assert msg.startswith("yours is darker at the highlight: the brightest 5 % of the object")
    assert re.search(r"\(\d+ pixels\) hold [78]\.\d % less light than the reference's "
                     r"\(tolerance 0\.5 %\)\.$", msg), msg


def test_a_brighter_image_says_more_light():
    ref = sphere()
    res = compare(dim_highlight(ref, 1.05), ref, TOL, with_flip=False)
    assert res.status == "fail" and res.figures["energy_highlight"] > 0.04
    assert "brighter at the highlight" in res.hints[0] and "more light" in res.hints[0]


def test_a_uniformly_dark_image_is_not_blamed_on_the_highlight():
    """All 10 % dark: the highlight is off only with the whole image, so its message is numbers
    without "at the highlight", and the constant factor is named."""
    ref = sphere()
    res = compare(ref * 0.9, ref, TOL, with_flip=False)
    assert res.status == "fail"
    assert not any("at the highlight" in h for h in res.hints), res.hints
    assert any("the image holds 10.0 % less light" in h for h in res.hints), res.hints
    assert any("0.900×" in h for h in res.hints), res.hints


def test_a_misshapen_highlight_is_not_called_darker():
    """The highlight's light, in the wrong places: the failing pixels are all at the highlight, but
    its pixels hold the reference's light, so the hint says the shape is wrong, not that it is dark.
    (A highlight moved by a few pixels is not called darker either.)"""
    ref = sphere(n=60, flat=True)
    lum = ref.sum(axis=2)
    region = lum >= np.percentile(lum[lum > 0], 95)
    scrambled = ref.copy()
    scrambled[region] = ref[region][np.random.default_rng(3).permutation(int(region.sum()))]
    res = compare(scrambled, ref, TOL, with_flip=False)
    assert res.status == "fail" and abs(res.figures["energy_highlight"]) < 1e-12
    assert any("are at the highlight" in h and "wrong shape or place" in h for h in res.hints), \
        res.hints
    assert not any("darker" in h or "brighter" in h for h in res.hints), res.hints
    moved = compare(sphere(n=60, peak=(37.0, 27.0), flat=True), ref, TOL, with_flip=False)
    assert moved.status == "fail" and not any("darker" in h for h in moved.hints), moved.hints


def test_one_channel_off_is_named():
    ref = sphere()
    bad = ref.copy()
    bad[..., 2] *= 0.9
    res = compare(bad, ref, TOL, with_flip=False)
    assert res.status == "fail"
    assert res.figures["energy_object_channel"] == "blue"
    assert any("most of it in the blue channel" in h for h in res.hints), res.hints


def test_energy_figures():
    ref = sphere()
    e = energy(ref, ref)
    assert e["energy_highlight"] == 0 and e["energy_object"] == 0
    assert e["highlight_pixels"] == int(np.ceil(0.05 * (ref.max(axis=2) > 0).sum()))
    assert energy(ref, np.zeros_like(ref)) == {}              # a black reference: nothing to say
    # the highlight is each image's own brightest pixels: sampled half a pixel away, it keeps
    # its energy
    moved = sphere(shift=0.5)
    assert abs(energy(moved, ref)["energy_highlight"]) < 0.005
    # NaN/Inf pixels count as black (the image fails on them anyway)
    nan = ref.copy()
    nan[24, 40] = np.nan
    assert np.isfinite(energy(nan, ref)["energy_highlight"])


def test_pixels_tied_with_the_last_highlight_place_share_it_whatever_their_order():
    """The highlight is the N brightest pixels by R + G + B; pixels tied with the N-th share
    the places left equally, so the figure is the same whichever order the pixels come in (a
    selection algorithm keeps arbitrary ones of equal pixels): here 40 of equal R + G + B but
    their light split differently between red and blue, for 15 places."""
    from playground.checking.compare import _brightest_light
    rng = np.random.default_rng(3)
    split = rng.random(40)
    tied = np.stack([split, np.zeros(40), 1 - split])           # R + G + B = 1 each
    flat = np.concatenate([np.full((3, 10), 2.0), tied, np.full((3, 150), 0.1)], axis=1)
    want = 10 * np.full(3, 2.0) + 15 * tied.mean(axis=1)
    for _ in range(5):
        got = _brightest_light(flat[:, rng.permutation(flat.shape[1])], 25)
        np.testing.assert_allclose(got, want, rtol=1e-12)
    np.testing.assert_allclose(_brightest_light(flat, 5), 5 * np.full(3, 2.0), rtol=1e-12)
    img = np.moveaxis(flat, 0, -1).reshape(10, 20, 3)
    assert energy(img[::-1], img[::-1])["energy_highlight"] == 0.0
    assert abs(energy(img[:, ::-1].copy(), img)["energy_highlight"]) < 1e-12   # mirrored


def test_identical_image_passes_with_zero_energy_figures():
    ref = sphere()
    res = compare(ref, ref, TOL, with_flip=False)
    assert res.status == "pass"
    assert res.figures["energy_highlight"] == 0 == res.figures["energy_object"]


# --- the lessons' tolerances ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def measured():
    return {lesson.id: mutants.measure_energy(lesson) for lesson in LESSONS}


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_energy_tolerances_cover_shifted_solutions(lesson, measured):
    """Every scene's energy tolerance holds the solution re-rendered half a pixel away (with and
    without 1-LSB noise) with room to spare: at least 1.5× its deviation."""
    for name, m in measured[lesson.id].items():
        assert m["tolerance_highlight"] >= 1.5 * m["measured_highlight"], (name, m)
        assert m["tolerance_object"] >= 1.5 * m["measured_object"], (name, m)


def test_rule():
    assert mutants.rule(0.0) == mutants.FLOOR
    assert mutants.rule(0.0021) == 0.007           # 3 × 0.21 % = 0.63 %, up to 0.7 %
    assert mutants.rule(0.1) == 0.3


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_the_escapes_are_caught(lesson):
    """What the per-pixel checks forgave (issue #11): a highlight 4 % too dim fails every scene
    without a sun; a sun clamped to a tenth of its radiance fails most scenes with one (half a
    pixel of shift moves a sun's sampled energy by up to a fifth, so not every scene can see it)."""
    refs = references.load(lesson)
    imgs = submission.render_submission(lesson, lesson.solution_dir,
                                        [lesson.scene(n) for n in lesson.scenes])
    sunny = caught = 0
    for name, img in imgs.items():
        tol = lesson.tolerance_for(name)
        sun = float(refs[name][..., :3].max())
        if sun > 10:
            sunny += 1
            clamped = img.copy()
            clamped[..., :3] = np.minimum(img[..., :3], sun / 10)
            caught += compare(clamped, refs[name], tol, with_flip=False).status == "fail"
        else:
            res = compare(dim_highlight(img[..., :3], 0.96), refs[name], tol, with_flip=False)
            assert res.status == "fail", (name, res.figures)
    assert caught >= sunny / 2, (caught, sunny)


# --- the starter ----------------------------------------------------------------------------------

@pytest.mark.parametrize("lesson", LESSONS, ids=lambda l: l.id)
def test_starter_fails_every_check(lesson):
    v = checker.check(lesson, lesson.path / "starter", out_dir=None, with_flip=False)
    passing = [(c.name, c.status, c.figures.get("energy_highlight")) for c in v.checks
               if c.passed]
    assert not passing, passing
    assert v.score == 0
