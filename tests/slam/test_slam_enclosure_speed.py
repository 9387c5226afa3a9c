"""The final enclosures, compiled (issue "Scale"): the same boxes as the numpy reference.

:func:`slam.enclosure.bounded_enclosures` keeps the paths as a forest of shared
beginnings and runs the products (always) and the sweeps (with the compiled
backend) in the kernels of :mod:`cuik.kinematics.se2_kernel`. Here the boxes are
compared, bit for bit, with the numpy sweeps (``compiled=False``) and with the
algorithm as it was before (a list of steps per path, an
:class:`~cuik.kinematics.Elementary` per step, the products by the numpy reference
of ``tests/helpers/se2_reference.py``, the sweeps link by link with ``_move`` and
``_intersect``), on simulated maps with every kind of link, and the sweep kernels
with their numpy counterparts on random intervals, special values included. The
path kernel itself is held to the reference in ``test_slam_path_kernel.py``.
"""

import math
import time

import networkx as nx
import numpy as np
import pytest

from cuik.kinematics import se2
from cuik.kinematics import se2_kernel as K
from cuik.kinematics.se2 import KIND_CODE
from slam import enclosure as enc
from slam.online import SlamSession, landmark_frame, pose_frame
from slam.simulate import city, eight, lobby
from tests.helpers import reference_interval as iv
from tests.helpers.se2_reference import chain_columns, path_boxes_batched

SCENARIOS = {
    "lobby": lambda: lobby(1),
    "eight-closures": lambda: eight(2, closures=True),
    "eight-point": lambda: eight(3, sensor="point"),
    "eight-bearing": lambda: eight(4, sensor="bearing_range", closures=True),
    "city-closures": lambda: city(5, steps=250, closures=True),
    "city-point": lambda: city(6, steps=150, sensor="point"),
}


def _signed(lo_box, hi_box, e):
    """The range of an element's parameter: its column's, negated in an inverted link."""
    a, b = float(lo_box[e.value]), float(hi_box[e.value])
    return (a, b) if e.sign > 0 else (-b, -a)


def _old_enclosures(session, sweeps=2):
    """The enclosures as :func:`slam.enclosure.bounded_enclosures` computed them before
    the kernels: one list of steps per path, the numpy batches, the sweeps in Python."""
    g = enc.map_graph(session)
    root = pose_frame(1)
    _, paths = nx.single_source_dijkstra(g, root, weight="weight")
    by_edge = {r.edge: r for r in session.links}
    todo, first, second = [], {}, []
    for frame, nodes in paths.items():
        steps = []
        for a, b in zip(nodes[:-1], nodes[1:]):
            rec = min(g.get_edge_data(a, b).values(), key=lambda d: d["weight"])["rec"]
            steps.append((rec, rec.source == a))
        first[frame] = len(todo)
        todo.append(steps)
        if frame in session.graph.depth:
            ts = [(by_edge.get(eid), fw) for eid, fw in session.graph.path_from_root(frame)]
            if all(r is not None for r, _ in ts) and ts != steps:
                second.append((frame, len(todo)))
                todo.append(ts)
    if session.options.reduction:
        chains = [[e for rec, fw in steps for e in enc._link_chain(rec, fw)] for steps in todo]
        order = sorted(range(len(todo)), key=lambda i: len(chains[i]))
        products = [None] * len(todo)
        lo_box, hi_box = session.lo[0], session.hi[0]
        for start in range(0, len(order), enc.BATCH):
            idx = order[start:start + enc.BATCH]
            for i in idx:
                if not chains[i]:
                    products[i] = (np.zeros(3), np.zeros(3))
            idx = [i for i in idx if chains[i]]
            if not idx:
                continue
            rows = [[(KIND_CODE[e.kind], *_signed(lo_box, hi_box, e)) for e in chains[i]] for i in idx]
            lo, hi = path_boxes_batched(*chain_columns(rows))
            for j, i in enumerate(idx):
                products[i] = (lo[j].copy(), hi[j].copy())
    else:
        products = [enc.path_product(session, steps) for steps in todo]
    boxes = {frame: products[i] for frame, i in first.items()}
    for frame, i in second:
        boxes[frame] = enc._intersect(boxes[frame], products[i])
    if session.options.reduction:
        for _ in range(sweeps):
            for rec in session.links:
                if rec.source in boxes and rec.target in boxes:
                    lb = session.link_box(rec)
                    if rec.target != root:
                        boxes[rec.target] = enc._intersect(boxes[rec.target], enc._move(boxes[rec.source], lb, True))
                    if rec.source != root:
                        boxes[rec.source] = enc._intersect(boxes[rec.source], enc._move(boxes[rec.target], lb, False))
    return {f: enc._centre_angle(*b) for f, b in boxes.items()}


def _same(a: dict, b: dict) -> bool:
    return list(a) == list(b) and all(np.array_equal(a[f][0], b[f][0]) and np.array_equal(a[f][1], b[f][1])
                                      for f in a)


@pytest.fixture(scope="module")
def sessions():
    out = {name: (make(), SlamSession.run(make())) for name, make in SCENARIOS.items()}
    sc = eight(5, closures=True)
    out["eight-no-reduction"] = (sc, SlamSession.run(sc, reduction=False))
    return out


@pytest.mark.parametrize("name", [*SCENARIOS, "eight-no-reduction"])
def test_compiled_numpy_and_former_enclosures_are_bit_identical(sessions, name):
    sc, s = sessions[name]
    fast = enc.enclosures(s, compiled=True)
    ref = enc.enclosures(s, compiled=False)
    assert _same(fast, ref)
    assert _same(fast, _old_enclosures(s))
    for k in range(1, s.steps + 1):      # and they are enclosures
        assert enc.contains(fast[pose_frame(k)], sc.truth.poses[k - 1], 1e-9), k
    for lm, t in sc.truth.landmarks.items():
        if landmark_frame(lm) in fast:
            assert enc.contains(fast[landmark_frame(lm)], t, 1e-9), lm


def test_the_default_is_compiled_where_the_path_kernels_run(monkeypatch):
    assert enc._compiled(None) and K.paths_available(se2)
    assert not K.check_path_constants(se2)
    monkeypatch.setattr(K, "paths_available", lambda se2: False)
    assert not enc._compiled(None) and enc._compiled(True)


def test_the_chunked_sweeps_of_a_deadline_give_the_same_boxes(sessions):
    sc, s = sessions["city-closures"]
    base = enc.tree_enclosures(s)
    full = enc.enclosures(s, compiled=True)
    done, complete = enc.bounded_enclosures(s, deadline=time.perf_counter() + 600, base=base, compiled=True)
    assert complete and _same(done, full)
    cut, complete = enc.bounded_enclosures(s, deadline=time.perf_counter(), base=base, compiled=True)
    assert not complete and set(cut) == set(full)
    for k in range(1, s.steps + 1):
        assert enc.contains(cut[pose_frame(k)], sc.truth.poses[k - 1], 1e-9), k


def test_path_products_of_lists_of_steps_are_the_reference(sessions):
    sc, s = sessions["eight-bearing"]
    rng = np.random.default_rng(7)
    paths = []
    for _ in range(60):       # random walks on the links, either direction
        steps = [(s.links[int(j)], bool(f)) for j, f in zip(rng.integers(0, len(s.links), rng.integers(0, 40)),
                                                             rng.integers(0, 2, 40))]
        paths.append(steps)
    got = enc.path_products(s, paths)
    lo_box, hi_box = s.lo[0], s.hi[0]
    rows = [[(KIND_CODE[e.kind], *_signed(lo_box, hi_box, e)) for rec, fw in steps for e in enc._link_chain(rec, fw)]
            for steps in paths]
    pad = max(len(r) for r in rows)        # one batch: every chain padded to the longest
    for (lo, hi), r in zip(got, rows):
        if not r:
            assert not lo.any() and not hi.any()
            continue
        rlo, rhi = path_boxes_batched(*chain_columns([r], pad))
        assert np.array_equal(lo, rlo[0]) and np.array_equal(hi, rhi[0])
    # one path alone (path_product): the same formula, unpadded
    for steps, r in list(zip(paths, rows))[:10]:
        if r:
            lo, hi = enc.path_product(s, steps)
            rlo, rhi = path_boxes_batched(*chain_columns([r]))
            assert np.array_equal(lo, rlo[0]) and np.array_equal(hi, rhi[0])


def test_without_the_engine_the_boxes_are_the_pose_forms_and_still_hold_the_truth(sessions, monkeypatch):
    sc, s = sessions["eight-closures"]
    kernel_boxes = enc.enclosures(s)
    monkeypatch.setattr(K, "paths_available", lambda se2: False)
    plain = enc.enclosures(s)
    for k in range(1, s.steps + 1):
        assert enc.contains(plain[pose_frame(k)], sc.truth.poses[k - 1], 1e-9), k
    # the mean value form only narrows: without it, no box is narrower in x or y
    for f, (lo, hi) in kernel_boxes.items():
        assert np.all(plain[f][1][:2] - plain[f][0][:2] >= hi[:2] - lo[:2] - 1e-9), f


def _special(rng, n):
    """Random values with zeros, infinities, huge and tiny ones mixed in."""
    v = rng.normal(size=n) * 10.0 ** rng.integers(-6, 4, n)
    pick = rng.random(n)
    v[pick < 0.05] = 0.0
    v[(pick >= 0.05) & (pick < 0.08)] = np.inf
    v[(pick >= 0.08) & (pick < 0.11)] = -np.inf
    return v


def test_rotation_and_angle_intersection_kernels_match_numpy():
    rng = np.random.default_rng(11)
    n = 3000
    xlo, ylo = _special(rng, n), _special(rng, n)
    xhi = np.where(np.isfinite(xlo), xlo + np.abs(rng.normal(size=n)), xlo)
    yhi = np.where(np.isfinite(ylo), ylo + np.abs(rng.normal(size=n)), ylo)
    # angles: narrow and wide, large, and ends at or near the direction of a corner
    # (where the shortcut of _extremes_held hands over to the tests themselves)
    tlo = rng.uniform(-4, 4, n) + rng.choice([0.0, 0.0, 2 * np.pi, 200.0, 2e3], n)
    tlo[:500] = np.arctan2(-yhi[:500], xlo[:500]) + rng.choice([0.0, 1e-13, -1e-13, 1e-9, -1e-9, 1e-7], 500)
    thi = tlo + np.abs(rng.normal(size=n)) * 10.0 ** rng.integers(-10, 1, n)
    thi[500:600] = tlo[500:600] + rng.uniform(3.0, 7.0, 100)
    thi[600:650] = tlo[600:650] + 3.0
    thi[650:700] = np.inf
    with iv.quiet():
        ca, sa, cb, sb = np.cos(tlo), np.sin(tlo), np.cos(thi), np.sin(thi)     # NaN at ±∞, as in the C library
    for i in range(n):
        a, b = tlo[i], thi[i]
        want = se2.rotate(a, b, xlo[i], xhi[i], ylo[i], yhi[i])
        got = K._rotate_trig(xlo[i], xhi[i], ylo[i], yhi[i], a, b, ca[i], sa[i], cb[i], sb[i])
        assert all(float(w) == g or (math.isnan(w) and math.isnan(g)) for w, g in zip(want, got)), i
    vlo = rng.uniform(-10, 10, n)
    vhi = vlo + np.abs(rng.normal(size=n)) * 10.0 ** rng.integers(-3, 2, n)
    ulo = vlo + rng.choice([0, 1, -1, 2, 5], n) * 2 * np.pi + rng.normal(size=n) * 0.1
    uhi = ulo + np.abs(rng.normal(size=n)) * 10.0 ** rng.integers(-3, 2, n)
    vhi[:50] = np.inf
    for i in range(n):
        want = se2.intersect_mod_2pi(vlo[i], vhi[i], ulo[i], uhi[i])
        got = K._intersect_mod_2pi(vlo[i], vhi[i], ulo[i], uhi[i])
        assert float(want[0]) == got[0] and float(want[1]) == got[1], i


def test_sweep_kernel_matches_move_and_intersect():
    rng = np.random.default_rng(5)
    frames, links = 30, 200
    blo = np.column_stack([rng.normal(size=frames) * 5, rng.normal(size=frames) * 5, rng.uniform(-4, 4, frames)])
    bhi = blo + np.abs(rng.normal(size=(frames, 3))) * np.array([1.0, 1.0, 0.2])
    src, dst = rng.integers(0, frames, links), rng.integers(0, frames, links)
    llo = np.column_stack([rng.normal(size=links), rng.normal(size=links), rng.uniform(-3, 3, links)])
    lhi = llo + np.abs(rng.normal(size=(links, 3))) * 0.1
    has = rng.random(frames) < 0.9
    boxes = {i: (blo[i].copy(), bhi[i].copy()) for i in range(frames)}
    for j in range(links):
        s, t = int(src[j]), int(dst[j])
        if has[s] and has[t]:
            if t != 0:
                boxes[t] = enc._intersect(boxes[t], enc._move(boxes[s], (llo[j], lhi[j]), True))
            if s != 0:
                boxes[s] = enc._intersect(boxes[s], enc._move(boxes[t], (llo[j], lhi[j]), False))
    K.sweep_links(src, dst, llo, lhi, 0, has, blo, bhi)
    for i in range(frames):
        assert np.array_equal(blo[i], boxes[i][0]) and np.array_equal(bhi[i], boxes[i][1]), i


def test_the_interval_helpers_of_the_kernel_are_numpys():
    rng = np.random.default_rng(2)
    a, b = _special(rng, 400), _special(rng, 400)
    c, d = np.sort(np.stack([a, b]), axis=0)
    e, f = np.sort(np.stack([_special(rng, 400), _special(rng, 400)]), axis=0)
    for i in range(400):
        assert K._mul(c[i], d[i], e[i], f[i]) == tuple(float(v) for v in iv.mul(c[i], d[i], e[i], f[i]))
        lo, hi = iv.cos(np.array([c[i]]), np.array([d[i]]))
        with iv.quiet():
            got = K._iv_trig(c[i], d[i], np.cos(c[i]), np.cos(d[i]), 0.0, 0.5)
        assert np.array_equal([lo[0], hi[0]], got, equal_nan=True), i
        lo, hi = iv.sin(np.array([c[i]]), np.array([d[i]]))
        with iv.quiet():
            got = K._iv_trig(c[i], d[i], np.sin(c[i]), np.sin(d[i]), 0.25, -0.25)
        assert np.array_equal([lo[0], hi[0]], got, equal_nan=True), i
