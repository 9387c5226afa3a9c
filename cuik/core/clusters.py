"""Clusters: solution boxes that touch or overlap, their hulls, and their certification.

Boxes that share a point are one cluster (modulo 2π for a whole-turn angle); a
cluster whose ε-inflated hull passes the interval Newton test holds exactly one
solution and is certified.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from . import interval as iv
from .newton import Krawczyk
from .result import Cluster

#: a periodic variable, ``(column, lo, hi)`` with ``hi - lo`` one whole turn
Periodic = tuple[int, float, float]


def group_boxes(boxes_lo, boxes_hi, periodic: Sequence[Periodic] = (), *,
                deadline: float | None = None, method: str = "auto") -> list[list[int]] | None:
    """Group boxes that touch or overlap: the connected components of the relation
    "the two boxes share a point", in ``O(S log S)`` for boxes spread along an axis.

    Sort-and-sweep: the boxes are sorted by their lower bound on the axis along
    which they are most spread out (hull width over median box width); a box can
    only meet the boxes that start on that axis before it ends (a contiguous run
    in that order, found by binary search), and only those pairs are compared in
    full, in numpy blocks; the components of the touching pairs come from
    scipy's ``connected_components``. ``periodic`` lists ``(j, lo, hi)`` for angles whose domain
    ``[lo, hi]`` is one whole turn: there a box touching ``lo`` also touches a box
    touching ``hi``. Such a box enters the sweep again as a *ghost* with ``x_j``
    moved to ``[hi, hi]`` (one ghost for every non-empty set of the whole-turn
    angles at whose low end it lies).

    Many boxes of like size that cover a surface or a volume (a sphere at a fine
    epsilon) make the sweep's runs long: every box meets the whole slab of boxes
    that start within its width. Past :data:`GRID_BOXES` boxes the candidate pairs
    come from a uniform grid instead (:func:`_grid_pairs`): the same touching
    pairs, fewer candidates. ``method`` (``auto``, ``pairs``, ``sweep``, ``grid``)
    forces one way, for the tests.

    Returns the groups as lists of box indices, each in increasing order, the
    groups in the order of their first box; or None when the clock
    (``time.perf_counter()``) passes ``deadline`` before they are made (it is read
    between blocks of pairs): then :func:`ungrouped` is what may be said.

    Examples
    --------
    >>> lo = [[0.0, 0.0], [1.0, 0.5], [5.0, 5.0], [2.0, 1.0]]
    >>> hi = [[1.0, 1.0], [2.0, 1.0], [6.0, 6.0], [3.0, 2.0]]
    >>> group_boxes(lo, hi)
    [[0, 1, 3], [2]]
    """
    S = len(boxes_lo)
    if not S:
        return []
    L = np.asarray(boxes_lo, dtype=float).reshape(S, -1)
    H = np.asarray(boxes_hi, dtype=float).reshape(S, -1)
    owner = np.arange(S)
    ghosts_lo, ghosts_hi, ghost_owner = _ghosts(L, H, periodic)
    if ghost_owner.size:
        L, H = np.concatenate([L, ghosts_lo]), np.concatenate([H, ghosts_hi])
        owner = np.concatenate([owner, ghost_owner])
    if method == "auto":
        method = "pairs" if len(L) <= ALL_PAIRS else "grid" if len(L) >= GRID_BOXES else "sweep"
    if method == "pairs":  # few boxes: every pair at once is cheaper than the sweep's setup
        meet = np.all((L[:, None, :] <= H[None, :, :]) & (L[None, :, :] <= H[:, None, :]), axis=2)
        first, second = np.nonzero(meet)
        return _components(S, owner[first].tolist(), owner[second].tolist())
    if _past(deadline):
        return None
    if method == "grid":
        pairs = _grid_pairs(L, H, deadline)
        if pairs is None:
            return None
        return _labelled_groups(S, owner[pairs[0]], owner[pairs[1]])
    axis = _sweep_axis(L, H)
    order = np.argsort(L[:, axis], kind="stable")
    L, H, owner = L[order], H[order], owner[order]
    # entry k can only meet the entries after it whose lower bound on the axis is
    # not above its upper bound: the contiguous run k+1 … ends[k]-1 in this order
    ends = np.searchsorted(L[:, axis], H[:, axis], side="right")
    rows, cols = [], []
    for a, b in _blocks(ends - np.arange(len(L)) - 1, PAIRS_PER_BLOCK):
        if _past(deadline):
            return None
        counts = np.maximum(ends[a:b] - np.arange(a, b) - 1, 0)
        first = np.repeat(np.arange(a, b), counts)
        offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        second = first + 1 + offset
        meet = np.all((L[first] <= H[second]) & (L[second] <= H[first]), axis=1)
        rows.append(owner[first[meet]])
        cols.append(owner[second[meet]])
    rows = np.concatenate(rows) if rows else np.zeros(0, dtype=int)
    cols = np.concatenate(cols) if cols else np.zeros(0, dtype=int)
    return _labelled_groups(S, rows, cols)


def _labelled_groups(S, rows, cols) -> list[list[int]]:
    """The connected components of the pairs ``rows[k] ~ cols[k]`` on ``0 … S-1``, by
    scipy's ``connected_components``: increasing lists, in the order of their first box."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(S, S))
    _, labels = connected_components(graph, directed=False)
    groups: dict[int, list[int]] = {}
    for i, label in enumerate(labels.tolist()):
        groups.setdefault(label, []).append(i)
    return list(groups.values())


#: from this many boxes (ghosts included) on, candidate pairs come from a grid (:func:`_grid_pairs`)
GRID_BOXES = 20000
#: the grid has cells along at most this many axes (a box lies in up to 2^k cells)
GRID_AXES = 3
#: the boxes wider than a cell, per grid axis: at most this many (each is compared with every box)
GRID_WIDE = 64


def _grid_pairs(L, H, deadline=None):
    """``(first, second)``: the pairs of entries of ``[L, H]`` that share a point, found
    through a uniform grid; None past ``deadline``.

    The grid lies along the ``k ≤ GRID_AXES`` axes on which the boxes are most
    spread out, with cells as wide as ``c_a``, the width of the widest box on that axis
    but for the :data:`GRID_WIDE` widest. A box no wider than ``c_a`` on every grid axis lies in at most two
    cells a axis, ``⌊(lo_a - o_a)/c_a⌋`` and ``⌊(hi_a - o_a)/c_a⌋``, so in at most ``2^k``
    cells; two such boxes that share a point share the cell of that point (the cell
    indices are computed from the bounds by one monotone float expression, so a
    point where they touch gets one index). Only boxes in one cell are compared, in
    full. The wider boxes are compared with every box. Sound, as the sweep:
    every touching pair is found; each candidate is checked with the same test.
    """
    N, n = L.shape
    spread_order = np.argsort(-_spread(L, H), kind="stable")
    axes = spread_order[:min(GRID_AXES, n)]
    width = (H - L)[:, axes]
    # the cell: the widest box's width but for the GRID_WIDE widest (compared with every box)
    finite = np.where(np.isfinite(width), width, np.inf)
    top = min(GRID_WIDE, N - 1)
    cell = -np.partition(-finite, top, axis=0)[top]
    cell = np.where(np.isfinite(cell) & (cell > 0), cell, 1.0)
    origin = np.min(np.where(np.isfinite(L[:, axes]), L[:, axes], np.inf), axis=0)
    origin = np.where(np.isfinite(origin), origin, 0.0)
    with np.errstate(invalid="ignore", over="ignore"):
        i0 = np.floor((L[:, axes] - origin) / cell)
        i1 = np.floor((H[:, axes] - origin) / cell)
    regular = np.all(np.isfinite(i0) & np.isfinite(i1) & (i1 - i0 <= 1) & (np.abs(i1) < 2.0 ** 52), axis=1)
    small = np.nonzero(regular)[0]
    wide = np.nonzero(~regular)[0]
    first, second = [], []
    if len(small):
        a0, a1 = i0[small].astype(np.int64), i1[small].astype(np.int64)
        k = len(axes)
        corners = []
        for bits in range(1 << k):  # every corner cell of each box (repeats removed below)
            pick = np.array([(bits >> a) & 1 for a in range(k)], dtype=bool)
            corners.append(np.where(pick, a1, a0))
        keys = np.concatenate(corners)                   # (2^k · m, k) cell indices
        who = np.tile(np.arange(len(small)), 1 << k)
        keys = keys - keys.min(axis=0)
        dims = keys.max(axis=0) + 1
        if float(np.prod(dims.astype(float))) * len(small) < 2.0 ** 62:   # one integer a (cell, box)
            code = np.unique(np.ravel_multi_index(keys.T, dims) * len(small) + who)
            cell_of, who = np.divmod(code, len(small))
        else:  # too many cells for one integer: rows sorted (slower)
            table = np.unique(np.column_stack([keys, who]), axis=0)   # sorted by cell, then box
            cell_of = np.unique(table[:, :k], axis=0, return_inverse=True)[1].ravel()
            who = table[:, k]
        new_cell = np.ones(len(who), dtype=bool)
        new_cell[1:] = cell_of[1:] != cell_of[:-1]
        start = np.nonzero(new_cell)[0]
        run_end = np.append(start[1:], len(who))
        end_of = np.repeat(run_end, np.diff(np.append(start, len(who))))
        counts = end_of - np.arange(len(who)) - 1
        for a, b in _blocks(counts, PAIRS_PER_BLOCK):
            if _past(deadline):
                return None
            c = np.maximum(counts[a:b], 0)
            f = np.repeat(np.arange(a, b), c)
            g = f + 1 + np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c)
            p, q = small[who[f]], small[who[g]]
            meet = np.all((L[p] <= H[q]) & (L[q] <= H[p]), axis=1)
            first.append(p[meet])
            second.append(q[meet])
    for w in wide:  # a wide box: compared with every other box
        if _past(deadline):
            return None
        meet = np.all((L[w] <= H) & (L <= H[w]), axis=1)
        meet[w] = False
        others = np.nonzero(meet)[0]
        first.append(np.full(len(others), w))
        second.append(others)
    if not first:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    return np.concatenate(first), np.concatenate(second)


#: up to this many boxes (ghosts included), every pair is compared at once
ALL_PAIRS = 48


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.perf_counter() >= deadline


def ungrouped(count: int) -> list[list[int]]:
    """Every box a group of its own: what may be said of ``count`` boxes when there is
    no time left to group them (:func:`group_boxes` returned None). It is true of
    every box that it holds the solutions it holds; it is not said that two boxes
    do not touch.

    Examples
    --------
    >>> ungrouped(3)
    [[0], [1], [2]]
    """
    return [[i] for i in range(count)]


def _components(S, rows, cols):
    """The connected components of the pairs ``rows[k] ~ cols[k]`` on ``0 … S-1``
    (union-find), as in :func:`group_boxes`: increasing lists, by first member."""
    parent = list(range(S))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in zip(rows, cols):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    groups: dict[int, list[int]] = {}
    for i in range(S):
        groups.setdefault(root(i), []).append(i)
    return list(groups.values())


#: candidate pairs compared at once (memory: about 100 bytes a pair and a variable)
PAIRS_PER_BLOCK = 1 << 20


def _blocks(counts, limit):
    """Consecutive ranges ``[a, b)`` of entries whose candidate counts sum to about ``limit``."""
    total = np.cumsum(np.maximum(counts, 0))
    a = 0
    while a < len(counts):
        base = total[a - 1] if a else 0
        b = int(np.searchsorted(total, base + limit, side="right"))
        b = max(b, a + 1)
        yield a, b
        a = b


def _ghosts(L, H, periodic):
    """The ghost copies of the boxes at the low end of whole-turn angles (see :func:`group_boxes`)."""
    out_lo, out_hi, out_owner = [], [], []
    for j, dlo, dhi in periodic:
        # every ghost made so far, and every box, gets a copy moved across this angle
        base_lo = [L] + out_lo
        base_hi = [H] + out_hi
        base_owner = [np.arange(len(L))] + out_owner
        for blo, bhi, bown in zip(base_lo, base_hi, base_owner):
            at_low = blo[:, j] <= dlo
            if at_low.any():
                glo, ghi = blo[at_low].copy(), bhi[at_low].copy()
                glo[:, j] = ghi[:, j] = dhi
                out_lo.append(glo)
                out_hi.append(ghi)
                out_owner.append(bown[at_low])
    if not out_owner:
        return L[:0], H[:0], np.zeros(0, dtype=int)
    return np.concatenate(out_lo), np.concatenate(out_hi), np.concatenate(out_owner)


def _spread(L, H) -> np.ndarray:
    """How spread out the boxes are along each axis: hull width over median width."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        spread = (np.max(H, axis=0) - np.min(L, axis=0)) / np.maximum(np.median(H - L, axis=0), 1e-300)
    return np.where(np.isfinite(spread), spread, 0.0)


def _sweep_axis(L, H) -> int:
    """The axis along which the boxes are most spread out (:func:`_spread`)."""
    return int(np.argmax(_spread(L, H)))


def periodic_hull(intervals, dlo, dhi):
    """The shortest arc ``[a, b]`` (``b`` may pass ``dhi``) holding every interval,
    on the circle ``[dlo, dhi)`` of period ``dhi - dlo``: the complement of the
    largest gap between the merged intervals."""
    period = dhi - dlo
    segs = []
    for a, b in sorted(intervals):
        if segs and a <= segs[-1][1]:
            segs[-1][1] = max(segs[-1][1], b)
        else:
            segs.append([a, b])
    best, arc = segs[0][0] + period - segs[-1][1], (segs[0][0], segs[-1][1])  # the wrap gap
    for (_, b0), (a1, _) in zip(segs, segs[1:]):
        if a1 - b0 > best:
            best, arc = a1 - b0, (a1, float(iv.up(b0 + iv.TWO_PI[1] * period / (2 * np.pi))))
    if best <= 0:
        return dlo, dhi
    return arc


def certify_hull(newton: Krawczyk, lo, hi):
    """Try to prove that the box ``[lo, hi]`` (a cluster's hull) holds exactly one zero.

    Contraction often leaves a box so thin that rounding makes ``K(X) ⊂ int X``
    impossible, so the test runs on an inflated box ``X' ⊇ X``
    (``X' = m + (1 + δ)(X - m) ± η``, ε-inflation after Rump). If ``K(X') ⊂ int X'``,
    ``X'`` holds exactly one zero, which lies in ``X' ∩ K(X')``: that box replaces
    the hull. Every zero of ``X`` is in ``X'``, hence in the new box: nothing is lost.
    """
    m = iv.midpoint(lo, hi)
    for delta, eta in ((0.0, 0.0), (0.1, 1e-12), (1.0, 1e-10), (10.0, 1e-8)):
        r = 0.5 * (hi - lo) * (1 + delta) + eta * (1.0 + np.abs(m))
        xlo, xhi = iv.down(np.minimum(lo, m - r)), iv.up(np.maximum(hi, m + r))
        klo, khi, cert, _ = newton.contract(xlo[None].copy(), xhi[None].copy())
        if cert[0]:
            return klo[0], khi[0], True
    return lo, hi, False


def make_clusters(sol_lo, sol_hi, sol_cert, newton: Krawczyk | None,
                  periodic: Sequence[Periodic] = (), *, groups: list[list[int]] | None = None,
                  deadline: float | None = None, inequalities=None) -> list[Cluster]:
    """The clusters of the solution boxes, sorted by their lower corners.

    A cluster of one box already certified stays certified; any other is
    certified when :func:`certify_hull` proves its hull holds exactly one zero
    (only for square systems, where ``newton`` is given). ``groups`` are those of
    :func:`group_boxes` when already known; after ``deadline`` (a
    ``time.perf_counter()`` value) no new certification is tried: those clusters
    are reported uncertified, which is always true to say. With ``inequalities``
    (an :class:`~cuik.core.inequality.InequalityCheck`), a cluster certified for
    the equations stays certified only if every inequality is proved on its
    certified box.
    """
    if groups is None:
        groups = group_boxes(sol_lo, sol_hi, periodic)
    clusters = []
    for g in groups:
        members = [(sol_lo[i], sol_hi[i]) for i in g]
        if len(g) == 1:  # most groups of a cut-short grouping: no hull to take
            glo, ghi = np.array(members[0][0], dtype=float), np.array(members[0][1], dtype=float)
        else:
            glo = np.min([m[0] for m in members], axis=0)
            ghi = np.max([m[1] for m in members], axis=0)
        if len(g) > 1:
            for j, dlo, dhi in periodic:
                glo[j], ghi[j] = periodic_hull([(a[j], b[j]) for a, b in members], dlo, dhi)
        certified = False
        if newton is not None:
            if len(g) == 1 and sol_cert[g[0]]:
                certified = True
            elif deadline is None or time.perf_counter() <= deadline:
                glo, ghi, certified = certify_hull(newton, glo, ghi)
            if certified and inequalities is not None:  # the one root must satisfy them too
                certified = bool(inequalities.holds(glo[None], ghi[None])[0])
        clusters.append(Cluster(glo, ghi, len(g), certified, members))
    clusters.sort(key=lambda c: tuple(c.lo))
    return clusters
