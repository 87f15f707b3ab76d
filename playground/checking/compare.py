"""Image comparison with idiff-style thresholds, figures, and a diagnosis in words.

Errors are absolute differences of linear radiance, the maximum over R, G, B. A pixel's error after
the neighbourhood tolerance is its distance from the range of the reference values within ``k``
pixels, so edges and gradients that another rasteriser samples up to a pixel away do not fail a
correct image.
"""
from __future__ import annotations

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


def _window(x: np.ndarray, k: int, op) -> np.ndarray:
    """``op`` (np.minimum or np.maximum) over the (2k+1)² window around each pixel of x (H, W, …),
    edges repeated. Separable: along rows, then along columns, 2(2k+1) passes, not (2k+1)²."""
    h, w = x.shape[:2]
    pad = np.pad(x, ((k, k), (0, 0)) + ((0, 0),) * (x.ndim - 2), mode="edge")
    out = pad[:h].copy()
    for dy in range(1, 2 * k + 1):
        op(out, pad[dy:dy + h], out=out)
    pad = np.pad(out, ((0, 0), (k, k)) + ((0, 0),) * (x.ndim - 2), mode="edge")
    out = pad[:, :w].copy()
    for dx in range(1, 2 * k + 1):
        op(out, pad[:, dx:dx + w], out=out)
    return out


def neighbourhood_error(actual: np.ndarray, reference: np.ndarray, k: int) -> np.ndarray:
    """Per pixel, how far ``actual`` lies outside the range of reference values in the
    (2k+1)² window around it (max over channels). A rasteriser that samples half a pixel away
    produces values between neighbouring reference values, which this accepts; on flat regions
    the range is a single value and the test is as strict as a plain difference.
    """
    lo, hi = _window(reference, k, np.minimum), _window(reference, k, np.maximum)
    return np.maximum(np.maximum(lo - actual, actual - hi), 0.0).max(axis=2)


def local_max(x: np.ndarray, k: int) -> np.ndarray:
    """The maximum of a 2D array over the (2k+1)² window around each pixel."""
    return _window(x, k, np.maximum)


def display(img: np.ndarray) -> np.ndarray:
    """What the student sees: sRGB-encoded, clamped, as float32 in [0, 1]."""
    from ..engine.images import encode_srgb
    return encode_srgb(img[..., :3]).astype(np.float32) / 255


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
    a = np.asarray(actual, dtype=np.float64)[..., :3]
    r = np.asarray(reference, dtype=np.float64)[..., :3]
    if a.shape != r.shape:
        return ImageResult("fail", {"shape": list(a.shape)}, [
            f"your image is {a.shape[1]}×{a.shape[0]} but the reference is "
            f"{r.shape[1]}×{r.shape[0]}: render at the scene's [output] size"])
    bad = ~np.isfinite(a).all(axis=2)
    a_f = np.where(bad[..., None], 0.0, a)
    direct = np.abs(a_f - r).max(axis=2)
    k = int(tol.get("neighbourhood", 1))
    err = neighbourhood_error(a_f, r, k)
    if tol.get("relative", False):
        # HDR images (a sun of 500 beside a sky of 1): errors relative to the brightest reference
        # value nearby, absolute where the reference is below 1
        err = err / np.maximum(local_max(r.max(axis=2), k), 1.0)
    err[bad] = np.inf
    iy, ix = np.unravel_index(int(np.argmax(np.where(bad, np.inf, direct))), direct.shape)
    over_fail = float((err > tol["fail"]).mean() * 100)
    over_warn = float((err > tol["warn"]).mean() * 100)
    worst = float(err.max())
    figures = {
        "mean": float(direct[~bad].mean()) if (~bad).any() else float("inf"),
        "rms": float(np.sqrt((direct[~bad] ** 2).mean())) if (~bad).any() else float("inf"),
        "max": float(direct[iy, ix]) if not bad.all() else float("inf"),
        "max_at": [int(ix), int(iy)],
        "max_after_neighbourhood": worst,
        "percent_over_fail": over_fail,
        "percent_over_warn": over_warn,
        "nonfinite_pixels": int(bad.sum()),
    }
    if bad.any() or over_fail > tol["fail_percent"] or worst > tol["hard_fail"]:
        status = "fail"
    elif over_warn > tol["warn_percent"]:
        status = "warn"
    else:
        status = "pass"
    hints = diagnose(a, r, err, tol, aux() if callable(aux) else aux) if status == "fail" else []
    res = ImageResult(status, figures, hints, err)
    if with_flip:
        attach_flip(res, a_f, r)
    return res


def attach_flip(res: ImageResult, actual, reference) -> ImageResult:
    """Add the FLIP map and mean to a result (they inform, they do not decide)."""
    a = np.nan_to_num(np.asarray(actual, dtype=np.float64)[..., :3], nan=0.0, posinf=0.0,
                      neginf=0.0)
    res.display = (display(a), display(np.asarray(reference, dtype=np.float64)[..., :3]))
    res.flip, mean_flip = flip_error(*res.display)
    res.figures["flip_mean"] = mean_flip if res.flip is not None else None
    if res.flip is None:
        res.figures["flip_note"] = mean_flip
    return res


def diagnose(a, r, err, tol, aux=None) -> list[str]:
    """Name the likely kind of mistake from the shape of the error."""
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
    for label, mask in regions.items():
        area = mask.mean()
        share = (failing & mask).sum() / n_fail
        if mask.any() and share > 0.6 and area < 0.35 and share > 2 * area:
            sign = float((a - r)[failing & mask].sum(axis=1).mean())
            hints.append(f"{share:.0%} of the failing pixels are {label}, where yours is "
                         f"{'brighter' if sign > 0 else 'darker'} than the reference.")
    if aux is not None:
        cov_a = a.max(axis=2) > 0
        extra = (cov_a & ~aux[..., 2].astype(bool)).sum()
        if extra > 0.005 * a.shape[0] * a.shape[1]:
            hints.append(f"{int(extra)} pixels are lit outside the object: the geometry or camera "
                         "differs from the scene's.")
    if not hints:
        y, x = np.unravel_index(int(np.argmax(np.where(np.isfinite(err), err, 0))), err.shape)
        hints.append(f"the largest difference is at x={x}, y={y}: yours {np.round(a[y, x], 3)}, "
                     f"reference {np.round(r[y, x], 3)}.")
    return hints
