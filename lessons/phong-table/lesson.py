"""Lesson phong-table: the specular lobe cos^n as a texture indexed by a cosine.

Three hooks for the engine: ``compute`` (in the student's child process: which student functions
to call with which inputs), ``numeric_checks`` (table, texture coordinates, shader probe) and
``render`` (the passes of one scene). Truth is float64 numpy; each known mistake is modelled too, so
the checker can say which one a wrong result looks like.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from playground import render as rnd
from playground.camera import normalize
from playground.checker import Check, StudentError, messages, numeric_check
from playground.diagnosis import explain
from playground.passes import Pass, Pipeline, Sampler, Source, Target, Texture, run

HERE = Path(__file__).resolve().parent
PROBE_SIZE, PROBE_EXPONENT, PROBE_TABLE = 256, 20.0, 256
PROBE_MATERIAL = {"ambient": [0.02, 0.02, 0.02], "diffuse": [0.3, 0.2, 0.1],
                  "specular": [0.7, 0.7, 0.7], "light_color": [1.0, 1.0, 1.0]}
TABLE_TOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01


# ---- float64 truth ---------------------------------------------------------------------------
def table_truth(exponent, size):
    return np.maximum(np.linspace(-1.0, 1.0, size), 0.0) ** exponent


def cosine(n, l, v, model):
    """Phong r·v (r = 2(n·l)n − l) or Blinn n·h, for unit row vectors."""
    nl = np.sum(n * l, axis=-1)
    if model == "phong":
        return np.sum((2 * nl[..., None] * n - l) * v, axis=-1)
    return np.sum(n * normalize(l + v), axis=-1)


def texcoords_truth(n, l, v, model):
    return np.where(np.sum(n * l, axis=-1) > 0, cosine(n, l, v, model), -1.0)


def table_lookup(table, c):
    """What GL_LINEAR with texel-centre addressing returns for cosine c (texel i at c_i)."""
    size = len(table)
    x = np.clip((np.asarray(c) + 1) / 2 * (size - 1), 0, size - 1)
    return np.interp(x, np.arange(size), table)


def shade_truth(n, l, v, model, table, mat, mistake=None):
    n = np.asarray(n, dtype=np.float64)
    nn = n if mistake == "no_normalize" else normalize(n)
    if mistake == "light_reversed":
        l = -l
    nl = np.sum(nn * l, axis=-1)
    m = {"model_swapped": "blinn" if model == "phong" else "phong"}.get(mistake, model)
    c = cosine(nn, l, v, m)
    if mistake == "reflect_sign":
        c = -c
    if mistake == "h_unnormalized" and model == "blinn":
        c = np.sum(nn * (l + v), axis=-1)
    size = len(table)
    if mistake == "half_texel":                  # u = (c + 1) / 2, no texel-centre mapping
        c = np.clip(c * size / (size - 1), -1, 1)
    if mistake == "angle_index":                 # u = acos(c) / π
        u = np.arccos(np.clip(c, -1, 1)) / np.pi
        c = (u - 0.5) * 2 * size / (size - 1)
    spec = table_lookup(table, c) * (mistake != "no_specular")
    if mistake != "no_gate":
        spec = np.where(nl > 0, spec, 0.0)
    diff = nl if mistake == "unclamped_diffuse" else np.maximum(nl, 0)
    g = lambda k: np.asarray(mat[k], dtype=np.float64)   # noqa: E731
    return g("ambient") + g("light_color") * (g("diffuse") * diff[..., None]
                                              + g("specular") * spec[..., None])


SHADER_MISTAKES = {
    "no_specular": "there is no highlight: add u_light_color * u_specular * T(c), with T looked up "
                   "in u_table.",
    "no_normalize": "the interpolated normal is shorter than 1 between vertices: normalize(n) "
                    "before using it.",
    "light_reversed": "the light vector points the wrong way: l already points from the surface "
                      "towards the light.",
    "half_texel": "your lookup is off by half a texel: with GL_LINEAR, c = -1 sits at the centre "
                  "of texel 0, u = 0.5/N, and c = +1 at u = 1 - 0.5/N, so "
                  "u = (0.5 (c + 1)(N - 1) + 0.5) / N.",
    "no_gate": "there is a highlight where n·l <= 0: the light is below the horizon there, so "
               "the specular term must be 0.",
    "unclamped_diffuse": "the diffuse term goes negative: clamp n·l with max(n·l, 0).",
    "reflect_sign": "the reflected vector has the wrong sign: GLSL's reflect(I, n) expects I "
                    "pointing towards the surface, so r = reflect(-l, n).",
    "model_swapped": "Phong and Blinn-Phong are swapped: u_model 0 is Phong (r·v), 1 is "
                     "Blinn-Phong (n·h).",
    "h_unnormalized": "the half vector is not normalised: h = normalize(l + v).",
    "angle_index": "you index the table by the angle (acos) instead of by the cosine itself.",
}


# ---- child process: what to ask of the student's code -----------------------------------------
PROBE_LIGHTS = {"phong": normalize([0.6, 0.5, 0.62]), "blinn": normalize([0.95, 0.05, 0.3])}


def probe_inputs():
    """Deterministic test directions: random normals (lengths 0.6–1.4), a grazing light, fixed v."""
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)) + [0.0, 0.0, 1.2])
    l = np.tile(PROBE_LIGHTS["phong"], (PROBE_SIZE, 1))
    l[PROBE_SIZE // 2:] = PROBE_LIGHTS["blinn"]               # the second half: grazing light
    v = np.tile([0.0, 0.0, 1.0], (PROBE_SIZE, 1))
    n[:8] = -l[:8]                                            # light exactly behind
    n[8:16] = normalize(l[8:16] + v[8:16])                    # exactly at the highlight peak
    return n, l, v, rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1))


def _table_key(scene):
    return f"table/{float(scene.material['exponent']):g}/{int(scene.table.get('size', 256))}"


_asked: set = set()


def compute(student, scene, call):
    key = _table_key(scene)
    if key not in _asked:
        _asked.add(key)
        call(key, "phong", "phong_table", float(scene.material["exponent"]),
             int(scene.table.get("size", 256)))
    if "probe" not in _asked:
        _asked.add("probe")
        n, l, v, _ = probe_inputs()
        for model, light in PROBE_LIGHTS.items():
            call(f"probe/texcoords/{model}", "phong", "texcoords", n.copy(), light.copy(), v.copy(),
                 model)
    if scene.render.get("path") == "vertex":
        s = rnd.setup(scene)
        call(f"{scene.name}/texcoords", "phong", "texcoords", s.mesh.normals.copy(),
             s.lights[0].direction.copy(), s.camera.view_dir(s.mesh.positions),
             scene.material.get("model", "phong"))


# ---- parent process: numeric checks ----------------------------------------------------------
def _scenes(ctx):
    return [ctx.lesson.scene(n) for n in ctx.lesson.scenes]


def _table_messages(ctx, scene) -> list[str]:
    exponent, size = float(scene.material["exponent"]), int(scene.table.get("size", 256))
    what = f"phong_table({exponent:g}, {size})"
    t = ctx.numeric(ctx.output(_table_key(scene), what), what, ndim=1)
    if len(t) < 2:
        return [f"{what} must have at least 2 entries; yours has {len(t)}."]
    truth = table_truth(exponent, len(t))
    err = np.abs(t - truth).max()
    if err <= TABLE_TOL:
        return []
    c = np.linspace(-1, 1, len(t))
    # Whole-table mistakes first: when one explains the table (and better than the truth does),
    # its hint alone is shown, since the end-point and sign messages below would only list its
    # symptoms (T(1) = 0, T(-1) = 1).
    for hint, preds in _table_mistakes(exponent, len(t), truth):
        e = min(np.abs(t - p).max() for p in preds)
        if e <= 10 * TABLE_TOL and e < 0.5 * err:
            return [f"{what}: {hint}"]
    msgs = []
    if abs(t[-1] - 1) > TABLE_TOL:
        guess = next((f" (did you divide by {name}?)" for name, f in
                      (("π", np.pi), ("2π", 2 * np.pi), ("2", 2.0)) if abs(t[-1] * f - 1) < 0.01), "")
        msgs.append(f"T(c = 1.0) should be 1, yours is {t[-1]:.4g}{guess}.")
    neg = c < -1e-9
    if np.abs(t[neg]).max() > TABLE_TOL:
        i = int(np.argmax(np.abs(t) * neg))
        msgs.append(f"entries for negative cosines must be 0 (the lobe points away there); yours "
                    f"has T({c[i]:.3f}) = {t[i]:.4g}: clamp with max(c, 0) before the power.")
    ok = (c > 0.3) & (c < 0.98) & (t > 1e-12) & (truth > 1e-12)
    if ok.sum() > 3:
        fit = float(np.median(np.log(t[ok]) / np.log(c[ok])))
        resid = np.abs(np.log(t[ok]) - fit * np.log(c[ok])).max()
        if resid < 0.05 and abs(fit - exponent) > 0.05 * exponent:
            msgs.append(f"your table falls off like cos^{fit:.3g}, but the scene asks for exponent "
                        f"{exponent:g}: use the exponent argument.")
    if not msgs:
        i = int(np.argmax(np.abs(t - truth)))
        msgs.append(f"entry {i} (c = {c[i]:.4f}) is {t[i]:.5g}, expected {truth[i]:.5g}.")
    return [f"{what}: {m}" for m in msgs]


_ANGLE_HINT = ("your table is indexed by the angle, but the texture coordinate is the cosine "
               "itself: entry i holds max(c_i, 0)^n at c_i = -1 + 2i/(N-1), not cos(θ_i)^n.")


def _table_mistakes(exponent, size, truth):
    """(hint, candidate tables) for the whole-table mistakes students make."""
    cosines = [np.cos(np.linspace(a, b, size))
               for a, b in ((0, np.pi), (np.pi, 0), (0, np.pi / 2), (np.pi / 2, 0))]
    found = [(_ANGLE_HINT, [np.maximum(x, 0) ** exponent for x in cosines])]
    if float(exponent).is_integer():     # cos(θ)^n without the clamp is only real for whole n
        found.append((_ANGLE_HINT + " Clamp with max(c, 0) before the power, too: entries for "
                      "negative cosines must be 0.", [x ** exponent for x in cosines[:2]]))
    found += [
        ("your table runs backwards: entry 0 is for c = -1, the last for c = +1.", [truth[::-1]]),
        ("your sample positions are texel centres; here entry i is for c_i = -1 + 2i/(N-1) "
         "exactly (np.linspace(-1, 1, N)).",
         [np.maximum(-1 + (2 * np.arange(size) + 1) / size, 0) ** exponent]),
    ]
    return found


def _coords_messages(ctx, key, n, l, v, model, what) -> list[str]:
    got = ctx.numeric(ctx.output(key, what), what, ndim=1, length=len(n))
    truth = texcoords_truth(n, l, v, model)
    if np.abs(got - truth).max() <= COORD_TOL:
        return []
    other = "blinn" if model == "phong" else "phong"
    nl = np.sum(n * l, axis=-1)
    preds = {
        "the light vector points the wrong way: l already points towards the light.":
            texcoords_truth(n, -l, v, model),
        f"you computed the {other} cosine where {model} was asked (model argument).":
            texcoords_truth(n, l, v, other),
        "where n·l <= 0 the coordinate must be -1 (the table's zero end); yours lets the "
        "highlight leak over the horizon.": cosine(n, l, v, model),
        "the reflected vector has the wrong sign: r = 2(n·l)n - l.":
            np.where(nl > 0, -cosine(n, l, v, model), -1.0),
        "the half vector is not normalised: h = (l + v) / |l + v|.":
            np.where(nl > 0, np.sum(n * (l + v), axis=-1), -1.0),
    }
    for msg, pred in preds.items():
        if np.abs(got - pred).max() <= 10 * COORD_TOL:
            return [f"{what}: {msg}"]
    i = int(np.argmax(np.abs(got - truth)))
    return [f"{what}: vertex {i} (n = {np.round(n[i], 3)}) gives {got[i]:.5g}, expected "
            f"{truth[i]:.5g}."]


def _probe_shader(ctx):
    """Render shade() on the probe inputs; returns (got, inputs)."""
    n, l, v, scale = probe_inputs()
    n_in = n * scale                      # unnormalised, as interpolated normals are
    table = table_truth(PROBE_EXPONENT, PROBE_TABLE)
    pipe = _pixel_pipeline(ctx, "probe_main.frag", vertex=(rnd.FULLSCREEN_VERT,))
    target = Target(PROBE_SIZE, 1, depth=False)
    texs = {f"u_probe_{k}": (Texture(a[None].astype(np.float32)), Sampler("nearest"))
            for k, a in (("n", n_in), ("l", l), ("v", v))}
    results = {}
    try:
        for model in ("phong", "blinn"):
            tt = Texture(table)
            run(Pass(pipe, target, rnd.fullscreen_quad(), depth_test=False,
                     textures={"u_table": tt, **texs},
                     uniforms=_material_uniforms(PROBE_MATERIAL, model, PROBE_EXPONENT, len(table))))
            results[model] = target.read()[0, :, :3].astype(np.float64)
            tt.release()
    finally:
        target.release()
        for tex, _ in texs.values():
            tex.release()
    return results, (n_in, l, v, table)


def _shader_messages(ctx) -> list[str]:
    got, (n, l, v, table) = _probe_shader(ctx)
    msgs = []
    for model, out in got.items():
        if not np.isfinite(out).all():
            i = int(np.argmin(np.isfinite(out).all(axis=1)))
            msgs.append(f"phong.frag ({model}): shade() returns NaN/Inf for n = {np.round(n[i], 3)}, "
                        f"l = {np.round(l[i], 3)}: normalize() of a zero vector or pow() of a "
                        "negative base?")
            continue
        hint = explain(out, lambda m: shade_truth(n, l, v, model, table, PROBE_MATERIAL, m),
                       SHADER_MISTAKES, SHADER_TOL,
                       lambda i: f"n = {np.round(n[i], 3)}, l = {np.round(l[i], 3)}, "
                                 f"v = {np.round(v[i], 3)}")
        if hint is not None:
            msgs.append(f"phong.frag ({model}): {hint}")
    return msgs


def early_checks(ctx) -> list[Check]:
    """Checks that need no output of the student's Python: run while its child process works."""
    return [numeric_check("shader", messages(_shader_messages, ctx, shader="phong.frag"),
                          ctx.lesson.points.get("shader", 2), kind="shader")]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    tables = {_table_key(sc): sc for sc in _scenes(ctx)}       # each exponent and size once
    table_msgs = [m for sc in tables.values() for m in messages(_table_messages, ctx, sc)]
    n, l, v, _ = probe_inputs()
    jobs = [(f"probe/texcoords/{m}", n, light[None], v, m,
             f"texcoords(…, model={m!r}) on test normals") for m, light in PROBE_LIGHTS.items()]
    for sc in _scenes(ctx):
        if sc.render.get("path") == "vertex":
            s = rnd.setup(sc)
            jobs.append((f"{sc.name}/texcoords", s.mesh.normals, s.lights[0].direction[None],
                         s.camera.view_dir(s.mesh.positions), sc.material.get("model", "phong"),
                         f"texcoords for scene {sc.name}"))
    coord_msgs = [m for job in jobs for m in messages(_coords_messages, ctx, *job)]
    return [numeric_check("table", table_msgs, pts.get("table", 2)),
            numeric_check("texcoords", coord_msgs, pts.get("texcoords", 2))]



# ---- parent process: the passes of one scene ---------------------------------------------------
def _material_uniforms(mat, model, exponent, size) -> dict:
    return {"u_ambient": mat.get("ambient", [0.0, 0.0, 0.0]), "u_diffuse": mat["diffuse"],
            "u_specular": mat["specular"], "u_light_color": mat.get("light_color", [1, 1, 1]),
            "u_model": 0 if model == "phong" else 1, "u_exponent": float(exponent),
            "u_table_size": float(size)}


def _pixel_pipeline(ctx, main: str, vertex=None) -> Pipeline:
    if not (ctx.submission / "phong.frag").is_file():
        raise StudentError(f"{ctx.submission / 'phong.frag'} is missing: copy it from starter/.")
    student = ctx.glsl("phong.frag")
    if "shade" not in student.text:
        raise StudentError("phong.frag must define vec3 shade(vec3 n, vec3 l, vec3 v).")
    vertex = vertex or (Source.fixed("lighting.glsl"), Source.fixed("transform.vert"))
    return Pipeline(tuple(vertex), (Source.file(HERE / "shaders" / "uniforms.glsl"), student,
                                    Source.file(HERE / "shaders" / main)))


VERTEX_PATH = Pipeline((Source.fixed("lighting.glsl"), Source.fixed("transform.vert")),
                       (Source.fixed("texenv.glsl"), Source.fixed("vertex_table.frag")))


def render(scene, ctx) -> np.ndarray:
    s = rnd.setup(scene)
    mat, model = dict(scene.material), scene.material.get("model", "phong")
    mat["light_color"] = s.lights[0].color
    what = f"phong_table({float(mat['exponent']):g}, {int(scene.table.get('size', 256))})"
    table = ctx.numeric(ctx.output(_table_key(scene), what), what, ndim=1)
    precision = scene.table.get("precision", "float32")
    path = scene.render.get("path", "pixel")
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    tex = Texture(table, precision)
    uniforms = {**s.uniforms(), **_material_uniforms(mat, model, mat["exponent"], len(table))}
    try:
        if path == "vertex":
            key = f"{scene.name}/texcoords"
            coords = ctx.numeric(ctx.output(key, "texcoords"), "texcoords", 1, len(s.mesh.normals))
            size = len(table)
            # s' = c (N-1)/(2N) + 1/2 puts c = ±1 on the end texels' centres; t' = 1/2
            uniforms["u_texture_matrix0"] = ((size - 1) / (2 * size), 0.0, 0.5, 0.5)
            geo = rnd.gpu_geometry(s.mesh, a_texcoord0=coords)
            run(Pass(VERTEX_PATH, target, geo, uniforms=uniforms, textures={"u_table": tex}))
        else:
            run(Pass(_pixel_pipeline(ctx, "pixel_main.frag"), target, rnd.gpu_geometry(s.mesh),
                     uniforms=uniforms, textures={"u_table": tex}))
        return target.read_float()
    finally:
        target.release()
        tex.release()
