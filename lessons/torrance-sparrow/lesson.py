"""Lesson torrance-sparrow: L_o = T1(cos θ, cos δ) · T2(cos α, cos β) · L_i, the 1999 multipass
pipeline and the modern per-pixel path.

Hooks as in every lesson: ``compute`` (child process), ``numeric_checks``, ``render``. Truth comes
from ``playground.brdf`` (float64); known mistakes are modelled so the hints can name them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground import brdf
from playground import render as rnd
from playground.camera import normalize
from playground.checker import Check, StudentError, messages, numeric_check
from playground.diagnosis import explain
from playground.passes import (ADD, DOUBLE, MULTIPLY, Pass, Pipeline, Sampler, Source,
                               Target, Texture, run)

HERE = Path(__file__).resolve().parent
PROBE_SIZE, PROBE_TABLE, PROBE_M, PROBE_ETA = 256, 128, 0.3, 1.5
PROBE_MATERIAL = {"ambient": [0.01, 0.01, 0.01], "diffuse": [0.1, 0.05, 0.02],
                  "specular": [1.0, 1.0, 1.0], "light_color": [1.0, 1.0, 1.0]}
TABLE_RTOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01
PROBE_LIGHTS = (normalize([0.6, 0.5, 0.62]), normalize([0.97, 0.05, 0.2]))


# ---- float64 truth -----------------------------------------------------------------------------
def grid(size):
    return np.linspace(0.0, 1.0, size)


def t1_truth(m, eta, size):
    c = grid(size)
    return brdf.t1(c[:, None], c[None, :], m, eta)


def t2_truth(m, size):
    c = grid(size)
    return brdf.t2(c[:, None], c[None, :], m)


def coords_truth(n, l, v, mistake=None):
    """(cos θ, cos δ, cos α, cos β) per row; the mistakes the texcoords check can name."""
    n = np.asarray(n, dtype=np.float64)
    nn = n if mistake == "unnormalised" else normalize(n)
    if mistake == "light_reversed":
        l = -l
    h = (l + v) if mistake == "h_unnormalised" else brdf.half_vector(l, v)
    dot = lambda a, b: np.sum(a * b, axis=-1)            # noqa: E731
    ct, cd, ca, cb = dot(h, l), dot(nn, h), dot(nn, l), dot(nn, v)
    if mistake == "f_by_nv":
        ct = cb
    if mistake == "g_by_nh":
        ca = cd
    if mistake == "alpha_beta_swapped":
        ca, cb = cb, ca
    return np.stack([ct, cd, ca, cb], axis=-1)


COORD_MISTAKES = {
    "unnormalised": "normalise the normals first: they need not have unit length.",
    "light_reversed": "the light vector points the wrong way: l already points towards the light.",
    "h_unnormalised": "the half vector is not normalised: h = (l + v)/|l + v|.",
    "f_by_nv": "cos θ (the Fresnel angle) is h·l, not n·v: F depends on the angle between the "
               "light and the microfacet normal h.",
    "g_by_nh": "cos α is n·l, not n·h: G depends on the light and view directions, not on h.",
    "alpha_beta_swapped": "cos α (n·l) and cos β (n·v) are swapped: the order is "
                          "(cos θ, cos δ, cos α, cos β).",
}


def lookup2(table, c1, c2):
    """GL_LINEAR + GL_CLAMP_TO_EDGE on a table whose texel (i, j) is exact at cosines
    (i/(W-1), j/(H-1)); a table of one texel along an axis is constant along it."""
    w, h = table.shape
    x = np.clip(np.asarray(c1), 0, 1) * (w - 1)
    y = np.clip(np.asarray(c2), 0, 1) * (h - 1)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = x - x0, y - y0
    return ((table[x0, y0] * (1 - fx) + table[x1, y0] * fx) * (1 - fy)
            + (table[x0, y1] * (1 - fx) + table[x1, y1] * fx) * fy)


def shade_truth(n, l, v, t1, t2, mat, mistake=None):
    cmist = mistake if mistake in COORD_MISTAKES else None
    ct, cd, ca, cb = np.moveaxis(coords_truth(n, l, v, cmist), -1, 0)
    w1, w2 = t1.shape[0], t2.shape[0]
    if mistake == "half_texel":                 # u = c instead of (c (N-1) + 0.5)/N
        ct, cd = ct * w1 / (w1 - 1) - 0.5 / (w1 - 1), cd * w1 / (w1 - 1) - 0.5 / (w1 - 1)
        ca, cb = ca * w2 / (w2 - 1) - 0.5 / (w2 - 1), cb * w2 / (w2 - 1) - 0.5 / (w2 - 1)
    # one table's lookup swapped alone is a different picture from both swapped: model each
    a1, b1 = (cd, ct) if mistake in ("lookup_transposed", "t1_lookup_swapped") else (ct, cd)
    a2, b2 = (cb, ca) if mistake in ("lookup_transposed", "t2_lookup_swapped") else (ca, cb)
    spec = lookup2(t1, a1, b1) * lookup2(t2, a2, b2)
    lit = (coords_truth(n, l, v, cmist)[..., 2] > 0) & (coords_truth(n, l, v, cmist)[..., 3] > 0)
    spec = np.where(lit, spec, 0.0) * (mistake != "no_specular")
    diff = ca if mistake == "unclamped_diffuse" else np.maximum(ca, 0)
    g = lambda k: np.asarray(mat[k], dtype=np.float64)   # noqa: E731
    return g("ambient") + g("light_color") * (g("diffuse") * diff[..., None]
                                              + g("specular") * spec[..., None])


SHADER_MISTAKES = {
    **{k: v for k, v in COORD_MISTAKES.items() if k != "unnormalised"},
    "unnormalised": "the interpolated normal is shorter than 1 between vertices: normalize(n).",
    "no_specular": "there is no highlight: add u_light_color * u_specular * T1 * T2.",
    "half_texel": "your table lookup is off by half a texel: with GL_LINEAR, cosine c sits at "
                  "u = (c (N - 1) + 0.5) / N.",
    "lookup_transposed": "the tables are looked up with their coordinates swapped: u_t1 takes "
                         "(cos θ, cos δ) as (s, t), u_t2 takes (cos α, cos β).",
    "t1_lookup_swapped": "u_t1 is looked up with its coordinates swapped: it takes (cos θ, cos δ) "
                         "as (s, t).",
    "t2_lookup_swapped": "u_t2 is looked up with its coordinates swapped: it takes (cos α, cos β) "
                         "as (s, t).",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
}


# ---- child process -----------------------------------------------------------------------------
def probe_inputs():
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.3])
    l = np.tile(PROBE_LIGHTS[0], (PROBE_SIZE, 1))
    l[PROBE_SIZE // 2:] = PROBE_LIGHTS[1]
    v = np.tile([0.0, 0.0, 1.0], (PROBE_SIZE, 1))
    n[:6] = -l[:6]                                   # light exactly behind
    n[6:12] = normalize(l[6:12] + v[6:12])           # at the highlight peak
    v[12:14] = -l[12:14]                             # l = -v: h undefined
    return n, l, v, rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))


def _keys(scene):
    m, eta = float(scene.material["roughness"]), float(scene.material.get("eta", 1.5))
    size = int(scene.table.get("size", 128))
    return f"t1/{m:g}/{eta:g}/{size}", f"t2/{m:g}/{size}", (m, eta, size)


def uses_vertex_coords(scene) -> bool:
    return scene.render.get("path", "pixel") != "pixel"


_asked: set = set()


def compute(student, scene, call):
    k1, k2, (m, eta, size) = _keys(scene)
    for key, fn, args in ((k1, "t1_table", (m, eta, size)), (k2, "t2_table", (m, size))):
        if key not in _asked:
            _asked.add(key)
            call(key, "ts", fn, *args)
    if "probe" not in _asked:
        _asked.add("probe")
        n, _, v, scale = probe_inputs()
        for i, light in enumerate(PROBE_LIGHTS):
            call(f"probe/texcoords/{i}", "ts", "texcoords", n * scale, light.copy(), v.copy())
    if uses_vertex_coords(scene):              # only the 1999 paths need per-vertex coordinates
        s = rnd.setup(scene)
        call(f"{scene.name}/texcoords", "ts", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions))


# ---- numeric checks ----------------------------------------------------------------------------
def _table(ctx, key, what):
    t = ctx.numeric(ctx.output(key, what), what, ndim=2)
    if min(t.shape) < 2 or t.shape[0] != t.shape[1]:
        raise StudentError(f"{what} must be square and at least 2×2; yours is {t.shape}.")
    return t


def _table_messages(ctx, which, key, what, truth_fn, mistakes) -> list[str]:
    try:
        t = _table(ctx, key, what)
    except StudentError as exc:
        msg = str(exc)
        if which == "t2" and "NaN" in msg:
            msg += " At cos β = 0 the formula G/(π cos β) is 0/0: T2 must be 0 where cos α or cos β is 0."
        return [msg]
    if t.shape[0] != t.shape[1]:
        return [f"{what} must be square (size × size); yours is {t.shape}."]
    truth = truth_fn(t.shape[0])
    tol = TABLE_RTOL * np.maximum(1.0, np.abs(truth))
    if (np.abs(t - truth) <= tol).all():
        return []
    for hint, pred in mistakes(t.shape[0]).items():
        if (np.abs(t - pred) <= 10 * tol).all():
            return [f"{what}: {hint}"]
    i, j = np.unravel_index(int(np.argmax(np.abs(t - truth) / tol)), t.shape)
    c = grid(t.shape[0])
    return [f"{what}: entry [{i}, {j}] (c = {c[i]:.4f}, {c[j]:.4f}) is {t[i, j]:.6g}, expected "
            f"{truth[i, j]:.6g}."]


def _t1_mistakes(m, eta):
    def models(size):
        c = grid(size)
        f, d = brdf.fresnel_dielectric(c, eta), brdf.beckmann(c, m)
        schlick = brdf.fresnel_schlick(c, ((eta - 1) / (eta + 1)) ** 2)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            bare = np.where(c > 0, np.exp(-(1 - c * c) / np.maximum(c * c, 1e-300) / (m * m)), 0)
        return {
            "T1 is 1/π of F·D: that D/π is the modern normalisation; the paper's π form keeps "
            "D = exp(-tan²δ/m²)/(m² cos⁴δ) and puts the π in T2.": np.outer(f, d) / np.pi,
            "D is not normalised: D = exp(-tan²δ/m²) / (m² cos⁴δ), with the 1/(m² cos⁴δ) factor.":
                np.outer(f, bare),
            "you used Schlick's approximation for F; this lesson asks for the exact Fresnel "
            "equations (unpolarised, index η).": np.outer(schlick, d),
            "your table is transposed: T1[i, j] is for cos θ = c_i (rows) and cos δ = c_j.":
                np.outer(f, d).T,
        }
    return models


def _t2_mistakes(m):
    def models(size):
        c = grid(size)
        g1 = brdf.smith_schlick_g1(c, m)
        t2 = brdf.t2(c[:, None], c[None, :], m)
        return {
            "T2 = G/(4 cos β) is the modern microfacet normalisation; the paper's π form is "
            "G/(π cos β) (and then T1 has no 1/π).": t2 * np.pi / 4,
            "T2 lacks the 1/π: T2 = G/(π cos β).": t2 * np.pi,
            "your table is transposed: T2[i, j] is for cos α = c_i (rows) and cos β = c_j.": t2.T,
            "T2 is G alone: divide by π cos β.": np.outer(g1, g1) * (c[None, :] > 0),
        }
    return models


def _coords_messages(ctx, key, n, l, v, what) -> list[str]:
    got = ctx.numeric(ctx.output(key, what), what, ndim=2)
    if got.shape != (len(n), 4):
        return [f"{what} must have shape ({len(n)}, 4); yours has {got.shape}."]
    hint = explain(got, lambda mis: coords_truth(n, l, v, mis), COORD_MISTAKES, COORD_TOL,
                   lambda i: f"n = {np.round(n[i], 3)}, l = {np.round(l[min(i, len(l) - 1)], 3)}")
    return [f"{what}: {hint}"] if hint else []


def _probe(ctx):
    n, l, v, scale = probe_inputs()
    n_in = n * scale
    t1, t2 = t1_truth(PROBE_M, PROBE_ETA, PROBE_TABLE), t2_truth(PROBE_M, PROBE_TABLE)
    pipe = _pixel_pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,))
    target = Target(PROBE_SIZE, 1, depth=False)
    texs = {f"u_probe_{k}": (Texture(a[None].astype(np.float32)), Sampler("nearest"))
            for k, a in (("n", n_in), ("l", l), ("v", v))}
    tex1, tex2 = table_texture(t1, "float32"), table_texture(t2, "float32")
    try:
        run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                 textures={"u_t1": tex1, "u_t2": tex2, **texs},
                 uniforms=_material_uniforms(PROBE_MATERIAL, PROBE_M, PROBE_ETA, t1.shape,
                                             t2.shape)))
        got = target.read()[0, :, :3].astype(np.float64)
    finally:
        for t in [target, tex1, tex2] + [x for x, _ in texs.values()]:
            t.release()
    return got, (n_in, l, v, t1, t2)


def _shader_messages(ctx) -> list[str]:
    got, (n, l, v, t1, t2) = _probe(ctx)
    if not np.isfinite(got).all():
        i = int(np.argmin(np.isfinite(got).all(axis=1)))
        return [f"ts.frag: shade() returns NaN/Inf for n = {np.round(n[i], 3)}, l = "
                f"{np.round(l[i], 3)}, v = {np.round(v[i], 3)}: normalize() of a zero vector "
                "(l = -v has no half vector) or a division by zero?"]
    hint = explain(got, lambda mis: shade_truth(n, l, v, t1, t2, PROBE_MATERIAL, mis),
                   SHADER_MISTAKES, SHADER_TOL,
                   lambda i: f"n = {np.round(n[i], 3)}, l = {np.round(l[i], 3)}, v = {np.round(v[i], 3)}")
    return [f"ts.frag: {hint}"] if hint else []


def early_checks(ctx) -> list[Check]:
    """Checks that need no output of the student's Python: run while its child process works."""
    return [numeric_check("shader", messages(_shader_messages, ctx, shader="ts.frag"),
                          ctx.lesson.points.get("shader", 2), kind="shader")]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    scenes = [ctx.lesson.scene(name) for name in ctx.lesson.scenes]
    t1_msgs, t2_msgs = [], []
    for (k1, k2, (m, eta, size)) in dict.fromkeys(_keys(sc) for sc in scenes):
        t1_msgs += _table_messages(ctx, "t1", k1, f"t1_table({m:g}, {eta:g}, {size})",
                                   lambda s, m=m, eta=eta: t1_truth(m, eta, s),
                                   _t1_mistakes(m, eta))
        t2_msgs += _table_messages(ctx, "t2", k2, f"t2_table({m:g}, {size})",
                                   lambda s, m=m: t2_truth(m, s), _t2_mistakes(m))
    n, _, v, scale = probe_inputs()
    jobs = [(f"probe/texcoords/{i}", n * scale, light[None], v,
             f"texcoords(…) on test normals (light {i + 1})") for i, light in enumerate(PROBE_LIGHTS)]
    for sc in scenes:
        if uses_vertex_coords(sc):
            s = rnd.setup(sc)
            jobs.append((f"{sc.name}/texcoords", s.mesh.normals, s.lights[0].direction[None],
                         s.camera.view_dir(s.mesh.positions), f"texcoords for scene {sc.name}"))
    coord_msgs = [m for job in jobs for m in messages(_coords_messages, ctx, *job)]
    return [numeric_check("t1", t1_msgs, pts.get("t1", 2)),
            numeric_check("t2", t2_msgs, pts.get("t2", 2)),
            numeric_check("texcoords", coord_msgs, pts.get("texcoords", 2))]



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
    vertex = vertex or (Source.fixed("lighting.glsl"), Source.fixed("transform.vert"))
    return Pipeline(tuple(vertex), (Source.file(HERE / "shaders" / "uniforms.glsl"), student,
                                    Source.file(HERE / "shaders" / main)))


def constant_cos_theta(s) -> float | None:
    """h·l for the whole scene when light and viewer are both at infinity, else None."""
    if not s.camera.orthographic:
        return None
    l, v = s.lights[0].direction, s.camera.view_dir()
    return float(np.dot(brdf.half_vector(l, v), l))


def collapse_t1(t1, cos_theta):
    """T1 at a fixed cos θ: the (1, N) row a bilinear lookup would give, as one column."""
    x = np.clip(cos_theta, 0, 1) * (t1.shape[0] - 1)
    i0 = int(np.floor(x))
    i1 = min(i0 + 1, t1.shape[0] - 1)
    return (t1[i0] * (1 - (x - i0)) + t1[i1] * (x - i0))[None, :]


def _scale(t, enabled):
    """Per-table scale factor: the power of two that brings the table into [0, 1] for 8 bits."""
    peak = float(t.max())
    s = 2.0 ** np.ceil(np.log2(peak)) if (enabled and peak > 1.0) else 1.0
    return t / s, s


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
    k1, k2, (m, eta, _) = _keys(scene)
    t1 = _table(ctx, k1, "t1_table")
    t2 = _table(ctx, k2, "t2_table")
    mat = dict(scene.material, light_color=s.lights[0].color)
    precision = scene.table.get("precision", "float32")
    path = scene.render.get("path", "pixel")
    ct = constant_cos_theta(s) if scene.table.get("collapse", True) else None
    if ct is not None:                     # model only what the scene needs: T1 becomes 1D
        t1 = collapse_t1(t1, ct)
    # scale factors: the fixed paths restore them by blending; a shader reads u_t1/u_t2_scale
    t1s, s1 = _scale(t1, scene.table.get("scale", False))
    t2s, s2 = _scale(t2, scene.table.get("scale", False))
    tex1, tex2 = table_texture(t1s, precision), table_texture(t2s, precision)
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    base = {**s.uniforms(), **_material_uniforms(mat, m, eta, t1.shape, t2.shape),
            "u_t1_scale": s1, "u_t2_scale": s2}
    try:
        if path == "pixel":
            passes = [Pass(_pixel_pipeline(ctx, "pixel_main.frag"), target,
                           rnd.gpu_geometry(s.mesh), uniforms=base,
                           textures={"u_t1": tex1, "u_t2": tex2})]
        else:
            passes = _fixed_passes(scene, ctx, s, base, tex1, tex2, t1.shape, t2.shape, s1 * s2,
                                   target, mat, path)
    except BaseException:
        for obj in (target, tex1, tex2):
            obj.release()
        raise
    ctx.stats[scene.name] = {"path": path, "passes": len(passes),
                             "cos_theta_constant": ct is not None,
                             "t1_texels": list(t1.shape), "t2_texels": list(t2.shape),
                             "table_bytes": tex1.nbytes + tex2.nbytes}
    return passes, target, (target, tex1, tex2)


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
                     textures={"u_unit0": tex1, "u_unit1": tex2})]
    # two passes, one texture each: T1 into the framebuffer, then T2 multiplied in by blending
    g1 = rnd.gpu_geometry(s.mesh, a_texcoord0=coords[:, 0:2])
    g2 = rnd.gpu_geometry(s.mesh, a_texcoord0=coords[:, 2:4])
    out = [Pass(TEXTURE_PASS, target, g1, uniforms=unlit, textures={"u_unit0": tex1}),
           Pass(TEXTURE_PASS, target, g2, clear=None, blend=MULTIPLY,
                uniforms={**unlit, "u_color": (1.0, 1.0, 1.0),
                          "u_texture_matrix0": _texmatrix(shape2)}, textures={"u_unit0": tex2})]
    # restore the tables' scale factors: each (DST_COLOR, ONE) pass of white doubles the frame
    for _ in range(int(round(np.log2(scale)))):
        out.append(Pass(COLOR_PASS, target, g1, clear=None, blend=DOUBLE,
                        uniforms={**unlit, "u_color": (1.0, 1.0, 1.0)}))
    if path == "two_pass_diffuse" and np.any(np.asarray(mat["diffuse"]) > 0):
        out.append(Pass(COLOR_PASS, target, g1, clear=None, blend=ADD, uniforms=base))
    return out
