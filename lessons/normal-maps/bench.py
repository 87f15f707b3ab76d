"""Lesson normal-maps, the benchmark (`playground bench normal-maps`): the map's texel precision
(8-bit, float16, 16-bit) and resolution against the normal's angular error and the shading's
error (numpy, float64 truth), then per pixel against the 1999 per-vertex path on the GPU at 512²
by tessellation: ms per frame and the error against a float64 image (the map's normal at each
pixel's exact sphere point, shaded by the model itself, no table)."""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np

from playground.bench import image_errors, markdown_table, plot_speed_error, timed_run
from playground.checking import lessons, sandbox
from playground.checking.submission import Context
from playground.engine import render

HERE = Path(__file__).resolve().parent
SEGMENTS = (8, 16, 32, 64, 128, 256)


def _degrees(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1, 1)))


def precision_table(lesson) -> list[dict]:
    """The wallpaper's map stored as 8-bit, float16 and 16-bit texels: the decoded normal's
    angle to the exact one, and the Phong n = 30 highlight's error at those normals."""
    calls, truth = lesson.module("calls"), lesson.module("truth")
    n = truth.bump_truth(calls.wallpaper(256), 4.0).reshape(-1, 3)
    enc = (n + 1) / 2
    sc = lesson.scene("sphere_phong_wallpaper")
    s = render.setup(sc)
    mat, l, view = dict(sc.material), s.lights[0], s.camera.view_dir()
    # the map as it lies on a surface facing the viewer: tangent space = world, z towards v
    frame = np.stack([np.cross([0, 1.0, 0], view), [0, 1.0, 0], view])
    frame[0] /= np.linalg.norm(frame[0])
    frame[1] = np.cross(view, frame[0])
    exact = truth.radiance_truth(mat, l.direction, l.color, n @ frame, view)
    rows = []
    for name, q in (("uint8", lambda e: np.round(e * 255) / 255),
                    ("float16", lambda e: e.astype(np.float16).astype(np.float64)),
                    ("uint16", lambda e: np.round(e * 65535) / 65535)):
        m = q(enc) * 2 - 1
        ang = _degrees(m, n)
        lit = truth.radiance_truth(mat, l.direction, l.color, m @ frame, view)
        err = np.abs(lit - exact).max(-1) / exact.max()
        rows.append({"precision": name, "mean_deg": float(ang.mean()), "max_deg": float(ang.max()),
                     "shade_rms": float(np.sqrt((err ** 2).mean())), "shade_max": float(err.max())})
    return rows


def resolution_table(lesson, sizes=(32, 64, 128, 256)) -> list[dict]:
    """The wallpaper's normals at a lower map resolution, bilinearly magnified onto the 1024²
    grid, against the normals made at 1024² (strength scaled so the relief is the same)."""
    calls, truth = lesson.module("calls"), lesson.module("truth")
    fine = 1024
    ref = truth.bump_truth(calls.wallpaper(fine), 4.0 * fine / 128)
    rows = []
    for size in sizes:
        n = truth.bump_truth(calls.wallpaper(size), 4.0 * size / 128)
        x = (np.arange(fine) + 0.5) * size / fine - 0.5          # texel space, wrapping
        i0 = np.floor(x).astype(int)
        f = (x - i0)[:, None, None]
        rows_ = (1 - f) * n[i0 % size] + f * n[(i0 + 1) % size]
        g = (x - i0)[None, :, None]
        up = (1 - g) * rows_[:, i0 % size] + g * rows_[:, (i0 + 1) % size]
        ang = _degrees(up, ref)
        rows.append({"size": size, "bytes_8bit": size * size * 3, "mean_deg": float(ang.mean()),
                     "p99_deg": float(np.percentile(ang, 99))})
    return rows


def truth_image(lesson, sc) -> np.ndarray:
    """The float64 image of a sphere scene: at each pixel's exact sphere point its (u, v), the
    map (float64 normals, bilinear with wrapping) turned out of the sphere's analytic tangent
    frame, shaded by the model (truth.radiance_truth)."""
    calls, truth = lesson.module("calls"), lesson.module("truth")
    exact = copy.deepcopy(sc)
    exact.mesh["normals"] = "exact"
    g = render.gbuffer(exact)
    cov = g["coverage"]
    n = g["normal"][cov] / np.linalg.norm(g["normal"][cov], axis=1, keepdims=True)
    phi = np.arctan2(n[:, 0], n[:, 2]) % (2 * np.pi)
    su, sv = calls.uv_scale(sc)
    u, v = phi / (2 * np.pi) * su, (1 - np.arccos(np.clip(n[:, 1], -1, 1)) / np.pi) * sv
    m = truth.bump_truth(calls.wallpaper(), calls.strength(sc))[::-1]      # GL row order
    h, w = m.shape[:2]
    x, y = u * w - 0.5, v * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    at = lambda r, c: m[r % h, c % w]                                           # noqa: E731
    mm = ((1 - fx) * (1 - fy) * at(y0, x0) + fx * (1 - fy) * at(y0, x0 + 1)
          + (1 - fx) * fy * at(y0 + 1, x0) + fx * fy * at(y0 + 1, x0 + 1))
    mm /= np.linalg.norm(mm, axis=1, keepdims=True)
    t = np.stack([np.cos(phi), 0 * phi, -np.sin(phi)], -1)
    b = np.cross(n, t)
    world = mm[:, :1] * t + mm[:, 1:2] * b + mm[:, 2:] * n
    s = render.setup(sc)
    img = np.zeros((sc.height, sc.width, 4))
    img[cov, :3] = truth.radiance_truth(dict(sc.material), s.lights[0].direction,
                                        s.lights[0].color, world, s.camera.view_dir())
    img[cov, 3] = 1
    return img


def timing(out: Path, size: int = 512, repeats: int = 20, segments=SEGMENTS) -> list[dict]:
    lesson = lessons.get("normal-maps")
    build = lesson.module("passes").build
    base = copy.deepcopy(lesson.scene("sphere_phong_wallpaper"))
    base.width = base.height = size
    ref = truth_image(lesson, base)
    rows = []
    for seg in segments:
        for path in ("pixel", "vertex"):
            sc = copy.deepcopy(base)
            sc.name = f"bench_{seg}_{path}"
            sc.mesh.update(segments=seg, rings=max(seg // 2, 2))
            sc.render["path"] = path
            ctx = Context(lesson, lesson.solution_dir,
                          sandbox.run(lesson, lesson.solution_dir, [sc], ["normalmap.py"]), [])
            ms, img = timed_run(build(sc, ctx), repeats)
            e = image_errors(img, ref)
            rows.append({"segments": seg, "path": "per pixel" if path == "pixel" else
                         "1999 per vertex", "ms": ms, **e,
                         "finite": bool(np.isfinite(img).all())})
    return rows


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    lesson = lessons.get("normal-maps")
    prec = precision_table(lesson)
    res = resolution_table(lesson, (32, 64) if quick else (32, 64, 128, 256))
    rows = timing(out, size=128 if quick else 512, repeats=3 if quick else 20,
                  segments=(8, 32) if quick else SEGMENTS)
    lines = markdown_table(["texels", "normal: mean angle", "max angle", "Phong n = 30: RMS",
                            "max"],
                           [[r["precision"], f"{r['mean_deg']:.3f}°", f"{r['max_deg']:.3f}°",
                             f"{r['shade_rms']:.1e}", f"{r['shade_max']:.1e}"] for r in prec])
    lines += ["", "The wallpaper's 256² map quantised, against its float64 normals; the shading's "
              "error relative to the peak, at the map's normals on a surface facing the viewer.",
              ""]
    lines += markdown_table(["map size", "bytes (8-bit RGB)", "mean angle", "99th pct"],
                            [[r["size"], r["bytes_8bit"], f"{r['mean_deg']:.2f}°",
                              f"{r['p99_deg']:.2f}°"] for r in res])
    lines += ["", "The wallpaper's normals from a smaller height field, magnified bilinearly, "
              "against those from 1024² (the same relief).", ""]
    size = 128 if quick else 512
    lines += markdown_table([f"{size}², sphere", "path", "ms/frame", "mean rel. error", "RMS",
                             "99th pct", "light"],
                            [[f"{r['segments']} × {max(r['segments'] // 2, 2)}", r["path"],
                              f"{r['ms']:.2f}", f"{r['mean']:.2e}", f"{r['rms']:.2e}",
                              f"{r['p99']:.2e}", f"{100 * r['light']:+.1f} %"] for r in rows])
    lines += ["", "Against the float64 image: the map's normal at each pixel's exact sphere point "
              "(bilinear in float64), out of the sphere's analytic frame, shaded by the model (no "
              "table). Per vertex the map cannot show: its error stays whatever the tessellation."]
    text = "\n".join(lines) + "\n"
    (out / "normal_maps_bench.md").write_text(text)
    (out / "normal_maps_bench.json").write_text(json.dumps(
        {"precision": prec, "resolution": res, "timing": rows}, indent=1) + "\n")
    plot_speed_error([(f"{r['segments']}, {r['path']}", r["ms"], r["mean"]) for r in rows],
                     out / "normal_maps_speed_error.png",
                     f"Normal maps: per pixel against per vertex ({size}², llvmpipe)")
    print(text)
    if figures:
        for name in ("normal_maps_bench.md", "normal_maps_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/normal_maps_bench.md, normal_maps_speed_error.png")
    return 0 if all(r["finite"] and np.isfinite(r["mean"]) for r in rows) else 1
