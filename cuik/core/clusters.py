"""Clusters: solution boxes that touch or overlap, their hulls, and their certification.

Boxes that share a point are one cluster (modulo 2π for a whole-turn angle); a
cluster whose ε-inflated hull passes the interval Newton test holds exactly one
solution and is certified.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import interval as iv
from .newton import Krawczyk
from .result import Cluster

#: a periodic variable, ``(column, lo, hi)`` with ``hi - lo`` one whole turn
Periodic = tuple[int, float, float]


def group_boxes(boxes_lo, boxes_hi, periodic=()):
    """Group boxes that touch or overlap (union-find on pairwise intersection).

    ``periodic`` lists ``(j, lo, hi)`` for angles whose domain ``[lo, hi]`` is one
    whole turn: there a box touching ``lo`` also touches a box touching ``hi``.
    """
    S = len(boxes_lo)
    parent = list(range(S))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    if S:
        L = np.array(boxes_lo)
        H = np.array(boxes_hi)
        for i in range(S):
            meet = (L[i] <= H[i + 1:]) & (L[i + 1:] <= H[i])
            for j, dlo, dhi in periodic:
                wrap = ((L[i, j] <= dlo) & (H[i + 1:, j] >= dhi)) | ((L[i + 1:, j] <= dlo) & (H[i, j] >= dhi))
                meet[:, j] |= wrap
            for k in np.nonzero(np.all(meet, axis=1))[0] + i + 1:
                ra, rb = find(i), find(int(k))
                if ra != rb:
                    parent[rb] = ra
    groups: dict[int, list[int]] = {}
    for i in range(S):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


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
                  periodic: Sequence[Periodic] = ()) -> list[Cluster]:
    """The clusters of the solution boxes, sorted by their lower corners.

    A cluster of one box already certified stays certified; any other is
    certified when :func:`certify_hull` proves its hull holds exactly one zero
    (only for square systems, where ``newton`` is given).
    """
    groups = group_boxes(sol_lo, sol_hi, periodic)
    clusters = []
    for g in groups:
        glo = np.min([sol_lo[i] for i in g], axis=0)
        ghi = np.max([sol_hi[i] for i in g], axis=0)
        for j, dlo, dhi in periodic:
            if len(g) > 1:
                glo[j], ghi[j] = periodic_hull([(sol_lo[i][j], sol_hi[i][j]) for i in g], dlo, dhi)
        certified = False
        if newton is not None:
            if len(g) == 1 and sol_cert[g[0]]:
                certified = True
            else:
                glo, ghi, certified = certify_hull(newton, glo, ghi)
        clusters.append(Cluster(glo, ghi, len(g), certified,
                                [(sol_lo[i], sol_hi[i]) for i in g]))
    clusters.sort(key=lambda c: tuple(c.lo))
    return clusters
