"""Lesson normal-maps, the passes: the per-pixel path (the student's map_normal() on the
student's tangent frames, then the pixel-texture tables at the normal's cosines), the 1999
per-vertex path (the tables at the vertices' own normals: no map), the GPU probe of
map_normal(), and loading tangent-space maps from PNG (8- or 16-bit) and EXR files."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from playground.checking import answers
from playground.checking.submission import StudentError, render_view
from playground.engine import cache, images
from playground.engine import render as rnd
from playground.engine.passes import Pass, Pipeline, Sampler, Source, Target, Texture, kept, run

from .calls import drawn_uv_scale, mesh_arrays, strength, uses_student_bump, uv_scale, wallpaper
from .truth import bump_truth, object_map, pixel_tables

HERE = Path(__file__).resolve().parent
SHADERS = HERE / "shaders"
CONVENTIONS = ("opengl", "directx")


def load_normal_map(path, convention: str = "opengl") -> np.ndarray:
    """A tangent-space normal map file (PNG 8- or 16-bit, EXR, …) as encoded texels (H, W, 3)
    float32 in [0, 1], y along +v: a DirectX map (y along −v, "directx") has its green channel
    inverted. The file's values are data: never gamma-decoded."""
    path = Path(path)
    if convention not in CONVENTIONS:
        raise images.ImageError(f"{path}: normal map convention must be one of {CONVENTIONS}, "
                                f"got {convention!r}.")
    px = images.read(path, raw=True)
    if px.shape[2] < 3:
        raise images.ImageError(f"{path}: a normal map needs three channels (x, y, z as R, G, B); "
                                f"this file has {px.shape[2]}. Export it as RGB.")
    if min(px.shape[:2]) < 2:
        raise images.ImageError(f"{path}: a normal map of {px.shape[1]} × {px.shape[0]} texels "
                                "is too small to filter; it needs at least 2 × 2.")
    px = px[..., :3].astype(np.float32)
    if not np.isfinite(px).all() or px.min() < -1e-3 or px.max() > 1 + 1e-3:
        raise images.ImageError(f"{path}: a normal map's texels are encoded (n + 1)/2, in [0, 1]; "
                                f"this file holds {px.min():.3g} to {px.max():.3g}. Encode it so.")
    if convention == "directx":
        px[..., 1] = 1.0 - px[..., 1]
    return np.clip(px, 0.0, 1.0)


def scene_map(scene, ctx) -> tuple[np.ndarray, bool]:
    """(encoded texels (H, W, 3), object space?) of the scene's [map]."""
    spec = scene.extra.get("map", {})
    source = spec.get("source", "wallpaper")
    if source == "file":
        base = scene.path.parent if scene.path else Path(".")
        return load_normal_map(base / spec["path"], spec.get("convention", "opengl")), False
    if uses_student_bump(scene):
        what = f"height_to_normals(wallpaper, {strength(scene):g})"
        n = ctx.numeric(ctx.output(f"bump/{strength(scene):g}", what), what, ndim=3)
        size = wallpaper().shape
        if n.shape != (*size, 3):
            raise StudentError(f"{what} must return ({size[0]}, {size[1]}, 3), a normal per "
                               f"height texel; yours has shape {n.shape}.")
        return np.clip((n + 1) / 2, 0.0, 1.0), False
    if source == "object":                # the pattern's scale baked into the map
        return object_map(scene.mesh.get("kind"), bump_truth(wallpaper(scale=uv_scale(scene)),
                                                             strength(scene))), True
    tangent = bump_truth(wallpaper(), strength(scene))
    return (tangent + 1) / 2, False


def student_tangents(ctx, scene, count) -> np.ndarray:
    what = f"tangent_frames for scene {scene.name}"
    t = ctx.numeric(ctx.output(f"{scene.name}/tangents", what), what, ndim=2, length=count)
    if t.shape[1] != 4:
        raise StudentError(f"{what} must have shape ({count}, 4): the tangent's x, y, z and the "
                           f"handedness w per vertex; yours has {t.shape}.")
    return t


def colour_matrix(l, v, size) -> np.ndarray:
    """The colour matrix of the tables: s0 from n·v, t0 from n·l (the 2D tables' columns and
    rows), s1 from n·h, each cosine c on its texel centre, c (N − 1)/(2N) + ½."""
    l, v = (np.asarray(x, float) / np.linalg.norm(x) for x in (l, v))
    h = (l + v) / np.linalg.norm(l + v)
    k = (size - 1) / (2 * size)
    m = np.eye(4)
    m[:3, :3] = k * np.stack([v, l, h])
    m[:3, 3] = 0.5
    return m


def _pixel_tables(material, light, light_color, view, size) -> tuple:
    """:func:`truth.pixel_tables`, kept on disk (3–9 ms a scene in float64, 0.5 ms to read):
    A and C stacked with B as one more row, (2 size + 1, size, 3), keyed by the arguments and
    the code that makes them. Kept as the float32 the textures hold — the tables serve nothing
    else — which is half the bytes to read and nothing to convert at upload. Recording a
    student pack's answers asks the truth itself."""
    args = (material, light, light_color, view, size)
    if answers.is_recording():
        return pixel_tables(*args)
    from . import truth
    key = {"args": json.dumps([material, *(np.asarray(x, float).tolist() for x in args[1:4]),
                               size], sort_keys=True, default=float),
           # the truth and the BRDFs it imports (a student pack's truth is a stub: itself)
           "code": cache.code_digest(truth, *filter(None, [getattr(truth, "brdf", None)])),
           "dtype": "float32"}
    packed = cache.cached("normal-maps-tables", key, lambda: np.concatenate(
        [np.asarray(t, dtype=np.float32).reshape(-1, size, 3) for t in pixel_tables(*args)]))
    return packed[:size], packed[size:2 * size], packed[2 * size]


def tables(scene, s) -> tuple:
    """The scene's tables as textures (A, C, B) and its colour matrix: (A, C, B, matrix)."""
    size = int(scene.table.get("size", 256))
    if not s.camera.orthographic:
        raise ValueError(f"{scene.path or scene.name}: the pixel-texture tables hold one view "
                         "direction (a distant viewer): use [camera] projection = "
                         "\"orthographic\".")
    light, view = s.lights[0], s.camera.view_dir()
    a, c, b = _pixel_tables(dict(scene.material), light.direction, light.color, view, size)
    # rows of A and C index n·l and run with t0: GL row r is the uploaded array's row H-1-r
    return (Texture(a[::-1]), Texture(c[::-1]), Texture(b[None]),
            colour_matrix(light.direction, view, size))


PIXEL = lambda student: Pipeline(  # noqa: E731
    (Source.file(SHADERS / "tangent.vert"),),
    (Source.file(SHADERS / "uniforms.glsl"), student, Source.fixed("pixel_texture.glsl"),
     Source.file(SHADERS / "pixel_main.frag")))
VERTEX = Pipeline((Source.fixed("pixel_texture.glsl"), Source.file(SHADERS / "vertex.vert")),
                  (Source.fixed("pixel_texture.glsl"), Source.file(SHADERS / "vertex_main.frag")))
SIGNATURES = {"map_normal": ("vec3", "vec3 n, vec4 t, vec2 uv")}


def _map_key(scene) -> str:
    """Everything the scene's map depends on but the student's arrays (pinned apart): its
    [map] table, the mesh (object-space maps follow its shape) and a file's identity."""
    spec = scene.extra.get("map", {})
    stamp = None
    if spec.get("source") == "file":
        p = (scene.path.parent if scene.path else Path(".")) / spec["path"]
        stamp = [str(p), *((p.stat().st_mtime_ns, p.stat().st_size) if p.is_file() else ())]
    return json.dumps([spec, scene.mesh, stamp], sort_keys=True, default=str)


def _map_pins(scene, ctx) -> tuple:
    if not uses_student_bump(scene):
        return ()
    return (ctx.output(f"bump/{strength(scene):g}",
                       f"height_to_normals(wallpaper, {strength(scene):g})"),)


def _map_texture(scene, ctx, spec, mip):
    encoded, object_space = scene_map(scene, ctx)
    return (Texture(encoded, spec.get("precision", "float32"), mipmaps=mip), object_space,
            encoded.shape)


def build(scene, ctx):
    """The passes of one scene, ready to run: (passes, target, resources to release)."""
    s = rnd.setup(scene)
    path = scene.render.get("path", "pixel")
    spec = scene.extra.get("map", {})
    mip = bool(spec.get("mipmaps", False))
    if path == "pixel":                   # before any GL object exists: nothing to release
        student = ctx.glsl_with("normalmap.frag", SIGNATURES)
        positions, normals, uvs, faces = mesh_arrays(scene)
        tangent = student_tangents(ctx, scene, len(positions))
        # the map, made and uploaded once per what it depends on: a re-render draws
        nmap, object_space, map_shape = kept(("nm-map", _map_key(scene)), lambda: _map_texture(
            scene, ctx, spec, mip), pins=_map_pins(scene, ctx))
    # the tables, as much a function of the scene's material, light and view
    light, view = s.lights[0], s.camera.view_dir()
    *texs, matrix = kept(("nm-tables", json.dumps([scene.material, list(light.direction),
                                                  list(light.color), list(view),
                                                  scene.table.get("size", 256)],
                                                 sort_keys=True, default=float)),
                         lambda: tables(scene, s))
    own = []
    try:
        target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
        own.append(target)
        bound = {"u_pt_a": texs[0], "u_pt_c": texs[1], "u_pt_b": texs[2]}
        uniforms = {**s.uniforms(), "u_colour_matrix": matrix}
        if path == "pixel":
            uniforms.update(u_uv_scale=drawn_uv_scale(scene), u_object_space=int(object_space),
                            u_output=OUTPUTS.index(scene.render.get("output", "shade")))
            # a transient geometry (the student's tangents): run_passes releases it
            pipe = PIXEL(student).specialised({"u_output": uniforms["u_output"]})
            passes = [Pass(pipe, target, rnd.gpu_geometry(s.mesh, a_tangent=tangent),
                           uniforms=uniforms,
                           textures={**bound, "u_normal_map": (
                               nmap, Sampler("trilinear" if mip else "linear", "repeat"))},
                           cull=s.cull)]
        else:
            passes = [Pass(VERTEX, target, rnd.gpu_geometry(s.mesh), uniforms=uniforms,
                           textures=bound, cull=s.cull)]
    except BaseException:
        for obj in own:
            obj.release()
        raise
    ctx.stats[scene.name] = {"path": path, "table_size": int(scene.table.get("size", 256)),
                             **({"map": f"{map_shape[1]} × {map_shape[0]}"}
                                if path == "pixel" else {})}
    return passes, target, own


def render(scene, ctx) -> np.ndarray:
    return rnd.run_passes(build(scene, ctx))


OUTPUTS = ("shade", "normal", "tangent", "coords")


# the lesson's debug views (`--view NAME` on render, check and watch): made with the student's code
VIEWS = {
    "map-normal": ("the normal your map_normal() returns, as (n + 1)/2",
                   render_view(render, path="pixel", output="normal")),
    "tangent": ("your tangent frames' T, interpolated, as (T + 1)/2; half as bright where w = -1",
                render_view(render, path="pixel", output="tangent")),
    "table-coords": ("the tables' coordinates at your normal: n·v red, n·l green, n·h blue "
                     "(0 at -1, 1 at +1)", render_view(render, path="pixel", output="coords")),
}


def probe_map_normal(ctx, n, t, uv, texels, object_space) -> np.ndarray:
    """The student's map_normal() on rows of inputs (one pixel each) with the probe's map
    ``texels`` (H, W, 3, GL row order: row 0 at v = 0): (K, 3) float64."""
    student = ctx.glsl_with("normalmap.frag", SIGNATURES)
    pipe = Pipeline((rnd.FULLSCREEN_VERT,), (Source.file(SHADERS / "uniforms.glsl"), student,
                                             Source.file(SHADERS / "probe_main.frag")))
    target = Target(len(n), 1, depth=False)
    own = [target]
    try:
        texs = {}
        for k, a in (("n", n), ("t", t), ("uv", uv)):
            texs[f"u_probe_{k}"] = (Texture(np.asarray(a, np.float32)[None]), Sampler("nearest"))
            own.append(texs[f"u_probe_{k}"][0])
        nmap = Texture(np.asarray(texels)[::-1])
        own.append(nmap)
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={**texs, "u_normal_map": (nmap, Sampler("linear", "repeat"))},
                 uniforms={"u_object_space": int(object_space)}))
        return target.read()[0, :, :3].astype(np.float64)
    finally:
        for obj in own:
            obj.release()
