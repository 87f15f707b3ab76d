"""Lesson torrance-sparrow, the passes: the 1999 multipass pipeline (the student's tables and
texture coordinates through GL's fixed stages: multitexture, two passes, the diffuse pass) and the
modern per-pixel path (the student's ts.frag), and the GPU probe of the student's shade()."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground.engine import render as rnd
from playground.engine.camera import normalize
from playground.checking.submission import StudentError
from playground.engine.passes import (ADD, DOUBLE, MULTIPLY, Pass, Pipeline, Sampler, Source,
                                      Target, Texture, kept, run)

from .calls import rows_at, table_keys

HERE = Path(__file__).resolve().parent


def read_table(ctx, key, what, size=2):
    """The student's table under ``key``: a square 2-D array of at least 2×2 (at least
    ``size`` × ``size`` where a scene asks for that many)."""
    t = ctx.numeric(ctx.output(key, what), what, ndim=2)
    if min(t.shape) < 2 or t.shape[0] != t.shape[1]:
        raise StudentError(f"{what} must be square and at least 2×2; yours is {t.shape}.")
    if t.shape[0] < size:
        raise StudentError(f"{what} returned {t.shape[0]} × {t.shape[1]} entries, fewer than the "
                           f"scene's {size} × {size} ([table] size).")
    return t


def _table_view(which):
    def view(scene, ctx):
        from playground.engine.views import table_image
        keys = table_keys(scene)
        m, eta, size = keys[2]
        what = f"t1_table({m:g}, {eta:g}, {size})" if which == 0 else f"t2_table({m:g}, {size})"
        return table_image(read_table(ctx, keys[which], what), scene.width, scene.height)
    return view


# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {
    "t1": ("your T1 for the scene: cos θ to the right, cos δ upwards (0 to 1), magma on a log scale "
           "over four decades below its largest", _table_view(0)),
    "t2": ("your T2 for the scene: cos α to the right, cos β upwards, as t1", _table_view(1)),
}


# ---- render ------------------------------------------------------------------------------------
def table_texture(t, precision) -> Texture:
    """Table T[i, j] as a texture with s ↔ i and t ↔ j (Texture takes rows top first)."""
    return Texture(np.asarray(t).T[::-1], precision)


def _material_uniforms(mat, m, eta, shape1, shape2) -> dict:
    return {"u_ambient": mat.get("ambient", [0, 0, 0]), "u_diffuse": mat["diffuse"],
            "u_specular": mat.get("specular", [1, 1, 1]), "u_light_color": mat["light_color"],
            "u_roughness": float(m), "u_eta": float(eta), "u_t1_size": tuple(map(float, shape1)),
            "u_t2_size": tuple(map(float, shape2))}


def _pixel_pipeline(ctx, main, vertex=None) -> Pipeline:
    student = ctx.glsl("ts.frag")
    if "shade" not in student.text:
        raise StudentError("ts.frag must define vec3 shade(vec3 n, vec3 l, vec3 v).")
    return rnd.lesson_pipeline(HERE / "shaders", student, main, vertex)


def constant_cos_theta(s) -> float | None:
    """h·l for the whole scene when light and viewer are both at infinity, else None."""
    if not s.camera.orthographic:
        return None
    l, v = s.lights[0].direction, s.camera.view_dir()
    return float(np.dot(normalize(np.add(l, v)), l))


def collapse_t1(t1, cos_theta):
    """T1 at a fixed cos θ: the (1, N) row a bilinear lookup would give, as one column."""
    i0, i1, w = rows_at(cos_theta, t1.shape[0])
    return (t1[i0] * (1 - w) + t1[i1] * w)[None, :]


def _scale(t, enabled):
    """Per-table scale factor: the power of two that brings the table into [0, 1] for 8 bits."""
    peak = float(t.max())
    s = 2.0 ** np.ceil(np.log2(peak)) if (enabled and peak > 1.0) else 1.0
    return (t / s if s != 1.0 else t), s      # unscaled: the table itself, not an 8 MB copy


FF = (Source.fixed("lighting.glsl"), Source.fixed("transform.vert"))
MULTITEXTURE = Pipeline(FF, (Source.fixed("texenv.glsl"), Source.fixed("multitexture.frag")))
TEXTURE_PASS = Pipeline(FF, (Source.fixed("texenv.glsl"), Source.fixed("texture_pass.frag")))
COLOR_PASS = Pipeline(FF, (Source.fixed("color_pass.frag"),))


def _texmatrix(shape) -> tuple:
    """The texture matrix that puts cosine 0 and 1 on the end texels' centres (any size)."""
    w, h = shape
    return ((w - 1) / w, (h - 1) / h, 0.5 / w, 0.5 / h)


def build(scene, ctx):
    """The passes of one scene, ready to run: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    k1, k2, (m, eta, size) = table_keys(scene)
    mat = dict(scene.material, light_color=s.lights[0].color)
    precision = scene.table.get("precision", "float32")
    path = scene.render.get("path", "pixel")
    ct = constant_cos_theta(s) if scene.table.get("collapse", True) else None
    scale = bool(scene.table.get("scale", False))
    w1, w2 = f"t1_table({m:g}, {eta:g}, {size})", f"t2_table({m:g}, {size})"
    raw = (ctx.output(k1, w1), ctx.output(k2, w2))

    def make():
        t1, t2 = read_table(ctx, k1, w1, size), read_table(ctx, k2, w2, size)
        if ct is not None:                 # model only what the scene needs: T1 becomes 1D
            t1 = collapse_t1(t1, ct)
        # scale factors: the fixed paths restore them by blending; per pixel they are folded
        # into k_s, so the student's own shade() (spec = k_s T1 T2) restores them
        t1s, s1 = _scale(t1, scale)
        t2s, s2 = _scale(t2, scale)
        return table_texture(t1s, precision), table_texture(t2s, precision), t1.shape, \
            t2.shape, s1, s2
    # the tables of the student's arrays, validated and uploaded once: a re-render draws
    tex1, tex2, shape1, shape2, s1, s2 = kept(("ts-tables", size, precision, ct, scale), make,
                                             pins=raw)
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    base = {**s.uniforms(), **_material_uniforms(mat, m, eta, shape1, shape2)}
    try:
        if path == "pixel":
            scaled = {**base, "u_specular": tuple(np.asarray(base["u_specular"], dtype=float)
                                                  * s1 * s2)}
            pipe = _pixel_pipeline(ctx, "pixel_main.frag").specialised(s.constants())
            passes = [Pass(pipe, target,
                           rnd.gpu_geometry(s.mesh), uniforms=scaled,
                           textures={"u_t1": tex1, "u_t2": tex2}, cull=s.cull)]
        else:
            passes = _fixed_passes(scene, ctx, s, base, tex1, tex2, shape1, shape2, s1 * s2,
                                   target, mat, path)
    except BaseException:
        target.release()
        raise
    ctx.stats[scene.name] = {"path": path, "passes": len(passes),
                             "cos_theta_constant": ct is not None,
                             "t1_texels": list(shape1), "t2_texels": list(shape2),
                             "table_bytes": tex1.nbytes + tex2.nbytes}
    return passes, target, (target,)


def render(scene, ctx) -> np.ndarray:
    return rnd.run_passes(build(scene, ctx))


def _fixed_passes(scene, ctx, s, base, tex1, tex2, shape1, shape2, scale, target, mat, path):
    coords = ctx.numeric(ctx.output(f"{scene.name}/texcoords", "texcoords"), "texcoords", 2)
    if coords.shape != (len(s.mesh.normals), 4):
        raise StudentError(f"texcoords must have shape ({len(s.mesh.normals)}, 4); yours has "
                           f"{coords.shape}.")
    spec = np.asarray(mat.get("specular", [1, 1, 1])) * s.lights[0].color
    if scene.table.get("scale", False):    # glColor clamps at 1: fold a bright light into the scale
        spec, s_light = _scale(spec, True)
        scale *= s_light
    unlit = {**base, "u_lighting_disabled": 1, "u_color": spec,
             "u_texture_matrix0": _texmatrix(shape1), "u_texture_matrix1": _texmatrix(shape2)}
    if path == "multitexture":
        geo = rnd.gpu_geometry(s.mesh, a_texcoord0=coords[:, 0:2], a_texcoord1=coords[:, 2:4])
        return [Pass(MULTITEXTURE, target, geo, uniforms={**unlit, "u_rgb_scale": scale},
                     textures={"u_unit0": tex1, "u_unit1": tex2}, cull=s.cull)]
    # two passes, one texture each: T1 into the framebuffer, then T2 multiplied in by blending
    g1 = rnd.gpu_geometry(s.mesh, a_texcoord0=coords[:, 0:2])
    g2 = rnd.gpu_geometry(s.mesh, a_texcoord0=coords[:, 2:4])
    out = [Pass(TEXTURE_PASS, target, g1, uniforms=unlit, textures={"u_unit0": tex1},
                cull=s.cull),
           Pass(TEXTURE_PASS, target, g2, clear=None, blend=MULTIPLY,
                uniforms={**unlit, "u_color": (1.0, 1.0, 1.0),
                          "u_texture_matrix0": _texmatrix(shape2)}, textures={"u_unit0": tex2},
                cull=s.cull)]
    # restore the tables' scale factors: each (DST_COLOR, ONE) pass of white doubles the frame
    for _ in range(int(round(np.log2(scale)))):
        out.append(Pass(COLOR_PASS, target, g1, clear=None, blend=DOUBLE,
                        uniforms={**unlit, "u_color": (1.0, 1.0, 1.0)}, cull=s.cull))
    if path == "two_pass_diffuse" and np.any(np.asarray(mat["diffuse"]) > 0):
        out.append(Pass(COLOR_PASS, target, g1, clear=None, blend=ADD, uniforms=base,
                        cull=s.cull))
    return out


# ---- the GPU probe -----------------------------------------------------------------------------
def probe_shade(ctx, n, l, v, t1, t2, material, m, eta) -> np.ndarray:
    """The student's shade() run on rows of inputs (one pixel each), with float32 tables t1 and
    t2: (N, 3) float64."""
    pipe = _pixel_pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,))
    target = Target(len(n), 1, depth=False)
    texs = {f"u_probe_{k}": (Texture(a[None].astype(np.float32)), Sampler("nearest"))
            for k, a in (("n", n), ("l", l), ("v", v))}
    tex1, tex2 = table_texture(t1, "float32"), table_texture(t2, "float32")
    try:
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={"u_t1": tex1, "u_t2": tex2, **texs},
                 uniforms=_material_uniforms(material, m, eta, t1.shape, t2.shape)))
        return target.read()[0, :, :3].astype(np.float64)
    finally:
        for t in [target, tex1, tex2] + [x for x, _ in texs.values()]:
            t.release()
