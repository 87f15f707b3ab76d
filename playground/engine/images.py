"""Image I/O, all through OpenImageIO. Arrays are float32 (H, W, C), top row first, linear radiance.

sRGB appears only at the edge: 8-bit files are encoded on write and decoded on read (unless
``raw=True``, for data such as normal maps).
"""
from __future__ import annotations

import ctypes
import functools
import sys
from pathlib import Path

import numpy as np


class ImageError(ValueError):
    """An image that cannot be read or written; the message names the file and the fix."""


def _oiio():
    import OpenImageIO as oiio
    return oiio


def read(path, raw: bool = False) -> np.ndarray:
    oiio = _oiio()
    path = Path(path)
    if not path.is_file():
        raise ImageError(f"{path}: no such image file. Check the path, or re-create references "
                         "with `playground refs`.")
    buf = oiio.ImageBuf(str(path))
    if buf.has_error or not buf.initialized:
        raise ImageError(f"{path}: OpenImageIO cannot read it ({buf.geterror().strip() or 'unknown format'}). "
                         "Save it as EXR, HDR or PNG.")
    spec = buf.spec()
    integer = spec.format.basetype not in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)
    cs = spec.get_string_attribute("oiio:ColorSpace", "").lower()
    if integer and not raw and ("srgb" in cs or cs == ""):
        buf = oiio.ImageBufAlgo.colorconvert(buf, "sRGB", "linear")
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise ImageError(f"{path}: pixel data is corrupt or truncated ({buf.geterror().strip()}).")
    px = np.asarray(px, dtype=np.float32)
    return px.reshape(spec.height, spec.width, spec.nchannels)


def load_latlong(path, convention: str = "playground") -> np.ndarray:
    """A lat-long environment file (EXR, HDR, PNG …) as float32 (H, W, 3) linear radiance: read
    here (ImageError if it cannot be), validated by
    :func:`playground.optics.environment.latlong_image` (EnvironmentMapError if it is no usable
    environment: wrong aspect or channels, NaN/Inf, clearly negative radiance), and turned from
    the ``convention`` of the renderer it was made for into this project's
    (:data:`playground.optics.environment.LATLONG_CONVENTIONS`)."""
    from ..optics.environment import latlong_image, to_playground
    return to_playground(latlong_image(read(path), path), convention)


COLORMAP_SAMPLES = 4096


def colormap(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] -> display RGB with OpenImageIO's perceptual 'magma' map: its colours at
    :data:`COLORMAP_SAMPLES` even steps, made once, the nearest looked up per pixel (within
    5e-4 of the map at the value itself, an eighth of an 8-bit step; through an ImageBuf per
    picture the map had been 1.3 ms of each of a check's pictures, 0.5 ms now)."""
    v = np.clip(np.nan_to_num(np.asarray(values, dtype=np.float64), nan=1.0, posinf=1.0), 0, 1)
    return _magma()[np.rint(v * (COLORMAP_SAMPLES - 1)).astype(np.intp)]


@functools.lru_cache(maxsize=1)
def _magma() -> np.ndarray:
    oiio = _oiio()
    ramp = np.linspace(0.0, 1.0, COLORMAP_SAMPLES, dtype=np.float32)[None, :, None]
    out = oiio.ImageBufAlgo.color_map(oiio.ImageBuf(ramp), 0, "magma")
    lut = np.asarray(out.get_pixels(oiio.FLOAT), dtype=np.float64).reshape(-1, 3)
    lut.setflags(write=False)
    return lut


def encode_srgb(linear) -> np.ndarray:
    """Linear radiance -> 8-bit sRGB code values (uint8), clamped to [0, 1] first: the sRGB
    transfer function (IEC 61966-2-1) in numpy, per pixel, which is what OpenImageIO's
    colorconvert("linear", "sRGB") computes (tests/test_images.py holds them to ±1 code) at
    about half its cost (it goes through an ImageBuf both ways)."""
    a = np.clip(np.nan_to_num(np.asarray(linear, dtype=np.float32), nan=0.0), 0.0, 1.0)
    if a.ndim == 2:
        a = a[:, :, None]
    colour = a if a.shape[2] not in (2, 4) else a[..., :a.shape[2] - 1]
    if a.shape[2] == 2:                              # grey + alpha: OIIO left these alone
        colour = a[..., :0]
    enc = np.where(colour <= 0.0031308, 12.92 * colour,
                   1.055 * np.power(colour, 1 / 2.4, dtype=np.float32) - 0.055)
    px = np.concatenate([enc, a[..., enc.shape[2]:]], axis=2)   # alpha stays linear
    return codes(px)


def codes(display) -> np.ndarray:
    """Display values in [0, 1] -> 8-bit codes (uint8), clamped and rounded, as a PNG stores
    them."""
    return np.round(np.clip(display, 0, 1) * 255).astype(np.uint8)


def write(path, image, half: bool = True, encoded: bool = False,
          keep_identical: bool = False, compression: str = "zip") -> Path:
    """Write by extension: .exr (half float unless half=False; ``compression`` zip, or none,
    rle … as OpenEXR names them), .hdr (float), .png (8-bit sRGB).

    ``encoded=True`` writes a PNG's values as display code values in [0, 1] without sRGB encoding
    (for pictures that are already display-referred, such as colour-mapped error maps), or as
    8-bit codes as they are when the array is uint8.

    The file is written next to its final name and renamed, so a failed write never destroys an
    existing file. ``keep_identical``: an existing PNG whose pixels equal the new ones is left as
    it is (its bytes too), so re-rendering tracked figures changes no file that did not change.
    """
    oiio = _oiio()
    path = Path(path)
    ext = path.suffix.lower()
    as_codes = encoded and ext == ".png" and np.asarray(image).dtype == np.uint8
    a = np.asarray(image, dtype=np.uint8 if as_codes else np.float32)
    if a.ndim == 2:
        a = a[:, :, None]
    if ext == ".png":
        # Slides want opaque pictures; renders are already black where alpha is 0.
        rgb = a[..., :3] if a.shape[2] >= 3 else a
        data = (np.ascontiguousarray(rgb) if as_codes else codes(rgb) if encoded
                else encode_srgb(rgb))
        fmt = oiio.UINT8
    elif ext in (".exr", ".hdr"):
        data = np.ascontiguousarray(a if ext == ".exr" else a[..., :3])
        fmt = oiio.HALF if (half and ext == ".exr") else oiio.FLOAT
    else:
        raise ImageError(f"{path}: unsupported output type {ext!r}; use .exr, .hdr or .png")
    if keep_identical and ext == ".png" and path.is_file():
        try:
            old = read(path, raw=True)
        except ImageError:
            old = None
        if old is not None and old.shape[:2] == data.shape[:2] and \
                np.array_equal(np.round(old[..., :data.shape[2]] * 255).astype(np.uint8), data):
            return path
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    spec = oiio.ImageSpec(data.shape[1], data.shape[0], data.shape[2], fmt)
    if ext == ".exr":
        spec.attribute("compression", compression)
    if ext == ".png":
        # no "oiio:ColorSpace" = "sRGB": naming it makes OpenImageIO 3 load its colour
        # configuration, 45 ms a process (a tenth of a check), and adds nothing: it writes an
        # 8-bit PNG's sRGB chunk by default, and a PNG without one is sRGB to every reader
        spec.attribute("png:compressionLevel", 1)    # pictures for people: speed over bytes
        spec.attribute("png:filter", 16)     # "sub" alone: half the time of choosing per row,
        #                                      the same bytes within 5 % on the check's pictures
    out = oiio.ImageOutput.create(str(tmp))
    if out is None or not out.open(str(tmp), spec):
        raise ImageError(f"{path}: cannot write ({oiio.geterror().strip()}). Check that the folder "
                         "is writable.")
    ok = out.write_image(data)
    out.close()
    if not ok:
        tmp.unlink(missing_ok=True)
        raise ImageError(f"{path}: writing failed ({out.geterror().strip()}).")
    tmp.replace(path)
    return path


def replace_if_changed(new, path) -> Path:
    """Move the freshly written image ``new`` to ``path`` unless ``path`` already holds the same
    pixels (then ``new`` is removed and ``path`` keeps its bytes): figures made by other tools
    (matplotlib) change no tracked file that did not change."""
    new, path = Path(new), Path(path)
    if path.is_file():
        try:
            same = np.array_equal(read(path, raw=True), read(new, raw=True))
        except ImageError:
            same = False
        if same:
            new.unlink()
            return path
    new.replace(path)
    return path


TERMINAL_MAX = 255                # OpenImageIO's terminal output refuses larger images


def fit_for_terminal(image, columns: int | None = None) -> np.ndarray:
    """The image box-filtered down by a whole factor until it is at most ``columns`` (default:
    the terminal's width) and TERMINAL_MAX pixels wide and TERMINAL_MAX high: one character a
    pixel."""
    import shutil
    a = np.asarray(image, dtype=np.float32)
    if a.ndim == 2:
        a = a[:, :, None]
    width = min(TERMINAL_MAX, columns or shutil.get_terminal_size((120, 40)).columns)
    k = max(1, -(-a.shape[1] // max(1, width)), -(-a.shape[0] // TERMINAL_MAX))
    if k == 1:
        return a
    h, w = a.shape[0] // k * k, a.shape[1] // k * k
    return a[:h, :w].reshape(h // k, k, w // k, k, a.shape[2]).mean(axis=(1, 3))


def show_in_terminal(image, columns: int | None = None) -> None:
    """Print an image to the terminal with OpenImageIO's 'term' output (24-bit colour blocks),
    downscaled to fit (see :func:`fit_for_terminal`)."""
    oiio = _oiio()
    a = fit_for_terminal(image, columns)
    rgb = np.repeat(a, 3, axis=2) if a.shape[2] == 1 else a[..., :3]
    data = np.ascontiguousarray(encode_srgb(rgb))
    spec = oiio.ImageSpec(data.shape[1], data.shape[0], 3, oiio.UINT8)
    spec.attribute("term:method", "24bit-space")
    out = oiio.ImageOutput.create("term")
    if out is None:
        raise ImageError("terminal preview unavailable "
                         f"({oiio.geterror().strip() or 'no term output in this OpenImageIO'})")
    sys.stdout.flush()                    # what Python printed first comes first
    if not out.open("out.term", spec):
        raise ImageError(f"terminal preview unavailable ({out.geterror().strip() or 'refused'})")
    out.write_image(data)
    out.close()
    # OpenImageIO writes through C++'s std::cout, which shares C's stdout buffer: flush it now,
    # or a piped preview comes out whenever the buffer fills — late, or cut off at exit
    ctypes.CDLL(None).fflush(None)
