"""Render lesson scenes in Mitsuba 3, an independent renderer, for tests/test_fidelity_mitsuba.py.

    .venv/bin/pip install mitsuba && .venv/bin/python tools/mitsuba_refs.py
    .venv/bin/python tools/mitsuba_refs.py --compare     # the comparison table (no Mitsuba needed)

Mitsuba is optional, like pyrender: the EXRs this writes are committed (tests/fidelity/mitsuba/,
with meta.json: the Mitsuba version, variant and sampling), so the test runs without it. For each
scene it writes two half-float images of the same mesh (the playground's own triangles and vertex
normals, as PLY) under the scene's camera and directional light, one ray through each pixel's
centre (a stratified sampler with one unjittered sample: the rasteriser's sample point, no noise):

* ``<scene>.diffuse.exr``: a Lambertian BSDF with reflectance 1, i.e. L = E cos α / π;
* ``<scene>.specular.exr``: Mitsuba's ``roughconductor``, Beckmann with α = m, Fresnel of index
  η with k = 0 (the dielectric's), i.e. L = E F D G / (4 cos β) with Mitsuba's exact Smith G and
  the modern D (which has the 1/π).

Conversions to the lesson's model L = k_a + L_i (k_d cos α + k_s F D G / (π cos β)) with the
paper's D (no 1/π): E = L_i (the light's colour is its irradiance), k_d = ρ/π, so the diffuse
image is multiplied by π k_d, and the paper's π form is exactly 4 × the modern microfacet BRDF,
so the specular image is multiplied by 4 k_s. Mitsuba's ``directional`` emitter takes the
direction light travels in: −l.
"""
from __future__ import annotations

import copy
import datetime
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from playground.checking import lessons  # noqa: E402
from playground.checking.sandbox import StudentRun  # noqa: E402
from playground.checking.submission import Context  # noqa: E402
from playground.engine import images, render  # noqa: E402
from playground.optics import brdf  # noqa: E402

OUT = REPO / "tests" / "fidelity" / "mitsuba"
SCENES = [("torrance-sparrow", "sphere_m030_grazing"), ("torrance-sparrow", "torus_m010"),
          ("torrance-sparrow", "torus_m050"), ("envmaps", "mirror_cube")]
# an envmaps scene is rendered in the probes' environment: smooth (a bilinear lat-long image and
# the exact function then agree away from nothing), bright in one place and asymmetric in x, y
# and z, so that a convention turned or mirrored anywhere shows
MIRROR_MAP = {"environment": "probe"}
VARIANT = "scalar_rgb"


def _sensor(mi, sc, cam):
    spec = sc.camera
    T = mi.ScalarTransform4f
    eye, target = spec["eye"], spec.get("target", [0.0, 0.0, 0.0])
    up = spec.get("up", [0.0, 1.0, 0.0])
    film = {"type": "hdrfilm", "width": sc.width, "height": sc.height, "pixel_format": "rgba",
            "rfilter": {"type": "box"}}
    sampler = {"type": "stratified", "sample_count": 1, "jitter": False}
    if cam.orthographic:
        hh = float(spec.get("half_height", 1.5))
        hw = hh * sc.width / sc.height
        # Mitsuba's orthographic sensor sees [-1, 1]² of its local frame: scaled to the view
        return {"type": "orthographic", "film": film, "sampler": sampler,
                "to_world": T().look_at(origin=eye, target=target, up=up) @ T().scale([hw, hh, 1]),
                "near_clip": 1e-3, "far_clip": 1e3}
    return {"type": "perspective", "film": film, "sampler": sampler, "fov_axis": "y",
            "fov": float(spec.get("fov_y", 45.0)),
            "to_world": T().look_at(origin=eye, target=target, up=up)}


ENV_WIDTH = 4096                  # the lat-long image Mitsuba's envmap gets: 0.09° texels


def _write(path: Path, img) -> None:
    """Half-float EXR; an existing file with the same half floats is kept, bytes and all."""
    if path.is_file():
        old = images.read(path)
        if old.shape == img.shape and np.array_equal(
                old, np.asarray(img, dtype=np.float16).astype(np.float32), equal_nan=True):
            return
    images.write(path, img, half=True)


def mitsuba_latlong(env, width: int = ENV_WIDTH) -> np.ndarray:
    """An environment function as a lat-long image in Mitsuba 3's convention (environment.py,
    LATLONG_CONVENTIONS: u = atan2(d.x, −d.z)/2π at column centres, θ = acos(d.y) at rows from
    pole to pole, v = i/(H − 1)), each texel the environment at its own direction."""
    h = width // 2
    phi = 2 * np.pi * (np.arange(width) + 0.5) / width
    theta = np.pi * np.arange(h) / (h - 1)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    d = np.stack(np.broadcast_arrays(st * np.sin(phi), ct, -st * np.cos(phi)), -1)
    return np.asarray(env(d), dtype=np.float32)


def _mirror_scene(name):
    return lessons.get("envmaps").module("passes").variant(name, map=MIRROR_MAP)


def render_mirror(mi, sc, name, folder: Path) -> dict:
    """An envmaps scene: a perfect mirror (Mitsuba's conductor, material "none": reflectance 1)
    in the probes' environment, given to Mitsuba as a lat-long image in its own convention."""
    sc = _mirror_scene(name)
    calls = lessons.get("envmaps").module("calls")
    env = calls.env_function(calls.map_spec(sc))
    s = render.setup(sc)
    ply = folder / f"{name}.ply"
    s.mesh.to_trimesh().export(ply, vertex_normal=True)
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 0, "bsdf_samples": 1},
        "sensor": _sensor(mi, sc, s.camera),
        "sky": {"type": "envmap", "bitmap": mi.Bitmap(mitsuba_latlong(env))},
        "shape": {"type": "ply", "filename": str(ply), "face_normals": False,
                  "bsdf": {"type": "conductor", "material": "none"}},
    })
    img = np.array(mi.render(scene), dtype=np.float32)
    _write(OUT / f"{name}.mirror.exr", img)
    return {"mirror": f"{name}.mirror.exr"}


def render_scene(mi, lesson_id, name, folder: Path) -> dict:
    lesson = lessons.get(lesson_id)
    sc = lesson.scene(name)
    if lesson_id == "envmaps":
        return render_mirror(mi, sc, name, folder)
    s = render.setup(sc)
    ply = folder / f"{name}.ply"
    s.mesh.to_trimesh().export(ply, vertex_normal=True)
    light = s.lights[0]
    m = float(sc.material["roughness"])
    bsdfs = {"diffuse": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [1, 1, 1]}},
             "specular": {"type": "roughconductor", "distribution": "beckmann", "alpha": m,
                          "eta": float(sc.material.get("eta", 1.5)), "k": 0.0,
                          "sample_visible": False}}
    shapes = {"": {"type": "ply", "filename": str(ply), "face_normals": False}}
    if sc.mesh.get("kind") == "sphere" and "instances" not in sc.mesh:
        # the exact sphere too: what the mesh's interpolated normals cost (the tessellation)
        shapes[".analytic"] = {"type": "sphere", "radius": float(sc.mesh.get("radius", 1.0)),
                               "center": [0.0, 0.0, 0.0]}
    out = {}
    for shape_name, shape in shapes.items():
        for part, bsdf in bsdfs.items():
            scene = mi.load_dict({
                "type": "scene",
                "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
                "sensor": _sensor(mi, sc, s.camera),
                "sun": {"type": "directional", "direction": (-light.direction).tolist(),
                        "irradiance": {"type": "rgb", "value": light.color.tolist()}},
                "shape": {**shape, "bsdf": bsdf},
            })
            img = np.array(mi.render(scene), dtype=np.float32)        # (H, W, 4), top row first
            path = OUT / f"{name}{shape_name}.{part}.exr"
            _write(path, img)
            out[f"{part}{shape_name}"] = path.name
    return out


def _inner(mask):
    out = mask.copy()
    for shift in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        out &= np.roll(mask, shift, (0, 1))
    return out


def _mitsuba(name, shape=""):
    return (images.read(OUT / f"{name}{shape}.{part}.exr").astype(np.float64) for part in
            ("diffuse", "specular"))


def _composed(mat, md, ms):
    """Mitsuba's Lambert and microfacet images as the lesson's model composes them."""
    return np.asarray(mat.get("ambient", [0, 0, 0])) + np.pi * np.asarray(mat["diffuse"]) * \
        md[..., :3] + 4 * np.asarray(mat["specular"]) * ms[..., :3]


def _relative(ours, theirs, where):
    """Per pixel |ours − theirs| (largest channel) relative to theirs (largest channel)."""
    return np.abs(ours - theirs).max(-1)[where] / theirs.max(-1)[where]


def _spec_exact(sc):
    m, eta = sc.material["roughness"], sc.material.get("eta", 1.5)

    def radiance(n, l, v, light):                     # Mitsuba's: F D_modern G / (4 cos β)
        h = brdf.half_vector(l, v)
        ca, cb = np.sum(n * l, 1), np.sum(n * v, 1)
        g = brdf.smith_beckmann_g1(np.maximum(ca, 0), m) * \
            brdf.smith_beckmann_g1(np.maximum(cb, 0), m)
        f = brdf.fresnel_dielectric(np.sum(h * l, 1), eta) * brdf.beckmann(np.sum(n * h, 1), m)
        lit = (ca > 0) & (cb > 0)
        x = np.where(lit, f * g / (4 * np.pi * np.where(lit, cb, 1.0)), 0.0)
        return light.color * x[:, None]
    return radiance

def compare_mirror(name) -> dict:
    """An envmaps scene (in the probes' environment) against Mitsuba's mirror: the project's
    exact mirror image (float64 environment at each pixel's exact reflection vector,
    passes.exact), and the lesson's render through the scene's own cube map and a 512² one."""
    lesson = lessons.get("envmaps")
    passes = lesson.module("passes")
    sc = _mirror_scene(name)
    theirs = images.read(OUT / f"{name}.mirror.exr").astype(np.float64)
    exact = passes.exact(sc)
    cov = theirs[..., 3] > 0.5
    out = {"coverage_same": bool(np.array_equal(cov, exact[..., 3] > 0))}
    where = _inner(cov)
    out["exact_mirror"] = _relative(exact[..., :3], theirs[..., :3], where)
    out["gl_scene_map"] = _relative(passes.render_with(sc)[..., :3].astype(np.float64),
                                    theirs[..., :3], where)
    fine = passes.variant(name, map={**MIRROR_MAP, "res": 512})
    out["gl_cube_512"] = _relative(passes.render_with(fine)[..., :3].astype(np.float64),
                                   theirs[..., :3], where)
    return out


def compare(name) -> dict:
    """Ours against Mitsuba's EXRs for one scene (no Mitsuba needed): per pixel relative errors
    (largest channel) of the float64 Lambert and microfacet lobe (exact Smith G) at the
    rasteriser's normals, and of the lesson's GL render with exact-G and Smith–Schlick T2
    tables against the composed image; over pixels away from silhouettes and the terminator.
    Also whether the coverage is the same, and for a sphere what its mesh costs: Mitsuba's mesh
    image against Mitsuba's exact sphere ("tessellation"), and the lesson's render with
    ``[mesh] normals = "exact"`` against that exact sphere."""
    meta = json.loads((OUT / "meta.json").read_text())
    if meta["scenes"][name]["lesson"] == "envmaps":
        return compare_mirror(name)
    lesson = lessons.get("torrance-sparrow")
    passes, calls, truth = (lesson.module(n) for n in ("passes", "calls", "truth"))
    sc = lesson.scene(name)
    mat = sc.material
    md, ms = _mitsuba(name)
    diffuse = render.per_pixel(sc, lambda n, l, v, light: light.color *
                               np.maximum(np.sum(n * l, 1), 0)[:, None] / np.pi)
    spec = render.per_pixel(sc, _spec_exact(sc))
    cov = md[..., 3] > 0.5
    lit = _inner(cov) & _inner(md[..., :3].max(-1) > 0)
    out = {"coverage_same": bool(np.array_equal(cov, diffuse[..., 3] > 0))}
    for part, ours, theirs in (("lambert", diffuse, md), ("lobe", spec, ms)):
        where = lit & (theirs[..., :3].max(-1) > 1e-3 * theirs[..., :3].max())
        out[part] = _relative(ours[..., :3], theirs[..., :3], where)
    ref = _composed(mat, md, ms)
    exact_sc = None
    if (OUT / f"{name}.analytic.diffuse.exr").is_file():
        ad, as_ = _mitsuba(name, ".analytic")
        both = lit & _inner(ad[..., 3] > 0.5) & _inner(ad[..., :3].max(-1) > 0)
        exact_ref = _composed(mat, ad, as_)
        out["tessellation"] = _relative(ref, exact_ref, both)
        exact_sc = copy.deepcopy(sc)                     # the same scene, exact sphere normals
        exact_sc.mesh = {**sc.mesh, "normals": "exact"}
    k1, k2, (m, eta, size) = calls.table_keys(sc)
    c = calls.grid(size)
    for g, t2 in (("gl_exact_g", brdf.t2_exact(c[:, None], c[None, :], m)),
                  ("gl_schlick_g", truth.t2_truth(m, size))):
        ctx = Context(lesson, lesson.solution_dir,
                      StudentRun(outputs={k1: truth.t1_truth(m, eta, size), k2: t2}), [])
        img = passes.render(sc, ctx)[..., :3].astype(np.float64)
        out[g] = _relative(img, ref, lit) if np.isfinite(img).all() else np.array([np.inf])
        if exact_sc is not None and g == "gl_exact_g":
            img = passes.render(exact_sc, ctx)[..., :3].astype(np.float64)
            out["gl_exact_g_exact_normals"] = _relative(img, exact_ref, both)
    return out


def report() -> str:
    """The comparison as a Markdown table (``tools/mitsuba_refs.py --compare``)."""
    lines = ["| scene | m | what | pixels | mean | p99 | max | over 2 % |",
             "|---|---|---|---|---|---|---|---|"]
    meta = json.loads((OUT / "meta.json").read_text())
    for name, about in meta["scenes"].items():
        m = lessons.get(about["lesson"]).scene(name).material.get("roughness", "mirror")
        for what, rel in compare(name).items():
            if what == "coverage_same":
                continue
            lines.append(f"| {name} | {m} | {what} | {rel.size} | {100 * rel.mean():.3f} % | "
                         f"{100 * np.percentile(rel, 99):.2f} % | {100 * rel.max():.2f} % | "
                         f"{100 * (rel > 0.02).mean():.2f} % |")
    return "\n".join(lines)


def main() -> int:
    if "--compare" in sys.argv:
        print(report())
        return 0
    try:
        import mitsuba as mi
    except ImportError:
        print("Mitsuba 3 is not installed: `.venv/bin/pip install mitsuba` (it is optional; the "
              "committed EXRs serve the tests without it).", file=sys.stderr)
        return 2
    mi.set_variant(VARIANT)
    OUT.mkdir(parents=True, exist_ok=True)
    meta = {"mitsuba": mi.__version__, "variant": VARIANT, "spp": 1,
            "environment": f"lat-long {ENV_WIDTH} × {ENV_WIDTH // 2}, Mitsuba's convention",
            "sampler": "stratified, one unjittered sample per pixel (its centre)",
            "integrator": "direct", "made": datetime.datetime.now(datetime.timezone.utc)
            .isoformat(timespec="seconds"), "scenes": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for lesson_id, name in SCENES:
            meta["scenes"][name] = {"lesson": lesson_id, **render_scene(mi, lesson_id, name,
                                                                         Path(tmp))}
            print("wrote", ", ".join(str(OUT / f) for f in meta["scenes"][name].values()
                                      if f != lesson_id))
    (OUT / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
