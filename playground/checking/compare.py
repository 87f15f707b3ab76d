"""Image comparison with idiff-style thresholds, energy checks, figures, and a diagnosis in words.

Errors are absolute differences of linear radiance, the maximum over R, G, B. A pixel's error after
the neighbourhood tolerance is its distance from the range of the reference values within ``k``
pixels, so edges and gradients that another rasteriser samples up to a pixel away do not fail a
correct image.

The neighbourhood forgives a dimmed narrow feature (a highlight peak 10 % too low still lies
between its neighbours' values), so two energy figures decide too (:func:`energy`): the light in
the image's brightest pixels and in the whole image, each relative to the reference's.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ImageResult:
    status: str                       # "pass", "warn" or "fail"
    figures: dict
    hints: list[str] = field(default_factory=list)
    error: np.ndarray | None = None   # per-pixel error after the neighbourhood tolerance
    flip: np.ndarray | None = None    # FLIP error map in [0, 1], or None if unavailable
    display: tuple | None = None      # (yours, reference) as sRGB in [0, 1], for the pictures


def _planes(img, dtype=np.float64) -> np.ndarray:
    """(H, W, C) -> (min(C, 3), H, W), contiguous. Colour as the leading axis turns every
    reduction over R, G, B into element-wise work on whole planes: numpy reduces a length-3 last
    axis several times slower (a 128² image's max over channels: 0.65 ms against 0.05 ms)."""
    x = np.asarray(img)
    return np.ascontiguousarray(np.moveaxis(x[..., :3], -1, 0), dtype=dtype)


def _single(img) -> bool:
    return np.asarray(img).dtype in (np.float32, np.float16)


def _window(x: np.ndarray, k: int, op) -> np.ndarray:
    """``op`` (np.minimum or np.maximum) over the (2k+1)² window around each pixel of x
    (…, H, W), edges repeated. Separable: along columns, then along rows, 2(2k+1) passes, not
    (2k+1)²."""
    h, w = x.shape[-2:]
    lead = ((0, 0),) * (x.ndim - 2)
    pad = np.pad(x, lead + ((k, k), (0, 0)), mode="edge")
    out = pad[..., :h, :].copy()
    for dy in range(1, 2 * k + 1):
        op(out, pad[..., dy:dy + h, :], out=out)
    pad = np.pad(out, lead + ((0, 0), (k, k)), mode="edge")
    out = pad[..., :w].copy()
    for dx in range(1, 2 * k + 1):
        op(out, pad[..., dx:dx + w], out=out)
    return out


class _Reference:
    """What comparisons need of one reference image, each part made once: a loaded reference
    is read-only and shared by every check of a process, which all ask the same of it (its
    neighbourhood ranges, its brightest pixels): a warm comparison takes 0.4× a cold one. Kept
    in float32 when the image is (references are): the same values as float64, half the memory
    (a whole course's references, planes and ranges: 37 MB)."""

    def __init__(self, img):
        self.image = img
        self._memo: dict = {}

    @functools.cached_property
    def planes(self) -> np.ndarray:
        return _planes(self.image, np.float32 if _single(self.image) else np.float64)

    @functools.cached_property
    def flat(self) -> np.ndarray:
        return self.planes.reshape(self.planes.shape[0], -1)

    @functools.cached_property
    def total(self) -> np.ndarray:
        return self.flat.sum(axis=1, dtype=np.float64)

    def _get(self, key, make):
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def ranges(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self._get(("range", k), lambda: (_window(self.planes, k, np.minimum),
                                               _window(self.planes, k, np.maximum)))

    def peak(self) -> np.ndarray:
        """The brightest channel per pixel (H, W)."""
        return self._get("peak", lambda: self.planes.max(axis=0))  # exact in float32

    def local_peak(self, k: int) -> np.ndarray:
        return self._get(("local_peak", k), lambda: _window(self.peak(), k, np.maximum))

    def display_codes(self) -> np.ndarray:
        """The image as the student sees it (:func:`display_codes`); read-only."""
        def make():
            from ..engine.images import encode_srgb
            out = encode_srgb(np.asarray(self.image)[..., :3])
            out.setflags(write=False)
            return out
        return self._get("display", make)

    def brightest(self, share: float) -> tuple[int, np.ndarray] | None:
        """(N, the per-channel light of the N brightest pixels), N = ``share`` % of the object's
        pixels; None for a black reference."""
        def make():
            covered = int((self.peak() > 0).sum())
            if not covered:
                return None
            n = max(1, int(np.ceil(share / 100 * covered)))
            return n, _brightest_light(self.flat, n)
        return self._get(("brightest", share), make)


def _brightest_light(flat: np.ndarray, n: int) -> np.ndarray:
    """Per channel, the light of the ``n`` pixels brightest by R + G + B (``flat``: (C, pixels)),
    pixels tied with the n-th sharing the places left equally: the figure is the same whichever
    of equal pixels a selection would keep (the algorithm's choice: asked two ways for the same
    top, argpartition kept different pixels, 0.1 % apart in one hint's figure, and numpy's SIMD
    paths may choose otherwise on another CPU or version; shared, the figures are within 0.04 %
    of the old ones on the lessons' references and their mistakes). The n-th value is found
    from the negated values: asked for the top of a mostly black image, numpy's introselect
    took 12× as long (1.2 ms against 0.1 on a 128² render)."""
    lum = flat.sum(axis=0, dtype=np.float64)
    nth = -np.partition(-lum, n - 1)[n - 1]
    above = lum > nth
    light = flat[:, above].sum(axis=1, dtype=np.float64)
    short = n - int(above.sum())
    if short:
        light += short * flat[:, lum == nth].mean(axis=1, dtype=np.float64)
    return light


_REFERENCES: dict = {}   # id -> (read-only image, its _Reference): the references of a process
#                          (their comparison parts and their displays: every check asks the same)


def _reference(img) -> _Reference:
    if isinstance(img, np.ndarray) and not img.flags.writeable:
        hit = _REFERENCES.get(id(img))
        if hit is not None and hit[0] is img:
            return hit[1]
        if len(_REFERENCES) >= 64:
            _REFERENCES.clear()
        _REFERENCES[id(img)] = (img, _Reference(img))
        return _REFERENCES[id(img)][1]
    return _Reference(img)


def _outside(a: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """How far each pixel of the planes ``a`` lies outside [lo, hi], max over channels (H, W)."""
    return np.maximum(np.maximum(lo - a, a - hi), 0.0).max(axis=0)


def neighbourhood_error(actual: np.ndarray, reference: np.ndarray, k: int) -> np.ndarray:
    """Per pixel, how far ``actual`` lies outside the range of reference values in the
    (2k+1)² window around it (max over channels). A rasteriser that samples half a pixel away
    produces values between neighbouring reference values, which this accepts; on flat regions
    the range is a single value and the test is as strict as a plain difference.
    """
    return _outside(_planes(actual), *_reference(reference).ranges(k))


def local_max(x: np.ndarray, k: int) -> np.ndarray:
    """The maximum of a 2D array over the (2k+1)² window around each pixel."""
    return _window(x, k, np.maximum)


CHANNEL_NAMES = ("red", "green", "blue")


def _relative_all(yours: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per-channel relative difference of two (3,) sums. A channel that holds almost no light in
    the reference (under 5 % of the brightest channel's) is measured against 5 % of the brightest
    channel's light, so it cannot blow up."""
    return (yours - ref) / np.maximum(ref, max(0.05 * float(ref.max()), 1e-12))


def _relative(yours: np.ndarray, ref: np.ndarray) -> tuple[float, str | None, int]:
    """(The per-channel relative difference of largest magnitude, the name of its channel if that
    channel alone is off — the others off by less than half as much — else None, its index)."""
    rel = _relative_all(yours, ref)
    c = int(np.argmax(np.abs(rel)))
    others = np.abs(np.delete(rel, c))
    alone = bool(abs(rel[c]) > 0 and (others < 0.5 * abs(rel[c])).all())
    return float(rel[c]), (CHANNEL_NAMES[c] if alone else None), c


def energy(actual: np.ndarray, reference: np.ndarray, share: float = 5.0) -> dict:
    """The energy figures of an image against its reference (empty for a black reference).

    * ``energy_object``: the summed radiance of the whole image. The object is where the
      reference is not black; background pixels count too, so light where the reference has
      none counts against the image.
    * ``energy_highlight``: the summed radiance of each image's own ``N`` brightest pixels
      (ranked by R + G + B; those tied with the N-th share the places left equally),
      ``N`` = ``share`` % of the reference's object pixels. Each image's
      own brightest, not a fixed set of the reference's pixels: a highlight that another
      rasteriser samples half a pixel away keeps its energy, while a fixed region of pixels loses
      up to 1.3 % of it (measured; the README, "How checks decide").

    Each is (Σ yours − Σ reference) / Σ reference, per channel, then the channel of largest
    magnitude: signed, negative where yours holds less light. NaN/Inf pixels count as black.
    """
    a = _planes(actual)
    return _energy(np.where(np.isfinite(a).all(axis=0), a, 0.0), _reference(reference), share)


def _energy(a: np.ndarray, ref: _Reference, share: float) -> dict:
    """:func:`energy` of the finite planes ``a`` against a reference's."""
    top = ref.brightest(share)
    if top is None:
        return {}
    n, hl_r = top
    flat = a.reshape(a.shape[0], -1)
    hl_a, all_a = _brightest_light(flat, n), flat.sum(axis=1, dtype=np.float64)
    all_r = ref.total
    e_hl, c_hl, i_hl = _relative(hl_a, hl_r)
    e_obj, c_obj, _ = _relative(all_a, all_r)
    # the rest of the image, beside its brightest pixels, in the highlight's channel: whether the
    # highlight is off by more than the rest (energy_failures)
    e_rest = float(_relative_all(all_a - hl_a, all_r - hl_r)[i_hl])
    return {"energy_highlight": e_hl, "energy_highlight_channel": c_hl,
            "energy_object": e_obj, "energy_object_channel": c_obj, "energy_rest": e_rest,
            "highlight_pixels": n, "highlight_percent": float(share)}


def _pct(x: float) -> str:
    """A fraction as a percentage for a message: 0.081 -> '8.1 %', 0.0006 -> '0.06 %'."""
    x = abs(x) * 100
    return f"{x:.2g} %" if x < 1 else f"{x:.1f} %"


def energy_failures(e: dict, tol: dict) -> list[str]:
    """What the energy checks say, in numbers: one message per figure over its tolerance
    (``energy_highlight``, ``energy_object``, relative), none when both are within it.

    The highlight's message says "yours is darker (brighter) at the highlight" only where that
    explains the failure: the whole image is within its tolerance, or the highlight is off by at
    least twice as much, relatively, as the rest of the image (``energy_rest``). Otherwise the
    whole image is off and the highlight merely with it, and the numbers stand alone.
    """
    if not e:
        return []
    msgs = []
    th, to = float(tol["energy_highlight"]), float(tol["energy_object"])
    eh, eo = e["energy_highlight"], e["energy_object"]

    def light(x, channel):
        where = f", most of it in the {channel} channel" if channel else ""
        return f"{_pct(x)} {'less' if x < 0 else 'more'} light than the reference's{where}"

    if abs(eh) > th:
        explains = abs(eo) <= to or abs(eh) >= 2 * abs(e.get("energy_rest", eo))
        lead = f"yours is {'darker' if eh < 0 else 'brighter'} at the highlight: " if explains \
            else ""
        msgs.append(f"{lead}the brightest {e['highlight_percent']:g} % of the object "
                    f"({e['highlight_pixels']} pixels) hold "
                    f"{light(eh, e['energy_highlight_channel'])} (tolerance {_pct(th)}).")
    if abs(eo) > to:
        msgs.append(f"the image holds {light(eo, e['energy_object_channel'])} "
                    f"(tolerance {_pct(to)}).")
    return msgs


def display_codes(img) -> np.ndarray:
    """What the student sees, as 8-bit sRGB codes (H, W, 3): clamped, encoded. A read-only image
    (a loaded reference: every check's pictures show it) is encoded once per process; every
    caller gets its own writable array."""
    return _reference(img).display_codes().copy()


def display(img: np.ndarray) -> np.ndarray:
    """:func:`display_codes` as float32 in [0, 1] (FLIP's input)."""
    return display_codes(img).astype(np.float32) / 255


def flip_error(a_display: np.ndarray, r_display: np.ndarray):
    """NVIDIA FLIP (LDR, on the sRGB-encoded images a student sees): (map, mean) or (None, reason)."""
    try:
        import flip_evaluator
    except ImportError as exc:
        return None, f"FLIP unavailable: the flip-evaluator package does not import ({exc})"
    fmap, mean, _ = flip_evaluator.evaluate(r_display, a_display, "LDR", applyMagma=False)
    return np.asarray(fmap)[..., 0], float(mean)


def compare(actual, reference, tol: dict, aux: np.ndarray | None = None,
            with_flip: bool = True) -> ImageResult:
    """Compare two (H, W, >=3) linear images; ``aux`` holds per-pixel (n·l, n·v, coverage), or
    is a function that makes it (called only if the image fails and needs a diagnosis)."""
    sa, sr = np.shape(actual)[:2] + np.shape(actual)[2:3], np.shape(reference)
    sa, sr = sa[:2] + (min(sa[2], 3),), sr[:2] + (min(sr[2], 3),)
    if sa != sr:
        return ImageResult("fail", {"shape": list(sa)}, [
            f"your image is {sa[1]}×{sa[0]} but the reference is "
            f"{sr[1]}×{sr[0]}: render at the scene's [output] size"])
    ref = _reference(reference)
    # a float32 render against a float32 reference is compared in float32: a difference of two
    # float32 values is as exact as any tolerance needs (every figure within 1e-7 of float64's,
    # every status and hint the same on 288 comparisons of the lessons' references, mistakes
    # and NaNs among them), and a cold comparison takes 0.7× the time; sums stay float64
    a = _planes(actual, ref.planes.dtype if _single(actual) else np.float64)
    bad = ~np.isfinite(a).all(axis=0)
    good = ~bad
    a_f = np.where(bad, 0.0, a)
    direct = np.abs(a_f - ref.planes).max(axis=0)
    k = int(tol.get("neighbourhood", 1))
    relative = bool(tol.get("relative", False))
    err = _outside(a_f, *ref.ranges(k))
    if relative:
        # HDR images (a sun of 500 beside a sky of 1): errors relative to the brightest reference
        # value nearby, absolute where the reference is below 1
        err = err / np.maximum(ref.local_peak(k), 1.0)
    # The deciding error and its pixel, over the finite pixels (NaN/Inf ones are counted apart):
    # the printed max, its pixel and the hint's "largest difference" are this one number.
    iy, ix = np.unravel_index(int(np.argmax(np.where(good, err, -np.inf))), err.shape)
    worst = float(err[iy, ix]) if good.any() else float("inf")
    err[bad] = np.inf
    over_fail = float((err > tol["fail"]).mean() * 100)
    over_warn = float((err > tol["warn"]).mean() * 100)
    energy_figs = _energy(a_f, ref, float(tol.get("energy_highlight_percent", 5.0)))
    energy_msgs = energy_failures(energy_figs, tol)
    figures = {
        "mean": float(direct[good].mean(dtype=np.float64)) if good.any() else float("inf"),
        "rms": float(np.sqrt(np.square(direct[good], dtype=np.float64).mean()))
        if good.any() else float("inf"),
        "max": worst,                          # decides: the error after the neighbourhood
        "max_at": [int(ix), int(iy)],
        "max_after_neighbourhood": worst,      # the same number, under its older name
        "max_plain": float(direct[good].max()) if good.any() else float("inf"),
        "neighbourhood": k,
        "relative": relative,
        "percent_over_fail": over_fail,
        "percent_over_warn": over_warn,
        "nonfinite_pixels": int(bad.sum()),
        **energy_figs,
    }
    if bad.any() or over_fail > tol["fail_percent"] or worst > tol["hard_fail"] or energy_msgs:
        status = "fail"
    elif over_warn > tol["warn_percent"]:
        status = "warn"
    else:
        status = "pass"
    hints = []
    if status == "fail":
        r = np.moveaxis(ref.planes, 0, -1).astype(np.float64)
        hints = energy_msgs + diagnose(np.moveaxis(a, 0, -1).astype(np.float64), r,
                                       err.astype(np.float64), tol,
                                       aux() if callable(aux) else aux,
                                       at=(int(ix), int(iy)), energy_figs=energy_figs)
    res = ImageResult(status, figures, hints, err)
    if with_flip:
        attach_flip(res, actual, reference)
    return res


def attach_flip(res: ImageResult, actual, reference) -> ImageResult:
    """Add the FLIP map and mean to a result (they inform, they do not decide)."""
    a = np.nan_to_num(np.asarray(actual, dtype=np.float64)[..., :3], nan=0.0, posinf=0.0,
                      neginf=0.0)
    res.display = (display(a), display(reference))
    res.flip, mean_flip = flip_error(*res.display)
    res.figures["flip_mean"] = mean_flip if res.flip is not None else None
    if res.flip is None:
        res.figures["flip_note"] = mean_flip
    return res


def diagnose(a, r, err, tol, aux=None, at=None, energy_figs=None) -> list[str]:
    """Name the likely kind of mistake from the shape of the error. ``at`` is the pixel of the
    largest (deciding) error, ``energy_figs`` what :func:`energy` measured (both computed here
    when not given)."""
    hints = []
    bad = ~np.isfinite(a).all(axis=2)
    if bad.any():
        y, x = np.argwhere(bad)[0]
        hints.append(f"{int(bad.sum())} pixels are NaN or Inf (first at x={x}, y={y}): look for "
                     "division by zero, normalize() of a zero vector, or pow() of a negative base.")
        a = np.where(bad[..., None], 0.0, a)
    if r.max() > 0.01 and np.abs(a).max() < 1e-4:
        hints.append("your image is black: nothing was shaded (is the output written? is the "
                     "light, the table or the map empty?)")
        return hints
    if (a < -1e-4).any():
        hints.append(f"{int((a < -1e-4).any(axis=2).sum())} pixels are negative: a cosine was used "
                     "without clamping it with max(…, 0).")
    lit = (r.max(axis=2) > 0.05) & (a.max(axis=2) > 0.0) & ~bad
    if lit.sum() > 20:
        ratio = (a[lit].sum(axis=1) / r[lit].sum(axis=1))
        med = float(np.median(ratio))
        spread = float(np.percentile(ratio, 90) - np.percentile(ratio, 10))
        if abs(med - 1) > 0.03 and spread < 0.05 * max(med, 1e-6):
            guess = {1 / np.pi: " (a factor 1/π?)", np.pi: " (a factor π?)", 0.5: " (a factor ½?)",
                     2.0: " (a factor 2?)"}
            near = next((t for v, t in guess.items() if abs(med / v - 1) < 0.02), "")
            hints.append(f"your image is {med:.3f}× the reference nearly everywhere{near}: "
                         "a constant factor is missing or extra.")
    failing = err > tol["fail"]
    if failing.sum() == 0:
        return hints
    regions = {}
    if aux is not None:
        nl, nv, cov = aux[..., 0], aux[..., 1], aux[..., 2] > 0.5
        regions["at the silhouette (n·v < 0.25)"] = cov & (nv < 0.25)
        regions["where the light grazes the surface (|n·l| < 0.2)"] = cov & (np.abs(nl) < 0.2)
        regions["on the side facing away from the light (n·l < 0)"] = cov & (nl < -0.02)
        covered = cov
    else:
        covered = r.max(axis=2) > 0
    lum = r.sum(axis=2)
    if covered.sum() > 20:
        regions["at the highlight (the brightest 5% of the object)"] = covered & (
            lum >= np.percentile(lum[covered], 95))
    n_fail = failing.sum()
    if energy_figs is None:
        energy_figs = energy(a, r, float(tol.get("energy_highlight_percent", 5.0)))
    for label, mask in regions.items():
        area = mask.mean()
        share = (failing & mask).sum() / n_fail
        if mask.any() and share > 0.6 and area < 0.35 and share > 2 * area:
            sign = float((a - r)[failing & mask].sum(axis=1).mean())
            word = "brighter" if sign > 0 else "darker"
            if label.startswith("at the highlight") and energy_figs:
                # "darker at the highlight" only where the highlight's light says so too
                eh = energy_figs["energy_highlight"]
                if abs(eh) <= tol.get("energy_highlight", 0.0):
                    hints.append(f"{share:.0%} of the failing pixels are {label}, yet your "
                                 f"brightest pixels hold as much light as the reference's "
                                 f"({eh:+.2%}): the highlight has the wrong shape or place.")
                    continue
                if eh * sign < 0:
                    hints.append(f"{share:.0%} of the failing pixels are {label}, where yours "
                                 "differs from the reference.")
                    continue
            hints.append(f"{share:.0%} of the failing pixels are {label}, where yours is "
                         f"{word} than the reference.")
    if aux is not None:
        cov_a = a.max(axis=2) > 0
        extra = (cov_a & ~aux[..., 2].astype(bool)).sum()
        if extra > 0.005 * a.shape[0] * a.shape[1]:
            hints.append(f"{int(extra)} pixels are lit outside the object: the geometry or camera "
                         "differs from the scene's.")
    if not hints:
        if at is None:
            at = np.unravel_index(int(np.argmax(np.where(np.isfinite(err), err, -np.inf))),
                                  err.shape)[::-1]
        x, y = at
        hints.append(f"the largest difference is at x={x}, y={y}: yours {np.round(a[y, x], 3)}, "
                     f"reference {np.round(r[y, x], 3)}.")
    return hints
