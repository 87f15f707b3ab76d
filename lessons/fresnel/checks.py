"""Lesson fresnel, the checks: the student's tables and blend factors against the truth, and a
probe of the student's shade() on the GPU.

Hints name a mistake only when its model explains the result within a stated bound and better
than every other model (diagnosis.name_mistake): a table within 10× its tolerance, the shader
within 2× its tolerance. Otherwise a check gives the numbers, with the inputs that explain them.
"""
from __future__ import annotations

import numpy as np

from playground.checking.answers import model as model_of
from playground.checking.diagnosis import name_mistake, probe_message
from playground.checking.submission import Check, messages, numeric_check
from playground.engine.camera import normalize

from .calls import FACTOR_NAMES, VARIANTS, requests
from .passes import probe_shade
from .truth import (SHADER_MISTAKES, blend_truth, conductor_mistakes, conductor_truth,
                    dielectric_mistakes, dielectric_truth, shade_truth)

TABLE_TOL, SHADER_TOL = 1e-4, 2e-3
TABLE_BOUND, SHADER_BOUND = 10 * TABLE_TOL, 2 * SHADER_TOL

# The shader probe: a grey dielectric table and a coloured metal one, each of its own size (not
# 256, not a power of two), both variants, and a coloured k_d, so that a hard-coded size, a
# scalar F, swapped variants or a missing k_d change the answer.
PROBE_TABLES = {"dielectric": ("dielectric", 1.7, 97),
                "metal": ("conductor", ((0.3, 0.8, 1.4), (3.2, 2.4, 1.9)), 61)}
PROBE_DIFFUSE = (0.45, 0.25, 0.6)
PROBE_SIZE = 256


def _label(fn, args) -> str:
    def one(a):
        return "(" + ", ".join(f"{x:g}" for x in a) + ")" if isinstance(a, tuple) else f"{a:g}"
    return f"{fn}({', '.join(one(a) for a in args)})"


def _table_messages(ctx, key, fn, args) -> list[str]:
    what = _label(fn, args)
    size = args[-1]
    conductor = fn == "conductor_table"
    t = ctx.numeric(ctx.output(key, what), what, ndim=2 if conductor else 1)
    if conductor and t.shape[1:] != (3,):
        return [f"{what}: must have shape ({size}, 3), a column per RGB channel; yours has "
                f"{t.shape}."]
    if len(t) != size:
        return [f"{what} returned {len(t)} entries, not the {size} asked for: return `size` "
                "entries (np.linspace(0, 1, size)); the checker asks for the sizes the scenes "
                "and its probes need."]
    truth = conductor_truth(*args) if conductor else dielectric_truth(*args)
    err = float(np.abs(t - truth).max())
    if err <= TABLE_TOL:
        return []
    mistakes = conductor_mistakes(*args) if conductor else dielectric_mistakes(*args)
    found = name_mistake(t, dict(mistakes), TABLE_BOUND, err)
    if found:
        return [f"{what}: {found[0]}"]
    c = np.linspace(0, 1, size)
    i, ch = np.unravel_index(int(np.argmax(np.abs(t - truth).reshape(size, -1))),
                             (size, 3 if conductor else 1))
    where = f"entry {i} (c = {c[i]:.4f}" + (f", {'RGB'[ch]})" if conductor else ")")
    return [f"{what}: {where} is {t.reshape(size, -1)[i, ch]:.5g}, expected "
            f"{truth.reshape(size, -1)[i, ch]:.5g} (largest error {err:.3g}, tolerance "
            f"{TABLE_TOL:g}; F(1) should be {truth.reshape(size, -1)[-1, ch]:.4g}, F(0) = 1)."]


# what each factor makes of the mirror pass's fragment (Lm, F) and of the framebuffer's Ld
_SRC = {"zero": "0", "one": "Lm", "src_alpha": "F·Lm", "one_minus_src_alpha": "(1 - F)·Lm",
        "src_color": "Lm·Lm", "one_minus_src_color": "(1 - Lm)·Lm", "dst_color": "Ld·Lm",
        "one_minus_dst_color": "(1 - Ld)·Lm", "dst_alpha": "Lm·(the frame's alpha)",
        "one_minus_dst_alpha": "Lm·(1 - the frame's alpha)"}
_DST = {"zero": "0", "one": "Ld", "src_alpha": "F·Ld", "one_minus_src_alpha": "(1 - F)·Ld",
        "src_color": "Lm·Ld", "one_minus_src_color": "(1 - Lm)·Ld", "dst_color": "Ld·Ld",
        "one_minus_dst_color": "(1 - Ld)·Ld", "dst_alpha": "Ld·(the frame's alpha)",
        "one_minus_dst_alpha": "Ld·(1 - the frame's alpha)"}
_WANT = {"add": "F·Lm + Ld", "blend": "F·Lm + (1 - F)·Ld"}


def _blend_messages(ctx) -> list[str]:
    got = {}
    for variant in VARIANTS:
        what = f"blend_factors({variant!r})"
        f = ctx.numeric(ctx.output(f"blend/{variant}", what), what, ndim=1, length=2)
        got[variant] = tuple(int(x) if float(x).is_integer() else -1 for x in f)
    want = {v: tuple(blend_truth(v)) for v in VARIANTS}
    if got == want:
        return []
    if got["add"] == want["blend"] and got["blend"] == want["add"]:
        return ["blend_factors: the two variants are swapped: 'add' is L = F·Lm + Ld, 'blend' "
                "L = F·Lm + (1 - F)·Ld."]
    msgs = []
    for v in VARIANTS:
        if got[v] == want[v]:
            continue
        names = [FACTOR_NAMES.get(x) for x in got[v]]
        if None in names:
            msgs.append(f"blend_factors({v!r}) returns {got[v]}, not two of GL's blend-factor "
                        "enums (GL_ONE, GL_SRC_ALPHA, … as the starter file defines them).")
            continue
        msgs.append(f"blend_factors({v!r}) = (GL_{names[0].upper()}, GL_{names[1].upper()}) "
                    f"makes L = {_SRC[names[0]]} + {_DST[names[1]]}; variant {v!r} is "
                    f"L = {_WANT[v]} (the mirror pass's fragment is (Lm, F): colour Lm, alpha "
                    "F; the framebuffer holds Ld).")
    return msgs


def probe_inputs():
    """(n, v): unnormalised normals (lengths 0.6–1.4) and unit view vectors; 16 rows grazing
    (n·v below 0.05), 8 with n·v < 0 (a silhouette's interpolated normal), 4 head-on."""
    rng = np.random.default_rng(1999)
    n = normalize(rng.normal(size=(PROBE_SIZE, 3)))
    v = normalize(rng.normal(size=(PROBE_SIZE, 3)))
    v *= np.sign(np.sum(n * v, -1, keepdims=True))
    t = normalize(np.cross(n, rng.normal(size=(PROBE_SIZE, 3))))      # tangents
    for rows, c in ((slice(0, 16), rng.uniform(0.0, 0.05, 16)),
                    (slice(16, 24), -rng.uniform(0.01, 0.2, 8)), (slice(24, 28), np.ones(4))):
        v[rows] = c[:, None] * n[rows] + np.sqrt(1 - c * c)[:, None] * t[rows]
    return n * rng.uniform(0.6, 1.4, size=(PROBE_SIZE, 1)), v


def _probe_table(kind, params, size):
    return (conductor_truth(*params, size) if kind == "conductor"
            else np.repeat(dielectric_truth(params, size)[:, None], 3, axis=1))


def _shader_messages(ctx) -> list[str]:
    """Per probe table, both variants judged together: a shader that ignores u_variant and one
    that swaps the variants agree on one variant and differ on the other."""
    n, v = probe_inputs()
    msgs = []
    for name, (kind, params, size) in PROBE_TABLES.items():
        table = _probe_table(kind, params, size)
        got = np.concatenate([probe_shade(ctx, n, v, table, PROBE_DIFFUSE, variant)
                              for variant in VARIANTS])
        label = f"fresnel.frag ({name} table of {size} entries)"
        rows = np.concatenate([n, n]), np.concatenate([v, v])
        which = lambda i: VARIANTS[i // len(n)]                  # noqa: E731
        if not np.isfinite(got).all():
            i = int(np.argmin(np.isfinite(got).all(axis=1)))
            msgs.append(f"{label}: shade() returns NaN/Inf for n = {np.round(rows[0][i], 3)}, "
                        f"v = {np.round(rows[1][i], 3)} (variant {which(i)!r}): normalize() of a "
                        "zero vector?")
            continue

        def predict(mistake=None):
            return np.concatenate([shade_truth(n, v, table, PROBE_DIFFUSE, variant, mistake)
                                   for variant in VARIANTS])
        def mistakes():
            preds = {}
            for mistake, hint in SHADER_MISTAKES.items():
                pred = model_of(predict, mistake)
                if pred is not None:
                    preds.setdefault(hint, []).append(pred)
            return preds
        truth = predict()
        msg, _ = probe_message(got, truth, SHADER_TOL, SHADER_BOUND, mistakes, lambda i: (
            f"n = {np.round(rows[0][i], 3)}, v = {np.round(rows[1][i], 3)} (variant "
            f"{which(i)!r})"), f"k_d = {PROBE_DIFFUSE}")
        if msg:
            msgs.append(f"{label}: {msg}")
    return msgs


def early_checks(ctx) -> list[Check]:
    """Checks that need no output of the student's Python: run while its child process works."""
    return [numeric_check("shader", messages(_shader_messages, ctx, shader="fresnel.frag"),
                          ctx.lesson.points.get("shader", 3), kind="shader")]


def numeric_checks(ctx) -> list[Check]:
    pts = ctx.lesson.points
    asked = requests(ctx.scenes)
    by_kind = {kind: [m for key, fn, args in asked if fn == f"{kind}_table"
                      for m in messages(_table_messages, ctx, key, fn, args)]
               for kind in ("dielectric", "conductor")}
    return [numeric_check("dielectric", by_kind["dielectric"], pts.get("dielectric", 2)),
            numeric_check("conductor", by_kind["conductor"], pts.get("conductor", 2)),
            numeric_check("blend", messages(_blend_messages, ctx), pts.get("blend", 1))]
