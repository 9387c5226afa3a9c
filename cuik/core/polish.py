"""The final polish: stronger contraction on the uncertified solution boxes.

Boxes narrower than epsilon that no proof certifies may hold no solution at all
(interval overestimation kept them). Propagation with a larger budget and finer
shaving, repeated, often prove them empty: such boxes are dropped, the others
narrowed. Contraction keeps every solution, so nothing is lost, and the boxes of
a curve keep touching (each keeps the points where the curve crosses into its
neighbour).
"""

from __future__ import annotations

import time

import numpy as np

from .cid import CIDShaving
from .propagate import Propagator

#: rounds of propagation and shaving, at most
POLISH_ROUNDS = 4
#: a round that narrows no box by more than this fraction ends the polish
POLISH_GAIN = 0.1
#: a round works on this many boxes at a time, the deadline looked at in between
#: (a round over thousands of boxes takes seconds: a timeout must not wait for it)
POLISH_CHUNK = 256


def polish(prop: Propagator, lo: np.ndarray, hi: np.ndarray, *, slices: int,
           max_steps: int | None = None, deadline: float | None = None):
    """Try harder to discard the boxes ``(B, n)``: propagation and shaving, in rounds.

    Parameters
    ----------
    prop : Propagator
    lo, hi : arrays (B, n)
        The uncertified solution boxes to try (the members of small clusters: the
        long clusters covering a curve are left as they are).
    slices : int
        CID slices per variable.
    max_steps : int, optional
        The propagation budget of each run.
    deadline : float, optional
        A ``time.perf_counter()`` value after which no new round starts, nor a new
        chunk of :data:`POLISH_CHUNK` boxes within a round (the boxes not reached
        are returned as they came: sound, less tight).

    Returns
    -------
    lo, hi, alive
        The contracted boxes and which of them may still hold a solution (the
        others were proved empty).

    Examples
    --------
    >>> from cuik.core.store import ConstraintStore
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", -2, 2)
    >>> store.add_equation(x**2 + 1)          # no real root: the box is proved empty
    >>> polish(Propagator.from_store(store), np.array([[-0.1]]), np.array([[0.1]]), slices=2)[2]
    array([False])
    """
    lo, hi = lo.copy(), hi.copy()
    shaving = CIDShaving(prop, slices, max_steps=max_steps)
    for _ in range(POLISH_ROUNDS):
        if deadline is not None and time.perf_counter() > deadline:
            break
        before = hi - lo
        for a in range(0, len(lo), POLISH_CHUNK):
            if a and deadline is not None and time.perf_counter() > deadline:
                break
            clo, chi = prop.run(lo[a:a + POLISH_CHUNK], hi[a:a + POLISH_CHUNK], max_steps=max_steps)
            alive = ~np.any(clo > chi, axis=1)
            if alive.any():
                clo[alive], chi[alive] = shaving.contract(clo[alive], chi[alive])
            lo[a:a + POLISH_CHUNK], hi[a:a + POLISH_CHUNK] = clo, chi
        with np.errstate(invalid="ignore"):
            still = np.nan_to_num((hi - lo) - (1 - POLISH_GAIN) * before, nan=0.0) >= 0
        if np.all(still):
            break
    return lo, hi, ~np.any(~(lo <= hi), axis=1)
