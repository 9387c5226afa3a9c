"""The final polish: stronger contraction on the uncertified solution boxes.

Boxes narrower than epsilon that no proof certifies may hold no solution at all
(interval overestimation kept them). Propagation with a larger budget and finer
shaving, repeated, often prove them empty: such boxes are dropped, the others
narrowed. Contraction keeps every solution, so nothing is lost, and the boxes of
a curve keep touching (each keeps the points where the curve crosses into its
neighbour).
"""

from __future__ import annotations

from typing import Collection

import numpy as np

from .cid import CIDShaving
from .propagate import Propagator

#: rounds of propagation and shaving, at most
POLISH_ROUNDS = 4
#: a round that narrows no box by more than this fraction ends the polish
POLISH_GAIN = 0.1


def polish(prop: Propagator, sol_lo: list, sol_hi: list, sol_cert: list, *, slices: int,
           candidates: Collection[int], max_steps: int | None = None):
    """Try harder to discard the uncertified solution boxes, once, at the end.

    Parameters
    ----------
    prop : Propagator
    sol_lo, sol_hi, sol_cert : lists
        The solution boxes (arrays of shape ``(n,)``) and their certification flags.
    slices : int
        CID slices per variable.
    candidates : collection of int
        The indices of the boxes to try (the members of small clusters: the long
        clusters covering a curve are left as they are).
    max_steps : int, optional
        The propagation budget of each run.

    Returns
    -------
    sol_lo, sol_hi, sol_cert, dropped
        The new solution lists (the boxes not tried first, in their order) and
        how many boxes were proved empty.
    """
    todo = [i for i, c in enumerate(sol_cert) if not c and i in candidates]
    if not todo:
        return sol_lo, sol_hi, sol_cert, 0
    lo = np.array([sol_lo[i] for i in todo])
    hi = np.array([sol_hi[i] for i in todo])
    shaving = CIDShaving(prop, slices, max_steps=max_steps)
    for _ in range(POLISH_ROUNDS):
        before = hi - lo
        lo, hi = prop.run(lo, hi, max_steps=max_steps)
        alive = ~np.any(lo > hi, axis=1)
        if alive.any():
            lo[alive], hi[alive] = shaving.contract(lo[alive], hi[alive])
        with np.errstate(invalid="ignore"):
            still = np.nan_to_num((hi - lo) - (1 - POLISH_GAIN) * before, nan=0.0) >= 0
        if np.all(still):
            break
    alive = ~np.any(~(lo <= hi), axis=1)
    tried = set(todo)
    keep = [i for i in range(len(sol_lo)) if i not in tried]   # every box not tried stays
    new_lo = [sol_lo[i] for i in keep] + [lo[k] for k in range(len(todo)) if alive[k]]
    new_hi = [sol_hi[i] for i in keep] + [hi[k] for k in range(len(todo)) if alive[k]]
    new_cert = [sol_cert[i] for i in keep] + [False] * int(alive.sum())
    return new_lo, new_hi, new_cert, int((~alive).sum())
