"""Rigorous bounds from linear programs: interval sums and the Neumaier–Shcherbina bound.

An LP solver computes in floats, so its optimum is never used as a bound. Its dual
multipliers ``λ`` are: for *any* ``λ`` (``λ_k ≥ 0`` on the inequality rows, any sign
on the equality rows) and every ``z`` of a box ``Z = [zl, zu]`` that satisfies the real
rows ``h_k·z ≤ b_k`` (or ``= b_k``), with the rows known only inside intervals
``[h_k]``, ``[b_k]``::

    cᵀz ≥ cᵀz + Σ_k λ_k (h_k·z - b_k) = rᵀz - λᵀb ≥ Σ_j lo([r_j]·[zl_j, zu_j]) - hi(Σ_k λ_k [b_k]),

    [r] = c + Σ_k λ_k [h_k]

(Neumaier and Shcherbina 2004, "Safe bounds in linear and mixed-integer linear
programming", Math. Programming A 99), each operation rounded outward. That is
:func:`lower_bound`; :func:`dual_residual` computes ``[r]``, dense or sparse. The
X-Taylor contractor (:mod:`cuik.core.xtaylor`), the quadratic relaxation
(:mod:`cuik.core.quadratic_relaxation`) and the SLAM bound tightening (``slam``) all
take their bounds here.

The sums are bounded a priori: any order of floating-point summation of ``m`` terms
errs by at most ``γ_{m-1} Σ|x_j|`` with ``γ_k = k u / (1 - k u)`` (Higham, *Accuracy
and Stability of Numerical Algorithms*, 4.2); the margin taken is
``2 (m + 1) u Σ|x_j|``, which also covers the rounding of ``Σ|x_j|`` itself, then one
ulp outward (:func:`sum_down`, :func:`sum_up`, :func:`interval_sum`, :func:`dot_up`).
Three numpy calls whatever ``m``, on any axis.

Examples
--------
``min x + y`` over ``x + y ≥ 1`` (the row ``-x - y ≤ -1``) on ``[0, 2]²``: the
multiplier ``λ = 1`` proves the bound 1.

>>> c = np.array([1.0, 1.0])
>>> H = np.array([[-1.0, -1.0]]); b = np.array([-1.0])
>>> r_lo, r_hi = dual_residual(c, np.array([1.0]), H, H)
>>> bound = lower_bound(r_lo, r_hi, np.zeros(2), np.full(2, 2.0), np.array([1.0]), b, b)
>>> bool(1.0 - 1e-12 < bound <= 1.0)     # 1, less the sums' a-priori margins
True
"""

from __future__ import annotations

import numpy as np

from . import interval as iv

#: the unit roundoff of binary64
UNIT_ROUNDOFF = 2.0 ** -53


def sum_down(x, axis=-1):
    """A lower bound of the exact sum of the floats ``x`` along ``axis`` (``-inf`` where
    it is not finite).

    Examples
    --------
    >>> float(sum_down([0.1, 0.2, 0.3])) <= 0.6 <= float(sum_up([0.1, 0.2, 0.3]))
    True
    """
    x = np.asarray(x, dtype=float)
    m = x.shape[axis]
    with iv.quiet():
        s = np.sum(x, axis=axis)
        a = np.sum(np.abs(x), axis=axis)
        out = iv.down(s - iv.up(a * (2.0 * (m + 1) * UNIT_ROUNDOFF)))
    return np.where(np.isfinite(out), out, -np.inf)


def sum_up(x, axis=-1):
    """An upper bound of the exact sum (the mirror of :func:`sum_down`; ``+inf`` where not finite)."""
    return -sum_down(-np.asarray(x, dtype=float), axis=axis)


def interval_sum(lo, hi, axis=-1):
    """``Σ [lo_j, hi_j]`` along ``axis``, enclosed: ``[sum_down(lo), sum_up(hi)]``.

    Examples
    --------
    >>> lo, hi = interval_sum(np.array([1.0, 2.0]), np.array([1.5, 2.5]))
    >>> bool(lo <= 3.0 and 4.0 <= hi)
    True
    """
    return sum_down(lo, axis=axis), sum_up(hi, axis=axis)


def dot_up(a, y) -> float:
    """An upper bound of ``Σ_j a_j y_j`` for float vectors (each product rounded up)."""
    with iv.quiet():
        return float(sum_up(iv.up(np.asarray(a, dtype=float) * np.asarray(y, dtype=float))))


def dual_residual(c, lam, H_lo, H_hi):
    """``[r] = c + Hᵀλ`` for float ``c``, ``λ`` and an interval matrix ``[H_lo, H_hi]``
    (rows by constraints; dense arrays, or scipy sparse matrices of one pattern), enclosed.

    Rows with ``λ_k = 0`` are skipped. Returns ``(r_lo, r_hi)``, dense.
    """
    c = np.asarray(c, dtype=float)
    lam = np.asarray(lam, dtype=float)
    keep = np.flatnonzero(lam)
    lam = lam[keep]
    if hasattr(H_lo, "tocsc"):   # sparse: the products of the nonzeros, column by column
        Hl, Hh = H_lo[keep].tocsc(), H_hi[keep].tocsc()
        rows = Hl.indices
        plo, phi = iv.mul(Hl.data, Hh.data, lam[rows], lam[rows])
        counts = np.diff(Hl.indptr)
        n = Hl.shape[1]
        width = int(counts.max(initial=0)) + 1
        slo, shi = np.zeros((n, width)), np.zeros((n, width))
        slo[:, 0], shi[:, 0] = c, c
        if len(rows):
            col = np.repeat(np.arange(n), counts)
            pos = 1 + np.arange(len(rows)) - np.repeat(Hl.indptr[:-1], counts)
            slo[col, pos], shi[col, pos] = plo, phi
        return interval_sum(slo, shi, axis=1)
    H_lo, H_hi = np.asarray(H_lo, dtype=float)[keep], np.asarray(H_hi, dtype=float)[keep]
    plo, phi = iv.mul(lam[:, None], lam[:, None], H_lo, H_hi)
    return interval_sum(np.vstack([c[None], plo]), np.vstack([c[None], phi]), axis=0)


#: the smallest positive float (a subnormal): each product that underflows errs by less
SMALLEST = 2.0 ** -1074


def point_residual(c, lam, A):
    """``[r] = c + Aᵀλ`` for a *float* matrix ``A`` (rows by constraints), enclosed: one
    matrix-vector product and its a-priori bound instead of :func:`dual_residual`'s
    interval products.

    Whatever the order of the sums (BLAS, FMA), the computed ``r̃`` errs by at most
    ``γ_{m+1} (|c| + |A|ᵀ|λ|)`` plus ``m+1`` underflows of at most :data:`SMALLEST`
    each (Higham 3.1, 3.5); the margin taken is twice that, so that the float
    evaluation of ``|c| + |A|ᵀ|λ|`` itself is covered, then one ulp outward.

    Examples
    --------
    >>> A = np.array([[0.1, 0.2], [0.3, -0.7]])
    >>> r_lo, r_hi = point_residual(np.array([1.0, 0.0]), np.array([0.5, 2.0]), A)
    >>> bool(np.all(r_lo <= [1.65, -1.3]) and np.all([1.65, -1.3] <= r_hi))
    True
    """
    c = np.asarray(c, dtype=float)
    lam = np.asarray(lam, dtype=float)
    A = np.asarray(A, dtype=float)
    m = A.shape[0]
    with iv.quiet():
        r = c + A.T @ lam
        mag = np.abs(c) + np.abs(A).T @ np.abs(lam)
        err = iv.up(iv.up(mag * (2.0 * (m + 2) * UNIT_ROUNDOFF)) + 2.0 * (m + 2) * SMALLEST)
        r_lo, r_hi = iv.down(r - err), iv.up(r + err)
    bad = ~(np.isfinite(r_lo) & np.isfinite(r_hi))
    return np.where(bad, -np.inf, r_lo), np.where(bad, np.inf, r_hi)


def lower_bound(r_lo, r_hi, zl, zu, lam, b_lo, b_hi) -> float:
    """The Neumaier–Shcherbina bound ``Σ_j lo([r_j]·[zl_j, zu_j]) - hi(Σ_k λ_k [b_k])``.

    Parameters
    ----------
    r_lo, r_hi : arrays (n,)
        ``[r] = c + Hᵀλ`` (:func:`dual_residual`).
    zl, zu : arrays (n,)
        The box of the LP's columns.
    lam : array (m,)
        The multipliers (``≥ 0`` on inequality rows; the caller clips them).
    b_lo, b_hi : arrays (m,)
        The right-hand sides, as intervals.

    Returns
    -------
    float
        A rigorous lower bound of ``cᵀz`` over the real rows in the box (``-inf`` where
        the bound is not finite or not a number).
    """
    lam = np.asarray(lam, dtype=float)
    keep = np.flatnonzero(lam)
    with iv.quiet():
        t_lo, _ = iv.mul(np.asarray(r_lo, dtype=float), np.asarray(r_hi, dtype=float),
                         np.asarray(zl, dtype=float), np.asarray(zu, dtype=float))
        # a column with r = [0, 0] adds nothing, whatever its range (0·inf is no bound)
        t_lo = np.where((np.asarray(r_lo) == 0) & (np.asarray(r_hi) == 0), 0.0, t_lo)
        _, q_hi = iv.mul(lam[keep], lam[keep], np.asarray(b_lo, dtype=float)[keep],
                         np.asarray(b_hi, dtype=float)[keep])
        bound = float(iv.down(sum_down(t_lo) - sum_up(q_hi)))
    return bound if bound == bound else -np.inf
