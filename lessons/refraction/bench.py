"""Lesson refraction, the benchmark (`playground bench refraction`): speed against error on the
GPU at 512², in one run — the paper's single interface against the exact path through the glass
sphere, the exact path's depth (how often it meets the surface from inside) against its own
error, and the single interface through the slab."""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np

from playground.bench import image_errors, plot_speed_error, timed_run
from playground.checking import lessons
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context

HERE = Path(__file__).resolve().parent
DEPTHS = (1, 2, 4, 8, 16)
REFERENCE_DEPTH = 32


def _errors(img, ref):
    e = image_errors(img, ref)
    return tuple(e[k] for k in ("mean", "p99", "light"))


def _scene(lesson, name, size, **render):
    sc = copy.deepcopy(lesson.scene(name))
    sc.width = sc.height = size
    for table, values in render.items():
        getattr(sc, table, None).update(values) if table != "trace" else \
            sc.extra.setdefault("trace", {}).update(values)
    return sc


def timing(out: Path, size: int = 512, repeats: int = 20) -> list[dict]:
    lesson = lessons.get("refraction")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    build = lesson.module("passes").build
    run = {}
    run["ref"] = timed_run(build(_scene(lesson, "sphere_exact_eta15", size,
                                        trace={"depth": REFERENCE_DEPTH}), ctx), repeats)
    rows = [("sphere, single interface",
             timed_run(build(_scene(lesson, "sphere_eta15", size), ctx), repeats))]
    rows += [(f"sphere, exact, depth {d} ({d - 1} inner reflection{'s' * (d != 2)})",
              timed_run(build(_scene(lesson, "sphere_exact_eta15", size, trace={"depth": d}),
                              ctx), repeats)) for d in DEPTHS]
    table = [{"variant": name, "ms": ms, "error": _errors(img, run["ref"][1])}
             for name, (ms, img) in rows]
    maps = [("sphere", rows[0][1][1], run["ref"][1])]
    for view, label in (("straight", "straight on"), ("tilted", "at 45°")):
        slab = timed_run(build(_scene(lesson, f"slab_{view}_exact", size), ctx), repeats)
        single = timed_run(build(_scene(lesson, f"slab_{view}_single", size), ctx), repeats)
        table += [{"variant": f"slab {label}, exact (depth 8)", "ms": slab[0],
                   "error": (0.0, 0.0, 0.0)},
                  {"variant": f"slab {label}, single interface", "ms": single[0],
                   "error": _errors(single[1], slab[1])}]
        maps.append((f"slab {label}", single[1], slab[1]))
    _error_maps(maps, out / "refraction_error_maps.png")
    plot_speed_error([(r["variant"], r["ms"], r["error"][0]) for r in table if r["error"][0]],
                     out / "refraction_speed_error.png",
                     "Refraction: speed against error (512², llvmpipe)", floor=1e-6)
    lines = [f"| {size}², median of {repeats} frames | ms/frame | mean rel. error | 99th pct | "
             "light |", "|---|---|---|---|---|"]
    lines += [f"| {r['variant']} | {r['ms']:.2f} | {r['error'][0]:.2e} | {r['error'][1]:.2e} | "
              f"{100 * r['error'][2]:+.1f} % |" for r in table]
    lines += ["", f"Sphere rows against the exact path of depth {REFERENCE_DEPTH} (the depth: how "
              "often the path meets the surface from inside), each slab's single interface "
              "against its exact path."]
    (out / "refraction_timing.md").write_text("\n".join(lines) + "\n")
    (out / "refraction_timing.json").write_text(json.dumps(table, indent=1, default=str) + "\n")
    return table


def _error_maps(maps, path: Path) -> None:
    """Per object: the single interface, the exact path and their relative difference."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(maps), 3, figsize=(7.5, 2.5 * len(maps)))
    for row, (name, single, exact) in zip(axes, maps):
        cov = (single[..., 3] > 0) & (exact[..., 3] > 0)
        rel = np.abs(single - exact)[..., :3].max(-1) / np.maximum(exact[..., :3].max(-1), 1e-3)
        for ax, img, title in ((row[0], single, f"{name}: single interface"),
                               (row[1], exact, "exact path")):
            rgb = img[..., :3] / (1 + img[..., :3])                # Reinhard, for display
            ax.imshow(np.clip(rgb, 0, 1) ** (1 / 2.2))
            ax.set_title(title, fontsize=8)
            ax.axis("off")
        im = row[2].imshow(np.where(cov, rel, np.nan), vmin=0, vmax=1, cmap="magma")
        row[2].set_title("relative difference", fontsize=8)
        row[2].axis("off")
        fig.colorbar(im, ax=row[2], shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    rows = timing(out, size=128 if quick else 512, repeats=5 if quick else 20)
    print((out / "refraction_timing.md").read_text())
    if figures:
        (HERE / "figures").mkdir(exist_ok=True)
        for name in ("refraction_timing.md", "refraction_speed_error.png",
                     "refraction_error_maps.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/refraction_timing.md, refraction_speed_error.png, "
          "refraction_error_maps.png")
    return 0 if all(np.isfinite(r["error"]).all() for r in rows) else 1
