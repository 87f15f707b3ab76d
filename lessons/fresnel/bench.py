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

from playground.bench import image_errors, markdown_table, plot_speed_error, timed_run
from playground.checking import lessons, sandbox
from playground.checking.submission import Context
from playground.engine import render
from playground.optics import brdf, environment, envmap, mapbuild, metals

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


def irradiance_at(normals, res: int = 512, group: int = 8) -> np.ndarray:
    """E(n)/π of the scenes' environment at each unit normal, float64: the analytic environment
    (``soft_sun_environment``, no map, no float32) at a res² cube's texel centres, weighted by
    their exact solid angles in group × group blocks (``mapbuild.irradiance_at``) — a midpoint
    quadrature; :func:`quadrature_error` measures it."""
    dirs, _ = envmap.texel_dirs("cube", res)
    return mapbuild.irradiance_at(environment.soft_sun_environment(dirs), normals, group)


def fresnel_truth(m, c) -> np.ndarray:
    """(K, 3) float64 F of material table ``m`` at cosines c."""
    if m.get("kind", "dielectric") == "conductor":
        n, k = np.asarray(m["n"], float), np.asarray(m["k"], float)
        return np.stack([brdf.fresnel_conductor(c, n[i], k[i]) for i in range(3)], -1)
    return np.repeat(brdf.fresnel_dielectric(c, float(m.get("eta", 1.5)))[:, None], 3, 1)


def truth(scene, quadrature=(512, 8)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scene in float64 at the rasteriser's own pixel normals: (image (H, W, 4), F (H, W),
    n·v (H, W)) — F exact, Lm the analytic environment along the exact r, Ld = k_d·E(n)/π by
    :func:`irradiance_at`. Nothing of it is a map or a table."""
    g = render.gbuffer(scene)
    cov = g["coverage"]
    n = g["normal"][cov] / np.linalg.norm(g["normal"][cov], axis=1, keepdims=True)
    v = g["view"][cov]
    c = np.clip(np.sum(n * v, axis=1), 0.0, 1.0)
    m = scene.material
    f = fresnel_truth(m, c)
    lm = environment.soft_sun_environment(envmap.reflect(v, n))
    ld = np.asarray(m.get("diffuse", (0, 0, 0)), float) * irradiance_at(n, *quadrature)
    img = np.zeros((scene.height, scene.width, 4))
    img[cov, :3] = f * lm + (ld if m.get("variant", "add") == "add" else (1 - f) * ld)
    img[cov, 3] = 1.0
    fmap, cmap = np.zeros(cov.shape), np.full(cov.shape, np.nan)
    fmap[cov], cmap[cov] = f[:, 0], c
    return img, fmap, cmap


def _measure(lesson, sc, ctx, ref, repeats) -> dict:
    """ms per frame, the image's errors against the float64 image and F's against exact F."""
    img_ref, f_ref, c = ref
    build = lesson.module("passes").build
    ms, img = timed_run(build(sc, ctx), repeats)
    f_img = lesson.module("passes").VIEWS["fresnel"][1](sc, ctx)[..., 0]
    cov = (img_ref[..., 3] > 0) & (img[..., 3] > 0)
    df = np.abs(f_img - f_ref)[cov]
    e = image_errors(img, img_ref)
    return {"ms": ms, **e,
            "F_max": float(df.max()), "F_rms": float(np.sqrt((df ** 2).mean())),
            "F_grazing": float(df[c[cov] < GRAZING].max()),
            "finite": bool(np.isfinite(img).all() and np.isfinite(f_img).all())}


def timing(out: Path, size: int = 512, repeats: int = 30, quadrature=(512, 8)) -> list:
    """ms per frame and error against float64 truth of each variant of one scene, in one run:
    F from tables of several sizes and precisions, F computed per pixel (exact, Schlick), and
    the 1999 two passes on their own mesh."""
    lesson = lessons.get("fresnel")
    base = copy.deepcopy(lesson.scene("glass_sphere_blend"))
    base.width = base.height = size
    ref = truth(base, quadrature)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, glsl in _PER_PIXEL.items():
            folder = Path(tmp) / name
            shutil.copytree(lesson.solution_dir, folder)
            (folder / "fresnel.frag").write_text(f"#define ETA {base.material['eta']:.6f}\n"
                                                 + glsl + _SHADE)
            rows.append({"variant": f"F per pixel, {name}",
                         **_measure(lesson, base, _context(lesson, folder, base), ref, repeats)})
        for n, prec in ((16, "float32"), (64, "float32"), (256, "float32"), (64, "uint8")):
            sc = copy.deepcopy(base)
            sc.table.update(size=n, precision=prec)
            rows.append({"variant": f"F from a table of {n} ({prec})",
                         **_measure(lesson, sc, _context(lesson, lesson.solution_dir, sc), ref,
                                    repeats)})
    fixed = copy.deepcopy(lesson.scene("fixed_glass_sphere_blend"))
    fixed.width = fixed.height = size
    pixel = copy.deepcopy(fixed)
    pixel.render["path"] = "pixel"
    ctx = _context(lesson, lesson.solution_dir, fixed)
    ref_mesh = truth(fixed, quadrature)
    rows += [{"variant": "48 × 24 sphere, per pixel", **_measure(lesson, pixel, ctx, ref_mesh,
                                                                 repeats)},
             {"variant": "48 × 24 sphere, the 1999 two passes",
              **_measure(lesson, fixed, ctx, ref_mesh, repeats)}]
    lines = markdown_table(
        [f"{size}², median of {repeats} frames", "ms/frame", "mean rel. error", "RMS", "99th pct",
         "max", "F: RMS abs", "F: max abs", f"F: max abs, n·v < {GRAZING}"],
        [[r["variant"], f"{r['ms']:.2f}", *(f"{r[k]:.2e}" for k in ("mean", "rms", "p99", "max")),
          *(f"{r[k]:.1e}" for k in ("F_rms", "F_max", "F_grazing"))] for r in rows])
    lines += ["", "Against float64 truth at the rasteriser's own pixel normals (glass_sphere_blend, "
              "η 1.5; the 1999 rows on their 48 × 24 mesh): the image against exact F, the "
              "analytic environment along the exact r and E(n)/π by quadrature (the error of the "
              "image is mostly the 64² environment cube's, the same in every row); F alone "
              "against the exact term, from the same variant rendered in the white furnace "
              "without its diffuse term (then its image is F)."]
    (out / "fresnel_timing.md").write_text("\n".join(lines) + "\n")
    (out / "fresnel_timing.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    return rows


def quadrature_error(res: int, group: int) -> float:
    """How far :func:`irradiance_at` (res, group) is from a 4× finer quadrature (1024², 4 × 4
    blocks), relative, max over 64 normals: the float64 reference's own error."""
    n = environment.directions(np.random.default_rng(1).normal(size=(64, 3)))
    a, b = irradiance_at(n, res, group), irradiance_at(n, 1024, 4)
    return float((np.abs(a - b).max(-1) / b.max(-1)).max())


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
    quad = (256, 4) if quick else (512, 8)
    rows = timing(out, size=128 if quick else 512, repeats=5 if quick else 30, quadrature=quad)
    with open(out / "fresnel_timing.md", "a") as f:
        f.write(f"\nE(n)/π by quadrature over {quad[0]}² texels per face in {quad[1]} × "
                f"{quad[1]} blocks" + (" (its error is measured in the full run)" if quick else
                f", within {100 * quadrature_error(*quad):.2g} % of a 4× finer one") + ".\n")
    plot_speed_error([(r["variant"], r["ms"], r["F_rms"]) for r in rows],
                     out / "fresnel_speed_error.png",
                     "Fresnel: speed against error vs float64 (512², llvmpipe)",
                     error="F: RMS abs. error")
    print((out / "fresnel_timing.md").read_text())
    finite &= all(r["finite"] and np.isfinite([r["ms"], r["mean"], r["F_max"]]).all()
                  for r in rows)
    if figures:
        (HERE / "figures").mkdir(exist_ok=True)
        for name in ("fresnel_speed_error.md", "fresnel_timing.md", "fresnel_speed_error.png"):
            shutil.copy(out / name, HERE / "figures" / name)
    print(f"wrote {out}/fresnel_speed_error.md, fresnel_timing.md, fresnel_speed_error.png")
    return 0 if finite else 1
