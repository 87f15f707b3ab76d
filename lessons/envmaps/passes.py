"""Lesson envmaps, the passes: the mirror per pixel (the student's lookup.frag) and through the
1999 texgen + texture-matrix pipeline, the GLSL probe of lookup.frag, the exact mirror, and
helpers that render a scene without a student process (benchmark, figures, tests)."""
from __future__ import annotations

import copy
import functools
from pathlib import Path

import numpy as np

from playground.checking.submission import StudentError
from playground.engine import camera as cam
from playground.engine import render as rnd
from playground.engine.passes import (Blend, CubeTexture, Pass, Pipeline, Sampler, Source, Target,
                                      Texture, kept, run)

from .calls import BUILDER, KIND_ID, env_function, eye_to_world, map_key, map_spec, probe_inputs
from .truth import truth

HERE = Path(__file__).resolve().parent


# ---- the student's map ---------------------------------------------------------------------------
SHAPES = {"sphere": lambda r: (r, r, 3), "cube": lambda r: (6, r, r, 3),
          "paraboloid": lambda r: (2, r, r, 3)}


def student_map(ctx, scene, what=None) -> np.ndarray:
    s = map_spec(scene)
    what = what or f"maps.{BUILDER[s['kind']]}"
    want = SHAPES[s["kind"]](int(s["res"]))
    got = ctx.numeric(ctx.output(map_key(scene), what), what, ndim=len(want))
    if got.shape != want:
        raise StudentError(f"{what} must have shape {want} (res = {int(s['res'])}, RGB); yours has "
                           f"{got.shape}.")
    return got


# ---- the student's GLSL --------------------------------------------------------------------------
SIGNATURES = {"reflect_dir": ("vec3", "vec3 n, vec3 v"), "paraboloid_st": ("vec3", "vec3 r"),
              "sphere_st": ("vec2", "vec3 r")}


def student_glsl(ctx, names=tuple(SIGNATURES)) -> Source:
    """lookup.frag, once the functions ``names`` are there with the starter's signatures."""
    return ctx.glsl_with("lookup.frag", {n: SIGNATURES[n] for n in names})


def probe(ctx):
    n, v, r = probe_inputs()
    src = (Source.file(HERE / "shaders" / "probe_main.frag"),)
    pipe = Pipeline((rnd.FULLSCREEN_VERT,), (student_glsl(ctx),) + src)
    out = []
    for i, (a, b) in enumerate(((n, v), (r, r), (r, r))):
        ta, tb = Texture(a[None].astype(np.float32)), Texture(b[None].astype(np.float32))
        target = Target(len(a), 1, depth=False)
        try:
            run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False, uniforms={"u_probe": i},
                     textures={"u_probe_a": (ta, Sampler("nearest")),
                               "u_probe_b": (tb, Sampler("nearest"))}))
            out.append(target.read()[0, :, :3].astype(np.float64))
        finally:
            for t in (ta, tb, target):
                t.release()
    return (n, v, r), out


# ---- render --------------------------------------------------------------------------------------
FF = (Source.fixed("texgen.vert"),)
TEXGEN_2D = Pipeline(FF, (Source.fixed("texenv.glsl"), Source.fixed("texture_proj.frag")))
TEXGEN_CUBE = Pipeline(FF, (Source("texture_proj.frag:CUBE", "#define CUBE\n"),
                            Source.fixed("texenv.glsl"), Source.fixed("texture_proj.frag")))
# first half: glBlendFunc(GL_SRC_ALPHA, GL_ZERO) — it must replace, not add to, the hidden
# surfaces drawn before it; the second half is added where the depth buffer says it is visible
ALPHA_REPLACE = Blend("src_alpha", "zero")
ALPHA_ADD = Blend("src_alpha", "one")


USES = {"sphere": ("reflect_dir", "sphere_st"), "cube": ("reflect_dir",),
        "paraboloid": ("reflect_dir", "paraboloid_st")}


def _pixel_pipeline(ctx, kind) -> Pipeline:
    student = student_glsl(ctx, USES[kind])      # only what this scene's shader calls
    return Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
                    (Source(f"MAP_KIND={kind}", f"#define MAP_KIND {KIND_ID[kind]}\n"), student,
                     Source.fixed("surface.glsl"), Source.file(HERE / "shaders" / "pixel_main.frag")))


@functools.lru_cache(maxsize=8)
def disk_alpha(res, samples) -> np.ndarray:
    """Per texel, the fraction of its sub-samples inside the paraboloid's disk (the alpha the 1999
    passes blend the two halves with); cached, read-only."""
    c = ((np.arange(res)[:, None] + (np.arange(samples)[None, :] + 0.5) / samples) / res).ravel()
    s, t = np.broadcast_arrays(c[None, :], c[::-1, None])          # top row first: t = 1 at row 0
    inside = (2 * s - 1) ** 2 + (2 * t - 1) ** 2 <= 1.0             # the sub-samples in the disk
    a = inside.reshape(res, samples, res, samples).mean(axis=(1, 3))
    a.setflags(write=False)
    return a


def paraboloid_matrix(half, map_from_eye) -> np.ndarray:
    """Texture matrix taking an eye-space reflection vector (r, 1) to projective (s', t', 0, q')
    with (s'/q', t'/q') = ½ (r_x, r_y)/(1 ± r_z) + ½ for r in the map's frame."""
    sgn = 1.0 if half == 0 else -1.0
    p = np.array([[0.5, 0, 0.5 * sgn, 0.5], [0, 0.5, 0.5 * sgn, 0.5], [0, 0, 0, 0],
                  [0, 0, sgn, 1.0]])
    rot = np.eye(4)
    rot[:3, :3] = map_from_eye
    return p @ rot


HEMISPHERE_MARGIN = 0.5


def alpha_plane(half, map_from_eye) -> np.ndarray:
    """The vertex-alpha plane of one paraboloid pass: alpha 1 at vertices whose reflection vector
    has ±r_z > −0.5 in the map's frame. Why: a half's formula is singular at the other half's
    pole (1 ∓ r_z = 0). The projective coordinates of a triangle around that pole are interpolated
    from huge values of both signs and pass through the disk, so without this mask the triangle
    would show texels from the middle of the wrong half. Triangles near the rim keep alpha 1, and
    the texture's disk alpha decides there."""
    sgn = 1.0 if half == 0 else -1.0
    return np.concatenate([sgn * np.asarray(map_from_eye)[2], [HEMISPHERE_MARGIN]])


def _textures(kind, m, spec, alpha=None):
    prec = spec["precision"]
    if kind == "cube":
        return {"u_cube": CubeTexture(m, prec)}
    if kind == "sphere":
        return {"u_sphere": Texture(m, prec)}
    if alpha is not None:
        m = np.concatenate([m, np.broadcast_to(alpha[None, ..., None], m.shape[:-1] + (1,))], -1)
    return {"u_front": Texture(m[0], prec), "u_back": Texture(m[1], prec)}


def build(scene, ctx):
    """The passes of one scene: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    spec = map_spec(scene)
    kind, path = spec["kind"], scene.render.get("path", "pixel")
    world_to_map = eye_to_world(scene).T
    sampler = Sampler("linear", seamless=bool(spec["seamless"]))

    def make():                            # the textures, then their names (a plain value)
        alpha = disk_alpha(int(spec["res"]), int(spec["samples"])) if path == "vertex" else None
        t = _textures(kind, student_map(ctx, scene), spec, alpha)
        return (*t.values(), tuple(t))
    # the student's map, validated and uploaded once while its array lives: a re-render draws
    raw = ctx.output(map_key(scene), f"maps.{BUILDER[kind]}")
    *texs, names = kept(("envmaps-map", kind, spec["precision"], path == "vertex",
                         int(spec["res"]), int(spec["samples"])), make, pins=(raw,))
    tex = dict(zip(names, texs))
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    base = s.uniforms()
    geo = rnd.gpu_geometry(s.mesh)
    if path == "pixel":
        pipe = _pixel_pipeline(ctx, kind).specialised(s.constants())
        passes = [Pass(pipe, target, geo,
                       uniforms={**base, "u_world_to_map": world_to_map},
                       textures={k: (t, sampler) for k, t in tex.items()}, cull=s.cull)]
    elif path == "vertex":
        map_from_eye = world_to_map @ s.camera.view[:3, :3].T
        # past the square the disk's alpha must be 0, not the edge texel's repeated outwards
        border = Sampler("linear", wrap="border")
        if kind == "paraboloid":           # two passes, each half weighted by its disk's alpha
            passes = [Pass(TEXGEN_2D, target, geo, blend=ALPHA_ADD if h else ALPHA_REPLACE,
                           clear=None if h else (0, 0, 0, 0), uniforms={**base, "u_texgen_mode": 0,
                                                "u_texture_matrix": paraboloid_matrix(h, map_from_eye),
                                                "u_vertex_alpha_plane": alpha_plane(h, map_from_eye)},
                           textures={"u_unit0": (tex[["u_front", "u_back"][h]], border)},
                           cull=s.cull)
                      for h in (0, 1)]
        else:
            tm = np.eye(4)
            if kind == "cube":
                tm[:3, :3] = map_from_eye
            passes = [Pass(TEXGEN_CUBE if kind == "cube" else TEXGEN_2D, target, geo,
                           uniforms={**base, "u_texgen_mode": int(kind == "sphere"),
                                     "u_texture_matrix": tm},
                           textures={"u_unit0": (next(iter(tex.values())), sampler)},
                           cull=s.cull)]
    else:
        target.release()
        raise StudentError(f"{scene.path or scene.name}: [render] path must be 'pixel' or "
                           f"'vertex', got {path!r}")
    ctx.stats[scene.name] = {"map": kind, "path": path, "passes": len(passes),
                             "res": int(spec["res"]),
                             "texels": int(sum(np.prod(t.shape[:-1])
                                               for t in tex.values())),
                             "map_bytes": int(sum(t.nbytes for t in tex.values()))}
    return passes, target, [target]


def render(scene, ctx) -> np.ndarray:
    img = rnd.run_passes(build(scene, ctx))
    img[..., 3] = (img[..., 3] > 0).astype(np.float32)        # coverage (blended passes add alpha)
    return img


def exact(scene, env=None) -> np.ndarray:
    """The exact mirror image: the environment at each pixel's exact reflection vector (float64),
    with the rasteriser's own per-pixel normals and positions (H, W, 4)."""
    s = rnd.setup(scene)
    g = rnd.gbuffer(scene, s)
    cov = g["coverage"]
    out = np.zeros((scene.height, scene.width, 4))
    from playground.optics import envmap         # the instructor's figures and tests only
    r = envmap.reflect(g["view"][cov], cam.normalize(g["normal"][cov]))
    out[cov, :3] = (env or env_function(map_spec(scene)))(r)
    out[cov, 3] = 1.0
    return out


def variant(name, **sections):
    """A copy of lesson scene ``name`` with tables updated: ``map={...}`` updates its [map],
    any other keyword the scene attribute of that name (camera, mesh, render …)."""
    from playground.checking import lessons
    sc = copy.deepcopy(lessons.get("envmaps").scene(name))
    for section, values in sections.items():
        target = sc.extra.setdefault("map", {}) if section == "map" else getattr(sc, section)
        target.update(values)
    return sc


def context_with(scene, m=None, submission=None):
    """A Context as if a submission (default: the solution) had returned map ``m`` (default: the
    reference build) for the scene, with no student process: for the benchmark, figures, tests."""
    from playground.checking import lessons
    from playground.checking.submission import Context
    from playground.checking.sandbox import StudentRun
    lesson = lessons.get("envmaps")
    run_ = StudentRun(outputs={map_key(scene): truth(scene) if m is None else m})
    return Context(lesson, Path(submission or lesson.solution_dir), run_, [])


def render_with(scene, m=None, submission=None) -> np.ndarray:
    """Render a scene through :func:`context_with`."""
    return render(scene, context_with(scene, m, submission))
