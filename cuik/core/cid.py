"""CID shaving: constructive interval disjunction over a propagator.

For every variable ``j`` the box is cut into ``slices`` slices along ``j``, each
slice is propagated, and the hull of what remains replaces the box; the results
for all ``j`` are intersected::

    X ← ∩_j hull_k propagate(X with x_j ∈ slice_k)

Every solution lies in some slice and survives its propagation, so it stays in
the hull (Trombettoni & Chabert 2007, "Constructive interval disjunction"). It is
a contraction, not a bisection: nothing is branched on.

On a propagator of HC4 contractors only, the shaving is one call of the compiled engine
(:func:`cuik.core.kernel.shave`), which also shaves inside the search. The slicing here
in Python is only for propagators with contractors that live in Python (SLAM's
:class:`~cuik.kinematics.planar_loop.PlanarLoop` networks in ``slam/tight.py``, a
store's own contractors in the final polish): its slices are propagated by
:meth:`Propagator.run`, which composes those contractors with the compiled HC4 ones.
(The numpy twin over numpy HC4, the reference of the compiled shaving, is in
``tests/helpers/reference_engine.py``.)
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import interval as iv
from . import kernel
from .propagate import Propagator


class CIDShaving:
    """The CID contractor over the variables ``columns`` of a propagator's boxes.

    Parameters
    ----------
    propagator : Propagator
        What propagates each slice.
    slices : int
        Slices per variable (at least 1; 1 is plain propagation of the box).
    columns : sequence of int, optional
        The variables to shave (default: every variable of finite, non-zero width).
    max_steps : int, optional
        The propagation budget of each slice run (see :meth:`Propagator.run`).
    use_agenda : bool
        With Python contractors: start each slice's propagation from the contractors
        that read the sliced variable only (right when the boxes are already a fixpoint
        of the others). The compiled shaving always does.

    Examples
    --------
    >>> from cuik.core.store import ConstraintStore
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", -2, 2)
    >>> store.add_equation(x**2 - 1)
    >>> shaving = CIDShaving(Propagator.from_store(store), slices=4)
    >>> lo, hi = shaving.contract(np.array([[-2.0]]), np.array([[2.0]]))
    >>> float(lo[0, 0]) <= -1 and 1 <= float(hi[0, 0])
    True
    """

    def __init__(self, propagator: Propagator, slices: int, columns: Sequence[int] | None = None,
                 max_steps: int | None = None, use_agenda: bool = False):
        self.propagator = propagator
        self.slices = max(int(slices), 1)
        self.columns = None if columns is None else [int(j) for j in columns]
        self.max_steps = max_steps
        self.use_agenda = use_agenda
        self.variables = np.array(sorted(propagator.readers), dtype=int)

    def contract(self, lo: np.ndarray, hi: np.ndarray,
                 columns: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Shave the boxes ``(B, n)`` along ``columns`` (default: the contractor's).

        HC4 contractors only: compiled (:func:`cuik.core.kernel.shave`), one call per
        batch; each box is shaved alone, every slice propagated from the contractors
        reading its variable, each column working on the box the previous one left.
        With Python contractors: all ``B · k · slices`` slices propagated as one batch
        when there is no agenda, or one batch per variable with it."""
        B, n = lo.shape
        w = hi - lo
        if columns is None:
            columns = self.columns
        candidates = range(n) if columns is None else columns
        cols = [j for j in candidates if np.any(np.isfinite(w[:, j]) & (w[:, j] > 0))]
        if not cols:
            return lo, hi
        prop = self.propagator
        fp = prop.fused(n)
        if fp is not None:  # HC4 only: compiled, one box at a time, each column on what the last left
            limit = self.max_steps or prop.max_steps or 50 * max(len(prop.contractors), 1) + 1000
            lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
            lo, hi, steps = kernel.shave(fp, lo, hi, cols, self.slices, limit, prop.ratio)
            prop.steps += steps
            return lo, hi
        if self.use_agenda:
            return self._per_variable(lo, hi, cols)
        k, s = len(cols), self.slices
        slo = np.repeat(np.repeat(lo[:, None, None, :], k, axis=1), s, axis=2)  # (B, k, s, n)
        shi = np.repeat(np.repeat(hi[:, None, None, :], k, axis=1), s, axis=2)
        for a, j in enumerate(cols):
            cuts = self._cuts(lo[:, j], hi[:, j])
            slo[:, a, :, j] = cuts[:, :-1]
            shi[:, a, :, j] = cuts[:, 1:]
        flo, fhi = self.propagator.run(slo.reshape(-1, n), shi.reshape(-1, n), max_steps=self.max_steps)
        flo, fhi = flo.reshape(B, k, s, n), fhi.reshape(B, k, s, n)
        dead = np.any(flo > fhi, axis=3, keepdims=True)
        hlo = np.where(dead, np.inf, flo).min(axis=2)    # hull over the slices: (B, k, n)
        hhi = np.where(dead, -np.inf, fhi).max(axis=2)
        return np.maximum(lo, hlo.max(axis=1)), np.minimum(hi, hhi.min(axis=1))  # ∩ over the variables

    def _cuts(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``slices + 1`` cut points from ``a`` to ``b`` (the ends exact), shape ``(B, slices + 1)``."""
        frac = np.arange(self.slices + 1) / self.slices
        with np.errstate(invalid="ignore", over="ignore"):
            cuts = a[:, None] + frac[None, :] * (b - a)[:, None]
        # an unbounded (or overflowing) range: every inner cut at one finite point
        # inside it (slices [a, m], [m, m], ..., [m, b] still cover it; NaN cuts would
        # make the hull NaN and the box be dropped, losing its solutions)
        bad = ~np.all(np.isfinite(cuts[:, 1:-1]), axis=1)
        if bad.any():
            cuts[bad, 1:-1] = iv.midpoint(a[bad], b[bad])[:, None]
        cuts[:, 0], cuts[:, -1] = a, b
        return cuts

    def _per_variable(self, lo, hi, cols):
        """One variable at a time, each slice batch started from that variable's readers."""
        prop, s = self.propagator, self.slices
        nlo, nhi = lo.copy(), hi.copy()
        for j in cols:
            cuts = self._cuts(lo[:, j], hi[:, j])                 # (B, s + 1)
            slo, shi = np.repeat(lo, s, axis=0), np.repeat(hi, s, axis=0)
            slo[:, j], shi[:, j] = cuts[:, :-1].ravel(), cuts[:, 1:].ravel()
            flo, fhi = prop.run(slo, shi, agenda=prop.readers.get(j, []), max_steps=self.max_steps)
            B, n = lo.shape
            flo, fhi = flo.reshape(B, s, n), fhi.reshape(B, s, n)
            dead = np.any(flo > fhi, axis=2, keepdims=True)
            nlo = np.maximum(nlo, np.where(dead, np.inf, flo).min(axis=1))
            nhi = np.minimum(nhi, np.where(dead, -np.inf, fhi).max(axis=1))
        return nlo, nhi
