"""The image comparison: idiff-style thresholds, the neighbourhood tolerance, and the hints."""
import numpy as np
import pytest

from playground.checking.compare import compare, neighbourhood_error
from playground.checking.lessons import DEFAULT_TOLERANCE as TOL


def disc(h=64, w=64, r=20, cx=32.0, cy=32.0, value=0.6):
    y, x = np.mgrid[0:h, 0:w] + 0.5
    img = np.zeros((h, w, 3))
    inside = (x - cx) ** 2 + (y - cy) ** 2 < r * r
    img[inside] = value * (1 - ((x - cx) ** 2 + (y - cy) ** 2)[inside] / (r * r) * 0.5)[:, None]
    return img


def test_identical_passes_with_zero_error():
    a = disc()
    res = compare(a, a, TOL, with_flip=False)
    assert res.status == "pass" and res.figures["max"] == 0 and res.figures["rms"] == 0


def test_one_pixel_edge_shift_is_absorbed_but_not_without_neighbourhood():
    a, b = disc(cx=32.0), disc(cx=33.0)
    assert compare(a, b, TOL, with_flip=False).status == "pass"
    strict = dict(TOL, neighbourhood=0, fail_percent=0.1)
    assert compare(a, b, strict, with_flip=False).status == "fail"


def test_neighbourhood_error_is_distance_from_window_range():
    r = np.zeros((5, 5, 1))
    r[2, 3] = 1.0
    a = np.zeros((5, 5, 1))
    a[2, 2] = 0.4                    # between its neighbours 0 and 1: accepted
    a[0, 0] = 0.3                    # all neighbours 0: an error of 0.3
    err = neighbourhood_error(a, r, 1)
    assert err[2, 2] == 0.0 and abs(err[0, 0] - 0.3) < 1e-12
    assert neighbourhood_error(a, r, 0)[2, 2] == 0.4


def test_thresholds_warn_and_hard_fail():
    a = disc()
    warn = a + 0.015 * (a > 0)                  # above warn (0.01), below fail (0.02)
    assert compare(warn, a, TOL, with_flip=False).status == "warn"
    spike = a.copy()
    spike[30, 30] += 0.5                        # one pixel over hard_fail
    res = compare(spike, a, TOL, with_flip=False)
    assert res.status == "fail" and res.figures["max_at"] == [30, 30]


def test_nan_fails_and_is_named():
    a = disc()
    bad = a.copy()
    bad[10, 12] = np.nan
    res = compare(bad, a, TOL, with_flip=False)
    assert res.status == "fail" and res.figures["nonfinite_pixels"] == 1
    assert any("NaN" in h and "x=12, y=10" in h for h in res.hints)


def test_constant_factor_hint():
    a = disc()
    res = compare(a / np.pi, a, TOL, with_flip=False)
    assert res.status == "fail"
    assert any("0.318×" in h and "1/π" in h for h in res.hints)


def test_black_image_hint():
    res = compare(np.zeros((64, 64, 3)), disc(), TOL, with_flip=False)
    assert any("black" in h for h in res.hints)


def test_silhouette_hint_from_aux():
    ref = disc()
    y, x = np.mgrid[0:64, 0:64] + 0.5
    rr = np.sqrt((x - 32) ** 2 + (y - 32) ** 2) / 20
    aux = np.zeros((64, 64, 4))
    aux[..., 1] = np.clip(1 - rr, 0, 1)                       # a synthetic n·v falling to the rim
    aux[..., 0] = 0.5
    aux[..., 2] = rr < 1
    bad = ref.copy()
    bad[(rr < 1) & (aux[..., 1] < 0.2)] *= 1.5
    res = compare(bad, ref, TOL, aux, with_flip=False)
    assert res.status == "fail" and any("silhouette" in h for h in res.hints)


def test_flip_figure_is_reported():
    a = disc()
    res = compare(a * 0.5, a, TOL)
    assert res.figures["flip_mean"] > 0.01 and res.flip.shape == (64, 64)
    assert compare(a, a, TOL).figures["flip_mean"] == 0


def test_relative_tolerance_for_hdr_images():
    """relative = true: an error is measured against the brightest reference value nearby, so a
    sun of 500 that is 4 % off passes (it fails absolute thresholds), while the same 0.05 error
    on a dim sky still fails."""
    ref = np.full((32, 32, 3), 0.8)
    ref[10:12, 10:12] = 500.0
    tol = dict(TOL, hard_fail=0.5)
    sunny = ref.copy()
    sunny[10:12, 10:12] *= 1.04
    assert compare(sunny, ref, tol, with_flip=False).status == "fail"
    assert compare(sunny, ref, dict(tol, relative=True), with_flip=False).status == "pass"
    dim = ref + 0.05
    assert compare(dim, ref, dict(tol, relative=True), with_flip=False).status == "fail"


# --- figures that agree (issue #11) ---------------------------------------------------------------

def test_printed_max_is_the_deciding_error_at_the_hinted_pixel():
    """A silhouette a pixel away has the largest plain difference but is forgiven; the max printed
    is the error after the neighbourhood, and the hint's "largest difference" names its pixel."""
    ref = disc()
    a = disc(cx=33.0)                      # the edge one pixel away: large plain differences
    a[40, 20] += 0.1                       # inside the disc: the deciding error
    res = compare(a, ref, dict(TOL, hard_fail=0.05), with_flip=False)
    f = res.figures
    assert res.status == "fail"
    assert f["max_plain"] > f["max"]                   # the edge, forgiven
    assert f["max"] == f["max_after_neighbourhood"] == pytest.approx(float(res.error.max()))
    assert f["max_at"] == [20, 40] and res.error[40, 20] == f["max"]
    hint = next(h for h in res.hints if "largest difference" in h)
    assert "x=20, y=40" in hint, res.hints


def test_nan_pixels_are_counted_and_the_figures_stay_finite():
    a = disc()
    bad = a.copy()
    bad[10, 12] = np.nan
    bad[11, 12] = np.inf
    bad[30, 30] += 0.1
    res = compare(bad, a, TOL, with_flip=False)
    f = res.figures
    assert res.status == "fail" and f["nonfinite_pixels"] == 2
    assert np.isfinite([f["rms"], f["mean"], f["max"], f["max_plain"]]).all()
    assert f["max_plain"] == pytest.approx(0.1) and f["max_at"] == [30, 30]
    assert f["max"] == res.error[30, 30] > 0.09        # less what the neighbours' range forgives
    assert f["rms"] == pytest.approx(np.sqrt(0.01 / (64 * 64 - 2)))


def test_verdict_line_labels_the_deciding_max():
    from playground.cli import _fmt_figures
    a = disc()
    line = _fmt_figures(compare(a, a, TOL, with_flip=False).figures)
    assert "max (3×3) 0.0000 @" in line and "light: highlight +0.00% image +0.00%" in line
    line = _fmt_figures(compare(a, a, dict(TOL, neighbourhood=2, relative=True),
                                with_flip=False).figures)
    assert "max (5×5, rel.)" in line


def test_the_error_panel_has_a_colour_bar_with_its_scale():
    """The check's picture: the error map's colours read against a bar from 0 (bottom) to the
    scale (top), both ends labelled, beside the error panel."""
    from playground.checking.report import colour_bar
    from playground.engine.images import colormap
    bar = colour_bar(100, "0.04")
    assert bar.shape == (100, 12 + 44, 3) and np.isfinite(bar).all()
    ramp = bar[:, :12].mean(axis=(1, 2))
    assert ramp[0] > ramp[50] > ramp[-1]                                # bright at the top
    assert np.allclose(bar[0, 0], colormap(np.ones((1, 1)))[0, 0], atol=1e-3)
    assert bar[:18, 12:].max() > 0.5 and bar[-18:, 12:].max() > 0.5     # both ends labelled
    assert bar[30:70, 12:].max() == 0                                   # nothing between


def test_a_references_display_is_encoded_once_and_handed_out_as_a_copy():
    """compare.display keeps a read-only image's (a loaded reference's) sRGB display for the
    process: the same values as encoding it afresh, and every caller gets its own writable
    array, so one caller's change never reaches the next picture."""
    from playground.checking import compare as cmp
    ref = np.random.default_rng(3).random((8, 8, 4)).astype(np.float32)
    ref.setflags(write=False)
    first = cmp.display(ref)
    assert id(ref) in cmp._REFERENCES and first.flags.writeable
    first[:] = 0.0
    again = cmp.display(ref)
    np.testing.assert_array_equal(again, cmp.display(ref.copy()))
    assert again.max() > 0 and again is not cmp.display(ref)
    writable = ref.copy()
    cmp.display(writable)
    assert id(writable) not in cmp._REFERENCES          # a student's render is never kept


def test_a_references_comparison_parts_are_made_once_and_change_nothing():
    """compare keeps what it needs of a read-only reference (its neighbourhood ranges, its
    brightest pixels) for the process: every figure, hint and error map is the same as against
    a writable copy, which is never kept; the neighbourhood error is the brute-force distance
    from each (2k+1)² window's range, in float64."""
    from playground.checking import compare as cmp
    rng = np.random.default_rng(5)
    ref = (disc(h=40, w=48, value=3.0)[..., [0, 0, 0]] * [1.0, 0.7, 0.4]).astype(np.float32)
    ref = np.concatenate([ref, np.ones(ref.shape[:2] + (1,), np.float32)], axis=2)
    ref.setflags(write=False)
    for tol in (TOL, dict(TOL, neighbourhood=2, relative=True)):
        for yours in (ref * 0.93, np.roll(ref, 1, axis=1),
                      ref + rng.normal(0, 0.02, ref.shape).astype(np.float32)):
            kept, fresh = compare(yours, ref, tol, with_flip=False), \
                compare(yours, ref.copy(), tol, with_flip=False)
            assert id(ref) in cmp._REFERENCES
            assert kept.status == fresh.status and kept.hints == fresh.hints
            assert kept.figures == fresh.figures
            np.testing.assert_array_equal(kept.error, fresh.error)
    assert not any(v[0].flags.writeable for v in cmp._REFERENCES.values())  # no render kept
    a, r, k = rng.random((9, 11, 3)), rng.random((9, 11, 3)), 2
    brute = np.zeros((9, 11))
    for y in range(9):
        for x in range(11):
            win = r[max(y - k, 0):y + k + 1, max(x - k, 0):x + k + 1].reshape(-1, 3)
            brute[y, x] = np.maximum(np.maximum(win.min(0) - a[y, x], a[y, x] - win.max(0)),
                                     0).max()
    np.testing.assert_allclose(neighbourhood_error(a, r, k), brute, rtol=0, atol=1e-15)


def test_a_float32_render_is_compared_in_float32_with_float64s_verdicts_and_figures():
    """A float32 render against a float32 reference is compared in float32 (its error map is),
    and says what the same render held in float64 says: status and hints equal, every figure
    within 1e-6 relative, on a pass, a dimmed highlight, a shift, noise and NaN pixels."""
    rng = np.random.default_rng(8)
    ref = (disc(h=40, w=48, value=3.0)[..., [0, 0, 0]] * [1.0, 0.7, 0.4]).astype(np.float32)
    ref = np.concatenate([ref, np.ones(ref.shape[:2] + (1,), np.float32)], axis=2)
    ref.setflags(write=False)
    nan = ref.copy()
    nan[3, 4, 1] = np.nan
    for tol in (TOL, dict(TOL, neighbourhood=2, relative=True)):
        for yours in (ref + np.float32(1e-4), ref * np.float32(0.93), np.roll(ref, 1, axis=1),
                      ref + rng.normal(0, 0.02, ref.shape).astype(np.float32), nan):
            single = compare(yours, ref, tol, with_flip=False)
            double = compare(yours.astype(np.float64), ref, tol, with_flip=False)
            assert single.error.dtype == np.float32 and double.error.dtype == np.float64
            assert (single.status, single.hints) == (double.status, double.hints)
            assert single.figures.keys() == double.figures.keys()
            for key, v in double.figures.items():
                if isinstance(v, float) and np.isfinite(v):
                    assert single.figures[key] == pytest.approx(v, rel=1e-6, abs=1e-9), key
                else:
                    assert single.figures[key] == v, key


def test_a_picture_made_of_codes_is_the_picture_made_of_floats(tmp_path):
    """The check's pictures are put together as 8-bit codes: the same pixels as composing the
    display floats and rounding at the end, and written to PNG as they are."""
    from playground.checking.report import side_by_side
    from playground.engine.images import codes
    from playground.engine import images
    rng = np.random.default_rng(9)
    panels = [("yours", rng.random((20, 16, 3))), ("error", rng.random((20, 24, 3)) * 1.2 - 0.1)]
    as_floats = side_by_side(panels)
    as_codes = side_by_side([(t, codes(p)) for t, p in panels])
    assert as_codes.dtype == np.uint8
    np.testing.assert_array_equal(as_codes, codes(as_floats))
    a = images.write(tmp_path / "a.png", as_codes, encoded=True)
    b = images.write(tmp_path / "b.png", as_floats, encoded=True)
    np.testing.assert_array_equal(images.read(a, raw=True), images.read(b, raw=True))
