"""Kinematic graphs, their cycle basis, and the loop equations they compile to.

Frames (bodies, robot poses, landmarks) are nodes; a *link* between two frames is
a short chain of elementary transforms ``Tx Ty Tz Rx Ry Rz`` whose parameters are
constants or store variables. Every edge outside a breadth-first expansion tree
closes one cycle through the deepest common ancestor of its ends (section III of
the CuikSLAM paper); each cycle is a loop equation ``L1 · L2 · … · Ln = I``.

Both front ends (``mechanisms`` and ``slam``) build a :class:`KinematicGraph` and
call :func:`add_loops` to put its loop equations into a
:class:`~cuik.store.ConstraintStore`.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Iterable, Sequence, Union

import sympy as sp

from .store import ConstraintStore

KINDS = ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")
PLANAR_KINDS = frozenset({"Tx", "Ty", "Rz"})

Value = Union[float, int, str]


@dataclass(frozen=True)
class Elementary:
    """One elementary transform ``kind(sign · value)``.

    ``value`` is a number (a fixed parameter) or the name of a store variable.
    ``sign = -1`` gives the inverse transform, e.g. ``Rz(-θ)``.
    """

    kind: str
    value: Value
    sign: int = 1

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown elementary transform {self.kind!r}")
        if self.sign not in (1, -1):
            raise ValueError("sign must be +1 or -1")

    @property
    def is_variable(self) -> bool:
        return isinstance(self.value, str)

    def inverse(self) -> "Elementary":
        return Elementary(self.kind, self.value, -self.sign)

    def parameter(self, symbols: dict[str, sp.Symbol]) -> sp.Expr:
        """The signed parameter as a sympy expression (a symbol or a number)."""
        if self.is_variable:
            return self.sign * symbols[self.value]
        return sp.Float(self.sign * float(self.value)) if self.value != 0 else sp.Integer(0)


Link = tuple[Elementary, ...]


def link(*elements: tuple[str, Value]) -> Link:
    """Build a link from ``(kind, value)`` pairs, dropping constant zeros.

    Examples
    --------
    >>> link(("Tx", 1.0), ("Ty", 0.0), ("Rz", "theta"))
    (Elementary(kind='Tx', value=1.0, sign=1), Elementary(kind='Rz', value='theta', sign=1))
    """
    out = []
    for kind, value in elements:
        if not isinstance(value, str) and float(value) == 0.0:
            continue
        out.append(Elementary(kind, value if isinstance(value, str) else float(value)))
    return tuple(out)


def inverse(chain: Sequence[Elementary]) -> Link:
    """The inverse link: ``(E1 · … · Ek)^-1 = Ek^-1 · … · E1^-1``."""
    return tuple(e.inverse() for e in reversed(chain))


def is_planar(chain: Iterable[Elementary]) -> bool:
    """True when the chain only translates in x, y and rotates about z."""
    return all(e.kind in PLANAR_KINDS for e in chain)


def elementary_matrix(e: Elementary, symbols: dict[str, sp.Symbol]) -> sp.Matrix:
    """The 4×4 homogeneous matrix of one elementary transform."""
    p = e.parameter(symbols)
    m = sp.eye(4)
    if e.kind[0] == "T":
        m[{"x": 0, "y": 1, "z": 2}[e.kind[1]], 3] = p
        return m
    c, s = sp.cos(p), sp.sin(p)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def chain_matrix(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]) -> sp.Matrix:
    """The 4×4 product ``E1 · E2 · … · Ek`` (the identity for an empty chain)."""
    m = sp.eye(4)
    for e in chain:
        m = m * elementary_matrix(e, symbols)
    return m


def planar_closure(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]):
    """The planar product of a chain in closed form ``(φ, x, y)``.

    ``Tx(a)`` adds ``a·(cos φ, sin φ)``, ``Ty(b)`` adds ``b·(-sin φ, cos φ)`` and
    ``Rz(θ)`` adds θ to φ, where φ is the angle accumulated so far; so
    ``x = Σ_k a_k cos φ_k - b_k sin φ_k`` and ``y = Σ_k a_k sin φ_k + b_k cos φ_k``.
    Keeping the angle sums unexpanded gives each variable few occurrences, which
    is what makes forward-backward contraction tight.
    """
    phi = sp.Integer(0)
    x = sp.Integer(0)
    y = sp.Integer(0)
    for e in chain:
        p = e.parameter(symbols)
        if e.kind == "Rz":
            phi = phi + p
        elif e.kind == "Tx":
            x, y = x + p * sp.cos(phi), y + p * sp.sin(phi)
        elif e.kind == "Ty":
            x, y = x - p * sp.sin(phi), y + p * sp.cos(phi)
        else:
            raise ValueError(f"{e.kind} is not planar")
    return phi, x, y


@dataclass
class Cycle:
    """One cycle of the basis: the edges around it, each with its direction.

    ``steps`` is a list of ``(edge_id, forward)``; the loop equation is the
    product of ``link(edge)`` (``forward``) or its inverse, in this order, ``= I``.
    ``closing_edge`` is the edge outside the expansion tree that made the cycle.
    """

    steps: list[tuple[int, bool]]
    closing_edge: int
    start: str

    def chain(self, graph: "KinematicGraph") -> Link:
        out: list[Elementary] = []
        for eid, forward in self.steps:
            lk = graph.edges[eid].link
            out.extend(lk if forward else inverse(lk))
        return tuple(out)


@dataclass
class Edge:
    """A link from frame ``source`` to frame ``target``."""

    source: str
    target: str
    link: Link
    name: str


@dataclass
class KinematicGraph:
    """Frames and links, with an expansion tree grown breadth-first from ``root``.

    The tree grows online: a link to a new frame makes it a child of the frame it
    hangs from; a link between two frames already in the tree closes a cycle
    through their deepest common ancestor. :meth:`add_link` returns the cycles
    it closed, so an online user (SLAM) can propagate only what is new. A user
    who knows the whole graph up front (a mechanism) adds the links and calls
    :meth:`rebuild_tree`, which makes the tree breadth-first over the whole graph.
    """

    root: str
    edges: list[Edge] = field(default_factory=list)
    parent: dict[str, tuple[str, int] | None] = field(default_factory=dict)  # frame -> (parent, edge id)
    depth: dict[str, int] = field(default_factory=dict)
    cycles: list[Cycle] = field(default_factory=list)
    frames: list[str] = field(default_factory=list)

    def __post_init__(self):
        if self.root not in self.parent:
            self.parent[self.root] = None
            self.depth[self.root] = 0
            self.frames.append(self.root)

    # -- building --------------------------------------------------------------
    def add_link(self, source: str, target: str, chain: Sequence[Elementary],
                 name: str | None = None) -> list[Cycle]:
        """Add the link ``source -> target``; return the cycles it closes (0 or 1)."""
        eid = len(self.edges)
        self.edges.append(Edge(source, target, tuple(chain), name or f"{source}->{target}"))
        for frame in (source, target):
            if frame not in self.frames:
                self.frames.append(frame)
        known_s, known_t = source in self.depth, target in self.depth
        if known_s and not known_t:
            self._attach(target, source, eid)
            return []
        if known_t and not known_s:
            self._attach(source, target, eid)
            return []
        if not known_s and not known_t:
            return []  # floating until rebuild_tree (a mechanism read in any order)
        cycle = self._close(eid)
        self.cycles.append(cycle)
        return [cycle]

    def _attach(self, child: str, parent: str, eid: int) -> None:
        self.parent[child] = (parent, eid)
        self.depth[child] = self.depth[parent] + 1

    def rebuild_tree(self) -> list[Cycle]:
        """Recompute the expansion tree breadth-first from the root over all links,
        and the cycle basis with it; return the cycles."""
        adjacency: dict[str, list[tuple[str, int]]] = {f: [] for f in self.frames}
        for eid, e in enumerate(self.edges):
            adjacency[e.source].append((e.target, eid))
            adjacency[e.target].append((e.source, eid))
        self.parent = {self.root: None}
        self.depth = {self.root: 0}
        tree_edges: set[int] = set()
        queue = deque([self.root])
        while queue:
            frame = queue.popleft()
            for other, eid in adjacency[frame]:
                if other not in self.depth:
                    self._attach(other, frame, eid)
                    tree_edges.add(eid)
                    queue.append(other)
        self.cycles = [self._close(eid) for eid, e in enumerate(self.edges)
                       if eid not in tree_edges and e.source in self.depth and e.target in self.depth]
        return self.cycles

    def unreachable(self) -> list[str]:
        """Frames not connected to the root."""
        return [f for f in self.frames if f not in self.depth]

    # -- paths and cycles ------------------------------------------------------
    def path_from_root(self, frame: str) -> list[tuple[int, bool]]:
        """Tree path root -> frame as ``(edge_id, forward)`` steps."""
        steps = []
        while self.parent[frame] is not None:
            up, eid = self.parent[frame]
            steps.append((eid, self.edges[eid].source == up))
            frame = up
        return steps[::-1]

    def _close(self, eid: int) -> Cycle:
        """The cycle of a non-tree edge a->b: c ⇝ a, a -> b, b ⇝ c, c the deepest
        common ancestor of a and b."""
        a, b = self.edges[eid].source, self.edges[eid].target
        down_a, down_b = [], []  # steps from ancestors down to a, b (collected upwards)
        x, y = a, b
        while x != y:
            if self.depth[x] >= self.depth[y]:
                up, e = self.parent[x]
                down_a.append((e, self.edges[e].source == up))
                x = up
            else:
                up, e = self.parent[y]
                down_b.append((e, self.edges[e].source == up))
                y = up
        steps = down_a[::-1] + [(eid, True)] + [(e, not fw) for e, fw in down_b]
        return Cycle(steps=steps, closing_edge=eid, start=x)

    def cycle_variables(self, cycle: Cycle) -> set[str]:
        return {el.value for el in cycle.chain(self) if el.is_variable}


def loop_equations(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]):
    """The equations ``expr = 0`` of the loop ``chain = I``.

    Returns a list of ``(label, expr, primary)``. Planar loops give
    ``x = 0``, ``y = 0``, ``sin φ = 0`` (primary: the square part that interval
    Newton uses) and ``cos φ - 1 = 0`` (which keeps φ ≡ 0 mod 2π, not π).
    Spatial loops give the translation and the rotation entries ``R21, R02, R10``
    (primary: near the identity they are the rotation vector) and the diagonal
    ``Rii - 1`` (pruning only). Equations that reduce to identities are dropped.
    """
    if is_planar(chain):
        phi, x, y = planar_closure(chain, symbols)
        candidates = [("x", x, True), ("y", y, True),
                      ("sin", sp.sin(phi), True), ("cos", sp.cos(phi) - 1, False)]
    else:
        m = chain_matrix(chain, symbols)
        candidates = [("tx", m[0, 3], True), ("ty", m[1, 3], True), ("tz", m[2, 3], True),
                      ("r21", m[2, 1], True), ("r02", m[0, 2], True), ("r10", m[1, 0], True),
                      ("r00", m[0, 0] - 1, False), ("r11", m[1, 1] - 1, False),
                      ("r22", m[2, 2] - 1, False)]
    out = []
    for label, expr, primary in candidates:
        if expr == 0 or (not expr.free_symbols and abs(float(expr)) < 1e-12):
            continue  # an identity
        out.append((label, expr, primary))
    return out


def add_loops(store: ConstraintStore, graph: KinematicGraph,
              cycles: Sequence[Cycle] | None = None) -> list[int]:
    """Add the loop equations of ``cycles`` (default: all of the graph's) to the store.

    Returns the indices of the new equations in ``store.equations``.
    """
    symbols = {v.name: v.symbol for v in store.variables}
    added = []
    for k, cycle in enumerate(graph.cycles if cycles is None else cycles):
        chain = cycle.chain(graph)
        closing = graph.edges[cycle.closing_edge].name
        for label, expr, primary in loop_equations(chain, symbols):
            added.append(len(store.equations))
            store.add_equation(expr, name=f"loop[{closing}].{label}", primary=primary,
                               source=f"cycle closed by {closing}")
    return added
