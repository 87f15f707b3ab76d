"""Lesson phong-table, the checks: the student's table and texture coordinates against the
truth, and a probe of the student's shade() on the GPU.

Hints name a mistake only when its model explains the result within a stated bound and better
than every other model (diagnosis.name_mistake): the table within 10× its tolerance, the texture
coordinates within 10× theirs, the shader within 2× its tolerance. Otherwise a check gives the
numbers, with the inputs that explain them.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import model as model_of
from playground.checking.diagnosis import name_mistake, probe_message
from playground.checking.submission import Check, messages, numeric_check
from playground.engine import render as rnd

from .calls import PROBE_LIGHTS, probe_inputs, table_requests
from .passes import probe_shade
from .truth import (SHADER_MISTAKES, shade_truth, table_mistakes,
                    table_truth, texcoord_mistakes, texcoords_truth)

# The shader probe: per model its own table (exponent, size), neither size 256 nor 1024 nor
# the other's; a coloured light brighter than 1 and coloured, distinct material terms, so a
# hard-coded size, a missing or misplaced colour or two swapped uniforms change the answer.
PROBE_SHADER = {"phong": (8.0, 97), "blinn": (12.0, 181)}
PROBE_MATERIAL = {"ambient": [0.06, 0.03, 0.09], "diffuse": [0.35, 0.2, 0.1],
                  "specular": [0.5, 0.7, 0.9], "light_color": [1.3, 0.95, 0.6]}
TABLE_TOL, COORD_TOL, SHADER_TOL = 1e-3, 1e-4, 0.01
TABLE_BOUND, COORD_BOUND, SHADER_BOUND = 10 * TABLE_TOL, 10 * COORD_TOL, 2 * SHADER_TOL


def _table_messages(ctx, key, exponent, size) -> list[str]:
    what = f"phong_table({exponent:g}, {size})"
    t = ctx.numeric(ctx.output(key, what), what, ndim=1)
    if len(t) < size:
        return [f"{what} returned {len(t)} entries, fewer than the {size} asked for: return "
                "`size` entries (np.linspace(-1, 1, size)); the checker asks for the sizes the "
                "scenes and its probes need."]
    size = len(t)                                       # a finer table is judged as it is
    truth = table_truth(exponent, size)
    err = np.abs(t - truth).max()
    if err <= TABLE_TOL:
        return []
    c = np.linspace(-1, 1, len(t))
    # Whole-table mistakes first: when one explains the table (and better than the truth and
    # every other model do), its hint alone is shown, since the end-point and sign messages
    # below would only list its symptoms (T(1) = 0, T(-1) = 1).
    found = name_mistake(t, dict(table_mistakes(exponent, size, truth)), TABLE_BOUND, err)
    if found:
        return [f"{what}: {found[0]}"]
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
        msgs.append(f"entry {i} (c = {c[i]:.4f}) is {t[i]:.5g}, expected {truth[i]:.5g} "
                    f"(largest error {err:.3g}, tolerance {TABLE_TOL:g}).")
    return [f"{what}: {m}" for m in msgs]


def _coords_messages(ctx, key, n, l, v, model, what) -> list[str]:
    got = ctx.numeric(ctx.output(key, what), what, ndim=1, length=len(n))
    l = np.broadcast_to(l, np.shape(n))
    truth = texcoords_truth(n, l, v, model)
    err = np.abs(got - truth).max()
    if err <= COORD_TOL:
        return []
    found = name_mistake(got, texcoord_mistakes(n, l, v, model), COORD_BOUND, err)
    if found:
        return [f"{what}: {found[0]}"]
    i = int(np.argmax(np.abs(got - truth)))
    return [f"{what}: vertex {i} (n = {np.round(n[i], 3)}, l = {np.round(l[i], 3)}, "
            f"v = {np.round(v[i], 3)}) gives {got[i]:.5g}, expected {truth[i]:.5g} (largest "
            f"error {err:.3g}, tolerance {COORD_TOL:g})."]


def _probe_shader(ctx):
    """The student's shade() on the probe inputs, per model with its own table:
    {model: (got, table)}, and the inputs (n, l, v)."""
    n, l, v, scale = probe_inputs([x for lights in PROBE_LIGHTS.values() for x in lights])
    n_in = n * scale                      # unnormalised, as interpolated normals are
    out = {}
    for model, (exponent, size) in PROBE_SHADER.items():
        table = table_truth(exponent, size)
        got = probe_shade(ctx, n_in, l, v, table, PROBE_MATERIAL, exponent, (model,))[model]
        out[model] = (got, table)
    return out, (n_in, l, v)


def _shader_messages(ctx) -> list[str]:
    got_by_model, (n, l, v) = _probe_shader(ctx)
    msgs = []
    for model, (out, table) in got_by_model.items():
        where = lambda i: (f"n = {np.round(n[i], 3)}, l = {np.round(l[i], 3)}, "  # noqa: E731
                           f"v = {np.round(v[i], 3)}")
        if not np.isfinite(out).all():
            i = int(np.argmin(np.isfinite(out).all(axis=1)))
            msgs.append(f"phong.frag ({model}): shade() returns NaN/Inf for {where(i)}: "
                        "normalize() of a zero vector or pow() of a negative base?")
            continue
        exponent, size = PROBE_SHADER[model]
        mat = {**PROBE_MATERIAL, "exponent": exponent}
        truth = shade_truth(n, l, v, model, table, mat)

        def mistakes():
            preds: dict = {}
            for name in SHADER_MISTAKES:
                pred = model_of(shade_truth, n, l, v, model, table, mat, name)
                if pred is not None:
                    preds.setdefault(SHADER_MISTAKES[name].format(size=size), []).append(pred)
            return preds
        msg, _ = probe_message(out, truth, SHADER_TOL, SHADER_BOUND, mistakes, where,
                               f"table of {size} entries, exponent {exponent:g}, light colour "
                               f"{PROBE_MATERIAL['light_color']}")
        if msg:
            msgs.append(f"phong.frag ({model}): {msg}")
    return msgs


def early_checks(ctx) -> list[Check]:
    """Checks that need no output of the student's Python: run while its child process works."""
    return [numeric_check("shader", messages(_shader_messages, ctx, shader="phong.frag"),
                          ctx.lesson.points.get("shader", 2), kind="shader")]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    table_msgs = [m for key, e, s in table_requests(ctx.scenes)
                  for m in messages(_table_messages, ctx, key, e, s)]
    jobs = []
    for model, lights in PROBE_LIGHTS.items():
        for i, light in enumerate(lights):
            n, _, v, _ = probe_inputs(light)
            jobs.append((f"probe/texcoords/{model}/{i}", n, light[None], v, model,
                         f"texcoords(…, model={model!r}) on test normals (light {i + 1})"))
    for sc in ctx.scenes:
        if sc.render.get("path") == "vertex":
            s = rnd.setup(sc)
            jobs.append((f"{sc.name}/texcoords", s.mesh.normals, s.lights[0].direction[None],
                         s.camera.view_dir(s.mesh.positions), sc.material.get("model", "phong"),
                         f"texcoords for scene {sc.name}"))
    coord_msgs = [m for job in jobs for m in messages(_coords_messages, ctx, *job)]
    return [numeric_check("table", table_msgs, pts.get("table", 2)),
            numeric_check("texcoords", coord_msgs, pts.get("texcoords", 2))]
