"""Planar parallel manipulators with three RPR legs (the 3-RPR): singularities,
workspaces and aspects in the platform's pose.

A 3-RPR (``models/linkages/3rpr.toml``) has three legs, each a revolute joint on the
ground at ``a_i``, a prismatic joint (the leg length ``ρ_i``, the actuator) and a
revolute joint on the platform at ``b_i`` (platform frame). Written in the
platform's pose ``q = (x, y, φ)`` (its frame's origin and orientation in the
ground frame), leg ``i`` is the vector

    d_i(q) = p + R(φ) b_i - a_i,       ρ_i = |d_i|,

and every joint follows: ``A_i = atan2(d_i)``, ``P_i = ρ_i``, ``B_i = φ - A_i``
(:meth:`PlanarParallel.joints`). Differentiating ``ρ_i² = d_i·d_i`` gives
``ρ_i ρ̇_i = [d_i,x, d_i,y, (R b_i) × d_i] · q̇``: the rows of the pose Jacobian

    A(q) = [ d_i,x   d_i,y   (R(φ) b_i) × d_i ]_{i=1,2,3}     (u × v = u_x v_y - u_y v_x).

**Parallel (type II, output) singularities**: ``det A = 0``, the three leg lines
concurrent or parallel; the platform then moves with the legs locked. **Serial
(type I, input) singularities**: ``ρ_i = 0``, kept away by the legs' ranges.

Because the pose determines every joint (and back, for ``ρ_i > 0``), the non-singular
configurations with the legs in their ranges are the pose region

    W = { q : ρ_i(q) ∈ [ρ_i^min, ρ_i^max] for all i,  det A(q) ≠ 0 },

and its connected components are the manipulator's **aspects**. Two assembly modes
(configurations with the same leg lengths) in one aspect are joined by a motion that
never crosses a singularity: the robot is **cuspidal** (Innocenti and
Parenti-Castelli 1992, for this very design; McAree and Daniel 1999).

:func:`classify` covers a pose box with a grid of cells and evaluates, over each
closed cell, ``det A`` and ``ρ_i²`` in interval arithmetic (:mod:`cuik.core.interval`,
every operation rounded outward): a cell is **certified** ``+`` or ``-`` (det of one
sign over the whole cell, every leg in range), **outside** (a leg surely out of its
range), or undecided (the singular set and the workspace boundary pass near it).
:func:`aspects` labels the connected components of the closed cells (26-neighbours,
with ``φ`` periodic): two poses in one component of certified cells of one sign are
joined by a certified singularity-free path (through the cells' centres and shared
faces, :func:`certified_path`); two poses in different components of the cells that
*may* hold points of ``W`` of that sign (certified or undecided) cannot be joined by
any path of that sign inside the pose box: a proof. ``det A`` keeps its sign along a
singularity-free path, so modes of opposite signs are never joined.

References
----------
C. Innocenti, V. Parenti-Castelli, "Singularity-free evolution from one configuration
to another in serial and fully-parallel manipulators", ASME J. Mech. Des. 1998
(DETC 1992). P. R. McAree, R. W. Daniel, "An explanation of never-special assembly
changing motions for 3–3 parallel manipulators", IJRR 18(6), 1999. C. Gosselin,
J. Angeles, "Singularity analysis of closed-loop kinematic chains", IEEE TRA 6(3),
1990.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cuik.core import interval as iv
from cuik.core.errors import CuikInputError

#: cells per axis of the pose grid (x, y, φ) when none is given
DEFAULT_SHAPE = (96, 96, 96)


@dataclass
class Leg:
    """One RPR leg: the joint names, the base point ``a`` (ground frame), the platform
    point ``b`` (platform frame), and the range of its length (``lo == hi``: fixed)."""

    names: tuple[str, str, str]
    a: np.ndarray
    b: np.ndarray
    lo: float
    hi: float


@dataclass
class PlanarParallel:
    """A planar parallel manipulator with three RPR legs, read from a linkage model."""

    name: str
    platform: str
    legs: list[Leg]

    @classmethod
    def from_file(cls, path: str | Path) -> "PlanarParallel":
        """The legs of a linkage model: three chains ground -R- leg -P- rod -R- platform.

        Raises
        ------
        CuikInputError
            When the model is not of that shape (one line naming the file).
        """
        path = Path(path)
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        joints = data.get("joints", [])
        ground = data.get("ground", "ground")
        by_first = {}
        for j in joints:
            by_first.setdefault(j["bodies"][0], []).append(j)

        def pts(j):
            p = j.get("points", [[0.0, 0.0], [0.0, 0.0]])
            return np.array(p[0], dtype=float), np.array(p[1], dtype=float)

        legs, platforms = [], set()
        for r1 in by_first.get(ground, []):
            leg = r1["bodies"][1]
            nxt = by_first.get(leg, [])
            if r1.get("type") != "revolute" or "angle" in r1 or len(nxt) != 1 or nxt[0].get("type") != "prismatic":
                raise CuikInputError("not a 3-RPR: every ground joint must be a free revolute joint followed by "
                                     f"one prismatic joint ({r1.get('name')!r} is not)", file=str(path))
            pj = nxt[0]
            rod = pj["bodies"][1]
            last = by_first.get(rod, [])
            if len(last) != 1 or last[0].get("type") != "revolute" or "angle" in last[0]:
                raise CuikInputError(f"not a 3-RPR: the prismatic joint {pj.get('name')!r} must be followed by "
                                     "one free revolute joint", file=str(path))
            r2 = last[0]
            a, a_leg = pts(r1)
            p_leg, p_rod = pts(pj)
            r_rod, b = pts(r2)
            axis = np.array(pj.get("axis", [1.0, 0.0]), dtype=float)
            if (np.any(a_leg != 0) or np.any(p_leg != 0) or np.any(p_rod != 0) or np.any(r_rod != 0)
                    or pj.get("angle", 0.0) != 0.0 or not np.allclose(axis / np.linalg.norm(axis), [1.0, 0.0])):
                raise CuikInputError(f"not a 3-RPR leg of the shipped shape (leg {leg!r}: joints at the leg "
                                     "frames' origins, the slide along x)", file=str(path))
            if "offset" in pj:
                lo = hi = float(pj["offset"])
            else:
                lo, hi = (float(v) for v in pj["range"])
            legs.append(Leg((r1["name"], pj["name"], r2["name"]), a, b, lo, hi))
            platforms.add(r2["bodies"][1])
        if len(legs) != 3 or len(platforms) != 1:
            raise CuikInputError(f"not a 3-RPR: {len(legs)} legs from the ground to {len(platforms)} platform(s); "
                                 "expected three legs to one platform", file=str(path))
        return cls(data.get("name", path.stem), platforms.pop(), legs)

    # -- floats ----------------------------------------------------------------------
    def leg_vectors(self, q) -> np.ndarray:
        """``d_i(q)``, ``(..., 3, 2)``."""
        q = np.asarray(q, dtype=float)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        out = []
        for leg in self.legs:
            rb = np.stack([c * leg.b[0] - s * leg.b[1], s * leg.b[0] + c * leg.b[1]], axis=-1)
            out.append(q[..., :2] + rb - leg.a)
        return np.stack(out, axis=-2)

    def lengths(self, q) -> np.ndarray:
        """``ρ_i(q)``, ``(..., 3)``."""
        return np.linalg.norm(self.leg_vectors(q), axis=-1)

    def jacobian(self, q) -> np.ndarray:
        """The pose Jacobian ``A(q)`` (rows ``[d_x, d_y, (R b) × d]``), ``(..., 3, 3)``."""
        q = np.asarray(q, dtype=float)
        d = self.leg_vectors(q)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        rows = []
        for i, leg in enumerate(self.legs):
            rbx, rby = c * leg.b[0] - s * leg.b[1], s * leg.b[0] + c * leg.b[1]
            dx, dy = d[..., i, 0], d[..., i, 1]
            rows.append(np.stack([dx, dy, rbx * dy - rby * dx], axis=-1))
        return np.stack(rows, axis=-2)

    def det(self, q) -> np.ndarray:
        """``det A(q)``."""
        return np.linalg.det(self.jacobian(q))

    def joints(self, q, names) -> np.ndarray:
        """The joint values, in the order of ``names``, of the configuration at pose ``q``."""
        d = self.leg_vectors(q)
        values = {}
        for i, leg in enumerate(self.legs):
            ang = math.atan2(d[i, 1], d[i, 0])
            values[leg.names[0]] = ang
            values[leg.names[1]] = float(np.hypot(*d[i]))
            values[leg.names[2]] = math.remainder(float(q[2]) - ang, 2 * math.pi)
        return np.array([values[n] for n in names])

    def drawn(self, q) -> dict:
        """What an animation frame draws at pose ``q`` (:func:`mechanisms.animate.write_frames`):
        the base points, the platform's triangle and the legs, in the ground frame."""
        d = self.leg_vectors(q)
        base = np.array([leg.a for leg in self.legs], dtype=float)
        tips = base + d
        legs = np.stack([base, tips], axis=1).reshape(-1, 2)
        return {"ground": base, "platform": tips, "__segments__": legs}

    def pose(self, values: dict) -> np.ndarray:
        """The platform's pose from the joint values of leg 1 (``A_1``, ``P_1`` or its offset, ``B_1``)."""
        leg = self.legs[0]
        a1 = float(values[leg.names[0]])
        rho = float(values.get(leg.names[1], leg.lo))
        phi = math.remainder(a1 + float(values[leg.names[2]]), 2 * math.pi)
        c, s = math.cos(phi), math.sin(phi)
        rod = leg.a + rho * np.array([math.cos(a1), math.sin(a1)])
        return np.array([rod[0] - (c * leg.b[0] - s * leg.b[1]), rod[1] - (s * leg.b[0] + c * leg.b[1]), phi])

    def pose_bounds(self) -> np.ndarray:
        """A box ``[[x_lo, x_hi], [y_lo, y_hi], [-π, π]]`` that holds every pose with the legs in range:
        ``p`` is within ``ρ_i^max + |b_i|`` of ``a_i`` for every leg."""
        lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
        for leg in self.legs:
            r = (leg.hi + float(np.hypot(*leg.b))) * (1 + 1e-12) + 1e-12   # past the rounding of |b|
            lo, hi = np.maximum(lo, leg.a - r), np.minimum(hi, leg.a + r)
        # φ over [-π, π] with π rounded up: the cells reach past the seam, so no pose is left out
        return np.array([[lo[0], hi[0]], [lo[1], hi[1]], [-iv.PI[1], iv.PI[1]]])

    # -- intervals -------------------------------------------------------------------
    def interval_terms(self, lo, hi):
        """Over the boxes ``lo, hi`` (``(..., 3)``): ``det A`` and each ``ρ_i²``, as intervals."""
        clo, chi = iv.cos(lo[..., 2], hi[..., 2])
        slo, shi = iv.sin(lo[..., 2], hi[..., 2])
        rows, rho2 = [], []
        for leg in self.legs:
            bx, by = (float(leg.b[0]), float(leg.b[1]))
            # R b = (c bx - s by, s bx + c by)
            rbx = iv.sub(*iv.scale(bx, clo, chi), *iv.scale(by, slo, shi))
            rby = iv.add(*iv.scale(bx, slo, shi), *iv.scale(by, clo, chi))
            dx = iv.sub(*iv.add(lo[..., 0], hi[..., 0], *rbx), leg.a[0], leg.a[0])
            dy = iv.sub(*iv.add(lo[..., 1], hi[..., 1], *rby), leg.a[1], leg.a[1])
            cross = iv.sub(*iv.mul(*rbx, *dy), *iv.mul(*rby, *dx))
            rows.append((dx, dy, cross))
            rho2.append(iv.add(*iv.sqr(*dx), *iv.sqr(*dy)))
        (a, b, c), (d, e, f), (g, h, k) = rows
        # det = a (e k - f h) - b (d k - f g) + c (d h - e g)
        m1 = iv.sub(*iv.mul(*e, *k), *iv.mul(*f, *h))
        m2 = iv.sub(*iv.mul(*d, *k), *iv.mul(*f, *g))
        m3 = iv.sub(*iv.mul(*d, *h), *iv.mul(*e, *g))
        det = iv.add(*iv.sub(*iv.mul(*a, *m1), *iv.mul(*b, *m2)), *iv.mul(*c, *m3))
        return det, rho2

    def classify_boxes(self, lo, hi):
        """Each box: ``sign`` (+1, -1: ``det A`` of that sign over it; 0: not proved) and
        ``inside`` (1: every leg in range over it; -1: a leg out of range over all of it; 0: not proved)."""
        det, rho2 = self.interval_terms(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
        sign = np.where(det[0] > 0, 1, np.where(det[1] < 0, -1, 0)).astype(np.int8)
        inside = np.ones(np.shape(sign), dtype=bool)
        out = np.zeros(np.shape(sign), dtype=bool)
        for leg, (rlo, rhi) in zip(self.legs, rho2):
            lo2, hi2 = float(iv.down(leg.lo * leg.lo)), float(iv.up(leg.hi * leg.hi))
            lo2 = lo2 if leg.lo > 0 else -np.inf
            inside &= (rlo >= iv.up(leg.lo * leg.lo)) & (rhi <= iv.down(leg.hi * leg.hi)) & (leg.lo > 0)
            out |= (rhi < lo2) | (rlo > hi2)
        return sign, np.where(inside, 1, np.where(out, -1, 0)).astype(np.int8)


@dataclass
class Grid:
    """A pose box cut into ``shape`` cells, each classified (:func:`classify`)."""

    bounds: np.ndarray                 # (3, 2)
    shape: tuple[int, int, int]
    sign: np.ndarray                   # int8, det A's sign over the cell (0: not proved)
    inside: np.ndarray                 # int8, the legs' ranges (1 in, -1 out, 0 not proved)
    periodic: bool = True              # φ spans a whole turn
    stats: dict = field(default_factory=dict)

    @property
    def step(self) -> np.ndarray:
        return (self.bounds[:, 1] - self.bounds[:, 0]) / np.array(self.shape)

    def cell_box(self, index):
        """The closed cell ``index`` (a tuple of three ints) as ``(lo, hi)``, as :func:`classify` made it."""
        i = np.asarray(index, dtype=float)
        return self.bounds[:, 0] + i * self.step, self.bounds[:, 0] + (i + 1) * self.step

    def cells_of(self, q, tol: float = 1e-9) -> list[tuple[int, int, int]]:
        """The cells whose closed box holds ``q`` (within ``tol``), ``φ`` modulo 2π."""
        q = np.asarray(q, dtype=float).copy()
        if self.periodic:
            q[2] = self.bounds[2, 0] + np.mod(q[2] - self.bounds[2, 0], 2 * math.pi)
        rel = (q - self.bounds[:, 0]) / self.step
        ranges = []
        for k in range(3):
            a, b = math.floor(rel[k] - tol / self.step[k]), math.floor(rel[k] + tol / self.step[k])
            ks = {c % self.shape[k] if (k == 2 and self.periodic) else c for c in range(a, b + 1)}
            ranges.append(sorted(c for c in ks if 0 <= c < self.shape[k]))
        return [(i, j, k) for i in ranges[0] for j in ranges[1] for k in ranges[2]]

    def centre(self, index) -> np.ndarray:
        lo, hi = self.cell_box(index)
        return 0.5 * (lo + hi)


def _refined(par: PlanarParallel, lo, hi, r: int):
    """:meth:`PlanarParallel.classify_boxes` of boxes cut in ``r³`` sub-boxes: a box is of
    one sign where all its sub-boxes are, inside where all are, outside where all are."""
    t = np.arange(r + 1) / r
    corners = np.stack(np.meshgrid(t[:-1], t[:-1], t[:-1], indexing="ij"), axis=-1).reshape(-1, 3)
    w = (hi - lo)[:, None, :]
    slo = lo[:, None, :] + corners[None] * w
    shi = lo[:, None, :] + (corners[None] + 1.0 / r) * w
    # sub-boxes must cover the box: the last ones end exactly at hi, and neighbours overlap by rounding
    shi = np.where(np.isclose(corners[None] + 1.0 / r, 1.0), hi[:, None, :], iv.up(shi))
    slo = np.where(corners[None] == 0.0, lo[:, None, :], iv.down(slo))
    s, inn = par.classify_boxes(slo.reshape(-1, 3), shi.reshape(-1, 3))
    s, inn = s.reshape(len(lo), -1), inn.reshape(len(lo), -1)
    sign = np.where(np.all(s == 1, axis=1), 1, np.where(np.all(s == -1, axis=1), -1, 0)).astype(np.int8)
    inside = np.where(np.all(inn == 1, axis=1), 1, np.where(np.all(inn == -1, axis=1), -1, 0)).astype(np.int8)
    return sign, inside


def classify(par: PlanarParallel, shape=DEFAULT_SHAPE, bounds=None, refine=(2, 4),
             deadline: float | None = None) -> Grid:
    """The pose grid of ``par``: every cell's determinant sign and leg-range verdict
    (:meth:`PlanarParallel.classify_boxes` on every closed cell, one ``φ`` slice at a time).

    Past ``deadline`` (a ``time.perf_counter()`` value), or at Ctrl-C, the slices not done
    are left undecided (sign 0, inside 0) and ``stats["finished"]`` is False: an undecided
    cell may hold anything, so a separation found is still a proof, a path still certified.
    """
    import time

    t0 = time.perf_counter()
    bounds = par.pose_bounds() if bounds is None else np.asarray(bounds, dtype=float)
    shape = tuple(int(s) for s in shape)
    step = (bounds[:, 1] - bounds[:, 0]) / np.array(shape)
    sign = np.zeros(shape, dtype=np.int8)
    inside = np.zeros(shape, dtype=np.int8)
    ij = np.stack(np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), axis=-1).reshape(-1, 2)
    finished = True
    try:
        for k in range(shape[2]):  # one φ slice at a time: memory stays small
            if deadline is not None and time.perf_counter() > deadline:
                finished = False
                break
            _slice(par, bounds, step, ij, k, refine, sign, inside)
    except KeyboardInterrupt:      # what is done is kept; the rest stays undecided
        finished = False
    periodic = abs((bounds[2, 1] - bounds[2, 0]) - 2 * math.pi) < 1e-12
    stats = {"cells": int(np.prod(shape)), "certified_positive": int(np.sum((sign > 0) & (inside > 0))),
             "certified_negative": int(np.sum((sign < 0) & (inside > 0))),
             "outside": int(np.sum(inside < 0)), "seconds": round(time.perf_counter() - t0, 6),
             "finished": finished}
    stats["undecided"] = stats["cells"] - stats["certified_positive"] - stats["certified_negative"] - stats["outside"]
    return Grid(bounds, shape, sign, inside, periodic, stats)


def _slice(par, bounds, step, ij, k, refine, sign, inside) -> None:
    """Classify the cells of the ``k``-th ``φ`` slice into ``sign`` and ``inside``."""
    # a cell's upper end is computed as its neighbour's lower end: the closed cells leave no gap
    lo = np.empty((len(ij), 3))
    hi = np.empty((len(ij), 3))
    lo[:, :2] = bounds[:2, 0] + ij * step[:2]
    hi[:, :2] = bounds[:2, 0] + (ij + 1) * step[:2]
    lo[:, 2] = bounds[2, 0] + k * step[2]
    hi[:, 2] = bounds[2, 0] + (k + 1) * step[2]
    s, inn = par.classify_boxes(lo, hi)
    for r in refine:  # undecided cells again, as r³ closed sub-cells that cover them
        todo = np.nonzero((s == 0) | (inn == 0))[0]
        if not len(todo):
            break
        s[todo], inn[todo] = _refined(par, lo[todo], hi[todo], r)
    inside[:, :, k] = inn.reshape(sign.shape[:2])
    sign[:, :, k] = s.reshape(sign.shape[:2])


def _label(mask: np.ndarray, periodic: bool):
    """Components of the closed cells of ``mask`` (26-neighbours; the last axis periodic)."""
    from scipy import ndimage

    labels, count = ndimage.label(mask, structure=np.ones((3, 3, 3), dtype=bool))
    if not periodic or count == 0:
        return labels, count
    # cells of the first and last φ slices touch (φ = -π is φ = π): merge their labels,
    # with every in-plane neighbour (26-neighbourhood across the seam)
    parent = np.arange(count + 1)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    first, last = labels[:, :, 0], labels[:, :, -1]
    nx, ny = first.shape
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a = first[max(di, 0): nx + min(di, 0), max(dj, 0): ny + min(dj, 0)]
            b = last[max(-di, 0): nx + min(-di, 0), max(-dj, 0): ny + min(-dj, 0)]
            both = (a > 0) & (b > 0)
            for u, v in set(zip(a[both].tolist(), b[both].tolist())):
                ru, rv = find(u), find(v)
                if ru != rv:
                    parent[max(ru, rv)] = min(ru, rv)
    roots = np.array([find(a) for a in range(count + 1)])
    _, dense = np.unique(roots, return_inverse=True)
    return dense[labels], int(dense.max())


@dataclass
class Connection:
    """Whether two poses are joined without a singularity: ``"path"`` (a certified
    path, :attr:`path`), ``"separated"`` (proved: no path of one sign of ``det A``
    inside the pose box with the legs in range), or ``"undecided"``; ``reason`` says why."""

    verdict: str
    reason: str
    path: np.ndarray | None = None
    sign: int = 0


def connect(par: PlanarParallel, grid: Grid, q1, q2) -> Connection:
    """Join the poses ``q1`` and ``q2`` by a singularity-free path, or prove there is none.

    A path keeps ``det A`` of one sign, so poses of opposite signs are separated at
    once. Otherwise: the path, through certified cells of that sign; or the proof,
    the two in different components of the cells that may hold such points.
    """
    s1, s2 = int(np.sign(par.det(q1))), int(np.sign(par.det(q2)))
    if s1 != s2:
        return Connection("separated", f"det A has opposite signs at the two poses ({s1:+d}, {s2:+d}): "
                                       "every path between them crosses det A = 0", None, 0)
    sign = s1
    certified = (grid.sign == sign) & (grid.inside > 0)
    possible = (grid.sign != -sign) & (grid.inside >= 0)
    plab, _ = _label(possible, grid.periodic)
    c1 = {int(plab[c]) for c in grid.cells_of(q1)} - {0}
    c2 = {int(plab[c]) for c in grid.cells_of(q2)} - {0}
    if c1 and c2 and not (c1 & c2):
        return Connection("separated", "the two poses lie in different components of the cells that may hold "
                                       f"non-singular poses with det A {'>' if sign > 0 else '<'} 0 and the legs "
                                       "in range (the cover of the pose box is complete)", None, sign)
    path = certified_path(grid, certified, q1, q2)
    if path is not None:
        return Connection("path", f"a path through {len(path) - 2} certified cells where det A "
                                  f"{'>' if sign > 0 else '<'} 0 and every leg is in range", path, sign)
    return Connection("undecided", "neither a certified path nor a separation at this resolution "
                                   "(a finer grid may decide)", None, sign)


def certified_path(grid: Grid, certified: np.ndarray, q1, q2):
    """Poses from ``q1`` to ``q2`` through face-adjacent certified cells (breadth-first:
    fewest cells), or None. Each segment lies in one closed cell or in two face-adjacent
    ones (centre to centre), so every point of the polyline is in a certified cell."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    starts = [c for c in grid.cells_of(q1) if certified[c]]
    goals = {c for c in grid.cells_of(q2) if certified[c]}
    if not starts or not goals:
        return None
    idx = np.flatnonzero(certified.ravel())
    number = -np.ones(certified.size, dtype=np.int64)
    number[idx] = np.arange(len(idx))
    coords = np.array(np.unravel_index(idx, grid.shape)).T
    rows, cols = [], []
    for axis in range(3):
        nb = coords.copy()
        nb[:, axis] += 1
        if axis == 2 and grid.periodic:
            nb[:, 2] %= grid.shape[2]
        ok = nb[:, axis] < grid.shape[axis]
        flat = np.ravel_multi_index(nb[ok].T, grid.shape)
        other = number[flat]
        good = other >= 0
        rows.append(np.arange(len(idx))[ok][good])
        cols.append(other[good])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(idx), len(idx))).tocsr()
    start = int(number[np.ravel_multi_index(starts[0], grid.shape)])
    _, pred = breadth_first_order(graph, start, directed=False, return_predecessors=True)
    goal_nums = [int(number[np.ravel_multi_index(g, grid.shape)]) for g in goals]
    reached = [g for g in goal_nums if g == start or pred[g] >= 0]
    if not reached:
        return None
    chain = [reached[0]]
    while chain[-1] != start:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    centres = [grid.centre(tuple(coords[c])) for c in chain]
    # φ continuous along the path (a seam crossing adds ±2π); then the ends
    pts = [np.asarray(q1, dtype=float)]
    for c in centres:
        c = c.copy()
        c[2] = pts[-1][2] + math.remainder(c[2] - pts[-1][2], 2 * math.pi)
        pts.append(c)
    end = np.asarray(q2, dtype=float).copy()
    end[2] = pts[-1][2] + math.remainder(end[2] - pts[-1][2], 2 * math.pi)
    pts.append(end)
    return np.array(pts)


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """The polyline ``path`` with points at most ``step`` apart (each segment stays in its cells)."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        k = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / step)))
        for t in np.arange(1, k + 1) / k:
            out.append(a + t * (b - a))
    return np.array(out)


def slice_boxes(par: PlanarParallel, phi: float, shape=(256, 256), bounds=None, point=(0.0, 0.0)):
    """The constant-orientation section at ``φ``: cells of the plane of the platform point
    ``point`` (platform frame), each with ``det A``'s sign and the legs' verdict.

    The platform's origin is ``p = c - R(φ)·point`` for the point's position ``c``, so the
    cells of ``c`` are translated cells of ``p``: ``classify_boxes`` runs on them
    (``φ`` a point interval). Returns ``(bounds (2, 2), sign (shape), inside (shape))``
    where the bounds are those of ``c``.
    """
    point = np.asarray(point, dtype=float)
    c, s = math.cos(phi), math.sin(phi)
    rp = np.array([c * point[0] - s * point[1], s * point[0] + c * point[1]])
    pb = par.pose_bounds() if bounds is None else None
    cb = (pb[:2] + rp[:, None]) if bounds is None else np.asarray(bounds, dtype=float)
    step = (cb[:, 1] - cb[:, 0]) / np.array(shape)
    ij = np.stack(np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), axis=-1).reshape(-1, 2)
    lo = np.empty((len(ij), 3))
    # the cell of c, as a box of p: c - R·point, rounded outward
    lo[:, :2] = cb[:, 0] + ij * step
    hi = lo.copy()
    hi[:, :2] = lo[:, :2] + step
    margin = 1e-13 * (1.0 + float(np.max(np.abs(rp))))   # R(φ)·point is a float product
    lo[:, :2], hi[:, :2] = iv.down(lo[:, :2] - rp - margin), iv.up(hi[:, :2] - rp + margin)
    lo[:, 2] = hi[:, 2] = phi
    sign, inside = par.classify_boxes(lo, hi)
    return cb, sign.reshape(shape), inside.reshape(shape)
