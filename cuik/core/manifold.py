"""Certified manifold boxes: systems with fewer equations than unknowns (m < n).

The solutions of ``m`` regular equations in ``n`` unknowns form a manifold of
dimension ``n - m``: a curve, a surface. Covering it with boxes narrower than
epsilon costs ``(size / ε)^(n - m)`` boxes; instead, a box is final, whatever its
width, once it is proved to be *crossed* by the manifold (after ibexsolve, Neveu,
Trombettoni and Chabert 2016):

- ``n - m`` of the unknowns are taken as **parameters** ``P`` (chosen per box from
  the Jacobian at the box's midpoint: the columns that leave the ``m × m`` block
  of largest volume ``|det|`` to the other unknowns ``U``, as QR with column
  pivoting does);
- the **parametric Krawczyk operator**, with ``ũ ∈ U``, ``C ≈ J_U(x̃)⁻¹``::

      K = ũ - C·f(P, ũ) + (I - C·J_U(P × U)) · (U - ũ)

  (``f(P, ũ)`` evaluated with ``P`` an interval, ``J_U`` over the whole box) holds,
  for every ``p ∈ P``, every zero ``u ∈ U`` of ``f(p, ·)`` (the mean-value theorem on
  ``u``), and if ``K ⊂ int U`` then for **every** ``p ∈ P`` there is **exactly one**
  ``u ∈ U`` with ``f(p, u) = 0`` (Krawczyk's theorem applied to ``f(p, ·)``, whose own
  operator lies in ``K``). ``f(P, ũ)`` is bounded in mean-value form,
  ``f(p̃, ũ) + J_P(P × U)·(P - p̃)``, with ``C·J_P`` multiplied out first: the slope
  of the sheet over the parameters, without the wrapping effect of ``C·f(P, ũ)``
  (and intersected with the direct form, tighter on wide boxes). Such a box holds
  one sheet of the manifold, the graph of a smooth function ``U = g(P)`` over the
  whole of ``P``.

:class:`ParametricKrawczyk` runs the test on a batch of boxes; the branch-and-prune
loop (:mod:`cuik.core.solver`, option ``manifold``) hands each contracted box to a
:class:`ManifoldCover`, which keeps the certified ones (final, never bisected) and
at the end clusters them with the boxes that could not be proved (narrower than
epsilon): ``boundary`` boxes (on the border of the initial box) and ``unknown`` ones
(singular points of the set, or boxes the contractors could not discard).

The test is tried on a box ``X' = P × U'`` with ``U' ⊇ U`` (the box's own ``U``,
grown to the tube ``ũ ± |C·J_P|·rad(P)`` around the sheet, then ε-inflated where
``K`` spills over, after Rump): every zero of the box is then in ``X'``, and the box
reported is ``P × (U' ∩ K)``, which holds every zero of the box. ``U'`` never leaves
the initial box along a variable that is not a whole-turn angle.

Every bound is rounded outward (:mod:`cuik.core.interval`); the float parts (the
choice of parameters, ``C``, ``ũ``, the tube) only steer the test, whose verdict
rests on interval evaluations alone.

References
----------
R. Krawczyk, "Newton-Algorithmen zur Bestimmung von Nullstellen mit
Fehlerschranken", Computing 4, 1969. B. Neveu, G. Trombettoni, G. Chabert,
"Improving inter-block backtracking with interval Newton" / "ibexsolve", and
G. Chabert et al., "Certified manifold covering" (the IBEX manual, ``ibexsolve``).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import interval as iv
from .clusters import group_boxes, make_clusters, ungrouped
from .expr import derivative
from .tape import Tape

#: parameter choices tried per box, the largest block first
CHOICES = 3
#: beyond this many ways to pick the parameters, the choice is QR with column pivoting
MAX_COMBINATIONS = 32
#: float Newton corrections of the centre ``ũ`` (chord method with ``C``)
CORRECTIONS = 3
#: the tube around the sheet: this many times its first-order half-width
TUBE = 1.5
#: ε-inflation rounds when ``K`` spills over ``U'``
INFLATIONS = 3
#: ... each grows ``U'`` to ``hull(U, K)`` widened by this fraction of ``K``'s width
INFLATE = 0.1
#: a block whose determinant is this many times smaller than the best one's is not tried
MAX_CONDITION = 1e10


@dataclass
class ManifoldBox:
    """A box crossed by the solution manifold: for every value of the parameters in
    the box, exactly one value of the other unknowns in the box is a solution.

    Attributes
    ----------
    lo, hi : arrays ``(n,)``
    parameters : tuple of int
        The columns of the parameters (``n - m`` of them).
    cluster : int
        The index of the solution cluster that holds the box (``-1`` before clustering).
    """

    lo: np.ndarray
    hi: np.ndarray
    parameters: tuple[int, ...]
    cluster: int = -1

    def contains(self, point, periodic: Sequence[int] = ()) -> bool:
        """True when ``point`` lies in the box (the ``periodic`` components modulo 2π).

        Examples
        --------
        >>> box = ManifoldBox(np.array([0.0, 3.0]), np.array([1.0, 3.5]), (0,))
        >>> box.contains([0.5, 3.2]), box.contains([0.5, 3.2 - 2 * np.pi], periodic=(1,))
        (True, True)
        """
        return bool(_in_boxes(np.asarray(point, dtype=float)[None], self.lo[None], self.hi[None], periodic)[0, 0])


def _in_boxes(points, lo, hi, periodic=(), tol=0.0):
    """``(P, B)``: point ``k`` lies in box ``b`` (the ``periodic`` columns modulo 2π)."""
    pts = np.asarray(points, dtype=float)[:, None, :].repeat(len(lo), axis=1)
    for j in periodic:
        pts[:, :, j] = lo[None, :, j] + np.mod(pts[:, :, j] - lo[None, :, j], 2 * np.pi)
    return np.all((lo[None] - tol <= pts) & (pts <= hi[None] + tol), axis=2)


def _rigorous_matvec(C, vlo, vhi):
    """``C · [v]`` for float matrices ``C (B, m, k)`` and interval vectors ``(B, k)``, outward."""
    tlo, thi = iv.mul(C, C, vlo[:, None, :], vhi[:, None, :])
    slo, shi = tlo[..., 0], thi[..., 0]
    for k in range(1, tlo.shape[-1]):
        slo, shi = iv.add(slo, shi, tlo[..., k], thi[..., k])
    return slo, shi


def _rigorous_matmul(Alo, Ahi, Blo, Bhi):
    """``[A] · [B]`` for interval matrices ``(B, m, k)`` and ``(B, k, l)``, outward."""
    tlo, thi = iv.mul(Alo[:, :, :, None], Ahi[:, :, :, None], Blo[:, None, :, :], Bhi[:, None, :, :])
    slo, shi = tlo[:, :, 0, :], thi[:, :, 0, :]
    for k in range(1, tlo.shape[2]):
        slo, shi = iv.add(slo, shi, tlo[:, :, k, :], thi[:, :, k, :])
    return slo, shi


class ParametricKrawczyk:
    """The parametric Krawczyk test on an under-determined system ``f(x) = 0``, ``m < n``.

    Parameters
    ----------
    exprs : sequence of expressions (sympy's or :mod:`cuik.core.expr`'s)
        ``f``: ``m`` equations.
    symbols : sequence of symbols (of the same kind)
        The ``n > m`` unknowns, in box order.

    Examples
    --------
    The unit circle: a box around the arc near ``(0.6, 0.8)`` is crossed by it, with
    ``x`` the parameter (``y`` is the unknown the circle solves for):

    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> test = ParametricKrawczyk([x**2 + y**2 - 1], [x, y])
    >>> ok, lo, hi, params = test.certify(np.array([[0.55, 0.78]]), np.array([[0.65, 0.85]]))
    >>> bool(ok[0]), params[0], float(lo[0, 0]), float(hi[0, 0])
    (True, (0,), 0.55, 0.65)
    >>> bool(lo[0, 1] <= (1 - 0.6**2) ** 0.5 <= hi[0, 1])
    True
    """

    def __init__(self, exprs: Sequence, symbols: Sequence):
        self.m, self.n = len(exprs), len(symbols)
        if not 0 < self.m < self.n:
            raise ValueError(f"a manifold needs fewer equations than unknowns, got {self.m} in {self.n}")
        self.f_tape = Tape(list(exprs), list(symbols))
        self.j_tape = Tape([derivative(e, s) for e in exprs for s in symbols], list(symbols))
        self.combinations = math.comb(self.n, self.m)
        self._mains = (np.array(list(itertools.combinations(range(self.n), self.m)), dtype=int)
                       if self.combinations <= MAX_COMBINATIONS else None)

    @classmethod
    def from_store(cls, store) -> "ParametricKrawczyk | None":
        """The test of a store's primary equations; None unless they are fewer than its unknowns."""
        primary = store.primary_equations()
        if not 0 < len(primary) < len(store.variables):
            return None
        return cls([e.expr for e in primary], store.symbols)

    # -- evaluations ---------------------------------------------------------------
    def values(self, lo, hi):
        """``f(X)`` as two arrays ``(B, m)``."""
        L, H = self.f_tape.forward(lo, hi)
        B = lo.shape[0]
        fl, fh = np.empty((B, self.m)), np.empty((B, self.m))
        for k, o in enumerate(self.f_tape.outputs):
            fl[:, k], fh[:, k] = L[o], H[o]
        return fl, fh

    def jacobian(self, lo, hi):
        """``J(X)`` as two arrays ``(B, m, n)``."""
        L, H = self.j_tape.forward(lo, hi)
        B = lo.shape[0]
        jl, jh = np.empty((B, self.m * self.n)), np.empty((B, self.m * self.n))
        for k, o in enumerate(self.j_tape.outputs):
            jl[:, k], jh[:, k] = L[o], H[o]
        return jl.reshape(B, self.m, self.n), jh.reshape(B, self.m, self.n)

    def point_values(self, x):
        """``f(x)`` in floats (the midpoints of the tight enclosures), ``(B, m)``."""
        fl, fh = self.values(x, x)
        return 0.5 * fl + 0.5 * fh

    def point_jacobian(self, x):
        """``J(x)`` in floats, ``(B, m, n)``."""
        jl, jh = self.jacobian(x, x)
        return 0.5 * jl + 0.5 * jh

    # -- the choice of parameters -------------------------------------------------
    def choices(self, J: np.ndarray, count: int = CHOICES) -> np.ndarray:
        """The main unknowns to try per box, ``(B, count, m)`` column indices, best first.

        With few ways to choose, every ``m × m`` block of ``J`` is ranked by the
        magnitude of its determinant (the block of largest volume makes every entry
        of ``J_U⁻¹ J_P``, the slope of the sheet over the parameters, at most 1 by
        Cramer's rule); otherwise QR with column pivoting of each ``J`` (which
        approximates it) gives one choice. Rows of ``-1`` mark a choice not to try
        (a block far smaller than the best: numerically singular).
        """
        B = J.shape[0]
        if self._mains is not None:
            vol = np.empty((B, len(self._mains)))
            with np.errstate(all="ignore"):
                for k, main in enumerate(self._mains):
                    vol[:, k] = np.abs(np.linalg.det(J[:, :, main]))
            vol = np.where(np.isfinite(vol), vol, 0.0)
            order = np.argsort(-vol, axis=1, kind="stable")[:, :count]
            out = self._mains[order]
            top = np.max(vol, axis=1, keepdims=True)
            bad = np.take_along_axis(vol, order, axis=1) <= top / MAX_CONDITION
            out[bad] = -1
            return out
        # scipy only here, past MAX_COMBINATIONS choices: importing scipy.linalg takes 0.2 s
        # (it pulls in scipy's array-API layer), which every solve paid at start-up
        import scipy.linalg

        out = np.full((B, 1, self.m), -1, dtype=int)
        for b in range(B):
            if np.isfinite(J[b]).all():
                _, _, piv = scipy.linalg.qr(J[b], pivoting=True, mode="economic")
                out[b, 0] = np.sort(piv[: self.m])
        return out

    # -- the test ------------------------------------------------------------------
    def certify(self, lo, hi, domain_lo=None, domain_hi=None, free=()):
        """Try to prove that each box ``(B, n)`` is crossed by the manifold.

        Parameters
        ----------
        lo, hi : arrays ``(B, n)``
            The boxes (not empty).
        domain_lo, domain_hi : arrays ``(n,)``, optional
            The initial box: the grown ``U'`` stays inside it, except along the
            columns in ``free`` (whole-turn angles, where leaving it is harmless).
        free : sequence of int

        Returns
        -------
        certified : bool array ``(B,)``
        lo, hi : arrays ``(B, n)``
            For a certified box, ``P × (U' ∩ K)``: for every ``p ∈ P`` exactly one
            ``u`` in it solves ``f(p, u) = 0``, and it holds every solution of the
            input box. Other rows are the input.
        parameters : list of tuples
            The parameter columns of each certified box (``()`` for the others).
        """
        lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
        B, n = lo.shape
        certified = np.zeros(B, dtype=bool)
        params: list[tuple[int, ...]] = [()] * B
        out_lo, out_hi = lo.copy(), hi.copy()
        finite = np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1)
        idx = np.nonzero(finite)[0]
        if not len(idx):
            return certified, out_lo, out_hi, params
        if domain_lo is None:
            domain_lo, domain_hi = np.full(n, -np.inf), np.full(n, np.inf)
        clip = np.ones(n, dtype=bool)
        clip[list(free)] = False
        x0 = iv.midpoint(lo[idx], hi[idx])
        J0 = self.point_jacobian(x0)
        ok = np.isfinite(J0).all(axis=(1, 2))
        idx, x0, J0 = idx[ok], x0[ok], J0[ok]
        if not len(idx):
            return certified, out_lo, out_hi, params
        choices = self.choices(J0)
        for r in range(choices.shape[1]):
            todo = ~certified[idx] & (choices[:, r, 0] >= 0)
            if not todo.any():
                break
            mains = choices[todo, r]
            for main in np.unique(mains, axis=0):
                sel = np.nonzero(todo)[0][np.all(mains == main, axis=1)]
                rows = idx[sel]
                par = np.array([j for j in range(n) if j not in set(main.tolist())], dtype=int)
                ok, klo, khi = self._test(lo[rows], hi[rows], x0[sel], J0[sel], main, par,
                                          domain_lo, domain_hi, clip)
                b = rows[ok]
                certified[b] = True
                out_lo[b], out_hi[b] = klo[ok], khi[ok]
                for r_ in b:
                    params[r_] = tuple(int(j) for j in par)
        return certified, out_lo, out_hi, params

    def _test(self, lo, hi, x0, J0, main, par, domain_lo, domain_hi, clip):
        """The test with the main unknowns ``main`` and the parameters ``par`` fixed for the batch."""
        B = len(lo)
        ok = np.zeros(B, dtype=bool)
        A = J0[:, :, main]
        with np.errstate(all="ignore"):
            good = np.isfinite(A).all(axis=(1, 2)) & (np.abs(np.linalg.det(A)) > 0)
        if not good.any():
            return ok, lo, hi
        C = np.zeros_like(A)
        C[good] = np.linalg.inv(A[good])
        # the centre: a few chord-Newton corrections of u at the box's midpoint parameters
        x = x0.copy()
        with np.errstate(all="ignore"):
            for _ in range(CORRECTIONS):
                fx = self.point_values(x)
                step = np.einsum("bij,bj->bi", C, fx)
                nxt = x.copy()
                nxt[:, main] -= step
                moved = np.isfinite(nxt).all(axis=1) & good
                x[moved] = nxt[moved]
            # the tube: how far the sheet can go over P, to first order
            G = np.abs(np.einsum("bij,bjk->bik", C, J0[:, :, par]))
            rho = TUBE * np.einsum("bik,bk->bi", G, 0.5 * (hi[:, par] - lo[:, par]))
        cm = clip[main]
        c = np.where(cm, np.clip(x[:, main], domain_lo[main], domain_hi[main]), x[:, main])
        eta = 1e-12 * (1.0 + np.abs(c))
        ulo = np.minimum(lo[:, main], iv.down(c - rho - eta))
        uhi = np.maximum(hi[:, main], iv.up(c + rho + eta))
        ulo = np.where(cm, np.maximum(ulo, domain_lo[main]), ulo)
        uhi = np.where(cm, np.minimum(uhi, domain_hi[main]), uhi)
        klo_out, khi_out = lo.copy(), hi.copy()
        live = good & np.isfinite(ulo).all(axis=1) & np.isfinite(uhi).all(axis=1)
        eye = np.eye(self.m)[None]
        for _ in range(INFLATIONS + 1):
            rows = np.nonzero(live & ~ok)[0]
            if not len(rows):
                break
            Xlo, Xhi = lo[rows].copy(), hi[rows].copy()
            Xlo[:, main], Xhi[:, main] = ulo[rows], uhi[rows]
            xt = x[rows].copy()                                         # x̃ = (mid P, ũ)
            xt[:, main] = c[rows]
            fl, fh = self.values(xt, xt)                                  # f(x̃), enclosed
            jl, jh = self.jacobian(Xlo, Xhi)                              # J(X')
            Cr = C[rows]
            cflo, cfhi = _rigorous_matvec(Cr, fl, fh)                     # C·f(x̃)
            cjlo, cjhi = _rigorous_matmul(Cr, Cr, jl, jh)                 # C·J(X'), (B, m, n)
            # I - C·J_U(X') on the main columns, -C·J_P(X') on the parameters: the
            # mean-value form keeps C·J_P (the sheet's slope) whole, where C·f(P, ũ)
            # would add |C|·|J_P|·rad(P) (the wrapping effect)
            mlo, mhi = iv.neg(cjlo, cjhi)
            mlo[:, :, main], mhi[:, :, main] = iv.sub(eye, eye, cjlo[:, :, main], cjhi[:, :, main])
            dlo, dhi = iv.sub(Xlo, Xhi, xt, xt)                           # X' - x̃
            slo, shi = _rigorous_matmul(mlo, mhi, dlo[:, :, None], dhi[:, :, None])
            klo, khi = iv.sub(c[rows], c[rows], cflo, cfhi)
            klo, khi = iv.add(klo, khi, slo[:, :, 0], shi[:, :, 0])
            # ... and the direct form c - C·f(P, ũ) + (I - C·J_U(X'))·(U' - ũ): both hold
            # every K_p, so does their intersection (the direct one wins on wide boxes)
            Plo, Phi = lo[rows].copy(), hi[rows].copy()
            Plo[:, main], Phi[:, main] = c[rows], c[rows]
            pl, ph = self.values(Plo, Phi)
            dlo[:, par], dhi[:, par] = 0.0, 0.0
            tlo, thi = _rigorous_matmul(mlo, mhi, dlo[:, :, None], dhi[:, :, None])
            qlo, qhi = _rigorous_matvec(Cr, pl, ph)
            qlo, qhi = iv.sub(c[rows], c[rows], qlo, qhi)
            qlo, qhi = iv.add(qlo, qhi, tlo[:, :, 0], thi[:, :, 0])
            qlo, qhi = np.where(np.isfinite(qlo), qlo, -np.inf), np.where(np.isfinite(qhi), qhi, np.inf)
            klo, khi = iv.intersect(klo, khi, qlo, qhi)
            fin = (np.isfinite(klo).all(axis=1) & np.isfinite(khi).all(axis=1)
                   & np.isfinite(fl).all(axis=1) & np.isfinite(fh).all(axis=1))
            inside = fin & np.all((ulo[rows] < klo) & (khi < uhi[rows]), axis=1)
            b = rows[inside]
            ok[b] = True
            klo_out[np.ix_(b, main)] = np.maximum(ulo[b], klo[inside])
            khi_out[np.ix_(b, main)] = np.minimum(uhi[b], khi[inside])
            # ε-inflation where K spills over: U' ← hull(U, K) widened, inside the domain
            grow = fin & ~inside
            b = rows[grow]
            kl, kh = klo[grow], khi[grow]
            w = kh - kl
            nlo = np.minimum(lo[np.ix_(b, main)], iv.down(kl - INFLATE * w - eta[b]))
            nhi = np.maximum(hi[np.ix_(b, main)], iv.up(kh + INFLATE * w + eta[b]))
            nlo = np.where(cm, np.maximum(nlo, domain_lo[main]), nlo)
            nhi = np.where(cm, np.minimum(nhi, domain_hi[main]), nhi)
            # a K much wider than the box: the sheet is not a graph over P here
            bad = (np.any((nhi - nlo) > 4 * np.maximum(uhi[b] - ulo[b], 1e-300), axis=1)
                   | np.any(c[b] < nlo, axis=1) | np.any(c[b] > nhi, axis=1))
            live[b[bad]] = False
            ulo[b], uhi[b] = nlo, nhi
            live[rows[~fin]] = False
        return ok, klo_out, khi_out


#: with a deadline, :meth:`ManifoldCover.certify` tests a batch in chunks of about this
#: many Jacobian entries (boxes × n²), reading the clock between them: a batch of
#: 200-unknown boxes took 3 to 5 s (DiscreteBoundary-0200), which no limit saw
CHUNK_ENTRIES = 200_000


class ManifoldCover:
    """The certified manifold boxes of one branch-and-prune run, and its final clusters.

    Parameters
    ----------
    test : ParametricKrawczyk
    domain_lo, domain_hi : arrays ``(n,)``
        The initial box.
    free : sequence of int
        Whole-turn angles (their period is no border).
    inequalities : InequalityCheck, optional
        A box is certified only where every inequality is proved on it.
    """

    def __init__(self, test: ParametricKrawczyk, domain_lo, domain_hi, free=(), inequalities=None):
        self.test = test
        self.domain_lo = np.asarray(domain_lo, dtype=float)
        self.domain_hi = np.asarray(domain_hi, dtype=float)
        self.free = tuple(int(j) for j in free)
        self.inequalities = inequalities
        self.boxes: list[ManifoldBox] = []

    @classmethod
    def for_run(cls, test: ParametricKrawczyk, store, lo0, hi0, inequalities=None) -> "ManifoldCover":
        """The cover of one run of ``store`` from the box ``[lo0, hi0]``."""
        free = [j for j, v in enumerate(store.variables)
                if v.periodic and abs((v.hi - v.lo) - 2 * np.pi) <= 1e-12 * (1 + abs(v.hi))]
        return cls(test, lo0, hi0, free, inequalities)

    def certify(self, lo, hi, deadline: float | None = None):
        """The test on a batch of contracted boxes: ``(certified mask, boxes found)``.

        The boxes found are not kept yet: :meth:`add` commits them (after the rest of
        the batch's work, so that an interrupted batch is not half counted). With a
        ``deadline`` (a :func:`time.perf_counter` time) the batch is tested in chunks of
        about :data:`CHUNK_ENTRIES` Jacobian entries, the clock read between them; the
        boxes left untested when it has passed are returned uncertified, which is sound
        (such a box is bisected, or reported, as any box the test did not prove).
        """
        B, n = np.shape(lo)
        step = max(1, CHUNK_ENTRIES // max(n * n, 1))
        if deadline is None or B <= step:
            return self._certify(lo, hi)
        ok, found = np.zeros(B, dtype=bool), []
        for start in range(0, B, step):
            if start and time.perf_counter() >= deadline:
                break
            chunk_ok, chunk_found = self._certify(lo[start:start + step], hi[start:start + step])
            ok[start:start + step] = chunk_ok
            found.extend(chunk_found)
        return ok, found

    def _certify(self, lo, hi):
        ok, klo, khi, params = self.test.certify(lo, hi, self.domain_lo, self.domain_hi, self.free)
        if ok.any() and self.inequalities is not None:
            rows = np.nonzero(ok)[0]
            ok[rows] &= self.inequalities.holds(klo[rows], khi[rows])
        found = [ManifoldBox(klo[b].copy(), khi[b].copy(), params[b]) for b in np.nonzero(ok)[0]]
        return ok, found

    def add(self, found: list[ManifoldBox]) -> None:
        """Keep the boxes :meth:`certify` found."""
        self.boxes.extend(found)

    def on_border(self, lo, hi) -> np.ndarray:
        """``(B,)``: the box touches the initial box's border along a bounded variable."""
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        cols = np.array([j for j in range(len(self.domain_lo)) if j not in self.free], dtype=int)
        if not len(cols) or not len(lo):
            return np.zeros(len(lo), dtype=bool)
        return np.any((lo[:, cols] <= self.domain_lo[cols]) | (hi[:, cols] >= self.domain_hi[cols]), axis=1)

    def finish(self, sol_lo, sol_hi, periodic, stats: dict, deadline: float | None = None):
        """The clusters of every final box (certified or not), and the result's extra fields.

        Past ``deadline`` (a ``time.perf_counter()`` value) the boxes are not grouped:
        each is a cluster of its own, and ``stats["grouped"]`` is False.

        Returns
        -------
        clusters : list of Cluster
            Boxes that touch or overlap, modulo 2π for whole-turn angles, sorted by
            their lower corners; never ``certified`` (a cluster holds a continuum).
        extra : dict
            ``manifold`` (the :class:`ManifoldBox` es, with their cluster), ``boundary``
            and ``unknown`` (the uncertified boxes ``(lo, hi, cluster)``: on the
            initial box's border or where an inequality is not proved, or elsewhere).
        """
        k = len(sol_lo)
        all_lo = list(sol_lo) + [b.lo for b in self.boxes]
        all_hi = list(sol_hi) + [b.hi for b in self.boxes]
        groups = group_boxes(all_lo, all_hi, periodic, deadline=deadline)
        if groups is None:
            groups, stats["grouped"] = ungrouped(len(all_lo)), False
        made = [make_clusters(all_lo, all_hi, [False] * len(all_lo), None, periodic, groups=[g])[0] for g in groups]
        order = sorted(range(len(made)), key=lambda i: tuple(made[i].lo))
        rank = {g: r for r, g in enumerate(order)}
        label = np.empty(len(all_lo), dtype=int)
        for g, members in enumerate(groups):
            label[members] = rank[g]
        for i, box in enumerate(self.boxes):
            box.cluster = int(label[k + i])
        border = np.zeros(k, dtype=bool)
        if k:
            slo, shi = np.array(sol_lo).reshape(k, -1), np.array(sol_hi).reshape(k, -1)
            border = self.on_border(slo, shi)
            if self.inequalities is not None:  # the border of the region the inequalities cut
                border |= ~self.inequalities.holds(slo, shi)
        boundary = [(sol_lo[i], sol_hi[i], int(label[i])) for i in range(k) if border[i]]
        unknown = [(sol_lo[i], sol_hi[i], int(label[i])) for i in range(k) if not border[i]]
        stats["manifold_boxes"] = len(self.boxes)
        return [made[g] for g in order], {"manifold": list(self.boxes), "boundary": boundary, "unknown": unknown}
