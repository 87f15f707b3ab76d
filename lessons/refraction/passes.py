"""Lesson refraction, the passes: the paper's single interface per pixel (the student's shade()),
the exact paths through a sphere or a slab (the lesson's tracer, made of the student's
refract_dir() and fresnel()), and the GPU probes of the student's three functions."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground.checking.submission import StudentError, render_view
from playground.engine import render as rnd
from playground.engine.passes import CubeTexture, Pass, Pipeline, Sampler, Source, Target, \
    Texture, run

from .truth import environment_cube

HERE = Path(__file__).resolve().parent
ENV_RES = 64
SIGNATURES = {"refract_dir": ("vec3", "vec3 v, vec3 n, float eta"),
              "fresnel": ("float", "float c, float eta"), "shade": ("vec3", "vec3 n, vec3 v")}


def student_glsl(ctx) -> Source:
    """refraction.frag, once its three functions are there with the starter's signatures."""
    return ctx.glsl_with("refraction.frag", SIGNATURES)


def _pipeline(ctx, main, vertex=None, probe=False) -> Pipeline:
    return rnd.lesson_pipeline(HERE / "shaders", student_glsl(ctx), main, vertex, probe)


_ENV: dict = {}


def environment(res=ENV_RES):
    """The scenes' environment cube map, made once per process and kept (as cached meshes are)."""
    if res not in _ENV:
        _ENV[res] = CubeTexture(environment_cube(res))
    return _ENV[res]


def _object_uniforms(scene, s) -> dict:
    kind = scene.mesh.get("kind")
    if kind == "sphere":
        if s.exact_sphere[3] <= 0:
            raise StudentError(f"{scene.path or scene.name}: the exact path traces the sphere "
                               "itself: set [mesh] normals = \"exact\".")
        return {"u_object": 0}
    if kind == "quad":                      # the quad is the slab's front face (z = 0, +z out)
        return {"u_object": 1, "u_slab_normal": (0.0, 0.0, 1.0), "u_slab_front": 0.0,
                "u_slab_thickness": float(scene.extra.get("trace", {}).get("thickness", 0.3))}
    raise StudentError(f"{scene.path or scene.name}: the exact path traces a sphere or a slab "
                       f"([mesh] kind = \"sphere\" or \"quad\"), not a {kind}.")


def build(scene, ctx):
    """The passes of one scene, ready to run: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    path = scene.render.get("path", "pixel")
    uniforms = {**s.uniforms(), "u_eta": float(scene.material.get("eta", 1.5)),
                "u_output": OUTPUTS.index(scene.render.get("output", "shade"))}
    if path == "exact":                     # before any GL object exists: nothing to release
        uniforms.update(_object_uniforms(scene, s),
                        u_depth=int(scene.extra.get("trace", {}).get("depth", 8)))
        # the object and the depth are constants of the scene's program (llvmpipe would run the
        # sphere's code and the slab's for every pixel, masked), and so are a slab's other
        # uniforms; a sphere keeps its own as uniforms: folding the sphere into the tracer's
        # arithmetic moves a few chaotic rim pixels (total internal reflection, depth 32) by 5 %
        # against the reference
        slab = uniforms["u_object"] == 1
        fixed = {k: uniforms[k] for k in ("u_object", "u_depth") + (
            ("u_slab_normal", "u_slab_front", "u_slab_thickness") if slab else ())}
        pipe = _pipeline(ctx, "exact_main.frag").specialised(
            {**(s.constants() if slab else {}), **fixed})
    else:
        pipe = _pipeline(ctx, "pixel_main.frag").specialised(
            {**s.constants(), "u_output": uniforms["u_output"]})
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    passes = [Pass(pipe, target, rnd.gpu_geometry(s.mesh), uniforms=uniforms,
                   textures={"u_env_radiance": (environment(), Sampler("linear"))}, cull=s.cull)]
    ctx.stats[scene.name] = {"path": path, "passes": 1, "environment_res": ENV_RES}
    return passes, target, [target]


def render(scene, ctx) -> np.ndarray:
    return rnd.run_passes(build(scene, ctx))


OUTPUTS = ("shade", "refract", "fresnel")


# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {
    "refract": ("your refract_dir(v, n, η) as (t + 1)/2, black under total internal reflection",
                render_view(render, path="pixel", output="refract")),
    "fresnel": ("your fresnel(n·v, η) as grey: 0 black, 1 white",
                render_view(render, path="pixel", output="fresnel")),
}


def probe(ctx, which: int, v, n, eta) -> np.ndarray:
    """One of the student's functions on rows of inputs (a pixel each), in the probe's analytic
    environment: 0 refract_dir(v, n, eta), 1 fresnel(n·v, eta), 2 shade(n, v) with u_eta = eta
    (one value); (K, 3) float64."""
    pipe = _pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,), probe=True)
    eta = np.broadcast_to(np.asarray(eta, float), (len(v),))
    target = Target(len(v), 1, depth=False)
    texs = {"u_probe_v": Texture(np.concatenate([v, eta[:, None]], 1)[None].astype(np.float32)),
            "u_probe_n": Texture(np.asarray(n)[None].astype(np.float32))}
    try:
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={k: (t, Sampler("nearest")) for k, t in texs.items()},
                 uniforms={"u_probe": which, "u_eta": float(eta[0])}))
        return target.read()[0, :, :3].astype(np.float64)
    finally:
        for t in (target, *texs.values()):
            t.release()
