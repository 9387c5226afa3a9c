"""The X-Taylor linear relaxation: a polytope around the solutions, its hull by LPs.

On a box ``X = [lo, hi]``, the mean-value theorem at a corner ``c`` of ``X`` gives,
for every equation ``f_i`` and every ``x ∈ X`` (``J`` the interval Jacobian on ``X``)::

    f_i(x) ∈ f_i(c) + Σ_j J_ij (x_j - c_j)

At the lower corner ``c = lo`` every ``x_j - c_j ≥ 0``, so with ``y = x - lo ∈ [0, d]``
(``d = hi - lo``) a zero of ``f_i`` satisfies the two linear inequalities::

    Σ_j lo(J_ij) y_j ≤ -lo(f_i(lo))          -Σ_j hi(J_ij) y_j ≤ hi(f_i(lo))

and at the upper corner (``x - hi = y - d ≤ 0``) the two others::

    Σ_j hi(J_ij) y_j ≤ -lo(f_i(hi)) + Σ_j hi(J_ij) d_j
    -Σ_j lo(J_ij) y_j ≤ hi(f_i(hi)) - Σ_j lo(J_ij) d_j

(Araya, Trombettoni, Neveu 2012, "A contractor based on convex interval Taylor").
The polytope ``A y ≤ b, 0 ≤ y ≤ w`` (``w ≥ d``, rounded up) holds every zero of
``X``; minimising and maximising each ``y_k`` over it (2n LPs at most, HiGHS through
scipy's bindings: one model a box, each LP started from the last one's basis)
contracts the box, and an infeasible polytope proves the box empty.

The LP solver computes in floats, so its optimum is not used as such: only its dual
multipliers ``λ ≥ 0`` are, in the bound of Neumaier and Shcherbina (2004,
:mod:`cuik.core.safe_lp`), which holds for *any* ``λ ≥ 0``: for every feasible ``y``::

    y_k ≥ min_{y ∈ [0, w]} (e_k + Aᵀλ)ᵀ y - λᵀ b

evaluated in interval arithmetic, rounded outward. The right-hand sides ``b`` are
upper bounds computed the same way (``Σ_j J_ij d_j`` with ``d_j`` enclosed, since
``hi - lo`` is rounded), so no solution is ever lost, whatever the LP solver returns.
An infeasible LP is proved by the elastic LP ``min t: A y - t ≤ b`` (its bound
``t > 0``), as in :mod:`cuik.core.quadratic_relaxation`; without that proof the box
is only left as it is.

Fewer LPs (what IBEX's polytope hull does too): a bound is not optimised when the
primal point of an earlier LP of the box already lies within ``MIN_GAIN`` of it (the
LP cannot move it further than that), and the safe bound is not computed when the
LP's own optimum gains nothing. Skipping an LP only keeps the box as it is.
"""

from __future__ import annotations

import time

import numpy as np

from . import interval as iv
from . import kernel, safe_lp
from .newton import Linearization
from .safe_lp import _lp

#: Hansen's slopes evaluate the Jacobian's tape on 2n partly fixed boxes a box: at most
#: this many slot values at once (a chunk of boxes a call; 32 MB for both bounds), so
#: that a batch of wide systems (n = 200, thousands of slots) does not hold them all
HANSEN_SLOT_ROWS = 1 << 21

#: a bound moves only when it gains more than this fraction of the width
MIN_GAIN = 1e-3
#: a coefficient smaller than its row's largest by more than this factor is taken out of
#: the row, its term bounded on the box (a slightly weaker row, which the float LP
#: solves far faster than one with coefficients 10^100 apart)
MAX_ROW_RANGE = 1e12
#: the slope matrices of the corners: "hansen" (Hansen's, one unknown fixed at the corner
#: after another) or "taylor" (the interval Jacobian on the whole box)
SLOPES = "hansen"


class XTaylor:
    """The X-Taylor polytope-hull contractor of a system of ``m`` equations in ``n`` unknowns.

    The polytope needs no square system (four rows an equation): an overdetermined one,
    which has no interval Newton, gets it too (:meth:`cuik.core.solver.Solver.linearization`).

    Parameters
    ----------
    newton : Linearization
        Its tapes evaluate ``F`` at the corners and ``J`` on the box (interval Newton's
        :class:`~cuik.core.newton.Krawczyk`, or a :class:`~cuik.core.newton.Linearization`).
    backend : {"highs", "linprog"}
        ``highs``: scipy's HiGHS bindings, one model a box re-solved from its last
        basis (falls back to ``linprog`` where scipy lacks them); ``linprog``:
        :func:`scipy.optimize.linprog`, a new solve each time. Either way only the
        duals are used, so the choice changes speed, not soundness.

    Attributes
    ----------
    lps : int
        LPs solved over the contractor's life.
    emptied : int
        Boxes proved empty (an infeasible polytope, or bounds that crossed).

    Examples
    --------
    >>> import sympy as sp
    >>> from cuik.core.newton import Krawczyk
    >>> x, y = sp.symbols("x y")
    >>> lp = XTaylor(Krawczyk([x + y - 1, x - y], [x, y]))
    >>> lo, hi = lp.contract(np.array([[-2.0, -2.0]]), np.array([[2.0, 2.0]]))
    >>> bool(np.all(lo <= 0.5) and np.all(0.5 <= hi) and np.all(hi - lo < 1e-9))
    True

    Three lines through no common point (no Newton: not square): the box is emptied.

    >>> lp = XTaylor(Linearization([x + y - 1, x - y, x + 2 * y - 2], [x, y]))
    >>> lo, hi = lp.contract(np.array([[-2.0, -2.0]]), np.array([[2.0, 2.0]]))
    >>> bool(lo[0, 0] > hi[0, 0]), lp.emptied
    (True, 1)
    """

    def __init__(self, newton: Linearization, *, backend: str = "highs", slopes: str | None = None):
        slopes = SLOPES if slopes is None else slopes
        if slopes not in ("hansen", "taylor"):
            raise ValueError(f"slopes must be 'hansen' or 'taylor', got {slopes!r}")
        self.slopes = slopes
        self.newton = newton
        self.n = newton.n
        self.m = newton.m   # equations: four rows each
        self.variables = np.arange(newton.n)
        self.backend = backend
        self.lps = 0  # LPs solved over the contractor's life
        self.emptied = 0

    def contract(self, lo: np.ndarray, hi: np.ndarray,
                 deadline: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Contract every finite, non-degenerate box of the batch ``(B, n)`` (in place);
        a box whose polytope is proved empty gets ``lo > hi``.

        Past ``deadline`` (a :func:`time.perf_counter` time, checked between LPs) the
        boxes left are returned as they are: the LP only narrows, so stopping early is
        sound, and a batch of boxes with 2n LPs each cannot overrun a timeout.
        """
        if self.slopes == "taylor":
            jl, jh = self.newton.jacobian(lo, hi)
        else:   # every box's two corners in one evaluation of the Jacobian's tape
            hl_lo, hh_lo, hl_hi, hh_hi = self._hansen(lo, hi)
        fl_lo, fh_lo = self.newton.values(lo, lo)
        fl_hi, fh_hi = self.newton.values(hi, hi)
        with iv.quiet():
            for b in range(lo.shape[0]):
                if self.slopes == "taylor":
                    at_lo = at_hi = (jl[b], jh[b])
                else:
                    at_lo, at_hi = (hl_lo[b], hh_lo[b]), (hl_hi[b], hh_hi[b])
                rows = self._polytope(lo[b], hi[b], at_lo, at_hi, fl_lo[b], fh_lo[b], fl_hi[b], fh_hi[b])
                if rows is None:
                    continue
                if isinstance(rows, str):   # a row proves the box empty
                    lo[b], hi[b] = np.inf, -np.inf
                    self.emptied += 1
                elif len(rows[1]) and self._box(lo, hi, b, *rows, deadline) == "stopped":
                    break
        return lo, hi

    def _hansen(self, lo, hi):
        """Hansen's slope matrices of a batch of boxes ``(B, n)`` from their lower and upper
        corners: from corner ``c``, column ``j`` is ``∂F/∂x_j`` on the box whose first ``j``
        unknowns are fixed at the corner (``c_1..c_{j-1}, X_j..X_n``), so that
        ``F(x) ∈ F(c) + H (x - c)`` for every ``x`` of the box (each step of
        ``F(c_1..c_{j-1}, x_j..x_n) - F(c_1..c_j, x_{j+1}..x_n)`` a mean value in
        ``x_j``): narrower than the Jacobian on the whole box.

        Returns ``lo(H), hi(H)`` from the lower corner, then from the upper one: four
        arrays ``(B, m, n)``. The ``2 B n`` partly fixed boxes are evaluated in one call
        of the Jacobian's tape (one call a box and corner cost more in Python than the
        LPs' solver itself: 1.6 s of 7.6 s in the LP stage on transistor)."""
        n, m, N = self.n, self.m, self.newton
        B = lo.shape[0]
        fixed = np.tri(n, n, -1, dtype=bool)[None, None]          # fixed[.., j, k]: k < j
        corner = np.stack([lo, hi], axis=1)[:, :, None, :]          # (B, 2, 1, n)
        blo = np.where(fixed, corner, lo[:, None, None, :]).reshape(-1, n)   # (B·2·n, n)
        bhi = np.where(fixed, corner, hi[:, None, None, :]).reshape(-1, n)
        hl, hh = np.zeros((B, 2, m, n)), np.zeros((B, 2, m, n))
        if len(N.rows):
            out = np.asarray(N.j_tape.outputs)
            # the tape's slots over 2n rows a box: a chunk of boxes at a time, so that the
            # slot arrays stay within HANSEN_SLOT_ROWS values (one box at a time at least)
            per = max(1, HANSEN_SLOT_ROWS // (2 * n * kernel.program(N.j_tape).nslots))
            L, H = np.empty((len(out), B * 2 * n)), np.empty((len(out), B * 2 * n))
            for start in range(0, B * 2 * n, per * 2 * n):
                rows = slice(start, start + per * 2 * n)
                cl, ch = N.j_tape.forward(blo[rows], bhi[rows])       # (slots, rows)
                L[:, rows], H[:, rows] = cl[out], ch[out]
            # entry k of the Jacobian, column cols[k], from the box whose first cols[k] are fixed
            L = L.reshape(len(out), B, 2, n)
            H = H.reshape(len(out), B, 2, n)
            k = np.arange(len(N.rows))
            hl[:, :, N.rows, N.cols] = np.moveaxis(L[k, :, :, N.cols], 0, -1)
            hh[:, :, N.rows, N.cols] = np.moveaxis(H[k, :, :, N.cols], 0, -1)
        return hl[:, 0], hh[:, 0], hl[:, 1], hh[:, 1]

    def _box(self, lo, hi, b, A, rhs, w, deadline) -> str:
        """The LPs of box ``b``: "empty", "stopped" or "done"."""
        n = self.n
        origin = lo[b].copy()   # y = x - origin
        zl, zu = np.zeros(n), w.copy()
        lp = _lp(A, rhs, np.zeros((0, n)), np.zeros(0), zl, zu, self.backend)
        # reached[k, 0]: min y_k is known to gain less than MIN_GAIN (a primal point is
        # there already); reached[k, 1]: the same for max y_k
        reached = ~(w > 0)[:, None].repeat(2, axis=1)
        for k in range(n):
            for side, sign in ((0, 1.0), (1, -1.0)):
                if reached[k, side]:
                    continue
                if deadline is not None and time.perf_counter() >= deadline:
                    return "stopped"
                c = np.zeros(n)
                c[k] = sign
                status, lam = lp.solve(c)
                self.lps += 1
                if status == "infeasible":   # prove it, else leave the box as it is
                    if self._prove_empty(A, rhs, zl, zu):
                        lo[b], hi[b] = np.inf, -np.inf
                        self.emptied += 1
                        return "empty"
                    return "done"
                if status != "optimal":
                    continue
                width = zu - zl
                x = getattr(lp, "x", None)
                if x is not None:
                    reached[:, 0] |= x <= zl + MIN_GAIN * width
                    reached[:, 1] |= x >= zu - MIN_GAIN * width
                gain = MIN_GAIN * width[k]
                if (lp.value <= zl[k] + gain) if sign > 0 else (-lp.value >= zu[k] - gain):
                    continue    # the safe bound is at most about the LP's optimum
                bound = self._safe_min(c, A, rhs, zl, zu, lam)   # min sign·y_k ≥ bound
                if sign > 0 and bound > zl[k] + gain:
                    lo[b, k] = max(lo[b, k], float(iv.down(origin[k] + bound)))
                    zl[k] = bound
                elif sign < 0 and -bound < zu[k] - gain:
                    hi[b, k] = min(hi[b, k], float(iv.up(origin[k] - bound)))
                    zu[k] = -bound
                else:
                    continue
                if lo[b, k] > hi[b, k] or zl[k] > zu[k]:
                    lo[b], hi[b] = np.inf, -np.inf
                    self.emptied += 1
                    return "empty"
                lp.set_bounds(k, zl[k], zu[k])
        return "done"

    def _polytope(self, lo, hi, at_lo, at_hi, fl_lo, fh_lo, fl_hi, fh_hi):
        """``A y ≤ b`` with rigorous (upper-rounded) ``b``, and ``w ≥ hi - lo``, from the
        slope matrices ``at_lo = (lo(J), hi(J))`` of the lower corner and ``at_hi`` of the
        upper one; None if not finite, empty or degenerate."""
        (jl, jh), (kl, kh) = at_lo, at_hi
        if not (np.all(np.isfinite(jl)) and np.all(np.isfinite(jh)) and np.all(np.isfinite(kl))
                and np.all(np.isfinite(kh)) and np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
                and np.all(np.isfinite([fl_lo, fh_lo, fl_hi, fh_hi]))):
            return None
        if np.any(lo > hi) or not np.any(hi > lo):
            return None
        d_lo, d_hi = np.maximum(iv.down(hi - lo), 0.0), iv.up(hi - lo)   # d = hi - lo, enclosed
        w = d_hi
        # Σ_j K_ij d_j bounded above, for K = hi(K) and for K = -lo(K)
        _, ph = iv.mul(kh, kh, d_lo[None], d_hi[None])
        _, pl = iv.mul(-kl, -kl, d_lo[None], d_hi[None])
        up_h, up_l = safe_lp.sum_up(ph, axis=1), safe_lp.sum_up(pl, axis=1)
        A = np.empty((4 * self.m, self.n))
        b = np.empty(4 * self.m)
        A[0::4], b[0::4] = jl, -fl_lo
        A[1::4], b[1::4] = -jh, fh_lo
        A[2::4], b[2::4] = kh, iv.up(-fl_hi + up_h)
        A[3::4], b[3::4] = -kl, iv.up(fh_hi + up_l)
        if not np.all(np.isfinite(b)):
            return None
        return self._clean(A, b, w)

    @staticmethod
    def _clean(A, b, w):
        """The rows that matter, in a form the float LP takes well, each one still a real
        inequality that every zero of the box meets:

        - a coefficient below ``1 / MAX_ROW_RANGE`` of its row's largest is taken out,
          its term bounded on the box instead (``a_j y_j ≥ -max(0, -a_j) w_j``, added to
          ``b``, rounded up): the LP's trouble with coefficients 10^100 apart, for a
          slightly weaker row;
        - a row that the box's bounds imply (``max a·y ≤ b`` over ``[0, w]``) is dropped;
        - each row is scaled by a power of two (exact) so that its largest coefficient
          is in ``[1, 2)``.

        ``(A, b, w)``; or ``"empty"`` when a row excludes the whole box (``min a·y > b``,
        rounded outward)."""
        with iv.quiet():
            mag = np.max(np.abs(A), axis=1)
            small = (np.abs(A) < mag[:, None] / MAX_ROW_RANGE) & (A != 0)
            if small.any():
                slack = iv.up(np.where(small, np.maximum(-A, 0.0), 0.0) * w[None])
                b = iv.up(b + safe_lp.sum_up(slack, axis=1))
                A = np.where(small, 0.0, A)
            # min and max of a·y over y ∈ [0, w], rounded outward
            lo_t, hi_t = iv.mul(A, A, np.zeros_like(w)[None], w[None])
            low, high = safe_lp.sum_down(lo_t, axis=1), safe_lp.sum_up(hi_t, axis=1)
        if np.any(low > b):
            return "empty"
        keep = (high > b) & (mag > 0) & np.isfinite(b)
        A, b, mag = A[keep], b[keep], mag[keep]
        # 2^-e with mag·2^-e in [1, 2) (at most 2^1000 for the rows of subnormal coefficients)
        scale = np.ldexp(1.0, np.minimum(1 - np.frexp(mag)[1], 1000))
        with iv.quiet():
            # exact, but among the subnormals (rounded up there) and past the largest
            # float (-inf, too low: the largest negative float instead; +inf holds)
            b = b * scale
            b = np.where(np.abs(b) < 2.0 ** -1021, iv.up(b), b)
            b = np.where(b == -np.inf, -np.finfo(float).max, b)
        return A * scale[:, None], b, w

    def _prove_empty(self, A, rhs, zl, zu) -> bool:
        """The elastic LP ``min t: A y - t ≤ b``; True when its safe bound proves ``t > 0``
        (no point of the box meets the rows)."""
        R, n = A.shape
        Ae = np.hstack([A, -np.ones((R, 1))])
        c = np.zeros(n + 1)
        c[n] = 1.0
        lp = _lp(Ae, rhs, np.zeros((0, n + 1)), np.zeros(0), np.append(zl, 0.0), np.append(zu, np.inf),
                 self.backend)
        status, lam = lp.solve(c)
        self.lps += 1
        if status != "optimal":
            return False
        # the solutions of the box have t = 0: any t-range [0, 1] holds them
        r_lo, r_hi = safe_lp.point_residual(c, lam, Ae)
        return safe_lp.lower_bound(r_lo, r_hi, np.append(zl, 0.0), np.append(zu, 1.0), lam, rhs, rhs) > 0

    @staticmethod
    def _safe_min(c, A, b, zl, zu, lam) -> float:
        """A rigorous lower bound of ``cᵀy`` over ``{A y ≤ b, zl ≤ y ≤ zu}`` from any ``λ ≥ 0``:
        the Neumaier–Shcherbina bound (:func:`cuik.core.safe_lp.lower_bound`)."""
        r_lo, r_hi = safe_lp.point_residual(c, lam, A)
        return safe_lp.lower_bound(r_lo, r_hi, zl, zu, lam, b, b)
