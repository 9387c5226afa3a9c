"""Enclosures of poses and landmarks in the frame of pose 1.

The pose of a frame ``F`` is the product of the links along a path from pose 1
to ``F`` (section II of the paper): ``P_F = L_{1,2} ⋯ L_{k,F}``, each link with
its contracted ranges. Several paths give several enclosures of the same pose,
and their intersection (modulo 2π in θ) is one too. We use the path of least
error (Dijkstra, the weight of a link being ``w_x + w_y + w_θ·max(1, |t|)``,
its widths and its length), the path in the expansion tree, and an optional
sweep that intersects every frame with its neighbours' boxes moved along their
links.

A path's product has one formula, the compiled kernel's
(:func:`cuik.kinematics.se2_kernel.chain_boxes`): the pose form
``θ_n = Σ_j φ_j``, ``t_n = Σ_j R(θ_j) v_j`` with its translation intersected
with the mean value form ``t(c) + Σ_j ∂t/∂v_j([v]) · ([v_j] - c_j)``, ``c`` the
midpoints. The final enclosures (:func:`path_products`, batches of paths) and
the single path of :func:`path_product` both call it; its readable numpy
version is the tests' reference (``tests/helpers/se2_reference.py``), which
the kernel matches bit for bit.
"""

from __future__ import annotations

import math
import time

import networkx as nx
import numpy as np

from cuik.core import interval as iv
from cuik.core.sigint import sigint_held  # noqa: F401 (also this module's name for it)
from cuik.kinematics import FULL_CIRCLE, Elementary, inverse, se2, se2_kernel
from cuik.kinematics.se2 import (
    KIND_CODE,
    intersect_mod_2pi,
    matrix_products,
    pose_prefixes,
    rotate,
    shift_2pi,
)

from .online import LinkRecord, SlamSession, landmark_frame, pose_frame

Box = tuple[np.ndarray, np.ndarray]  # lo, hi of (x, y, θ)


def _past(deadline: float | None) -> bool:
    """True when the :func:`time.perf_counter` time ``deadline`` has passed."""
    return deadline is not None and time.perf_counter() > deadline


def _link_chain(rec: LinkRecord, forward: bool):
    e = tuple(Elementary(k, c) for k, c in zip(rec.kinds, rec.cols))
    return e if forward else inverse(e)


def path_product(session: SlamSession, steps: list[tuple[LinkRecord, bool]]) -> Box:
    """The interval pose ``L_1 ⋯ L_m`` of a path, in the session's arithmetic.

    With the reductions, the pose form ``(θ, x, y)`` with its translation
    intersected with the mean value form: the compiled kernel's
    (:func:`_chain_box`, the formula of every path of :func:`enclosures`);
    without, the plain 3×3 interval matrices
    (:func:`~cuik.kinematics.se2.matrix_products`).

    Parameters
    ----------
    session : SlamSession
        Its box gives the links' ranges.
    steps : list of (LinkRecord, bool)
        The links of the path, each with its direction (True: source to target).

    Returns
    -------
    lo, hi : ndarray, shape ``(3,)``
        The box of ``(x, y, θ)`` of the end of the path in the frame of its start.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> s = SlamSession.run(lobby(1), steps=3)
    >>> lo, hi = path_product(s, [(s.links[0], True), (s.links[0], False)])   # there and back
    >>> bool(np.all(lo <= 0) and np.all(hi >= 0))
    True
    """
    chain = [e for rec, fw in steps for e in _link_chain(rec, fw)]
    if not chain:
        return np.zeros(3), np.zeros(3)
    kind = np.array([KIND_CODE[e.kind] for e in chain])
    cols = np.array([e.value for e in chain])
    sign = np.array([e.sign for e in chain])
    a, b = session.lo[0, cols], session.hi[0, cols]
    vlo, vhi = np.where(sign > 0, a, -b), np.where(sign > 0, b, -a)
    if session.options.reduction:
        return _chain_box(kind, vlo, vhi)
    pre, _ = matrix_products(kind, vlo[:, None], vhi[:, None])   # θ, x, y: fields 0, 5, 6 of MATRIX_FIELDS
    tl, th, xl, xh, yl, yh = (float(pre[i][-1, 0]) for i in (0, 1, 10, 11, 12, 13))
    return np.array([xl, yl, tl]), np.array([xh, yh, th])


def _chain_box(kind, vlo, vhi, pad: int | None = None) -> Box:
    """The box of one chain ``E_0 ⋯ E_{n-1}`` (kind codes, parameter ranges of shape
    ``(n,)``): :func:`cuik.kinematics.se2_kernel.chain_box`, the package's one
    path-product formula (the pose form ``θ_n = Σ φ_j``, ``t_n = Σ R(θ_j) v_j``,
    its translation intersected with the mean value form
    ``t(c) + Σ_j ∂t/∂v_j([v]) · ([v_j] - c_j)``); :func:`_pose_form_box` where the
    engine is not built."""
    if se2_kernel.paths_available(se2):
        return se2_kernel.chain_box(kind, vlo, vhi, pad=pad)
    return _pose_form_box(kind, vlo, vhi)


def _pose_form_box(kind, vlo, vhi) -> Box:
    """The pose form of a chain alone (:func:`~cuik.kinematics.se2.pose_prefixes`):
    what a path's box is without the compiled engine (a source tree never built).
    As sound as the kernel's, but wider: without the mean value form, every angle's
    error is counted once per later term.

    Examples
    --------
    >>> from cuik.kinematics.se2 import RZ, TX
    >>> lo, hi = _pose_form_box(np.array([TX, RZ, TX]), np.array([1.0, 0.5, 2.0]), np.array([1.0, 0.5, 2.0]))
    >>> bool(lo[0] <= 1 + 2 * np.cos(0.5) <= hi[0] and lo[1] <= 2 * np.sin(0.5) <= hi[1])
    True
    """
    tl, th, xl, xh, yl, yh = (float(p[-1, 0]) for p in pose_prefixes(kind, vlo[:, None], vhi[:, None]))
    return np.array([xl, yl, tl]), np.array([xh, yh, th])


#: paths whose products are computed together (one compiled call per batch)
BATCH = 512


class _Paths:
    """Paths from the root as nodes of a forest, over the links of a session.

    Node ``i`` is the path of node ``up[i]`` (``-1``: the empty path) followed by
    the link ``link[i]`` (an index into ``session.links``), forward (source to
    target) if ``fwd[i]``; ``size[i]`` is the number of elementary transforms of
    its chain. Paths that share a beginning share its nodes, so the paths of all
    frames take ``O(frames)`` memory and Python work, not ``O(frames × depth)``.
    """

    def __init__(self):
        self.up: list[int] = []
        self.link: list[int] = []
        self.fwd: list[bool] = []
        self.size: list[int] = []

    def add(self, up: int, link: int, forward: bool, elements: int) -> int:
        """A new node: the path ``up`` then ``link``; returns its id."""
        self.up.append(up)
        self.link.append(link)
        self.fwd.append(forward)
        self.size.append((self.size[up] if up >= 0 else 0) + elements)
        return len(self.up) - 1

    def length(self, node: int) -> int:
        return self.size[node] if node >= 0 else 0

    def steps(self, node: int) -> list[tuple[int, bool]]:
        """``(link, forward)`` from the root to the end of path ``node``."""
        out = []
        while node >= 0:
            out.append((self.link[node], self.fwd[node]))
            node = self.up[node]
        return out[::-1]


class _LinkTable:
    """The elementary transforms of every link of a session, as arrays.

    Link ``l`` is ``el_kind[q]`` (:data:`~cuik.kinematics.se2.KIND_CODE`) of the
    store column ``el_col[q]`` for ``el_off[l] <= q < el_off[l + 1]``; inverted,
    it is the reversed chain with every parameter negated. Built once per call,
    in place of an :class:`~cuik.kinematics.Elementary` per step of every path.
    """

    def __init__(self, links: list[LinkRecord]):
        self.index = {id(rec): j for j, rec in enumerate(links)}
        kinds, cols, off = [], [], [0]
        for rec in links:
            kinds.extend(KIND_CODE[k] for k in rec.kinds)
            cols.extend(rec.cols)
            off.append(len(kinds))
        self.el_kind = np.array(kinds, dtype=np.int64)
        self.el_col = np.array(cols, dtype=np.int64)
        self.el_off = np.array(off, dtype=np.int64)

    def elements(self, link: int) -> int:
        return int(self.el_off[link + 1] - self.el_off[link])

    def chain(self, steps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The kind codes, store columns and signs of the chain of ``(link, forward)`` steps."""
        kind, col, sign = [], [], []
        for link, forward in steps:
            a, b = int(self.el_off[link]), int(self.el_off[link + 1])
            q = range(a, b) if forward else range(b - 1, a - 1, -1)
            kind.extend(self.el_kind[q])
            col.extend(self.el_col[q])
            sign.extend([1 if forward else -1] * (b - a))
        return np.array(kind, dtype=np.int64), np.array(col, dtype=np.int64), np.array(sign)


def _compiled(compiled: bool | None) -> bool:
    """Whether to run the sweeps compiled (:func:`cuik.kinematics.se2_kernel.sweep_links`):
    ``compiled`` if given, else wherever the path kernels run
    (:func:`~cuik.kinematics.se2_kernel.paths_available`)."""
    if compiled is None:
        return se2_kernel.paths_available(se2)
    return bool(compiled)


def _products(session: SlamSession, table: _LinkTable, nodes: _Paths, ends: list[int], *,
              deadline: float | None = None) -> list[Box | None]:
    """The boxes of the paths ``ends`` (nodes of ``nodes``), in batches of :data:`BATCH`
    paths sorted by length (see :func:`path_products`); ``None`` for a path not computed
    before ``deadline``."""
    out: list[Box | None] = [None] * len(ends)
    lengths = [nodes.length(e) for e in ends]
    order = sorted(range(len(ends)), key=lambda i: lengths[i])
    lo_box, hi_box = session.lo[0], session.hi[0]
    fast = se2_kernel.paths_available(se2)
    if fast:
        arrays = (table.el_off, table.el_kind, table.el_col, np.ascontiguousarray(lo_box),
                  np.ascontiguousarray(hi_box), np.array(nodes.up, dtype=np.int64),
                  np.array(nodes.link, dtype=np.int64), np.array(nodes.fwd, dtype=np.bool_))
    for start in range(0, len(order), BATCH):
        if _past(deadline):
            break
        idx = order[start:start + BATCH]
        for i in idx:
            if not lengths[i]:
                out[i] = (np.zeros(3), np.zeros(3))
        idx = [i for i in idx if lengths[i]]
        if not idx:
            continue
        if fast:
            # a shorter chain is padded in front with Tx(0) to the batch's longest (the
            # identity: the same product, its sums rounded as the batch's were)
            n = max(lengths[i] for i in idx)
            lo, hi = se2_kernel.chain_boxes(*arrays, np.array([ends[i] for i in idx]), np.full(len(idx), n))
            for j, i in enumerate(idx):
                out[i] = (lo[j].copy(), hi[j].copy())
            continue
        for i in idx:
            k, cols, sign = table.chain(nodes.steps(ends[i]))
            a, b = lo_box[cols], hi_box[cols]
            out[i] = _pose_form_box(k, np.where(sign > 0, a, -b), np.where(sign > 0, b, -a))
    return out


def path_products(session: SlamSession, paths: list[list[tuple[LinkRecord, bool]]], *,
                  deadline: float | None = None) -> list[Box | None]:
    """:func:`path_product` of many paths, computed together.

    With the reductions, the paths are sorted by length and cut into batches of
    :data:`BATCH`, each one compiled call
    (:func:`cuik.kinematics.se2_kernel.chain_boxes`, the formula of
    :func:`path_product`); a shorter chain is padded in front with ``Tx(0)``
    (the identity, which changes no product, only the rounding of its sums,
    outward). Without the reductions, one :func:`path_product` per path.

    Parameters
    ----------
    session : SlamSession
        Its box gives the links' ranges.
    paths : list of list of (LinkRecord, bool)
        The paths, as :func:`path_product` takes them.
    deadline : float, optional
        A :func:`time.perf_counter` time: no batch (or, without the reductions,
        no path) is started after it, and the paths not computed are ``None``.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> s = SlamSession.run(lobby(1), steps=3)
    >>> [bool(np.all(lo <= hi)) for lo, hi in path_products(s, [[(s.links[0], True)], []])]
    [True, True]
    """
    if not session.options.reduction:
        out0: list[Box | None] = [None] * len(paths)
        for i, steps in enumerate(paths):
            if _past(deadline):
                break
            out0[i] = path_product(session, steps)
        return out0
    links = list(session.links)
    known = {id(rec) for rec in links}
    for steps in paths:
        for rec, _ in steps:
            if id(rec) not in known:     # a link of the caller's, not the session's
                known.add(id(rec))
                links.append(rec)
    table = _LinkTable(links)
    nodes = _Paths()
    ends = []
    for steps in paths:
        node = -1
        for rec, forward in steps:
            link = table.index[id(rec)]
            node = nodes.add(node, link, forward, table.elements(link))
        ends.append(node)
    return _products(session, table, nodes, ends, deadline=deadline)


def map_graph(session: SlamSession, link_boxes: tuple[np.ndarray, np.ndarray] | None = None) -> nx.MultiGraph:
    """The accepted links as an undirected multigraph weighted by their error.

    An edge holds its :class:`~slam.online.LinkRecord` (``rec``) and its weight
    ``w_x + w_y + w_θ·max(1, |t|)`` (the link's widths and its length).
    ``link_boxes`` are the links' boxes if known (:func:`_link_boxes`).
    """
    llo, lhi = _link_boxes(session) if link_boxes is None else link_boxes
    g = nx.MultiGraph()
    g.add_node(pose_frame(1))
    # the weight in Python floats: the roundings of numpy's float64
    for rec, (lx, ly, lt), (hx, hy, ht) in zip(session.links, llo.tolist(), lhi.tolist()):
        length = math.hypot(0.5 * (lx + hx), 0.5 * (ly + hy))
        g.add_edge(rec.source, rec.target, rec=rec, weight=(hx - lx) + (hy - ly) + (ht - lt) * max(1.0, length))
    return g


def _link_boxes(session: SlamSession) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`~slam.online.SlamSession.link_box` of every link, as arrays ``(links, 3)``.

    A ``Tx Ty Rz`` link's box is its variables; the others are the pose form of
    their chains (:func:`~cuik.kinematics.se2.pose_prefixes`), one call for all
    the links of the same kinds (its columns are independent: the same boxes).
    """
    links = session.links
    lo0, hi0 = session.lo[0], session.hi[0]
    llo, lhi = np.zeros((len(links), 3)), np.zeros((len(links), 3))
    groups: dict[tuple[str, ...], list[int]] = {}
    for j, rec in enumerate(links):
        groups.setdefault(rec.kinds, []).append(j)
    for kinds, rows in groups.items():
        cols = np.array([links[j].cols for j in rows], dtype=np.int64)
        if kinds == ("Tx", "Ty", "Rz"):
            llo[rows], lhi[rows] = lo0[cols], hi0[cols]
            continue
        kind = np.array([KIND_CODE[k] for k in kinds])
        tl, th, xl, xh, yl, yh = (p[-1] for p in pose_prefixes(kind, lo0[cols].T, hi0[cols].T))
        llo[rows], lhi[rows] = np.stack([xl, yl, tl], axis=1), np.stack([xh, yh, th], axis=1)
    return llo, lhi


def _centre_angle(lo: np.ndarray, hi: np.ndarray) -> Box:
    """Shift θ by a multiple of 2π so that its centre lies in (-π, π]."""
    c = 0.5 * (lo[2] + hi[2])
    k = -math.floor((c + math.pi) / (2 * math.pi))
    if k:
        tl, th = shift_2pi(np.array([lo[2]]), np.array([hi[2]]), k)
        lo, hi = lo.copy(), hi.copy()
        lo[2], hi[2] = tl[0], th[0]
    return lo, hi


def _intersect(a: Box, b: Box) -> Box:
    """``a ∩ b`` (θ modulo 2π); ``a`` when they do not meet.

    Two enclosures of the same frame that do not meet prove the measurements
    inconsistent (a contradiction no cycle's propagation had found, e.g. wrong
    closures kept): every box then encloses the empty feasible set, and the
    first one is kept rather than an empty one.
    """
    lo, hi = np.maximum(a[0], b[0]), np.minimum(a[1], b[1])
    tl, th = intersect_mod_2pi(np.array([a[0][2]]), np.array([a[1][2]]), np.array([b[0][2]]),
                               np.array([b[1][2]]))
    lo[2], hi[2] = tl[0], th[0]
    if not np.all(lo <= hi):
        return a
    return lo, hi


def _move(box: Box, rec_box: Box, forward: bool) -> Box:
    """The box of the frame at the other end of a link: ``P·L`` or ``P·L⁻¹``."""
    (px, py, pt), (qx, qy, qt) = box
    (lx, ly, lt), (mx, my, mt) = rec_box
    P = [np.array([v]) for v in (px, qx, py, qy, pt, qt)]
    L = [np.array([v]) for v in (lx, mx, ly, my, lt, mt)]
    if forward:
        rx = rotate(P[4], P[5], L[0], L[1], L[2], L[3])
        x, y = iv.add(P[0], P[1], rx[0], rx[1]), iv.add(P[2], P[3], rx[2], rx[3])
        t = iv.add(P[4], P[5], L[4], L[5])
    else:
        t = iv.sub(P[4], P[5], L[4], L[5])
        rx = rotate(t[0], t[1], L[0], L[1], L[2], L[3])
        x, y = iv.sub(P[0], P[1], rx[0], rx[1]), iv.sub(P[2], P[3], rx[2], rx[3])
    return (np.array([x[0][0], y[0][0], t[0][0]]), np.array([x[1][0], y[1][0], t[1][0]]))


def _move_batch(plo, phi, llo, lhi, forward):
    """:func:`_move` of many boxes at once: rows of ``(x, y, θ)``, ``forward`` a bool array."""
    px, qx, py, qy, pt, qt = plo[:, 0], phi[:, 0], plo[:, 1], phi[:, 1], plo[:, 2], phi[:, 2]
    lx, mx, ly, my, lt, mt = llo[:, 0], lhi[:, 0], llo[:, 1], lhi[:, 1], llo[:, 2], lhi[:, 2]
    # forward: P·L (rotate L's translation by P's angle); backward: P·L⁻¹
    t_f = iv.add(pt, qt, lt, mt)
    t_b = iv.sub(pt, qt, lt, mt)
    al, ah = np.where(forward, pt, t_b[0]), np.where(forward, qt, t_b[1])
    rxl, rxh, ryl, ryh = rotate(al, ah, lx, mx, ly, my)
    xf, yf = iv.add(px, qx, rxl, rxh), iv.add(py, qy, ryl, ryh)
    xb, yb = iv.sub(px, qx, rxl, rxh), iv.sub(py, qy, ryl, ryh)
    lo = np.stack([np.where(forward, xf[0], xb[0]), np.where(forward, yf[0], yb[0]),
                   np.where(forward, t_f[0], t_b[0])], axis=1)
    hi = np.stack([np.where(forward, xf[1], xb[1]), np.where(forward, yf[1], yb[1]),
                   np.where(forward, t_f[1], t_b[1])], axis=1)
    return lo, hi


def _depths(parent: dict, root: str) -> dict[str, int]:
    """Depths in the tree from the parent pointers alone (not the graph's ``depth``
    table, which a Ctrl-C inside a re-hanging may leave half updated); a frame whose
    chain does not reach the root is left out."""
    depth = {root: 0}
    for f in parent:
        chain, x = [], f
        while x not in depth and x is not None and len(chain) <= len(parent):
            chain.append(x)
            up = parent.get(x)
            x = None if up is None else up[0]
        if x is None or x not in depth:
            continue
        d = depth[x]
        for y in reversed(chain):
            d += 1
            depth[y] = d
    return depth


def tree_enclosures(session: SlamSession) -> dict[str, Box]:
    """The cheap enclosures: every frame of the expansion tree is its parent's box
    moved along its tree link (``P·L`` or ``P·L⁻¹``), level by level.

    This is the interval product along the tree path, in the pose form, without
    the mean value form, the path of least error or the sweeps of
    :func:`enclosures`: wider boxes, but still rigorous ones, in ``O(frames)``
    numpy work (one batch per depth). ``cuik slam`` reports them when a limit
    or Ctrl-C stops the final enclosures.

    Parameters
    ----------
    session : SlamSession
        The run (not changed).

    Returns
    -------
    dict of str to (ndarray, ndarray)
        As :func:`enclosures` (θ centred in (-π, π]); a frame whose tree link
        is not an accepted link (a step cut short by Ctrl-C) is left out, and
        so is everything below it.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> s = SlamSession.run(lobby(1))
    >>> cheap, full = tree_enclosures(s), enclosures(s)
    >>> sorted(cheap) == sorted(full)
    True
    >>> all(bool(np.all(cheap[f][0] <= full[f][0] + 1e-9)) for f in full if not f.startswith("lm"))
    True
    """
    graph = session.graph
    root = graph.root
    by_edge = {r.edge: r for r in session.links}
    levels: dict[int, list[str]] = {}
    for f, d in _depths(graph.parent, root).items():
        if f != root:
            levels.setdefault(d, []).append(f)
    boxes: dict[str, Box] = {root: (np.zeros(3), np.zeros(3))}
    for d in sorted(levels):
        rows = []
        for f in levels[d]:
            up = graph.parent.get(f)
            if up is None or up[0] not in boxes or up[1] not in by_edge:
                continue
            rows.append((f, up[0], by_edge[up[1]]))
        if not rows:
            continue
        plo = np.array([boxes[p][0] for _, p, _ in rows])
        phi = np.array([boxes[p][1] for _, p, _ in rows])
        lbs = [session.link_box(rec) for _, _, rec in rows]
        llo, lhi = np.array([b[0] for b in lbs]), np.array([b[1] for b in lbs])
        forward = np.array([rec.source == p for _, p, rec in rows])
        lo, hi = _move_batch(plo, phi, llo, lhi, forward)
        for j, (f, _, _) in enumerate(rows):
            boxes[f] = (lo[j], hi[j])
    return {f: _centre_angle(*b) for f, b in boxes.items()}


def enclosures(session: SlamSession, *, sweeps: int = 2, tree: bool = True,
               compiled: bool | None = None) -> dict[str, Box]:
    """Boxes ``(lo, hi)`` of ``(x, y, θ)`` for every frame reached from pose 1.

    Parameters
    ----------
    session : SlamSession
        The run (not changed).
    sweeps : int
        Passes that intersect every frame with its neighbours' boxes moved along
        their links (with the reductions only).
    tree : bool
        Intersect the path of least error with the path in the expansion tree.
    compiled : bool, optional
        Run the sweeps compiled (:func:`cuik.kinematics.se2_kernel.sweep_links`)
        or, if False, on numpy (:func:`_move` and :func:`_intersect`, the same
        boxes); default: compiled wherever the path kernels run
        (:func:`cuik.kinematics.se2_kernel.paths_available`). The paths' products are always the
        compiled kernel's (:func:`path_products`).

    Returns
    -------
    dict of str to (ndarray, ndarray)
        Keys are frame names (:func:`~slam.online.pose_frame`,
        :func:`~slam.online.landmark_frame`). θ is shifted so that its centre
        lies in (-π, π]; the true angle lies in the box modulo 2π.

    Notes
    -----
    Cost: one Dijkstra over the map (``O(E log V)``) and one product per frame
    along its path (``O(depth)``), plus ``sweeps`` passes over the links. The
    paths are kept as a forest of shared beginnings (``O(frames)`` Python work);
    the products, ``O(frames × depth)`` arithmetic, run compiled, one call per
    batch of :data:`BATCH` paths, and so do the sweeps, one call per pass. :func:`bounded_enclosures` is the
    same under a deadline.
    """
    return bounded_enclosures(session, sweeps=sweeps, tree=tree, compiled=compiled)[0]


def _tree_paths(session: SlamSession, table: _LinkTable, nodes: _Paths,
                last: dict[str, tuple[str, int, bool]]):
    """The paths in the expansion tree, added to ``nodes`` as they are asked for.

    Returns a function of a frame: ``(node, same)``, ``node`` the node of the
    frame's tree path (``-1`` for the empty path, None when a link on it is not
    an accepted link: a step cut short by Ctrl-C) and ``same`` True when that
    path is the path of least error, whose last steps are ``last`` (frame ->
    ``(previous frame, link, forward)``). Both are memoised along the tree: a
    path is its parent's and one step, equal to the path of least error when
    the parent's is and the last steps agree.
    """
    graph = session.graph
    by_edge = {r.edge: r for r in session.links}
    node: dict[str, int | None] = {}
    same: dict[str, bool] = {}

    def resolve(frame: str) -> tuple[int | None, bool]:
        chain, x = [], frame
        while x not in node:
            up = graph.parent.get(x, False)
            if up is None or up is False or len(chain) > len(graph.parent):
                # the root (the empty path: the root's own path of least error), or a
                # frame off the tree or on a broken chain of parents (no path)
                node[x], same[x] = (-1, x not in last) if up is None else (None, False)
                break
            chain.append(x)
            x = up[0]
        for y in reversed(chain):
            u, eid = graph.parent[y]
            rec = by_edge.get(eid)
            if node[u] is None or rec is None:
                node[y], same[y] = None, False
                continue
            forward = graph.edges[eid].source == u
            link = table.index[id(rec)]
            node[y] = nodes.add(node[u], link, forward, table.elements(link))
            same[y] = same[u] and last.get(y) == (u, link, forward)
        return node[frame], same[frame]

    return resolve


def _intersect_rows(alo, ahi, blo, bhi):
    """:func:`_intersect` of the rows of ``(a, b)`` (arrays ``(n, 3)``), at once."""
    lo, hi = np.maximum(alo, blo), np.minimum(ahi, bhi)
    lo[:, 2], hi[:, 2] = intersect_mod_2pi(alo[:, 2], ahi[:, 2], blo[:, 2], bhi[:, 2])
    ok = np.all(lo <= hi, axis=1)[:, None]
    return np.where(ok, lo, alo), np.where(ok, hi, ahi)


def _centre_angles(lo, hi):
    """:func:`_centre_angle` of the rows of ``(lo, hi)`` (arrays ``(n, 3)``), at once."""
    lo, hi = lo.copy(), hi.copy()
    with iv.quiet():
        k = -np.floor((0.5 * (lo[:, 2] + hi[:, 2]) + math.pi) / (2 * math.pi))
    rows = np.flatnonzero(np.isfinite(k) & (k != 0))
    if rows.size:
        lo[rows, 2], hi[rows, 2] = shift_2pi(lo[rows, 2], hi[rows, 2], k[rows])
    return lo, hi


def _sweeps_compiled(session: SlamSession, boxes: dict[str, Box], root: str, sweeps: int,
                     deadline: float | None, link_boxes: tuple[np.ndarray, np.ndarray]) -> bool:
    """The sweeps of :func:`bounded_enclosures`, one compiled call
    (:func:`~cuik.kinematics.se2_kernel.sweep_links`) per pass, or per 256 links
    under a deadline; ``boxes`` updated. False when the deadline stopped them."""
    names = list(boxes)
    index = {f: i for i, f in enumerate(names)}
    blo = np.array([boxes[f][0] for f in names], dtype=np.float64).reshape(-1, 3)
    bhi = np.array([boxes[f][1] for f in names], dtype=np.float64).reshape(-1, 3)
    src = np.array([index.get(r.source, -1) for r in session.links], dtype=np.int64)
    dst = np.array([index.get(r.target, -1) for r in session.links], dtype=np.int64)
    llo, lhi = link_boxes
    has = np.ones(len(names), dtype=np.bool_)
    step = 256 if deadline is not None else max(len(src), 1)
    complete = True
    for _ in range(sweeps):
        for start in range(0, len(src), step):
            if _past(deadline):
                complete = False
                break
            se2_kernel.sweep_links(src, dst, llo, lhi, index.get(root, -1), has, blo, bhi,
                                   start, min(start + step, len(src)))
        if not complete:
            break
    for i, f in enumerate(names):
        boxes[f] = (blo[i], bhi[i])
    return complete


def bounded_enclosures(session: SlamSession, *, sweeps: int = 2, tree: bool = True,
                       deadline: float | None = None,
                       base: dict[str, Box] | None = None,
                       compiled: bool | None = None) -> tuple[dict[str, Box], bool]:
    """:func:`enclosures`, stopped at a deadline with what is sound so far.

    Parameters
    ----------
    session : SlamSession
        The run (not changed).
    sweeps, tree, compiled
        As :func:`enclosures`.
    deadline : float, optional
        A :func:`time.perf_counter` time, checked between batches of paths and
        every few hundred links of a sweep.
    base : dict, optional
        Boxes already known (:func:`tree_enclosures`): a frame whose paths
        were not computed in time keeps its box here.

    Returns
    -------
    boxes : dict
        As :func:`enclosures`; when stopped, each frame has the intersection of
        the products computed (every one an enclosure) or else its box in
        ``base``, and the sweeps done so far (each one sound) are kept.
    complete : bool
        False when the deadline stopped the work.
    """
    link_boxes = _link_boxes(session)
    g = map_graph(session, link_boxes)
    root = pose_frame(1)
    # the predecessor of a frame on its path of least error is pred[frame][0] (the
    # path nx.single_source_dijkstra gives), and the frames come in the order of
    # its paths: the order in which they were settled
    pred, dist = nx.dijkstra_predecessor_and_distance(g, root, weight="weight")
    table = _LinkTable(session.links)
    nodes = _Paths()
    end: dict[str, int] = {}
    last: dict[str, tuple[str, int, bool]] = {}
    for frame in dist:
        if not pred[frame]:
            end[frame] = -1
            continue
        a = pred[frame][0]
        rec = min(g.get_edge_data(a, frame).values(), key=lambda d: d["weight"])["rec"]
        link = table.index[id(rec)]
        last[frame] = (a, link, rec.source == a)
        end[frame] = nodes.add(end[a], link, rec.source == a, table.elements(link))
    tree_path = _tree_paths(session, table, nodes, last)
    first: dict[str, int] = {}
    second: list[tuple[str, int]] = []
    ends: list[int] = []
    for frame in dist:
        first[frame] = len(ends)
        ends.append(end[frame])
        if tree and frame in session.graph.depth:
            tn, same = tree_path(frame)
            if tn is not None and not same:
                second.append((frame, len(ends)))
                ends.append(tn)
    if session.options.reduction:
        products = _products(session, table, nodes, ends, deadline=deadline)
    else:
        steps = [[(session.links[link], fw) for link, fw in nodes.steps(e)] for e in ends]
        products = path_products(session, steps, deadline=deadline)
    complete = all(p is not None for p in products)
    boxes: dict[str, Box] = {}
    for frame, i in first.items():
        if products[i] is not None:
            boxes[frame] = products[i]
    both = []
    for frame, i in second:
        if products[i] is not None:
            if frame in boxes:
                both.append((frame, i))
            else:
                boxes[frame] = products[i]
    if both:
        lo, hi = _intersect_rows(np.array([boxes[f][0] for f, _ in both]), np.array([boxes[f][1] for f, _ in both]),
                                 np.array([products[i][0] for _, i in both]),
                                 np.array([products[i][1] for _, i in both]))
        for j, (frame, _) in enumerate(both):
            boxes[frame] = (lo[j], hi[j])
    if not complete:
        for frame, b in (base or {}).items():
            boxes[frame] = b if frame not in boxes else _intersect(boxes[frame], b)
    if session.options.reduction and complete:
        if _compiled(compiled):
            complete = _sweeps_compiled(session, boxes, root, sweeps, deadline, link_boxes)
        else:
            for _ in range(sweeps):
                for j, rec in enumerate(session.links):
                    if j % 256 == 0 and _past(deadline):
                        complete = False
                        break
                    if rec.source in boxes and rec.target in boxes:
                        lb = session.link_box(rec)
                        if rec.target != root:
                            boxes[rec.target] = _intersect(boxes[rec.target], _move(boxes[rec.source], lb, True))
                        if rec.source != root:
                            boxes[rec.source] = _intersect(boxes[rec.source], _move(boxes[rec.target], lb, False))
                if not complete:
                    break
    if not boxes:
        return {}, complete
    names = list(boxes)
    lo, hi = _centre_angles(np.array([boxes[f][0] for f in names]), np.array([boxes[f][1] for f in names]))
    return {f: (lo[i].copy(), hi[i].copy()) for i, f in enumerate(names)}, complete


def _named(session: SlamSession, boxes: dict[str, Box], steps: int | None = None):
    """``(poses, landmarks)`` of :func:`report` from frame boxes (the poses of the
    first ``steps`` steps, default all)."""
    last = session.steps if steps is None else steps
    poses = [(str(k), boxes[pose_frame(k)]) for k in range(1, last + 1) if pose_frame(k) in boxes]
    lms = []
    seen: dict[str, None] = {}       # the landmarks in the order first seen
    for rec in session.links:
        if rec.landmark is not None:
            seen.setdefault(rec.landmark, None)
    for name in seen:
        if landmark_frame(name) in boxes:
            lo, hi = boxes[landmark_frame(name)]
            if name in session.point_landmarks:
                lo, hi = lo.copy(), hi.copy()
                lo[2], hi[2] = FULL_CIRCLE
            lms.append((name, (lo, hi)))
    return poses, lms


#: the final boxes of maps of at most this many frames are narrowed by bound tightening
#: by default (:func:`slam.extent_bound.hull_bounds`, ``hull=None``): its cost grows
#: faster than the map (CPU: the lobby's 16 frames 1.2 s, the eight's 62 frames 40 s)
HULL_FRAMES = 24


def _hull_wanted(session: SlamSession, boxes: dict, hull: bool | None) -> bool:
    """``hull`` itself, or (None) whether the map is small enough for bound tightening
    by default (:data:`HULL_FRAMES`)."""
    return hull if hull is not None else 1 < len(boxes) <= HULL_FRAMES


def _hull(session: SlamSession, boxes: dict, deadline: float | None = None):
    """:func:`slam.extent_bound.hull_bounds` (stopped at the :func:`time.perf_counter` time
    ``deadline``, if given): ``(boxes, done)``."""
    from .extent_bound import hull_bounds
    return hull_bounds(session, boxes, deadline=deadline, with_status=True)


def report(session: SlamSession, *, tight: bool = False, hull: bool | None = None,
           **options) -> tuple[list[tuple[str, Box]], list[tuple[str, Box]]]:
    """``(poses, landmarks)``: lists of ``(name, box)`` in the scenario's names.

    :func:`report_within` without a deadline (the same pipeline): the
    enclosures of :func:`enclosures`, the bound tightening (``hull``), then
    ``tight``'s CID. A Ctrl-C is not absorbed here: it raises
    :class:`KeyboardInterrupt` (a library call has nothing to report half done).

    Parameters
    ----------
    session : SlamSession
        The run.
    tight : bool
        Narrow the boxes further by CID on the frames' poses
        (:func:`slam.tight.tight_enclosures`; seconds on the lobby, for small maps).
    hull : bool, optional
        Narrow every frame's box by bound tightening on the links' linear
        relaxation (:func:`slam.extent_bound.hull_bounds`: within 5 % of the
        hull on the lobby, about a second). Default (None): on maps of at
        most :data:`HULL_FRAMES` frames.
    **options
        Those of :func:`enclosures`.

    Returns
    -------
    poses, landmarks : list of (str, (ndarray, ndarray))
        Poses by step number (``"1"``, ``"2"``…), landmarks in the order they
        were first seen; a box is the ``lo, hi`` of ``(x, y, θ)``. A point
        landmark has no heading: its θ is the whole circle (:data:`FULL_CIRCLE`).

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> poses, landmarks = report(SlamSession.run(lobby(1)))
    >>> [name for name, _ in poses], len(landmarks)
    (['1', '2', '3', '4', '5', '6', '7', '8'], 8)
    """
    poses, lms, stop = report_within(session, tight=tight, hull=hull, **options)
    if stop == "interrupted":
        raise KeyboardInterrupt
    return poses, lms


def report_within(session: SlamSession, *, deadline: float | None = None, full: bool = True,
                  tight: bool = False, hull: bool | None = None, steps: int | None = None, **options):
    """:func:`report` under a deadline and Ctrl-C: what is sound and done in time.

    The stages, each narrowing the boxes of the one before: the cheap
    :func:`tree_enclosures` (``O(frames)``), then, if ``full``, the enclosures
    of :func:`bounded_enclosures`, the bound tightening (``hull``) and
    ``tight``'s CID. A deadline or a Ctrl-C in a later stage keeps what the
    stages before had made sound (at worst the cheap boxes). The cheap boxes
    are made first, with Ctrl-C held back, when a deadline may stop the rest
    (they must be ready when it comes, and are the base of the frames not done
    in time); without a deadline, only when a Ctrl-C stops the rest (then with
    Ctrl-C held back), so that a run to its end pays nothing for them.

    Parameters
    ----------
    session : SlamSession
        The run (not changed).
    deadline : float, optional
        A :func:`time.perf_counter` time.
    full : bool
        False: the cheap boxes only (the online run was already stopped).
    tight, hull
        As :func:`report`.
    steps : int, optional
        Report the poses of the first ``steps`` steps only (those completed,
        :attr:`~slam.online.SlamSession.completed_steps`, when Ctrl-C cut a
        step short); default all.
    **options
        Those of :func:`enclosures`.

    Returns
    -------
    poses, landmarks
        As :func:`report`.
    stop : str or None
        None (done), ``"timeout"`` or ``"interrupted"`` (the final enclosures
        were cut short).

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> s = SlamSession.run(lobby(1))
    >>> poses, lms, stop = report_within(s, deadline=0.0)
    >>> len(poses), len(lms), stop
    (8, 8, 'timeout')
    >>> report_within(s)[2] is None
    True
    """
    cheap, stop = None, None
    if deadline is not None or not full:
        with sigint_held() as held:
            cheap = tree_enclosures(session)
        stop = "interrupted" if held.interrupted else None
    boxes = cheap
    if full and stop is None:
        try:
            if _past(deadline):
                stop = "timeout"
            else:
                full_boxes, complete = bounded_enclosures(session, deadline=deadline, base=cheap, **options)
                boxes = full_boxes
                if not complete:
                    stop = "timeout"
                elif _hull_wanted(session, boxes, hull):
                    boxes, done = _hull(session, boxes, deadline)
                    # its own budget spent is no limit reached (the boxes are sound either way)
                    stop = None if done or not _past(deadline) else "timeout"
                if stop is None and tight:
                    from .tight import tight_enclosures
                    boxes, done = tight_enclosures(session, boxes, deadline=deadline, with_status=True)
                    stop = None if done else "timeout"
        except KeyboardInterrupt:
            stop = "interrupted"
    with sigint_held() as held:
        if boxes is None:         # a Ctrl-C before the first boxes of a run without deadline
            boxes = tree_enclosures(session)
        out = _named(session, boxes, steps)
    return (*out, "interrupted" if held.interrupted else stop)


def contains(box: Box, truth, tol: float = 0.0) -> bool:
    """True when the true ``(x, y, θ)`` lies in the box (θ modulo 2π), up to ``tol``;
    a truth ``(x, y)`` (a point) is checked in x and y only.

    Examples
    --------
    >>> box = (np.array([0.0, 0.0, 3.0]), np.array([1.0, 1.0, 3.5]))
    >>> contains(box, (0.5, 0.5, 3.2 - 2 * math.pi)), contains(box, (2.0, 0.5, 3.2)), contains(box, (0.5, 0.5))
    (True, False, True)
    """
    lo, hi = box
    x, y = truth[0], truth[1]
    if not (lo[0] - tol <= x <= hi[0] + tol and lo[1] - tol <= y <= hi[1] + tol):
        return False
    if len(truth) == 2:
        return True
    t = truth[2]
    k = round((0.5 * (lo[2] + hi[2]) - t) / (2 * math.pi))
    return any(lo[2] - tol <= t + j * 2 * math.pi <= hi[2] + tol for j in (k - 1, k, k + 1))
