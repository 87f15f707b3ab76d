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
