"""Lesson refraction, the benchmark (`playground bench refraction`): speed against error on the
GPU at 512², in one run, against float64 truth — the same paths traced in numpy through the
analytic environment (no map): the paper's single interface against the exact path through the
glass sphere, the exact path's depth (how often it meets the surface from inside) against its
own error, and the single interface through the slab."""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np

from playground.bench import image_errors, markdown_table, plot_speed_error, timed_run
from playground.checking import lessons
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.engine import render
from playground.optics import brdf, environment, envmap

HERE = Path(__file__).resolve().parent
DEPTHS = (1, 2, 4, 8, 16)
REFERENCE_DEPTH = 32


RIM = 0.2                           # the hard band: n·v below this, where F and the bend grow fast


def rim_band(scene) -> np.ndarray:
    """(H, W): the pixels where n·v < RIM."""
    g = render.gbuffer(scene)
    n = g["normal"] / np.maximum(np.linalg.norm(g["normal"], axis=-1, keepdims=True), 1e-12)
    return g["coverage"] & (np.sum(n * g["view"], -1) < RIM)


def _scene(lesson, name, size, **render):
    sc = copy.deepcopy(lesson.scene(name))
    sc.width = sc.height = size
    for table, values in render.items():
        getattr(sc, table, None).update(values) if table != "trace" else \
            sc.extra.setdefault("trace", {}).update(values)
    return sc


def _exit(scene, s, p, d):
    """From points p inside along d: the distance to the surface and the outward normal there
    (the sphere of the scene or the slab behind its quad, as exact_main.frag)."""
    if scene.mesh.get("kind") == "sphere":
        centre, radius = np.asarray(s.exact_sphere[:3], float), float(s.exact_sphere[3])
        oc = p - centre
        b = np.sum(oc * d, -1)
        t = -b + np.sqrt(np.maximum(b * b - np.sum(oc * oc, -1) + radius * radius, 0.0))
        nout = p + t[:, None] * d - centre            # unit in exact arithmetic; a grazing
        return t, nout / np.linalg.norm(nout, axis=1, keepdims=True)   # path drifts without
    thick = float(scene.extra.get("trace", {}).get("thickness", 0.3))
    dn, h = d[:, 2], p[:, 2]                       # the slab: z = 0 (front) to z = -thickness
    t = np.where(dn > 0, -h, -thick - h) / np.where(dn == 0, 1.0, dn)
    nout = np.zeros_like(d)
    nout[:, 2] = np.where(dn > 0, 1.0, -1.0)
    return t, nout


def truth(scene, depth: int | None = None) -> np.ndarray:
    """The scene in float64 at the rasteriser's own pixel normals and positions, through the
    analytic environment (``soft_sun_environment``, no map): F·L(r) + (1 − F)·L(t) for the
    single interface; for the exact path, the light that leaves after each of ``depth`` inner
    meetings, what is reflected going on (exact_main.frag's path, in numpy)."""
    s = render.setup(scene)
    g = render.gbuffer(scene, s)
    cov = g["coverage"]
    n = g["normal"][cov] / np.linalg.norm(g["normal"][cov], axis=1, keepdims=True)
    p, v = g["position"][cov], g["view"][cov]
    eta = float(scene.material.get("eta", 1.5))
    env = environment.soft_sun_environment
    f = brdf.fresnel_dielectric(np.clip(np.sum(n * v, -1), 0.0, 1.0), eta)
    t = brdf.refract(-v, n, 1.0 / eta)
    through = np.any(t != 0, -1)
    L = f[:, None] * env(envmap.reflect(v, n))
    w = np.where(through, 1.0 - f, 0.0)
    if scene.render.get("path", "pixel") != "exact":
        L += w[:, None] * env(np.where(through[:, None], t, n))
    else:
        d = t
        for _ in range(depth or int(scene.extra.get("trace", {}).get("depth", 8))):
            dist, nout = _exit(scene, s, p, d)
            p = p + dist[:, None] * d
            fi = brdf.fresnel_dielectric(np.clip(np.sum(nout * d, -1), 0.0, 1.0), 1.0 / eta)
            out = brdf.refract(d, -nout, eta)
            leaves = np.any(out != 0, -1)
            L += (w * (1.0 - fi) * leaves)[:, None] * env(np.where(leaves[:, None], out, nout))
            w = w * fi
            d = d - 2 * np.sum(nout * d, -1, keepdims=True) * nout
    img = np.zeros((scene.height, scene.width, 4))
    img[cov, :3], img[cov, 3] = L, 1.0
    return img


def timing(out: Path, size: int = 512, repeats: int = 20) -> list[dict]:
    lesson = lessons.get("refraction")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    build = lesson.module("passes").build
    exact = _scene(lesson, "sphere_exact_eta15", size, trace={"depth": REFERENCE_DEPTH})
    ref, rim = truth(exact), rim_band(exact)
    rows = [("sphere, single interface",
             timed_run(build(_scene(lesson, "sphere_eta15", size), ctx), repeats))]
    rows += [(f"sphere, exact, depth {d} ({d - 1} inner reflection{'s' * (d != 2)})",
              timed_run(build(_scene(lesson, "sphere_exact_eta15", size, trace={"depth": d}),
                              ctx), repeats)) for d in (*DEPTHS, REFERENCE_DEPTH)]
    gpu_ref = rows[-1][1][1]
    table = [{"variant": name, "ms": ms, **image_errors(img, ref, rim),
              "vs_gpu_exact": image_errors(img, gpu_ref)["mean"]} for name, (ms, img) in rows]
    maps = [("sphere", rows[0][1][1], ref)]
    for view, label in (("straight", "straight on"), ("tilted", "at 45°")):
        sc = _scene(lesson, f"slab_{view}_exact", size)
        slab_ref, band = truth(sc), rim_band(sc)
        slab = timed_run(build(sc, ctx), repeats)
        single = timed_run(build(_scene(lesson, f"slab_{view}_single", size), ctx), repeats)
        table += [{"variant": f"slab {label}, exact (depth 8)", "ms": slab[0],
                   **image_errors(slab[1], slab_ref, band), "vs_gpu_exact": 0.0},
                  {"variant": f"slab {label}, single interface", "ms": single[0],
                   **image_errors(single[1], slab_ref, band),
                   "vs_gpu_exact": image_errors(single[1], slab[1])["mean"]}]
        maps.append((f"slab {label}", single[1], slab_ref))
    _error_maps(maps, out / "refraction_error_maps.png")
    plot_speed_error([(r["variant"], r["ms"], r["mean"]) for r in table],
                     out / "refraction_speed_error.png",
                     "Refraction: speed against error vs float64 (512², llvmpipe)", floor=1e-6)

    def num(x):
        return "—" if np.isnan(x) else f"{x:.2e}"
    lines = markdown_table(
        [f"{size}², median of {repeats} frames", "ms/frame", "mean rel. error", "RMS", "99th pct",
         "max", f"rim (n·v < {RIM})", "light", "mean rel. vs the GPU's exact path"],
        [[r["variant"], f"{r['ms']:.2f}", *(f"{r[k]:.2e}" for k in ("mean", "rms", "p99", "max")),
          num(r["band"]), f"{100 * r['light']:+.1f} %", f"{r['vs_gpu_exact']:.2e}"]
         for r in table])
    lines += ["", f"Against float64 truth: the same paths traced in numpy at the rasteriser's own "
              f"pixel normals and positions through the analytic environment (no map); the "
              f"sphere's truth is its exact path of depth {REFERENCE_DEPTH} (the depth: how often "
              f"the path meets the surface from inside), each slab's its exact path of depth 8. "
              f"The GPU's exact path of depth {REFERENCE_DEPTH} shows the floor that the 64² "
              f"environment cube map sets (refraction magnifies its texels); the last column "
              f"compares with the GPU's exact path (depth {REFERENCE_DEPTH}; the slab's depth 8) "
              f"through the same map, which isolates the path from the map. The rim is the hard "
              f"band (the slabs have none: n·v ≥ 0.7 on both)."]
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
                               (row[1], exact, "exact path (float64)")):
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
    return 0 if all(np.isfinite([r["mean"], r["max"], r["ms"]]).all() for r in rows) else 1
