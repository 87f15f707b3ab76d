"""Lesson fresnel, the benchmark (`playground bench fresnel`): the error of F as a 1D table
against the exact float64 Fresnel reflectance, by table size and texel precision, and Schlick's
approximation against the exact term (numpy; the table lookup emulated as GL does it: texels
rounded to their format, texel centres on c = 0 and c = 1, GL_LINEAR); then speed against error
on the GPU at 512²: F from the table against F computed per pixel (exact and Schlick), table
sizes and 8-bit texels, and the 1999 two passes against the per-pixel path."""
from __future__ import annotations

import copy
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from playground.bench import image_errors, plot_speed_error, timed_run
from playground.checking import lessons, sandbox
from playground.checking.submission import Context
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


# F per pixel instead of from the table, for the timing only (η of the scene, glass_sphere_blend)
_PER_PIXEL = {
    "exact": """float fresnel_of(float c) {
        float k = 1.0 - (1.0 - c * c) / (ETA * ETA), ct = sqrt(max(k, 0.0));
        float rs = (c - ETA * ct) / (c + ETA * ct), rp = (ETA * c - ct) / (ETA * c + ct);
        return 0.5 * (rs * rs + rp * rp);
    }""",
    "schlick": """float fresnel_of(float c) {
        float f0 = (ETA - 1.0) * (ETA - 1.0) / ((ETA + 1.0) * (ETA + 1.0));
        return f0 + (1.0 - f0) * pow(1.0 - c, 5.0);
    }""",
}
_SHADE = """
vec3 shade(vec3 n, vec3 v) {
    n = normalize(n);
    vec3 F = vec3(fresnel_of(clamp(dot(n, v), 0.0, 1.0)));
    vec3 Lm = env_radiance(reflect(-v, n)), Ld = u_diffuse * env_irradiance(n);
    return u_variant == 0 ? F * Lm + Ld : F * Lm + (1.0 - F) * Ld;
}
"""


def _context(lesson, folder, scene):
    run = sandbox.run(lesson, folder, [scene], ["fresnel.py"])
    return Context(lesson, folder, run, [])


def _errors(img, ref):
    e = image_errors(img, ref)
    return tuple(e[k] for k in ("mean", "p99", "max"))


def timing(out: Path, size: int = 512, repeats: int = 30) -> list[dict]:
    """ms per frame and error of each variant of one scene, in one run: the per-pixel exact F
    is the reference of the table and Schlick variants, the per-pixel path of the 1999 one."""
    lesson = lessons.get("fresnel")
    base = copy.deepcopy(lesson.scene("glass_sphere_blend"))
    base.width = base.height = size
    rows, imgs = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, glsl in _PER_PIXEL.items():
            folder = Path(tmp) / name
            shutil.copytree(lesson.solution_dir, folder)
            (folder / "fresnel.frag").write_text(f"#define ETA {base.material['eta']:.6f}\n"
                                                 + glsl + _SHADE)
            ms, imgs[name] = timed_run(lesson.module("passes").build(
                base, _context(lesson, folder, base)), repeats)
            rows.append({"variant": f"F per pixel, {name}", "ms": ms, "image": name})
        for n, prec in ((16, "float32"), (64, "float32"), (256, "float32"), (64, "uint8")):
            sc = copy.deepcopy(base)
            sc.table.update(size=n, precision=prec)
            ms, imgs[(n, prec)] = timed_run(lesson.module("passes").build(
                sc, _context(lesson, lesson.solution_dir, sc)), repeats)
            rows.append({"variant": f"F from a table of {n} ({prec})", "ms": ms,
                         "image": (n, prec)})
    for r in rows:
        r["error"] = _errors(imgs[r["image"]], imgs["exact"])
    fixed = copy.deepcopy(lesson.scene("fixed_glass_sphere_blend"))
    fixed.width = fixed.height = size
    pixel = copy.deepcopy(fixed)
    pixel.render["path"] = "pixel"
    ctx = _context(lesson, lesson.solution_dir, fixed)
    ms_p, img_p = timed_run(lesson.module("passes").build(pixel, ctx), repeats)
    ms_f, img_f = timed_run(lesson.module("passes").build(fixed, ctx), repeats)
    rows += [{"variant": "48 × 24 sphere, per pixel", "ms": ms_p, "error": (0.0, 0.0, 0.0)},
             {"variant": "48 × 24 sphere, the 1999 two passes", "ms": ms_f,
              "error": _errors(img_f, img_p)}]
    lines = [f"| {size}², median of {repeats} frames | ms/frame | mean rel. error | 99th pct "
             "| max |", "|---|---|---|---|---|"]
    lines += [f"| {r['variant']} | {r['ms']:.2f} | {r['error'][0]:.2e} | {r['error'][1]:.2e} | "
              f"{r['error'][2]:.2e} |" for r in rows]
    lines += ["", "Errors of the table and Schlick variants against F computed exactly per "
              "pixel (glass_sphere_blend, η 1.5), of the 1999 passes against the per-pixel path "
              "of the same mesh (fixed_glass_sphere_blend)."]
    (out / "fresnel_timing.md").write_text("\n".join(lines) + "\n")
    (out / "fresnel_timing.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    return rows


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
    rows = timing(out, size=128 if quick else 512, repeats=5 if quick else 30)
    plot_speed_error([(r["variant"], r["ms"], r["error"][0]) for r in rows],
                     out / "fresnel_speed_error.png", "Fresnel: speed against error (512², llvmpipe)")
    print((out / "fresnel_timing.md").read_text())
    finite &= all(np.isfinite(r["error"]).all() and np.isfinite(r["ms"]) for r in rows)
    if figures:
        (HERE / "figures").mkdir(exist_ok=True)
        for name in ("fresnel_speed_error.md", "fresnel_timing.md", "fresnel_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/fresnel_speed_error.md, fresnel_timing.md, fresnel_speed_error.png")
    return 0 if finite else 1
