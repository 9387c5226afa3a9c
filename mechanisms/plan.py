"""Certified paths through the configuration curve of a one-dof mechanism (``cuik plan``).

The configurations of a one-dof mechanism form a curve ``f(x) = 0`` (``m`` loop
equations, ``n = m + 1`` joints). :func:`plan` answers "can the mechanism move from
``a`` to ``b`` inside the joint ranges?" with one of:

- **a path**: configurations from ``a`` to ``b``, every two consecutive ones in one
  certified step box of :func:`mechanisms.trace.trace` (a box that the parametric
  Krawczyk test proves to hold exactly one sheet of the curve, the graph of a smooth
  function over one joint: the two points are on one arc, and the mechanism moves
  from one to the other along it). Where the path goes from one branch to another it
  passes through a **singular point** (a change point), listed in
  :attr:`Plan.singular`; ``avoid_singular`` forbids that, and ``inputs`` also forbids
  the turning points of the input joints (where the mechanism driven by them is
  singular);
- **a proof that there is none**: ``a`` and ``b`` lie in different connected
  components of the union of every box of a complete solve (status ``solved``: the
  certified manifold boxes and the boxes at epsilon together hold every configuration
  in the ranges). A continuous motion stays in the union, and the components of a
  finite union of closed boxes are closed and disjoint (``φ`` modulo 2π for
  whole-turn joints: the solver's clusters), so it cannot leave its component;
- **undecided**, with the reason (the trace did not reach one of them, or the only
  connections pass through singular points when they are forbidden).

The proof needs no trace, the path no proof: both come from one solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: a configuration is in a box when within this of it (in every unknown)
LOCATE_TOL = 1e-9


@dataclass
class Plan:
    """The answer of :func:`plan`.

    Attributes
    ----------
    verdict : str
        ``"path"``, ``"no-path"`` (proved) or ``"undecided"``.
    reason : str
        One sentence: why.
    points : array ``(K, n)``
        The path's configurations (angles continuous along it), ``a`` first, ``b`` last;
        empty unless a path.
    boxes : list of (lo, hi)
        The certified step box that holds each two consecutive points (``None`` at a
        singular point, where two branches meet).
    singular : list of int
        Indices in :attr:`points` of the singular points the path passes through.
    components : tuple of two sets
        The clusters of the solve that hold ``a`` and ``b``.
    """

    verdict: str
    reason: str
    points: np.ndarray
    boxes: list = field(default_factory=list)
    singular: list[int] = field(default_factory=list)
    components: tuple = (set(), set())
    stats: dict = field(default_factory=dict)


def limited_store(store, limits: dict):
    """A copy of ``store`` with the ranges of some unknowns narrowed: ``{column: (lo, hi)}``.

    A narrowed angle is no longer a whole turn (not periodic): the curve ends at its
    limits, where the solve puts boundary boxes and the trace ends its branches.

    Examples
    --------
    >>> from cuik import ConstraintStore
    >>> s = ConstraintStore()
    >>> _ = s.add_variable("x", -2, 2), s.add_variable("y", -2, 2)
    >>> s.add_equation("x^2 + y^2 = 1")
    >>> [(v.lo, v.hi) for v in limited_store(s, {0: (0.0, 1.5)}).variables]
    [(0.0, 1.5), (-2.0, 2.0)]
    """
    from cuik.core.store import ConstraintStore

    out = ConstraintStore(name=getattr(store, "name", ""))
    for j, v in enumerate(store.variables):
        if j in limits:
            lo, hi = limits[j]
            out.add_variable(v.name, max(lo, v.lo), min(hi, v.hi),
                             periodic=v.periodic and max(lo, v.lo) == v.lo and min(hi, v.hi) == v.hi)
        else:
            out.add_variable(v.name, v.lo, v.hi, periodic=v.periodic)
    for e in store.equations:
        out.add_equation(e.expr, name=e.name, primary=e.primary, source=e.source, relation=e.relation)
    return out


def _periodic(store) -> tuple[int, ...]:
    return tuple(j for j, v in enumerate(store.variables)
                 if v.periodic and abs((v.hi - v.lo) - 2 * math.pi) <= 1e-12 * (1 + abs(v.hi)))


def _inside(x, lo, hi, periodic, tol=LOCATE_TOL) -> bool:
    x = np.array(x, dtype=float)
    for j in periodic:
        x[j] = lo[j] + np.mod(x[j] - lo[j] + tol, 2 * math.pi) - tol
    return bool(np.all(lo - tol <= x) and np.all(x <= hi + tol))


def components_of(result, x, periodic) -> set[int]:
    """The clusters of ``result`` (a solve with manifold boxes) whose boxes hold ``x``."""
    out = set()
    for b in result.manifold:
        if _inside(x, b.lo, b.hi, periodic):
            out.add(int(b.cluster))
    for lo, hi, c in list(result.unknown) + list(result.boundary):
        if _inside(x, np.asarray(lo), np.asarray(hi), periodic):
            out.add(int(c))
    return out


def _locate(curve, x, periodic):
    """``(branch, step)`` of the first certified step box that holds ``x``, or None."""
    for k, b in enumerate(curve.branches):
        for i, box in enumerate(_segment_boxes(b)):   # segment i joins points i and i + 1
            if box is not None and _inside(x, box[0], box[1], periodic):
                return k, i
    return None


def _turn(x, ref, periodic):
    """``x`` with its periodic components brought next to ``ref``."""
    x = np.array(x, dtype=float)
    for j in periodic:
        x[j] = ref[j] + math.remainder(x[j] - ref[j], 2 * math.pi)
    return x


def _length(points, periodic) -> float:
    if len(points) < 2:
        return 0.0
    d = np.diff(np.array(points), axis=0)
    for j in periodic:
        d[:, j] = np.remainder(d[:, j] + math.pi, 2 * math.pi) - math.pi
    return float(np.sum(np.linalg.norm(d, axis=1)))


def _blocked(boxes, forbidden, periodic) -> bool:
    """True when a forbidden point (a turning point of an input) lies in one of the boxes."""
    return any(box is not None and _inside(p, box[0], box[1], periodic, 0.0) for p in forbidden for box in boxes)


def plan(store, result, curve, start, goal, *, avoid_singular: bool = False, inputs=()) -> Plan:
    """A certified path from ``start`` to ``goal`` on the curve, or a proof that there is none.

    Parameters
    ----------
    store : ConstraintStore
    result : SolveResult
        A solve of ``store`` with manifold boxes (its clusters give the proof).
    curve : Trace
        :func:`mechanisms.trace.trace` of ``result`` (its branches give the path).
    start, goal : arrays ``(n,)``
        Configurations on the curve.
    avoid_singular : bool
        No singular point on the path (nor, with ``inputs``, a turning point of an input).
    inputs : sequence of int
        Input joints (columns) whose turning points are singular when driven by them.

    Examples
    --------
    The circle ``x² + y² = 1`` and the line pair ``y = ±0.5`` apart from it: one arc per
    piece. On the circle, from ``(1, 0)`` to ``(-1, 0)``; from the circle to a point of
    the ellipse far from it there is no path (two components):

    >>> from cuik import ConstraintStore, Solver
    >>> from mechanisms.trace import trace
    >>> store = ConstraintStore()
    >>> _ = store.add_variable("x", -3, 3), store.add_variable("y", -3, 3)
    >>> store.add_equation("(x^2 + y^2 - 1)*((x - 2)^2 + y^2 - 0.25) = 0")
    >>> result = Solver(store).solve()
    >>> p = plan(store, result, trace(store, result), [1.0, 0.0], [-1.0, 0.0])
    >>> p.verdict, bool(np.allclose(np.hypot(p.points[:, 0], p.points[:, 1]), 1.0))
    ('path', True)
    >>> plan(store, result, trace(store, result), [1.0, 0.0], [2.5, 0.0]).verdict
    'no-path'
    """
    periodic = _periodic(store)
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    c1, c2 = components_of(result, start, periodic), components_of(result, goal, periodic)
    stats = {"branches": len(curve.branches), "manifold_boxes": len(result.manifold)}
    complete = result.status.value == "solved" and result.stats.get("grouped", True) is not False
    if c1 and c2 and not (c1 & c2) and complete:
        return Plan("no-path", f"the two configurations lie in different connected components of the complete "
                               f"cover (clusters {sorted(c1)} and {sorted(c2)} of {len(result.solutions)}): "
                               "no motion inside the joint ranges joins them", np.zeros((0, len(start))),
                    components=(c1, c2), stats=stats)
    if not c1 or not c2:
        which = "start" if not c1 else "goal"
        reason = (f"the {which} is in no box of the cover" + ("" if complete else " (the solve was cut short)"))
        return Plan("undecided", reason, np.zeros((0, len(start))), components=(c1, c2), stats=stats)
    l1, l2 = _locate(curve, start, periodic), _locate(curve, goal, periodic)
    if l1 is None or l2 is None:
        return Plan("undecided", f"the {'start' if l1 is None else 'goal'} is in no certified step of the trace "
                                 "(next to a singular point, or the trace is unfinished)",
                    np.zeros((0, len(start))), components=(c1, c2), stats=stats)
    forbidden = [t.point for t in curve.turning if t.variable in set(inputs)] if avoid_singular else []
    route = _route(curve, l1, l2, start, goal, periodic, avoid_singular, forbidden)
    if route is None:
        why = ("every route passes a singular point or a turning point of an input, which are forbidden"
               if avoid_singular else "no traced route joins them")
        return Plan("undecided", why + " (not proved impossible: the cover's components are joined there)",
                    np.zeros((0, len(start))), components=(c1, c2), stats=stats)
    points, boxes, singular = route
    pts = [np.asarray(points[0], dtype=float)]
    for p in points[1:]:
        pts.append(_turn(p, pts[-1], periodic))
    return Plan("path", "a path through certified step boxes" + (
        f", through {len(singular)} singular point(s)" if singular else ""), np.array(pts), boxes, singular,
        (c1, c2), stats)


def _segment_boxes(branch) -> list:
    """The certified box of each segment of a branch (``None`` for the last step to a singular
    point, which the trace appends without a box)."""
    boxes = list(branch.boxes)
    if branch.ends[0] == "singular":
        boxes = [None] + boxes
    if branch.ends[1] == "singular":
        boxes = boxes + [None]
    missing = len(branch.points) - 1 - len(boxes)
    return boxes + [None] * max(missing, 0) if missing >= 0 else boxes[: len(branch.points) - 1]


def _route(curve, l1, l2, start, goal, periodic, avoid_singular, forbidden):
    """The shortest route over the trace's points (Dijkstra): consecutive points of a branch
    are joined through their step box, a closed branch's ends are one point, and the branch
    ends at one singular point are one point. ``(points, boxes, singular indices)`` or None."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    nodes, seg = [], []                    # node -> point; edges (u, v, box)
    ident: dict = {}
    rep: dict = {}
    singular_nodes = set()
    index = {}
    for k, b in enumerate(curve.branches):
        boxes = _segment_boxes(b)
        for j, p in enumerate(b.points):
            key = (k, j)
            if b.closed and j == len(b.points) - 1:
                rep[key] = rep[(k, 0)]
                continue
            end_side = 0 if j == 0 else (1 if j == len(b.points) - 1 else None)
            if end_side is not None and b.ends[end_side] == "singular" and b.end_singular[end_side] >= 0:
                s = ("singular", b.end_singular[end_side])
                if s not in ident:
                    ident[s] = len(nodes)
                    nodes.append(np.asarray(p, dtype=float))
                    singular_nodes.add(ident[s])
                rep[key] = ident[s]
                continue
            rep[key] = len(nodes)
            nodes.append(np.asarray(p, dtype=float))
        for j, box in enumerate(boxes):
            seg.append((rep[(k, j)], rep[(k, j + 1)], box))
        index[k] = boxes
    S, G = len(nodes), len(nodes) + 1
    nodes += [start, goal]
    edges = []
    for u, v, box in seg:
        if avoid_singular and (u in singular_nodes or v in singular_nodes or box is None):
            continue
        if _blocked([box], forbidden, periodic):
            continue
        edges.append((u, v, box))
    for (k, i), end in ((l1, S), (l2, G)):
        box = index[k][i]
        for u in (rep[(k, i)], rep[(k, i + 1)]):
            if not (avoid_singular and u in singular_nodes):
                edges.append((end, u, box))
    k1, k2 = l1, l2
    if k1 == k2:
        edges.append((S, G, index[k1[0]][k1[1]]))     # both in one step box: on one sheet
    pts = np.array(nodes)

    def dist(u, v):
        d = pts[v] - pts[u]
        for j in periodic:
            d[j] = math.remainder(d[j], 2 * math.pi)
        return float(np.linalg.norm(d)) + 1e-15

    w = [dist(u, v) for u, v, _ in edges]
    rows = [u for u, _, _ in edges] + [v for _, v, _ in edges]
    cols = [v for _, v, _ in edges] + [u for u, _, _ in edges]
    graph = coo_matrix((w + w, (rows, cols)), shape=(len(nodes), len(nodes))).tocsr()
    _, pred = dijkstra(graph, indices=S, return_predecessors=True)
    if G != S and pred[G] < 0:
        return None
    chain = [G]
    while chain[-1] != S:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    box_of = {}
    for u, v, box in edges:
        box_of.setdefault((u, v), box)
        box_of.setdefault((v, u), box)
    boxes = [box_of.get((u, v)) for u, v in zip(chain[:-1], chain[1:])]
    singular = [i for i, u in enumerate(chain) if u in singular_nodes]
    return [pts[u] for u in chain], boxes, singular
