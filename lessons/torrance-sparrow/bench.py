"""Speed against error for Torrance–Sparrow, and the 8-bit singularity, measured side by side.

Run with ``playground bench torrance-sparrow [--quick] [--figures]``. Writes to ``out/bench/``:
``ts_speed_error.csv``/``.md``/``.png`` (ms per frame vs error for every table resolution ×
precision × path, pyrender as the baseline), ``ts_singularity.csv``/``.png`` (error against cos β
for 8-bit tables with and without scale factors, and float tables). ``--figures`` also copies the
two plots into this lesson's ``figures/``.
"""
from __future__ import annotations

import csv
import importlib.util
import shutil
from pathlib import Path

import numpy as np

from playground.optics import brdf
from playground.engine import gpu, render, scene as scene_mod
from playground.checking import lessons
from playground.bench import pyrender_frame_ms, timed_run
from playground.checking.submission import Context
from playground.engine.passes import Source
from playground.checking.sandbox import StudentRun

from . import passes
from .calls import table_keys, uses_vertex_coords

HERE = Path(__file__).resolve().parent
SIZES = (16, 32, 64, 128, 256, 512)
PRECISIONS = ("uint8", "float16", "float32")
HIGHLIGHT = 0.5                                 # the highlight band: above this share of the peak
# The per-pixel analytic shade(), a solution too: it lives with the solution, out of the student
# pack (playground export-student leaves solution/ out)
ANALYTIC_SHADER = HERE / "solution" / "analytic_shade.glsl"


def _solution():
    spec = importlib.util.spec_from_file_location("ts_solution", HERE / "solution" / "ts.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _BenchContext(Context):
    """A Context fed in-process from the solution, optionally with another GLSL shade()."""

    def __init__(self, lesson, outputs, glsl_file=None):
        super().__init__(lesson, lesson.solution_dir, StudentRun(outputs=outputs), [])
        self.glsl_file = glsl_file

    def glsl(self, name):
        return Source.file(self.glsl_file) if self.glsl_file else super().glsl(name)


def _variant(base, name, **sections):
    d = base.to_dict()
    for sec, values in sections.items():
        d[sec] = {**d.get(sec, {}), **values}
    return scene_mod.from_dict(d, name, base.path)


def _outputs(sol, sc):
    k1, k2, (m, eta, size) = table_keys(sc)
    out = {k1: sol.t1_table(m, eta, size), k2: sol.t2_table(m, size)}
    if uses_vertex_coords(sc):
        s = render.setup(sc)
        out[f"{sc.name}/texcoords"] = sol.texcoords(s.mesh.normals, s.lights[0].direction,
                                                    s.camera.view_dir(s.mesh.positions))
    return out


def reference(sc) -> np.ndarray:
    """Float64 radiance at every pixel: playground.optics.brdf at the rasterised normals."""
    m = sc.material

    def radiance(n, l, v, light):
        ts = brdf.torrance_sparrow(n, l, v, m["roughness"], m.get("eta", 1.5))
        ca = np.maximum(np.sum(n * l, axis=1), 0.0)
        return (np.asarray(m.get("ambient", [0, 0, 0])) + light.color
                * (np.asarray(m["diffuse"]) * ca[:, None] + np.asarray(m["specular"]) * ts[:, None]))
    return render.per_pixel(sc, radiance)


def _measure(lesson, sol, sc, ref, band, repeats, glsl_file=None) -> dict:
    ctx = _BenchContext(lesson, _outputs(sol, sc), glsl_file)
    ms, img = timed_run(passes.build(sc, ctx), repeats)
    cov = ref[..., 3] > 0
    err = np.abs(img[..., :3] - ref[..., :3]).max(axis=2)
    band = cov & band
    return {"ms": ms, "rms": float(np.sqrt((err[cov] ** 2).mean())), "max": float(err[cov].max()),
            "highlight_rms": float(np.sqrt((err[band] ** 2).mean())),
            "table_bytes": ctx.stats[sc.name]["table_bytes"], "finite": bool(np.isfinite(img).all())}


def speed_error(out: Path, quick: bool) -> list[dict]:
    lesson = lessons.get("torrance-sparrow")
    sol = _solution()
    base = scene_mod.load(HERE / "figures" / "bench_torus.toml")
    sizes = (32, 128) if quick else SIZES
    repeats = 3 if quick else 9
    ref = reference(base)
    # the technique's hard band here is the highlight: this scene's grazing band (cos β < 0.2)
    # is unlit by the specular term (its RMS read 1.35e-08 for every per-pixel row); the
    # grazing error is measured by the singularity analysis (ts_singularity) instead
    band = ref[..., :3].max(axis=2) > HIGHLIGHT * ref[..., :3].max()
    rows = []
    for path, label in (("two_pass_diffuse", "per-vertex"), ("pixel", "per-pixel tables")):
        for precision in PRECISIONS:
            for size in sizes:
                eight = precision == "uint8"
                # scale factors on throughout: restored by blending passes (per vertex, 1999)
                # or folded into k_s for the solution's own shade() (per pixel), so tables in
                # [0, 1] do not clamp
                sc = _variant(base, base.name, table={"size": size, "precision": precision,
                                                     "scale": True},
                              render={"path": path,
                                      "framebuffer": "uint8" if eight and path != "pixel"
                                      else "float32"})
                rows.append({"path": label, "precision": precision, "size": size,
                             **_measure(lesson, sol, sc, ref, band, repeats)})
    sc = _variant(base, base.name, table={"size": 16}, render={"path": "pixel"})
    rows.append({"path": "per-pixel analytic", "precision": "float32", "size": 0,
                 **_measure(lesson, sol, sc, ref, band, repeats,
                            ANALYTIC_SHADER), "table_bytes": None})   # it samples no table
    ms = pyrender_frame_ms(base, repeats)
    if ms is not None:
        rows.append({"path": "pyrender (baseline, its own PBR shading)", "precision": "float32",
                     "size": 0, "ms": ms, "rms": float("nan"), "max": float("nan"),
                     "highlight_rms": float("nan"), "table_bytes": None, "finite": True})
    _pareto(rows)
    _write_table(out / "ts_speed_error", rows, base, float(ref[..., :3].max()))
    _plot_speed(out / "ts_speed_error.png", rows)
    return rows


def _pareto(rows):
    pts = [r for r in rows if np.isfinite(r["rms"])]
    for r in pts:
        r["pareto"] = not any(o["ms"] <= r["ms"] and o["rms"] <= r["rms"] and o is not r
                              and (o["ms"] < r["ms"] or o["rms"] < r["rms"]) for o in pts)


def _write_table(stem: Path, rows, sc, peak):
    keys = ["path", "precision", "size", "ms", "rms", "max", "highlight_rms", "table_bytes",
            "pareto"]
    with open(stem.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    lines = [f"Torrance–Sparrow, {sc.width}×{sc.height}, m = {sc.material['roughness']}, on "
             f"{gpu.info()['renderer']}; errors are absolute, in linear radiance, against float64 "
             f"(the frame's peak radiance is {peak:.3g}); ms are medians with glFinish.", "",
             "| path | precision | size | ms/frame | RMS | max | RMS highlight | table bytes | Pareto |",
             "|---|---|---|---|---|---|---|---|---|"]
    def num(x):                      # not applicable: a dash, never "nan"
        return "—" if x is None or not np.isfinite(x) else f"{x:.2e}"
    for r in rows:
        lines.append(f"| {r['path']} | {r['precision']} | {r['size'] or '—'} | {r['ms']:.2f} | "
                     f"{num(r['rms'])} | {num(r['max'])} | {num(r['highlight_rms'])} | "
                     f"{'—' if r['table_bytes'] is None else r['table_bytes']} | "
                     f"{'✓' if r.get('pareto') else ''} |")
    lines += ["", f"RMS highlight: over the pixels above {HIGHLIGHT:g} of the reference's peak (this "
              "scene's grazing band is unlit; ts_singularity measures the grazing error). — : not "
              "applicable (pyrender shades its own model; the analytic shader samples no table)."]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")


def _plot_speed(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for (label, prec), marker in zip([(p, q) for p in ("per-vertex", "per-pixel tables")
                                      for q in PRECISIONS], "ov^sDx"):
        sel = [r for r in rows if r["path"] == label and r["precision"] == prec]
        ax.plot([r["ms"] for r in sel], [r["rms"] for r in sel], marker=marker,
                label=f"{label}, {prec}")
        for r in sel:
            ax.annotate(str(r["size"]), (r["ms"], r["rms"]), fontsize=6)
    for r in rows:
        if r["path"] == "per-pixel analytic":
            ax.plot([r["ms"]], [r["rms"]], "k*", ms=10, label="per-pixel analytic")
    ax.set_xlabel("ms per frame (median)")
    ax.set_ylabel("RMS error vs float64 (linear radiance)")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    ax.set_title("Torrance–Sparrow: speed against error (numbers: table size)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def singularity(out: Path, m: float = 0.2) -> list[dict]:
    """Relative error of the specular highlight against cos β, for 8-bit tables clamped to [0, 1],
    8-bit tables with scale factors restored in the combine step, and float tables, looked up per
    pixel into a float frame (so that only the tables differ). A sphere is lit from 0° to 160°
    away from the viewer: the highlight sweeps from the centre (cos β = 1) to the silhouette."""
    lesson = lessons.get("torrance-sparrow")
    sol = _solution()
    base = scene_mod.load(HERE / "scenes" / "sphere_m030_grazing.toml")
    edges = np.linspace(0, 1, 11)
    configs = (("8-bit tables, clamped to [0, 1]", "uint8", False),
               ("8-bit tables, scale factors restored", "uint8", True),
               ("float16 tables", "float16", False),
               ("float32 tables", "float32", False))
    acc = {c[0]: [[] for _ in edges[:-1]] for c in configs}
    for angle in range(0, 161, 20):
        a = np.radians(angle)
        v = render.setup(base).camera.view_dir()
        side = np.cross(v, [1.0, 0.0, 0.0])
        light = np.cos(a) * v + np.sin(a) * side / np.linalg.norm(side)
        sc = _variant(base, base.name, output={"width": 160, "height": 160},
                      material={"roughness": m, "diffuse": [0, 0, 0], "ambient": [0, 0, 0]})
        d = sc.to_dict()
        d["lights"] = [{"direction": list(light), "color": [1.0, 1.0, 1.0]}]
        sc = scene_mod.from_dict(d, sc.name, sc.path)
        ref = reference(sc)[..., :3].mean(axis=2)
        nv = render.aux_buffer(sc)[..., 1]
        for label, precision, scale in configs:
            v_sc = _variant(sc, sc.name, table={"size": 256, "precision": precision, "scale": scale},
                            render={"path": "pixel", "framebuffer": "float32"})
            ctx = _BenchContext(lesson, _outputs(sol, v_sc))
            img = passes.render(v_sc, ctx)[..., :3]
            truth = ref
            sel = truth > 0.02 * truth.max()
            rel = (img.mean(axis=2) - truth) / np.maximum(truth, 1e-9)
            for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
                acc[label][i].extend(rel[sel & (nv >= lo) & (nv < hi)].tolist())
    rows = [{"tables": label, "cos_beta_lo": float(lo), "cos_beta_hi": float(hi),
             "pixels": len(acc[label][i]),
             "mean_relative_error": float(np.mean(acc[label][i])) if acc[label][i] else float("nan")}
            for label in acc for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:]))]
    with open(out / "ts_singularity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for label in acc:
        sel = [r for r in rows if r["tables"] == label and r["pixels"]]
        ax.plot([(r["cos_beta_lo"] + r["cos_beta_hi"]) / 2 for r in sel],
                [100 * r["mean_relative_error"] for r in sel], marker="o", label=label)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("cos β = n·v at the highlight (0 = silhouette)")
    ax.set_ylabel("highlight error vs float64 (%)")
    ax.set_title(f"m = {m}: where tables in [0, 1] clamp (per-pixel lookup, float frame)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "ts_singularity.png", dpi=110)
    plt.close(fig)
    return rows


def shadowing(out: Path, samples: int = 200_000) -> list[dict]:
    """Schlick's G and the V-cavity against the exact Smith–Beckmann G, float64, over light and
    view directions drawn uniformly from the upper hemisphere (n = z): the ratio to exact."""
    rng = np.random.default_rng(1999)
    d = rng.normal(size=(2, samples, 3))
    d[..., 2] = np.abs(d[..., 2])
    l, v = d / np.linalg.norm(d, axis=-1, keepdims=True)
    n = np.tile([0.0, 0.0, 1.0], (samples, 1))
    ca, cb = l[:, 2], v[:, 2]
    rows = []
    for m in (0.1, 0.3, 0.5):
        exact = brdf.smith_beckmann_g1(ca, m) * brdf.smith_beckmann_g1(cb, m)
        for name, g in (("Smith–Schlick", brdf.smith_schlick_g(ca, cb, m)),
                        ("V-cavity", brdf.vcavity_g(n, l, v))):
            ok = exact > 1e-6
            r = g[ok] / exact[ok]
            rows.append({"m": m, "G": name, "mean_ratio": float(r.mean()),
                         "p5_ratio": float(np.percentile(r, 5)), "min_ratio": float(r.min()),
                         "max_ratio": float(r.max())})
    lines = ["| m | G | mean ratio to exact Smith | 5th percentile | min | max |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['m']:g} | {r['G']} | {r['mean_ratio']:.3f} | {r['p5_ratio']:.3f} | "
              f"{r['min_ratio']:.3f} | {r['max_ratio']:.3f} |" for r in rows]
    (out / "ts_shadowing.md").write_text("\n".join(lines) + "\n")
    _plot_shadowing(out / "ts_shadowing.png")
    return rows


def _plot_shadowing(path, roughness=(0.1, 0.3, 0.5)):
    """Schlick's G1 over the exact Smith–Beckmann G1 against the angle from the normal."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    theta = np.linspace(0.0, 89.5, 400)
    c = np.cos(np.radians(theta))
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for m in roughness:
        ax.plot(theta, brdf.smith_schlick_g1(c, m) / brdf.smith_beckmann_g1(c, m), label=f"m = {m:g}")
    ax.set_xlabel("angle of light or view from the normal (°)")
    ax.set_ylabel("Schlick G1 / exact Smith G1")
    ax.set_title("Smith–Schlick vs exact Smith–Beckmann G1")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# T1's cos δ axis: how a table of N entries spaces its samples. u in [0, 1] is the texture
# coordinate (linear interpolation between entries at u_i = i/(N − 1)); each maps u to cos δ and
# back (the lookup's coordinate from cos δ, per pixel).
X_MAX = 4.0                                     # x = tan δ / m: D ∝ exp(−x²), e^−16 at the end
AXES = {
    "uniform cos δ (1999)": (lambda u, m: u, lambda c, m: c),
    "uniform δ": (lambda u, m: np.cos((1 - u) * np.pi / 2),
                  lambda c, m: 1 - np.arccos(np.clip(c, 0, 1)) / (np.pi / 2)),
    "x = tan δ / m": (lambda u, m: 1 / np.sqrt(1 + (m * X_MAX * (1 - u)) ** 2),
                      lambda c, m: 1 - np.minimum(np.sqrt(np.maximum(1 - c * c, 0)) /
                                                  np.maximum(c, 1e-300) / (m * X_MAX), 1.0)),
}
LOBE = 1e-4                                     # the lobe: where D > LOBE · D(1)


def table_error(m, axis, n, points=20_001) -> float:
    """The largest error of D looked up in an n-entry table on ``axis`` (linear interpolation),
    relative to D's peak, over the lobe (float64)."""
    to_c, to_u = AXES[axis]
    d_max = float(brdf.beckmann(1.0, m))
    # the lobe's edge: tan²δ = m² ln(1/LOBE) (cos⁴δ aside), sampled finely in δ
    delta = np.linspace(0.0, np.arctan(m * np.sqrt(np.log(1 / LOBE))) * 1.05, points)
    c = np.cos(delta)
    table = brdf.beckmann(to_c(np.linspace(0.0, 1.0, n), m), m)
    got = np.interp(to_u(c, m) * (n - 1), np.arange(n), table)
    return float(np.abs(got - brdf.beckmann(c, m)).max() / d_max)


def entries_for(m, axis, budget, limit=1 << 17) -> int:
    """The fewest entries whose table_error is within ``budget`` (bisection; the error falls
    with n, up to small wiggles the final check catches)."""
    lo, hi = 2, 2
    while table_error(m, axis, hi) > budget:
        lo, hi = hi, hi * 2
        if hi > limit:
            return -1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if table_error(m, axis, mid) <= budget else (mid, hi)
    return hi


def resolution(out: Path, roughness=(0.05, 0.1, 0.2, 0.3, 0.5), budgets=(0.01, 0.001)) -> list:
    """T1's resolution along cos δ: the entries each axis needs per m for a stated error (of D
    relative to its peak, over the lobe), and the 1999 256-entry table's error."""
    rows = [{"m": m, "axis": axis, "error_at_256": table_error(m, axis, 256),
             **{f"entries_{b:g}": entries_for(m, axis, b) for b in budgets}}
            for m in roughness for axis in AXES]
    head = " | ".join(f"entries for {100 * b:g} %" for b in budgets)
    lines = [f"| m | cos δ axis | error at 256 entries | {head} |",
             "|---|---|---|" + "---|" * len(budgets)]
    lines += [f"| {r['m']:g} | {r['axis']} | {100 * r['error_at_256']:.3g} % | " +
              " | ".join(str(r[f"entries_{b:g}"]) for b in budgets) + " |" for r in rows]
    (out / "ts_resolution.md").write_text("\n".join(lines) + "\n")
    return rows


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    rows = speed_error(out, quick)
    sing = singularity(out)
    shadowing(out, 20_000 if quick else 200_000)
    resolution(out)
    print((out / "ts_shadowing.md").read_text())
    print((out / "ts_resolution.md").read_text())
    print((out / "ts_speed_error.md").read_text())
    best = [r for r in rows if r.get("pareto")]
    print("Pareto-best:", ", ".join(f"{r['path']} {r['precision']} {r['size'] or ''}".strip()
                                    for r in best))
    for label in dict.fromkeys(r["tables"] for r in sing):
        band = [r for r in sing if r["tables"] == label and r["pixels"]]
        print(f"{label:38} highlight error by cos β bin (%): " + " ".join(
            f"{100 * r['mean_relative_error']:+.1f}" for r in band))
    if not all(r["finite"] for r in rows):
        print("NaN/Inf in a rendered frame")
        return 1
    if figures:
        for name in ("ts_speed_error.png", "ts_speed_error.md", "ts_singularity.png",
                     "ts_shadowing.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/ts_speed_error.{{csv,md,png}}, ts_singularity.{{csv,png}}, "
          "ts_shadowing.md and ts_resolution.md")
    return 0
