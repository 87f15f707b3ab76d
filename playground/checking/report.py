"""Pictures for the student: yours | reference | error map | FLIP, labelled, as one PNG."""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..engine import images
from ..engine.images import codes, colormap


@functools.lru_cache(maxsize=64)        # the same few labels on every picture of a check
def _label(width: int, text: str) -> np.ndarray:
    import OpenImageIO as oiio
    buf = oiio.ImageBuf(oiio.ImageSpec(width, 18, 3, oiio.FLOAT))
    oiio.ImageBufAlgo.render_text(buf, 3, 14, text, 12)
    label = np.asarray(buf.get_pixels(oiio.FLOAT)).reshape(18, width, 3)
    label.setflags(write=False)
    return label


@functools.lru_cache(maxsize=64)
def _label_codes(width: int, text: str) -> np.ndarray:
    label = codes(_label(width, text))
    label.setflags(write=False)
    return label


def side_by_side(panels: list[tuple[str, np.ndarray]], gap: int = 2) -> np.ndarray:
    """Display-referred panels (H, W, 3) with a label above each, in one image: floats in
    [0, 1], or 8-bit codes when every panel is (the check's pictures: 8× less to copy than
    float64, and nothing left to round when the PNG is written)."""
    as_codes = all(img.dtype == np.uint8 for _, img in panels)
    label, grey = (_label_codes, 128) if as_codes else (_label, 0.5)
    cols = []
    for text, img in panels:
        cols.append(np.concatenate([label(img.shape[1], text), img[..., :3]], axis=0))
        cols.append(np.full((cols[-1].shape[0], gap, 3), grey, dtype=cols[-1].dtype))
    return np.concatenate(cols[:-1], axis=1)


def colour_bar(height: int, top: str, bottom: str = "0", width: int = 12) -> np.ndarray:
    """A vertical scale for a colour-mapped panel: the colormap from 1 (top) to 0, with the
    values at its ends written beside it; display-referred (height, width + 44, 3)."""
    ramp = colormap(np.repeat(np.linspace(1.0, 0.0, height)[:, None], width, axis=1))
    text = np.zeros((height, 44, 3))
    top_label, bottom_label = _label(44, top), _label(44, bottom)
    text[:18] = top_label
    text[height - 18:] = bottom_label
    return np.concatenate([ramp[..., :3], text], axis=1)


@functools.lru_cache(maxsize=16)        # one scale per tolerance and height: a check's few
def _error_bar_codes(height: int, top: str) -> np.ndarray:
    """The error panel's right part as codes: a grey gap of 2, then the :func:`colour_bar`."""
    bar = codes(np.concatenate([np.full((height, 2, 3), 0.5), colour_bar(height, top)], 1))
    bar.setflags(write=False)
    return bar


def write_compare(out_dir: Path, name: str, img, ref, result, tol) -> dict:
    """Write ``<name>.png`` (yours | reference | error | FLIP) and ``<name>_yours.exr``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    scale = 2 * tol["fail"]
    from .compare import display_codes
    if result.display is not None:
        yours, reference = (codes(d) for d in result.display)
    else:
        yours, reference = display_codes(np.nan_to_num(img)), display_codes(ref)
    error = codes(colormap(result.error / scale)[..., :3])
    panels = [("yours", yours), ("reference", reference),
              ("error", np.concatenate([error, _error_bar_codes(error.shape[0], f"{scale:g}")],
                                       1))]
    if result.flip is not None:
        panels.append(("FLIP", codes(colormap(result.flip))))
    pic = images.write(out_dir / f"{name}.png", side_by_side(panels), encoded=True)
    # float, NaN visible; uncompressed: zip was 1.2 ms of the 6 each scene's pictures take,
    # for 0.1 MB of an ignored folder
    exr = images.write(out_dir / f"{name}_yours.exr", img, half=False, compression="none")
    return {"compare": str(pic), "yours": str(exr)}
