"""Propagation of contractors to a fixpoint, with an agenda.

When a contractor narrows a variable by more than :data:`SHRINK_RATIO` of its
width (in some box of the batch), every contractor that reads that variable goes
back on the agenda; so information from a new constraint flows on through shared
variables to old ones (the paper's back-propagation), and a constraint whose
variables did not move is never re-run. This is the AC3 scheme of ibex's
``CtcPropag``.

When every contractor is an HC4 one, the whole fixpoint is one call of the compiled
engine (:func:`cuik.core.kernel.propagate`). The agenda loop of :meth:`Propagator.run`
in Python is only the loop that composes the contractors that live in Python (a store's
own, such as :class:`cuik.kinematics.planar_loop.PlanarLoop`, or a contradiction) with
the compiled HC4 ones: each HC4 contractor there is still one compiled call
(:func:`cuik.core.kernel.contract`); there is no other HC4 implementation. (Its numpy
twin over numpy HC4, the reference of the compiled fixpoint, is in
``tests/helpers/reference_engine.py``.)
"""

from __future__ import annotations

from collections import deque
from typing import Iterable

import numpy as np

from . import kernel
from .hc4 import Contradiction, HC4Contractor
from .store import ConstraintStore, Contractor
from .tape import enclose_number

#: a variable "shrank" when its width fell by more than this fraction
SHRINK_RATIO = 0.1


class Propagator:
    """An agenda over a growing list of contractors.

    Examples
    --------
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", 0, 10); y = store.add_variable("y", 0, 10)
    >>> store.add_equation(x - 2 * y); store.add_equation(y - 3)
    >>> prop = Propagator.from_store(store)
    >>> lo, hi = store.initial_box()
    >>> lo, hi = prop.run(lo[None].copy(), hi[None].copy())
    >>> bool(lo[0, 0] <= 6 <= hi[0, 0] and hi[0, 0] - lo[0, 0] < 1e-12)
    True
    """

    def __init__(self, contractors: Iterable[Contractor] = (), ratio: float = SHRINK_RATIO,
                 max_steps: int | None = None):
        self.contractors: list[Contractor] = []
        self.readers: dict[int, list[int]] = {}
        self.ratio = ratio
        self.max_steps = max_steps
        self.steps = 0  # contractor calls, over the propagator's life
        self._fused = None  # (nvars, the compiled fused program or None), built on first use
        for c in contractors:
            self.add(c)

    @classmethod
    def from_store(cls, store: ConstraintStore, grouped: bool = False, **kwargs) -> "Propagator":
        """HC4 contractors for the equations and inequalities of the store, then its own contractors.

        ``grouped`` compiles all equations into one HC4 contractor over their
        common DAG (and all inequalities into another), so that shared
        subexpressions are evaluated once per pass: the better choice for small
        dense systems; one contractor per constraint is the better one for large
        sparse ones, where the agenda pays. An inequality ``g <= 0`` contracts
        onto ``g ∈ [-inf, 0]``, an equation onto ``f ∈ [0, 0]``.
        """
        symbols = store.symbols
        constraints = [e for e in store.equations if e.expr.free_symbols]
        if grouped and constraints:
            contractors = []
            for part, label in (([e for e in constraints if not e.is_inequality], "all equations"),
                                ([e for e in constraints if e.is_inequality], "all inequalities")):
                if part:
                    contractors.append(HC4Contractor([e.expr for e in part], symbols, label,
                                                     targets=[e.target for e in part]))
        else:
            contractors = [HC4Contractor(e.expr, symbols, e.name, targets=[e.target]) for e in constraints]
        for e in store.equations:  # no unknowns: true (dropped) or a contradiction
            if not e.expr.free_symbols and store.variables:
                lo, hi = enclose_number(e.expr) if e.expr.is_number else (-1.0, 1.0)
                if not (lo <= 0.0 if e.is_inequality else lo <= 0.0 <= hi):
                    contractors.append(Contradiction(e.name))
        contractors += list(store.contractors)
        return cls(contractors, **kwargs)

    def add(self, contractor: Contractor) -> int:
        """Register a contractor; return its index (for an agenda)."""
        k = len(self.contractors)
        self.contractors.append(contractor)
        self._fused = None
        for v in np.asarray(contractor.variables).tolist():
            self.readers.setdefault(v, []).append(k)
        return k

    def fused(self, nvars: int):
        """The compiled :class:`~cuik.core.kernel.FusedProgram` of the contractors, or
        None when some contractor lives in Python (or there is none)."""
        if self._fused is None or self._fused[0] != nvars:
            self._fused = (nvars, kernel.fused(self.contractors, nvars))
        return self._fused[1]

    def run(self, lo: np.ndarray, hi: np.ndarray, agenda: Iterable[int] | None = None,
            max_steps: int | None = None):
        """Contract the boxes ``(B, n)`` to a fixpoint of the contractors.

        Parameters
        ----------
        lo, hi : arrays (B, n)
            The boxes; narrowed in place and returned.
        agenda : iterable of int, optional
            The contractors to start from (default: all of them).
        max_steps : int, optional
            At most this many contractor calls (default: the propagator's
            ``max_steps``, else ``50·contractors + 1000``): a slowly converging
            fixpoint can cost more than a bisection.

        Returns
        -------
        lo, hi : arrays (B, n)
            Empty boxes have ``lo > hi`` in some component; they are left as they are.

        With every contractor an HC4 one (:func:`cuik.core.kernel.fused`) the agenda
        runs compiled, box by box, in one call; else this loop composes the Python
        contractors with the compiled HC4 ones, on the whole batch at each step.
        """
        limit = max_steps or self.max_steps or 50 * max(len(self.contractors), 1) + 1000
        fp = self.fused(lo.shape[1])
        if fp is not None:
            lo, hi, steps = kernel.propagate(fp, lo, hi, agenda, limit, self.ratio)
            self.steps += steps
            return lo, hi
        queue = deque(range(len(self.contractors)) if agenda is None else agenda)
        queued = set(queue)
        steps = 0
        alive = ~np.any(lo > hi, axis=1)
        while queue and steps < limit:
            k = queue.popleft()
            queued.discard(k)
            c = self.contractors[k]
            cols = c.variables
            old_w = hi[:, cols] - lo[:, cols]
            lo, hi = c.contract(lo, hi)
            steps += 1
            new_w = hi[:, cols] - lo[:, cols]
            now_alive = ~np.any(lo > hi, axis=1)
            if not now_alive.any():
                break
            alive = now_alive
            with np.errstate(invalid="ignore"):
                shrunk = (new_w < old_w * (1.0 - self.ratio)) | (np.isinf(old_w) & np.isfinite(new_w))
            moved = shrunk[alive].any(axis=0)
            for v in cols[moved].tolist():
                for r in self.readers.get(v, ()):
                    if r not in queued:
                        queue.append(r)
                        queued.add(r)
        self.steps += steps
        return lo, hi
