"""Tracing a curve of solutions: the configuration curve of a one-dof mechanism.

A system of ``m`` equations in ``n = m + 1`` unknowns (a linkage with one degree of
freedom left, or an ``equations`` model such as an ellipse) has a curve of
solutions. :func:`trace` follows it from the certified manifold boxes of a solve
(:mod:`cuik.core.manifold`):

- **Seeds.** Each manifold box holds one arc of the curve; its point at the
  middle of the box's parameter range (float Newton on the other unknowns) is a seed.
- **Continuation with certified steps.** From a point ``x``, the tangent is the
  generalised cross product of the rows of ``J(x)`` (its components
  ``(-1)^i det J_{-i}``: the orientation is the same all along a smooth arc, so a
  branch is never walked back); the predictor ``x + h·t`` is corrected by Newton
  on ``f = 0`` and ``t·(y - x) = h``. The step is accepted only when the box around
  ``[x, y]`` passes the parametric Krawczyk test: it holds one sheet of the curve
  (exactly one solution for every value of its parameter), so ``x`` and ``y`` are on
  the same arc and the trace never jumps to another branch. A failed step is
  halved; below ``min_step`` the branch ends there: a **singular point** (the
  Jacobian loses rank: two branches cross, as at a four-bar's change point), or
  a point where the certification gives up.
- **Branches.** A trace from a seed goes forward and, unless it closes into a
  loop, backward; the branch is the ordered list of its points, from one end to
  the other, and the certified step boxes that chain them. A manifold box whose
  arc point lies in a step box of a branch is covered by it (that box holds only
  one sheet); seeds are taken from the uncovered boxes until every box is covered.
- **Singular points** are the clusters of the solve's ``unknown`` boxes (a point
  of rank-deficient Jacobian is in no manifold box), with the branch ends that
  reach them; the smallest singular value of ``J`` at each is reported.
- **Turning points** of an unknown ``x_j``: where the tangent's component ``t_j``
  changes sign along a branch, refined by bisection to a point where
  ``det J_{-j} = 0``. There ``x_j`` is extremal along the branch, and the Jacobian
  of the other unknowns loses rank: driven by joint ``j``, the mechanism is
  singular there (the limit positions of a crank-rocker's rocker).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from cuik.core.clusters import group_boxes
from cuik.core.manifold import ParametricKrawczyk

#: the largest step along the curve (in the unknowns' own units, radians for angles; also
#: ``mechanisms.trace_cli.DEFAULT_STEP``, which the parser of ``cuik trace`` holds without importing this)
MAX_STEP = 0.05
#: the smallest step tried before a branch ends (a singular point, or no certificate)
MIN_STEP = 1e-7
#: steps per branch, at most
MAX_STEPS = 20000
#: Newton iterations of the corrector, at most
NEWTON_ITERATIONS = 12
#: relative residual under which Newton has converged
NEWTON_TOL = 1e-13
#: the step box around ``[x, y]`` is widened by this fraction of the step ...
BOX_MARGIN = 0.02
#: ... plus this much absolute (so that both ends lie strictly inside)
BOX_EPS = 1e-12
#: bisection steps that locate a turning point
TURNING_BISECTIONS = 60
#: a branch end this close to a singular point's box (in every unknown) reaches it
SINGULAR_REACH = 1e-4


@dataclass
class Branch:
    """A smooth arc of the curve, as an ordered list of points.

    Attributes
    ----------
    points : array ``(K, n)``
        In order along the arc (angles continuous, not wrapped).
    closed : bool
        A loop: the last point is the first.
    ends : tuple of two str
        How each end is reached: ``"closed"``, ``"singular"`` (index in
        :attr:`Trace.singular` in ``end_singular``), ``"boundary"`` (the initial box's
        border), ``"stalled"`` (no certified step, away from any known singular
        point) or ``"limit"``.
    end_singular : tuple of two int
        The singular point at each end (``-1``: none).
    boxes : list of (lo, hi)
        The certified step boxes, one between each two consecutive points.
    """

    points: np.ndarray
    closed: bool
    ends: tuple[str, str]
    end_singular: tuple[int, int] = (-1, -1)
    boxes: list = field(default_factory=list, repr=False)


@dataclass
class SingularPoint:
    """A point of the curve where the Jacobian loses rank (or could not be proved regular).

    ``point`` is the middle of ``lo, hi`` (the hull of the solve's boxes there);
    ``sigma`` the smallest singular value of ``J`` at ``point`` over the largest.
    """

    point: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    sigma: float
    branches: list[int] = field(default_factory=list)


@dataclass
class TurningPoint:
    """A point of a branch where the unknown ``variable`` is extremal (``t_j = 0``)."""

    point: np.ndarray
    variable: int
    branch: int


@dataclass
class Trace:
    """What :func:`trace` found."""

    variables: list[str]
    branches: list[Branch]
    singular: list[SingularPoint]
    turning: list[TurningPoint]
    periodic: tuple[int, ...]
    stats: dict


class _Curve:
    """``f`` and ``J`` of a store's primary equations, in floats, and the certified step test."""

    def __init__(self, store, lo0, hi0):
        eqs = [e.expr for e in store.primary_equations()]
        syms = store.symbols
        self.m, self.n = len(eqs), len(syms)
        self._f = sp.lambdify(syms, eqs, "math")
        self._j = sp.lambdify(syms, [[sp.diff(e, s) for s in syms] for e in eqs], "math")
        self.test = ParametricKrawczyk(eqs, syms)
        self.lo0, self.hi0 = np.asarray(lo0, dtype=float), np.asarray(hi0, dtype=float)
        self.periodic = tuple(j for j, v in enumerate(store.variables)
                              if v.periodic and abs((v.hi - v.lo) - 2 * np.pi) <= 1e-12 * (1 + abs(v.hi)))
        self.bounded = np.array([j not in self.periodic for j in range(self.n)])

    def f(self, x) -> np.ndarray:
        return np.array(self._f(*x), dtype=float)

    def jac(self, x) -> np.ndarray:
        return np.array(self._j(*x), dtype=float).reshape(self.m, self.n)

    def tangent(self, x) -> np.ndarray:
        """The generalised cross product of the rows of ``J(x)`` (not normalised)."""
        J = self.jac(x)
        return np.array([(-1) ** i * np.linalg.det(np.delete(J, i, axis=1)) for i in range(self.n)])

    def unit_tangent(self, x):
        t = self.tangent(x)
        norm = float(np.linalg.norm(t))
        return (t / norm if norm > 0 and np.isfinite(norm) else None), norm

    def sigma(self, x) -> float:
        """The smallest singular value of ``J(x)`` over the largest (0: rank lost)."""
        s = np.linalg.svd(self.jac(x), compute_uv=False)
        return float(s[-1] / s[0]) if s[0] > 0 else 0.0

    def inside(self, x) -> bool:
        b = self.bounded
        return bool(np.all(x[b] >= self.lo0[b]) and np.all(x[b] <= self.hi0[b]))

    def correct(self, y, t=None, x=None, h=None, fixed=None):
        """Newton from ``y`` on ``f = 0`` and one more equation: ``t·(y - x) = h``
        (a step along ``t``), or ``y_k = value`` with ``fixed = (k, value)``. None if it fails."""
        y = np.array(y, dtype=float)
        scale = 1.0 + float(np.max(np.abs(y)))
        for _ in range(NEWTON_ITERATIONS):
            F = self.f(y)
            J = self.jac(y)
            if fixed is None:
                extra, row = float(t @ (y - x) - h), t
            else:
                k, value = fixed
                extra, row = y[k] - value, np.eye(self.n)[k]
            G = np.append(F, extra)
            try:
                d = np.linalg.solve(np.vstack([J, row]), G)
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(d)):
                return None
            y = y - d
            if np.max(np.abs(d)) <= NEWTON_TOL * scale and np.max(np.abs(self.f(y))) <= 1e-10 * scale:
                return y
        return y if np.max(np.abs(self.f(y))) <= 1e-10 * scale else None

    def certify_step(self, x, y):
        """The box around ``[x, y]`` when the parametric Krawczyk test proves it holds one sheet; else None."""
        lo, hi = np.minimum(x, y), np.maximum(x, y)
        pad = BOX_MARGIN * float(np.max(hi - lo)) + BOX_EPS * (1.0 + np.abs(lo) + np.abs(hi))
        lo, hi = lo - pad, hi + pad
        b = self.bounded
        lo[b] = np.maximum(lo[b], self.lo0[b])
        hi[b] = np.minimum(hi[b], self.hi0[b])
        ok, klo, khi, params = self.test.certify(lo[None], hi[None], self.lo0, self.hi0, self.periodic)
        if not ok[0]:
            return None
        # both ends must lie in the certified box (they do but for a box clipped at the border)
        box_lo, box_hi = klo[0], khi[0]
        if not (np.all(box_lo <= x) and np.all(x <= box_hi) and np.all(box_lo <= y) and np.all(y <= box_hi)):
            return None
        return box_lo, box_hi


def _wrapped_delta(a, b, periodic):
    """``b - a`` with the periodic components brought to ``(-π, π]``."""
    d = np.array(b, dtype=float) - np.array(a, dtype=float)
    for j in periodic:
        d[..., j] = np.remainder(d[..., j] + np.pi, 2 * np.pi) - np.pi
    return d


def _in_boxes(points, lo, hi, periodic, tol=0.0):
    """``(P, B)``: point ``p`` lies in box ``b`` (periodic components modulo 2π)."""
    points = np.asarray(points, dtype=float)
    if not len(points) or not len(lo):
        return np.zeros((len(points), len(lo)), dtype=bool)
    pts = np.repeat(points[:, None, :], len(lo), axis=1)
    for j in periodic:
        pts[:, :, j] = lo[None, :, j] + np.mod(pts[:, :, j] - lo[None, :, j] + tol, 2 * np.pi) - tol
    return np.all((lo[None] - tol <= pts) & (pts <= hi[None] + tol), axis=2)


def _arc_points(curve: _Curve, boxes):
    """The point of each manifold box's arc at the middle of its parameter range (None where Newton fails)."""
    out = []
    for b in boxes:
        p = list(b.parameters)
        x = 0.5 * (b.lo + b.hi)
        y = curve.correct(x, fixed=(p[0], x[p[0]])) if len(p) == 1 else None
        if y is not None and not (np.all(b.lo - 1e-9 <= y) and np.all(y <= b.hi + 1e-9)):
            y = None
        out.append(y)
    return out


class _Tracer:
    """One trace: the state shared by the branches."""

    def __init__(self, curve: _Curve, max_step: float, min_step: float, deadline: float | None):
        self.curve, self.max_step, self.min_step, self.deadline = curve, max_step, min_step, deadline
        self.steps = self.failed = 0

    def walk(self, start, sign: float, stop_at=None):
        """From ``start`` along ``sign · t``: ``(points, boxes, end)`` with ``end`` in
        ``closed, stalled, boundary, limit``; ``stop_at`` (the start of a loop) closes it."""
        c = self.curve
        x = np.array(start, dtype=float)
        points, boxes = [x], []
        h = self.max_step
        travelled = 0.0
        t0, _ = c.unit_tangent(x)
        if t0 is None:
            return points, boxes, "stalled"
        t0 = sign * t0
        for _ in range(MAX_STEPS):
            if self.deadline is not None and time.perf_counter() > self.deadline:
                return points, boxes, "limit"
            t, _ = c.unit_tangent(x)
            if t is None:
                return points, boxes, "stalled"
            t = sign * t
            # a loop closes when the start is within one step ahead, heading the same way
            if stop_at is not None and travelled > 2 * self.max_step:
                d = _wrapped_delta(x, stop_at, c.periodic)
                dist = float(np.linalg.norm(d))
                if dist <= 1.5 * self.max_step and float(d @ t) > 0 and float(t @ t0) > 0.5:
                    target = x + d
                    box = c.certify_step(x, target)
                    if box is not None:
                        points.append(target)
                        boxes.append(box)
                        self.steps += 1
                        return points, boxes, "closed"
            y = None
            while h >= self.min_step:
                y = c.correct(x + h * t, t=t, x=x, h=h)
                if y is not None:
                    ty, _ = c.unit_tangent(y)
                    step = float(np.linalg.norm(y - x))
                    if ty is not None and float(sign * ty @ t) > 0.8 and step <= 2 * h:
                        if not c.inside(y):
                            return self._to_border(points, boxes, x, y)
                        box = c.certify_step(x, y)
                        if box is not None:
                            boxes.append(box)
                            break
                self.failed += 1
                h *= 0.5
                y = None
            if y is None:
                return points, boxes, "stalled"
            travelled += float(np.linalg.norm(y - x))
            points.append(y)
            self.steps += 1
            x = y
            h = min(1.5 * h, self.max_step)
        return points, boxes, "limit"

    def _to_border(self, points, boxes, x, y):
        """End a walk where it leaves the initial box: the curve's point on the border."""
        c = self.curve
        b = np.nonzero(c.bounded & ((y < c.lo0) | (y > c.hi0)))[0]
        k = int(b[0])
        value = c.lo0[k] if y[k] < c.lo0[k] else c.hi0[k]
        s = (value - x[k]) / (y[k] - x[k]) if y[k] != x[k] else 0.0
        z = c.correct(x + s * (y - x), fixed=(k, value))
        if z is not None and c.inside(z + 0.0 * z):
            box = c.certify_step(x, z)
            points.append(z)
            boxes.append(box if box is not None else (np.minimum(x, z), np.maximum(x, z)))
        return points, boxes, "boundary"


def trace(store, result, *, max_step: float = MAX_STEP, min_step: float = MIN_STEP,
          timeout: float | None = None) -> Trace:
    """Follow the curve of solutions of ``store`` from the manifold boxes of ``result``.

    Parameters
    ----------
    store : ConstraintStore
        ``n`` unknowns, ``n - 1`` primary equations.
    result : SolveResult
        A solve of ``store`` with manifold certification (the default).
    max_step, min_step : float
        The largest step along the curve, and the smallest tried before a branch ends.
    timeout : float, optional
        Seconds; the branch being traced then ends with ``"limit"``.

    Returns
    -------
    Trace

    Examples
    --------
    The ellipse ``x² + 4y² = 1``: one closed branch, four turning points (the
    extreme points of ``x`` and of ``y``), no singular point:

    >>> from cuik import ConstraintStore, Solver
    >>> store = ConstraintStore()
    >>> x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    >>> store.add_equation("x^2 + 4*y^2 = 1")
    >>> curve = trace(store, Solver(store).solve())
    >>> [b.closed for b in curve.branches], len(curve.singular)
    ([True], 0)
    >>> sorted((store.names[t.variable], round(float(t.point[t.variable]), 9)) for t in curve.turning)
    [('x', -1.0), ('x', 1.0), ('y', -0.5), ('y', 0.5)]
    """
    t_start = time.perf_counter()
    deadline = None if timeout is None else t_start + timeout
    n, m = len(store.variables), len(store.primary_equations())
    if n - m != 1:
        raise ValueError(f"a trace follows a curve: {m} equations in {n} unknowns leave {n - m} degrees of freedom")
    lo0, hi0 = store.initial_box()
    curve = _Curve(store, lo0, hi0)
    tracer = _Tracer(curve, max_step, min_step, deadline)
    singular = _singular_points(curve, result)
    boxes = list(result.manifold)
    seeds = _arc_points(curve, boxes)
    covered = np.array([s is None for s in seeds], dtype=bool)
    # a box by a singular point holds an arc that ends there: the branches that reach it cover it
    for k, z in enumerate(seeds):
        if z is not None and any(_near(curve, z, sp_) for sp_ in singular):
            covered[k] = True
    branches: list[Branch] = []
    while not covered.all():
        if deadline is not None and time.perf_counter() > deadline:
            break
        i = int(np.nonzero(~covered)[0][0])
        start = seeds[i]
        fwd, fboxes, fend = tracer.walk(start, +1.0, stop_at=start)
        if fend == "closed":
            points, sboxes, ends = fwd, fboxes, ("closed", "closed")
        else:
            back, bboxes, bend = tracer.walk(start, -1.0)
            points = back[::-1] + fwd[1:]
            sboxes = [b for b in bboxes[::-1]] + fboxes
            ends = (bend, fend)
        branch = Branch(np.array(points), ends[0] == "closed", ends, boxes=sboxes)
        covered[i] = True
        if sboxes:
            blo = np.array([b[0] for b in sboxes])
            bhi = np.array([b[1] for b in sboxes])
            todo = np.nonzero(~covered)[0]
            pts = np.array([seeds[k] for k in todo]) if len(todo) else np.zeros((0, n))
            hit = _in_boxes(pts, blo, bhi, curve.periodic, tol=1e-9).any(axis=1)
            covered[todo[hit]] = True
        branches.append(branch)
    _link_ends(curve, branches, singular)
    turning = [tp for k, b in enumerate(branches) for tp in _turning_points(curve, b, k)]
    stats = {"branches": len(branches), "singular_points": len(singular), "turning_points": len(turning),
             "steps": tracer.steps, "failed_steps": tracer.failed, "manifold_boxes": len(boxes),
             "seconds": round(time.perf_counter() - t_start, 6)}
    return Trace(list(store.names), branches, singular, turning, curve.periodic, stats)


def _singular_points(curve: _Curve, result) -> list[SingularPoint]:
    """The clusters of the solve's ``unknown`` boxes, each one point where the curve may be singular."""
    boxes = [(lo, hi) for lo, hi, _ in getattr(result, "unknown", [])]
    if not boxes:
        return []
    periodic = [(j, curve.lo0[j], curve.hi0[j]) for j in curve.periodic]
    out = []
    for g in group_boxes([b[0] for b in boxes], [b[1] for b in boxes], periodic):
        lo = np.min([boxes[i][0] for i in g], axis=0)
        hi = np.max([boxes[i][1] for i in g], axis=0)
        for j in curve.periodic:  # the shortest arc, as for clusters
            from cuik.core.clusters import periodic_hull

            lo[j], hi[j] = periodic_hull([(boxes[i][0][j], boxes[i][1][j]) for i in g], curve.lo0[j], curve.hi0[j])
        point = 0.5 * (lo + hi)
        out.append(SingularPoint(point, lo, hi, curve.sigma(point)))
    return out


def _near(curve: _Curve, x, point: SingularPoint) -> bool:
    """True when ``x`` is within :data:`SINGULAR_REACH` of the singular point's box, in every unknown."""
    d = _wrapped_delta(point.point, x, curve.periodic)
    return bool(np.all(np.abs(d) <= np.maximum(0.5 * (point.hi - point.lo), 0) + SINGULAR_REACH))


def _link_ends(curve: _Curve, branches: list[Branch], singular: list[SingularPoint]) -> None:
    """Attach each stalled branch end to the singular point it reached (a new one if none):
    the point is appended to the branch, the branch to the point."""
    for k, b in enumerate(branches):
        if b.closed:
            continue
        ends, links = list(b.ends), [-1, -1]
        for side in (0, 1):
            if ends[side] != "stalled":
                continue
            x = b.points[0] if side == 0 else b.points[-1]
            best, where = np.inf, -1
            for s, sp_ in enumerate(singular):
                d = float(np.max(np.abs(_wrapped_delta(sp_.point, x, curve.periodic))))
                if _near(curve, x, sp_) and d < best:
                    best, where = d, s
            if where < 0:  # a branch end that no unknown box explains: a point the trace could not pass
                singular.append(SingularPoint(x.copy(), x.copy(), x.copy(), curve.sigma(x)))
                where = len(singular) - 1
            ends[side], links[side] = "singular", where
            singular[where].branches.append(k)
            target = x + _wrapped_delta(x, singular[where].point, curve.periodic)
            b.points = np.vstack([target[None], b.points]) if side == 0 else np.vstack([b.points, target[None]])
        b.ends, b.end_singular = tuple(ends), tuple(links)


def _turning_points(curve: _Curve, b: Branch, k: int) -> list[TurningPoint]:
    """The points of branch ``k`` where a tangent component changes sign, by bisection on the arc."""
    pts = b.points
    inner = slice(1 if b.ends[0] == "singular" else 0, len(pts) - (1 if b.ends[1] == "singular" else 0))
    body = pts[inner]
    if len(body) < 2:
        return []
    T = np.array([curve.tangent(p) for p in body])
    out = []
    for j in range(curve.n):
        s = np.sign(T[:, j])
        for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
            p = _bisect_turning(curve, body[i], body[i + 1], j)
            if p is not None:
                out.append(TurningPoint(p, j, k))
    return out


def _bisect_turning(curve: _Curve, a, b, j):
    """The point between ``a`` and ``b`` (consecutive on an arc) where ``t_j = 0``:
    bisection on the coordinate that moves most, the curve's point found by Newton."""
    d = b - a
    d[j] = 0.0
    k = int(np.argmax(np.abs(d)))
    ta = curve.tangent(a)[j]
    lo_pt, hi_pt = a, b
    for _ in range(TURNING_BISECTIONS):
        mid_k = 0.5 * (lo_pt[k] + hi_pt[k])
        guess = 0.5 * (lo_pt + hi_pt)
        z = curve.correct(guess, fixed=(k, mid_k))
        if z is None:
            return None
        if np.sign(curve.tangent(z)[j]) == np.sign(ta):
            lo_pt = z
        else:
            hi_pt = z
        if abs(hi_pt[k] - lo_pt[k]) <= 4 * np.spacing(max(abs(lo_pt[k]), 1.0)):
            break
    return 0.5 * (lo_pt + hi_pt) if np.max(np.abs(hi_pt - lo_pt)) < 1e-6 else None


def wrap(x, lo0, periodic):
    """``x`` with its periodic components brought into ``[lo0, lo0 + 2π)``."""
    x = np.array(x, dtype=float)
    for j in periodic:
        x[..., j] = lo0[j] + np.mod(x[..., j] - lo0[j], 2 * math.pi)
    return x
