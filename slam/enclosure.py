"""Enclosures of poses and landmarks in the frame of pose 1.

The pose of a frame ``F`` is the product of the links along a path from pose 1
to ``F`` (section II of the paper): ``P_F = L_{1,2} ⋯ L_{k,F}``, each link with
its contracted ranges. Several paths give several enclosures of the same pose,
and their intersection (modulo 2π in θ) is one too. We use the path of least
error (Dijkstra, the weight of a link being ``w_x + w_y + w_θ·max(1, |t|)``,
its widths and its length), the path in the expansion tree, and an optional
sweep that intersects every frame with its neighbours' boxes moved along their
links.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from cuik.core import interval as iv
from cuik.kinematics import FULL_CIRCLE, Elementary, inverse
from cuik.kinematics.se2 import (
    KIND_CODE,
    RZ,
    TX,
    TY,
    intersect_mod_2pi,
    matrix_products,
    pose_prefixes,
    pose_products,
    prefix_sums,
    rotate,
    shift_2pi,
)

from .online import LinkRecord, SlamSession, landmark_frame, pose_frame

Box = tuple[np.ndarray, np.ndarray]  # lo, hi of (x, y, θ)


def _link_chain(rec: LinkRecord, forward: bool):
    e = tuple(Elementary(k, c) for k, c in zip(rec.kinds, rec.cols))
    return e if forward else inverse(e)


def path_product(session: SlamSession, steps: list[tuple[LinkRecord, bool]]) -> Box:
    """The interval pose ``L_1 ⋯ L_m`` of a path, in the session's arithmetic.

    With the reductions, the pose form ``(θ, x, y)``
    (:func:`~cuik.kinematics.se2.pose_prefixes`) with its translation intersected
    with the mean value form (:func:`mean_value_translation`); without, the
    plain 3×3 interval matrices (:func:`~cuik.kinematics.se2.matrix_products`).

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
    """
    chain = [e for rec, fw in steps for e in _link_chain(rec, fw)]
    if not chain:
        return np.zeros(3), np.zeros(3)
    kind = np.array([KIND_CODE[e.kind] for e in chain])
    cols = np.array([e.value for e in chain])
    sign = np.array([e.sign for e in chain])[:, None]
    a, b = session.lo[0, cols][:, None], session.hi[0, cols][:, None]
    vlo, vhi = np.where(sign > 0, a, -b), np.where(sign > 0, b, -a)
    if session.reduction:
        tl, th, xl, xh, yl, yh = (p[-1, 0] for p in pose_prefixes(kind, vlo, vhi))
        mx, my = mean_value_translation(kind, vlo, vhi)
        xl, xh = max(xl, mx[0]), min(xh, mx[1])
        yl, yh = max(yl, my[0]), min(yh, my[1])
    else:
        pre, _ = matrix_products(kind, vlo, vhi)   # θ, x, y: fields 0, 5, 6 of MATRIX_FIELDS
        tl, th, xl, xh, yl, yh = (float(pre[i][-1, 0]) for i in (0, 1, 10, 11, 12, 13))
    return np.array([xl, yl, tl]), np.array([xh, yh, th])


def mean_value_translation(kind, vlo, vhi):
    """The mean value form of the translation of ``E_0 ⋯ E_{m-1}``: enclosures of x and y.

    ``t(v) ∈ t(c) + Σ_i ∂t/∂v_i([v]) · ([v_i] - c_i)`` with ``c`` the midpoints. For
    ``Tx(v_i)`` (``Ty``) the derivative is the direction ``R(Φ_i)·e_x`` (``e_y``),
    ``Φ_i`` the angle before ``E_i``; for ``Rz(v_i)`` it is ``J·R(Φ_{i+1})·s_{i+1}``,
    the vector from frame ``i`` to the end turned by 90°, where ``s_{i+1}`` is the
    translation of ``E_{i+1} ⋯ E_{m-1}`` (the nested suffix). The product of
    intervals counts every angle once per later term, the mean value form once in
    all: it is much tighter on a long chain of small errors. Rounded outward.

    Parameters
    ----------
    kind : ndarray of int, shape ``(m,)``
        The kind codes of the chain (:data:`~cuik.kinematics.se2.KIND_CODE`).
    vlo, vhi : ndarray, shape ``(m, 1)``
        The parameter ranges of its elements.

    Returns
    -------
    (xlo, xhi), (ylo, yhi) : tuple of float pairs

    Examples
    --------
    >>> from cuik.kinematics.se2 import RZ, TX
    >>> v = np.array([[1.0], [0.5], [2.0]])
    >>> (xl, xh), (yl, yh) = mean_value_translation(np.array([TX, RZ, TX]), v - 0.01, v + 0.01)
    >>> bool(xl < 1 + 2 * np.cos(0.5) < xh and yl < 2 * np.sin(0.5) < yh and xh - xl < 0.1)
    True
    """
    c = 0.5 * (vlo + vhi)
    dlo, dhi = iv.sub(vlo, vhi, c, c)
    P = pose_prefixes(kind, c, c)
    fx, fy = (P[2][-1], P[3][-1]), (P[4][-1], P[5][-1])
    (tl, th, *_), (_, _, sxl, sxh, syl, syh) = pose_products(kind, vlo, vhi)
    is_x, is_y = (kind == TX)[:, None], (kind == TY)[:, None]
    cl, ch = iv.cos(tl[:-1], th[:-1])
    sl, sh = iv.sin(tl[:-1], th[:-1])
    # R(Φ_{i+1}) s_{i+1}, turned by 90°: (-y, x)
    rxl, rxh, ryl, ryh = rotate(tl[1:], th[1:], sxl[1:], sxh[1:], syl[1:], syh[1:])
    nsl, nsh = iv.neg(sl, sh)
    nryl, nryh = iv.neg(ryl, ryh)
    gxl = np.where(is_x, cl, np.where(is_y, nsl, nryl))
    gxh = np.where(is_x, ch, np.where(is_y, nsh, nryh))
    gyl = np.where(is_x, sl, np.where(is_y, cl, rxl))
    gyh = np.where(is_x, sh, np.where(is_y, ch, rxh))
    out = []
    for gl, gh, f in ((gxl, gxh, fx), (gyl, gyh, fy)):
        tlo, thi = iv.mul(gl, gh, dlo, dhi)
        slo, shi = prefix_sums(tlo, thi)
        out.append(iv.add(f[0], f[1], slo[-1], shi[-1]))
    return (float(out[0][0][0]), float(out[0][1][0])), (float(out[1][0][0]), float(out[1][1][0]))


#: paths whose products are computed together (one numpy call per element row)
BATCH = 512


def _prefixes_batched(kind, vlo, vhi):
    """:func:`~cuik.kinematics.se2.pose_prefixes` for chains whose kinds differ
    per column: ``kind``, ``vlo``, ``vhi`` of shape ``(n, B)``."""
    is_r, is_x, is_y = kind == RZ, kind == TX, kind == TY
    z = np.zeros_like(vlo)
    tlo, thi = prefix_sums(np.where(is_r, vlo, z), np.where(is_r, vhi, z))
    clo, chi = iv.cos(tlo[:-1], thi[:-1])
    slo, shi = iv.sin(tlo[:-1], thi[:-1])
    vc = iv.mul(vlo, vhi, clo, chi)
    vs = iv.mul(vlo, vhi, slo, shi)
    nvs = iv.neg(*vs)
    xlo, xhi = prefix_sums(np.where(is_x, vc[0], np.where(is_y, nvs[0], z)),
                           np.where(is_x, vc[1], np.where(is_y, nvs[1], z)))
    ylo, yhi = prefix_sums(np.where(is_x, vs[0], np.where(is_y, vc[0], z)),
                           np.where(is_x, vs[1], np.where(is_y, vc[1], z)))
    return tlo, thi, xlo, xhi, ylo, yhi


def _suffix_translations_batched(kind, vlo, vhi):
    """The translations of the suffix products ``E_k ⋯ E_{n-1}`` (rows k = 0..n) of
    chains whose kinds differ per column, by the sequential scan of
    :func:`~cuik.kinematics.se2.pose_suffixes` run on all columns at once."""
    n, B = vlo.shape
    xlo, xhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    ylo, yhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    for k in range(n - 1, -1, -1):
        a, b = vlo[k], vhi[k]
        r, x, y = kind[k] == RZ, kind[k] == TX, kind[k] == TY
        nx = (xlo[k + 1], xhi[k + 1])
        ny = (ylo[k + 1], yhi[k + 1])
        if x.any():
            ax = iv.add(a, b, *nx)
            nx = (np.where(x, ax[0], nx[0]), np.where(x, ax[1], nx[1]))
        if y.any():
            ay = iv.add(a, b, *ny)
            ny = (np.where(y, ay[0], ny[0]), np.where(y, ay[1], ny[1]))
        if r.any():
            rxl, rxh, ryl, ryh = rotate(a, b, xlo[k + 1], xhi[k + 1], ylo[k + 1], yhi[k + 1])
            nx = (np.where(r, rxl, nx[0]), np.where(r, rxh, nx[1]))
            ny = (np.where(r, ryl, ny[0]), np.where(r, ryh, ny[1]))
        xlo[k], xhi[k] = nx
        ylo[k], yhi[k] = ny
    return xlo, xhi, ylo, yhi


def _path_boxes_batched(kind, vlo, vhi):
    """The interval product of each column's chain, its translation intersected with
    the mean value form (:func:`mean_value_translation`, for all columns at once).

    Returns
    -------
    lo, hi : ndarray, shape ``(B, 3)``
    """
    tl, th, xl, xh, yl, yh = _prefixes_batched(kind, vlo, vhi)
    c = 0.5 * (vlo + vhi)
    dlo, dhi = iv.sub(vlo, vhi, c, c)
    P = _prefixes_batched(kind, c, c)
    sxl, sxh, syl, syh = _suffix_translations_batched(kind, vlo, vhi)
    is_x, is_y = kind == TX, kind == TY
    cl, ch = iv.cos(tl[:-1], th[:-1])
    sl, sh = iv.sin(tl[:-1], th[:-1])
    rxl, rxh, ryl, ryh = rotate(tl[1:], th[1:], sxl[1:], sxh[1:], syl[1:], syh[1:])
    nsl, nsh = iv.neg(sl, sh)
    nryl, nryh = iv.neg(ryl, ryh)
    gxl = np.where(is_x, cl, np.where(is_y, nsl, nryl))
    gxh = np.where(is_x, ch, np.where(is_y, nsh, nryh))
    gyl = np.where(is_x, sl, np.where(is_y, cl, rxl))
    gyh = np.where(is_x, sh, np.where(is_y, ch, rxh))
    mv = []
    for gl, gh, f in ((gxl, gxh, (P[2][-1], P[3][-1])), (gyl, gyh, (P[4][-1], P[5][-1]))):
        tlo, thi = iv.mul(gl, gh, dlo, dhi)
        slo, shi = prefix_sums(tlo, thi)
        mv.append(iv.add(f[0], f[1], slo[-1], shi[-1]))
    lo = np.stack([np.maximum(xl[-1], mv[0][0]), np.maximum(yl[-1], mv[1][0]), tl[-1]], axis=1)
    hi = np.stack([np.minimum(xh[-1], mv[0][1]), np.minimum(yh[-1], mv[1][1]), th[-1]], axis=1)
    return lo, hi


def path_products(session: SlamSession, paths: list[list[tuple[LinkRecord, bool]]]) -> list[Box]:
    """:func:`path_product` of many paths, computed together.

    With the reductions, the paths are sorted by length and cut into batches of
    :data:`BATCH`; a shorter chain is padded in front with ``Tx(0)`` (the
    identity, which changes no product), so one numpy call per element row
    serves every path of a batch. The boxes are those of :func:`path_product`
    (up to the rounding of the padded sums, outward). Without the reductions,
    one :func:`path_product` per path.
    """
    if not session.reduction:
        return [path_product(session, steps) for steps in paths]
    out: list[Box | None] = [None] * len(paths)
    chains = []
    for steps in paths:
        chain = [e for rec, fw in steps for e in _link_chain(rec, fw)]
        chains.append(chain)
    order = sorted(range(len(paths)), key=lambda i: len(chains[i]))
    lo_box, hi_box = session.lo[0], session.hi[0]
    for start in range(0, len(order), BATCH):
        idx = [i for i in order[start:start + BATCH]]
        empty = [i for i in idx if not chains[i]]
        for i in empty:
            out[i] = (np.zeros(3), np.zeros(3))
        idx = [i for i in idx if chains[i]]
        if not idx:
            continue
        n = max(len(chains[i]) for i in idx)
        kind = np.full((n, len(idx)), TX)
        vlo = np.zeros((n, len(idx)))
        vhi = np.zeros((n, len(idx)))
        for j, i in enumerate(idx):
            ch = chains[i]
            m = len(ch)
            cols = np.array([e.value for e in ch])
            sign = np.array([e.sign for e in ch])
            a, b = lo_box[cols], hi_box[cols]
            kind[n - m:, j] = [KIND_CODE[e.kind] for e in ch]
            vlo[n - m:, j] = np.where(sign > 0, a, -b)
            vhi[n - m:, j] = np.where(sign > 0, b, -a)
        lo, hi = _path_boxes_batched(kind, vlo, vhi)
        for j, i in enumerate(idx):
            out[i] = (lo[j].copy(), hi[j].copy())
    return out


def _weight(session: SlamSession, rec: LinkRecord) -> float:
    lo, hi = session.link_box(rec)
    w = hi - lo
    length = math.hypot(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]))
    return float(w[0] + w[1] + w[2] * max(1.0, length))


def map_graph(session: SlamSession) -> nx.MultiGraph:
    """The accepted links as an undirected multigraph weighted by their error.

    An edge holds its :class:`~slam.online.LinkRecord` (``rec``) and its weight
    ``w_x + w_y + w_θ·max(1, |t|)`` (the link's widths and its length).
    """
    g = nx.MultiGraph()
    g.add_node(pose_frame(1))
    for rec in session.links:
        g.add_edge(rec.source, rec.target, rec=rec, weight=_weight(session, rec))
    return g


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
    lo, hi = np.maximum(a[0], b[0]), np.minimum(a[1], b[1])
    tl, th = intersect_mod_2pi(np.array([a[0][2]]), np.array([a[1][2]]), np.array([b[0][2]]),
                               np.array([b[1][2]]))
    lo[2], hi[2] = tl[0], th[0]
    return lo, hi


def _tree_steps(session: SlamSession, frame: str, by_edge: dict[int, LinkRecord]):
    steps = []
    for eid, forward in session.graph.path_from_root(frame):
        rec = by_edge.get(eid)
        if rec is None:
            return None
        steps.append((rec, forward))
    return steps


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


def enclosures(session: SlamSession, *, sweeps: int = 2, tree: bool = True) -> dict[str, Box]:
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
    products of all frames are computed in batches (:func:`path_products`), so
    the numpy calls number ``O(depth)`` per batch of paths, not per frame.
    """
    g = map_graph(session)
    root = pose_frame(1)
    dist, paths = nx.single_source_dijkstra(g, root, weight="weight")
    by_edge = {r.edge: r for r in session.links}
    boxes: dict[str, Box] = {}
    first: dict[str, int] = {}
    second: list[tuple[str, int]] = []
    todo: list[list[tuple[LinkRecord, bool]]] = []
    for frame, nodes in paths.items():
        steps = []
        for a, b in zip(nodes[:-1], nodes[1:]):
            data = min(g.get_edge_data(a, b).values(), key=lambda d: d["weight"])
            rec = data["rec"]
            steps.append((rec, rec.source == a))
        first[frame] = len(todo)
        todo.append(steps)
        if tree and frame in session.graph.depth:
            ts = _tree_steps(session, frame, by_edge)
            if ts is not None and ts != steps:
                second.append((frame, len(todo)))
                todo.append(ts)
    products = path_products(session, todo)   # every path at once (batched)
    for frame, i in first.items():
        boxes[frame] = products[i]
    for frame, i in second:
        boxes[frame] = _intersect(boxes[frame], products[i])
    if session.reduction:
        for _ in range(sweeps):
            for rec in session.links:
                if rec.source in boxes and rec.target in boxes:
                    lb = session.link_box(rec)
                    if rec.target != root:
                        boxes[rec.target] = _intersect(boxes[rec.target], _move(boxes[rec.source], lb, True))
                    if rec.source != root:
                        boxes[rec.source] = _intersect(boxes[rec.source], _move(boxes[rec.target], lb, False))
    return {f: _centre_angle(*b) for f, b in boxes.items()}


def report(session: SlamSession, *, tight: bool = False,
           **options) -> tuple[list[tuple[str, Box]], list[tuple[str, Box]]]:
    """``(poses, landmarks)``: lists of ``(name, box)`` in the scenario's names.

    Parameters
    ----------
    session : SlamSession
        The run.
    tight : bool
        Narrow the boxes further by CID on the frames' poses
        (:func:`slam.tight.tight_enclosures`; seconds on the lobby, for small maps).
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
    boxes = enclosures(session, **options)
    if tight:
        from .tight import tight_enclosures
        boxes = tight_enclosures(session, boxes)
    poses = [(str(k), boxes[pose_frame(k)]) for k in range(1, session.steps + 1) if pose_frame(k) in boxes]
    lms = []
    seen = []
    for rec in session.links:
        if rec.landmark is not None and rec.landmark not in seen:
            seen.append(rec.landmark)
    for name in seen:
        if landmark_frame(name) in boxes:
            lo, hi = boxes[landmark_frame(name)]
            if name in session.point_landmarks:
                lo, hi = lo.copy(), hi.copy()
                lo[2], hi[2] = FULL_CIRCLE
            lms.append((name, (lo, hi)))
    return poses, lms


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
