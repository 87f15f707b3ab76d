"""Image I/O through OpenImageIO: round trips, sRGB against its closed form, clear errors."""
import numpy as np
import pytest

from playground.engine import images


def srgb_closed_form(x):
    x = np.clip(x, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def test_exr_half_round_trip_keeps_top_row_first(tmp_path):
    img = np.random.default_rng(1).uniform(0, 4, (6, 10, 4)).astype(np.float32)
    img[0] = 7.0
    images.write(tmp_path / "a.exr", img)
    back = images.read(tmp_path / "a.exr")
    assert back.shape == img.shape and back.dtype == np.float32
    np.testing.assert_allclose(back, img, rtol=1e-3)     # half float: 11-bit mantissa
    assert (back[0] == 7.0).all()


def test_exr_full_float_and_hdr(tmp_path):
    img = np.random.default_rng(2).uniform(0, 100, (5, 7, 3)).astype(np.float32)
    images.write(tmp_path / "f.exr", img, half=False)
    np.testing.assert_array_equal(images.read(tmp_path / "f.exr"), img)
    images.write(tmp_path / "h.hdr", img)
    back = images.read(tmp_path / "h.hdr")
    # RGBE: one shared exponent, so each channel is exact to 1/128 of the pixel's largest channel
    assert (np.abs(back - img) <= img.max(axis=2, keepdims=True) / 128).all()


def test_png_is_srgb_encoded(tmp_path):
    lin = np.linspace(0, 1, 256, dtype=np.float32).reshape(1, 256, 1).repeat(3, axis=2)
    codes = images.encode_srgb(lin)
    np.testing.assert_allclose(codes[0, :, 0], np.round(srgb_closed_form(lin[0, :, 0]) * 255),
                               atol=1)
    images.write(tmp_path / "p.png", lin)
    import OpenImageIO as oiio
    raw = oiio.ImageBuf(str(tmp_path / "p.png")).get_pixels(oiio.UINT8)
    np.testing.assert_allclose(raw[0, :, 0], np.round(srgb_closed_form(lin[0, :, 0]) * 255), atol=1)
    # and reading decodes back to linear
    np.testing.assert_allclose(images.read(tmp_path / "p.png"), lin, atol=0.006)


def test_png_write_clamps_and_hides_nan(tmp_path):
    img = np.array([[[2.0, -1.0, np.nan]]], dtype=np.float32)
    assert images.encode_srgb(img).tolist() == [[[255, 0, 0]]]


def test_missing_and_malformed_files_are_explained(tmp_path):
    with pytest.raises(images.ImageError, match="no such image file"):
        images.read(tmp_path / "nope.exr")
    bad = tmp_path / "broken.exr"
    bad.write_bytes(b"v/1\x01 this is not an exr file" * 10)
    with pytest.raises(images.ImageError, match="broken.exr"):
        images.read(bad)
    with pytest.raises(images.ImageError, match="unsupported output type"):
        images.write(tmp_path / "x.bmpx", np.zeros((2, 2, 3)))


def test_failed_write_keeps_the_existing_file(tmp_path):
    good = np.ones((4, 4, 3), np.float32)
    target = images.write(tmp_path / "keep.exr", good)
    with pytest.raises(Exception):
        images.write(target, np.zeros((4, 4, 3, 2)))      # impossible shape
    np.testing.assert_array_equal(images.read(target), good)


def test_real_hdr_environment_reads(shared_data):
    env = images.read(shared_data / "royal_esplanade_1k.hdr")
    assert env.shape == (512, 1024, 3) and np.isfinite(env).all()
    np.testing.assert_allclose(env.reshape(-1, 3).mean(axis=0), [2.46, 1.97, 1.20], rtol=0.02)
    assert 300 < env.max() < 400                          # "max 342" in shared/data/README.md


def test_real_dwab_exr_reads(shared_data):
    env = images.read(shared_data / "blender_studiolight_interior.exr")
    # clamped to 32000 before DWAB's lossy compression, which overshoots by a few per cent
    assert env.shape[:2] == (512, 1024) and np.isfinite(env).all() and 30000 < env.max() < 34500


def test_16bit_normal_map_keeps_all_bits(shared_data):
    n = images.read(shared_data / "rosewood_veneer1_nor_gl_1k.png", raw=True)
    assert n.shape == (1024, 1024, 3)
    codes = n * 65535
    np.testing.assert_allclose(codes, np.round(codes), atol=0.02)     # decoded as 16-bit codes
    assert np.abs(n * 255 - np.round(n * 255)).max() > 0.1            # ... finer than 8 bits


@pytest.mark.parametrize("shape,columns", [((146, 518, 3), 100), ((600, 300, 4), 300),
                                           ((20, 40, 3), 80), ((300, 300), 500)])
def test_terminal_preview_fits_any_image(capfd, shape, columns):
    """OpenImageIO's terminal output refuses images over 255 pixels: a check's 518×146 picture
    made `--term` fail. Downscaled by a whole factor, one character cell a pixel."""
    img = np.linspace(0, 1, int(np.prod(shape)), dtype=np.float32).reshape(shape)
    images.show_in_terminal(img, columns=columns)
    rows = [r for r in capfd.readouterr().out.split("\n") if "\x1b[" in r]
    fit = images.fit_for_terminal(img, columns)
    assert fit.shape[1] <= min(columns, 255) and fit.shape[0] <= 255
    assert len(rows) == fit.shape[0] > 0
    assert all(r.count("\x1b[48;2;") == fit.shape[1] for r in rows)
    k = shape[1] // fit.shape[1]
    assert np.allclose(fit[0, 0], img[:k, :k].reshape(-1, *img.shape[2:3]).mean(axis=0)
                       if img.ndim == 3 else img[:k, :k].mean())



def test_identical_pngs_are_kept_byte_for_byte(tmp_path):
    """`playground figures` re-renders tracked PNGs: identical pixels must not rewrite them
    (other encoder settings gave the same picture in different bytes, 17 kB → 24 kB)."""
    img = np.random.default_rng(1).uniform(0, 1, (16, 24, 3)).astype(np.float32)
    path = images.write(tmp_path / "fig.png", img)
    old = path.read_bytes() + b""
    path.write_bytes(old)                          # as committed, possibly by another encoder
    before = path.stat().st_mtime_ns
    images.write(path, img, keep_identical=True)
    assert path.read_bytes() == old and path.stat().st_mtime_ns == before
    changed = img.copy()
    changed[3, 4] = [1.0, 0.0, 0.0]
    images.write(path, changed, keep_identical=True)
    assert path.stat().st_mtime_ns != before or path.read_bytes() != old
    assert np.allclose(images.read(path)[3, 4], [1.0, 0.0, 0.0], atol=1e-3)


def test_replace_if_changed_keeps_the_old_bytes_for_the_same_pixels(tmp_path):
    img = np.random.default_rng(2).uniform(0, 1, (8, 8, 3)).astype(np.float32)
    final = images.write(tmp_path / "fig.png", img)
    old = final.read_bytes()
    new = images.write(tmp_path / "new.png", img)
    new.write_bytes(new.read_bytes() + b"")           # same pixels, written again
    assert images.replace_if_changed(new, final) == final
    assert final.read_bytes() == old and not new.exists()
    other = images.write(tmp_path / "other.png", 1 - img)
    want = images.read(other, raw=True)
    images.replace_if_changed(other, final)
    assert not other.exists() and final.read_bytes() != old
    assert np.array_equal(images.read(final, raw=True), want)


def test_srgb_encode_is_what_openimageio_computes():
    """encode_srgb is the sRGB transfer function in numpy; OpenImageIO's colorconvert is the
    library's own: every code within ±1 over a fine ramp and random colours, alpha untouched."""
    import OpenImageIO as oiio
    rng = np.random.default_rng(5)
    img = np.concatenate([np.linspace(0, 1, 4096, dtype=np.float32).reshape(64, 64, 1).repeat(3, 2),
                          rng.uniform(0, 1, (64, 64, 3)).astype(np.float32)], axis=0)
    rgba = np.concatenate([img, rng.uniform(0, 1, img.shape[:2] + (1,)).astype(np.float32)], 2)
    out = oiio.ImageBufAlgo.colorconvert(oiio.ImageBuf(np.ascontiguousarray(img)), "linear", "sRGB")
    want = np.round(np.clip(np.asarray(out.get_pixels(oiio.FLOAT)).reshape(img.shape), 0, 1) * 255)
    got = images.encode_srgb(rgba)
    assert np.abs(got[..., :3].astype(int) - want.astype(int)).max() <= 1
    assert np.array_equal(got[..., 3], np.round(rgba[..., 3] * 255).astype(np.uint8))


def test_the_colormap_is_openimageios_magma_to_an_eighth_of_an_8_bit_step():
    """colormap looks up OpenImageIO's 'magma', sampled once, rather than running it per
    picture: within 5e-4 of the map itself at every value; NaN and +Inf are the top of the
    scale, values outside [0, 1] clamp."""
    import OpenImageIO as oiio
    v = np.random.default_rng(4).random((64, 96))
    v[0, :6] = [0.0, 1.0, np.nan, np.inf, -3.0, 7.0]
    direct = oiio.ImageBufAlgo.color_map(
        oiio.ImageBuf(np.nan_to_num(np.clip(v, 0, 1), nan=1.0)[..., None].astype(np.float32)),
        0, "magma")
    want = np.asarray(direct.get_pixels(oiio.FLOAT)).reshape(64, 96, 3)
    got = images.colormap(v)
    assert got.shape == (64, 96, 3) and np.abs(got - want).max() < 5e-4
    np.testing.assert_array_equal(got[0, 2], got[0, 1])        # NaN: the top
    np.testing.assert_array_equal(got[0, 3], got[0, 1])        # +Inf too
    np.testing.assert_array_equal(got[0, 4], got[0, 0])        # below 0: 0
    np.testing.assert_array_equal(got[0, 5], got[0, 1])        # above 1: 1


def test_an_uncompressed_float_exr_reads_back_exactly(tmp_path):
    import OpenImageIO as oiio
    img = np.random.default_rng(5).random((9, 7, 4)).astype(np.float32)
    img[2, 3, 1] = np.nan
    p = images.write(tmp_path / "a.exr", img, half=False, compression="none")
    inp = oiio.ImageInput.open(str(p))
    assert inp.spec().get_string_attribute("compression") == "none"
    inp.close()
    np.testing.assert_array_equal(images.read(p), img)       # NaN where it was, bits equal
