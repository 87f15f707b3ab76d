"""Lesson torrance-sparrow, the checks: the student's T1 and T2 tables and texture coordinates
against the float64 truth, and a probe of the student's shade() on the GPU. Known mistakes are
modelled (in truth.py) so the hints can name them.

Hints name a mistake only when its model explains the result within a stated bound and better
than every other model (diagnosis.name_mistake): a table within 10× its tolerance at every entry,
the texture coordinates within 10× theirs, the shader within 2× its tolerance. Otherwise a check
gives the numbers, with the inputs that explain them.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import AnswerMissing, model as model_of
from playground.checking.diagnosis import name_mistake, probe_message
from playground.checking.submission import Check, StudentError, messages, numeric_check
from playground.engine import render as rnd
from playground.engine.camera import normalize

from .calls import PROBE_LIGHTS, grid, probe_inputs, table_requests, uses_vertex_coords
from .passes import probe_shade, read_table
from .truth import (COORD_MISTAKES, SHADER_MISTAKES, coords_truth, shade_truth, t1_mistakes,
                    t1_row_truth, t1_truth, t2_mistakes, t2_truth)

# The shader probe, two runs. A: four lights, a view direction per row, square tables of
# different sizes (neither 128, 256 nor 1024). B: one light and one viewer at infinity, as the
# scenes have, so T1 arrives as a single row (1 × N texels), as the renderer uploads it there.
# Both: m and η other than the scenes', a coloured light brighter than 1, coloured and distinct
# material terms, k_s ≠ 1; so a hard-coded size, a missing or misplaced colour or two swapped
# uniforms change the answer. T1 is a power of two in both (512², 1 × 2048): llvmpipe compiles the
# probe again where a texture's sizes differ in being powers of two (T1's one row is one), 50–100
# ms after every edit of the student's file.
PROBE_M, PROBE_ETA = 0.3, 1.45
PROBE_A_SIZES = (512, 96)                  # T1 N×N, T2 N×N
PROBE_B_SIZES = (2048, 232)                # T1 1×N, T2 N×N
PROBE_A_LIGHTS = PROBE_LIGHTS + (normalize([-0.5, 0.7, 0.5]), normalize([0.2, -0.9, 0.4]))
PROBE_B_LIGHT, PROBE_B_VIEW = normalize([-0.55, 0.35, 0.75]), normalize([0.4, 0.15, 0.9])
PROBE_MATERIAL = {"ambient": [0.03, 0.02, 0.05], "diffuse": [0.12, 0.3, 0.06],
                  "specular": [0.9, 0.75, 1.2], "light_color": [1.4, 1.1, 0.7]}
TABLE_RTOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01
TABLE_BOUND, COORD_BOUND, SHADER_BOUND = 10.0, 10 * COORD_TOL, 2 * SHADER_TOL   # table: in tols


def _table_messages(ctx, which, key, args, truth_fn, mistakes) -> list[str]:
    what = f"{which}_table({', '.join(f'{a:g}' for a in args)})"
    size = int(args[-1])
    try:
        t = read_table(ctx, key, what)
    except StudentError as exc:
        msg = str(exc)
        if which == "t2" and "NaN" in msg:
            msg += " At cos β = 0 the formula G/(π cos β) is 0/0: T2 must be 0 where cos α or cos β is 0."
        return [msg]
    if t.shape[0] < size:
        return [f"{what} returned {t.shape[0]} × {t.shape[1]} entries, fewer than the {size} × "
                f"{size} asked for: return size × size entries; the checker asks for the sizes "
                "the scenes and its probes need."]
    size = t.shape[0]                                   # a finer table is judged as it is
    truth = truth_fn(size)
    diff = np.subtract(t, truth)
    np.abs(diff, out=diff)              # in place: a 1024² table's differences are 8 MB
    if diff.max() <= TABLE_RTOL:        # within the tolerance's floor everywhere: a 1024² table
        return []                       # passes without two more arrays its size
    tol = TABLE_RTOL * np.maximum(1.0, np.abs(truth))
    err = diff / tol                                    # in tolerances, per entry
    if err.max() <= 1:
        return []
    preds = {hint: [np.asarray(p) / tol for p in (pred if isinstance(pred, list) else [pred])]
             for hint, pred in (model_of(mistakes, size) or {}).items()}
    found = name_mistake(t / tol, preds, TABLE_BOUND, err.max())
    if found:
        return [f"{what}: {found[0]}"]
    # the worst entry; among those as bad as it (to rounding: a table of zeros is off by exactly
    # one tolerance wherever T >= 1), the one furthest off in value
    worst = np.where(err >= err.max() * (1 - 1e-9), np.abs(t - truth), -1.0)
    i, j = np.unravel_index(int(np.argmax(worst)), t.shape)
    c = grid(size)
    return [f"{what}: entry [{i}, {j}] (c = {c[i]:.4f}, {c[j]:.4f}) is {t[i, j]:.6g}, expected "
            f"{truth[i, j]:.6g} ({int((err > 1).sum())} of {err.size} entries are off)."]


def _where(n, l, v, i) -> str:
    l, v = np.broadcast_to(l, np.shape(n)), np.broadcast_to(v, np.shape(n))
    extra = " (l = -v: no half vector)" if np.allclose(l[i], -v[i], atol=1e-9) else ""
    return f"n = {np.round(n[i], 3)}, l = {np.round(l[i], 3)}, v = {np.round(v[i], 3)}{extra}"


def _coords_messages(ctx, key, n, l, v, what) -> list[str]:
    raw = np.asarray(ctx.output(key, what))
    if raw.dtype.kind in "fiub" and raw.shape == (len(n), 4) and not np.isfinite(raw).all():
        i = int(np.argmin(np.isfinite(raw).all(axis=1)))
        return [f"{what} is NaN or Inf at row {i}, for {_where(n, l, v, i)}: where l = -v "
                "there is no half vector; use 0 for cos θ and cos δ there."]
    got = ctx.numeric(raw, what, ndim=2)
    if got.shape != (len(n), 4):
        return [f"{what} must have shape ({len(n)}, 4); yours has {got.shape}."]
    truth = coords_truth(n, l, v)
    diff = np.abs(got - truth).max(axis=1)
    if diff.max() <= COORD_TOL:
        return []
    preds = {}
    for name, hint in COORD_MISTAKES.items():
        preds.setdefault(hint, []).append(coords_truth(n, l, v, name))
    found = name_mistake(got, preds, COORD_BOUND, diff.max())
    if found:
        return [f"{what}: {found[0]}"]
    i = int(np.argmax(diff))
    return [f"{what}: at {_where(n, l, v, i)} yours is {np.round(got[i], 4)}, expected "
            f"{np.round(truth[i], 4)} (largest error {diff.max():.3g}, tolerance {COORD_TOL:g}; "
            f"{int((diff > COORD_TOL).sum())} of {len(diff)} rows are off)."]


def probe_runs():
    """The shader probe's runs: (label, n, l, v, t1, t2), n unnormalised."""
    n, l, v, scale = probe_inputs(PROBE_A_LIGHTS)
    na, nb = PROBE_A_SIZES
    runs = [("four lights, T1 %d × %d, T2 %d × %d" % (na, na, nb, nb), n * scale, l, v,
             t1_truth(PROBE_M, PROBE_ETA, na), t2_truth(PROBE_M, nb))]
    n, _, _, scale = probe_inputs(PROBE_B_LIGHT)
    lb = np.tile(PROBE_B_LIGHT, (len(n), 1))
    vb = np.tile(PROBE_B_VIEW, (len(n), 1))
    n[4:8] = normalize(PROBE_B_LIGHT + PROBE_B_VIEW)                     # at the peak
    n[8:18] = normalize(PROBE_B_LIGHT + PROBE_B_VIEW + 0.05 * n[8:18])   # near it
    ct = float(np.dot(normalize(PROBE_B_LIGHT + PROBE_B_VIEW), PROBE_B_LIGHT))
    na, nb = PROBE_B_SIZES
    runs.append(("one light, T1 1 × %d (one row), T2 %d × %d" % (na, nb, nb), n * scale, lb, vb,
                 t1_row_truth(PROBE_M, PROBE_ETA, na, ct), t2_truth(PROBE_M, nb)))
    return runs


def _sizes(t1, t2) -> str:
    return f"T1 {t1.shape[0]} × {t1.shape[1]} and T2 {t2.shape[0]} × {t2.shape[1]}"


def _shader_messages(ctx) -> list[str]:
    msgs = []
    for label, n, l, v, t1, t2 in probe_runs():
        got = probe_shade(ctx, n, l, v, t1, t2, PROBE_MATERIAL, PROBE_M, PROBE_ETA)
        if not np.isfinite(got).all():
            i = int(np.argmin(np.isfinite(got).all(axis=1)))
            msgs.append(f"ts.frag: shade() returns NaN/Inf for {_where(n, l, v, i)}: normalize() "
                        "of a zero vector (l = -v has no half vector) or a division by zero?")
            continue
        truth = shade_truth(n, l, v, t1, t2, PROBE_MATERIAL)

        def mistakes():
            preds: dict = {}
            for name, hint in SHADER_MISTAKES.items():
                preds.setdefault(hint.format(sizes=_sizes(t1, t2)), []).append(
                    shade_truth(n, l, v, t1, t2, PROBE_MATERIAL, name))
            return preds
        msg, named = probe_message(got, truth, SHADER_TOL, SHADER_BOUND, mistakes,
                                   lambda i: _where(n, l, v, i),
                                   f"light colour {PROBE_MATERIAL['light_color']}, k_s "
                                   f"{PROBE_MATERIAL['specular']}")
        if msg:     # a named mistake once for all runs; numbers with the run they come from
            msgs.append(f"ts.frag: {msg}" if named else f"ts.frag ({label}): {msg}")
    return msgs


def early_checks(ctx) -> list[Check]:
    """Checks that need no output of the student's Python: run while its child process works;
    then the truth of every table the numeric checks will judge, made now (truth.py keeps it)
    rather than after the child's 16 MB of tables have arrived."""
    shader = numeric_check("shader", messages(_shader_messages, ctx, shader="ts.frag"),
                           ctx.lesson.points.get("shader", 2), kind="shader")
    try:
        for which, _, args in table_requests(ctx.scenes):
            (t1_truth if which == "t1" else t2_truth)(*args)
    except AnswerMissing:
        pass                    # a student pack without them: numeric_checks says so
    return [shader]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    scenes = ctx.scenes
    t1_msgs, t2_msgs = [], []
    for which, key, args in table_requests(scenes):
        if which == "t1":
            m, eta, _ = args
            t1_msgs += _table_messages(ctx, "t1", key, args,
                                       lambda s, m=m, eta=eta: t1_truth(m, eta, s),
                                       t1_mistakes(m, eta))
        else:
            m, _ = args
            t2_msgs += _table_messages(ctx, "t2", key, args, lambda s, m=m: t2_truth(m, s),
                                       t2_mistakes(m))
    jobs = []
    for i, light in enumerate(PROBE_LIGHTS):
        n, _, v, scale = probe_inputs(light)
        jobs.append((f"probe/texcoords/{i}", n * scale, light[None], v,
                     f"texcoords(…) on test normals (light {i + 1})"))
    for sc in scenes:
        if uses_vertex_coords(sc):
            s = rnd.setup(sc)
            jobs.append((f"{sc.name}/texcoords", s.mesh.normals, s.lights[0].direction[None],
                         s.camera.view_dir(s.mesh.positions), f"texcoords for scene {sc.name}"))
    coord_msgs = [m for job in jobs for m in messages(_coords_messages, ctx, *job)]
    return [numeric_check("t1", t1_msgs, pts.get("t1", 2)),
            numeric_check("t2", t2_msgs, pts.get("t2", 2)),
            numeric_check("texcoords", coord_msgs, pts.get("texcoords", 2))]
