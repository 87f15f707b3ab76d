"""Lesson envmaps, the checks: the student's maps against the reference builds, and a probe of
the student's GLSL lookups (lookup.frag) on the GPU; ``prepare`` builds the reference maps once."""
from __future__ import annotations

import numpy as np

from playground.checking.submission import Check, messages, numeric_check

from .calls import BUILDER, eye_to_world, map_key, map_spec, probes_for
from .passes import probe, student_map
from .truth import (PARABOLOID_MISTAKES, REFLECT_MISTAKES, SPHERE_MISTAKES, map_mistakes,
                    paraboloid_truth, reflect_truth, rim_texels, sphere_truth, truth)

# A texel is off when it differs by more than MAP_RTOL relative (+ MAP_ATOL); a map passes when
# at most MAP_BAD_FRACTION of its texels are off (float32 and summation order aside, an equal
# filter gives equal texels; a few may differ where a sub-sample meets an edge of the
# environment). A sphere map's rim texels (those the rim cuts and those past it) are judged on
# their own: off beyond RIM_RTOL, at most RIM_BAD_FRACTION of them. Their sub-samples past the rim
# stand for the one direction −z, which is ill-conditioned: a clamp onto the rim in float32
# leaves n_z ≈ sqrt(6e-8) ≈ 3e-4, i.e. the direction 0.03° off, and the lesson's float32 variant
# reaches 1.0e-3 relative there (1.5e-4 under the default environment), 10 times less than
# RIM_RTOL; a rim texel left partly black is off by 10 % or more.
MAP_RTOL, MAP_ATOL, MAP_BAD_FRACTION = 1e-3, 1e-5, 0.002
RIM_RTOL, RIM_BAD_FRACTION = 1e-2, 0.01
PROBE_TOL = 2e-4
# A modelled mistake is named only where it explains the output: within PROBE_TOL + FIT_RTOL ×
# |model| at all but FIT_MISSES of the probe inputs (float32 near a formula's singular point),
# and at fewer inputs than any other model misses.
FIT_RTOL, FIT_MISSES = 1e-3, 0.02


# ---- numeric checks: the maps --------------------------------------------------------------------
def _off(got, want) -> np.ndarray:
    """Per texel: is it off (a sphere map's rim texels by RIM_RTOL, every other by MAP_RTOL)?"""
    rtol = MAP_RTOL
    if got.ndim == 3:                                   # a sphere map (res, res, 3)
        rtol = np.where(rim_texels(got.shape[0]), RIM_RTOL, MAP_RTOL)[..., None]
    return (np.abs(got - want) > rtol * np.abs(want) + MAP_ATOL).any(axis=-1)


def map_score(got, want) -> float:
    """How far a map is from ``want``: 1 is the most the check accepts (the fraction of texels off
    over MAP_BAD_FRACTION; for a sphere map the larger of that for the texels wholly inside the
    disk and of the rim texels' fraction over RIM_BAD_FRACTION)."""
    off = _off(got, want)
    if off.ndim == 2:                                   # a sphere map (res, res)
        rim = rim_texels(off.shape[0])
        return max(off[~rim].mean() / MAP_BAD_FRACTION, off[rim].mean() / RIM_BAD_FRACTION)
    return off.mean() / MAP_BAD_FRACTION


def bad_fraction(got, want) -> float:
    """The fraction of texels off by more than the tolerance (all of them, rim texels included)."""
    return float(_off(got, want).mean())


def _where(kind, idx) -> str:
    if kind == "sphere":
        return f"row {idx[0]}, column {idx[1]}"
    part = "face " + ["+X", "−X", "+Y", "−Y", "+Z", "−Z"][idx[0]] if kind == "cube" else \
        "half " + ["0 (front, +z)", "1 (back, −z)"][idx[0]]
    return f"{part}, row {idx[1]}, column {idx[2]}"


def _which_texels(kind, off) -> str:
    """Where the texels that are off lie, when that narrows it down: the rim, a face, a half."""
    res = off.shape[-1]
    parts = []
    if kind == "cube":
        faces = [n for f, n in enumerate(["+X", "−X", "+Y", "−Y", "+Z", "−Z"]) if off[f].any()]
        if len(faces) < 6:
            parts.append("only on face" + ("s " if len(faces) > 1 else " ") + ", ".join(faces))
        return "; ".join(parts)
    rim = rim_texels(res)
    if kind == "paraboloid":
        halves = [h for h in (0, 1) if off[h].any()]
        if len(halves) == 1:
            parts.append(f"only in half {halves[0]} ({['front', 'back'][halves[0]]})")
        off = off.any(axis=0)
    if off.any() and not off[~rim].any():
        parts.append("only where the rim cuts a texel or past it")
    elif kind == "sphere":
        parts.append(f"{off[~rim].mean():.1%} of the texels inside the disk, {off[rim].mean():.1%} "
                     "of those the rim cuts or past it")
    return "; ".join(parts)


def _call(scene) -> str:
    s = map_spec(scene)
    env = {"default": "default_environment", "probe": "probe_environment"}.get(
        s["environment"], "env")
    return f"maps.{BUILDER[s['kind']]}({env}, {s['res']}, {s['samples']}" + \
        (", eye_to_world)" if s["kind"] == "sphere" else ")")


def name_map_mistake(got, mistakes: dict) -> str | None:
    """The hint of the modelled mistake that explains ``got`` (as well as the check would accept
    the truth) and better than every other model, or None."""
    scores = sorted(((map_score(got, fn()), hint) for hint, fn in mistakes.items()),
                    key=lambda x: x[0])
    if scores and scores[0][0] <= 1 and (len(scores) == 1 or scores[1][0] > scores[0][0]):
        return scores[0][1]
    return None


def _map_messages(ctx, scene) -> list[str]:
    s = map_spec(scene)
    what = _call(scene)
    got = student_map(ctx, scene, what)
    if not np.any(got):
        return [f"{what}: only zeros (the starter's placeholder?); build the map as the lesson "
                "text describes."]
    ref = truth(scene)
    if map_score(got, ref) <= 1:
        return []
    hint = name_map_mistake(got, map_mistakes(scene))
    if hint:
        return [f"{what}: {hint}"]
    off = _off(got, ref)
    err = np.abs(got - ref).max(axis=-1) / (np.abs(ref).max(axis=-1) + 1e-3)
    idx = np.unravel_index(int(np.argmax(err)), err.shape)
    where = _which_texels(s["kind"], off)
    return [f"{what}: {off.mean():.1%} of the texels differ from the box-filtered environment"
            f"{' (' + where + ')' if where else ''}; the worst, at {_where(s['kind'], idx)}, is "
            f"{np.round(got[idx], 4)}, expected {np.round(ref[idx], 4)}."]


def map_builds(lesson) -> list:
    """The maps the check compares: one per distinct map of the scenes, then the probes."""
    scenes = [lesson.scene(n) for n in lesson.scenes]
    out, seen = [], set()
    for sc in scenes + probes_for(scenes):
        if map_key(sc) not in seen:
            seen.add(map_key(sc))
            out.append(sc)
    return out


def _merge(results) -> list[str]:
    """One message per distinct finding: the calls that got the same one are named together, and
    a finding that only some calls got says which of the builder's calls were right (the inputs
    that tell the mistake)."""
    by_body: dict = {}
    for what, msgs, _ in results:
        for m in msgs:
            body = m[len(what):] if m.startswith(what) else None
            by_body.setdefault(body if body is not None else m, []).append(what)
    right = [what for what, msgs, _ in results if not msgs]
    named = {m[len(what):] for what, msgs, hints in results for m in msgs
             if any(h in m for h in hints)}
    out = []
    for body, whats in by_body.items():
        if not body.startswith((":", " ")):            # a message that does not start with the call
            out.append(body)
            continue
        calls = " and ".join(whats)
        also = f" (right for {' and '.join(right)}: what differs is the size, the sample count, " \
            "the environment or the view)" if right and body not in named else ""
        out.append(f"{calls}{also}{body}" if body.startswith(":") else f"{calls}{body}{also}")
    return out


def numeric_checks(ctx) -> list[Check]:
    results: dict = {kind: [] for kind in BUILDER}
    for sc in map_builds(ctx.lesson):
        results[map_spec(sc)["kind"]].append((_call(sc), messages(_map_messages, ctx, sc),
                                               tuple(map_mistakes(sc))))
    msgs = {kind: _merge(r) for kind, r in results.items()}
    pts = ctx.lesson.points
    return [numeric_check(f"{kind}_map", msgs[kind], pts.get(f"{kind}_map", 2))
            for kind in BUILDER if any(map_spec(sc)["kind"] == kind for sc in ctx.scenes)]


# ---- the lookups: which modelled mistake explains the output -------------------------------------
def _matches(got, want, rtol=FIT_RTOL) -> np.ndarray:
    """Per probe input: does ``got`` agree with the model ``want`` within PROBE_TOL + rtol ×
    |want| (both not finite counts as agreeing)?"""
    with np.errstate(invalid="ignore", over="ignore"):
        close = np.abs(got - want) <= PROBE_TOL + rtol * np.abs(want)
    both_bad = ~np.isfinite(got) & ~np.isfinite(want)
    return (close | both_bad).all(axis=-1)


def name_lookup_mistake(got, pred, mistakes: dict) -> str | None:
    """The hint of the modelled mistake that explains ``got`` at all but FIT_MISSES of the inputs,
    and at more inputs than any other model, or None."""
    misses = sorted(((int((~_matches(got, pred(m))).sum()), hint) for m, hint in mistakes.items()),
                    key=lambda x: x[0])
    if misses and misses[0][0] <= FIT_MISSES * len(got) and \
            (len(misses) == 1 or misses[1][0] > misses[0][0]):
        return misses[0][1]
    return None


def _numbers(name, got, want, describe, r) -> str:
    """The numbers alone: the worst input, and which inputs are wrong (by half, for r)."""
    with np.errstate(invalid="ignore"):
        diff = np.abs(got - want).max(axis=-1)
    diff = np.where(np.isfinite(diff), diff, np.inf)
    wrong = diff > PROBE_TOL
    i = int(np.argmax(diff))
    where = f"wrong at {int(wrong.sum())} of {len(got)} inputs"
    if r is not None:
        front = wrong & (r[:, 2] >= 0)
        if wrong.sum() > 2 and not (wrong & ~front).any():
            where += ", all of them with r_z ≥ 0 (the front half)"
        elif wrong.sum() > 2 and not front.any():
            where += ", all of them with r_z < 0 (the back half)"
    largest = "NaN/Inf" if not np.isfinite(diff[i]) else f"{diff[i]:.3g}"
    return (f"{name}: at {describe(i)} yours is {np.round(got[i], 4)}, expected "
            f"{np.round(want[i], 4)} (largest error {largest}, tolerance {PROBE_TOL:g}); {where}.")


# ---- early check: the student's GLSL -------------------------------------------------------------
def _shader_messages(ctx) -> list[str]:
    (n, v, r), (got_r, got_p, got_s) = probe(ctx)
    # on the rim (r_z = 0 up to float32) either half is right: both give the same texel there
    rim = (np.abs(r[:, 2]) < 1e-5)[:, None] & (np.arange(3) == 2)
    got_p = np.where(rim, paraboloid_truth(r)[:, 2:3], got_p)
    # at r = −z exactly any rim point is right (checked below), so sphere_st is modelled elsewhere
    singular = (r[:, 2] < -0.9999)[:, None]
    msgs = []
    for name, got, pred, mistakes, describe, rr in (
            ("reflect_dir", got_r, lambda m: reflect_truth(n, v, m), REFLECT_MISTAKES,
             lambda i: f"n = {np.round(n[i], 4)}, v = {np.round(v[i], 4)}", None),
            ("paraboloid_st", got_p, lambda m: np.where(rim, paraboloid_truth(r)[:, 2:3],
                                                        paraboloid_truth(r, m)),
             PARABOLOID_MISTAKES, lambda i: f"r = {np.round(r[i], 4)}", r),
            ("sphere_st", np.where(singular, 0.5, got_s[:, :2]),
             lambda m: np.where(singular, 0.5, sphere_truth(r, m)), SPHERE_MISTAKES,
             lambda i: f"r = {np.round(r[i], 4)}", r)):
        want = pred(None)
        if _matches(got, want, rtol=0).all() and np.isfinite(got).all():
            continue
        hint = name_lookup_mistake(got, pred, mistakes)
        if hint is None and not np.isfinite(got).all():
            i = int(np.argmin(np.isfinite(got).all(-1)))
            hint = f"{name} returns NaN/Inf for {describe(i)}."
        elif hint is None:
            hint = _numbers(name, got, want, describe, rr)
        msgs.append(f"lookup.frag: {hint}")
    s_raw = got_s[:, :2]
    singular = singular[:, 0]
    off_rim = np.abs(np.hypot(s_raw[:, 0] - 0.5, s_raw[:, 1] - 0.5) - 0.5) > 1e-3
    if any(h in m for m in msgs for h in SPHERE_MISTAKES.values()):
        pass                                       # the named mistake explains the rim too
    elif not np.isfinite(s_raw[singular]).all():
        msgs.append("lookup.frag: sphere_st returns NaN/Inf for r = (0, 0, −1), the sphere map's "
                    "singular point (m = 0): return a point of the rim there, e.g. (1, 0.5).")
    elif (off_rim & singular).any():
        i = int(np.argmax(off_rim & singular))
        msgs.append(f"lookup.frag: sphere_st({np.round(r[i], 4)}) is {np.round(s_raw[i], 4)}, not on "
                    "the rim of the disk: r = −z and the directions next to it map onto the rim.")
    return msgs


def prepare(mistakes: bool = True) -> None:
    """The reference maps of every scene and probe (numpy only, cached), and with ``mistakes`` the
    variants the mistake models rebuild most often, so that a wrong map costs no build either. A
    check builds the reference maps only, while the student's child process works (the variants
    only if a map turns out wrong)."""
    from playground.checking import lessons
    for sc in map_builds(lessons.get("envmaps")):
        truth(sc)
        kind = map_spec(sc)["kind"]
        variants = [{"samples": 1}] + ([{"guard": False}] if kind == "paraboloid" else []) + \
            ([{"e2w": np.eye(3)}, {"e2w": eye_to_world(sc).T}, {"rim": "black"}]
             if kind == "sphere" else [])
        for v in variants if mistakes else []:
            truth(sc, **v)


def early_checks(ctx) -> list[Check]:
    prepare(mistakes=False)
    return [numeric_check("lookup", messages(_shader_messages, ctx, shader="lookup.frag"),
                          ctx.lesson.points.get("lookup", 3), kind="shader")]
