"""The glossy lesson's fast method at the lobe's size (``bench.lobe_sized``, the one that meets
the speed target of ``playground bench glossy``) and its parts: the side and sample rule, the
cubic resampling, the lobe sharpened for the bilinear lookups' blur, the texels past the guard
band left unfiltered. Against closed forms and the float64 brute force."""
from __future__ import annotations

import numpy as np
import pytest

from playground.checking import lessons
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.optics import prefilter as pf

LESSON = lessons.get("glossy")


def _solution():
    return Context(LESSON, LESSON.solution_dir, StudentRun(), [])


def _texel_xy(res):
    x = 2 * (np.arange(res) + 0.5) / res - 1
    return np.meshgrid(x, x)


def test_resample_keeps_constants_and_quadratics():
    """Catmull–Rom weights sum to 1 (a constant stays exactly constant, edges included) and
    reproduce quadratics of the texel coordinates away from the edges; overshoot below 0 is
    clipped; anything but a paraboloid map is refused."""
    c = pf.resample(np.full((2, 12, 12, 3), 0.7), 40)
    assert c.shape == (2, 40, 40, 3) and np.abs(c - 0.7).max() < 1e-14
    f = lambda x, y: 1 + 0.3 * x + 0.2 * y * y - 0.1 * x * y          # noqa: E731
    lo, hi = 16, 64
    out = pf.resample(np.stack([f(*_texel_xy(lo))] * 2)[..., None], hi)[0, ..., 0]
    inner = slice(hi * 2 // lo, hi - hi * 2 // lo)                      # two coarse texels in
    assert np.abs(out - f(*_texel_xy(hi)))[inner, inner].max() < 1e-12
    spike = np.zeros((2, 8, 8, 1))
    spike[0, 4, 4] = 1.0
    assert pf.resample(spike, 32).min() == 0.0                          # the cubics dip below 0
    with pytest.raises(ValueError, match="paraboloid map"):
        pf.resample(np.zeros((6, 8, 8, 3)), 16)


@pytest.mark.parametrize("res", [64, 128, 256])
def test_the_lobe_sized_rule(res):
    """The side is the smallest multiple of 8 (16 … res) with at most 1/2.25 of the lobe's rms
    angle a texel; the samples a power of two, more where the side shrank, at most 1024; a
    narrower lobe never gets a smaller map."""
    last = 0
    for n in (0.0, 1.0, 3.0, 10.0, 50.0, 200.0, 1000.0, 1e5):
        side, k = pf.sized(n, res)
        assert 16 <= side <= res and (side % 8 == 0 or side == res) and side >= last
        width = pf.lobe_width(n)
        assert side == res or 4 / side <= width / 2.25 < 4 / (side - 8) or side == 16
        assert k & (k - 1) == 0 and 256 <= k <= 1024 and (k > 256) == (side * 2 <= res)
        last = side


def test_lobe_sized_white_furnace():
    """A constant environment stays constant through the sharpened lobe and the resampling."""
    LESSON.module("passes").set_source("constant", np.full((2, 64, 64, 3), 0.8))
    for n in (1.0, 50.0):
        m = LESSON.module("bench").lobe_sized(_solution(), n, 64, "constant", 64)
        assert m.shape == (2, 64, 64, 3)
        x, y = _texel_xy(64)
        inside = np.hypot(x, y) < 1
        assert np.abs(m[:, inside] - 0.8).max() < 1e-5, n


@pytest.mark.parametrize("n", [10.0, 200.0])
def test_lobe_sized_against_the_brute_force(n):
    """The method the bench times, at 2 × 128² from the scenes' source: within 1 % relative RMS
    of the float64 brute force (measured 0.38 % and 0.75 %) on every 4th row and column inside
    the rim, finite and non-negative everywhere."""
    m = LESSON.module("bench").lobe_sized(_solution(), n, 128, "soft_sun", 128)
    assert np.isfinite(m).all() and m.min() >= 0
    x, y = _texel_xy(128)
    pick = np.zeros((2, 128, 128), bool)
    pick[:, ::4, ::4] = (np.hypot(x, y) < 1)[::4, ::4]
    src = LESSON.module("truth").source_map("soft_sun", 128).astype(np.float64)
    ref = pf.brute_force(src, n, axis_dirs=pf.output_dirs("paraboloid", 128)[pick])
    d = m[pick] - ref
    assert np.sqrt(np.mean(d ** 2) / np.mean(ref ** 2)) < 0.01


def test_sharpening_removes_the_lookups_blur():
    """Bilinear lookups blur the source by a tent of one texel: with many samples the plain
    estimate converges to a map 2 % from the brute force's (the blur, not noise; 2 × 64², n = 100,
    2048 samples), the sharpened lobe's to a tenth of that (measured 0.22 %)."""
    passes, truth = LESSON.module("passes"), LESSON.module("truth")
    src = truth.source_map("soft_sun", 64).astype(np.float64)
    x, y = _texel_xy(64)
    inside = np.broadcast_to(np.hypot(x, y) < 1, (2, 64, 64))
    ref = pf.brute_force(src, 100.0, axis_dirs=pf.output_dirs("paraboloid", 64)[inside])
    err = {}
    for sharpen in (False, True):
        pipe = passes.prefilter_pipeline(_solution(), sharpen=sharpen)
        m = passes._prefilter_pass(pipe, passes._source_bindings("soft_sun", 64), 100.0,
                                   "paraboloid", 64, 2048, 64)
        d = m[inside] - ref
        err[sharpen] = float(np.sqrt(np.mean(d ** 2) / np.mean(ref ** 2)))
    assert err[False] > 0.01 and err[True] < 0.4 * err[False], err


def test_texels_past_the_guard_band_are_left_unfiltered():
    """A paraboloid map's texels more than three texels past the rim are 0 (no lookup reaches
    them), every texel nearer is filtered; a cube map has no such texels."""
    passes = LESSON.module("passes")
    passes.set_source("constant", np.full((2, 64, 64, 3), 0.8))
    m = passes.prefiltered(_solution(), 30.0, "paraboloid", 32, 64, "constant", 64)
    rho = np.hypot(*_texel_xy(32))
    assert (m[:, rho > 1 + 6 / 32] == 0).all() and (rho > 1 + 6 / 32).any()
    assert np.abs(m[:, rho <= 1 + 6 / 32] - 0.8).max() < 1e-5
    cube = passes.prefiltered(_solution(), 30.0, "cube", 8, 64, "constant", 64)
    assert np.abs(cube - 0.8).max() < 1e-5
