"""Interval Newton contractors on a square system: Krawczyk and Hansen-Sengupta.

Both contract a box towards the zeros of ``F`` and certify the boxes that hold
exactly one zero (see :class:`cuik.core.store.Contractor` for the batch convention).
A step is one call of the compiled engine (:func:`cuik.core.kernel.newton`); the
operators' numpy form, the tests' reference, is in ``tests/helpers/reference_engine.py``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import kernel
from .expr import derivative, num
from .tape import Tape

#: boxes whose midpoint Jacobian is worse conditioned than this get no Newton step
MAX_CONDITION = 1e14


class Linearization:
    """A system ``F(x) = 0`` of ``m`` equations in ``n`` unknowns as tapes: ``F`` and
    its interval Jacobian ``J = ∂F/∂x`` (only its structurally non-zero entries).

    What interval Newton (:class:`Krawczyk`, square systems) and the X-Taylor polytope
    (:class:`cuik.core.xtaylor.XTaylor`, any ``m``) evaluate: for every ``x`` of a box
    ``X`` and a point ``c`` of it, ``F(x) ∈ F(c) + J(X)·(x - c)`` (the mean-value theorem).

    Parameters
    ----------
    exprs : sequence of expressions (sympy's or :mod:`cuik.core.expr`'s)
        ``F``, ``m`` of them.
    symbols : sequence of symbols (of the same kind)
        The variables, in box order.

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> lin = Linearization([x + y - 1, x - y, x * y], [x, y])     # 3 equations, 2 unknowns
    >>> jl, jh = lin.jacobian(np.array([[0.0, 2.0]]), np.array([[1.0, 3.0]]))
    >>> jl.shape, jl[0, 2].tolist(), jh[0, 2].tolist()              # ∂(xy) = (y, x)
    ((1, 3, 2), [2.0, 0.0], [3.0, 1.0])
    """

    def __init__(self, exprs: Sequence, symbols: Sequence):
        self.m, self.n = len(exprs), len(symbols)
        self.f_tape = Tape(list(exprs), symbols)
        # only the structurally non-zero entries: an equation is differentiated by the
        # unknowns it reads (n·k derivatives for k unknowns an equation, not n²)
        index = {s.name: j for j, s in enumerate(symbols)}
        entries = []
        for i, e in enumerate(exprs):
            for s in sorted((s for s in e.free_symbols if s.name in index), key=lambda s: index[s.name]):
                d = derivative(e, s)
                if d != 0:
                    entries.append((i, index[s.name], d))
        self.rows = np.array([i for i, _, _ in entries], dtype=np.int64)
        self.cols = np.array([j for _, j, _ in entries], dtype=np.int64)
        self.j_tape = Tape([d for _, _, d in entries] or [num(0)], symbols)

    def jacobian(self, lo, hi):
        """The interval Jacobian ``J(X)`` as two arrays ``(B, m, n)`` (exact zeros
        outside the structure)."""
        B = lo.shape[0]
        jl = np.zeros((B, self.m, self.n))
        jh = np.zeros((B, self.m, self.n))
        if len(self.rows):
            L, H = self.j_tape.forward(lo, hi)
            for k, o in enumerate(self.j_tape.outputs):
                jl[:, self.rows[k], self.cols[k]], jh[:, self.rows[k], self.cols[k]] = L[o], H[o]
        return jl, jh

    def values(self, lo, hi):
        """The interval values ``F(X)`` as two arrays ``(B, m)``."""
        L, H = self.f_tape.forward(lo, hi)
        B = lo.shape[0]
        fl = np.empty((B, self.m))
        fh = np.empty((B, self.m))
        for k, o in enumerate(self.f_tape.outputs):
            fl[:, k], fh[:, k] = L[o], H[o]
        return fl, fh


class Krawczyk(Linearization):
    """The interval Krawczyk operator on a square system ``F(x) = 0``.

    For a box ``X`` with midpoint ``m`` and ``C ≈ mid(J(X))⁻¹``::

        K(X) = m - C·F(m) + (I - C·J(X)) · (X - m)

    Every zero of ``F`` in ``X`` lies in ``K(X)``, so ``X ← X ∩ K(X)`` is a
    contraction; and when ``K(X)`` lies in the interior of ``X``, ``X`` holds
    exactly one zero (Krawczyk 1969, Moore 1977), which certifies the box.

    Parameters
    ----------
    exprs : sequence of expressions (sympy's or :mod:`cuik.core.expr`'s)
        ``F``, as many as there are variables.
    symbols : sequence of symbols (of the same kind)
        The variables, in box order.
    """

    #: the compiled step's operator (:func:`cuik.core.kernel.newton`)
    GAUSS_SEIDEL = False

    def __init__(self, exprs: Sequence, symbols: Sequence):
        if len(exprs) != len(symbols):
            raise ValueError(f"Krawczyk needs a square system, got {len(exprs)} equations in {len(symbols)} unknowns")
        super().__init__(exprs, symbols)

    def programs(self):
        """The compiled programs of ``J`` and ``F`` (built once, kept on the tapes): what
        :func:`cuik.core.kernel.newton` and the search take."""
        return kernel.program(self.j_tape), kernel.program(self.f_tape)

    def contract(self, lo, hi):
        """One Newton step on a batch of boxes (:attr:`GAUSS_SEIDEL`: Hansen-Sengupta,
        else Krawczyk), compiled (:func:`cuik.core.kernel.newton`). Only boxes where
        ``J(X)`` and ``F(mid X)`` are finite and ``mid J(X)`` has a condition number
        below :data:`MAX_CONDITION` are stepped; the others are returned as they came.

        Returns
        -------
        lo, hi : arrays ``(B, n)``
            ``X ∩ K(X)`` (empty rows: proved to hold no zero).
        certified : bool array ``(B,)``
            ``K(X) ⊂ int X``: exactly one zero in the box.
        jacobian : pair of arrays ``(B, n, n)``
            ``J(X)`` on the input boxes, for the bisection heuristic.
        """
        j, f = self.programs()
        return kernel.newton(j, self.rows, self.cols, f, self.GAUSS_SEIDEL, MAX_CONDITION, lo, hi)


class HansenSengupta(Krawczyk):
    """Preconditioned interval Gauss-Seidel (the Hansen-Sengupta operator).

    With ``C ≈ mid(J(X))⁻¹``, ``A = C·J(X)``, ``b = -C·F(m)`` and ``y = X - m``,
    every zero satisfies ``A (x - m) ∋ b``; sweeping ``i = 1 … n``::

        y_i ← y_i ∩ (b_i - Σ_{j≠i} A_ij y_j) / A_ii

    (relational division where ``0 ∈ A_ii``) keeps every zero. When every
    quotient lies in the interior of the old ``y_i`` (and ``0 ∉ A_ii``), ``X``
    holds exactly one zero (Hansen & Sengupta 1981; Neumaier 1990, Thm 5.1.8).
    Usually tighter than :class:`Krawczyk`, at the same cost.
    """

    GAUSS_SEIDEL = True


#: the interval Newton operators, by name (``SolverOptions.newton_method``)
NEWTON = {"gauss-seidel": HansenSengupta, "krawczyk": Krawczyk}
