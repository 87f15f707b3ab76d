"""Lesson phong-table, the checks: the student's table and texture coordinates against the
truth, and a probe of the student's shade() on the GPU."""
from __future__ import annotations

import numpy as np

from playground.checking.diagnosis import explain
from playground.checking.submission import Check, messages, numeric_check
from playground.engine import render as rnd

from .calls import PROBE_LIGHTS, probe_inputs, table_key
from .passes import probe_shade
from .truth import (SHADER_MISTAKES, shade_truth, table_mistakes, table_truth, texcoord_mistakes,
                    texcoords_truth)

PROBE_EXPONENT, PROBE_TABLE = 20.0, 256
PROBE_MATERIAL = {"ambient": [0.02, 0.02, 0.02], "diffuse": [0.3, 0.2, 0.1],
                  "specular": [0.7, 0.7, 0.7], "light_color": [1.0, 1.0, 1.0]}
TABLE_TOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01


def _scenes(ctx):
    return [ctx.lesson.scene(n) for n in ctx.lesson.scenes]


def _table_messages(ctx, scene) -> list[str]:
    exponent, size = float(scene.material["exponent"]), int(scene.table.get("size", 256))
    what = f"phong_table({exponent:g}, {size})"
    t = ctx.numeric(ctx.output(table_key(scene), what), what, ndim=1)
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
    for hint, preds in table_mistakes(exponent, len(t), truth):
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


def _coords_messages(ctx, key, n, l, v, model, what) -> list[str]:
    got = ctx.numeric(ctx.output(key, what), what, ndim=1, length=len(n))
    truth = texcoords_truth(n, l, v, model)
    if np.abs(got - truth).max() <= COORD_TOL:
        return []
    preds = texcoord_mistakes(n, l, v, model)
    for msg, pred in preds.items():
        if np.abs(got - pred).max() <= 10 * COORD_TOL:
            return [f"{what}: {msg}"]
    i = int(np.argmax(np.abs(got - truth)))
    return [f"{what}: vertex {i} (n = {np.round(n[i], 3)}) gives {got[i]:.5g}, expected "
            f"{truth[i]:.5g}."]


def _probe_shader(ctx):
    """The student's shade() on the probe inputs; returns (got per model, inputs)."""
    n, l, v, scale = probe_inputs()
    n_in = n * scale                      # unnormalised, as interpolated normals are
    table = table_truth(PROBE_EXPONENT, PROBE_TABLE)
    got = probe_shade(ctx, n_in, l, v, table, PROBE_MATERIAL, PROBE_EXPONENT, ("phong", "blinn"))
    return got, (n_in, l, v, table)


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
    tables = {table_key(sc): sc for sc in _scenes(ctx)}       # each exponent and size once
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
