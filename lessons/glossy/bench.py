"""Lesson glossy, the benchmark (`playground bench glossy`): speed against error of every way to
prefilter, side by side in one run, against the float64 brute-force filter — for each method and
exponent at 2 × 128² and 2 × 256² (the source the same size): seconds to prefilter, relative RMS
and max error, and which methods meet the target (≥ 50× and ≤ 1 % for every n); FIS's error
floor (the lookups' blur) with and without the sharpened lobe; then the per-frame cost of a
render from the prefiltered map against filtering per pixel at render time.

The brute force and the pyramid cost the same for every output texel, so they are timed on the
texels inside the rim — at 2 × 256² on every 16th of them (rows and columns every 4th) — and
scaled to the whole map (its guard band too); every method's error is measured on those
texels."""
from __future__ import annotations

import copy
import json
import shutil
import time
from pathlib import Path

import numpy as np

from playground.bench import markdown_table, plot_speed_error, timed_run
from playground.checking import lessons
from playground.checking.sandbox import StudentRun
from playground.checking.submission import Context
from playground.optics import prefilter as pf

HERE = Path(__file__).resolve().parent
EXPONENTS = (1.0, 10.0, 50.0, 200.0)
SAMPLES = (64, 256, 1024)


def _best(fn, repeats=3):
    times, value = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t)
    return min(times), value


def _errors(got, ref) -> dict:
    d = got - ref
    return {"rms": float(np.sqrt(np.mean(d ** 2) / np.mean(ref ** 2))),
            "max": float(np.abs(d).max() / np.abs(ref).max())}


def lobe_sized(ctx, exponent, res, environment="soft_sun", source_res=128) -> np.ndarray:
    """The fast method that meets the lesson's speed target (``playground bench glossy``): a
    paraboloid map (2, res, res, 3) filtered by the student's prefilter() at the lobe's size
    with the samples :func:`prefilter.sized` picks, the lobe sharpened for the lookups' blur,
    then resampled by cubics (:func:`prefilter.resample`). Not cached: the bench times it.
    Here, not in passes.py: the student pack, which holds passes.py, leaves prefilter out."""
    passes = lessons.get("glossy").module("passes")
    side, samples = pf.sized(exponent, res)
    m = passes._prefilter_pass(passes.prefilter_pipeline(ctx, sharpen=True),
                               passes._source_bindings(environment, source_res), exponent,
                               "paraboloid", side, samples, source_res)
    return m if side == res else pf.resample(m, res).astype(np.float32)


def methods(res: int, quick: bool) -> list[dict]:
    lesson = lessons.get("glossy")
    passes, truth = lesson.module("passes"), lesson.module("truth")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    src = truth.source_map("soft_sun", res).astype(np.float64)
    step = 1 if res <= 128 else 4
    x = 2 * (np.arange(res) + 0.5) / res - 1
    disk = np.hypot(x[None, :], x[:, None]) < 1
    pick = np.zeros((2, res, res), bool)
    pick[:, ::step, ::step] = disk[::step, ::step]
    dirs = pf.output_dirs("paraboloid", res)[pick]
    rows = []
    for n in EXPONENTS:
        t = time.perf_counter()
        ref = pf.brute_force(src, n, axis_dirs=dirs)
        # the whole map (guard band too) costs per texel what the picked texels cost
        brute_s = (time.perf_counter() - t) * pick.size / pick.sum()
        rows.append({"res": res, "n": n, "method": "brute force (float64)", "s": brute_s,
                     "rms": 0.0, "max": 0.0, "family": "brute force"})
        s, pyr = _best(lambda: pf.pyramid(src, n, axis_dirs=dirs), 1)
        rows.append({"res": res, "n": n, "method": f"pyramid L{pf.pyramid_level(n, res)} "
                     "(float64)", "s": s * pick.size / pick.sum(), **_errors(pyr, ref),
                     "family": "pyramid"})
        if n == 1:
            s, sh = _best(lambda: pf.sh9_diffuse(pf.sh9_coefficients(src),
                                                 pf.output_dirs("paraboloid", res)), 1)
            rows.append({"res": res, "n": n, "method": "9 SH (float64)", "s": s,
                         **_errors(sh[pick], ref), "family": "9 SH"})
        for k in SAMPLES[:2] if quick else SAMPLES:
            def gpu():                     # the pass itself, not the cache
                pipe = passes.prefilter_pipeline(ctx)
                return passes._prefilter_pass(pipe, passes._source_bindings("soft_sun", res), n,
                                              "paraboloid", res, k, res)
            s, m = _best(gpu)
            rows.append({"res": res, "n": n, "method": f"GPU FIS {k}", "s": s,
                         **_errors(m.astype(np.float64)[pick], ref), "family": f"GPU FIS {k}"})
        side, k = pf.sized(n, res)
        s, m = _best(lambda: lobe_sized(ctx, n, res, "soft_sun", res))
        rows.append({"res": res, "n": n, "method": f"GPU FIS sized (2×{side}², {k} samples"
                     f"{', cubic' if side < res else ''})", "s": s, "family": "GPU FIS sized",
                     **_errors(np.asarray(m, dtype=np.float64)[pick], ref)})
    for r in rows:
        r["speedup"] = next(b["s"] for b in rows if b["n"] == r["n"] and
                            b["method"].startswith("brute")) / r["s"]
    return rows


def blur_floor(res: int, n: float = 200.0, samples: int = 4096) -> list[dict]:
    """FIS's error floor for a narrow lobe: with many samples the plain estimate converges to
    the lobe blurred by the bilinear lookups' tent, not to the brute force; the sharpened lobe
    (prefilter_main.frag's u_sharpen) converges to it."""
    lesson = lessons.get("glossy")
    passes, truth = lesson.module("passes"), lesson.module("truth")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    x = 2 * (np.arange(res) + 0.5) / res - 1
    inside = np.broadcast_to(np.hypot(x[None, :], x[:, None]) < 1, (2, res, res))
    ref = pf.brute_force(truth.source_map("soft_sun", res).astype(np.float64), n,
                         axis_dirs=pf.output_dirs("paraboloid", res)[inside])
    out = []
    for sharpen in (False, True):
        m = passes._prefilter_pass(passes.prefilter_pipeline(ctx, sharpen),
                                   passes._source_bindings("soft_sun", res), n, "paraboloid",
                                   res, samples, res)
        out.append({"res": res, "n": n, "samples": samples, "sharpened": sharpen,
                    **_errors(m.astype(np.float64)[inside], ref)})
    return out


def target_line(rows, res, speedup=50.0, rms=0.01) -> str:
    """Which methods meet the lesson's speed target at 2 × res²: ≥ ``speedup``× the brute force with at most
    ``rms`` relative RMS error for every exponent measured (all ≤ 200)."""
    at = [r for r in rows if r["res"] == res and r["family"] != "brute force"]
    families = dict.fromkeys(r["family"] for r in at)
    met = [f for f in families if len({r["n"] for r in at if r["family"] == f}) == len(EXPONENTS)
           and all(r["speedup"] >= speedup and r["rms"] <= rms for r in at if r["family"] == f)]
    return (f"target at 2×{res}² (≥ {speedup:g}× the brute force and ≤ {100 * rms:g} % relative "
            f"RMS for every n of {', '.join(f'{n:g}' for n in EXPONENTS)}): "
            + (f"met by {', '.join(met)}" if met else "met by no method"))


def frame_cost(size: int, repeats: int) -> list[dict]:
    """ms per frame of torus_glossy_n50 at size²: the maps looked up, against prefilter() per
    pixel at render time (the reflection alone, both ways, so the two compare)."""
    lesson = lessons.get("glossy")
    passes = lesson.module("passes")
    ctx = Context(lesson, lesson.solution_dir, StudentRun(), [])
    out, imgs = [], {}
    for output in ("reflection", "per-pixel"):
        sc = copy.deepcopy(lesson.scene("torus_glossy_n50"))
        sc.width = sc.height = size
        sc.render["output"] = output
        passes.render(sc, ctx)                          # the maps made (and kept) first
        ms, imgs[output] = timed_run(passes.build(sc, ctx), repeats)
        out.append({"output": output, "ms": ms})
    cov = imgs["reflection"][..., 3] > 0
    a, b = imgs["per-pixel"][..., :3][cov], imgs["reflection"][..., :3][cov]
    out[1]["differs_from_map"] = float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b ** 2)))
    return out


def main(out: Path, quick: bool = False, figures: bool = False) -> int:
    out.mkdir(parents=True, exist_ok=True)
    rows = [r for res in ((32, 64) if quick else (128, 256)) for r in methods(res, quick)]
    frames = frame_cost(128 if quick else 512, 3 if quick else 10)
    floor = blur_floor(64 if quick else 128)
    lines = ["# glossy: prefiltering, speed against error (brute force = float64, every source "
             "texel with its exact solid angle)", ""]
    lines += markdown_table(["map", "n", "method", "seconds", "× faster than brute", "rel. RMS",
                             "max"],
                            [[f"2×{r['res']}²", f"{r['n']:g}", r["method"], f"{r['s']:.3g}",
                              f"{r['speedup']:.3g}", f"{100 * r['rms']:.2f} %",
                              f"{100 * r['max']:.2f} %"] for r in rows])
    lines += ["", target_line(rows, 128 if not quick else 64)]
    lines += ["", f"FIS's floor at 2×{floor[0]['res']}², n = {floor[0]['n']:g}, "
              f"{floor[0]['samples']} samples: {100 * floor[0]['rms']:.2f} % relative RMS from the "
              f"brute force as it is, {100 * floor[1]['rms']:.2f} % with the lobe sharpened for the "
              "lookups' blur"]
    lines += ["", "per frame (torus_glossy_n50, the glossy reflection):", ""]
    lines += markdown_table(["render", "ms/frame"], [[f["output"], f"{f['ms']:.2f}"]
                                                     for f in frames])
    lines += ["", f"filtering per pixel costs {frames[1]['ms'] / frames[0]['ms']:.1f}× the "
              f"lookup; its image is {100 * frames[1]['differs_from_map']:.2f} % (rel. RMS) from "
              "the map's"]
    (out / "glossy_timing.md").write_text("\n".join(lines) + "\n")
    (out / "glossy_bench.json").write_text(json.dumps({"prefilter": rows, "frames": frames, "floor": floor},
                                                      indent=1) + "\n")
    at = min(r["res"] for r in rows)              # the size the target is stated at
    plot_speed_error([(f"{r['method'].split(' (')[0]} n{r['n']:g}", 1e3 * r["s"], r["rms"])
                      for r in rows if r["res"] == at and r["family"] != "brute force"],
                     out / "glossy_speed_error.png",
                     f"prefiltering 2×{at}², error against the brute force", floor=1e-3,
                     error="relative RMS error", x="ms to prefilter the map (log)", log_x=True)
    print((out / "glossy_timing.md").read_text())
    if figures:
        (HERE / "figures").mkdir(exist_ok=True)
        for name in ("glossy_timing.md", "glossy_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/glossy_timing.md, glossy_speed_error.png, glossy_bench.json")
    return 0 if all(np.isfinite([r["s"], r["rms"]]).all() for r in rows) else 1
