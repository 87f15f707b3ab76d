"""Benchmark of the envmaps lesson: ``playground bench envmaps [--quick] [--figures]``.

1. The sampling table: for each parametrisation and resolution the extremes of the exact texel
   solid angles and the largest anisotropy (playground.optics.envmap.sampling_stats), with heatmaps of
   the texel solid angle.
2. Speed against error at equal texel budgets: for each map kind, resolutions that give the same
   number of texels; build time, GPU memory, ms per 512² frame (per pixel, and the 1999 per-vertex
   path), and the error of a 512² mirror ball against the exact mirror (the environment at each
   pixel's exact reflection vector): mean relative error, its 99th percentile, and in the seam band
   of each map. pyrender drawing the same mesh is the baseline frame time.
"""
from __future__ import annotations

import csv
import shutil
import time
from pathlib import Path

import numpy as np

from playground.engine import camera as cam
from playground.optics import envmap, mapbuild
from playground.engine import gpu, render
from playground.checking import lessons
from playground.bench import pyrender_frame_ms, timed_run

from . import calls, passes

HERE = Path(__file__).resolve().parent
KINDS = ("sphere", "cube", "paraboloid")
IMAGES = {"sphere": 1, "cube": 6, "paraboloid": 2}
BUDGETS = tuple(6 * n * n for n in (16, 32, 64, 128, 256))     # texels: a cube of 16² … 256²
SAMPLING_RES = (16, 64, 256, 1024)


def sampling_table(out: Path) -> list[dict]:
    rows = [envmap.sampling_stats(k, r) for k in envmap.KINDS for r in SAMPLING_RES]
    lines = ["| map | res | texels | max/min solid angle | max anisotropy | total / 4π |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['kind']} | {r['res']} | {r['texels']} | {r['solid_angle_ratio']:.4f} | "
                     f"{r['max_anisotropy']:.4g} | {r['total_solid_angle'] / (4 * np.pi):.12f} |")
    (out / "envmaps_sampling.md").write_text("\n".join(lines) + "\n")
    _heatmaps(out / "envmaps_solid_angle.png")
    return rows


def _heatmaps(path: Path, res: int = 64):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.4))
    norm = LogNorm(0.25, 4.0)
    for ax, kind in zip(axes, envmap.KINDS):
        omega = envmap.texel_solid_angles(kind, res)
        rel = omega / (4 * np.pi / np.count_nonzero(omega))   # 1 = a fair share of the sphere
        if kind == "cube":       # the cross: faces shown from outside, upright side faces
            img = np.full((3 * res, 4 * res), np.nan)
            for f, (i, j) in zip(range(6), [(1, 2), (1, 0), (0, 1), (2, 1), (1, 1), (1, 3)]):
                img[i * res:(i + 1) * res, j * res:(j + 1) * res] = rel[f][::-1]
        elif kind == "paraboloid":
            img = np.concatenate([rel[0], np.full((res, 2), np.nan), rel[1]], 1)
        else:
            img = rel
        img = np.where(img > 0, img, np.nan)
        im = ax.imshow(img, norm=norm, cmap="viridis")
        ax.set_title(f"{kind} ({res})", fontsize=9)
        ax.axis("off")
    fig.colorbar(im, ax=axes, shrink=0.8, label="texel solid angle / (4π / texels)")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _scene(kind, res, path="pixel", size=512):
    sc = passes.variant(f"mirror_{'sphere_map' if kind == 'sphere' else kind}",
                        map={"kind": kind, "res": int(res)}, render={"path": path})
    sc.width = sc.height = size
    return sc


def seam_band(kind, r) -> np.ndarray:
    """Pixels whose reflection vector (map frame) is near the map's seam or singular point."""
    if kind == "paraboloid":
        return np.abs(r[:, 2]) < 0.05
    if kind == "cube":
        a = np.sort(np.abs(r), axis=-1)
        return a[:, 1] > 0.95 * a[:, 2]
    return r[:, 2] < -0.9


def _measure(lesson, sc, exact, band, repeats) -> dict:
    spec = calls.map_spec(sc)
    t = time.perf_counter()                     # not the cached build: the time is the point
    m = mapbuild.build(spec["kind"], calls.env_function(spec), int(spec["res"]),
                       int(spec["samples"]), eye_to_world=calls.eye_to_world(sc))
    build_s = time.perf_counter() - t
    c = passes.context_with(sc, m)
    ms, img = timed_run(passes.build(sc, c), repeats)
    cov = exact[..., 3] > 0
    keep = cov & (exact[..., :3].max(-1) < 5)             # the sun's few pixels aside
    rel = np.abs(img[..., :3] - exact[..., :3]).max(-1) / (exact[..., :3].max(-1) + 0.05)
    return {"build_s": build_s, "bytes": c.stats[sc.name]["map_bytes"], "ms": ms,
            "mean_rel": float(rel[keep].mean()), "rms_rel": float(np.sqrt((rel[keep] ** 2).mean())),
            "p99_rel": float(np.percentile(rel[keep], 99)), "max_rel": float(rel[keep].max()),
            "seam_rel": float(rel[keep & band].mean()) if (keep & band).any() else float("nan"),
            "finite": bool(np.isfinite(img).all())}


def speed_error(out: Path, quick: bool) -> list[dict]:
    lesson = lessons.get("envmaps")
    budgets = BUDGETS[1:4:2] if quick else BUDGETS
    repeats = 3 if quick else 7
    rows = []
    for kind in KINDS:
        sc0 = _scene(kind, 16)
        exact = passes.exact(sc0)
        g = render.gbuffer(sc0)
        r = envmap.reflect(g["view"], cam.normalize(g["normal"])) @ calls.eye_to_world(sc0)
        band = seam_band(kind, r.reshape(-1, 3)).reshape(r.shape[:2])
        for budget in budgets:
            res = int(round(np.sqrt(budget / IMAGES[kind])))
            for path in ("pixel", "vertex") if budget == budgets[-2 if len(budgets) > 1 else 0] \
                    else ("pixel",):
                sc = _scene(kind, res, path)
                rows.append({"kind": kind, "res": res, "texels": IMAGES[kind] * res * res,
                             "path": "per pixel" if path == "pixel" else "1999 per vertex",
                             **_measure(lesson, sc, exact, band, repeats)})
    # pyrender once per process, and not in a quick run: a second EGL renderer in one process
    # (a test suite's) is what breaks, and the smoke run does not need the baseline
    ms = None if quick else pyrender_frame_ms(_scene("cube", 16), repeats)
    _write(out / "envmaps_speed_error", rows, ms, int(calls.map_spec(_scene("cube", 16))["samples"]))
    _plot(out / "envmaps_speed_error.png", rows)
    return rows


def _write(stem: Path, rows, pyrender_ms, samples):
    keys = ["kind", "res", "texels", "path", "build_s", "bytes", "ms", "mean_rel", "rms_rel",
            "p99_rel", "max_rel", "seam_rel"]
    with open(stem.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    lines = [f"Mirror ball, 512×512, default environment, maps box-filtered with {samples}×{samples} "
             f"sub-samples (as the lesson's scenes), float32, on {gpu.info()['renderer']}. Errors are |yours − exact| / (exact + 0.05) "
             "per pixel (max over RGB) against the environment at the exact reflection vector, "
             "the sun's pixels aside; the seam band is |r_z| < 0.05 (paraboloid), the cube's edges "
             "(second axis > 95 % of the major one), r_z < −0.9 (the sphere map's rim). ms are "
             "medians with glFinish; build is numpy, float64.", "",
             "| map | res | texels | path | build s | MiB | ms/frame | mean rel. err | RMS | 99th pct | "
             "max | seam band (mean) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['kind']} | {r['res']} | {r['texels']} | {r['path']} | "
                     f"{r['build_s']:.2f} | {r['bytes'] / 2**20:.2f} | {r['ms']:.2f} | "
                     f"{r['mean_rel']:.4f} | {r['rms_rel']:.4f} | {r['p99_rel']:.3f} | "
                     f"{r['max_rel']:.2f} | {r['seam_rel']:.4f} |")
    if pyrender_ms is not None:
        lines += ["", f"pyrender, the same sphere mesh with its own PBR shading, 512×512: "
                      f"{pyrender_ms:.2f} ms/frame (baseline, readback included)."]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")


def _plot(path: Path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, (kind, marker) in enumerate(zip(KINDS, "os^")):
        sel = [r for r in rows if r["kind"] == kind and r["path"] == "per pixel"]
        x = [r["texels"] for r in sel]
        c = f"C{i}"                                  # one colour per map kind
        a1.plot(x, [r["mean_rel"] for r in sel], marker=marker, color=c, label=f"{kind}: whole ball")
        a1.plot(x, [r["seam_rel"] for r in sel], marker=marker, color=c, ls="--",
                label=f"{kind}: seam band")
        a2.plot(x, [r["build_s"] for r in sel], marker=marker, color=c, label=f"{kind}: build (s)")
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("texels (equal budgets)")
        a.legend(fontsize=7)
    a1.set_ylabel("mean relative error vs exact mirror")
    a2.set_ylabel("seconds")
    a1.set_title("error at equal texel budgets")
    a2.set_title("map build time (numpy)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    sampling_table(out)
    rows = speed_error(out, quick)
    print((out / "envmaps_sampling.md").read_text())
    print((out / "envmaps_speed_error.md").read_text())
    if not all(r["finite"] for r in rows):
        print("NaN/Inf in a rendered frame")
        return 1
    if figures:
        for name in ("envmaps_sampling.md", "envmaps_solid_angle.png", "envmaps_speed_error.md",
                     "envmaps_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/envmaps_sampling.md, envmaps_solid_angle.png, "
          "envmaps_speed_error.{csv,md,png}")
    return 0
