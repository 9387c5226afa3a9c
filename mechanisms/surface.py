"""Certified paths on the configuration manifold of a mechanism with ``d ≥ 2`` degrees of
freedom (``cuik plan`` beyond one dof: the five-bar).

A mechanism's configurations solve ``f(x) = 0``, ``m`` loop equations in ``n = m + d``
joints. The solver covers that ``d``-manifold with **certified manifold boxes**
(:mod:`cuik.core.manifold`): in each, for every value of its ``d`` parameter joints
``P`` there is exactly one configuration, the graph ``U = g(P)`` of a smooth function
over the whole of ``P`` (the parametric Krawczyk test): a connected **sheet**.

- **The graph.** Its nodes are the certified boxes (cut to the joint limits, below);
  two are joined when a configuration on the manifold is proved to lie in both
  (:func:`edges`): the midpoint of their intersection is Newton-projected on ``f = 0``
  with one box's parameters held, and the interval Krawczyk operator over a box of
  radius ``1e-10`` around the result (the held joints exact) proves a configuration
  ``x*`` in it, inside both boxes. ``x*`` is on both sheets (a box holds one
  configuration per value of its parameters, its sheet's), so their union is
  connected.
- **A path** (:func:`plan_surface`): the shortest chain of boxes from one holding the
  start to one holding the goal (Dijkstra over the box centres); the configurations
  are the start, the joined points of consecutive boxes and the goal, every two
  consecutive ones on one box's sheet. Between them the path is densified on that
  sheet (the parameters on the segment between the two points' parameters, the other
  joints solved by Newton, each point proved in the box by the same Krawczyk test and
  closing the loop to 1e-9): a motion of the mechanism.
- **No path, proved**: the two lie in different connected components of the union of
  every box of a complete solve (certified boxes and the boxes at epsilon hold every
  configuration in the ranges), each cut to the limits (:func:`box_components`).
- **With** ``inputs`` (``d`` joints) **and** ``avoid_singular``: the nodes are the
  boxes on which the minor ``det J_{-inputs}`` is proved regular
  (:func:`mechanisms.singular.regular_sign`), of the start's sign. If the start's and
  the goal's signs differ every motion between them passes ``det = 0`` (the minor is
  continuous), proved; if they agree and no route is found, the two may still be
  proved apart: different components of the union of the boxes that may hold a
  configuration of that sign (the others are proved of the other sign).

Joint limits: the solve is asked for the limits' box only (``initial``); along a
whole-turn angle the certified boxes may reach past it (harmless), so a box becomes a
node only cut to the limits: each parameter's range cut (its sheet over a smaller
convex range is still one sheet), every other joint's range inside the limits, else
the box is halved in its parameters and its sheet enclosed again over each half
(:meth:`_System.enclose`, :func:`sheets`).

Everything that is claimed rests on interval evaluations (:mod:`cuik.core.interval`,
the solver's tapes): the floats only steer (the Newton projections, the choice of the
midpoint, the route).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cuik.core import interval as iv

from .plan import Plan, _periodic, _turn

#: the largest step in the parameters between two points of a densified path
DENSE_STEP = 0.05
#: the half-width, relative to ``1 + |x|``, of the box the Krawczyk test proves a configuration in
POINT_RADIUS = 1e-10
#: every configuration of a path closes the loop to this (the largest equation's residual)
RESIDUAL = 1e-9
#: Newton iterations of a projection on f = 0
NEWTON = 12
#: a point is located in a box within this (before it is proved there)
LOCATE_TOL = 1e-9
#: boxes that may touch in the union of a proof are joined within this (more joins: a weaker, sound proof)
TOUCH_TOL = 1e-12
TWO_PI = 2.0 * math.pi
#: halvings of a certified box that reaches past a limit along a joint that is not its parameter
CUT_DEPTH = 3
#: halvings of a node on which the inputs' minor is not proved regular
SIGN_DEPTH = 6


@dataclass
class Sheet:
    """A node of the graph: a certified manifold box (cut to the limits), its parameters,
    the index of the box in ``result.manifold`` and the proved sign of the inputs' minor
    on it (``0``: not asked, or not proved)."""

    lo: np.ndarray
    hi: np.ndarray
    parameters: tuple[int, ...]
    box: int
    sign: int = 0

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)


# -- boxes cut to the limits ------------------------------------------------------

def _two_pi_times(k: int) -> tuple[float, float]:
    """An enclosure of ``2πk`` (exact ``0`` for ``k = 0``)."""
    if k not in _SHIFTS:
        kk = np.array(float(k))
        lo, hi = iv.mul(kk, kk, np.array(iv.TWO_PI[0]), np.array(iv.TWO_PI[1]))
        _SHIFTS[k] = (float(lo), float(hi)) if k else (0.0, 0.0)
    return _SHIFTS[k]


_SHIFTS: dict = {}


def _shift_bounds(a: float, b: float, k: int) -> tuple[float, float]:
    """An enclosure of ``[a + 2πk, b + 2πk]`` from inside (``lo`` rounded up, ``hi`` down):
    every value of the result is in the exact interval."""
    if k == 0:
        return a, b
    slo, shi = _two_pi_times(k)
    return float(iv.up(a + shi)), float(iv.down(b + slo))


def _outer_bounds(a: float, b: float, k: int) -> tuple[float, float]:
    """An enclosure of ``[a + 2πk, b + 2πk]`` from outside."""
    if k == 0:
        return a, b
    slo, shi = _two_pi_times(k)
    return float(iv.down(a + slo)), float(iv.up(b + shi))


def _pieces_1d(a, b, lo, hi, periodic: bool, outward: bool):
    """The pieces of ``[a, b]`` inside ``[lo, hi] + 2πk`` (``k = 0`` unless periodic), in
    ``[a, b]``'s own frame."""
    out = []
    for k in ((-2, -1, 0, 1, 2) if periodic else (0,)):
        if k and (b < lo + TWO_PI * k - 1.0 or a > hi + TWO_PI * k + 1.0):
            continue
        s_lo, s_hi = (_outer_bounds if outward else _shift_bounds)(lo, hi, k)
        p, q = max(a, s_lo), min(b, s_hi)
        if p <= q:
            out.append((p, q))
    return out


def _cut(lo, hi, limits_lo, limits_hi, periodic, cols, outward: bool):
    """The boxes of ``[lo, hi]`` inside the limits along ``cols``: a list of ``(lo, hi)``."""
    pieces = [(np.array(lo, dtype=float), np.array(hi, dtype=float))]
    for j in cols:
        out = []
        for plo, phi in pieces:
            for p, q in _pieces_1d(plo[j], phi[j], limits_lo[j], limits_hi[j], j in periodic, outward):
                a, b = plo.copy(), phi.copy()
                a[j], b[j] = p, q
                out.append((a, b))
        pieces = out
    return pieces


def limited_columns(store, limits_lo, limits_hi) -> list[int]:
    """The unknowns whose limits are narrower than their range (the others are not cut)."""
    lo0, hi0 = store.initial_box()
    return [j for j in range(len(lo0)) if limits_lo[j] > lo0[j] or limits_hi[j] < hi0[j]]


def sheets(store, result, limits_lo=None, limits_hi=None, *, depth: int = CUT_DEPTH, inputs=(),
           sign_depth: int = SIGN_DEPTH) -> list[Sheet]:
    """The nodes: every certified manifold box of ``result``, cut to the limits.

    A box's parameter ranges are cut to the limits (modulo 2π for a whole-turn angle:
    maybe in two pieces, each a node; rounded inward). A box whose range along
    another, limited joint leaves the limits (its sheet may leave them) is halved
    along each parameter, each half's other joints enclosed again over it
    (:meth:`_System.enclose`: the sheet over a smaller parameter range, in a smaller
    box), ``depth`` times at most; what still leaves the limits is left out.

    With ``inputs`` each node gets the proved sign of ``det J_{-inputs}`` over it
    (:func:`minor_signs`); a node where it is not proved is halved along its widest
    parameter and enclosed again, ``sign_depth`` times at most (next to the singular
    set the nodes get smaller); the last ones keep the sign 0.
    """
    periodic = set(_periodic(store))
    if limits_lo is None:
        limits_lo, limits_hi = store.initial_box()
    limits_lo, limits_hi = np.asarray(limits_lo, dtype=float), np.asarray(limits_hi, dtype=float)
    cols = limited_columns(store, limits_lo, limits_hi)
    n = len(store.variables)
    system = None
    out = []
    todo = [(b.lo, b.hi, tuple(int(j) for j in b.parameters), k, 0, 0) for k, b in enumerate(result.manifold)]
    while todo:
        halves = []
        accepted = []
        for lo, hi, par, k, cuts, splits in todo:
            if not _inside_limits(lo, hi, par, cols, limits_lo, limits_hi, periodic):
                if cuts < depth and _may_meet_limits(lo, hi, cols, limits_lo, limits_hi, periodic):
                    halves += [(a, b, par, k, cuts + 1, splits) for a, b in _halves(lo, hi, par)]
                continue
            for a, b in _cut(lo, hi, limits_lo, limits_hi, periodic, [j for j in cols if j in par], False):
                if all(b[j] > a[j] for j in par):
                    accepted.append((Sheet(a, b, par, k), cuts, splits))
        if inputs and accepted:
            signs = minor_signs(store, np.array([t[0].lo for t in accepted]).reshape(-1, n),
                                np.array([t[0].hi for t in accepted]).reshape(-1, n), inputs)
            for (node, cuts, splits), sign in zip(accepted, signs):
                node.sign = int(sign)
                if sign or splits >= sign_depth:
                    out.append(node)
                    continue
                p = max(node.parameters, key=lambda j: node.hi[j] - node.lo[j])
                halves += [(a, b, node.parameters, node.box, cuts, splits + 1)
                           for a, b in _halves(node.lo, node.hi, (p,))]
        else:
            out += [t[0] for t in accepted]
        if not halves:
            break
        if system is None:
            system = _System(store)
        todo = []
        for par in {h[2] for h in halves}:
            group = [h for h in halves if h[2] == par]
            lo, hi = system.enclose(np.array([h[0] for h in group]), np.array([h[1] for h in group]), par)
            for h, a, b in zip(group, lo, hi):
                if np.all(a <= b):
                    todo.append((a, b, *h[2:]))
    return out


def _may_meet_limits(lo, hi, cols, limits_lo, limits_hi, periodic) -> bool:
    """The box reaches into the limits along every limited joint (rounded outward)."""
    return all(_pieces_1d(lo[j], hi[j], limits_lo[j], limits_hi[j], j in periodic, outward=True) for j in cols)


def _inside_limits(lo, hi, par, cols, limits_lo, limits_hi, periodic) -> bool:
    """The box's range along every limited joint that is not a parameter lies in the limits."""
    for j in cols:
        if j in par:
            continue
        p = _pieces_1d(lo[j], hi[j], limits_lo[j], limits_hi[j], j in periodic, outward=False)
        if not any(a == lo[j] and c == hi[j] for a, c in p):
            return False
    return True


def _halves(lo, hi, par):
    """The ``2^d`` boxes of ``[lo, hi]`` halved along each parameter."""
    out = [(np.array(lo, dtype=float), np.array(hi, dtype=float))]
    for j in par:
        mid = 0.5 * (lo[j] + hi[j])
        nxt = []
        for a, b in out:
            a1, b1, a2, b2 = a.copy(), b.copy(), a.copy(), b.copy()
            b1[j], a2[j] = mid, mid
            nxt += [(a1, b1), (a2, b2)]
        out = nxt
    return out


# -- pairs of boxes that may meet (modulo 2π) --------------------------------------

def candidate_pairs(lo, hi, periodic, tol=0.0):
    """The pairs ``(a, b, k)`` (``a < b``, ``k`` an integer vector) such that box ``a`` meets box
    ``b`` shifted by ``2πk`` (within ``tol``, in floats), each once.

    The boxes are hashed into a uniform grid over every joint (cells the 99th
    percentile of the boxes' widths, a whole number of them per turn along a whole-turn
    angle, whose cells wrap): two boxes that meet share a cell; the pairs sharing one
    are compared in full.
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    N, n = lo.shape
    none = (np.zeros(0, int), np.zeros(0, int), np.zeros((0, n), int))
    if N < 2:
        return none
    periodic = set(periodic)
    size = np.maximum(np.quantile(hi - lo + 2 * tol, 0.99, axis=0), 1e-12)
    origin = np.min(lo, axis=0) - tol
    count = np.zeros(n, dtype=np.int64)
    for j in range(n):
        if j in periodic:
            count[j] = max(1, int(TWO_PI // size[j]))
            size[j] = TWO_PI / count[j]
            origin[j] = -math.pi
    first = np.floor((lo - tol - origin) / size).astype(np.int64)
    last = np.floor((hi + tol - origin) / size).astype(np.int64)
    for j in range(n):
        if j not in periodic:
            count[j] = int(last[:, j].max()) + 1
    span = last - first + 1
    # every (box, cell) entry: the cells of a box are the product of its ranges
    total = np.prod(span, axis=1)
    box = np.repeat(np.arange(N), total)
    rank = np.arange(len(box)) - np.repeat(np.cumsum(total) - total, total)
    cell = np.zeros((len(box), n), dtype=np.int64)
    for j in range(n):
        sj = span[box, j]
        cell[:, j] = first[box, j] + rank % sj
        rank //= sj
    wraps = np.zeros_like(cell)
    for j in periodic:
        wraps[:, j] = np.floor_divide(cell[:, j], count[j])
        cell[:, j] -= wraps[:, j] * count[j]
    key = np.zeros(len(box), dtype=np.int64)
    for j in range(n):
        key = key * count[j] + cell[:, j]
    order = np.argsort(key, kind="stable")
    key, box, wraps = key[order], box[order], wraps[order]
    base = 2 * 2 * int(np.max(np.abs(wraps), initial=0)) + 1      # every k_j in [-(base-1)/2, (base-1)/2]
    radix = base ** n
    if float(N) * N * radix > 2.0 ** 62:
        raise ValueError("too many boxes to pair")
    found = []
    for o in range(1, len(key)):
        same = key[:-o] == key[o:]
        if not same.any():
            break
        e = np.nonzero(same)[0]
        a, b = box[e], box[e + o]
        k = wraps[e] - wraps[e + o]                    # raw_a ≈ raw_b + 2π(wraps_a - wraps_b)
        keep = a != b
        a, b, k = a[keep], b[keep], k[keep]
        swap = a > b
        a, b = np.where(swap, b, a), np.where(swap, a, b)
        k = np.where(swap[:, None], -k, k)
        ok = _meet(lo[a], hi[a], lo[b], hi[b], k, tol)[0]
        code = np.zeros(int(ok.sum()), dtype=np.int64)
        for j in range(n):
            code = code * base + (k[ok, j] + base // 2)
        found.append(np.unique((a[ok].astype(np.int64) * N + b[ok]) * radix + code))
    if not found:
        return none
    rows = np.unique(np.concatenate(found))
    code, pair = rows % radix, rows // radix
    k = np.zeros((len(rows), n), dtype=int)
    for j in reversed(range(n)):
        k[:, j] = code % base - base // 2
        code //= base
    return (pair // N).astype(int), (pair % N).astype(int), k


def _meet(lo_a, hi_a, lo_b, hi_b, k, tol=0.0):
    """``(mask, ilo, ihi)``: box ``a`` meets box ``b + 2πk`` (floats), and the intersection."""
    s = k * TWO_PI
    ilo = np.maximum(lo_a, lo_b + s)
    ihi = np.minimum(hi_a, hi_b + s)
    return np.all(ilo <= ihi + tol, axis=1), ilo, ihi


def box_components(lo, hi, periodic, tol=TOUCH_TOL) -> np.ndarray:
    """The connected component of each box in the union of the closed boxes (modulo 2π
    along ``periodic``), boxes within ``tol`` taken as touching: ``(N,)`` labels."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    N = len(lo)
    if N == 0:
        return np.zeros(0, dtype=int)
    a, b, _ = candidate_pairs(lo, hi, periodic, tol)      # the pairs that meet within tol
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(N, N))
    return connected_components(graph, directed=False)[1]


# -- configurations proved on a sheet -------------------------------------------------

class _System:
    """``f``, ``J`` (the solver's tapes: floats and rigorous intervals) of a store's loop equations."""

    def __init__(self, store):
        from cuik.core.manifold import ParametricKrawczyk

        self.test = ParametricKrawczyk.from_store(store)
        if self.test is None:
            raise ValueError("a manifold needs fewer loop equations than unknowns")
        self.m, self.n = self.test.m, self.test.n

    def residual(self, x) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        return np.max(np.abs(self.test.point_values(x)), axis=1)

    def project(self, x, free):
        """Newton on ``f = 0`` moving only the columns ``free`` (``m`` of them), from each row of ``x``."""
        x = np.array(np.atleast_2d(x), dtype=float)
        free = list(free)
        for _ in range(NEWTON):
            F = self.test.point_values(x)
            if not np.all(np.isfinite(F)):
                break
            if np.max(np.abs(F), initial=0.0) < 1e-15:
                break
            J = self.test.point_jacobian(x)[:, :, free]
            with np.errstate(all="ignore"):
                try:
                    d = np.linalg.solve(J, F[:, :, None])[:, :, 0]
                except np.linalg.LinAlgError:
                    d = np.stack([np.linalg.lstsq(a, f, rcond=None)[0] for a, f in zip(J, F)])
            d = np.where(np.isfinite(d), d, 0.0)
            x[:, free] -= d
        return x

    def enclose(self, lo, hi, par):
        """The sheet over each box's parameter range, in a tighter box: rows of ``[lo, hi]``
        (``(B, n)``) are sub-boxes (in the parameters ``par``) of certified boxes with those
        parameters, so over ``P`` the sheet lies in ``U``; it lies in the Krawczyk operator
        ``K = ũ - C·f(p̃, ũ) - C·J_P(X)·(P - p̃) + (I - C·J_U(X))·(U - ũ)`` too (the
        mean-value theorem, every bound rounded outward). Returns ``P × (U ∩ K)`` (empty
        rows, ``lo > hi``, where the sheet misses the box)."""
        lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
        par = list(par)
        free = [j for j in range(self.n) if j not in par]
        x = iv.midpoint(lo, hi)
        x = self.project(x, free)
        bad = ~np.all((lo <= x) & (x <= hi), axis=1)
        x[bad] = iv.midpoint(lo[bad], hi[bad])
        A = self.test.point_jacobian(x)[:, :, free]
        out_lo, out_hi = lo.copy(), hi.copy()
        with np.errstate(all="ignore"):
            good = np.isfinite(A).all(axis=(1, 2)) & (np.abs(np.linalg.det(A)) > 0)
        idx = np.nonzero(good)[0]
        if not len(idx):
            return out_lo, out_hi
        C = np.linalg.inv(A[idx])
        xl = x[idx]
        flo, fhi = self.test.values(xl, xl)
        cf_lo, cf_hi = _matvec(C, flo, fhi)
        jlo, jhi = self.test.jacobian(lo[idx], hi[idx])
        # C·J_P multiplied out first: the sheet's slope over the parameters
        plo, phi = _cmatmul(C, jlo[:, :, par], jhi[:, :, par])
        dplo, dphi = iv.sub(lo[idx][:, par], hi[idx][:, par], xl[:, par], xl[:, par])
        slo, shi = _imatvec(plo, phi, dplo, dphi)
        ulo, uhi = _cmatmul(C, jlo[:, :, free], jhi[:, :, free])
        eye = np.eye(len(free))[None]
        elo, ehi = iv.sub(eye, eye, ulo, uhi)
        u = xl[:, free]
        dulo, duhi = iv.sub(lo[idx][:, free], hi[idx][:, free], u, u)
        mlo, mhi = _imatvec(elo, ehi, dulo, duhi)
        klo, khi = iv.sub(u, u, cf_lo, cf_hi)
        klo, khi = iv.sub(klo, khi, slo, shi)
        klo, khi = iv.add(klo, khi, mlo, mhi)
        sub_lo, sub_hi = out_lo[idx], out_hi[idx]
        sub_lo[:, free] = np.maximum(sub_lo[:, free], klo)
        sub_hi[:, free] = np.minimum(sub_hi[:, free], khi)
        out_lo[idx], out_hi[idx] = sub_lo, sub_hi
        return out_lo, out_hi

    def prove(self, x, free):
        """The interval Krawczyk test at each row of ``x`` with the columns not in ``free``
        held exactly: ``(ok, lo, hi)``, ``ok`` where a configuration with those held values
        is proved to exist, unique, in ``[lo, hi]`` (``x ± 1e-10 (1 + |x|)`` along ``free``)."""
        x = np.array(np.atleast_2d(x), dtype=float)
        B = len(x)
        free = np.array(list(free), dtype=int)
        r = POINT_RADIUS * (1.0 + np.abs(x[:, free]))
        Xlo, Xhi = x.copy(), x.copy()
        Xlo[:, free] -= r
        Xhi[:, free] += r
        ok = np.zeros(B, dtype=bool)
        A = self.test.point_jacobian(x)[:, :, free]
        with np.errstate(all="ignore"):
            good = np.isfinite(A).all(axis=(1, 2)) & (np.abs(np.linalg.det(A)) > 0)
        if not good.any():
            return ok, Xlo, Xhi
        idx = np.nonzero(good)[0]
        C = np.linalg.inv(A[idx])
        flo, fhi = self.test.values(x[idx], x[idx])
        jlo, jhi = self.test.jacobian(Xlo[idx], Xhi[idx])
        jlo, jhi = jlo[:, :, free], jhi[:, :, free]
        cf_lo, cf_hi = _matvec(C, flo, fhi)
        slo, shi = _cmatmul(C, jlo, jhi)
        eye = np.eye(len(free))[None]
        elo, ehi = iv.sub(eye, eye, slo, shi)                     # I - C·J_U(X)
        u = x[idx][:, free]
        dlo, dhi = iv.sub(Xlo[idx][:, free], Xhi[idx][:, free], u, u)
        mlo, mhi = _imatvec(elo, ehi, dlo, dhi)
        klo, khi = iv.sub(u, u, cf_lo, cf_hi)
        klo, khi = iv.add(klo, khi, mlo, mhi)
        inside = np.all((klo > Xlo[idx][:, free]) & (khi < Xhi[idx][:, free]), axis=1)
        ok[idx] = inside
        return ok, Xlo, Xhi


def _matvec(C, vlo, vhi):
    """``C·[v]``: float matrices ``(B, r, c)`` by interval vectors ``(B, c)``, rounded outward."""
    plo, phi = iv.mul(C, C, vlo[:, None, :], vhi[:, None, :])
    slo, shi = plo[:, :, 0], phi[:, :, 0]
    for t in range(1, plo.shape[2]):
        slo, shi = iv.add(slo, shi, plo[:, :, t], phi[:, :, t])
    return slo, shi


def _cmatmul(C, alo, ahi):
    """``C·[A]``: float matrices ``(B, r, k)`` by interval matrices ``(B, k, c)``, rounded outward."""
    plo, phi = iv.mul(C[:, :, :, None], C[:, :, :, None], alo[:, None, :, :], ahi[:, None, :, :])
    slo, shi = plo[:, :, 0, :], phi[:, :, 0, :]
    for t in range(1, plo.shape[2]):
        slo, shi = iv.add(slo, shi, plo[:, :, t, :], phi[:, :, t, :])
    return slo, shi


def _imatvec(alo, ahi, vlo, vhi):
    """``[A]·[v]``: interval matrices by interval vectors, rounded outward."""
    plo, phi = iv.mul(alo, ahi, vlo[:, None, :], vhi[:, None, :])
    slo, shi = plo[:, :, 0], phi[:, :, 0]
    for t in range(1, plo.shape[2]):
        slo, shi = iv.add(slo, shi, plo[:, :, t], phi[:, :, t])
    return slo, shi


def _within(Xlo, Xhi, lo, hi, k):
    """``(B,)``: ``[Xlo, Xhi] - 2πk`` (rounded outward where ``k ≠ 0``) lies in ``[lo, hi]``."""
    Xlo, Xhi = np.array(Xlo, dtype=float), np.array(Xhi, dtype=float)
    k = np.broadcast_to(np.asarray(k, dtype=int), Xlo.shape)
    shifted = k != 0
    if shifted.any():
        kk = k.astype(float)
        slo, shi = iv.mul(kk, kk, np.full(kk.shape, iv.TWO_PI[0]), np.full(kk.shape, iv.TWO_PI[1]))
        a, b = iv.sub(Xlo, Xhi, slo, shi)
        Xlo, Xhi = np.where(shifted, a, Xlo), np.where(shifted, b, Xhi)
    return np.all((lo <= Xlo) & (Xhi <= hi), axis=-1)


def _frame(x, lo, hi, periodic, tol=LOCATE_TOL):
    """``(inside, k)``: ``x - 2πk`` lies in ``[lo, hi]`` within ``tol`` (per box, ``k`` per joint)."""
    x = np.asarray(x, dtype=float)
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    k = np.zeros(lo.shape, dtype=int)
    for j in periodic:
        k[:, j] = np.floor((x[j] - lo[:, j] + tol) / TWO_PI).astype(int)
    y = x[None] - k * TWO_PI
    return np.all((lo - tol <= y) & (y <= hi + tol), axis=1), k


@dataclass
class Edge:
    """Boxes ``a`` and ``b`` share the configuration ``point`` (in ``a``'s frame; ``point -
    2πk`` in ``b``'s), proved in both."""

    a: int
    b: int
    k: np.ndarray
    point: np.ndarray


def edges(system: _System, nodes: list[Sheet], periodic) -> list[Edge]:
    """The pairs of nodes proved to share a configuration (:class:`Edge`)."""
    if len(nodes) < 2:
        return []
    lo = np.array([s.lo for s in nodes])
    hi = np.array([s.hi for s in nodes])
    a, b, k = candidate_pairs(lo, hi, periodic)
    if not len(a):
        return []
    _, ilo, ihi = _meet(lo[a], hi[a], lo[b], hi[b], k)
    found = np.zeros(len(a), dtype=bool)
    points = np.zeros((len(a), lo.shape[1]))
    n = lo.shape[1]
    for side in (0, 1):                     # hold a's parameters, then b's
        todo = np.nonzero(~found)[0]
        if not len(todo):
            break
        owners = (a if side == 0 else b)[todo]
        keys = [nodes[o].parameters for o in owners]
        for par in set(keys):
            sel = todo[np.array([kk == par for kk in keys])]
            free = [j for j in range(n) if j not in par]
            x0 = 0.5 * (ilo[sel] + ihi[sel])
            x = system.project(x0, free)
            ok, Xlo, Xhi = system.prove(x, free)
            ok &= system.residual(x) <= RESIDUAL
            ok &= _within(Xlo, Xhi, lo[a[sel]], hi[a[sel]], 0)
            ok &= _within(Xlo, Xhi, lo[b[sel]], hi[b[sel]], k[sel])
            found[sel[ok]] = True
            points[sel[ok]] = x[ok]
    return [Edge(int(a[i]), int(b[i]), k[i].copy(), points[i].copy()) for i in np.nonzero(found)[0]]


def locate(system: _System, nodes: list[Sheet], x, periodic):
    """The nodes whose sheet is proved to hold the configuration of ``x`` (projected with
    the node's parameters held): ``[(node, k)]``, ``x - 2πk`` in the node's frame."""
    if not nodes:
        return []
    lo = np.array([s.lo for s in nodes])
    hi = np.array([s.hi for s in nodes])
    inside, k = _frame(x, lo, hi, periodic)
    out = []
    n = lo.shape[1]
    for i in np.nonzero(inside)[0]:
        free = [j for j in range(n) if j not in nodes[i].parameters]
        y = np.asarray(x, dtype=float) - k[i] * TWO_PI
        y = system.project(y[None], free)
        ok, Xlo, Xhi = system.prove(y, free)
        if ok[0] and system.residual(y)[0] <= RESIDUAL and _within(Xlo, Xhi, lo[i], hi[i], 0)[0]:
            out.append((int(i), k[i].copy()))
    return out


# -- the plan --------------------------------------------------------------------------

def _distance(p, q, periodic) -> float:
    d = np.asarray(q, dtype=float) - np.asarray(p, dtype=float)
    for j in periodic:
        d[j] = math.remainder(d[j], TWO_PI)
    return float(np.linalg.norm(d))


def _route(nodes, found, starts, goals, periodic):
    """Dijkstra over the nodes (weights: the distance of the box centres): the nodes of the
    shortest chain from a start node to a goal node, or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    N = len(nodes)
    S, G = N, N + 1
    rows, cols, w = [], [], []
    for e in found:
        rows.append(e.a)
        cols.append(e.b)
        w.append(_distance(nodes[e.a].centre, nodes[e.b].centre, periodic) + 1e-12)
    for i, _ in starts:
        rows.append(S)
        cols.append(i)
        w.append(1e-12)
    for i, _ in goals:
        rows.append(i)
        cols.append(G)
        w.append(1e-12)
    graph = coo_matrix((w + w, (rows + cols, cols + rows)), shape=(N + 2, N + 2)).tocsr()
    dist, pred = dijkstra(graph, indices=S, return_predecessors=True)
    if not np.isfinite(dist[G]):
        return None
    chain = [G]
    while chain[-1] != S:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    return chain[1:-1]


def _densify(system, node: Sheet, p, q, step):
    """Configurations on ``node``'s sheet from ``p`` to ``q`` (both in its frame): the
    parameters on the segment between theirs, the rest by Newton; only those proved in
    the box and closing the loop are kept. ``(points, ok)``, ``p`` left out, ``q`` last,
    ``ok`` False when some were left out."""
    par = list(node.parameters)
    free = [j for j in range(len(p)) if j not in node.parameters]
    span = float(np.max(np.abs(q[par] - p[par]))) if par else 0.0
    count = max(1, int(math.ceil(span / step)))
    t = np.arange(1, count)[:, None] / count
    if not len(t):
        return np.asarray(q, dtype=float)[None], True
    x = p[None] + t * (q - p)[None]
    x[:, par] = np.clip(x[:, par], node.lo[par], node.hi[par])
    x = system.project(x, free)
    ok, Xlo, Xhi = system.prove(x, free)
    ok &= system.residual(x) <= RESIDUAL
    ok &= _within(Xlo, Xhi, node.lo, node.hi, 0)
    return np.concatenate([x[ok], np.asarray(q, dtype=float)[None]]), bool(np.all(ok))


def minor_signs(store, lo, hi, inputs) -> np.ndarray:
    """The proved sign of ``det J_{-inputs}`` over each box ``[lo, hi]`` (``(B, n)``; ``0``: not
    proved): :func:`mechanisms.singular.regular_sign` of the interval minor."""
    from .singular import interval_matrix, jacobian, regular_sign

    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    out = np.zeros(len(lo), dtype=int)
    if not len(lo):
        return out
    J = jacobian(store)
    cols = [c for c in range(J.shape[1]) if c not in set(inputs)]
    entries = J[:, cols].tolist()
    symbols = store.as_sympy().symbols
    for a in range(0, len(lo), 4096):
        mlo, mhi = interval_matrix(entries, symbols, lo[a:a + 4096], hi[a:a + 4096])
        out[a:a + 4096] = regular_sign(mlo, mhi)
    return out


def _components_of(lo, hi, labels, x, periodic) -> set[int]:
    if not len(lo):
        return set()
    inside, _ = _frame(x, lo, hi, periodic, LOCATE_TOL)
    return {int(c) for c in labels[inside]}


def _cover_boxes(store, result, limits_lo, limits_hi):
    """Every box of the solve (certified, boundary, unknown), cut to the limits (rounded
    outward: the union holds every configuration in the limits): ``(lo, hi, source)``,
    ``source`` the index in ``result.manifold`` or ``-1``."""
    periodic = set(_periodic(store))
    cols = limited_columns(store, limits_lo, limits_hi)
    lo, hi, src = [], [], []
    boxes = [(b.lo, b.hi, i) for i, b in enumerate(result.manifold)]
    boxes += [(np.asarray(a, dtype=float), np.asarray(b, dtype=float), -1)
              for a, b, _ in list(result.unknown) + list(result.boundary)]
    for a, b, i in boxes:
        for p, q in _cut(a, b, limits_lo, limits_hi, periodic, cols, True):
            lo.append(p)
            hi.append(q)
            src.append(i)
    n = len(store.variables)
    return np.array(lo).reshape(-1, n), np.array(hi).reshape(-1, n), np.array(src, dtype=int)


def plan_surface(store, result, start, goal, *, limits=None, avoid_singular: bool = False, inputs=(),
                 step: float = DENSE_STEP) -> Plan:
    """A certified path from ``start`` to ``goal`` on the ``d``-manifold ``f = 0``, a proof that
    there is none, or undecided (:class:`mechanisms.plan.Plan`).

    Parameters
    ----------
    store : ConstraintStore
        ``m`` loop equations in ``n = m + d`` unknowns, ``d ≥ 1``.
    result : SolveResult
        A solve of ``store`` with manifold boxes, from the limits' box.
    start, goal : arrays ``(n,)``
        Configurations (closing the loop), inside the limits.
    limits : pair of arrays, optional
        The box ``result`` was solved in (default the store's ranges).
    avoid_singular : bool
        With ``inputs``: no output singularity (``det J_{-inputs} = 0``) on the path.
    inputs : sequence of int
        ``d`` input joints.
    step : float
        The densified path's largest step in the parameters.

    Examples
    --------
    Three whole-turn angles and ``cos c + cos a cos b / 4 = 1/2``: two tori (two degrees
    of freedom), ``c = ±acos(1/2 - cos a cos b / 4)``. A path on the upper one, around it;
    none from it to the lower one:

    >>> import math
    >>> from cuik import ConstraintStore, Solver
    >>> store = ConstraintStore()
    >>> _ = [store.add_variable(v, -math.pi, math.pi, periodic=True) for v in "abc"]
    >>> store.add_equation("cos(c) + 0.25*cos(a)*cos(b) = 0.5")
    >>> result = Solver(store).solve()
    >>> def upper(a, b):
    ...     return [a, b, math.acos(0.5 - 0.25 * math.cos(a) * math.cos(b))]
    >>> p = plan_surface(store, result, upper(0, 0), upper(3, -2.5))
    >>> p.verdict, max(abs(math.cos(c) + 0.25 * math.cos(a) * math.cos(b) - 0.5) for a, b, c in p.points) < 1e-12
    ('path', True)
    >>> plan_surface(store, result, upper(0, 0), [0, 0, -upper(0, 0)[2]]).verdict
    'no-path'
    """
    periodic = _periodic(store)
    n = len(store.variables)
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if limits is None:
        limits = store.initial_box()
    llo, lhi = (np.asarray(a, dtype=float) for a in limits)
    system = _System(store)
    empty = np.zeros((0, n))
    for which, x in (("start", start), ("goal", goal)):
        if not _frame(x, llo[None], lhi[None], periodic, LOCATE_TOL)[0][0]:
            return Plan("undecided", f"the {which} is outside the limits", empty)
    complete = result.status.value == "solved" and not result.unfinished
    clo, chi, csrc = _cover_boxes(store, result, llo, lhi)
    labels = box_components(clo, chi, periodic)
    c1, c2 = (_components_of(clo, chi, labels, x, periodic) for x in (start, goal))
    stats = {"manifold_boxes": len(result.manifold), "cover_components": int(labels.max(initial=-1) + 1)}
    if complete and c1 and c2 and not (c1 & c2):
        return Plan("no-path", f"the two configurations lie in different connected components of the complete "
                               f"cover ({stats['cover_components']} components of {len(clo)} boxes cut to the "
                               "limits): no motion inside the joint ranges joins them", empty,
                    components=(c1, c2), stats=stats)
    if not c1 or not c2:
        which = "start" if not c1 else "goal"
        return Plan("undecided", f"the {which} is in no box of the cover"
                    + ("" if complete else " (the solve was cut short)"), empty, components=(c1, c2), stats=stats)
    guard = bool(avoid_singular and inputs)
    nodes = sheets(store, result, llo, lhi, inputs=inputs if guard else ())
    starts, goals = locate(system, nodes, start, periodic), locate(system, nodes, goal, periodic)
    stats["nodes"] = len(nodes)
    if guard:
        s1 = {nodes[i].sign for i, _ in starts} - {0}
        s2 = {nodes[i].sign for i, _ in goals} - {0}
        if len(s1) == 1 and len(s2) == 1 and s1 != s2:
            drive = ",".join(store.names[j] for j in inputs)
            return Plan("no-path", f"the minor det J_-{drive} is proved of opposite signs at the two "
                                   "configurations: every motion between them passes an output singularity",
                        empty, components=(c1, c2), stats=stats)
        sign = next(iter(s1)) if len(s1) == 1 else 0
        starts = [(i, k) for i, k in starts if nodes[i].sign == sign != 0]
        goals = [(i, k) for i, k in goals if nodes[i].sign == sign != 0]
        keep = [i for i, s in enumerate(nodes) if s.sign == sign != 0]
    else:
        keep = list(range(len(nodes)))
    if not starts or not goals:
        which = "start" if not starts else "goal"
        why = ("in no certified box on which the inputs' minor is proved regular (next to an output singularity)"
               if guard else "in no certified box inside the limits (next to a singular point or a limit)")
        return Plan("undecided", f"the {which} is {why}", empty, components=(c1, c2), stats=stats)
    index = {old: new for new, old in enumerate(keep)}
    sub = [nodes[i] for i in keep]
    starts = [(index[i], k) for i, k in starts]
    goals = [(index[i], k) for i, k in goals]
    found = edges(system, sub, periodic)
    stats["edges"] = len(found)
    chain = _route(sub, found, starts, goals, periodic)
    if chain is None:
        if guard:
            verdict = _separated_by_sign(store, clo, chi, inputs, sign, start, goal, periodic)
            if verdict is not None and complete:
                return Plan("no-path", verdict, empty, components=(c1, c2), stats=stats)
        return Plan("undecided", "no chain of certified boxes joins them" + (
            " without an output singularity (not proved impossible)" if guard else
            " (not proved impossible: the cover's components are joined)"), empty, components=(c1, c2),
            stats=stats)
    return _path(system, sub, found, chain, starts, goals, start, goal, periodic, step, (c1, c2), stats)


def _separated_by_sign(store, clo, chi, inputs, sign, start, goal, periodic):
    """A reason when the two are apart in the union of the boxes that may hold a
    configuration of the minor's sign ``sign`` (every box of the cover but those on which
    the minor is proved of the other sign), else None."""
    if not sign:
        return None
    keep = minor_signs(store, clo, chi, inputs) != -sign
    labels = box_components(clo[keep], chi[keep], periodic)
    c1 = _components_of(clo[keep], chi[keep], labels, start, periodic)
    c2 = _components_of(clo[keep], chi[keep], labels, goal, periodic)
    if c1 and c2 and not (c1 & c2):
        return ("no motion keeps the inputs' minor of one sign from one to the other: they lie in different "
                "components of the union of the boxes not proved of the other sign")
    return None


def _path(system, nodes, found, chain, starts, goals, start, goal, periodic, step, components, stats):
    """The configurations of the chain of nodes, densified on each node's sheet."""
    by_pair = {}
    for e in found:
        by_pair.setdefault((e.a, e.b), e)
    start_k = dict((i, k) for i, k in starts)
    goal_k = dict((i, k) for i, k in goals)
    # each node's entry and exit point, in its own frame
    points, boxes = [np.asarray(start, dtype=float)], []
    current = np.asarray(start, dtype=float) - start_k[chain[0]] * TWO_PI
    proved = True
    for pos, i in enumerate(chain):
        if pos + 1 < len(chain):
            j = chain[pos + 1]
            if (i, j) in by_pair:
                e = by_pair[(i, j)]
                exit_i, enter_j = e.point, e.point - e.k * TWO_PI
            else:
                e = by_pair[(j, i)]
                exit_i, enter_j = e.point - e.k * TWO_PI, e.point
        else:
            exit_i = np.asarray(goal, dtype=float) - goal_k[i] * TWO_PI
            enter_j = None
        # the two points in node i's frame (the entry may sit 2π off after the previous step)
        exit_i = _turn(exit_i, current, periodic)
        pts, ok = _densify(system, nodes[i], current, exit_i, step)
        proved &= ok
        for p in pts:
            points.append(_turn(p, points[-1], periodic))
            boxes.append((nodes[i].lo.copy(), nodes[i].hi.copy()))
        if enter_j is not None:
            current = enter_j
    pts = np.array(points)
    pts[-1] = _turn(np.asarray(goal, dtype=float), pts[-2] if len(pts) > 1 else pts[-1], periodic)
    stats = dict(stats, boxes_on_path=len(chain), densified=bool(proved))
    reason = f"a path through {len(chain)} certified boxes, consecutive ones sharing a proved configuration"
    if not proved:
        reason += " (some densified points could not be proved in their box and were left out)"
    return Plan("path", reason, pts, boxes, [], components, stats)
