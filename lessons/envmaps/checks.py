"""Lesson envmaps, the checks: the student's maps against the reference builds, and a probe of
the student's GLSL lookups (lookup.frag) on the GPU; ``prepare`` builds the reference maps once."""
from __future__ import annotations

import numpy as np

from playground.checking.diagnosis import explain
from playground.checking.submission import Check, messages, numeric_check
from playground.optics import envmap

from .calls import BUILDER, eye_to_world, map_key, map_spec
from .passes import probe, student_map
from .truth import (PARABOLOID_MISTAKES, REFLECT_MISTAKES, SPHERE_MISTAKES, map_mistakes,
                    paraboloid_truth, reflect_truth, sphere_truth, truth)

MAP_RTOL, MAP_ATOL, MAP_BAD_FRACTION = 1e-3, 1e-5, 0.002
PROBE_TOL = 2e-4


# ---- numeric checks: the maps --------------------------------------------------------------------
def bad_fraction(got, want) -> float:
    """The fraction of texels off by more than the tolerance (float32 and summation order aside,
    an equal filter gives equal texels; a few may differ where a sub-sample meets an edge).

    A sphere map's texels on and past the rim are not compared: they all stand for the one
    direction −z (eye space), where any environment edge through it makes the value depend on
    the last bit of the direction's rounding."""
    off = (np.abs(got - want) > MAP_RTOL * np.abs(want) + MAP_ATOL).any(axis=-1)
    if off.ndim == 2:                                   # a sphere map (res, res)
        return float(off[envmap.texels_inside("sphere", off.shape[0])].mean())
    return float(off.mean())


def _where(kind, idx) -> str:
    if kind == "sphere":
        return f"row {idx[0]}, column {idx[1]}"
    part = "face " + ["+X", "−X", "+Y", "−Y", "+Z", "−Z"][idx[0]] if kind == "cube" else \
        "half " + ["0 (front, +z)", "1 (back, −z)"][idx[0]]
    return f"{part}, row {idx[1]}, column {idx[2]}"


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
def _shader_messages(ctx) -> list[str]:
    (n, v, r), (got_r, got_p, got_s) = probe(ctx)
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
    the mistake models rebuild, so that a wrong map costs no build either. A check builds the
    reference maps only, while the student's child process works (the variants only if a map
    turns out wrong)."""
    from playground.checking import lessons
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
