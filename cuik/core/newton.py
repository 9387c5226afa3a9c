"""Interval Newton contractors on a square system: Krawczyk and Hansen-Sengupta.

Both contract a box towards the zeros of ``F`` and certify the boxes that hold
exactly one zero (see :class:`cuik.core.store.Contractor` for the batch convention).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import interval as iv
from . import kernel
from .expr import derivative, num
from .tape import Tape

#: boxes whose midpoint Jacobian is worse conditioned than this get no Newton step
MAX_CONDITION = 1e14


def _point_times_interval(C, xlo, xhi):
    """Element-wise ``c · [x]`` for float arrays ``c`` (exact), rounded outward."""
    with np.errstate(invalid="ignore"):
        a, b = C * xlo, C * xhi
    a = np.where(np.isnan(a), 0.0, a)
    b = np.where(np.isnan(b), 0.0, b)
    return iv.down(np.minimum(a, b)), iv.up(np.maximum(a, b))


def _sum_last(lo, hi):
    """Rigorous sum over the last axis: ``Σ [x_k]`` with one rounding per term."""
    slo, shi = lo[..., 0], hi[..., 0]
    for k in range(1, lo.shape[-1]):
        slo, shi = iv.add(slo, shi, lo[..., k], hi[..., k])
    return slo, shi


def _preconditioned(C, fl, fh, jl, jh):
    """``C·F(m)`` (B, n) and ``C·J(X)`` (B, n, n) for float matrices ``C``, rigorously."""
    cf = _sum_last(*_point_times_interval(C, fl[:, None, :], fh[:, None, :]))
    plo, phi = _point_times_interval(C[:, :, :, None], jl[:, None, :, :], jh[:, None, :, :])
    cj = _sum_last(np.moveaxis(plo, 2, 3), np.moveaxis(phi, 2, 3))  # sum over the middle index
    return cf, cj


def _write_back(lo, hi, idx, nlo, nhi):
    """Copies of the boxes with rows ``idx`` replaced; empty rows get ``[+inf, -inf]``."""
    empty = np.any(~(nlo <= nhi), axis=1)
    nlo[empty] = np.inf
    nhi[empty] = -np.inf
    lo, hi = lo.copy(), hi.copy()
    lo[idx], hi[idx] = nlo, nhi
    return lo, hi, empty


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

    def _programs(self):
        """The compiled programs of ``J`` and ``F`` (None on the numpy path)."""
        j, f = kernel.program(self.j_tape), kernel.program(self.f_tape)
        return None if j is None or f is None else (j, f)

    def compiled_programs(self):
        """The compiled programs of ``J`` and ``F`` whatever the backend (the search
        loop's), or None where a tape has an instruction the engine does not run."""
        j, f = kernel.compiled_program(self.j_tape), kernel.compiled_program(self.f_tape)
        return None if j is None or f is None else (j, f)

    def _prepare(self, lo, hi):
        """What every Newton operator needs: for the boxes where ``J(X)`` and
        ``F(m)`` are finite and ``mid J(X)`` is well conditioned, their indices,
        ``C = mid(J(X))⁻¹``, ``m = mid X``, ``F(m)`` and ``J(X)``; None if no box
        qualifies. ``J(X)`` of every box is kept in ``_last_jacobian``."""
        jl, jh = self.jacobian(lo, hi)
        self._last_jacobian = (jl, jh)
        m = iv.midpoint(lo, hi)
        fl, fh = self.values(m, m)
        finite = (np.isfinite(jl).all(axis=(1, 2)) & np.isfinite(jh).all(axis=(1, 2))
                  & np.isfinite(fl).all(axis=1) & np.isfinite(fh).all(axis=1)
                  & np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1))
        idx = np.nonzero(finite)[0]
        if len(idx) == 0:
            return None
        Jm = 0.5 * (jl[idx] + jh[idx])
        with np.errstate(all="ignore"):
            conds = np.linalg.cond(Jm)
        ok = np.isfinite(conds) & (conds < MAX_CONDITION)
        idx = idx[ok]
        if len(idx) == 0:
            return None
        C = np.linalg.inv(Jm[ok])
        return idx, C, m[idx], fl[idx], fh[idx], jl[idx], jh[idx]

    def contract(self, lo, hi):
        """One Krawczyk step on a batch of boxes.

        Returns
        -------
        lo, hi : arrays ``(B, n)``
            ``X ∩ K(X)`` (empty rows: proved to hold no zero).
        certified : bool array ``(B,)``
            ``K(X) ⊂ int X``: exactly one zero in the box.
        jacobian : pair of arrays ``(B, n, n)``
            ``J(X)`` on the input boxes, for the bisection heuristic.
        """
        B, n = lo.shape
        progs = self._programs()
        if progs is not None:
            return kernel.newton(progs[0], self.rows, self.cols, progs[1], self.GAUSS_SEIDEL,
                                 MAX_CONDITION, lo, hi)
        p = self._prepare(lo, hi)
        certified = np.zeros(B, dtype=bool)
        if p is None:
            return lo, hi, certified, self._last_jacobian
        idx = p[0]
        nlo, nhi, cert = self._step(lo[idx], hi[idx], *p[1:])
        lo, hi, empty = _write_back(lo, hi, idx, nlo, nhi)
        certified[idx] = cert & ~empty
        return lo, hi, certified, self._last_jacobian

    def _step(self, X_lo, X_hi, C, mm, fl, fh, jl, jh):
        """``X ∩ K(X)`` and ``K(X) ⊂ int X`` on the boxes ``_prepare`` kept."""
        n = self.n
        (cflo, cfhi), (cjlo, cjhi) = _preconditioned(C, fl, fh, jl, jh)
        eye = np.eye(n)[None]
        rlo, rhi = iv.sub(eye, eye, cjlo, cjhi)          # I - C·J(X)
        dlo, dhi = iv.sub(X_lo, X_hi, mm, mm)            # X - m
        qlo, qhi = iv.mul(rlo, rhi, dlo[:, None, :], dhi[:, None, :])
        slo, shi = _sum_last(qlo, qhi)                  # (I - CJ)(X - m)
        klo, khi = iv.sub(mm, mm, cflo, cfhi)            # m - C·F(m)
        klo, khi = iv.add(klo, khi, slo, shi)
        ok = np.isfinite(klo).all(axis=1) & np.isfinite(khi).all(axis=1)
        cert = ok & np.all((X_lo < klo) & (khi < X_hi), axis=1)
        nlo, nhi = iv.intersect(X_lo, X_hi, klo, khi)
        return np.where(ok[:, None], nlo, X_lo), np.where(ok[:, None], nhi, X_hi), cert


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

    def _step(self, X_lo, X_hi, C, mm, fl, fh, jl, jh):
        """One Gauss-Seidel sweep over ``y = X - m``; ``contract`` as :meth:`Krawczyk.contract`."""
        n = self.n
        (cflo, cfhi), (alo, ahi) = _preconditioned(C, fl, fh, jl, jh)   # A = C·J(X)
        blo, bhi = -cfhi, -cflo                                   # b = -C·F(m)
        ylo, yhi = iv.sub(X_lo, X_hi, mm, mm)                     # y = X - m
        inside = np.ones(len(X_lo), dtype=bool)
        for i in range(n):
            slo, shi = blo[:, i], bhi[:, i]
            for j in range(n):
                if j != i:
                    tlo, thi = iv.mul(alo[:, i, j], ahi[:, i, j], ylo[:, j], yhi[:, j])
                    slo, shi = iv.sub(slo, shi, tlo, thi)
            diag_lo, diag_hi = alo[:, i, i], ahi[:, i, i]
            regular = (diag_lo > 0) | (diag_hi < 0)
            qlo, qhi = iv.div(slo, shi, diag_lo, diag_hi)
            inside &= regular & (ylo[:, i] < qlo) & (qhi < yhi[:, i])
            nlo, nhi, _, _ = iv.bwd_mul(slo, shi, ylo[:, i], yhi[:, i], diag_lo, diag_hi)
            ylo[:, i], yhi[:, i] = nlo, nhi
        nlo, nhi = iv.add(ylo, yhi, mm, mm)
        nlo, nhi = iv.intersect(X_lo, X_hi, nlo, nhi)
        return nlo, nhi, inside


#: the interval Newton operators, by name (``SolverOptions.newton_method``)
NEWTON = {"gauss-seidel": HansenSengupta, "krawczyk": Krawczyk}


#: a box Newton did not certify is "tight" when every width is at most TIGHT·(1 + |x|);
#: the ε-inflations (δ, η) then tried on it, in order (the compiled loop's
#: ``kernel_ops.TIGHT`` and ``INFLATIONS`` are the same: ``tests/core/test_kernel.py``)
TIGHT = 1e-6
INFLATIONS = ((0.1, 1e-12), (1.0, 1e-10))


def certify_tight(newton: Krawczyk, lo, hi, certified):
    """ε-inflation (Rump) on the tight boxes Newton did not certify, in place.

    A box shaved or narrowed down to the rounding level cannot show
    ``K(X) ⊂ int X``. On an inflated ``X' = m + (1 + δ)(X - m) ± η(1 + |m|) ⊇ X``,
    if Newton proves that ``X'`` holds exactly one zero, that zero lies in
    ``X' ∩ K(X')``, which replaces ``X``: every zero of ``X`` is in ``X'``, so none is
    lost. ``lo, hi`` (B, n) and ``certified`` (B,) are updated in place.

    Examples
    --------
    √2 in a box two ulps wide: too thin for Newton's test, but its inflation passes.

    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> newton = HansenSengupta([x ** 2 - 2], [x])
    >>> r = 2 ** 0.5
    >>> lo, hi = np.array([[np.nextafter(r, 0)]]), np.array([[np.nextafter(r, 2)]])
    >>> bool(newton.contract(lo.copy(), hi.copy())[2][0])
    False
    >>> certified = np.array([False])
    >>> certify_tight(newton, lo, hi, certified)
    >>> bool(certified[0]), bool(lo[0, 0] < r < hi[0, 0]), float(hi[0, 0] - lo[0, 0]) < 1e-12
    (True, True, True)
    """
    with np.errstate(invalid="ignore"):
        scale = 1.0 + np.maximum(np.abs(lo), np.abs(hi))
        todo = ~certified & ~np.any(lo > hi, axis=1) & np.all(hi - lo <= TIGHT * scale, axis=1)
    for delta, eta in INFLATIONS:
        idx = np.nonzero(todo)[0]
        if not len(idx):
            return
        blo, bhi = lo[idx], hi[idx]
        m = iv.midpoint(blo, bhi)
        r = 0.5 * (bhi - blo) * (1.0 + delta) + eta * (1.0 + np.abs(m))
        xlo, xhi = iv.down(np.minimum(blo, m - r)), iv.up(np.maximum(bhi, m + r))
        klo, khi, cert, _ = newton.contract(xlo, xhi)
        ok = idx[cert]
        lo[ok], hi[ok] = klo[cert], khi[cert]
        certified[ok] = True
        todo[ok] = False
