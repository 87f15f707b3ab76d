"""Lesson phong-table, the passes: the per-pixel lookup (the student's phong.frag) and the 1999
per-vertex path (the student's texture coordinates through GL's fixed stages)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground.checking.submission import StudentError
from playground.engine import render as rnd
from playground.engine.passes import Pass, Pipeline, Sampler, Source, Target, Texture, run

from .calls import table_key, table_size

HERE = Path(__file__).resolve().parent


def material_uniforms(mat, model, exponent, size) -> dict:
    return {"u_ambient": mat.get("ambient", [0.0, 0.0, 0.0]), "u_diffuse": mat["diffuse"],
            "u_specular": mat["specular"], "u_light_color": mat.get("light_color", [1, 1, 1]),
            "u_model": 0 if model == "phong" else 1, "u_exponent": float(exponent),
            "u_table_size": float(size)}


def pixel_pipeline(ctx, main: str, vertex=None) -> Pipeline:
    if not (ctx.submission / "phong.frag").is_file():
        raise StudentError(f"{ctx.submission / 'phong.frag'} is missing: copy it from starter/.")
    student = ctx.glsl("phong.frag")
    if "shade" not in student.text:
        raise StudentError("phong.frag must define vec3 shade(vec3 n, vec3 l, vec3 v).")
    return rnd.lesson_pipeline(HERE / "shaders", student, main, vertex)


VERTEX_PATH = Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
                       (Source.fixed("texenv.glsl"), Source.fixed("vertex_table.frag")))


def build(scene, ctx):
    """The passes of one scene, ready to run: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    mat, model = dict(scene.material), scene.material.get("model", "phong")
    mat["light_color"] = s.lights[0].color
    what = f"phong_table({float(mat['exponent']):g}, {table_size(scene)})"
    table = ctx.numeric(ctx.output(table_key(scene), what), what, ndim=1)
    if len(table) < table_size(scene):
        raise StudentError(f"{what} returned {len(table)} entries, fewer than the scene's "
                           f"{table_size(scene)} ([table] size).")
    precision = scene.table.get("precision", "float32")
    path = scene.render.get("path", "pixel")
    if path == "vertex":                   # before any GL object exists: nothing to release
        key = f"{scene.name}/texcoords"
        coords = ctx.numeric(ctx.output(key, "texcoords"), "texcoords", 1, len(s.mesh.normals))
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    tex = Texture(table, precision)
    uniforms = {**s.uniforms(), **material_uniforms(mat, model, mat["exponent"], len(table))}
    try:
        if path == "vertex":
            size = len(table)
            # s' = c (N-1)/(2N) + 1/2 puts c = ±1 on the end texels' centres; t' = 1/2
            uniforms["u_texture_matrix0"] = ((size - 1) / (2 * size), 0.0, 0.5, 0.5)
            # GL_MODULATE by the texture environment colour k_s L_light, clamped as GL does
            uniforms["u_specular"] = tuple(np.clip(np.asarray(mat["specular"], dtype=float)
                                                   * np.asarray(mat["light_color"]), 0.0, 1.0))
            # a transient geometry: run_passes releases it
            passes = [Pass(VERTEX_PATH, target, rnd.gpu_geometry(s.mesh, a_texcoord0=coords),
                           uniforms=uniforms, textures={"u_table": tex}, cull=s.cull)]
        else:
            pipe = pixel_pipeline(ctx, "pixel_main.frag").specialised(s.constants())
            passes = [Pass(pipe, target,
                           rnd.gpu_geometry(s.mesh), uniforms=uniforms, textures={"u_table": tex},
                           cull=s.cull)]
    except BaseException:
        target.release()
        tex.release()
        raise
    return passes, target, (target, tex)


def render(scene, ctx) -> np.ndarray:
    return rnd.run_passes(build(scene, ctx))


def _table_view(scene, ctx) -> np.ndarray:
    from playground.engine.views import curve
    what = f"phong_table({float(scene.material['exponent']):g}, {table_size(scene)})"
    return curve(ctx.numeric(ctx.output(table_key(scene), what), what, ndim=1), scene.width,
                 scene.height)


# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {"table": ("your phong_table() for the scene: its entries from c = -1 (left) to +1 "
                   "(right), each as high as its value over the largest", _table_view)}


def probe_shade(ctx, n, l, v, table, material, exponent, models) -> dict:
    """The student's shade() run on rows of inputs (one pixel each), per model: (N, 3) float64."""
    pipe = pixel_pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,))
    target = Target(len(n), 1, depth=False)
    texs = {f"u_probe_{k}": (Texture(a[None].astype(np.float32)), Sampler("nearest"))
            for k, a in (("n", n), ("l", l), ("v", v))}
    tt = Texture(table)
    results = {}
    try:
        for model in models:
            run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                     textures={"u_table": tt, **texs},
                     uniforms=material_uniforms(material, model, exponent, len(table))))
            results[model] = target.read()[0, :, :3].astype(np.float64)
    finally:
        target.release()
        tt.release()
        for tex, _ in texs.values():
            tex.release()
    return results
