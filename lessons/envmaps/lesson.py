"""Lesson envmaps: sphere, cube and dual-paraboloid environment maps on a mirror, per pixel and
through the 1999 texgen + texture-matrix pipeline.

Hooks as in every lesson: ``compute`` (child process: the student's map builders),
``early_checks`` (a probe of the student's GLSL), ``numeric_checks`` (the maps against
:func:`playground.mapbuild.build`), ``render``. A scene's own ``[map]`` table says which map it
uses: ``kind``, ``res``, ``samples`` (sub-samples per texel and axis), ``precision``,
``seamless`` (cube maps), ``view`` (a sphere map's view: ``{eye, target}``, default the camera's)
and ``environment`` ("default" or a lat-long file).
"""
from __future__ import annotations

import copy
import functools
import re
from pathlib import Path

import numpy as np

from playground import camera as cam
from playground import envmap, environment, mapbuild
from playground import render as rnd
from playground.checker import Check, StudentError, messages, numeric_check
from playground.diagnosis import explain
from playground.passes import (Blend, CubeTexture, Pass, Pipeline, Sampler, Source, Target,
                               Texture, run)

HERE = Path(__file__).resolve().parent
KIND_ID = {"sphere": 0, "cube": 1, "paraboloid": 2}
BUILDER = {"sphere": "sphere_map", "cube": "cube_map", "paraboloid": "paraboloid_map"}
MAP_RTOL, MAP_ATOL, MAP_BAD_FRACTION = 1e-3, 1e-5, 0.002
PROBE_TOL = 2e-4


# ---- the scene's map -----------------------------------------------------------------------------
def map_spec(scene) -> dict:
    spec = {"kind": "paraboloid", "res": 64, "samples": 2, "precision": "float32",
            "seamless": True, "environment": "default", **scene.extra.get("map", {})}
    if spec["kind"] not in KIND_ID:
        raise StudentError(f"{scene.path or scene.name}: [map] kind must be one of "
                           f"{sorted(KIND_ID)}, got {spec['kind']!r}")
    return spec


def eye_to_world(scene) -> np.ndarray:
    """The rotation from a map's own frame to the world: a sphere map's eye space (the camera's,
    or [map] view's), the world itself for cube and paraboloid maps."""
    spec = map_spec(scene)
    if spec["kind"] != "sphere":
        return np.eye(3)
    view = spec.get("view") or scene.camera
    return cam.look_at(view.get("eye", [0, 0, 5.0]), view.get("target", [0, 0, 0.0]),
                       view.get("up", [0, 1.0, 0]))[:3, :3].T


def map_key(scene) -> str:
    s = map_spec(scene)
    key = f"{s['kind']}/{s['res']}/{s['samples']}/{s['environment']}"
    return key + ("/" + ",".join(f"{x:.6f}" for x in eye_to_world(scene).ravel())
                  if s["kind"] == "sphere" else "")


def env_function(spec):
    """The environment as a function of directions: the default, or a lat-long file."""
    if spec["environment"] == "default":
        return environment.default_environment
    return mapbuild.latlong_env(environment.load_latlong(spec["environment"]))


def builder_args(scene) -> tuple:
    s = map_spec(scene)
    args = (env_function(s), int(s["res"]), int(s["samples"]))
    return args + ((eye_to_world(scene),) if s["kind"] == "sphere" else ())


@functools.lru_cache(maxsize=32)        # the scenes' maps and the mistake models' variants
def _truth(kind, res, samples, env, e2w, guard=True):
    m = mapbuild.build(kind, env_function({"environment": env}), res, samples, guard,
                       np.array(e2w).reshape(3, 3))
    m.setflags(write=False)              # shared by every caller
    return m


def truth(scene, **variant) -> np.ndarray:
    """The map the scene should get, from :func:`playground.mapbuild.build` (cached, read-only);
    ``variant`` overrides [map] keys, or gives ``guard`` or ``e2w`` (eye_to_world)."""
    s = {**map_spec(scene), **{k: v for k, v in variant.items() if k not in ("guard", "e2w")}}
    e2w = variant.get("e2w", eye_to_world(scene))
    return _truth(s["kind"], int(s["res"]), int(s["samples"]), s["environment"],
                  tuple(np.asarray(e2w).ravel()), variant.get("guard", True))


# ---- child process -------------------------------------------------------------------------------
_asked: set = set()


def compute(student, scene, call):
    key = map_key(scene)
    if key not in _asked:                  # scenes that share a map get one build
        _asked.add(key)
        call(key, "maps", BUILDER[map_spec(scene)["kind"]], *builder_args(scene))


# ---- numeric checks: the maps --------------------------------------------------------------------
SHAPES = {"sphere": lambda r: (r, r, 3), "cube": lambda r: (6, r, r, 3),
          "paraboloid": lambda r: (2, r, r, 3)}


def bad_fraction(got, want) -> float:
    """The fraction of texels off by more than the tolerance (float32 and summation order aside,
    an equal filter gives equal texels; a few may differ where a sub-sample meets an edge).

    A sphere map's texels on and past the rim are not compared: they all stand for the one
    direction −z (eye space), where any environment edge through it makes the value depend on
    the last bit of the direction's rounding."""
    off = (np.abs(got - want) > MAP_RTOL * np.abs(want) + MAP_ATOL).any(axis=-1)
    if off.ndim == 2:                                   # a sphere map (res, res)
        return float(off[envmap._solid_angles("sphere", off.shape[0])[1]].mean())
    return float(off.mean())


def _where(kind, idx) -> str:
    if kind == "sphere":
        return f"row {idx[0]}, column {idx[1]}"
    part = "face " + ["+X", "−X", "+Y", "−Y", "+Z", "−Z"][idx[0]] if kind == "cube" else \
        "half " + ["0 (front, +z)", "1 (back, −z)"][idx[0]]
    return f"{part}, row {idx[1]}, column {idx[2]}"


POINT = ("your texels are point samples at the texel centres (nearest-neighbour resampling): "
         "each texel must be the mean of samples × samples sub-samples inside it. Point samples "
         "alias the thin grid lines and make the sun's edge jagged.")
ROWS = ("your rows are upside down: for 2D maps row 0 is the top row, t = 1.")


def map_mistakes(scene) -> dict:
    """hint -> function giving the map that mistake would produce."""
    kind, ref = map_spec(scene)["kind"], lambda **v: truth(scene, **v)
    common = {POINT: lambda: ref(samples=1)}
    if kind == "paraboloid":
        return {
            "past the rim your map is black: continue the paraboloid formula past x² + y² = 1 "
            "(the guard band). Bilinear taps at the rim read those texels; black there draws a "
            "dark ring along the seam.": lambda: ref(guard=False),
            "your back half is mirrored: both halves use (x, y) = (2s − 1, 2t − 1) with the "
            "same r_x, r_y (the lesson's convention), so a rim direction has the same (s, t) in "
            "both.": lambda: np.stack([ref()[0], ref()[1][:, ::-1]]),
            "your halves are swapped: half 0 is the front, r_z ≥ 0 (the r_z sign convention).":
                lambda: ref()[::-1],
            "your back half equals the front half: the back half has r_z = −(1 − x² − y²)/(1 + "
            "x² + y²), i.e. it uses 1 − r_z, not 1 + r_z.": lambda: np.stack([ref()[0]] * 2),
            ROWS: lambda: ref()[:, ::-1], **common}
    if kind == "cube":
        return {
            "your faces are in the order +X, +Y, +Z, −X, −Y, −Z; GL's is +X, −X, +Y, −Y, +Z, −Z.":
                lambda: ref()[[0, 2, 4, 1, 3, 5]],
            "each pair of faces is swapped (−X before +X …): GL's order is +X, −X, +Y, −Y, +Z, −Z.":
                lambda: ref()[[1, 0, 3, 2, 5, 4]],
            "your +Z and −Z faces are swapped: +Z is the face the default camera looks away "
            "from (it looks down −z).": lambda: ref()[[0, 1, 2, 3, 5, 4]],
            "your faces are upside down: GL's cube faces have t = 0 at the first row, so row i "
            "is t = (i + ½)/res, not top row first.": lambda: ref()[:, ::-1],
            "your faces are mirrored left to right: check sc in the GL table (e.g. +X has "
            "sc = −r_z).": lambda: ref()[:, :, ::-1], **common}
    return {
        "your sphere map is made for the world's +z axis, not for the scene's view: turn each "
        "eye-space direction into the world with eye_to_world before calling env (a sphere map "
        "is valid for one view only).": lambda: ref(e2w=np.eye(3)),
        "you rotated with the inverse of eye_to_world (its transpose): eye-space directions go "
        "to the world as eye_to_world @ d.": lambda: ref(e2w=eye_to_world(scene).T),
        ROWS: lambda: ref()[::-1], **common}


def _map_messages(ctx, scene) -> list[str]:
    s = map_spec(scene)
    what = f"maps.{BUILDER[s['kind']]}(env, {s['res']}, {s['samples']}" + \
        (", eye_to_world)" if s["kind"] == "sphere" else ")")
    got = student_map(ctx, scene, what)
    if not np.any(got):
        return [f"{what} returns only zeros (the starter's placeholder?): build the map as the "
                "lesson text describes."]
    ref = truth(scene)
    bad = bad_fraction(got, ref)
    if bad <= MAP_BAD_FRACTION:
        return []
    best = min(((bad_fraction(got, fn()), hint) for hint, fn in map_mistakes(scene).items()),
               key=lambda x: x[0])
    if best[0] <= 0.01:
        return [f"{what}: {best[1]}"]
    err = np.abs(got - ref).max(axis=-1) / (np.abs(ref).max(axis=-1) + 1e-3)
    idx = np.unravel_index(int(np.argmax(err)), err.shape)
    return [f"{what}: {bad:.1%} of the texels differ from the filtered environment; the worst, "
            f"at {_where(s['kind'], idx)}, is {np.round(got[idx], 4)}, expected "
            f"{np.round(ref[idx], 4)}."]


def student_map(ctx, scene, what=None) -> np.ndarray:
    s = map_spec(scene)
    what = what or f"maps.{BUILDER[s['kind']]}"
    want = SHAPES[s["kind"]](int(s["res"]))
    got = ctx.numeric(ctx.output(map_key(scene), what), what, ndim=len(want))
    if got.shape != want:
        raise StudentError(f"{what} must have shape {want}; yours has {got.shape}.")
    return got


def numeric_checks(ctx) -> list[Check]:
    msgs: dict = {kind: [] for kind in BUILDER}
    seen = set()
    for sc in (ctx.lesson.scene(n) for n in ctx.lesson.scenes):
        if map_key(sc) not in seen:
            seen.add(map_key(sc))
            msgs[map_spec(sc)["kind"]] += messages(_map_messages, ctx, sc)
    pts = ctx.lesson.points
    return [numeric_check(f"{kind}_map", msgs[kind], pts.get(f"{kind}_map", 2))
            for kind in BUILDER if any(map_spec(ctx.lesson.scene(n))["kind"] == kind
                                       for n in ctx.lesson.scenes)]


# ---- early check: the student's GLSL -------------------------------------------------------------
def probe_inputs():
    """(n, v, r): random unit vectors plus the hard cases of each lookup."""
    rng = np.random.default_rng(1999)
    k = 256
    n = cam.normalize(rng.normal(size=(k, 3)))
    v = cam.normalize(rng.normal(size=(k, 3)))
    v *= np.sign(np.sum(n * v, -1, keepdims=True))             # the viewer on the normal's side
    v[:4] = n[:4]                                              # head on: r = n
    r = cam.normalize(rng.normal(size=(k, 3)))
    hard = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0.6, 0.8, 0],
                     [0.6, -0.8, 1e-7], [0.6, 0.8, -1e-7], [1e-3, 0, -1], [0, -1e-3, -1],
                     [1, 1, 1], [-1, 1, -1], [0.3, -0.2, -0.95], [0.01, 0.02, 0.9999]], float)
    r[:len(hard)] = cam.normalize(hard)
    return n, v, r


def reflect_truth(n, v, mistake=None):
    d = np.sum(n * v, -1, keepdims=True)
    return {None: 2 * d * n - v, "neg": v - 2 * d * n, "swapped": n - 2 * d * v,
            "no_two": d * n - v}[mistake]


def paraboloid_truth(r, mistake=None):
    z = np.abs(r[:, 2])
    back = r[:, 2] < 0
    den = 1 + (r[:, 2] if mistake == "one_plus_rz" else z)
    k = 1.0 if mistake == "no_half" else 0.5
    with np.errstate(divide="ignore", invalid="ignore"):     # 1 + r_z = 0 at r = −z
        st = k * r[:, :2] / den[:, None] + 0.5
    if mistake == "back_mirrored":
        st[back, 0] = 1 - st[back, 0]
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    half = back if mistake != "sign_flipped" else ~back
    return np.concatenate([st, half[:, None].astype(float)], -1)


def sphere_truth(r, mistake=None):
    if mistake is None:
        return np.stack(envmap.sphere_map_coords(r), -1)
    z = r[:, 2] - 1 if mistake == "minus" else r[:, 2] + 1
    m = np.sqrt(r[:, 0] ** 2 + r[:, 1] ** 2 + z ** 2) * (1 if mistake == "no_two" else 2)
    st = r[:, :2] / np.where(m > 0, m, 1)[:, None] + 0.5
    if mistake == "t_flipped":
        st[:, 1] = 1 - st[:, 1]
    return st


REFLECT_MISTAKES = {
    "neg": "reflect_dir returns −r, the direction behind the surface: r = 2(n·v)n − v for v "
           "pointing away from the surface (GLSL's reflect(I, N) wants I = −v: reflect(-v, n)).",
    "swapped": "reflect_dir mirrors n about v: the arguments of GLSL's reflect are (I, N), the "
               "normal second: reflect(-v, n).",
    "no_two": "reflect_dir lacks the factor 2: r = 2(n·v)n − v.",
}
PARABOLOID_MISTAKES = {
    "back_mirrored": "paraboloid_st mirrors the back half (s → 1 − s): in this lesson both halves "
                     "use (r_x, r_y) unchanged, so the seam circle has the same (s, t) on both.",
    "sign_flipped": "paraboloid_st picks the wrong half: half 0 (front) is r_z ≥ 0 — the r_z sign "
                    "convention is flipped.",
    "one_plus_rz": "paraboloid_st divides by 1 + r_z for both halves: the back half needs 1 − r_z, "
                   "i.e. 1 + |r_z|.",
    "no_half": "paraboloid_st lacks the factor ½: (s, t) = ½ (r_x, r_y)/(1 + |r_z|) + ½.",
    "t_flipped": "paraboloid_st flips t: t = ½ r_y/(1 + |r_z|) + ½, with t = 1 at the top (+y).",
}
SPHERE_MISTAKES = {
    "minus": "sphere_st uses r_z − 1: GL's sphere map has m = 2 sqrt(r_x² + r_y² + (r_z + 1)²), "
             "centred on r = +z (towards the viewer).",
    "no_two": "sphere_st lacks the factor 2 in m = 2 sqrt(r_x² + r_y² + (r_z + 1)²).",
    "t_flipped": "sphere_st flips t: t = r_y/m + ½.",
}


SIGNATURES = {"reflect_dir": ("vec3", "vec3 n, vec3 v"), "paraboloid_st": ("vec3", "vec3 r"),
              "sphere_st": ("vec2", "vec3 r")}


def student_glsl(ctx, names=tuple(SIGNATURES)) -> Source:
    """lookup.frag, once the functions ``names`` are there with the starter's signatures: a changed
    return type would otherwise fail to compile in the lesson's own GLSL that calls it, with an
    error message pointing at a file the student never saw."""
    src = ctx.glsl("lookup.frag")
    code = re.sub(r"//[^\n]*|/\*.*?\*/", " ", src.text, flags=re.S)
    for name in names:
        ret, args = SIGNATURES[name]
        params = r"\s*,\s*".join(rf"(?:in\s+)?{a.split()[0]}\s+\w+" for a in args.split(","))
        if not re.search(rf"\b{ret}\s+{name}\s*\(\s*{params}\s*\)", code):
            found = re.search(rf"\b(\w+)\s+{name}\s*\(([^)]*)\)", code)
            yours = f"yours is `{found[1]} {name}({found[2].strip()})`" if found else \
                "it is not there"
            raise StudentError(f"lookup.frag must define `{ret} {name}({args})` as in the "
                               f"starter file; {yours}.")
    return src


def _probe(ctx):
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


def _shader_messages(ctx) -> list[str]:
    (n, v, r), (got_r, got_p, got_s) = _probe(ctx)
    # on the rim (r_z = 0 up to float32) either half is right: both give the same texel there
    rim = (np.abs(r[:, 2]) < 1e-5)[:, None] & (np.arange(3) == 2)
    got_p = np.where(rim, paraboloid_truth(r)[:, 2:3], got_p)
    # at r = −z exactly any rim point is right (checked below), so sphere_st is modelled elsewhere
    singular = r[:, 2] < -0.9999
    msgs = []
    for name, got, pred, mistakes, x, what in (
            ("reflect_dir", got_r, lambda m: reflect_truth(n, v, m), REFLECT_MISTAKES, n, "n"),
            ("paraboloid_st", got_p, lambda m: np.where(rim, paraboloid_truth(r)[:, 2:3],
                                                        paraboloid_truth(r, m)),
             PARABOLOID_MISTAKES, r, "r"),
            ("sphere_st", got_s[:, :2], lambda m: np.where(singular[:, None], 0.5,
                                                           sphere_truth(r, m)),
             SPHERE_MISTAKES, r, "r")):
        if name == "sphere_st":
            got = np.where(singular[:, None], 0.5, got)
        finite = np.isfinite(got).all(-1)
        # a modelled mistake is named even where it also makes NaN (1 + r_z = 0 at r = −z)
        hint = explain(got[finite], lambda m: pred(m)[finite], mistakes, PROBE_TOL,
                       lambda i: f"{what} = {np.round(x[finite][i], 4)}") if finite.any() else None
        if not finite.all() and hint not in mistakes.values():
            i = int(np.argmin(finite))
            hint = f"{name} returns NaN/Inf for {what} = {np.round(x[i], 4)}."
        elif hint and hint not in mistakes.values():
            hint = f"{name}: {hint}"                 # the numbers alone: say whose they are
        if hint:
            msgs.append(f"lookup.frag: {hint}")
    s_raw = got_s[:, :2]
    if not np.isfinite(s_raw[singular]).all():
        msgs.append("lookup.frag: sphere_st returns NaN/Inf for r = (0, 0, −1), the sphere map's "
                    "singular point (m = 0): return a point of the rim there, e.g. (1, 0.5).")
    elif (np.abs(np.hypot(s_raw[singular, 0] - 0.5, s_raw[singular, 1] - 0.5) - 0.5) > 1e-3).any():
        i = int(np.argmax(singular))
        msgs.append(f"lookup.frag: sphere_st({np.round(r[i], 4)}) is {np.round(s_raw[i], 4)}, not on "
                    "the rim of the disk: r = −z and the directions next to it map onto the rim.")
    return msgs


def prepare(mistakes: bool = True) -> None:
    """The reference maps of every scene (numpy only, cached), and with ``mistakes`` the variants
    the mistake models rebuild, so that a wrong map costs no build either. The grader's zygote
    calls this once before it forks; a single check builds the reference maps only, while the
    student's child process works (the variants only if a map turns out wrong)."""
    from playground import lessons
    lesson = lessons.get("envmaps")
    for name in lesson.scenes:
        sc = lesson.scene(name)
        truth(sc)
        kind = map_spec(sc)["kind"]
        variants = [{"samples": 1}] + ([{"guard": False}] if kind == "paraboloid" else []) + \
            ([{"e2w": np.eye(3)}, {"e2w": eye_to_world(sc).T}] if kind == "sphere" else [])
        for v in variants if mistakes else []:
            truth(sc, **v)


def early_checks(ctx) -> list[Check]:
    prepare(mistakes=False)
    return [numeric_check("lookup", messages(_shader_messages, ctx, shader="lookup.frag"),
                          ctx.lesson.points.get("lookup", 3), kind="shader")]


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
                     Source.file(HERE / "shaders" / "pixel_main.frag")))


@functools.lru_cache(maxsize=8)
def disk_alpha(res, samples) -> np.ndarray:
    """Per texel, the fraction of its sub-samples inside the paraboloid's disk (the alpha the 1999
    passes blend the two halves with); cached, read-only."""
    a = mapbuild.sample_dirs("paraboloid", res, samples, guard=False)[1][0].mean(-1)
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
    m = student_map(ctx, scene)
    world_to_map = eye_to_world(scene).T
    sampler = Sampler("linear", seamless=bool(spec["seamless"]))
    alpha = disk_alpha(int(spec["res"]), int(spec["samples"])) if path == "vertex" else None
    tex = _textures(kind, m, spec, alpha)
    target = Target(scene.width, scene.height, scene.render.get("framebuffer", "float32"))
    base = s.uniforms()
    geo = rnd.gpu_geometry(s.mesh)
    if path == "pixel":
        passes = [Pass(_pixel_pipeline(ctx, kind), target, geo,
                       uniforms={**base, "u_world_to_map": world_to_map},
                       textures={k: (t, sampler) for k, t in tex.items()})]
    elif path == "vertex":
        map_from_eye = world_to_map @ s.camera.view[:3, :3].T
        # past the square the disk's alpha must be 0, not the edge texel's repeated outwards
        border = Sampler("linear", wrap="border")
        if kind == "paraboloid":           # two passes, each half weighted by its disk's alpha
            passes = [Pass(TEXGEN_2D, target, geo, blend=ALPHA_ADD if h else ALPHA_REPLACE,
                           clear=None if h else (0, 0, 0, 0), uniforms={**base, "u_texgen_mode": 0,
                                                "u_texture_matrix": paraboloid_matrix(h, map_from_eye),
                                                "u_vertex_alpha_plane": alpha_plane(h, map_from_eye)},
                           textures={"u_unit0": (tex[["u_front", "u_back"][h]], border)})
                      for h in (0, 1)]
        else:
            tm = np.eye(4)
            if kind == "cube":
                tm[:3, :3] = map_from_eye
            passes = [Pass(TEXGEN_CUBE if kind == "cube" else TEXGEN_2D, target, geo,
                           uniforms={**base, "u_texgen_mode": int(kind == "sphere"),
                                     "u_texture_matrix": tm},
                           textures={"u_unit0": (next(iter(tex.values())), sampler)})]
    else:
        for t in [target, *tex.values()]:
            t.release()
        raise StudentError(f"{scene.path or scene.name}: [render] path must be 'pixel' or "
                           f"'vertex', got {path!r}")
    ctx.stats[scene.name] = {"map": kind, "path": path, "passes": len(passes),
                             "res": int(spec["res"]),
                             "texels": int(sum(np.prod(t.shape[:-1])
                                               for t in tex.values())),
                             "map_bytes": int(sum(t.nbytes for t in tex.values()))}
    return passes, target, [target, *tex.values()]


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
    r = envmap.reflect(g["view"][cov], cam.normalize(g["normal"][cov]))
    out[cov, :3] = (env or env_function(map_spec(scene)))(r)
    out[cov, 3] = 1.0
    return out


def variant(name, **sections):
    """A copy of lesson scene ``name`` with tables updated: ``map={...}`` updates its [map],
    any other keyword the scene attribute of that name (camera, mesh, render …)."""
    from playground import lessons
    sc = copy.deepcopy(lessons.get("envmaps").scene(name))
    for section, values in sections.items():
        target = sc.extra.setdefault("map", {}) if section == "map" else getattr(sc, section)
        target.update(values)
    return sc


def context_with(scene, m=None, submission=None):
    """A Context as if a submission (default: the solution) had returned map ``m`` (default: the
    reference build) for the scene, with no student process: for the benchmark, figures, tests."""
    from playground import lessons
    from playground.checker import Context
    from playground.sandbox import StudentRun
    lesson = lessons.get("envmaps")
    run_ = StudentRun(outputs={map_key(scene): truth(scene) if m is None else m})
    return Context(lesson, Path(submission or lesson.solution_dir), run_, [])


def render_with(scene, m=None, submission=None) -> np.ndarray:
    """Render a scene through :func:`context_with`."""
    return render(scene, context_with(scene, m, submission))
