"""Kinematic graphs, their cycle basis, and the loop equations they compile to.

Frames (bodies, robot poses, landmarks) are nodes; a link between two frames is
a chain of elementary transforms (:mod:`cuik.kinematics.links`). Every edge outside a
breadth-first expansion tree closes one cycle through the deepest common
ancestor of its ends (section III of the CuikSLAM paper); each cycle is a loop
equation ``L1 · L2 · … · Ln = I`` (:mod:`cuik.kinematics.loops`).

Both front ends (``mechanisms`` and ``slam``) build a :class:`KinematicGraph` and
call :func:`add_loops` to put its loop equations into a
:class:`~cuik.core.store.ConstraintStore`.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Sequence

from cuik.core.store import ConstraintStore

from .links import Elementary, Link, inverse
from .loops import loop_equations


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
    #: the members of ``frames`` (a set, so that adding a link costs O(1), not O(frames))
    _frame_set: set[str] = field(default_factory=set, repr=False, compare=False)

    def __post_init__(self):
        self._frame_set.update(self.frames)
        if self.root not in self.parent:
            self.parent[self.root] = None
            self.depth[self.root] = 0
            if self.root not in self._frame_set:
                self.frames.append(self.root)
                self._frame_set.add(self.root)

    # -- building --------------------------------------------------------------
    def add_link(self, source: str, target: str, chain: Sequence[Elementary],
                 name: str | None = None) -> list[Cycle]:
        """Add the link ``source -> target``; return the cycles it closes (0 or 1)."""
        eid = len(self.edges)
        self.edges.append(Edge(source, target, tuple(chain), name or f"{source}->{target}"))
        for frame in (source, target):
            if frame not in self._frame_set:
                self.frames.append(frame)
                self._frame_set.add(frame)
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
            if f != self.root and f in self._frame_set and f not in self.depth \
                    and not any(f in (e.source, e.target) for e in self.edges):
                self.frames.remove(f)
                self._frame_set.discard(f)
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


def fewest_links_path(adjacency, start: str, goal: str, source_of) -> list | None:
    """The links of a path with the fewest links from ``start`` to ``goal``, as
    ``(link, forward)`` pairs; None when no path joins them.

    ``adjacency[frame]`` lists ``(other frame, link)``; ``source_of(link)`` is the
    frame the link goes from, so ``forward`` is ``source_of(link) == frame before``.
    A breadth-first search from both ends, the smaller frontier expanded first: it
    meets after about ``2·b^(d/2)`` frames, not ``b^d`` (``b`` links a frame, ``d``
    the path's length).

    Examples
    --------
    >>> adj = {"1": [("2", "a")], "2": [("1", "a"), ("3", "b")], "3": [("2", "b")]}
    >>> fewest_links_path(adj, "3", "1", {"a": "1", "b": "2"}.get)
    [('b', False), ('a', False)]
    """
    if start == goal:
        return []
    if start not in adjacency or goal not in adjacency:
        return None
    # came[side][frame] = (previous frame, link) on the way from that side's end
    came = ({start: None}, {goal: None})
    frontier = ([start], [goal])
    meet = None
    while frontier[0] and frontier[1] and meet is None:
        side = 0 if len(frontier[0]) <= len(frontier[1]) else 1
        nxt = []
        for f in frontier[side]:
            for other, key in adjacency[f]:
                if other in came[side]:
                    continue
                came[side][other] = (f, key)
                if other in came[1 - side]:
                    meet = other
                    break
                nxt.append(other)
            if meet is not None:
                break
        frontier = (nxt, frontier[1]) if side == 0 else (frontier[0], nxt)
    if meet is None:
        return None
    head, f = [], meet
    while came[0][f] is not None:          # start ... meet, collected backwards
        prev, key = came[0][f]
        head.append((key, source_of(key) == prev))
        f = prev
    tail, f = [], meet
    while came[1][f] is not None:          # meet ... goal
        nxt_f, key = came[1][f]
        tail.append((key, source_of(key) == f))
        f = nxt_f
    return head[::-1] + tail


def add_loops(store: ConstraintStore, graph: KinematicGraph,
              cycles: Sequence[Cycle] | None = None) -> list[int]:
    """Add the loop equations of ``cycles`` (default: all of the graph's) to the store.

    Returns the indices of the new equations in ``store.equations``.
    """
    symbols = {v.name: v.symbol for v in store.variables}
    added = []
    for cycle in graph.cycles if cycles is None else cycles:
        chain = cycle.chain(graph)
        closing = graph.edges[cycle.closing_edge].name
        for label, expr, primary in loop_equations(chain, symbols):
            added.append(len(store.equations))
            store.add_equation(expr, name=f"loop[{closing}].{label}", primary=primary,
                               source=f"cycle closed by {closing}")
    return added
