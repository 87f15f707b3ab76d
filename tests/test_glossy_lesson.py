"""Lesson glossy: realistic student submissions — each wrong one fails with the fitting hint, each
correct one (done differently from the reference solution) passes — and the lesson's claims
against independent truth: closed forms of the prefiltered map of a linear environment, the white
furnace for every method, a single bright texel, n → ∞ and n = 0, the seam, the spherical
harmonics' error and the solution's own error against the brute-force filter.

The submissions live in tests/submissions/glossy/<name>/; each is a correct solution with one
change (the reference solution as the README describes it: the density from phong_lobe(), where
the reference itself saves that pow()).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lesson_helpers import Verdicts, get, submission_tests
from playground.checking import lessons
from playground.checking.mutants import read_correct
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.optics import environment, envmap, mapbuild
from playground.optics import prefilter as pf

SUBMISSIONS = Path(__file__).resolve().parent / "submissions" / "glossy"
DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
LESSON = lessons.get("glossy")
NUMERIC = ("lobe", "sample", "lod", "prefilter", "shade")

# name -> (the check that must fail, a word of its hint); a mistake in the lobe, its samples or
# their level also shows in the maps prefilter() makes with them (the prefilter check)
WRONG = {
    "lobe_unnormalised": ("lobe", "not normalised"),
    "lobe_blinn_normalisation": ("lobe", "Blinn"),
    "lobe_no_clamp": ("lobe", "pow() of a negative base"),
    "sample_exponent_n": ("sample", "u.x^(1/n)"),
    "sample_uniform": ("sample", "uniformly"),
    "sample_half_circle": ("sample", "half the circle"),
    "lod_no_half": ("lod", "log2 of the solid-angle ratio"),
    "lod_inverted": ("lod", "upside down"),
    "lod_no_count": ("lod", "sample count is missing"),
    "lod_unclamped": ("lod", "below 0"),
    "lod_no_solid_angle": ("lod", "leaves out the texel's solid angle"),
    "prefilter_level_zero": ("prefilter", "mip level"),
    "prefilter_not_divided": ("prefilter", "× the reference everywhere"),
    "prefilter_exponent_tenth": ("prefilter", "order of magnitude"),
    "prefilter_not_rotated": ("prefilter", "relative RMS error"),
    "prefilter_2d_blur": ("prefilter", "jumps across its seams"),
    "prefilter_half_vector": ("prefilter", "wrong angle"),
    "shade_transmit_along_r": ("shade", "mirror vector"),
    "shade_weights_swapped": ("shade", "swapped"),
    "shade_additive": ("shade", "not weighted by 1 - F"),
    "shade_eta_not_inverted": ("shade", "1.0 / u_eta"),
    "shade_thin_ignored": ("shade", "u_thin is ignored"),
    "shade_albedo_ignored": ("shade", "u_albedo is ignored"),
    "shade_diffuse_along_r": ("shade", "indexed by the normal"),
}
IMAGE_HINTS = [("shade_weights_swapped", "image: torus_glossy_n50", "light")]
CORRECT = read_correct(SUBMISSIONS)
verdict = Verdicts(LESSON).get

globals().update(submission_tests(LESSON, SUBMISSIONS, verdict, numeric=NUMERIC, wrong=WRONG,
                                  correct=CORRECT, image_hints=IMAGE_HINTS,
                                  starter_hint=("prefilter", "mirror map")))


@pytest.mark.parametrize("name", sorted(WRONG))
def test_wrong_submission_fails_with_fitting_hint(name):
    check_name, keyword = WRONG[name]
    v = verdict(SUBMISSIONS / name)
    c = get(v, check_name)
    assert not v.passed and not c.passed
    assert any(keyword in m for m in c.messages), c.messages
    # one mistake in one place: no other check fails but the maps made with a wrong part
    downstream = {"lobe": {"prefilter"}, "sample": {"prefilter"}, "lod": {"prefilter"}}
    others = [n for n in NUMERIC if n != check_name and not get(v, n).passed]
    assert set(others) <= downstream.get(check_name, set()), others


def test_at_least_twelve_wrong_and_four_correct():
    assert len(WRONG) >= 12 and len(CORRECT) >= 4


# ---- the optics: brute force, pyramid and spherical harmonics against closed forms --------------
def _linear_map(kind, res, a=0.7, b=(0.3, -0.2, 0.45)):
    """L(ω) = a + b·ω per texel centre (no sub-samples: the closed form is about the texels)."""
    d, _ = envmap.texel_dirs(kind, res)
    return np.repeat((a + d @ np.asarray(b))[..., None], 3, -1), a, np.asarray(b)


@pytest.mark.parametrize("n", [0.0, 1.0, 7.0, 60.0])
@pytest.mark.parametrize("kind", ["paraboloid", "cube"])
def test_brute_force_of_a_linear_environment_is_the_closed_form(kind, n):
    """For L(ω) = a + b·ω, P_n(r) = a + b·r (n + 1)/(n + 2) (the lobe's mean cosine): at n = 0
    the hemisphere's mean, at n = 1 E/π. The discrete sums agree within 0.3 % (the texels'
    centres against the exact integral), 0.5 % at n = 0, whose lobe's hard edge cuts texels."""
    src, a, b = _linear_map(kind, 64)
    r = envmap.directions(np.random.default_rng(3).normal(size=(200, 3)))
    got = pf.brute_force(src, n, axis_dirs=r)[:, 0]
    want = a + (r @ b) * (n + 1) / (n + 2)
    assert np.abs(got - want).max() < (5e-3 if n == 0 else 3e-3) * np.abs(want).max()


def test_pyramid_and_sh9_of_a_linear_environment():
    """The pyramid (blocks at their mean direction) and the nine harmonics (exact up to l = 1:
    a linear environment has no l = 2 part) give the same closed form."""
    src, a, b = _linear_map("paraboloid", 64)
    d = pf.output_dirs("paraboloid", 16)
    for n in (1.0, 10.0):
        want = a + (d @ b) * (n + 1) / (n + 2)
        assert np.abs(pf.pyramid(src, n, "paraboloid", 16)[..., 0] - want).max() < 5e-3
    sh = pf.sh9_diffuse(pf.sh9_coefficients(src), d)[..., 0]
    assert np.abs(sh - (a + (d @ b) * 2 / 3)).max() < 2e-3


@pytest.mark.parametrize("method", ["brute", "pyramid", "sh9"])
def test_white_furnace_every_method(method):
    """A constant environment stays constant after filtering, exactly (float64 rounding)."""
    src = np.full((2, 32, 32, 3), 0.8)
    out = {"brute": lambda: pf.brute_force(src, 40, "cube", 8),
           "pyramid": lambda: pf.pyramid(src, 3, "paraboloid", 8),
           "sh9": lambda: pf.sh9_diffuse(pf.sh9_coefficients(src), pf.output_dirs("cube", 8))}[method]()
    assert np.abs(out - 0.8).max() < (1e-12 if method != "sh9" else 2e-6)


def _one_texel(res=64, value=1e4):
    src = np.full((2, res, res, 3), 1e-3)
    src[0, res // 2 - 10, res // 2 + 7] = value           # inside the front half's disk
    return src


def test_a_single_bright_texel_gives_a_lobe():
    """A tiny sun: the brute-force map is non-negative, finite, peaks where the texel's direction
    is and falls off with the angle to it as the lobe does (no ringing)."""
    src = _one_texel()
    res, n = 64, 50.0
    out = pf.brute_force(src, n, "paraboloid", 32)[..., 0]
    assert np.isfinite(out).all() and out.min() >= 0
    d_sun = envmap.texel_dirs("paraboloid", res)[0][0, res // 2 - 10, res // 2 + 7]
    dirs = pf.output_dirs("paraboloid", 32)
    c = dirs @ d_sun
    near = c > np.cos(np.radians(30))
    order = np.argsort(-c[near])                        # closer to the sun: never darker
    vals = out[near][order]
    assert vals[0] == out.max() and np.all(np.diff(vals) <= 1e-9 * vals[0] + 0.02 * vals[0])


def test_large_exponent_approaches_the_mirror_map():
    """n → ∞: P_n at the source's texel centres tends to the texels themselves."""
    src = mapbuild.build("paraboloid", environment.default_environment, 32)
    d, inside = envmap.texel_dirs("paraboloid", 32)
    full = envmap.texels_inside("paraboloid", 32)
    got = pf.brute_force(src, 1e6, axis_dirs=d[full])
    assert np.abs(got - src[full]).max() < 1e-6 * src.max()


# ---- the GPU solution against the brute force ----------------------------------------------------
def _solution():
    return Context(LESSON, LESSON.solution_dir, StudentRun(), [])


def test_solution_white_furnace_and_single_texel_on_the_gpu():
    """On the GPU too: a constant map stays constant (float32), and a single bright texel gives
    a finite, non-negative lobe that peaks at the texel's direction and has the brute force's
    shape (within 5 % of its peak: the texel is spread over its mip level's footprint)."""
    passes = LESSON.module("passes")
    passes.set_source("constant", np.full((2, 64, 64, 3), 0.8))
    for kind in ("paraboloid", "cube"):
        m = passes.prefiltered(_solution(), 30.0, kind, 16, 64, "constant", 64)
        assert np.abs(m - 0.8).max() < 1e-5
    src = _one_texel()
    passes.set_source("one texel", src)
    m = passes.prefiltered(_solution(), 50.0, "paraboloid", 32, 1024, "one texel", 64)[..., 0]
    ref = pf.brute_force(src, 50.0, "paraboloid", 32)[..., 0]
    assert np.isfinite(m).all() and m.min() >= 0
    assert np.unravel_index(m.argmax(), m.shape) == np.unravel_index(ref.argmax(), ref.shape)
    assert np.abs(m - ref).max() < 0.05 * ref.max()


@pytest.mark.skipif(not (DATA / "quarry_01_1k.hdr").is_file(), reason="../shared/data is absent")
def test_a_real_tiny_sun():
    """quarry_01's sun (a few texels of radiance in the tens of thousands): the solution's map
    from it stays finite and non-negative, and within 4 % (relative RMS; measured 3.2 %) of the
    brute force: the hardest case for filtered importance sampling, a source smaller than a
    sample's footprint."""
    from playground.engine import images
    env = environment.latlong_env(images.load_latlong(DATA / "quarry_01_1k.hdr", "playground"))
    src = mapbuild.build("paraboloid", env, 128, samples=2)
    passes = LESSON.module("passes")
    passes.set_source("quarry", src)
    m = passes.prefiltered(_solution(), 60.0, "paraboloid", 32, 1024, "quarry", 128)
    ref = pf.brute_force(src, 60.0, "paraboloid", 32)
    assert np.isfinite(m).all() and m.min() >= 0
    err = LESSON.module("checks").map_errors(m.astype(float), ref, "paraboloid")
    assert err["rms"] < 0.04, err


def test_solution_error_against_brute_force_and_seam():
    """The figures checks.MAP_TOL is set from: the solution's maps of the checker's probe are
    1-2.5 % (relative RMS) from the brute-force filter, their seam no worse than its."""
    checks, truth, passes = (LESSON.module(m) for m in ("checks", "truth", "passes"))
    for kind, res, n in checks.MAP_PROBES:
        got = passes.prefiltered(_solution(), n, kind, res, checks.MAP_SAMPLES, checks.MAP_ENV,
                                 checks.MAP_SOURCE_RES)
        err = checks.map_errors(got.astype(float), truth.prefiltered_truth(
            checks.MAP_ENV, checks.MAP_SOURCE_RES, n, kind, res), kind)
        assert err["rms"] < 0.025 and abs(err["seam"]) < 0.003, (kind, n, err)


def test_the_2d_blur_jumps_at_the_seam():
    checks, passes = LESSON.module("checks"), LESSON.module("passes")
    ctx = Context(LESSON, SUBMISSIONS / "prefilter_2d_blur", StudentRun(), [])
    mine = passes.prefiltered(_solution(), 7.0, "paraboloid", 32, 1024, "default", 128)
    blur = passes.prefiltered(ctx, 7.0, "paraboloid", 32, 1024, "default", 128)
    assert checks.seam_jump(blur, "paraboloid") > 4 * checks.seam_jump(mine, "paraboloid")


@pytest.mark.skipif(not DATA.is_dir(), reason="../shared/data is absent")
def test_sh9_error_on_real_environments():
    """Ramamoorthi and Hanrahan state an average error under 3 % for irradiance from nine
    coefficients. Measured (mean relative error per texel of E/π, 2 × 32² against the brute
    force from a 2 × 64² source): venice_sunset 1.6 %, but 6.2 % under royal_esplanade's sun and
    14 % under quarry_01's, whose small bright sun puts much of the light above l = 2."""
    from playground.engine import images
    want = {"venice_sunset_1k.hdr": (0.0, 0.03), "royal_esplanade_1k.hdr": (0.04, 0.09),
            "quarry_01_1k.hdr": (0.1, 0.2)}
    x = 2 * (np.arange(32) + 0.5) / 32 - 1
    disk = np.hypot(x[None], x[:, None]) < 1
    for name, (lo, hi) in want.items():
        env = environment.latlong_env(images.load_latlong(DATA / name, "playground"))
        src = mapbuild.build("paraboloid", env, 64, samples=2)
        b = pf.brute_force(src, 1, "paraboloid", 32)
        e = pf.sh9_diffuse(pf.sh9_coefficients(src), pf.output_dirs("paraboloid", 32))
        assert lo <= float((np.abs(e - b) / b)[:, disk].mean()) <= hi, name


def test_only_the_lobes_a_scene_uses_are_filtered():
    passes = LESSON.module("passes")
    assert set(passes.lobes(LESSON.scene("torus_glossy_n50"))) == {"reflection", "diffuse"}
    assert set(passes.lobes(LESSON.scene("plate_transmission"))) == {"reflection", "transmission"}


def test_brute_force_is_cached_on_disk(tmp_path, monkeypatch):
    from playground.engine import cache
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path))
    calls = []
    key = {"source": "x", "exponent": 3.0}
    a = cache.cached("t", key, lambda: calls.append(1) or np.arange(4.0))
    cache._MEMORY.clear()
    b = cache.cached("t", key, lambda: calls.append(1) or np.zeros(4))
    assert calls == [1] and np.array_equal(a, b) and len(list(tmp_path.rglob("*.npy"))) == 1


def test_the_disk_cache_keeps_a_bounded_number_of_files(tmp_path, monkeypatch):
    """Over ON_DISK files a namespace lets go of the least recently written, down to three
    quarters of it, so that the next stores need not read every file's time."""
    import os
    from playground.engine import cache
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path))
    monkeypatch.setattr(cache, "ON_DISK", 8)
    name = {i: f"{cache.digest({'i': i})}.npy" for i in range(10)}
    for i in range(8):
        cache.cached("many", {"i": i}, lambda: np.zeros(2))
        os.utime(tmp_path / "many" / name[i], (1000 + i, 1000 + i))   # written in this order
    assert len(list((tmp_path / "many").glob("*.npy"))) == 8
    cache.cached("many", {"i": 8}, lambda: np.zeros(2))
    assert sorted(p.name for p in (tmp_path / "many").glob("*.npy")) == \
        sorted(name[i] for i in range(3, 9))
    cache.cached("many", {"i": 9}, lambda: np.zeros(2))
    assert len(list((tmp_path / "many").glob("*.npy"))) == 7


def test_an_unwritable_cache_folder_still_computes(tmp_path, monkeypatch):
    """As in the grader's sandbox: the folder cannot be made (here: a file is in its way, which
    stops root too), so the array is computed and returned, nothing raised."""
    from playground.engine import cache
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("PLAYGROUND_CACHE", str(tmp_path / "file" / "sub"))
    cache._MEMORY.clear()
    assert cache.cached("x", {"k": 1}, lambda: np.ones(3)).sum() == 3
    assert (tmp_path / "file").is_file()


def test_a_compile_error_names_the_students_file_and_line(tmp_path):
    """A typo in prefilter(): every check that compiles glossy.frag fails, naming the file and
    the student's own line (not the lesson's assembled source), and nothing raises."""
    from lesson_helpers import copy_solution, edit, run_check
    folder = copy_solution(LESSON, tmp_path)
    line = edit(folder / "glossy.frag", "return sum / float(u_samples);", "return sum / floot(u_samples);")
    v = run_check(LESSON, folder)
    msgs = "\n".join(m for c in v.checks for m in c.messages)
    assert "glossy.frag" in msgs and f"{line}" in msgs and "Traceback" not in msgs


def test_a_changed_signature_is_named(tmp_path):
    from lesson_helpers import copy_solution, edit, messages, run_check
    folder = copy_solution(LESSON, tmp_path)
    edit(folder / "glossy.frag", "vec3 prefilter(vec3 r, float n)", "vec3 prefilter(vec3 r)")
    msg = messages(run_check(LESSON, folder), "prefilter")
    assert "must define `vec3 prefilter(vec3 r, float n)`" in msg and "yours is" in msg


def test_a_missing_file_fails_every_check_with_one_reason(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    from lesson_helpers import run_check
    v = run_check(LESSON, folder)
    assert v.score == 0 and any("glossy.frag" in m for c in v.checks for m in c.messages)
