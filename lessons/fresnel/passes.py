"""Lesson fresnel, the passes: the per-pixel path (the student's fresnel.frag) and the 1999 two
passes (a diffuse pass, then the mirror pass weighted by the F table and blended over it with the
student's factors), and the GPU probe of the student's shade()."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from playground.checking.submission import StudentError, render_view
from playground.engine import render as rnd
from playground.engine.passes import (Blend, CubeTexture, Pass, Pipeline, Sampler, Source, Target,
                                      Texture, run)

from .calls import FACTOR_NAMES, table_request, table_size
from .truth import environment_cubes

HERE = Path(__file__).resolve().parent
ENV_RES, IRRADIANCE_RES = 64, 16       # the sun (3° across) spans about 2 texels at 64²


def student_table(ctx, scene) -> np.ndarray:
    """The scene's F table as (N, 3): a dielectric's (N,) is grey."""
    key, fn, args = table_request(scene)
    what = f"{fn}({', '.join(f'{a:g}' if isinstance(a, float) else str(a) for a in args)})"
    conductor = fn == "conductor_table"
    t = ctx.numeric(ctx.output(key, what), what, ndim=2 if conductor else 1)
    if conductor and t.shape[1] != 3:
        raise StudentError(f"{what} must have shape ({args[-1]}, 3), one column per RGB channel; "
                           f"yours has {t.shape}.")
    if len(t) < max(2, table_size(scene)):
        raise StudentError(f"{what} returned {len(t)} entries, fewer than the scene's "
                           f"{table_size(scene)} ([table] size).")
    return t if conductor else np.repeat(t[:, None], 3, axis=1)


def student_blend(ctx, variant) -> Blend:
    what = f"blend_factors({variant!r})"
    f = ctx.numeric(ctx.output(f"blend/{variant}", what), what, ndim=1, length=2)
    names = [FACTOR_NAMES.get(int(x)) if float(x).is_integer() else None for x in f]
    if None in names:
        raise StudentError(f"{what} must return two of GL's blend-factor enums (GL_ONE, "
                           f"GL_SRC_ALPHA, … as defined in the starter file); yours is {f}.")
    return Blend(*names)


def pixel_pipeline(ctx, main: str, vertex=None, probe=False) -> Pipeline:
    student = ctx.glsl("fresnel.frag")
    if "shade" not in student.text:
        raise StudentError("fresnel.frag must define vec3 shade(vec3 n, vec3 v).")
    return rnd.lesson_pipeline(HERE / "shaders", student, main, vertex, probe)


_ENV: dict = {}


def environment(res=ENV_RES, irradiance_res=IRRADIANCE_RES, white=False):
    """The scenes' environment cube maps (radiance, irradiance/π) as arrays and, made once per
    process and kept (like the cached meshes), as textures. ``white``: the white furnace,
    radiance 1 everywhere (so E/π = 1), under which a surface without diffuse term shows F."""
    key = (res, irradiance_res, white)
    if key not in _ENV:
        radiance, irradiance = ((np.ones((6, res, res, 3), np.float32),
                                 np.ones((6, irradiance_res, irradiance_res, 3), np.float32))
                                if white else environment_cubes(res, irradiance_res))
        _ENV[key] = (radiance, irradiance, CubeTexture(radiance), CubeTexture(irradiance))
    return _ENV[key]


def material_uniforms(scene, size) -> dict:
    return {"u_fresnel_size": float(size), "u_diffuse": scene.material.get("diffuse", (0, 0, 0)),
            "u_variant": int(scene.material.get("variant", "add") == "blend")}


FF = (Source.fixed("texgen.vert"),)
DIFFUSE_PASS = Pipeline(FF, (Source("texture_proj.frag:CUBE", "#define CUBE\n"),
                             Source.fixed("texenv.glsl"), Source.fixed("texture_proj.frag")))
MIRROR_PASS = {alpha: Pipeline(FF, ((Source("UNIT1_ALPHA", "#define UNIT1_ALPHA\n"),) if alpha
                                    else ()) + (Source.fixed("texenv.glsl"),
                                                Source.fixed("multitexture_cube.frag")))
               for alpha in (True, False)}


def build(scene, ctx):
    """The passes of one scene, ready to run: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    table = student_table(ctx, scene)
    path = scene.render.get("path", "pixel")
    variant = scene.material.get("variant", "add")
    conductor = scene.material.get("kind", "dielectric") == "conductor"
    if path == "fixed":                    # before any GL object exists: nothing to release
        if conductor and variant == "blend":
            raise StudentError(f"{scene.path or scene.name}: a metal's F is coloured, so "
                               "(1 - F)·Ld needs a pass of its own; the lesson's 1999 path has "
                               "two passes: use variant 'add' (or the pixel path).")
        blend = student_blend(ctx, variant)
        n = s.mesh.normals / np.linalg.norm(s.mesh.normals, axis=1, keepdims=True)
        cos_nv = np.clip(np.sum(n * s.camera.view_dir(s.mesh.positions), axis=1), 0.0, 1.0)
    _, irradiance, radiance_tex, irradiance_tex = environment(
        white=scene.render.get("environment", "sky") == "white")
    tex = Texture(table[None], scene.table.get("precision", "float32"))
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    own = [target, tex]
    cube = Sampler("linear")
    try:
        if path == "pixel":
            uniforms = {**s.uniforms(), **material_uniforms(scene, len(table))}
            pipe = pixel_pipeline(ctx, "pixel_main.frag").specialised(s.constants())
            passes = [Pass(pipe, target, rnd.gpu_geometry(s.mesh), uniforms=uniforms,
                           textures={"u_fresnel": tex, "u_env_radiance": (radiance_tex, cube),
                                     "u_env_irradiance": (irradiance_tex, cube)}, cull=s.cull)]
        else:
            # the diffuse map is made for the material, k_d·E/π, as a 1999 application would
            diffuse = CubeTexture(irradiance * np.asarray(scene.material.get("diffuse",
                                                                             (0, 0, 0))))
            own.append(diffuse)
            eye_to_world = np.eye(4)
            eye_to_world[:3, :3] = s.camera.view[:3, :3].T
            size = len(table)
            # s1 = c (N-1)/N + 1/(2N) puts c = 0 and c = 1 on the end texels' centres
            tm1 = np.diag([(size - 1) / size, 1.0, 1.0, 1.0])
            tm1[:2, 3] = 0.5 / size, 0.5
            base = {**s.uniforms(), "u_texture_matrix": eye_to_world}
            passes = [
                Pass(DIFFUSE_PASS, target, rnd.gpu_geometry(s.mesh),
                     uniforms={**base, "u_texgen_mode": 2},
                     textures={"u_unit0": (diffuse, cube)}, cull=s.cull),
                # a transient geometry (the per-vertex cosines): run_passes releases it
                Pass(MIRROR_PASS[not conductor], target,
                     rnd.gpu_geometry(s.mesh, a_texcoord1=np.stack([cos_nv, 0 * cos_nv], 1)),
                     uniforms={**base, "u_texgen_mode": 0, "u_texture_matrix1": tm1},
                     textures={"u_unit0": (radiance_tex, cube), "u_unit1": tex},
                     blend=blend, clear=None, cull=s.cull)]
    except BaseException:
        for obj in own:
            obj.release()
        raise
    ctx.stats[scene.name] = {"path": path, "passes": len(passes), "table_texels": len(table),
                             "environment_res": ENV_RES, "irradiance_res": IRRADIANCE_RES}
    return passes, target, own


def render(scene, ctx) -> np.ndarray:
    img = rnd.run_passes(build(scene, ctx))
    img[..., 3] = (img[..., 3] > 0).astype(np.float32)        # coverage (blended passes add alpha)
    return img


def _without_diffuse(scene):
    sc = copy.deepcopy(scene)
    sc.material["diffuse"] = (0.0, 0.0, 0.0)
    return sc


# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {"fresnel": ("F alone: your shade() (or the 1999 passes with your table and blend "
                     "factors) in a white furnace without the diffuse term",
                     render_view(lambda sc, ctx: render(_without_diffuse(sc), ctx),
                                 environment="white"))}


def probe_shade(ctx, n, v, table, diffuse, variant) -> np.ndarray:
    """The student's shade() on rows of inputs (one pixel each), in the probe's analytic
    environment: (K, 3) float64."""
    pipe = pixel_pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,), probe=True)
    target = Target(len(n), 1, depth=False)
    texs = {f"u_probe_{k}": (Texture(a[None].astype(np.float32)), Sampler("nearest"))
            for k, a in (("n", n), ("v", v))}
    tt = Texture(np.asarray(table)[None])
    try:
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={"u_fresnel": tt, **texs},
                 uniforms={"u_fresnel_size": float(len(table)), "u_diffuse": diffuse,
                           "u_variant": int(variant == "blend")}))
        return target.read()[0, :, :3].astype(np.float64)
    finally:
        for t in (target, tt, *(t for t, _ in texs.values())):
            t.release()
