"""The linear relaxation of a quadratic system (Cuik's), its hull by LPs with safe bounds.

A system whose every equation is a polynomial of degree at most 2 is *linear* in its
monomials: the unknowns ``x_i``, the squares ``s_i = x_i²`` and the products
``p_ij = x_i x_j`` that occur. With ``z = (x, s, p)`` each equation reads::

    Σ_k a_k z_k + d = 0

exactly (the coefficients are the exact rationals of the model, each enclosed in an
interval of floats). On a box ``X`` every monomial is then bounded by linear
inequalities valid for every ``x ∈ X`` (Porta, Ros, Thomas 2009, "A linear
relaxation technique for the position analysis of multiloop linkages", IEEE T-RO).

A square ``q = L²`` of an affine form ``L(x)`` (a variable, ``s = x²``, or any
``(Σ_j c_j x_j + c_0)²`` written in an equation: of at least three unknowns by
default, see ``squares``) whose range on ``X`` is ``[l, u]``: since ``(L - l)(L - u) ≤ 0`` and
``(L - t)² ≥ 0``::

    q ≤ (l + u) L - l u                  (the secant)
    q ≥ 2 t L - t²                       (tangents at t = l, u and (l + u)/2)

where ``q`` and ``L`` are written in ``z`` (``q`` is ``L²`` expanded, a linear form
of the monomials). A product ``p = x y`` on ``[xl, xu] × [yl, yu]`` gets the four
McCormick inequalities, from ``(x - xl)(y - yl) ≥ 0`` and its three companions::

    p ≥ yl x + xl y - xl yl              p ≥ yu x + xu y - xu yu
    p ≤ yl x + xu y - xu yl              p ≤ yu x + xl y - xl yu

Minimising and maximising each unknown over the polytope (2n LPs, HiGHS through
scipy) contracts the box; an infeasible polytope proves it empty.

Rigour. Each row is an identity of real numbers (the exact coefficients of the
model, the exact float bounds of the box), so the row a solution satisfies is a
real one; the computer holds an *interval* row ``[h]·z ≤ [b]`` that encloses it,
computed in outward-rounded interval arithmetic (:mod:`cuik.core.interval`). The LP
solves the midpoint rows in floats and its answer is never trusted: only its dual
multipliers ``λ`` (``λ ≥ 0`` on the inequalities, any sign on the equations) are
used, in the bound of Neumaier and Shcherbina (2004), valid for *any* such
``λ``: for every ``z`` of the box ``Z`` that satisfies the real rows::

    cᵀz ≥ min_{z ∈ Z} (c + [H]ᵀλ)ᵀ z - hi(λᵀ[b])

evaluated in interval arithmetic, every sum rounded outward. When the LP says the
polytope is empty, the elastic LP ``min t: H z - t ≤ b`` gives multipliers whose
bound ``t ≥ τ > 0`` proves it (else nothing is concluded). So no solution of the box
is ever lost, whatever the LP solver returns.

In the solver: ``SolverOptions(relax=True)``, ``cuik solve --relax`` (the search's Python
stage, after the compiled contraction). ``benchmarks/bench_relax.py`` measures it on IBEX's
Dietmaier, which it solves (docs/engine.md).

Examples
--------
The unit circle cut by the line ``x = y``: the relaxation alone takes the box
``[-2, 2]²`` down to the hull of the two roots ``±(1/√2, 1/√2)`` (after a few
rounds, each on the box the last one left)::

>>> from cuik.core.store import ConstraintStore
>>> store = ConstraintStore()
>>> x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
>>> store.add_equation(x**2 + y**2 - 1)
>>> store.add_equation(x - y)
>>> relax = QuadraticRelaxation.from_store(store, rounds=20)
>>> lo, hi = relax.contract(np.array([[-2.0, -2.0]]), np.array([[2.0, 2.0]]))
>>> bool(np.all(lo <= -0.5**0.5) and np.all(hi >= 0.5**0.5) and np.all(hi < 0.75))
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import sympy as sp

from . import interval as iv
from .expr import to_sympy
from .safe_lp import _lp, dual_residual, lower_bound, sum_down, sum_up
from .tape import enclose_number

#: a bound moves only when it gains more than this fraction of the width
MIN_GAIN = 1e-3
#: another round of LPs on the narrowed box while a round narrows some unknown by
#: more than this fraction of its width
ROUND_GAIN = 0.1


class NotQuadratic(ValueError):
    """A constraint of the store is not a polynomial of degree at most 2."""


# -- the symbolic part: monomials, equations, squared affine forms --------------------
@dataclass
class _Linear:
    """An interval linear form ``[lo, hi]·z + [c_lo, c_hi]`` over the LP columns."""

    lo: np.ndarray
    hi: np.ndarray
    c_lo: float
    c_hi: float


def _enclose(value) -> tuple[float, float]:
    """An interval of floats around the exact coefficient ``value``."""
    return enclose_number(sp.sympify(value))


def _exact(expr):
    """``expr`` with every float constant replaced by the rational it is exactly (sympy
    would expand products of floats in rounded arithmetic)."""
    expr = sp.sympify(expr)
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: sp.Rational(f) for f in floats}) if floats else expr


def _poly(expr, symbols):
    """``expr`` as a sympy ``Poly`` over the rationals, or NotQuadratic."""
    try:
        poly = sp.Poly(sp.expand(_exact(expr)), *symbols)
    except (sp.PolynomialError, sp.GeneratorsError) as exc:
        raise NotQuadratic(f"not a polynomial: {expr}") from exc
    if poly.total_degree() > 2:
        raise NotQuadratic(f"degree {poly.total_degree()} > 2: {expr}")
    if not (poly.domain.is_QQ or poly.domain.is_ZZ):
        # floats or symbolic constants: each coefficient is still an exact real number
        if any(not sp.sympify(c).is_number for c in poly.coeffs()):
            raise NotQuadratic(f"coefficients not numbers: {expr}")
    return poly


def _squared_forms(expr, symbols, least=2):
    """The affine forms ``L`` of at least ``least`` (≥ 2) unknowns written squared in
    ``expr`` (terms ``c·L²``): each a Poly of degree 1."""
    out = []
    sset = set(symbols)
    for term in sp.Add.make_args(expr):
        for factor in sp.Mul.make_args(term):
            if isinstance(factor, sp.Pow) and factor.exp == 2:
                base = factor.base
                if len(base.free_symbols & sset) >= max(least, 2):
                    try:
                        p = sp.Poly(base, *symbols)
                    except sp.PolynomialError:
                        continue
                    if p.total_degree() == 1:
                        out.append(p)
    return out


class QuadraticRelaxation:
    """Cuik's linear relaxation of a system of quadratic equations, as a contractor.

    The LP columns are the unknowns, then the squares and products that occur in the
    constraints (or in the expansion of a squared affine form). Build it with
    :meth:`from_store`; :meth:`contract` works on batches of boxes like
    :class:`cuik.core.xtaylor.XTaylor`.

    Parameters
    ----------
    equations : list of sympy expressions
        The equations ``f = 0`` (polynomials of degree at most 2 in ``symbols``).
    symbols : list of sympy symbols
        The unknowns, in the order of the box columns.
    inequalities : list of sympy expressions, optional
        Constraints ``g ≤ 0``, quadratic too: each one more row of the polytope.
    squares : bool or int
        Also relax each squared affine form of two or more unknowns (of at least
        ``squares`` unknowns, for an int) written in an equation (``(x_1 - x_2)²``):
        secant and tangents on its own range, much tighter than the McCormick
        inequalities of its expanded products. False: off. Default 3: on Dietmaier
        the forms of two unknowns (``(x_i - x_j)²``) cost more LP time than they
        save boxes (measured: forms of 3 or more, 8,259 boxes in 168 s; all forms,
        7,731 in 184 s; none, 9,181 in 166 s).
    rounds : int
        LP rounds on a box, at most, while a round narrows some unknown by more than
        :data:`ROUND_GAIN` of its width (each round relaxes on the box the last left).
    min_width, max_width : float
        A box whose widest unknown is narrower than ``min_width``, or wider than
        ``max_width``, is left as it is (bisection is then cheaper than the LPs).
    backend : {"highs", "linprog"}
        ``highs``: scipy's HiGHS bindings, one model a box re-solved from its last
        basis for each objective (falls back to ``linprog`` where scipy lacks them);
        ``linprog``: :func:`scipy.optimize.linprog`, a new solve each time. Either
        way only the duals are used, so the choice changes speed, not soundness.

    Raises
    ------
    NotQuadratic
        If a constraint is not a polynomial of degree at most 2.

    Attributes
    ----------
    lps : int
        LPs solved over the contractor's life.
    emptied : int
        Boxes proved empty by an infeasible polytope.
    """

    def __init__(self, equations, symbols, inequalities=(), *, squares: bool | int = 3,
                 rounds: int = 1, min_width: float = 0.0, max_width: float = np.inf,
                 backend: str = "highs"):
        self.symbols = list(symbols)
        self.n = n = len(self.symbols)
        self.variables = np.arange(n)
        self.rounds, self.min_width, self.max_width = int(rounds), float(min_width), float(max_width)
        self.backend = backend
        self.lps = 0
        self.emptied = 0
        polys_eq = [_poly(e, self.symbols) for e in equations]
        polys_le = [_poly(g, self.symbols) for g in inequalities]
        forms = []
        if squares:
            seen = set()
            for e in equations:
                for form in _squared_forms(_exact(e), self.symbols, int(squares)):
                    key = tuple(sorted(form.as_dict().items()))
                    neg = tuple(sorted((k, -v) for k, v in form.as_dict().items()))
                    if key not in seen and neg not in seen:
                        seen.add(key)
                        forms.append(form)
        # the columns: the unknowns, then every degree-2 monomial met
        monomials: dict[tuple, int] = {}

        def column(monom):
            degree = sum(monom)
            if degree == 1:
                return monom.index(1)
            if monom not in monomials:
                monomials[monom] = n + len(monomials)
            return monomials[monom]

        for p in polys_eq + polys_le + [f ** 2 for f in forms]:
            for monom in p.monoms():
                if sum(monom) >= 1:
                    column(monom)
        self.m = m = n + len(monomials)
        # squares and products of the columns
        sq_var, sq_col, pr_i, pr_j, pr_col = [], [], [], [], []
        for monom, col in monomials.items():
            idx = [i for i, k in enumerate(monom) for _ in range(k)]
            if idx[0] == idx[1]:
                sq_var.append(idx[0])
                sq_col.append(col)
            else:
                pr_i.append(idx[0])
                pr_j.append(idx[1])
                pr_col.append(col)
        self.sq_var, self.sq_col = np.array(sq_var, dtype=int), np.array(sq_col, dtype=int)
        self.pr_i, self.pr_j = np.array(pr_i, dtype=int), np.array(pr_j, dtype=int)
        self.pr_col = np.array(pr_col, dtype=int)

        def linear(p) -> _Linear:
            lo, hi = np.zeros(m), np.zeros(m)
            c_lo = c_hi = 0.0
            for monom, coeff in p.terms():
                a, b = _enclose(coeff)
                if sum(monom) == 0:
                    c_lo, c_hi = a, b
                else:
                    k = column(monom)
                    lo[k], hi[k] = a, b
            return _Linear(lo, hi, c_lo, c_hi)

        # the equations f = 0 as rows [H] z = -[d]; the inequalities as [H] z ≤ -[d]
        eqs = [linear(p) for p in polys_eq]
        les = [linear(p) for p in polys_le]
        self.eq_lo = np.array([e.lo for e in eqs]).reshape(len(eqs), m)
        self.eq_hi = np.array([e.hi for e in eqs]).reshape(len(eqs), m)
        self.eq_blo = np.array([-e.c_hi for e in eqs], dtype=float)
        self.eq_bhi = np.array([-e.c_lo for e in eqs], dtype=float)
        self.le_lo = np.array([e.lo for e in les]).reshape(len(les), m)
        self.le_hi = np.array([e.hi for e in les]).reshape(len(les), m)
        self.le_blo = np.array([-e.c_hi for e in les], dtype=float)
        self.le_bhi = np.array([-e.c_lo for e in les], dtype=float)
        # the squared forms: L (over the unknowns' columns) and Q = L² expanded
        Ls = [linear(f) for f in forms]
        Qs = [linear(f ** 2) for f in forms]
        S = len(forms)
        self.L_lo = np.array([f.lo for f in Ls]).reshape(S, m)
        self.L_hi = np.array([f.hi for f in Ls]).reshape(S, m)
        self.L_clo = np.array([f.c_lo for f in Ls], dtype=float)
        self.L_chi = np.array([f.c_hi for f in Ls], dtype=float)
        self.Q_lo = np.array([f.lo for f in Qs]).reshape(S, m)
        self.Q_hi = np.array([f.hi for f in Qs]).reshape(S, m)
        self.Q_clo = np.array([f.c_lo for f in Qs], dtype=float)
        self.Q_chi = np.array([f.c_hi for f in Qs], dtype=float)
        self.forms = S

    @classmethod
    def from_store(cls, store, **options) -> "QuadraticRelaxation | None":
        """The relaxation of the store's constraints, or None when one of them is not a
        polynomial of degree at most 2 (or the store has no equation)."""
        symbols, crossed = store.symbols, (lambda e: e)
        if getattr(store, "native", False):  # the engine's own expressions: the relaxation reads sympy's
            names = {v.name: sp.Symbol(v.name, real=True) for v in store.variables}
            symbols, crossed = list(names.values()), (lambda e: to_sympy(e, names))
        eqs = [crossed(e.expr) for e in store.equations if e.relation == "="]
        les = [crossed(e.expr) for e in store.equations if e.relation == "<="]
        if not eqs:
            return None
        try:
            return cls(eqs, symbols, les, **options)
        except NotQuadratic:
            return None

    # -- the polytope of a box ---------------------------------------------------------
    def _columns_box(self, lo, hi):
        """The box ``Z`` of the LP columns: the unknowns' ranges, the squares' and
        products' interval enclosures."""
        zl, zu = np.empty(self.m), np.empty(self.m)
        zl[:self.n], zu[:self.n] = lo, hi
        if len(self.sq_col):
            a, b = iv.sqr(lo[self.sq_var], hi[self.sq_var])
            zl[self.sq_col], zu[self.sq_col] = a, b
        if len(self.pr_col):
            a, b = iv.mul(lo[self.pr_i], hi[self.pr_i], lo[self.pr_j], hi[self.pr_j])
            zl[self.pr_col], zu[self.pr_col] = a, b
        return zl, zu

    def rows(self, lo, hi):
        """The interval inequalities ``[H] z ≤ [b]`` of the box ``[lo, hi]`` (one box, shape (n,)).

        Returns
        -------
        H_lo, H_hi : arrays (R, m)
        b_lo, b_hi : arrays (R,)
            Every row encloses a real inequality that every solution of the box meets.
        zl, zu : arrays (m,)
            The box of the LP columns.
        """
        m = self.m
        zl, zu = self._columns_box(lo, hi)
        Hl, Hh, bl, bh = [self.le_lo], [self.le_hi], [self.le_blo], [self.le_bhi]
        # squares of the unknowns: L = x_i, q = s_i
        k = len(self.sq_col)
        if k:
            r = np.arange(k)
            Llo, Lhi = np.zeros((k, m)), np.zeros((k, m))
            Llo[r, self.sq_var] = Lhi[r, self.sq_var] = 1.0
            Qlo, Qhi = np.zeros((k, m)), np.zeros((k, m))
            Qlo[r, self.sq_col] = Qhi[r, self.sq_col] = 1.0
            zero = np.zeros(k)
            self._square_rows(Llo, Lhi, zero, zero, Qlo, Qhi, zero, zero,
                              lo[self.sq_var], hi[self.sq_var], Hl, Hh, bl, bh)
        # the squared affine forms of the equations, on their ranges over the box
        if self.forms:
            plo, phi = iv.mul(self.L_lo, self.L_hi, zl[None], zu[None])
            plo = np.where(self.L_lo == 0, 0.0, plo)  # 0·z = 0 (no NaN from 0·inf)
            phi = np.where(self.L_hi == 0, 0.0, phi)
            rl = iv.down(sum_down(plo, axis=1) + self.L_clo)
            ru = iv.up(sum_up(phi, axis=1) + self.L_chi)
            self._square_rows(self.L_lo, self.L_hi, self.L_clo, self.L_chi, self.Q_lo, self.Q_hi,
                              self.Q_clo, self.Q_chi, rl, ru, Hl, Hh, bl, bh)
        # McCormick on the products x y
        k = len(self.pr_col)
        if k:
            i, j, c = self.pr_i, self.pr_j, self.pr_col
            xl, xu, yl, yu = lo[i], hi[i], lo[j], hi[j]
            r = np.arange(k)
            # (sign of p, coefficient of x, coefficient of y, the constant product a·b of the rhs, its sign)
            for sp_, cx, cy, a, b, sgn in ((-1.0, yl, xl, xl, yl, 1.0), (-1.0, yu, xu, xu, yu, 1.0),
                                           (1.0, -yl, -xu, xu, yl, -1.0), (1.0, -yu, -xl, xl, yu, -1.0)):
                H = np.zeros((k, m))
                H[r, c] = sp_
                H[r, i] += cx
                H[r, j] += cy
                plo, phi = iv.mul(a, a, b, b)
                Hl.append(H)
                Hh.append(H)
                if sgn > 0:
                    bl.append(plo)
                    bh.append(phi)
                else:
                    bl.append(-phi)
                    bh.append(-plo)
        return (np.concatenate(Hl), np.concatenate(Hh), np.concatenate(bl), np.concatenate(bh), zl, zu)

    @staticmethod
    def _square_rows(Llo, Lhi, Lclo, Lchi, Qlo, Qhi, Qclo, Qchi, lo, hi, Hl, Hh, bl, bh):
        """Secant and tangent rows of ``q = L²`` with ``L`` on ``[lo, hi]`` (one per form):

        secant ``(Q - σ L)·z ≤ σ L_0 - Q_0 - lo hi`` with ``σ = lo + hi``; tangent at ``t``
        ``(2t L - Q)·z ≤ Q_0 - 2t L_0 + t²`` (``L = L·z + L_0``, ``Q = Q·z + Q_0``)."""
        ok = np.isfinite(lo) & np.isfinite(hi) & (lo <= hi)
        if not ok.all():
            Llo, Lhi, Lclo, Lchi = Llo[ok], Lhi[ok], Lclo[ok], Lchi[ok]
            Qlo, Qhi, Qclo, Qchi, lo, hi = Qlo[ok], Qhi[ok], Qclo[ok], Qchi[ok], lo[ok], hi[ok]
        if not len(lo):
            return
        s_lo, s_hi = iv.add(lo, lo, hi, hi)
        p_lo, p_hi = iv.mul(lo, lo, hi, hi)
        # secant
        a_lo, a_hi = iv.mul(s_lo[:, None], s_hi[:, None], Llo, Lhi)
        h_lo, h_hi = iv.sub(Qlo, Qhi, a_lo, a_hi)
        c_lo, c_hi = iv.mul(s_lo, s_hi, Lclo, Lchi)
        c_lo, c_hi = iv.sub(c_lo, c_hi, Qclo, Qchi)
        c_lo, c_hi = iv.sub(c_lo, c_hi, p_lo, p_hi)
        Hl.append(h_lo)
        Hh.append(h_hi)
        bl.append(c_lo)
        bh.append(c_hi)
        # tangents
        for t in (lo, hi, 0.5 * lo + 0.5 * hi):
            t2 = 2.0 * t  # exact (finite, far from overflow: the box is finite)
            a_lo, a_hi = iv.mul(t2[:, None], t2[:, None], Llo, Lhi)
            h_lo, h_hi = iv.sub(a_lo, a_hi, Qlo, Qhi)
            c_lo, c_hi = iv.mul(t2, t2, Lclo, Lchi)
            c_lo, c_hi = iv.sub(Qclo, Qchi, c_lo, c_hi)
            q_lo, q_hi = iv.mul(t, t, t, t)
            c_lo, c_hi = iv.add(c_lo, c_hi, q_lo, q_hi)
            Hl.append(h_lo)
            Hh.append(h_hi)
            bl.append(c_lo)
            bh.append(c_hi)

    # -- the safe bound ----------------------------------------------------------------
    @staticmethod
    def safe_min(c, lam, H_lo, H_hi, b_lo, b_hi, zl, zu) -> float:
        """A rigorous lower bound of ``cᵀz`` over ``{z ∈ Z : h_k·z ≤ b_k (λ_k ≥ 0 rows),
        h_k·z = b_k (the others)}``, the real rows inside ``[H], [b]``, from any ``λ``
        (each row's multiplier; the caller clips the inequalities' to ``≥ 0``): the
        Neumaier–Shcherbina bound (:mod:`cuik.core.safe_lp`)::

            Σ_j lo([r_j]·[zl_j, zu_j]) - hi(Σ_k λ_k [b_k]),   [r] = c + Σ_k λ_k [h_k]
        """
        r_lo, r_hi = dual_residual(c, lam, H_lo, H_hi)
        return lower_bound(r_lo, r_hi, zl, zu, lam, b_lo, b_hi)

    # -- contraction -------------------------------------------------------------------
    def contract(self, lo: np.ndarray, hi: np.ndarray,
                 deadline: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Contract every finite box of the batch ``(B, n)`` (in place); a box whose
        polytope is proved empty gets ``lo > hi``.

        Past ``deadline`` (a :func:`time.perf_counter` time, checked between LPs) the
        boxes left are returned as they are: the LP only narrows, so stopping early is
        sound.
        """
        with iv.quiet():
            for b in range(lo.shape[0]):
                if not (np.all(np.isfinite(lo[b])) and np.all(np.isfinite(hi[b]))) or np.any(lo[b] > hi[b]):
                    continue
                for _ in range(max(self.rounds, 1)):
                    w0 = hi[b] - lo[b]
                    if not self.min_width < np.max(w0) <= self.max_width:
                        break
                    state = self._box(lo, hi, b, deadline)
                    if state != "narrowed":
                        break
                    if not np.any(hi[b] - lo[b] < (1 - ROUND_GAIN) * w0):
                        break
        return lo, hi

    def _box(self, lo, hi, b, deadline) -> str:
        """One round of 2n LPs on box ``b``: "empty", "stopped", "narrowed" or "same"."""
        n, m = self.n, self.m
        H_lo, H_hi, b_lo, b_hi, zl, zu = self.rows(lo[b], hi[b])
        E_lo, E_hi, e_lo, e_hi = self.eq_lo, self.eq_hi, self.eq_blo, self.eq_bhi
        if not (np.all(np.isfinite(H_lo)) and np.all(np.isfinite(H_hi)) and np.all(np.isfinite(b_hi))
                and np.all(np.isfinite(zl)) and np.all(np.isfinite(zu))):
            return "same"
        # the LP: the rows' midpoints, the right-hand sides' upper bounds (any floats would do)
        A_ub, b_ub = 0.5 * H_lo + 0.5 * H_hi, b_hi
        A_eq, b_eq = 0.5 * E_lo + 0.5 * E_hi, 0.5 * e_lo + 0.5 * e_hi
        R = len(b_ub)
        all_lo, all_hi = np.vstack([H_lo, E_lo]), np.vstack([H_hi, E_hi])
        all_blo, all_bhi = np.concatenate([b_lo, e_lo]), np.concatenate([b_hi, e_hi])
        lp = _lp(A_ub, b_ub, A_eq, b_eq, zl, zu, self.backend)
        narrowed = False
        for k in range(n):
            for sign in (1.0, -1.0):
                w = hi[b, k] - lo[b, k]
                if not w > 0:
                    break
                if deadline is not None and time.perf_counter() >= deadline:
                    return "stopped"
                c = np.zeros(m)
                c[k] = sign
                status, lam = lp.solve(c)
                self.lps += 1
                if status == "infeasible":  # prove it, else give up on this box
                    if self._prove_empty(A_ub, b_ub, A_eq, b_eq, all_lo, all_hi, all_blo, all_bhi, R, zl, zu):
                        lo[b], hi[b] = np.inf, -np.inf
                        self.emptied += 1
                        return "empty"
                    return "narrowed" if narrowed else "same"
                if status != "optimal":
                    continue
                # the safe bound is at most about the LP's optimum: where that gains
                # nothing, skip it (skipping only keeps the box as it is)
                gain = MIN_GAIN * w
                if (lp.value <= lo[b, k] + gain) if sign > 0 else (-lp.value >= hi[b, k] - gain):
                    continue
                bound = self.safe_min(c, lam, all_lo, all_hi, all_blo, all_bhi, zl, zu)
                if sign > 0:
                    if bound > lo[b, k] + MIN_GAIN * w:
                        lo[b, k] = bound
                        narrowed = True
                else:
                    if -bound < hi[b, k] - MIN_GAIN * w:
                        hi[b, k] = -bound
                        narrowed = True
                if lo[b, k] > hi[b, k]:
                    self.emptied += 1
                    return "empty"
                if zl[k] != lo[b, k] or zu[k] != hi[b, k]:
                    zl[k], zu[k] = lo[b, k], hi[b, k]
                    lp.set_bounds(k, zl[k], zu[k])
        return "narrowed" if narrowed else "same"

    def _prove_empty(self, A_ub, b_ub, A_eq, b_eq, all_lo, all_hi, all_blo, all_bhi, R, zl, zu) -> bool:
        """The elastic LP ``min t: A_ub z - t ≤ b_ub, |A_eq z - b_eq| ≤ t``; True when its
        safe bound proves ``t > 0`` (no point of the box meets the real rows)."""
        m, E = self.m, len(b_eq)
        ones = -np.ones((R + 2 * E, 1))
        A = np.hstack([np.vstack([A_ub, A_eq, -A_eq]), ones])
        rhs = np.concatenate([b_ub, b_eq, -b_eq])
        c = np.zeros(m + 1)
        c[m] = 1.0
        lp = _lp(A, rhs, np.zeros((0, m + 1)), np.zeros(0), np.append(zl, 0.0), np.append(zu, np.inf),
                 self.backend)
        status, lam = lp.solve(c)
        self.lps += 1
        if status != "optimal":
            return False
        # the interval rows: [H, -1] ≤ [b]; [E, -1] ≤ [e]; [-E, -1] ≤ -[e]
        Elo, Ehi = all_lo[R:], all_hi[R:]
        elo, ehi = all_blo[R:], all_bhi[R:]
        H_lo = np.hstack([np.vstack([all_lo[:R], Elo, -Ehi]), ones])
        H_hi = np.hstack([np.vstack([all_hi[:R], Ehi, -Elo]), ones])
        b_lo = np.concatenate([all_blo[:R], elo, -ehi])
        b_hi = np.concatenate([all_bhi[:R], ehi, -elo])
        # the solutions of the box have t = 0: any t-range [0, 1] holds them
        bound = self.safe_min(c, lam, H_lo, H_hi, b_lo, b_hi, np.append(zl, 0.0), np.append(zu, 1.0))
        return bound > 0
