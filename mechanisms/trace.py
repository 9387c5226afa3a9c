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
  halved; below ``min_step`` the branch ends there. That end is a singular point
  only where the Jacobian is numerically rank-deficient (below); anywhere else it
  is ``"stalled"``: a point where the certification gave up, an unfinished end.
- **Step sizes.** The largest step must be at least ``min_step`` (below it no step
  would be tried, and every seed would end where it starts), and large enough that
  the curve, of the length its manifold boxes give (:func:`curve_length`), takes at
  most :data:`STEP_BUDGET` of ``max_steps`` certified steps: :func:`smallest_step`.
  :func:`trace` refuses a smaller step with a :class:`StepError`, before any step
  is taken.
- **Branches.** A trace from a seed goes forward and, unless it closes into a
  loop, backward; the branch is the ordered list of its points, from one end to
  the other, and the certified step boxes that chain them. A manifold box whose
  arc point lies in a step box of a branch is covered by it (that box holds only
  one sheet); seeds are taken from the uncovered boxes until every box is covered.
  The boxes still uncovered when the timeout or ``max_steps`` stops the trace are
  counted (``untraced_boxes``): the result is then unfinished.
- **Singular points.** A point of rank-deficient Jacobian is in no manifold box: the
  solve's ``unknown`` boxes cluster there. A point of the curve is taken as
  singular only on numerical evidence: its smallest singular value of ``J``, over
  the largest (:meth:`_Curve.sigma`), at most :data:`SINGULAR_SIGMA`. The evidence
  for a cluster is its centre projected on the curve, and the stalled branch ends
  that reach it; the point reported is the one of least ``sigma``. A cluster with no
  such evidence is **unresolved** (boxes the solve could not certify, with no sign
  of a singularity: listed apart, never as a singular point). A stalled end of
  small ``sigma`` that no cluster explains is a singular point of its own; a
  stalled end of large ``sigma`` stays ``"stalled"``.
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
#: the smallest step tried before a branch ends (a singular point, or no certificate); the
#: largest step may not be smaller (no step would be tried: every seed a branch of one point)
MIN_STEP = 1e-7
#: certified steps per trace, all branches together, at most (a few minutes of work)
MAX_STEPS = 200_000
#: a largest step is refused when the curve's estimated length over it is more than this share of
#: ``max_steps`` (the estimate is within a few per cent: the trace should not run out of steps)
STEP_BUDGET = 0.8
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
#: a point of the curve is singular when :meth:`_Curve.sigma` there is at most this. A trace
#: that stalls by a crossing stops within about ``MIN_STEP`` of it, where sigma is 1e-7 to 1e-6
#: on the shipped curves; elsewhere on them it is 0.11 or more (0.16 to 0.47 at the four-bars' seeds)
SINGULAR_SIGMA = 1e-4
#: projections of a point on the curve: Gauss-Newton iterations, and the relative rank cut
PROJECT_ITERATIONS = 30
PROJECT_RCOND = 1e-10


class StepError(ValueError):
    """A largest step the trace cannot certify: below ``min_step``, or so small that the
    curve would take more than ``max_steps`` steps. ``smallest`` is the smallest step accepted."""

    def __init__(self, message: str, smallest: float):
        super().__init__(message)
        self.smallest = smallest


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
        border), ``"stalled"`` (no step of at least ``min_step`` certified there, and
        no sign of a singularity: an unfinished end) or ``"limit"`` (the timeout, or
        ``max_steps``: unfinished too).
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
    """A point of the curve where the Jacobian is numerically rank-deficient.

    ``point`` is the point of least ``sigma`` (:meth:`_Curve.sigma`, at most
    :data:`SINGULAR_SIGMA`) among the evidence: the centre of a cluster of the
    solve's ``unknown`` boxes projected on the curve, and the stalled branch ends
    that reach it. ``lo, hi`` is the hull of that cluster and of ``point`` (just
    ``point`` for a singular point no cluster holds).
    """

    point: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    sigma: float
    branches: list[int] = field(default_factory=list)


@dataclass
class Unresolved:
    """A cluster of the solve's ``unknown`` boxes with no evidence of a singular point:
    the hull ``lo, hi``, and ``sigma`` at its centre projected on the curve (NaN when
    the projection failed)."""

    lo: np.ndarray
    hi: np.ndarray
    sigma: float


@dataclass
class TurningPoint:
    """A point of a branch where the unknown ``variable`` is extremal (``t_j = 0``)."""

    point: np.ndarray
    variable: int
    branch: int


@dataclass
class Trace:
    """What :func:`trace` found.

    ``stats`` holds, besides the counts, ``stalled_ends`` (branch ends where no step
    could be certified, with no sign of a singularity), ``untraced_boxes`` (manifold
    boxes no branch passed through, because the timeout or ``max_steps`` stopped the
    trace) and ``unresolved``; :attr:`finished` is False when any of the first two, or
    a ``"limit"`` end, is there.
    """

    variables: list[str]
    branches: list[Branch]
    singular: list[SingularPoint]
    turning: list[TurningPoint]
    periodic: tuple[int, ...]
    stats: dict
    unresolved: list[Unresolved] = field(default_factory=list)

    @property
    def finished(self) -> bool:
        """Every manifold box traced, and every branch end closed, singular or on the border."""
        return (not self.stats.get("untraced_boxes", 0)
                and not any(e in ("stalled", "limit") for b in self.branches for e in b.ends))


class _Curve:
    """``f`` and ``J`` of a store's primary equations, in floats, and the certified step test."""

    def __init__(self, store, lo0, hi0):
        store = store.as_sympy()  # an equations or Minibex model holds the engine's own expressions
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
        # the size of J at regular points of the curve (set by trace from its seeds): with one
        # equation J has one singular value, and its ratio to itself says nothing
        self.scale = 0.0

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
        """The smallest singular value of ``J(x)`` over the largest, there or at the curve's
        regular points (:attr:`scale`), whichever is larger (0: rank lost).

        With ``m = 1`` the Jacobian is one gradient, whose one singular value over
        itself is 1 everywhere: the ratio to :attr:`scale` is what drops at a singular
        point. With ``m > 1`` the largest singular value hardly changes there, and this
        is the usual ratio.
        """
        s = np.linalg.svd(self.jac(x), compute_uv=False)
        ref = max(float(s[0]), self.scale)
        return float(s[-1] / ref) if ref > 0 and np.isfinite(ref) else 0.0

    def project(self, x):
        """A point of the curve near ``x``: Gauss-Newton with the least-squares step, which
        keeps working where ``J`` loses rank. None if it does not converge."""
        y = np.array(x, dtype=float)
        scale = 1.0 + float(np.max(np.abs(y)))
        for _ in range(PROJECT_ITERATIONS):
            F = self.f(y)
            if not np.all(np.isfinite(F)):
                return None
            if np.max(np.abs(F)) <= 1e-14 * scale:
                break
            d = np.linalg.lstsq(self.jac(y), F, rcond=PROJECT_RCOND)[0]
            if not np.all(np.isfinite(d)):
                return None
            y = y - d
        return y if np.max(np.abs(self.f(y))) <= 1e-10 * scale else None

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

    def __init__(self, curve: _Curve, max_step: float, min_step: float, deadline: float | None,
                 max_steps: int = MAX_STEPS):
        self.curve, self.max_step, self.min_step, self.deadline = curve, max_step, min_step, deadline
        self.max_steps = max_steps
        self.steps = self.failed = 0

    @property
    def stopped(self) -> bool:
        """The timeout has passed, or the trace has taken its ``max_steps`` steps."""
        return self.steps >= self.max_steps or (self.deadline is not None and time.perf_counter() > self.deadline)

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
        while True:  # each round takes a step or returns
            if self.stopped:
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


def smallest_step(store, result, *, min_step: float = MIN_STEP, max_steps: int = MAX_STEPS) -> float:
    """The smallest largest step :func:`trace` accepts on the curve of ``store`` that ``result`` covers.

    It is ``min_step`` (no smaller step is ever tried), or the curve's length
    (:func:`curve_length`) over :data:`STEP_BUDGET` times ``max_steps``, whichever
    is larger, rounded up to two digits: a smaller step would take, by that
    estimate, most of ``max_steps`` or more, and the trace would likely stop
    unfinished.

    Examples
    --------
    The unit circle, of length 2π, would take 2π / 1e-5 = 628,000 steps of 1e-5:

    >>> from cuik import ConstraintStore, Solver
    >>> store = ConstraintStore()
    >>> _ = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    >>> store.add_equation("x^2 + y^2 = 1")
    >>> result = Solver(store).solve()
    >>> round(curve_length(store, result), 1)
    6.2
    >>> smallest_step(store, result)
    3.9e-05
    """
    return _smallest_step(_Curve(store, *store.initial_box()), result, min_step, max_steps)


def curve_length(store, result) -> float:
    """The length of the curve in the manifold boxes of ``result``, estimated.

    The arc in a manifold box spans the box's parameter range (it is a graph over
    it): the chord between its two ends (float Newton at each end of the range) is
    added up, or the range's width where Newton fails, less the arc two meeting boxes
    of one parameter share (the certified boxes are grown, :mod:`cuik.core.manifold`,
    so neighbours overlap). Each chord is shorter than its arc, and the overlap is
    counted at the steeper slope: an estimate, for the step budget, not a bound.
    """
    return _curve_length(_Curve(store, *store.initial_box()), result)


def _curve_length(curve: _Curve, result) -> float:
    boxes = result.manifold
    total, slopes = 0.0, []
    for b in boxes:
        p = list(b.parameters)
        width = float(np.sum(b.hi[p] - b.lo[p]))
        ends = None
        if len(p) == 1:
            mid = 0.5 * (b.lo + b.hi)
            ends = [curve.correct(mid, fixed=(p[0], v)) for v in (b.lo[p[0]], b.hi[p[0]])]
        if ends is None or any(e is None for e in ends):
            arc = width
        else:
            arc = max(width, float(np.linalg.norm(ends[1] - ends[0])))
        total += arc
        slopes.append(arc / width if width > 0 else 1.0)
    return float(total - _overlap(boxes, slopes))


def _overlap(boxes, slopes) -> float:
    """The arc counted twice: two boxes of the same single parameter that meet share
    the arc over the common part of their parameter ranges (the certified boxes are
    grown, :mod:`cuik.core.manifold`, so neighbours overlap), at the steeper slope of
    the two (arc length per parameter width). A sweep over the boxes sorted by their
    parameter's lower end."""
    by_param: dict = {}
    for k, b in enumerate(boxes):
        if len(b.parameters) == 1:
            by_param.setdefault(b.parameters[0], []).append(k)
    shared = 0.0
    for p, ks in by_param.items():
        ks.sort(key=lambda k: boxes[k].lo[p])
        for i, a in enumerate(ks):
            A = boxes[a]
            for b in ks[i + 1:]:
                B = boxes[b]
                if B.lo[p] > A.hi[p]:
                    break
                if np.all(A.lo <= B.hi) and np.all(B.lo <= A.hi):
                    common = min(A.hi[p], B.hi[p]) - max(A.lo[p], B.lo[p])
                    shared += max(common, 0.0) * max(slopes[a], slopes[b])
    return shared


def _smallest_step(curve: _Curve, result, min_step: float, max_steps: int) -> float:
    return max(min_step, _round_up(_curve_length(curve, result) / (STEP_BUDGET * max_steps)))


def check_step(store, result, max_step: float, *, min_step: float = MIN_STEP, max_steps: int = MAX_STEPS) -> None:
    """Raise :class:`StepError` unless ``max_step`` is at least :func:`smallest_step`."""
    _check_step(_Curve(store, *store.initial_box()), result, max_step, min_step, max_steps)


def _check_step(curve: _Curve, result, max_step: float, min_step: float, max_steps: int) -> None:
    if not max_step >= min_step:
        raise StepError(f"a step of {max_step:g} is below {min_step:g}, the smallest step the trace tries: "
                        "none could be taken", min_step)
    smallest = _smallest_step(curve, result, min_step, max_steps)
    if max_step < smallest:
        length = _curve_length(curve, result)
        raise StepError(f"a step of {max_step:g} takes about {_count(length / max_step)} certified steps on "
                        f"this curve (about {length:.2g} long, by its manifold boxes), and a trace takes "
                        f"{_count(max_steps)} at most: use {smallest:g} or more", smallest)


def _count(n: float) -> str:
    """A large count in words: ``1.3 million``.

    Examples
    --------
    >>> _count(1.3e7), _count(628318.5), _count(200_000)
    ('13 million', '630,000', '200,000')
    """
    if n >= 1e6:
        return f"{float(f'{n / 1e6:.2g}'):g} million"
    return f"{float(f'{n:.2g}'):,.0f}"


def _round_up(x: float) -> float:
    """``x`` rounded up to two significant digits (a step to suggest must be accepted itself).

    Examples
    --------
    >>> _round_up(3.1416e-05), _round_up(2e-05), _round_up(0.0)
    (3.2e-05, 2e-05, 0.0)
    """
    if not (x > 0 and math.isfinite(x)):
        return x
    unit = 10.0 ** (math.floor(math.log10(x)) - 1)
    return float(f"{math.ceil(x / unit * (1 - 1e-12)) * unit:.2g}")


def trace(store, result, *, max_step: float = MAX_STEP, min_step: float = MIN_STEP,
          timeout: float | None = None, max_steps: int = MAX_STEPS) -> Trace:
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
    max_steps : int
        Certified steps, all branches together; the branch being traced then ends
        with ``"limit"``.

    Returns
    -------
    Trace
        :attr:`Trace.finished` says whether it is complete.

    Raises
    ------
    StepError
        ``max_step`` below :func:`smallest_step` (:func:`check_step`).
    ValueError
        Not a curve: the unknowns are not one more than the equations.

    Examples
    --------
    The ellipse ``x² + 4y² = 1``: one closed branch, four turning points (the
    extreme points of ``x`` and of ``y``), no singular point:

    >>> from cuik import ConstraintStore, Solver
    >>> store = ConstraintStore()
    >>> x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    >>> store.add_equation("x^2 + 4*y^2 = 1")
    >>> result = Solver(store).solve()
    >>> curve = trace(store, result)
    >>> [b.closed for b in curve.branches], len(curve.singular), curve.finished
    ([True], 0, True)
    >>> sorted((store.names[t.variable], round(float(t.point[t.variable]), 9)) for t in curve.turning)
    [('x', -1.0), ('x', 1.0), ('y', -0.5), ('y', 0.5)]

    A step no trace can certify is refused:

    >>> try:
    ...     trace(store, result, max_step=1e-8)
    ... except StepError as exc:
    ...     print(exc)
    a step of 1e-08 is below 1e-07, the smallest step the trace tries: none could be taken
    """
    t_start = time.perf_counter()
    deadline = None if timeout is None else t_start + timeout
    n, m = len(store.variables), len(store.primary_equations())
    if n - m != 1:
        raise ValueError(f"a trace follows a curve: {m} equations in {n} unknowns leave {n - m} degrees of freedom")
    lo0, hi0 = store.initial_box()
    curve = _Curve(store, lo0, hi0)
    _check_step(curve, result, max_step, min_step, max_steps)
    tracer = _Tracer(curve, max_step, min_step, deadline, max_steps)
    boxes = list(result.manifold)
    seeds = _arc_points(curve, boxes)
    scales = [np.linalg.svd(curve.jac(z), compute_uv=False)[0] for z in seeds if z is not None]
    curve.scale = float(np.median(scales)) if scales else 0.0
    clusters = _unknown_clusters(curve, result)
    branches: list[Branch] = []
    blo = np.zeros((0, n))
    bhi = np.zeros((0, n))

    def in_step_boxes(k: int) -> bool:
        return bool(len(blo)) and bool(_in_boxes(seeds[k][None], blo, bhi, curve.periodic, tol=1e-9).any())

    def trace_seeds(covered):
        """Branches from the uncovered seeds, until all are covered or the trace is stopped."""
        nonlocal blo, bhi
        while not covered.all() and not tracer.stopped:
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
            branches.append(Branch(np.array(points), ends[0] == "closed", ends, boxes=sboxes))
            covered[i] = True
            if sboxes:
                blo = np.vstack([blo, [b[0] for b in sboxes]])
                bhi = np.vstack([bhi, [b[1] for b in sboxes]])
                todo = np.nonzero(~covered)[0]
                hit = np.array([in_step_boxes(k) for k in todo], dtype=bool)
                covered[todo[hit]] = True

    missing = np.array([z is None for z in seeds], dtype=bool)
    # a box by a cluster of unknown boxes (a singular point, most often) holds an arc that ends
    # there: the branches that reach it cover it, and a trace from it would retrace part of one.
    # It is traced after the others if no branch passed through it after all
    deferred = np.array([z is not None and any(_reaches(curve, z, c.centre, c.lo, c.hi) for c in clusters)
                         for z in seeds], dtype=bool)
    covered = missing | deferred
    trace_seeds(covered)
    for k in np.nonzero(deferred)[0]:
        if not in_step_boxes(k):
            covered[k] = False
    trace_seeds(covered)
    untraced = int(np.count_nonzero(~covered))
    # a box whose arc point Newton did not find: traced if a step box meets it
    untraced += sum(1 for k in np.nonzero(missing)[0] if not _meets(boxes[k].lo, boxes[k].hi, blo, bhi, curve.periodic))
    singular, unresolved = _classify(curve, branches, clusters)
    turning = [tp for k, b in enumerate(branches) for tp in _turning_points(curve, b, k)]
    stats = {"branches": len(branches), "singular_points": len(singular), "turning_points": len(turning),
             "steps": tracer.steps, "failed_steps": tracer.failed, "manifold_boxes": len(boxes),
             "stalled_ends": sum(e == "stalled" for b in branches for e in b.ends),
             "untraced_boxes": untraced, "unresolved": len(unresolved),
             "seconds": round(time.perf_counter() - t_start, 6)}
    return Trace(list(store.names), branches, singular, turning, curve.periodic, stats, unresolved)


@dataclass
class _Cluster:
    """A cluster of the solve's ``unknown`` boxes: the hull, its centre, and the evidence of a
    singular point in it, ``(sigma, point)`` pairs of small sigma."""

    lo: np.ndarray
    hi: np.ndarray
    centre: np.ndarray
    centre_sigma: float
    evidence: list = field(default_factory=list)


def _unknown_clusters(curve: _Curve, result) -> list[_Cluster]:
    """The clusters of the solve's ``unknown`` boxes (where the curve may be singular), each with
    its centre projected on the curve as the first evidence where sigma is small there."""
    from cuik.core.clusters import periodic_hull

    boxes = [(lo, hi) for lo, hi, _ in getattr(result, "unknown", [])]
    if not boxes:
        return []
    periodic = [(j, curve.lo0[j], curve.hi0[j]) for j in curve.periodic]
    out = []
    for g in group_boxes([b[0] for b in boxes], [b[1] for b in boxes], periodic):
        lo = np.min([boxes[i][0] for i in g], axis=0)
        hi = np.max([boxes[i][1] for i in g], axis=0)
        for j in curve.periodic:  # the shortest arc, as for clusters
            lo[j], hi[j] = periodic_hull([(boxes[i][0][j], boxes[i][1][j]) for i in g], curve.lo0[j], curve.hi0[j])
        centre = 0.5 * (lo + hi)
        # the centre of the hull need not be on the curve (nor is a zero of J off the curve a
        # singular point of it): the evidence is taken at a point of the curve near it
        z = curve.project(centre)
        if z is not None and not _reaches(curve, z, centre, lo, hi):
            z = None
        cluster = _Cluster(lo, hi, centre, math.nan if z is None else curve.sigma(z))
        if z is not None and cluster.centre_sigma <= SINGULAR_SIGMA:
            cluster.evidence.append((cluster.centre_sigma, z))
        out.append(cluster)
    return out


def _reaches(curve: _Curve, x, centre, lo, hi) -> bool:
    """True when ``x`` is within :data:`SINGULAR_REACH` of the box ``lo, hi`` (centre ``centre``),
    in every unknown (the periodic ones modulo 2π)."""
    d = _wrapped_delta(centre, x, curve.periodic)
    return bool(np.all(np.abs(d) <= np.maximum(0.5 * (hi - lo), 0) + SINGULAR_REACH))


def _meets(lo, hi, blo, bhi, periodic) -> bool:
    """True when the box ``lo, hi`` meets one of the boxes ``blo, bhi`` (the periodic columns
    brought to the same turn)."""
    if not len(blo):
        return False
    shift = np.zeros_like(blo)
    for j in periodic:
        shift[:, j] = 2 * np.pi * np.round((0.5 * (lo[j] + hi[j]) - 0.5 * (blo[:, j] + bhi[:, j])) / (2 * np.pi))
    return bool(np.any(np.all((blo + shift <= hi) & (lo <= bhi + shift), axis=1)))


def _classify(curve: _Curve, branches: list[Branch], clusters: list[_Cluster]):
    """The singular points and the unresolved clusters; each stalled branch end of small sigma
    becomes ``"singular"``, linked to the point it reaches (which is appended to the branch).

    Returns
    -------
    singular : list of SingularPoint
        The clusters with evidence, in their order, then the points only branch ends show.
    unresolved : list of Unresolved
    """
    alone: list[list] = []          # singular points of branch ends alone: [(sigma, point), ...]
    links = []                      # (branch, side, ("cluster" | "alone", index))
    for k, b in enumerate(branches):
        if b.closed:
            continue
        for side in (0, 1):
            if b.ends[side] != "stalled":
                continue
            x = b.points[0] if side == 0 else b.points[-1]
            s = curve.sigma(x)
            if not s <= SINGULAR_SIGMA:
                continue  # no sign of a singularity: the end stays stalled, unfinished
            near = [(float(np.max(np.abs(_wrapped_delta(c.centre, x, curve.periodic)))), i)
                    for i, c in enumerate(clusters) if _reaches(curve, x, c.centre, c.lo, c.hi)]
            if near:
                i = min(near)[1]
                clusters[i].evidence.append((s, x))
                links.append((k, side, ("cluster", i)))
                continue
            for i, ev in enumerate(alone):
                p = min(ev, key=lambda e: e[0])[1]
                if _reaches(curve, x, p, p, p):
                    ev.append((s, x))
                    links.append((k, side, ("alone", i)))
                    break
            else:
                alone.append([(s, x)])
                links.append((k, side, ("alone", len(alone) - 1)))
    singular: list[SingularPoint] = []
    unresolved: list[Unresolved] = []
    index = {}
    for i, c in enumerate(clusters):
        if not c.evidence:
            unresolved.append(Unresolved(c.lo, c.hi, c.centre_sigma))
            continue
        s, p = min(c.evidence, key=lambda e: e[0])
        p = c.centre + _wrapped_delta(c.centre, p, curve.periodic)  # in the cluster's turn
        index["cluster", i] = len(singular)
        singular.append(SingularPoint(p, np.minimum(c.lo, p), np.maximum(c.hi, p), s))
    for i, ev in enumerate(alone):
        s, p = min(ev, key=lambda e: e[0])
        pts = np.array([p + _wrapped_delta(p, q, curve.periodic) for _, q in ev])
        index["alone", i] = len(singular)
        singular.append(SingularPoint(p.copy(), pts.min(axis=0), pts.max(axis=0), s))
    for k, side, key in links:
        b, where = branches[k], index[key]
        ends, ends_at = list(b.ends), list(b.end_singular)
        ends[side], ends_at[side] = "singular", where
        singular[where].branches.append(k)
        x = b.points[0] if side == 0 else b.points[-1]
        target = x + _wrapped_delta(x, singular[where].point, curve.periodic)
        b.points = np.vstack([target[None], b.points]) if side == 0 else np.vstack([b.points, target[None]])
        b.ends, b.end_singular = tuple(ends), tuple(ends_at)
    return singular, unresolved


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
