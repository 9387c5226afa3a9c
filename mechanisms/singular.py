"""Singular configurations of a one-dof mechanism, certified (``cuik singular MODEL``).

A mechanism's configurations solve ``f(x) = 0``, ``m`` loop equations in ``n = m + 1``
joint unknowns. Its Jacobian ``J = ∂f/∂x`` (``m × n``) gives three singular sets:

- **loop singularities** (C-space singularities): ``rank J < m``, every ``m × m``
  minor ``det J_{-j}`` zero. The curve is not smooth there (two branches cross: a
  four-bar's change point, its four joints collinear);
- **output singularities** for an input joint ``i`` (forward-kinematic, "type II"):
  ``det J_{-i} = 0``, the Jacobian of the other joints loses rank. Driven at ``i``,
  the mechanism is not held (the input is extremal, a limit position: a double
  rocker's rocker driven past its dead point);
- **input singularities** for an output joint ``o`` ("type I"): ``det J_{-o} = 0``,
  the output is extremal (a crank-rocker's rocker at its limit positions).

With one degree of freedom each set is of isolated points. Each is found as the
solution set of a system that :class:`cuik.Solver` solves with its guarantees
(:func:`singular_points`): ``f = 0`` and ``det J_{-j} = 0`` (square: a regular root
is **certified**, exactly one singular configuration in its box), with the other
minors as pruning equations for the loop kind. Every singular configuration of the
kind in the joint ranges lies in one of the returned boxes when the solve ends
(status ``solved`` or ``infeasible``: the latter proves there is none).

The configurations **off** the singular set come from the certified manifold boxes
of ``f = 0`` (:func:`regular_boxes`):

- for the loop kind every certified manifold box is off it: the parametric Krawczyk
  test that certified it (``K ⊂ int U``) proves every matrix of ``J_U`` over the box
  non-singular (Rump), so ``rank J = m`` on it;
- for an input or output kind a box is off the set when the interval matrix
  ``[A] = J_{-j}`` over the box is proved regular: with ``C ≈ mid([A])⁻¹`` (floats),
  ``‖I - C·[A]‖_∞ < 1`` (every product rounded outward) makes every ``A ∈ [A]``
  non-singular, and ``det A`` has the sign of ``det C`` over the whole box (``C·A``
  is ``I - E`` with ``‖E‖ < 1``: its eigenvalues have positive real parts). A box the
  test cannot prove is halved along its parameter and each half solved again
  (``Solver.solve(initial=...)``), down to :data:`MIN_WIDTH`; what is left is
  **undecided**, next to a singular point.

The interval Jacobian is the store's equations differentiated by sympy and
evaluated over boxes with :mod:`cuik.core.interval` (:func:`interval_eval`).
Planar parallel manipulators (the 3-RPR, three degrees of freedom) are handled in
the platform's pose instead: :mod:`mechanisms.parallel`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from cuik.core import interval as iv
from cuik.core.store import ConstraintStore

#: a manifold box narrower than this along its parameter is not split again (it stays undecided)
MIN_WIDTH = 1e-3
#: ... for a mechanism of two or more dof (a box has 2 parameters: many more boxes next to the singular set)
MIN_WIDTH_SURFACE = 1e-2
#: splits of a manifold box whose determinant's sign is not proved, at most (2^depth halves)
MAX_DEPTH = 12
#: a cluster is a loop singularity when the smallest singular value of ``J`` over the largest is at most this
LOOP_SIGMA = 1e-4
#: the sign of ``det C`` is trusted (LU in floats) only below this condition number
MAX_COND = 1e10


# -- interval evaluation of sympy expressions --------------------------------------

def _const(value):
    """An enclosure of a sympy number: exact for integers, one ulp outward otherwise."""
    v = float(value)
    if value.is_Integer or (value.is_Rational and float(value) == value):
        return v, v
    return float(iv.down(v)), float(iv.up(v))


def interval_eval(expr: sp.Expr, env: dict, cache: dict | None = None):
    """``expr`` over boxes: ``(lo, hi)`` arrays, every operation rounded outward.

    Parameters
    ----------
    expr : sympy expression
        Sums, products, integer powers, ``sin``, ``cos``, ``sqrt`` of symbols and numbers.
    env : dict
        Each symbol to its interval ``(lo, hi)`` (arrays of one shape: one entry per box).
    cache : dict, optional
        Shared by the calls of one evaluation (a sub-expression is evaluated once).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> lo, hi = interval_eval(x**2 - 2*x, {x: (np.array([0.0]), np.array([1.0]))})
    >>> float(lo[0]) <= -1.0 and float(hi[0]) >= 1.0   # natural extension: [-2, 1] holds the range [-1, 0]
    True
    >>> lo, hi = interval_eval(sp.sin(x), {x: (np.array([0.5]), np.array([0.5]))})
    >>> bool(lo[0] <= math.sin(0.5) <= hi[0])
    True
    """
    cache = {} if cache is None else cache
    if expr in cache:
        return cache[expr]
    shape = np.shape(next(iter(env.values()))[0]) if env else ()
    if expr.is_Symbol:
        out = env[expr]
    elif expr.is_Number:
        lo, hi = _const(expr)
        out = np.full(shape, lo), np.full(shape, hi)
    elif expr.is_Add or expr.is_Mul:
        op = iv.add if expr.is_Add else iv.mul
        args = [interval_eval(a, env, cache) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = op(out[0], out[1], a[0], a[1])
    elif expr.is_Pow:
        base, ex = expr.args
        b = interval_eval(base, env, cache)
        if ex.is_Integer and int(ex) >= 0:
            out = iv.pow_int(b[0], b[1], int(ex))
        elif ex.is_Integer:
            p = iv.pow_int(b[0], b[1], -int(ex))
            out = iv.div(np.ones(shape), np.ones(shape), p[0], p[1])
        elif ex == sp.Rational(1, 2):
            out = iv.sqrt(b[0], b[1])
        else:
            raise ValueError(f"no interval form for the power {expr}")
    elif isinstance(expr, (sp.sin, sp.cos)):
        a = interval_eval(expr.args[0], env, cache)
        out = (iv.sin if isinstance(expr, sp.sin) else iv.cos)(a[0], a[1])
    else:
        raise ValueError(f"no interval form for {expr}")
    cache[expr] = out
    return out


def interval_matrix(entries, symbols, lo, hi):
    """The matrix of sympy ``entries`` (``r × c``) over the boxes ``lo, hi`` (``(B, n)``):
    two arrays ``(B, r, c)``."""
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    env = {s: (lo[:, k], hi[:, k]) for k, s in enumerate(symbols)}
    cache: dict = {}
    rows, cols = len(entries), len(entries[0])
    mlo, mhi = np.empty((len(lo), rows, cols)), np.empty((len(lo), rows, cols))
    for r in range(rows):
        for c in range(cols):
            mlo[:, r, c], mhi[:, r, c] = interval_eval(sp.sympify(entries[r][c]), env, cache)
    return mlo, mhi


def regular_sign(alo, ahi) -> np.ndarray:
    """``(B,)``: ``+1`` or ``-1`` where every matrix of the interval matrix ``[alo, ahi]``
    (``(B, k, k)``) is proved non-singular (the sign of its determinant, the same for
    all of them), ``0`` where it is not proved.

    The test: ``C = mid⁻¹`` in floats, ``‖I - C·[A]‖_∞ < 1`` rounded outward.

    Examples
    --------
    >>> a = np.array([[[2.0, 0.0], [0.0, 1.0]]])
    >>> regular_sign(a - 0.1, a + 0.1), regular_sign(-a - 0.1, -a + 0.1)   # det ≈ 2 > 0 both
    (array([1]), array([1]))
    >>> b = np.array([[[0.0, 1.0], [1.0, 0.0]]])
    >>> regular_sign(b - 0.1, b + 0.1), regular_sign(b - 2.0, b + 2.0)     # det ≈ -1; then 0 inside
    (array([-1]), array([0]))
    """
    alo, ahi = np.asarray(alo, dtype=float), np.asarray(ahi, dtype=float)
    B, k, _ = alo.shape
    out = np.zeros(B, dtype=int)
    finite = np.isfinite(alo).all(axis=(1, 2)) & np.isfinite(ahi).all(axis=(1, 2))
    mid = np.where(finite[:, None, None], 0.5 * alo + 0.5 * ahi, 0.0)
    with np.errstate(all="ignore"):
        good = finite & (np.linalg.cond(mid) < MAX_COND)
    if not good.any():
        return out
    idx = np.nonzero(good)[0]
    C = np.linalg.inv(mid[idx])
    # [E] = I - C·[A], each entry a rigorous sum of products
    plo, phi = iv.mul(C[:, :, :, None], C[:, :, :, None], alo[idx][:, None, :, :], ahi[idx][:, None, :, :])
    slo, shi = plo[:, :, 0, :], phi[:, :, 0, :]
    for t in range(1, k):
        slo, shi = iv.add(slo, shi, plo[:, :, t, :], phi[:, :, t, :])
    eye = np.eye(k)[None]
    elo, ehi = iv.sub(eye, eye, slo, shi)
    mag = np.maximum(np.abs(elo), np.abs(ehi))
    norm = mag[:, :, 0]
    for t in range(1, k):
        norm = iv.up(norm + mag[:, :, t])
    ok = np.all(norm < 1.0, axis=1)
    out[idx[ok]] = np.sign(np.linalg.det(C[ok])).astype(int)
    return out


# -- the singular points -----------------------------------------------------------

KINDS = ("loop", "output", "input")


@dataclass
class SingularBox:
    """A box that holds singular configurations (a solution cluster of the singular system).

    ``certified``: exactly one singular configuration of the kind in it (a regular root
    of the square system); ``point``: a float configuration in it (Newton on the
    singular system from its centre, or the centre); ``sigma``: the smallest singular
    value of ``J`` over the largest there (small: a loop singularity too).
    """

    lo: np.ndarray
    hi: np.ndarray
    certified: bool
    point: np.ndarray
    sigma: float
    loop: bool


@dataclass
class RegularBox:
    """A box off the singular set: a certified manifold box of the curve (one sheet)
    on which the determinant is proved non-zero, of sign ``sign`` (``0`` for the loop
    kind, which has no determinant of its own: ``rank J = m`` is what is proved)."""

    lo: np.ndarray
    hi: np.ndarray
    sign: int
    parameters: tuple[int, ...] = ()


@dataclass
class SingularSet:
    """What :func:`singular` found: the singular boxes, the boxes off the set, the
    undecided ones, and whether the search was complete (``complete``: every singular
    configuration of the kind in the ranges lies in a box of :attr:`points`)."""

    kind: str
    variables: list[str]
    drive: list[str]
    points: list[SingularBox]
    regular: list[RegularBox] = field(default_factory=list)
    undecided: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    complete: bool = True
    status: str = "solved"
    periodic: tuple[int, ...] = ()
    stats: dict = field(default_factory=dict)


def _periodic(store) -> tuple[int, ...]:
    return tuple(j for j, v in enumerate(store.variables)
                 if v.periodic and abs((v.hi - v.lo) - 2 * math.pi) <= 1e-12 * (1 + abs(v.hi)))


def jacobian(store) -> sp.Matrix:
    """``∂f/∂x`` of the store's primary equations, ``m × n``."""
    store = store.as_sympy()  # an equations or Minibex model holds the engine's own expressions
    eqs = [e.expr for e in store.primary_equations()]
    return sp.Matrix([[sp.diff(e, s) for s in store.symbols] for e in eqs])


def minor(J: sp.Matrix, drop) -> sp.Expr:
    """``det J_{-drop}``: the determinant without the column ``drop`` (an int, or a
    sequence of ``d`` columns for a ``d``-dof mechanism; Berkowitz: no division)."""
    drop = _columns(drop)
    cols = [c for c in range(J.shape[1]) if c not in drop]
    return J[:, cols].det(method="berkowitz")


def _columns(drive) -> tuple[int, ...]:
    """``drive`` (an int, a sequence of ints, or None) as a tuple of columns."""
    if drive is None:
        return ()
    if isinstance(drive, (int, np.integer)):
        return (int(drive),)
    return tuple(int(j) for j in drive)


def singular_system(store, kind: str = "loop", drive=None) -> ConstraintStore:
    """The store whose solutions are the singular configurations of ``kind``.

    ``d = n - m`` degrees of freedom. For an input or output kind its primary
    equations are ``f = 0`` and the minor ``det J_{-drive}`` (``drive``: ``d`` columns):
    square for one dof (isolated points), a ``(d - 1)``-manifold otherwise (a curve of
    a two-dof mechanism), which the solver covers with manifold boxes. For the loop kind
    (``rank J < m``: every minor zero) ``d`` minors are primary (a square system:
    those that drop the columns ``{i, ..., i + d - 1}``, ``i < d``) and the others are
    pruning equations.
    """
    n, m = len(store.variables), len(store.primary_equations())
    d = n - m
    if d < 1:
        raise ValueError(f"singular configurations of a mechanism: {m} equations in {n} unknowns leave "
                         f"{d} degrees of freedom")
    out = ConstraintStore(name=f"{store.name}-singular-{kind}")
    for v in store.variables:
        out.add_variable(v.name, v.lo, v.hi, periodic=v.periodic)
    for e in store.equations:
        out.add_equation(e.expr, name=e.name, primary=e.primary, source=e.source, relation=e.relation)
    J = jacobian(store)

    def label(cols):
        return f"det J_-{','.join(store.names[j] for j in cols)}"

    if kind != "loop":
        cols = _columns(drive)
        if len(cols) != d:
            raise ValueError(f"{kind} singularities of a {d}-dof mechanism need {d} joints, got {len(cols)}")
        out.add_equation(minor(J, cols), name=label(cols), source="singular")
        return out
    import itertools

    primary = [tuple(range(i, i + d)) for i in range(d)]
    for cols in primary:
        out.add_equation(minor(J, cols), name=label(cols), source="singular")
    for cols in itertools.combinations(range(n), d):
        if cols not in primary:
            out.add_equation(minor(J, cols), name=label(cols), primary=False, source="singular")
    return out


def _sigma(jac_f, x) -> float:
    s = np.linalg.svd(np.asarray(jac_f(*x), dtype=float), compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def _newton(f, jf, x, iterations=30):
    """Gauss-Newton (least squares) on ``f = 0`` from ``x``; ``x`` itself if it does not converge."""
    y = np.array(x, dtype=float)
    for _ in range(iterations):
        F = np.asarray(f(*y), dtype=float)
        if np.max(np.abs(F)) < 1e-14:
            break
        d = np.linalg.lstsq(np.asarray(jf(*y), dtype=float), F, rcond=1e-12)[0]
        if not np.all(np.isfinite(d)):
            return np.array(x, dtype=float)
        y = y - d
    return y


def singular_points(store, kind: str = "loop", drive=None, options=None, initial=None):
    """The boxes that hold the singular configurations of ``kind``, and how the solve ended.

    For one dof, and for the loop kind, the solution clusters of a square system; for
    an input or output kind of a ``d ≥ 2``-dof mechanism, the boxes of the singular
    manifold's cover (``certified``: a manifold box, one sheet of it) and its boxes at
    epsilon. ``initial`` is the box to search (default the store's ranges).

    Returns
    -------
    points : list of SingularBox
    result : SolveResult
        The solve of :func:`singular_system`.
    """
    from cuik.core.solver import Solver, SolverOptions

    system = singular_system(store, kind, drive)
    surface = len(system.primary_equations()) < len(system.variables)
    opts = dataclasses.replace(options or SolverOptions(), manifold=surface)
    result = Solver(system, opts).solve(initial=initial)
    prim = [e.expr for e in system.primary_equations()]
    f = sp.lambdify(system.symbols, prim, "math")
    jf = sp.lambdify(system.symbols, sp.Matrix(prim).jacobian(system.symbols).tolist(), "math")
    loop_j = sp.lambdify(store.as_sympy().symbols, jacobian(store).tolist(), "math")
    points = []
    if surface:
        boxes = [(b.lo, b.hi, True) for b in result.manifold]
        boxes += [(lo, hi, False) for lo, hi, _ in list(result.unknown) + list(result.boundary)]
    else:
        boxes = [(c.lo, c.hi, bool(c.certified)) for c in result.solutions]
    for lo, hi, certified in boxes:
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        x = _newton(f, jf, 0.5 * (lo + hi))
        if not (np.all(lo - 1e-9 <= x) and np.all(x <= hi + 1e-9)):
            x = 0.5 * (lo + hi)
        s = _sigma(loop_j, x)
        points.append(SingularBox(lo, hi, certified, x, s, s <= LOOP_SIGMA))
    return points, result


def _split_and_prove(solver, box, entries, symbols, min_width, depth, deadline):
    """``box`` (a certified manifold box) as regular boxes and undecided ones, by halving."""
    import time

    lo, hi = box.lo, box.hi
    mlo, mhi = interval_matrix(entries, symbols, lo[None], hi[None])
    sign = int(regular_sign(mlo, mhi)[0])
    if sign:
        return [RegularBox(lo.copy(), hi.copy(), sign, tuple(box.parameters))], []
    p = max(box.parameters, key=lambda j: hi[j] - lo[j])      # the widest parameter
    if depth >= MAX_DEPTH or hi[p] - lo[p] <= min_width or (deadline is not None and time.perf_counter() > deadline):
        return [], [(lo.copy(), hi.copy())]
    regular, undecided = [], []
    mid = 0.5 * (lo[p] + hi[p])
    for a, b in ((lo[p], mid), (mid, hi[p])):
        sub_lo, sub_hi = lo.copy(), hi.copy()
        sub_lo[p], sub_hi[p] = a, b
        res = solver.solve(initial=(sub_lo, sub_hi))
        for sub in res.manifold:
            if len(sub.parameters) != len(box.parameters):
                undecided.append((sub.lo.copy(), sub.hi.copy()))
                continue
            r, u = _split_and_prove(solver, sub, entries, symbols, min_width, depth + 1, deadline)
            regular += r
            undecided += u
        undecided += [(lo_, hi_) for lo_, hi_, _ in list(res.unknown) + list(res.boundary)]
        undecided += [(lo_, hi_) for lo_, hi_ in res.unfinished]
    return regular, undecided


def regular_boxes(store, result, kind: str = "loop", drive=None, *, min_width: float = MIN_WIDTH,
                  options=None, deadline: float | None = None):
    """The boxes of the curve (or the ``d``-manifold) off the singular set of ``kind``, and the
    undecided ones.

    ``result`` is a solve of ``store`` with manifold certification. For the loop kind
    these are its certified manifold boxes; otherwise each is tested (its interval
    minor ``J_{-drive}`` proved regular, :func:`regular_sign`) and split where it fails
    (halved along its widest parameter and solved again, down to ``min_width``).
    """
    from cuik.core.solver import Solver, SolverOptions

    if kind == "loop":
        return [RegularBox(b.lo.copy(), b.hi.copy(), 0, tuple(b.parameters)) for b in result.manifold], []
    J = jacobian(store)
    drop = _columns(drive)
    cols = [c for c in range(J.shape[1]) if c not in drop]
    entries = J[:, cols].tolist()
    symbols = store.as_sympy().symbols
    solver = Solver(store, dataclasses.replace(options or SolverOptions(), manifold=True))
    if len(store.variables) - len(store.primary_equations()) > 1:
        return _prove_surface(store, solver, list(result.manifold), entries, symbols, min_width, deadline)
    regular, undecided = [], []
    for box in result.manifold:
        r, u = _split_and_prove(solver, box, entries, symbols, min_width, 0, deadline)
        regular += r
        undecided += u
    return regular, undecided


def _signs(entries, symbols, boxes) -> np.ndarray:
    """:func:`regular_sign` of the interval minor over each ``(lo, hi, ...)`` box, in batches."""
    out = np.zeros(len(boxes), dtype=int)
    for a in range(0, len(boxes), 4096):
        part = boxes[a:a + 4096]
        mlo, mhi = interval_matrix(entries, symbols, np.array([b[0] for b in part]), np.array([b[1] for b in part]))
        out[a:a + len(part)] = regular_sign(mlo, mhi)
    return out


def _prove_surface(store, solver, boxes, entries, symbols, min_width, deadline):
    """:func:`regular_boxes` for ``d ≥ 2``, breadth first and in batches: the boxes not
    proved are halved along their widest parameter, each half certified again by the
    parametric Krawczyk test (with the same parameters: a tighter enclosure), or else
    solved again (:meth:`Solver.solve` from it), and tested again."""
    import time

    from cuik.core.manifold import ParametricKrawczyk

    test = ParametricKrawczyk.from_store(store)
    dlo, dhi = store.initial_box()
    free = _periodic(store)
    d = len(store.variables) - len(store.primary_equations())
    regular, undecided = [], []
    level = [(b.lo, b.hi, tuple(int(j) for j in b.parameters)) for b in boxes]
    for depth in range(MAX_DEPTH + 1):
        if not level:
            break
        signs = _signs(entries, symbols, level)
        halves = []
        late = deadline is not None and time.perf_counter() > deadline
        for (lo, hi, par), sign in zip(level, signs):
            if sign:
                regular.append(RegularBox(np.array(lo, dtype=float), np.array(hi, dtype=float), int(sign), par))
                continue
            p = max(par, key=lambda j: hi[j] - lo[j])
            if depth >= MAX_DEPTH or hi[p] - lo[p] <= min_width or late:
                undecided.append((np.array(lo, dtype=float), np.array(hi, dtype=float)))
                continue
            mid = 0.5 * (lo[p] + hi[p])
            for a, b in ((lo[p], mid), (mid, hi[p])):
                sub_lo, sub_hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
                sub_lo[p], sub_hi[p] = a, b
                halves.append((sub_lo, sub_hi, par))
        level = []
        if not halves:
            continue
        ok, klo, khi, params = test.certify(np.array([h[0] for h in halves]), np.array([h[1] for h in halves]),
                                            dlo, dhi, free)
        for i, (sub_lo, sub_hi, par) in enumerate(halves):
            if ok[i] and tuple(params[i]) == par:
                level.append((klo[i].copy(), khi[i].copy(), par))
                continue
            res = solver.solve(initial=(sub_lo, sub_hi))
            for sub in res.manifold:
                if len(sub.parameters) == d:
                    level.append((sub.lo.copy(), sub.hi.copy(), tuple(int(j) for j in sub.parameters)))
                else:
                    undecided.append((sub.lo.copy(), sub.hi.copy()))
            undecided += [(lo_, hi_) for lo_, hi_, _ in list(res.unknown) + list(res.boundary)]
            undecided += [(lo_, hi_) for lo_, hi_ in res.unfinished]
    undecided += [(np.array(lo, dtype=float), np.array(hi, dtype=float)) for lo, hi, _ in level]
    return regular, undecided


def singular(store, kind: str = "loop", drive=None, options=None,
             deadline: float | None = None, initial=None, min_width: float | None = None) -> SingularSet:
    """The singular set of a mechanism's configurations, and its certified complement.

    Parameters
    ----------
    store : ConstraintStore
        ``n`` unknowns, ``m = n - d`` primary equations (``d`` degrees of freedom).
    kind : str
        ``"loop"``, ``"output"`` (``drive`` is the input joint) or ``"input"``
        (``drive`` is the output joint).
    drive : int or sequence of int, optional
        The column of the input (output) joint; ``d`` columns for ``d`` dof.
    options : SolverOptions, optional
        For both solves (the singular system, and the cover of the configurations).
    deadline : float, optional
        A ``time.perf_counter()`` value after which boxes are no longer split.
    initial : pair of arrays, optional
        The box searched (joint limits; default the store's ranges). Both solves
        start from it; the cover's certified boxes may reach past it along whole-turn
        angles.
    min_width : float, optional
        A box whose minor is not proved regular is split down to this width of its
        widest parameter (default :data:`MIN_WIDTH` for one dof,
        :data:`MIN_WIDTH_SURFACE` beyond).

    With ``d ≥ 2`` and an input or output kind the singular set is a ``(d - 1)``-manifold
    (the five-bar's type II curve), covered by the solver's manifold boxes
    (:attr:`SingularSet.points`, ``certified`` for the certified ones).

    Examples
    --------
    The curve ``y² = x²(x + 1)`` (a nodal cubic) is singular at the origin only, where
    its two branches cross; driven by ``x``, it is also singular where ``x`` turns back,
    at ``(-1, 0)``:

    >>> store = ConstraintStore()
    >>> _ = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    >>> store.add_equation("y^2 - x^2*(x + 1) = 0")
    >>> s = singular(store, "loop")
    >>> [(round(float(p.point[0]), 6) + 0, round(float(p.point[1]), 6) + 0) for p in s.points], s.complete
    ([(0.0, 0.0)], True)
    >>> s = singular(store, "output", drive=0)
    >>> sorted((round(float(p.point[0]), 6) + 0, p.certified) for p in s.points)
    [(-1.0, True), (0.0, False)]
    >>> len(s.regular) > 0 and all(r.sign in (-1, 1) for r in s.regular)
    True
    """
    import time

    from cuik.core.result import Status
    from cuik.core.solver import Solver, SolverOptions

    t0 = time.perf_counter()
    if kind not in KINDS:
        raise ValueError(f"kind is one of {', '.join(KINDS)}, not {kind!r}")
    if kind != "loop" and drive is None:
        raise ValueError(f"{kind} singularities need the {'input' if kind == 'output' else 'output'} joint")
    options = options or SolverOptions()
    dof = len(store.variables) - len(store.primary_equations())
    if min_width is None:
        min_width = MIN_WIDTH if dof == 1 else MIN_WIDTH_SURFACE
    points, sres = singular_points(store, kind, drive, options, initial=initial)
    t1 = time.perf_counter()
    cover_opts = dataclasses.replace(options, manifold=True)
    if options.timeout is not None:   # the timeout bounds both solves together
        cover_opts = dataclasses.replace(cover_opts, timeout=max(options.timeout - (t1 - t0), 0.01))
        end = t0 + options.timeout
        deadline = end if deadline is None else min(deadline, end)
    cover = Solver(store, cover_opts).solve(initial=initial)
    regular, undecided = regular_boxes(store, cover, kind, drive, options=options, deadline=deadline,
                                       min_width=min_width)
    undecided += [(lo, hi) for lo, hi, _ in list(cover.unknown) + list(cover.boundary)]
    # complete: every singular configuration is in a box of ``points`` (the cover only adds
    # the boxes off the set: a cut-short cover leaves more undecided, nothing wrong)
    complete = sres.status in (Status.SOLVED, Status.INFEASIBLE)
    stats = {"singular_boxes_processed": sres.stats.get("boxes_processed", 0),
             "cover_boxes_processed": cover.stats.get("boxes_processed", 0),
             "singular_seconds": round(t1 - t0, 6), "seconds": round(time.perf_counter() - t0, 6),
             "regular_boxes": len(regular), "undecided_boxes": len(undecided), "dof": dof,
             "cover_boxes": len(cover.manifold), "cover_status": cover.status.value}
    if dof > 1:
        stats["singular_clusters"] = len(sres.solutions)
    return SingularSet(kind, list(store.names), [store.names[j] for j in _columns(drive)], points, regular,
                       undecided, complete, sres.status.value, _periodic(store), stats)
