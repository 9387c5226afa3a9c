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

import sys
from pathlib import Path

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


# -- the LP solver ---------------------------------------------------------------------
def _highs_core():
    """scipy's own HiGHS bindings (the solver behind ``linprog(method="highs")``), or None.

    The extension is loaded on its own when it can be (and registered under its name,
    so that a later ``import scipy.optimize`` takes the same module): importing it
    through ``scipy.optimize`` costs 0.4 s of CPU, most of a short solve, for the rest
    of that package."""
    name = "scipy.optimize._highspy._core"
    core = sys.modules.get(name)
    if core is None:
        core = _load_alone(name)
    if core is None:
        try:
            from scipy.optimize._highspy import _core as core
        except ImportError:
            return None
    try:
        core._Highs, core.HighsLp, core.HighsModelStatus, core.HighsStatus  # noqa: B018 (the names used)
    except AttributeError:
        return None
    return core


def _load_alone(name):
    """The extension module ``name`` of scipy loaded from its file without its parent
    packages' ``__init__`` (registered in ``sys.modules``), or None."""
    import importlib.machinery
    import importlib.util

    try:
        import scipy
    except ImportError:
        return None
    folder = Path(scipy.__file__).parent.joinpath(*name.split(".")[1:-1])
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / (name.rsplit(".", 1)[1] + suffix)
        if path.is_file():
            try:
                spec = importlib.util.spec_from_file_location(name, path)
                module = importlib.util.module_from_spec(spec)
                sys.modules[name] = module
                spec.loader.exec_module(module)
                return module
            except Exception:   # any failure: the ordinary import instead
                sys.modules.pop(name, None)
                return None
    return None


class _HighsLP:
    """One polytope ``A_ub z ≤ b_ub, A_eq z = b_eq, zl ≤ z ≤ zu`` in HiGHS, solved for many
    objectives: each solve starts from the last optimal basis (a few simplex pivots,
    not a new solve). Only the duals are used, in the safe bound."""

    def __init__(self, core, A_ub, b_ub, A_eq, b_eq, zl, zu):
        self.core = core
        A = np.vstack([A_ub, A_eq])
        R, m = A.shape
        self.R_ub = len(b_ub)
        lp = core.HighsLp()
        lp.num_col_, lp.num_row_ = m, R
        lp.col_cost_ = np.zeros(m)
        lp.col_lower_, lp.col_upper_ = np.array(zl, dtype=float), np.array(zu, dtype=float)
        lp.row_lower_ = np.concatenate([np.full(self.R_ub, -np.inf), b_eq])
        lp.row_upper_ = np.concatenate([b_ub, b_eq])
        mat = lp.a_matrix_
        mat.format_ = core.MatrixFormat.kRowwise
        nz = A != 0
        mat.start_ = np.concatenate([[0], np.cumsum(nz.sum(axis=1))]).astype(np.int32)
        mat.index_ = np.nonzero(nz)[1].astype(np.int32)
        mat.value_ = A[nz]
        mat.num_col_, mat.num_row_ = m, R
        lp.a_matrix_ = mat
        self.h = h = core._Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")  # small LPs, re-solved from the last basis
        # primal simplex: a new objective leaves the last basis primal feasible
        # (measured on Dietmaier: 0.9 ms an LP instead of 1.6 ms with the dual)
        h.setOptionValue("simplex_strategy", 4)
        # a warning is a model taken all the same (tiny entries, such as the 5e-324 of an
        # outward-rounded zero, dropped: the LP is only a source of multipliers)
        self.ok = h.passModel(lp) in (core.HighsStatus.kOk, core.HighsStatus.kWarning)
        self.cost = np.zeros(m)

    def set_bounds(self, k, lo, hi):
        self.h.changeColBounds(int(k), float(lo), float(hi))

    def solve(self, c):
        """``("optimal", λ)``, ``("infeasible", None)`` or ``("failed", None)``; ``λ`` the
        multipliers of the rows (``≥ 0`` on the inequalities) for ``c + Aᵀλ ≥``-bounds;
        the LP's (float) optimum in ``self.value``, its primal point in ``self.x``."""
        h, core = self.h, self.core
        changed = np.nonzero(c != self.cost)[0]
        for k in changed:
            h.changeColCost(int(k), float(c[k]))
        self.cost = c.copy()
        if not self.ok or h.run() != core.HighsStatus.kOk:
            return "failed", None
        status = h.getModelStatus()
        if status == core.HighsModelStatus.kInfeasible:
            return "infeasible", None
        if status != core.HighsModelStatus.kOptimal:
            return "failed", None
        solution = h.getSolution()
        y = -np.asarray(solution.row_dual, dtype=float)
        y[:self.R_ub] = np.maximum(y[:self.R_ub], 0.0)
        self.value = h.getInfo().objective_function_value
        self.x = np.asarray(solution.col_value, dtype=float)
        return "optimal", y


class _LinprogLP:
    """The same as :class:`_HighsLP` through ``scipy.optimize.linprog`` (a new solve each time)."""

    def __init__(self, A_ub, b_ub, A_eq, b_eq, zl, zu):
        self.A_ub, self.b_ub = A_ub, b_ub
        self.A_eq, self.b_eq = (A_eq, b_eq) if len(b_eq) else (None, None)
        self.bounds = np.column_stack([zl, zu])

    def set_bounds(self, k, lo, hi):
        self.bounds[k] = lo, hi

    def solve(self, c):
        from scipy.optimize import linprog  # imported when an LP is first needed

        res = linprog(c, A_ub=self.A_ub, b_ub=self.b_ub, A_eq=self.A_eq, b_eq=self.b_eq,
                      bounds=self.bounds, method="highs")
        if res.status == 2:
            return "infeasible", None
        if res.status != 0 or res.ineqlin is None:
            return "failed", None
        lam = np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)
        self.value, self.x = res.fun, np.asarray(res.x, dtype=float)
        if self.A_eq is not None:
            lam = np.concatenate([lam, -np.asarray(res.eqlin.marginals, dtype=float)])
        return "optimal", lam


def _lp(A_ub, b_ub, A_eq, b_eq, zl, zu, backend="highs"):
    core = _highs_core() if backend == "highs" else None
    if core is not None:
        lp = _HighsLP(core, A_ub, b_ub, A_eq, b_eq, zl, zu)
        if lp.ok:
            return lp
    return _LinprogLP(A_ub, b_ub, A_eq, b_eq, zl, zu)
