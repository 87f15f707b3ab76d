"""Lesson fresnel, the benchmark (`playground bench fresnel`): the error of F as a 1D table
against the exact float64 Fresnel reflectance, by table size and texel precision, and Schlick's
approximation against the exact term. Numbers only (numpy); the table lookup is emulated as GL
does it: texels rounded to their format, texel centres on c = 0 and c = 1, GL_LINEAR."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from playground.optics import brdf, metals

HERE = Path(__file__).resolve().parent
SIZES = (8, 16, 32, 64, 128, 256, 1024)
PRECISIONS = ("float32", "float16", "uint8")
MATERIALS = {"glass η 1.5": lambda c: brdf.fresnel_dielectric(c, 1.5),
             "η 2.0": lambda c: brdf.fresnel_dielectric(c, 2.0),
             "gold": lambda c: metals.fresnel_rgb(c, "gold")}
GRAZING = 0.2                       # the hard band: n·v below this, where F changes fastest


def _texels(t, precision):
    if precision == "uint8":
        return np.round(np.clip(t, 0, 1) * 255) / 255
    return t.astype(np.float16 if precision == "float16" else np.float32).astype(np.float64)


def lookup_error(f, size, precision, c):
    """(max, rms, max in the grazing band) of the table lookup against f at cosines c."""
    table = _texels(np.atleast_2d(f(np.linspace(0, 1, size)).T).T, precision)
    x = c * (size - 1)                        # u = (c (N-1) + ½)/N: texel x = c (N - 1)
    got = np.stack([np.interp(x, np.arange(size), table[:, i]) for i in range(table.shape[1])],
                   -1)
    err = np.abs(got - np.atleast_2d(f(c).T).T).max(axis=-1)
    return float(err.max()), float(np.sqrt(np.mean(err ** 2))), float(err[c < GRAZING].max())


def schlick_error(f, f0, c):
    exact = np.atleast_2d(f(c).T).T
    approx = brdf.fresnel_schlick(c[:, None], np.atleast_1d(f0))
    rel = (approx - exact) / exact
    return float(np.abs(approx - exact).max()), float(rel.min()), float(rel.max())


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    c = np.linspace(0.0, 1.0, 2001 if quick else 20001)
    lines = ["| material | precision | " + " | ".join(f"N = {n}" for n in SIZES) + " |",
             "|---|---|" + "---|" * len(SIZES)]
    finite = True
    for name, f in MATERIALS.items():
        for prec in PRECISIONS:
            cells = []
            for size in SIZES:
                mx, rms, band = lookup_error(f, size, prec, c)
                finite &= np.isfinite([mx, rms, band]).all()
                cells.append(f"{mx:.1e} ({band:.1e})")
            lines.append(f"| {name} | {prec} | " + " | ".join(cells) + " |")
    lines += ["", "Max absolute error of F looked up from an N-entry table over c = n·v in [0, 1] "
              f"(in brackets: in the grazing band c < {GRAZING}), against the exact float64 term.",
              "", "| material | Schlick: max abs error | relative error (min, max) |", "|---|---|---|"]
    f0s = {"glass η 1.5": 0.04, "η 2.0": 1 / 9, "gold": metals.f0_rgb("gold")}
    for name, f in MATERIALS.items():
        a, lo, hi = schlick_error(f, f0s[name], c)
        lines.append(f"| {name} | {a:.4f} | {100 * lo:+.1f} %, {100 * hi:+.1f} % |")
    text = "\n".join(lines) + "\n"
    (out / "fresnel_speed_error.md").write_text(text)
    print(text)
    if figures:
        (HERE / "figures").mkdir(exist_ok=True)
        shutil.copy(out / "fresnel_speed_error.md", HERE / "figures" / "fresnel_speed_error.md")
    print(f"wrote {out}/fresnel_speed_error.md")
    return 0 if finite else 1
