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

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Iterable, Sequence, Union

import mpmath
import numpy as np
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


#: constants of a folded rotation closer than this to 0 or ±1 are snapped to it
#: (``cos(pi/2)`` computed in floats is 6e-17: the model means 0)
SNAP = 1e-14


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


def elementary_numeric(e: Elementary, values: dict[str, float] | None = None) -> np.ndarray:
    """The 4×4 matrix of one elementary transform as floats.

    ``values`` gives the value of each variable parameter by name.
    """
    p = e.sign * float(values[e.value] if e.is_variable else e.value)
    m = np.eye(4)
    if e.kind[0] == "T":
        m["xyz".index(e.kind[1]), 3] = p
        return m
    c, s = math.cos(p), math.sin(p)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def chain_transform(chain: Sequence[Elementary], values: dict[str, float] | None = None) -> np.ndarray:
    """The numeric 4×4 product ``E1 · … · Ek`` at the given variable values.

    Forward kinematics in floats: what a solution box's midpoint is checked with.

    Examples
    --------
    >>> chain_transform(link(("Rz", "q"), ("Tx", 2.0)), {"q": 0.0})[:3, 3].tolist()
    [2.0, 0.0, 0.0]
    """
    m = np.eye(4)
    for e in chain:
        m = m @ elementary_numeric(e, values)
    return m


#: decimal digits of the constant folding: its rounding (1e-40) is far below the
#: one-ulp enclosure every constant gets in the tape, so folding loses no solution
FOLD_DPS = 40


def _elementary_exact(e: Elementary) -> np.ndarray:
    """The 4×4 matrix of a constant elementary transform, in mpmath at :data:`FOLD_DPS` digits."""
    with mpmath.workdps(FOLD_DPS):
        p = mpmath.mpf(e.sign) * mpmath.mpf(float(e.value))
        m = np.array([[mpmath.mpf(int(i == j)) for j in range(4)] for i in range(4)], dtype=object)
        if e.kind[0] == "T":
            m["xyz".index(e.kind[1]), 3] = p
            return m
        c, s = mpmath.cos(p), mpmath.sin(p)
    i, j = _PLANE[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _matmul_exact(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with mpmath.workdps(FOLD_DPS):
        return a @ b


def _num(v) -> sp.Expr:
    """A folded constant as a sympy number: 0 and ±1 exact, others a 40-digit Float."""
    if v == 0:
        return sp.Integer(0)
    if v == 1 or v == -1:
        return sp.Integer(int(v))
    return sp.Float(v, FOLD_DPS)


def _snap(m: np.ndarray) -> np.ndarray:
    out = m.copy()
    for idx in np.ndindex(out.shape):
        for target in (0, 1, -1):
            if abs(out[idx] - target) < SNAP:
                out[idx] = mpmath.mpf(target)
    return out


def _folded(chain: Sequence[Elementary]) -> list:
    """The chain with every run of constant transforms multiplied into one matrix
    (mpmath entries at :data:`FOLD_DPS` digits)."""
    out: list = []
    run = None
    for e in chain:
        if e.is_variable:
            if run is not None:
                out.append(_snap(run))
                run = None
            out.append(e)
        else:
            m = _elementary_exact(e)
            run = m if run is None else _matmul_exact(run, m)
    if run is not None:
        out.append(_snap(run))
    return out


def _constant_matrix(c: np.ndarray) -> sp.Matrix:
    return sp.Matrix(4, 4, [_num(v) for v in c.ravel()])


_PLANE = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}


def _rotate_constant(axis: str, phi, v):
    """``Rk(φ) · v`` for a constant vector ``v``, each component with one occurrence of φ.

    In the plane ``(i, j)`` of axis ``k``: ``w_i = r cos(φ + γ)``, ``w_j = r sin(φ + γ)``
    with ``r = |(v_i, v_j)|``, ``γ = atan2(v_j, v_i)``; ``w_k = v_k``.
    """
    i, j = _PLANE[axis]
    w = [_num(x) for x in v]
    vi, vj = v[i], v[j]
    if vi == 0 and vj == 0:
        return w
    if vj == 0:
        w[i], w[j] = _num(vi) * sp.cos(phi), _num(vi) * sp.sin(phi)
    elif vi == 0:
        w[i], w[j] = -_num(vj) * sp.sin(phi), _num(vj) * sp.cos(phi)
    else:
        with mpmath.workdps(FOLD_DPS):
            r, g = mpmath.hypot(vi, vj), mpmath.atan2(vj, vi)
        w[i], w[j] = _num(r) * sp.cos(phi + _num(g)), _num(r) * sp.sin(phi + _num(g))
    return w


def _axis_of(c: np.ndarray) -> tuple[str, float] | None:
    """``(axis, angle)`` when the rotation of ``c`` is about one coordinate axis, else None."""
    r = c[:3, :3]
    for k, name in enumerate("xyz"):
        if r[k, k] == 1.0:
            i, j = _PLANE[name]
            with mpmath.workdps(FOLD_DPS):
                return name, mpmath.atan2(r[j, i], r[i, i])
    return None


def chain_matrix(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]) -> sp.Matrix:
    """The 4×4 product ``E1 · E2 · … · Ek`` (the identity for an empty chain).

    Runs of constant transforms are first multiplied in floats (entries within
    :data:`SNAP` of 0 or ±1 snapped). Rotations about one axis are then kept as
    a pending ``Rk(φ)`` with φ an unexpanded angle sum, for as long as only
    translations and rotations about the same axis follow: the product is
    ``[R · Rk(φ), t]`` and a translation ``v`` adds ``R · (Rk(φ) v)``, written
    with one occurrence of φ per component (see :func:`_rotate_constant`). So
    ``Rz(θ2) Tx(a) Rz(θ3)`` gives ``cos(θ2 + θ3)``, never its expansion: few
    occurrences of each variable, hence tight forward-backward contraction.
    """
    rot = sp.eye(3)
    t = sp.zeros(3, 1)
    pending: list = [None, sp.Integer(0)]  # axis, angle

    def flush():
        axis, phi = pending
        if axis is not None:
            m = sp.eye(3)
            i, j = _PLANE[axis]
            c, s_ = sp.cos(phi), sp.sin(phi)
            m[i, i], m[i, j], m[j, i], m[j, j] = c, -s_, s_, c
            pending[0], pending[1] = None, sp.Integer(0)
            return rot * m
        return rot

    def add_translation(v):
        axis, phi = pending
        w = _rotate_constant(axis, phi, v) if axis is not None else [_num(x) for x in v]
        return t + rot * sp.Matrix(w)

    for item in _folded(chain):
        if isinstance(item, Elementary):
            p = item.parameter(symbols)
            axis = item.kind[1]
            if item.kind[0] == "R":
                if pending[0] not in (None, axis):
                    rot = flush()
                pending[0], pending[1] = axis, pending[1] + p
            else:
                k = "xyz".index(axis)
                if pending[0] is None or pending[0] == axis:
                    t = t + p * rot[:, k]
                else:
                    i, j = _PLANE[pending[0]]
                    col = [sp.Integer(0)] * 3
                    col[k] = sp.Integer(1)
                    phi = pending[1]
                    if k == i:
                        col[i], col[j] = sp.cos(phi), sp.sin(phi)
                    else:  # k == j
                        col[i], col[j] = -sp.sin(phi), sp.cos(phi)
                    t = t + p * (rot * sp.Matrix(col))
        else:
            c = item
            if np.any(c[:3, 3] != 0.0):
                t = add_translation(c[:3, 3])
            if not np.array_equal(c[:3, :3], np.eye(3)):
                about = _axis_of(c)
                if about is not None and pending[0] in (None, about[0]):
                    pending[0], pending[1] = about[0], pending[1] + _num(about[1])
                else:
                    rot = flush() * _constant_matrix(c)[:3, :3]
    rot = flush()
    m = sp.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = t
    return m


def planar_closure(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]):
    """The planar product of a chain in closed form ``(φ, x, y)``.

    ``Tx(a)`` adds ``a·(cos φ, sin φ)``, ``Ty(b)`` adds ``b·(-sin φ, cos φ)`` and
    ``Rz(θ)`` adds θ to φ, where φ is the angle accumulated so far; so
    ``x = Σ_k a_k cos φ_k - b_k sin φ_k`` and ``y = Σ_k a_k sin φ_k + b_k cos φ_k``.
    A run of constant translations ``(u, v)`` at one angle is written
    ``r·(cos(φ + γ), sin(φ + γ))`` with ``r = |(u, v)|``, ``γ = atan2(v, u)``, so
    that φ occurs once per run. Keeping the angle sums unexpanded gives each
    variable few occurrences, which is what makes forward-backward contraction tight.
    """
    phi = sp.Integer(0)
    x = sp.Integer(0)
    y = sp.Integer(0)
    zero = mpmath.mpf(0)
    u = v = zero  # pending constant translation, in the current frame (exact sums)

    def flush(x, y):
        if u == 0 and v == 0:
            return x, y
        if v == 0:
            return x + _num(u) * sp.cos(phi), y + _num(u) * sp.sin(phi)
        if u == 0:
            return x - _num(v) * sp.sin(phi), y + _num(v) * sp.cos(phi)
        with mpmath.workdps(FOLD_DPS):
            r, g = mpmath.hypot(u, v), mpmath.atan2(v, u)
        return x + _num(r) * sp.cos(phi + _num(g)), y + _num(r) * sp.sin(phi + _num(g))

    for e in chain:
        if e.kind not in PLANAR_KINDS:
            raise ValueError(f"{e.kind} is not planar")
        if not e.is_variable and e.kind != "Rz":
            with mpmath.workdps(FOLD_DPS):
                step = mpmath.mpf(e.sign) * mpmath.mpf(float(e.value))
                if e.kind == "Tx":
                    u += step
                else:
                    v += step
            continue
        x, y = flush(x, y)
        u = v = zero
        p = e.parameter(symbols)
        if e.kind == "Rz":
            phi = phi + p
        elif e.kind == "Tx":
            x, y = x + p * sp.cos(phi), y + p * sp.sin(phi)
        else:
            x, y = x - p * sp.sin(phi), y + p * sp.cos(phi)
    x, y = flush(x, y)
    return phi, x, y


def _half_cost(chain: Sequence[Elementary], planar: bool) -> tuple[int, int]:
    """(variables in the translation part, occurrences of variables there) of a forward chain.

    A variable rotation occurs once in every later translation run (a run of
    constant translations counts once in a planar chain, where it is folded).
    """
    rotations: list[str] = []
    seen: set[str] = set()
    occurrences = 0
    pending = False
    for e in chain:
        if e.kind[0] == "T":
            if e.is_variable:
                occurrences += 1 + len(rotations)
                seen.add(e.value)
                seen.update(rotations)
            elif planar:
                pending = True
            else:
                occurrences += len(rotations)
                seen.update(rotations)
        else:
            if pending:
                occurrences += len(rotations)
                seen.update(rotations)
                pending = False
            if e.is_variable:
                rotations.append(e.value)
    if pending:
        occurrences += len(rotations)
        seen.update(rotations)
    return len(seen), occurrences


def split_loop(chain: Sequence[Elementary]) -> tuple[Link, Link]:
    """Split the loop ``chain = I`` into ``A · B = I``, to be written ``A = B⁻¹``.

    The loop is read from any start (a cyclic shift of a loop is the same loop,
    in another frame) and cut in two; the cut chosen minimises, over the
    translation part of ``A`` and of ``B⁻¹``, first the number of variables that
    occur, then the number of their occurrences, then the larger number of
    variables in one half. Each side of ``A = B⁻¹`` then holds about half of the
    variables, which is what makes HC4 tight (and, for a 6R arm with a spherical
    wrist, isolates the wrist centre equations).

    Notes
    -----
    Cost ``O(n³)`` for ``n`` elementary transforms (a cheap count on each of the
    ``O(n²)`` candidates; only cuts next to a variable are tried).
    """
    chain = tuple(chain)
    n = len(chain)
    planar = is_planar(chain)
    variables = [k for k, e in enumerate(chain) if e.is_variable]
    if n < 2 or len(variables) < 2:
        return chain, ()
    cuts = sorted({k for v in variables for k in (v, (v + 1) % n)})
    best = None
    for s in cuts:
        rotated = chain[s:] + chain[:s]
        for m in range(1, n):
            if (s + m) % n not in cuts:
                continue
            a, b = rotated[:m], rotated[m:]
            va, oa = _half_cost(a, planar)
            vb, ob = _half_cost(inverse(b), planar)
            ka = sum(e.is_variable for e in a)
            kb = sum(e.is_variable for e in b)
            cost = (va + vb, oa + ob, max(ka, kb), s, m)
            if best is None or cost < best[0]:
                best = (cost, a, b)
    return best[1], best[2]


def _is_identity_zero(expr: sp.Expr) -> bool:
    """True when ``expr`` is (numerically) identically zero: an equation ``0 = 0``."""
    if expr == 0:
        return True
    free = sorted(expr.free_symbols, key=str)
    if not free:
        return abs(float(expr)) < 1e-12
    f = sp.lambdify(free, expr, "math")
    rng = np.random.default_rng(12345)
    for _ in range(4):
        try:
            if abs(f(*rng.uniform(-3.0, 3.0, len(free)))) > 1e-12:
                return False
        except (ValueError, ZeroDivisionError, OverflowError):
            return False
    return True


def loop_equations(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol], split: bool = True):
    """The equations ``expr = 0`` of the loop ``chain = I``.

    Returns a list of ``(label, expr, primary)``. With ``split`` (the default)
    the loop is first cut by :func:`split_loop` into ``A · B = I`` and written
    ``A = B⁻¹``, each side with about half of the variables.

    Planar loops give ``x_A - x_{B⁻¹} = 0``, ``y_A - y_{B⁻¹} = 0``, ``sin φ = 0``
    (primary: the square part that interval Newton uses) and ``cos φ - 1 = 0``
    (which keeps φ ≡ 0 mod 2π, not π), φ the sum of all the loop's angles.

    Spatial loops give the translation ``t_A - t_{B⁻¹}`` and, with
    ``N = R_{B⁻¹}ᵀ R_A`` (the rotation of the whole loop, ``= I``), the entries
    ``N21, N02, N10`` (primary: near the identity they are the rotation vector, so
    the square system is regular wherever the mechanism is); the nine rotation
    entries ``R_A - R_{B⁻¹}`` prune only. Without ``split``, ``A`` is the whole
    loop and ``B⁻¹ = I``. Equations that reduce to identities are dropped.
    """
    chain = tuple(chain)
    a, b = split_loop(chain) if split else (chain, ())
    if is_planar(chain):
        phi_a, xa, ya = planar_closure(a, symbols)
        phi_b, xb, yb = planar_closure(inverse(b), symbols)
        phi = phi_a - phi_b
        candidates = [("x", xa - xb, True), ("y", ya - yb, True),
                      ("sin", sp.sin(phi), True), ("cos", sp.cos(phi) - 1, False)]
    else:
        ma = chain_matrix(a, symbols)
        mb = chain_matrix(inverse(b), symbols)
        if not b:
            n = ma
            candidates = [("tx", ma[0, 3], True), ("ty", ma[1, 3], True), ("tz", ma[2, 3], True)]
        else:
            n = mb[:3, :3].T * ma[:3, :3]
            candidates = [(f"t{'xyz'[i]}", ma[i, 3] - mb[i, 3], True) for i in range(3)]
        candidates += [("r21", n[2, 1], True), ("r02", n[0, 2], True), ("r10", n[1, 0], True)]
        if not b:
            candidates += [("r00", ma[0, 0] - 1, False), ("r11", ma[1, 1] - 1, False),
                           ("r22", ma[2, 2] - 1, False)]
        else:
            candidates += [(f"R{i}{j}", ma[i, j] - mb[i, j], False) for i in range(3) for j in range(3)]
    out = []
    for label, expr, primary in candidates:
        if _is_identity_zero(expr):
            continue  # an identity
        out.append((label, expr, primary))
    return out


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

    # -- online editing ------------------------------------------------------------
    def remove_last_link(self) -> Edge:
        """Undo the last :meth:`add_link`: remove its edge, the cycle it closed (if
        any) and the frames it brought in (if it hung a new frame in the tree, or
        named a frame no other link names). Returns the removed edge.

        An online user (SLAM) withdraws an observation this way when its cycle
        proves the box empty. Raises ``ValueError`` when there is no link, or when
        the last link has become the tree edge of a frame that other links reach
        (after :meth:`reparent`): removing it would leave that frame hanging.

        Examples
        --------
        >>> g = KinematicGraph("a")
        >>> _ = g.add_link("a", "b", ()); cycles = g.add_link("b", "a", ())
        >>> len(g.cycles), g.remove_last_link().name, len(g.cycles), len(g.edges)
        (1, 'b->a', 0, 1)
        """
        if not self.edges:
            raise ValueError("the graph has no link to remove")
        eid = len(self.edges) - 1
        edge = self.edges[eid]
        hung = [f for f in (edge.source, edge.target)
                if self.parent.get(f) is not None and self.parent[f][1] == eid]
        for f in hung:
            if any(f in (e.source, e.target) for e in self.edges[:eid]):
                raise ValueError(f"link {edge.name!r} is the tree edge of {f!r}, which other links reach")
        self.edges.pop()
        if self.cycles and self.cycles[-1].closing_edge == eid:
            self.cycles.pop()
        for f in hung:
            del self.parent[f]
            del self.depth[f]
        for f in (edge.source, edge.target):
            if f != self.root and f in self.frames and f not in self.depth \
                    and not any(f in (e.source, e.target) for e in self.edges):
                self.frames.remove(f)
        return edge

    def reparent(self, frame: str, parent: str, edge_id: int) -> None:
        """Hang ``frame`` in the expansion tree from ``parent`` through the link
        ``edge_id`` (which must join them), and update the depths below it.

        This is Prim's step of an online breadth-first tree: a new pose linked
        to a shallower frame than the one it was hung from moves up, so the
        cycles closed later stay short. The cycles already closed keep their
        steps (they are still cycles of the graph). Raises ``ValueError`` for the
        root, an unknown frame, a link that does not join the two frames, or a
        parent below ``frame`` (the tree would get a loop).

        Examples
        --------
        >>> g = KinematicGraph("a")
        >>> _ = g.add_link("a", "b", ()); _ = g.add_link("b", "c", ()); _ = g.add_link("a", "c", ())
        >>> g.depth["c"], g.reparent("c", "a", 2), g.depth["c"], g.path_from_root("c")
        (2, None, 1, [(2, True)])
        """
        if frame == self.root:
            raise ValueError("the root has no parent")
        if frame not in self.depth or parent not in self.depth:
            raise ValueError(f"{frame!r} and {parent!r} must both be in the tree")
        if not 0 <= edge_id < len(self.edges):
            raise ValueError(f"no link {edge_id}")
        e = self.edges[edge_id]
        if {e.source, e.target} != {frame, parent}:
            raise ValueError(f"link {e.name!r} does not join {frame!r} and {parent!r}")
        up = parent
        while up is not None:
            if up == frame:
                raise ValueError(f"{parent!r} hangs below {frame!r}")
            up = self.parent[up][0] if self.parent[up] is not None else None
        self.parent[frame] = (parent, edge_id)
        shift = self.depth[parent] + 1 - self.depth[frame]
        if shift:
            children: dict[str, list[str]] = {}
            for f, p in self.parent.items():
                if p is not None:
                    children.setdefault(p[0], []).append(f)
            todo = [frame]
            while todo:
                f = todo.pop()
                self.depth[f] += shift
                todo.extend(children.get(f, ()))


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
