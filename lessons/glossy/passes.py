"""Lesson glossy, the passes: the student's prefilter() run over every texel of a paraboloid or
cube map (one pass a lobe, only the lobes a scene uses), the shading pass that looks the maps up
(the student's shade()), and the GPU probes of the student's functions."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from playground.checking.submission import render_view
from playground.engine import cache, gpu
from playground.engine import render as rnd
from playground.engine.passes import CubeTexture, Pass, Pipeline, Sampler, Source, Target, \
    Texture, TextureArray, kept, run

from .truth import fresnel_table, source_map

HERE = Path(__file__).resolve().parent
SOURCE_RES = 128                  # the scenes' source paraboloid, a half
FRESNEL_SIZE = 256
DIFFUSE_RES = 32                  # E/π varies as slowly as its cosine lobe: 32² a map image does
#                                   (and every scene of a check shares it)
SIGNATURES = {"phong_lobe": ("float", "float c, float n"),
              "sample_lobe": ("vec3", "vec2 u, float n"),
              "sample_lod": ("float", "float pdf, int count, float texel_omega"),
              "prefilter": ("vec3", "vec3 r, float n"), "shade": ("vec3", "vec3 n, vec3 v")}
# the defaults of the scene keys [material] and [prefilter] (scene_format.py declares the keys
# with these values; a render reads them from here, without the schema's msgspec)
MATERIAL = {"reflect_exponent": 50.0, "transmit_exponent": 50.0, "eta": 1.5, "transmissive": False,
            "thin": False, "albedo": (0.0, 0.0, 0.0)}
PREFILTER = {"kind": "paraboloid", "res": 64, "samples": 64}
KIND_ID = {"paraboloid": 0, "cube": 1}
IMAGES = {"paraboloid": 2, "cube": 6}


def student_glsl(ctx) -> Source:
    """glossy.frag, once its five functions are there with the starter's signatures."""
    return ctx.glsl_with("glossy.frag", SIGNATURES)


def _pipeline(ctx, main, vertex=None, probe=False, defines=()) -> Pipeline:
    return rnd.lesson_pipeline(HERE / "shaders", student_glsl(ctx), main, vertex, probe, defines)


# ---- the source environment ---------------------------------------------------------------------
_SOURCES: dict = {}
_SOURCE_DIGESTS: dict = {}        # (name, res) -> the source texels' digest (the maps' cache key)


def source_texture(environment="soft_sun", res=SOURCE_RES):
    """The source paraboloid's two halves as one mip-mapped texture array, made once per
    process."""
    key = (environment, res)
    if key not in _SOURCES:
        halves = source_map(environment, res)
        _SOURCES[key] = TextureArray(halves, mipmaps=True)
        _SOURCE_DIGESTS[key] = hashlib.sha256(np.asarray(halves).tobytes()).hexdigest()
    return _SOURCES[key]


def set_source(name, halves) -> None:
    """Make a source of one's own (2, res, res, 3), res a power of two, known as ``name`` to
    :func:`prefiltered` (tests: a single bright texel, a constant map)."""
    halves = np.asarray(halves, dtype=np.float32)
    old = _SOURCES.pop((name, halves.shape[1]), None)
    if old is not None:
        old.release()
    _SOURCES[(name, halves.shape[1])] = TextureArray(halves, mipmaps=True)
    _SOURCE_DIGESTS[(name, halves.shape[1])] = hashlib.sha256(halves.tobytes()).hexdigest()


def _source_bindings(environment, res) -> dict:
    return {"u_source": (source_texture(environment, res), Sampler("trilinear"))}


# ---- prefiltering: the student's prefilter() over every texel of a map --------------------------
def prefiltered(ctx, exponent, kind="paraboloid", res=64, samples=64, environment="soft_sun",
                source_res=SOURCE_RES) -> np.ndarray:
    """The map P_n the student's prefilter() makes: (2, res, res, 3) paraboloid halves, top row
    first, guard band included, or (6, res, res, 3) cube faces in the README's layout; float32.
    Cached (memory and disk, :mod:`playground.engine.cache`) keyed by the GLSL that makes it
    (the student's file and the lesson's), the renderer, source, lobe, resolution and sample
    count: a scene re-render does not re-filter, an edit of the student's file does."""
    pipe = prefilter_pipeline(ctx)
    code = hashlib.sha256("\0".join(src.text for src in pipe.fragment).encode()).hexdigest()
    # the source first, cached or not: a student pack's recording must see it asked for, and
    # the key names it by its texels' digest
    textures = _source_bindings(environment, source_res)
    key = {"method": "gpu-fis", "glsl": code, "renderer": gpu.info(),
           "source": [environment, int(source_res), _SOURCE_DIGESTS[(environment, source_res)]],
           "lobe": "phong", "exponent": float(exponent), "kind": kind, "res": int(res),
           "samples": int(samples)}
    return cache.cached("glossy-maps", key, lambda: _prefilter_pass(
        pipe, textures, exponent, kind, res, samples, source_res), volatile=True)


def prefilter_pipeline(ctx, sharpen: bool = False) -> Pipeline:
    """The prefilter pass's pipeline; ``sharpen`` makes up for the bilinear lookups' blur
    (prefilter_main.frag; the benchmark's lobe-sized method), which the scenes' maps do not.
    The output map's kind stays a uniform: one program filters paraboloids and cubes alike, where
    a constant of it made a second program for LLVM to compile on every edit of the student's
    file (about 0.1 s on llvmpipe) to save a few instructions a texel beside the sample loop."""
    return _pipeline(ctx, "prefilter_main.frag", vertex=(rnd.FULLSCREEN_VERT,)).specialised(
        {"u_sharpen": int(sharpen)})


def _prefilter_pass(pipe, textures, exponent, kind, res, samples, source_res) -> np.ndarray:
    images = IMAGES[kind]
    target = Target(images * res, res, depth=False)
    try:
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False, textures=textures,
                 uniforms={"u_out_kind": KIND_ID[kind], "u_out_res": int(res),
                           "u_exponent": float(exponent), "u_samples": int(samples),
                           "u_source_res": float(source_res)}))
        img = target.read()[..., :3]
    finally:
        target.release()
    out = np.stack(np.split(img, images, axis=1))
    return np.ascontiguousarray(out if kind == "paraboloid" else out[:, ::-1])


def _fresnel_texture(eta) -> Texture:
    """The Fresnel table for ``eta`` as a texture, made once and kept (scenes and probes)."""
    eta = float(eta)
    return kept(("glossy-fresnel", eta), lambda: Texture(fresnel_table(eta, FRESNEL_SIZE)[None]))


def _map_bindings(name, arr, kind) -> tuple:
    """(the map's textures ..., their bindings)."""
    if kind == "cube":
        tex = CubeTexture(arr)
        return tex, {f"u_{name}_cube": (tex, Sampler("linear"))}
    halves = TextureArray(arr)
    return halves, {f"u_{name}_map": (halves, Sampler("linear"))}


_DUMMIES: dict = {}


def _unused_bindings(textures) -> dict:
    """1-texel stand-ins for the samplers a scene leaves unused: GL refuses to draw where two
    samplers of different types (2D, cube) share a unit, as unset ones do (unit 0)."""
    if not _DUMMIES:
        _DUMMIES["halves"] = TextureArray(np.zeros((2, 1, 1, 3)))
        _DUMMIES["cube"] = CubeTexture(np.zeros((6, 1, 1, 3)))
    out = {}
    for name in ("reflection", "transmission", "diffuse"):
        if f"u_{name}_cube" not in textures:
            out[f"u_{name}_cube"] = (_DUMMIES["cube"], Sampler("nearest"))
        if f"u_{name}_map" not in textures:
            out[f"u_{name}_map"] = (_DUMMIES["halves"], Sampler("nearest"))
    return out


def lobes(scene) -> dict:
    """The maps a scene samples, name -> exponent: glossy reflection always, transmission for
    glass, the diffuse map (exponent 1) for an opaque object with an albedo."""
    m = {**MATERIAL, **scene.material}
    used = {"reflection": m["reflect_exponent"]}
    if m["transmissive"]:
        used["transmission"] = m["transmit_exponent"]
    elif any(m["albedo"]):
        used["diffuse"] = 1.0
    return used


def build(scene, ctx):
    """The passes of one scene: its maps prefiltered (the student's prefilter(), only the lobes
    the scene uses), then the shading pass; (passes, target, resources to release)."""
    s = rnd.setup(scene)
    m = {**MATERIAL, **scene.material}
    p = {**PREFILTER, **scene.extra.get("prefilter", {})}
    maps = {name: prefiltered(ctx, n, p["kind"], DIFFUSE_RES if name == "diffuse" else p["res"],
                              p["samples"]) for name, n in lobes(scene).items()}
    # the table and the maps' textures are kept while their arrays are (a re-render draws)
    textures = {"u_fresnel": (_fresnel_texture(m["eta"]), Sampler("linear"))}
    for name, arr in maps.items():
        *_, bind = kept(("glossy-map", name, p["kind"]),
                        lambda name=name, arr=arr: _map_bindings(name, arr, p["kind"]), pins=(arr,))
        textures.update(bind)
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    own = [target]
    uniforms = {**s.uniforms(), "u_eta": float(m["eta"]), "u_thin": int(m["thin"]),
                "u_transmissive": int(m["transmissive"]), "u_albedo": tuple(m["albedo"]),
                "u_fresnel_size": float(FRESNEL_SIZE),
                "u_output": OUTPUTS.index(scene.render.get("output", "shade")),
                "u_samples": int(p["samples"]), "u_source_res": float(SOURCE_RES),
                "u_reflect_exponent": float(m["reflect_exponent"])}
    textures.update(_source_bindings("soft_sun", SOURCE_RES))
    textures.update(_unused_bindings(textures))
    output = scene.render.get("output", "shade")
    defines = (("CUBE_MAPS",) if p["kind"] == "cube" else ()) + \
        (("PER_PIXEL",) if output == "per-pixel" else ())
    # the switches a scene fixes are constants of its pipeline: no branch left on them
    pipe = _pipeline(ctx, "pixel_main.frag", defines=defines).specialised(
        {**s.constants(), **{k: uniforms[k] for k in ("u_output", "u_transmissive", "u_thin")}})
    passes = [Pass(pipe, target,
                   rnd.gpu_geometry(s.mesh), uniforms=uniforms, textures=textures, cull=s.cull)]
    ctx.stats[scene.name] = {"maps": {k: f"{p['kind']} {len(maps[k][0])}², n = {v:g}"
                                      for k, v in lobes(scene).items()},
                             "samples": int(p["samples"]), "passes": len(maps) + 1}
    return passes, target, own


def render(scene, ctx) -> np.ndarray:
    return rnd.run_passes(build(scene, ctx))


OUTPUTS = ("shade", "reflection", "below", "fresnel", "per-pixel")

# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {
    "reflection": ("your glossy reflection alone: glossy_reflection(r), unweighted",
                   render_view(render, output="reflection")),
    "below": ("what lies under the reflection: the transmission or the diffuse term, unweighted",
              render_view(render, output="below")),
    "fresnel": ("Fresnel's F as grey: 0 black, 1 white", render_view(render, output="fresnel")),
}


# ---- the probes -----------------------------------------------------------------------------------
def probe(ctx, which: int, a, b, uniforms=None) -> np.ndarray:
    """One of the student's functions on rows of inputs (a pixel each): 0 phong_lobe(a.x, a.y),
    1 sample_lobe(a.xy, a.z), 2 sample_lod(a.x, int(a.y), a.z), 3 shade(n = a, v = b) with the
    probe's analytic maps and ``uniforms``; (K, 3) float64."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    pipe = _pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,), probe=True)
    target = Target(len(a), 1, depth=False)
    pad = lambda x: np.concatenate([x, np.zeros((len(x), 4 - x.shape[1]))], 1)   # noqa: E731
    texs = {"u_probe_a": Texture(pad(a)[None].astype(np.float32)),
            "u_probe_b": Texture(pad(b)[None].astype(np.float32))}
    own = list(texs.values())
    try:
        u = dict(uniforms or {})
        # bound for every probe, not only shade()'s: llvmpipe compiles a program once per set of
        # textures its samplers see, and an unbound u_fresnel sees unit 0's (about 80 ms more
        # LLVM for every edit of the student's file)
        texs["u_fresnel"] = _fresnel_texture(u.get("u_eta", 1.5))
        u["u_fresnel_size"] = float(FRESNEL_SIZE)
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={k: (t, Sampler("linear" if k == "u_fresnel" else "nearest"))
                           for k, t in texs.items()},
                 uniforms={"u_probe": which, **u}))
        return target.read()[0, :, :3].astype(np.float64)
    finally:
        for t in (target, *own):
            t.release()
