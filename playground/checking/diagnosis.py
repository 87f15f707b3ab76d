"""Name a student's mistake by comparing the result with float64 models of known mistakes: a
hint names a cause only when that model explains the result well, and better than the others."""
from __future__ import annotations

import numpy as np


def name_mistake(got, candidates: dict, bound: float, truth_err: float):
    """The one modelled mistake that explains ``got``, as (hint, its max error), or None.

    ``candidates`` maps a hint to the output its mistake predicts (or a list of such outputs,
    variants of one mistake: the closest counts). A hint *fits* when its max error is at most
    ``bound`` and less than half the truth's own max error ``truth_err``. The best is named only
    when it fits and no other hint fits about as well (within 4× its error plus a quarter of the
    bound): mistakes the inputs cannot tell apart name nothing."""
    got = np.asarray(got, dtype=np.float64)
    errs = []
    for hint, preds in candidates.items():
        e = np.inf
        for pred in (preds if isinstance(preds, list) else [preds]):
            with np.errstate(invalid="ignore"):
                d = float(np.max(np.abs(got - np.asarray(pred, dtype=np.float64))))   # NaN: no fit
            e = min(e, d) if np.isfinite(d) else e
        if e <= bound and e < 0.5 * truth_err:
            errs.append((e, hint))
    errs.sort()
    if not errs or (len(errs) > 1 and errs[1][0] < 4 * errs[0][0] + 0.25 * bound):
        return None
    return errs[0][1], errs[0][0]


def probe_message(got, truth, tol: float, bound: float, mistakes, where, context: str = "",
                  digits: int = 4):
    """What a probe of a student's shader says, as (message, whether it names a mistake):
    (None, False) when every row of ``got`` is within ``tol`` of ``truth``; else the hint of the
    one modelled mistake that explains it (:func:`name_mistake`; ``mistakes()`` gives the
    candidates, asked for only then), else the numbers of the worst row ``i``: its inputs
    (``where(i)``), yours and the expected value, the largest error, how many rows are off, and
    the probe's ``context`` (its table, light colour …)."""
    diff = np.abs(np.asarray(got, dtype=np.float64) - truth).max(axis=-1)
    if diff.max() <= tol:
        return None, False
    found = name_mistake(got, mistakes(), bound, float(diff.max()))
    if found:
        return found[0], True
    i = int(np.argmax(diff))
    return (f"at {where(i)} yours is {np.round(got[i], digits)}, expected "
            f"{np.round(truth[i], digits)} (largest error {diff.max():.3g}, tolerance {tol:g}; "
            f"{int((diff > tol).sum())} of {len(diff)} test inputs are off"
            f"{'; ' + context if context else ''})."), False


def combine_material(mat: dict, diff, spec, mistake=None) -> np.ndarray:
    """ambient + light colour · (k_d · diffuse + k_s · specular), (N, 3) float64, for
    ``mat`` (ambient, diffuse, specular, light_color) and per-row ``diff``/``spec`` factors —
    as a modelled mistake of putting a material together would, the same in every shading
    lesson: ``kd_ks_swapped``, ``no_ks``, ``light_white``, ``light_diffuse_only``,
    ``light_specular_only``, ``ambient_lit``, ``one_channel:<key>:<i>`` (one channel of a colour
    used for all three)."""
    g = lambda k: np.asarray(mat[k], dtype=np.float64)   # noqa: E731
    a, kd, ks, light = g("ambient"), g("diffuse"), g("specular"), g("light_color")
    if mistake == "kd_ks_swapped":
        kd, ks = ks, kd
    if mistake == "no_ks":
        ks = np.ones(3)
    if mistake == "light_white":
        light = np.ones(3)
    if mistake and mistake.startswith("one_channel:"):           # e.g. u_specular.r for all
        _, key, i = mistake.split(":")
        one = {"ambient": a, "diffuse": kd, "specular": ks, "light_color": light}[key]
        one = np.full(3, one[int(i)])
        a, kd, ks, light = (one if key == k else x for k, x in
                            (("ambient", a), ("diffuse", kd), ("specular", ks),
                             ("light_color", light)))
    d, s = kd * np.asarray(diff)[..., None], ks * np.asarray(spec)[..., None]
    if mistake == "light_diffuse_only":
        return a + light * d + s
    if mistake == "light_specular_only":
        return a + d + light * s
    if mistake == "ambient_lit":
        return light * (a + d + s)
    return a + light * (d + s)
