"""Lesson phong-table, the benchmark (`playground bench phong-table`): speed against error.

* The table: the largest error of max(c, 0)^n looked up from an N-entry table (emulated as GL
  does it: texels rounded to their format, texel centres on c = ±1, GL_LINEAR) against the exact
  lobe, for N, texel precision and exponent, over all c and in the highlight (c > 0.9).
* The 1999 per-vertex path against the per-pixel lookup on the GPU at 512², on tori of
  increasing tessellation: ms per frame and the error against float64 truth — the exact lobe at
  the normals of a 256 × 128 torus, each pixel's (float32 tables and framebuffers, so that the
  interpolation and the tessellation are what differs).
"""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np

from playground.bench import image_errors, plot_speed_error, timed_run
from playground.checking import lessons, sandbox
from playground.checking.submission import Context

HERE = Path(__file__).resolve().parent
SIZES = (16, 32, 64, 128, 256, 1024)
PRECISIONS = ("float32", "float16", "uint8")
EXPONENTS = (5, 20, 100)
TESSELLATION = ((16, 8), (32, 16), (64, 32), (128, 64))
REFERENCE = (256, 128)


def truth(sc) -> np.ndarray:
    """Float64 Phong at every pixel's interpolated normal: k_a + L (k_d max(n·l, 0) + k_s
    max(r·v, 0)^n where n·l > 0), the lobe exact (no table)."""
    from playground.engine import render
    m = sc.material

    def radiance(n, l, v, light):
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        nl = np.sum(n * l, axis=1)
        rv = np.sum((2 * nl[:, None] * n - l) * v, axis=1)
        spec = np.where(nl > 0, np.maximum(rv, 0) ** float(m["exponent"]), 0.0)
        return (np.asarray(m.get("ambient", [0, 0, 0])) + light.color
                * (np.asarray(m["diffuse"]) * np.maximum(nl, 0)[:, None]
                   + np.asarray(m["specular"]) * spec[:, None]))
    return render.per_pixel(sc, radiance)


def _texels(t, precision):
    if precision == "uint8":
        return np.round(np.clip(t, 0, 1) * 255) / 255
    return t.astype(np.float16 if precision == "float16" else np.float32).astype(np.float64)


def table_error(n, size, precision, c) -> tuple[float, float]:
    """(max error over c in [−1, 1], max error in the highlight c > 0.9)."""
    table = _texels(np.maximum(np.linspace(-1, 1, size), 0) ** n, precision)
    got = np.interp((c + 1) / 2 * (size - 1), np.arange(size), table)
    err = np.abs(got - np.maximum(c, 0) ** n)
    return float(err.max()), float(err[c > 0.9].max())


def tables(out: Path, quick: bool) -> str:
    c = np.linspace(-1, 1, 4001 if quick else 40001)
    lines = ["| exponent | precision | " + " | ".join(f"N = {s}" for s in SIZES) + " |",
             "|---|---|" + "---|" * len(SIZES)]
    for n in EXPONENTS:
        for prec in PRECISIONS:
            cells = [table_error(n, s, prec, c) for s in SIZES]
            lines.append(f"| {n} | {prec} | " + " | ".join(f"{a:.1e} ({b:.1e})" for a, b in cells)
                         + " |")
    lines += ["", "Max absolute error of the Phong lobe max(c, 0)^n looked up from an N-entry "
              "table (in brackets: in the highlight, c > 0.9), against the exact lobe."]
    text = "\n".join(lines) + "\n"
    (out / "phong_tables.md").write_text(text)
    return text


def _variant(lesson, segments, sides, path, size):
    sc = copy.deepcopy(lesson.scene("torus_phong_n20_vertex"))
    sc.name = f"bench_{segments}x{sides}_{path}"
    sc.width = sc.height = size
    sc.mesh.update(segments=segments, sides=sides)
    sc.render.update(path=path, framebuffer="float32")
    sc.table.update(size=1024, precision="float32")
    return sc


def _errors(img, ref):
    e = image_errors(img, ref)
    return tuple(e[k] for k in ("mean", "p99", "max"))


def vertex_against_pixel(out: Path, size: int = 512, repeats: int = 20) -> list[dict]:
    lesson = lessons.get("phong-table")
    scenes = [_variant(lesson, *t, p, size) for t in TESSELLATION for p in ("vertex", "pixel")]
    ref = truth(_variant(lesson, *REFERENCE, "pixel", size))
    run = sandbox.run(lesson, lesson.solution_dir, scenes, ["phong.py"])
    ctx = Context(lesson, lesson.solution_dir, run, [])
    build = lesson.module("passes").build
    rows = []
    for sc in scenes:
        ms, img = timed_run(build(sc, ctx), repeats)
        seg, sides = sc.mesh["segments"], sc.mesh["sides"]
        rows.append({"variant": f"{sc.render['path']}, torus {seg} × {sides}", "ms": ms,
                     "triangles": 2 * seg * sides, "error": _errors(img, ref)})
    lines = [f"| {size}², median of {repeats} frames | triangles | ms/frame | mean rel. error | "
             "99th pct | max |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['variant']} | {r['triangles']} | {r['ms']:.2f} | {r['error'][0]:.2e} | "
              f"{r['error'][1]:.2e} | {r['error'][2]:.2e} |" for r in rows]
    lines += ["", f"Errors against float64 truth: the exact lobe at the interpolated normals of a "
              f"{REFERENCE[0]} × {REFERENCE[1]} torus (Phong, n = 20; float32 table of 1024 and "
              "framebuffer)."]
    (out / "phong_vertex_pixel.md").write_text("\n".join(lines) + "\n")
    (out / "phong_vertex_pixel.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    plot_speed_error([(r["variant"], r["ms"], r["error"][0]) for r in rows],
                     out / "phong_speed_error.png", "Phong table: speed against error")
    return rows


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    print(tables(out, quick))
    rows = vertex_against_pixel(out, size=128 if quick else 512, repeats=3 if quick else 20)
    print((out / "phong_vertex_pixel.md").read_text())
    if figures:
        for name in ("phong_tables.md", "phong_vertex_pixel.md", "phong_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/phong_tables.md, phong_vertex_pixel.md, phong_speed_error.png")
    return 0 if all(np.isfinite(r["error"]).all() for r in rows) else 1
