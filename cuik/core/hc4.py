"""HC4: forward-backward contraction of equations on their expression tape.

A contractor narrows a batch of boxes ``(B, n)`` without ever removing a point
that satisfies its constraint (see :class:`cuik.core.store.Contractor`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import kernel
from .tape import Tape


class HC4Contractor:
    """Forward-backward (HC4-revise) contraction of one equation ``f(x) = 0``.

    Contracts ``[x]`` to a box holding ``[x] ∩ {x | f(x) = 0}``: the forward pass
    evaluates every subexpression over the box, the root is intersected with
    ``[0, 0]``, and the backward pass projects each node onto its arguments.

    Parameters
    ----------
    expr : expression, or a list of them (sympy's or :mod:`cuik.core.expr`'s)
        ``f``; the equation is ``f = 0``.
    symbols : sequence of symbols (of the same kind)
        All store variables, in box order.
    name : str
        For messages.
    targets : sequence of (lo, hi), optional
        The interval each root is intersected with, one pair per expression:
        ``(0, 0)`` for an equation ``f = 0`` (the default), ``(-inf, 0)`` for an
        inequality ``f <= 0``.
    """

    def __init__(self, expr, symbols: Sequence, name: str = "",
                 targets: Sequence[tuple[float, float]] | None = None):
        self.name = name
        self.exprs = list(expr) if isinstance(expr, (list, tuple)) else [expr]
        self.tape = Tape(self.exprs, symbols)
        self.variables = np.array(self.tape.used_vars, dtype=int)
        # -- inequalities: per-root targets
        self.targets = [(0.0, 0.0)] * len(self.exprs) if targets is None else \
            [(float(a), float(b)) for a, b in targets]
        if len(self.targets) != len(self.exprs):
            raise ValueError(f"{len(self.targets)} targets for {len(self.exprs)} expressions")
        self.equalities_only = all(t == (0.0, 0.0) for t in self.targets)
        # -- end inequalities

    def __repr__(self) -> str:
        return f"HC4Contractor({self.name or self.exprs})"

    def contract(self, lo: np.ndarray, hi: np.ndarray):
        """Narrow the boxes in place; empty boxes get ``lo = +inf, hi = -inf``.

        With several equations the tape is their common DAG (shared
        subexpressions evaluated once) and every root is intersected with 0.
        The whole pass is one call of the compiled engine (:func:`cuik.core.kernel.contract`).
        """
        return kernel.contract(kernel.program(self.tape), lo, hi, None if self.equalities_only else self.targets)


class Contradiction:
    """The contractor of an equation without unknowns that is false (``1 = 0``):
    it proves every box empty."""

    def __init__(self, name: str = ""):
        self.name = name
        self.variables = np.array([0], dtype=int)

    def __repr__(self) -> str:
        return f"Contradiction({self.name})"

    def contract(self, lo, hi):
        lo[:, 0] = np.inf
        hi[:, 0] = -np.inf
        return lo, hi
