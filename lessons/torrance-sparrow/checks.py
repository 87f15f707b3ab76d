"""Lesson torrance-sparrow, the checks: the student's T1 and T2 tables and texture coordinates
against the float64 truth, and a probe of the student's shade() on the GPU. Known mistakes are
modelled (in truth.py) so the hints can name them."""
from __future__ import annotations

import numpy as np

from playground.checking.diagnosis import explain
from playground.checking.submission import Check, StudentError, messages, numeric_check
from playground.engine import render as rnd

from .calls import PROBE_LIGHTS, probe_inputs, table_keys, uses_vertex_coords
from .passes import probe_shade, read_table
from .truth import (COORD_MISTAKES, SHADER_MISTAKES, coords_truth, grid, shade_truth,
                    t1_mistakes, t1_truth, t2_mistakes, t2_truth)

PROBE_TABLE, PROBE_M, PROBE_ETA = 128, 0.3, 1.5
PROBE_MATERIAL = {"ambient": [0.01, 0.01, 0.01], "diffuse": [0.1, 0.05, 0.02],
                  "specular": [1.0, 1.0, 1.0], "light_color": [1.0, 1.0, 1.0]}
TABLE_RTOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01


def _table_messages(ctx, which, key, what, truth_fn, mistakes) -> list[str]:
    try:
        t = read_table(ctx, key, what)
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
    got = probe_shade(ctx, n_in, l, v, t1, t2, PROBE_MATERIAL, PROBE_M, PROBE_ETA)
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
    for (k1, k2, (m, eta, size)) in dict.fromkeys(table_keys(sc) for sc in scenes):
        t1_msgs += _table_messages(ctx, "t1", k1, f"t1_table({m:g}, {eta:g}, {size})",
                                   lambda s, m=m, eta=eta: t1_truth(m, eta, s),
                                   t1_mistakes(m, eta))
        t2_msgs += _table_messages(ctx, "t2", k2, f"t2_table({m:g}, {size})",
                                   lambda s, m=m: t2_truth(m, s), t2_mistakes(m))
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
