"""Lesson normal-maps, the checks: the student's tangent frames and bump normals against the
truth, and a probe of the student's map_normal() on the GPU.

Hints name a mistake only when its model explains the result within a stated bound and better
than every other model (diagnosis.name_mistake); otherwise a check gives the numbers.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import model as model_of
from playground.checking.diagnosis import name_mistake, probe_message
from playground.checking.submission import Check, messages, numeric_check
from playground.engine.camera import normalize

from .calls import (PROBE_STRENGTH, mesh_arrays, probe_height, probe_mesh, strength,
                    uses_student_bump, wallpaper)
from .passes import probe_map_normal
from .truth import (MAP_NORMAL_MISTAKES, bump_mistakes, bump_truth, map_normal_truth,
                    tangent_defined, tangent_mistakes, tangent_truth)

TANGENT_TOL_DEG, UNIT_TOL, TANGENT_BOUND = 3.0, 1e-3, 0.06
BUMP_TOL, BUMP_BOUND = 1e-4, 1e-3
SHADER_TOL, SHADER_BOUND = 2e-3, 0.02
PROBE_ROWS = 256


def _tangent_messages(ctx, key, arrays, what) -> list[str]:
    positions, normals, uvs, faces = arrays
    got = ctx.numeric(ctx.output(key, what), what, ndim=2, length=len(positions))
    if got.shape[1] != 4:
        return [f"{what}: return shape ({len(positions)}, 4), the tangent's x, y, z and the "
                f"handedness w per vertex; yours has {got.shape}."]
    truth = tangent_truth(positions, normals, uvs, faces)
    defined = tangent_defined(positions, normals, uvs, faces)
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    t, w = got[:, :3], got[:, 3]
    length = np.linalg.norm(t, axis=1)
    across = np.abs(np.sum(t * n, axis=1)) / np.maximum(length, 1e-300)
    angle = np.degrees(np.arccos(np.clip(np.sum(t * truth[:, :3], 1)
                                         / np.maximum(length, 1e-300), -1, 1)))
    bad_w = np.abs(w - truth[:, 3]) > 1e-6
    if not (np.abs(length - 1).max() > UNIT_TOL or across.max() > UNIT_TOL
            or angle[defined].max() > TANGENT_TOL_DEG or bad_w[defined].any()):
        return []
    # a modelled mistake, judged on the defined vertices by the tangent's direction (a unit
    # vector: 0.06 apart is about 3.4°) and w (a wrong sign is 2 apart: no fit)
    unit = np.concatenate([normalize(t), w[:, None]], axis=1)[defined]
    found = name_mistake(unit, {h: np.asarray(pred)[defined] for h, pred in
                                tangent_mistakes(positions, normals, uvs, faces).items()},
                         TANGENT_BOUND, float(np.abs(unit - truth[defined]).max()))
    if found:
        return [f"{what}: {found[0]}"]
    if np.abs(length - 1).max() > UNIT_TOL:
        i = int(np.argmax(np.abs(length - 1)))
        return [f"{what}: the tangent of vertex {i} has length {length[i]:.4g}; return unit "
                "tangents."]
    if across.max() > UNIT_TOL:
        i = int(np.argmax(across))
        return [f"{what}: the tangent of vertex {i} is not across its normal (cosine "
                f"{across[i]:.3g}): subtract its part along n before normalising."]
    if bad_w[defined].any():
        i = int(np.flatnonzero(bad_w & defined)[0])
        return [f"{what}: vertex {i} has handedness w = {w[i]:g}, expected {truth[i, 3]:g} "
                f"({int((bad_w & defined).sum())} of {int(defined.sum())} vertices differ)."]
    i = int(np.argmax(np.where(defined, angle, 0)))
    return [f"{what}: the tangent of vertex {i} (n = {np.round(n[i], 3)}) is "
            f"{np.round(t[i], 3)}, {angle[i]:.1f}° from the expected {np.round(truth[i, :3], 3)} "
            f"(tolerance {TANGENT_TOL_DEG:g}°; {int((angle > TANGENT_TOL_DEG)[defined].sum())} "
            f"of {int(defined.sum())} vertices are off)."]


def _bump_messages(ctx, key, height, s, what) -> list[str]:
    got = ctx.numeric(ctx.output(key, what), what, ndim=3)
    if got.shape != (*height.shape, 3):
        return [f"{what}: return ({height.shape[0]}, {height.shape[1]}, 3), one normal per "
                f"height texel; yours has shape {got.shape}."]
    truth = bump_truth(height, s)
    err = float(np.abs(got - truth).max())
    if err <= BUMP_TOL:
        return []
    flat = got.reshape(-1, 3)
    cands = {h: np.asarray(p).reshape(-1, 3) for h, p in bump_mistakes(height, s).items()}
    found = name_mistake(flat, cands, BUMP_BOUND, err)
    if found:
        return [f"{what}: {found[0]}"]
    r, c = np.unravel_index(int(np.argmax(np.abs(got - truth).max(-1))), height.shape)
    return [f"{what}: texel (row {r}, column {c}) is {np.round(got[r, c], 4)}, expected "
            f"{np.round(truth[r, c], 4)} (largest error {err:.3g}, tolerance {BUMP_TOL:g})."]


# ---- the shader probe --------------------------------------------------------------------------
PROBE_MAP_SIZE = (4, 16)                  # rows, columns (GL row order: row 0 at v = 0)


def probe_inputs():
    """Rows of (n, t, uv) and the probe's map (float texels, GL row order). Most rows sample one
    texel at its centre; the rest sit exactly between two texels of row 3, which bilinear
    filtering averages: two normals 74° apart (the mean is short: renormalise), opposite ones
    (the mean is zero: fall back to n), and one pointing below the surface. Geometric normals
    have lengths 0.6–1.4, tangents lean towards n and have handedness ±1."""
    rng = np.random.default_rng(2016)
    rows, cols = PROBE_MAP_SIZE
    m = rng.normal(size=(rows, cols, 3)) + [0.0, 0.0, 1.6]
    m /= np.linalg.norm(m, axis=-1, keepdims=True)
    m[3, 0:2] = [0.6, 0.0, 0.8], [-0.6, 0.0, 0.8]
    m[3, 2:4] = [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]
    m[3, 4:6] = [0.3, 0.2, -0.93], [0.1, -0.3, -0.95]
    texels = (m + 1) / 2
    k = PROBE_ROWS
    n = normalize(rng.normal(size=(k, 3)) + [0.2, 0.5, 0.3]) * rng.uniform(0.6, 1.4, (k, 1))
    tangent = np.cross(normalize(n), normalize(rng.normal(size=(k, 3))))
    tangent = normalize(tangent) + rng.uniform(-0.4, 0.4, (k, 1)) * normalize(n)
    w = np.where(np.arange(k) % 2 == 0, 1.0, -1.0)
    t = np.concatenate([tangent * rng.uniform(0.7, 1.3, (k, 1)), w[:, None]], axis=1)
    i = rng.integers(0, cols, k)
    j = rng.integers(0, rows - 1, k)
    uv = np.stack([(i + 0.5) / cols, (j + 0.5) / rows], -1)
    c = texels[j, i]
    for row, first in zip(range(0, 24), (0, 2, 4) * 8):          # between texels of row 3
        uv[row] = (first + 1) / cols, 3.5 / rows
        c[row] = (texels[3, first] + texels[3, first + 1]) / 2
    return n, t, uv, texels, c


def _shader_messages(ctx) -> list[str]:
    n, t, uv, texels, c = probe_inputs()
    msgs = []
    for object_space in (0, 1):
        kind = "object-space" if object_space else "tangent-space"
        got = probe_map_normal(ctx, n, t, uv, texels, object_space)
        where = lambda i: (f"n = {np.round(n[i], 3)}, t = {np.round(t[i], 3)}, "  # noqa: E731
                           f"texel {np.round(c[i] * 2 - 1, 3)}")
        if not np.isfinite(got).all():
            i = int(np.argmin(np.isfinite(got).all(axis=1)))
            zero = np.sum((c[i] * 2 - 1) ** 2) < 1e-6
            msgs.append(f"normalmap.frag ({kind} map): map_normal() returns NaN/Inf for {where(i)}"
                        + (": filtering between opposite normals averages to the zero vector, "
                           "and normalize() of it is NaN; fall back to the geometric normal n "
                           "there." if zero else ": normalize() of a zero vector?"))
            continue
        truth = map_normal_truth(n, t, c, object_space)

        def mistakes():
            preds = {}
            for name, hint in MAP_NORMAL_MISTAKES.items():
                pred = model_of(map_normal_truth, n, t, c, object_space, name)
                if pred is not None and np.abs(pred - truth).max() > SHADER_TOL:
                    preds[hint] = pred
            return preds
        msg, _ = probe_message(got, truth, SHADER_TOL, SHADER_BOUND, mistakes, where)
        if msg:
            msgs.append(f"normalmap.frag ({kind} map): {msg}")
    return msgs


def early_checks(ctx) -> list[Check]:
    return [numeric_check("shader", messages(_shader_messages, ctx, shader="normalmap.frag"),
                          ctx.lesson.points.get("shader", 2), kind="shader")]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    jobs = [("probe/tangents", probe_mesh(), "tangent_frames on the probe mesh (mirrored, "
             "sheared UVs)")]
    jobs += [(f"{sc.name}/tangents", mesh_arrays(sc), f"tangent_frames for scene {sc.name}")
             for sc in ctx.scenes]
    tangent_msgs = [m for job in jobs for m in messages(_tangent_messages, ctx, *job)]
    bumps = [("probe/bump", probe_height(), PROBE_STRENGTH,
              f"height_to_normals(probe {probe_height().shape[0]} × {probe_height().shape[1]}, "
              f"{PROBE_STRENGTH:g})")]
    bumps += [(f"bump/{strength(sc):g}", wallpaper(), strength(sc),
               f"height_to_normals(wallpaper, {strength(sc):g})")
              for sc in ctx.scenes if uses_student_bump(sc)]
    bump_msgs = [m for job in dict((j[0], j) for j in bumps).values()
                 for m in messages(_bump_messages, ctx, *job)]
    return [numeric_check("tangents", tangent_msgs, pts.get("tangents", 2)),
            numeric_check("bump", bump_msgs, pts.get("bump", 2))]
