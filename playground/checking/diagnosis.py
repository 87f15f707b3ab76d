"""Name a student's mistake by comparing the result with float64 models of known mistakes."""
from __future__ import annotations

import numpy as np


def explain(got, predict, mistakes: dict, tol: float, describe=None) -> str | None:
    """None if ``got`` matches ``predict(None)`` within ``tol``; else the hint of the modelled
    mistake that ``got`` matches (``predict(name)`` for each name in ``mistakes``), else the
    worst entry in numbers.
    """
    got = np.asarray(got, dtype=np.float64)
    truth = predict(None)
    diff = np.abs(got - truth).reshape(len(got), -1).max(axis=1)
    if diff.max() <= tol:
        return None
    best = None
    for name, hint in mistakes.items():
        e = np.abs(got - predict(name)).max()
        if e <= max(2 * tol, 0.1 * diff.max()) and (best is None or e < best[0]):
            best = (e, hint)
    if best:
        return best[1]
    i = int(np.argmax(diff))
    where = describe(i) if describe else f"entry {i}"
    return (f"at {where} yours is {np.round(got[i], 4)}, expected {np.round(truth[i], 4)} "
            f"(largest error {diff.max():.3g}, tolerance {tol:g}).")
