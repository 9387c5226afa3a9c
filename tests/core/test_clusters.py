"""Clusters: touching boxes merge, whole-turn angles wrap, certified hulls hold one root."""

import math

import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik import solve
from cuik.core.clusters import periodic_hull
from cuik.core.interval import PI
from cuik.core.store import ConstraintStore


def _sin_store(periodic):
    # [-π, π] rounded outward: the float 3.141592653589793 is below π, and the
    # roots ±π would be outside [-3.141592653589793, 3.141592653589793]
    store = ConstraintStore()
    t = store.add_variable("t", -PI[1], PI[1], periodic=periodic)
    store.add_equation(sp.sin(t))
    return store


def test_root_at_the_end_of_a_turn_is_one_cluster():
    # sin t = 0 on [-π, π]: t = 0 and t = ±π, where -π and π are one configuration
    wrapped = solve(_sin_store(True))
    assert len(wrapped.solutions) == 2
    plain = solve(_sin_store(False))
    assert len(plain.solutions) == 3
    for c in wrapped.solutions:
        assert c.certified
    assert any(c.contains([math.pi], periodic=(0,)) and c.contains([-math.pi], periodic=(0,))
               for c in wrapped.solutions)
    assert any(c.contains([0.0]) for c in wrapped.solutions)


def test_periodic_hull_is_the_shortest_arc():
    lo, hi = -math.pi, math.pi
    a, b = periodic_hull([(-3.1, -3.0), (3.0, 3.1)], lo, hi)
    assert a == 3.0 and abs(b - (-3.0 + 2 * math.pi)) < 1e-12 and b >= -3.0 + 2 * math.pi
    assert periodic_hull([(-1.0, 0.0), (0.0, 1.0)], lo, hi) == (-1.0, 1.0)


def test_touching_boxes_are_one_cluster_and_far_ones_are_not():
    # x^2 + y^2 = 1 and y = 0: two isolated roots (±1, 0)
    store = ConstraintStore()
    x = store.add_variable("x", -2, 2)
    y = store.add_variable("y", -2, 2)
    store.add_equation(x**2 + y**2 - 1)
    store.add_equation(y)
    result = solve(store)
    assert len(result.solutions) == 2
    centres = sorted(float(0.5 * (c.lo[0] + c.hi[0])) for c in result.solutions)
    assert np.allclose(centres, [-1.0, 1.0], atol=1e-9)


def _pairwise_groups(L, H, periodic=()):
    """The reference: every pair compared (O(S²)), components by a graph search."""
    import networkx as nx

    S = len(L)
    g = nx.Graph()
    g.add_nodes_from(range(S))
    for i in range(S):
        for k in range(i + 1, S):
            meet = (L[i] <= H[k]) & (L[k] <= H[i])
            for j, dlo, dhi in periodic:
                meet[j] |= (L[i][j] <= dlo and H[k][j] >= dhi) or (L[k][j] <= dlo and H[i][j] >= dhi)
            if np.all(meet):
                g.add_edge(i, k)
    return sorted(sorted(c) for c in nx.connected_components(g))


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_sweep_groups_equal_the_pairwise_reference(data):
    from cuik.core.clusters import group_boxes

    n = data.draw(st.integers(1, 3))
    S = data.draw(st.integers(0, 40))
    grid = st.integers(0, 12).map(lambda k: -math.pi + k * (2 * math.pi / 12))  # touching is common
    L, H = [], []
    for _ in range(S):
        a = np.array([data.draw(grid) for _ in range(n)])
        w = np.array([data.draw(st.sampled_from([0.0, 2 * math.pi / 12, 2 * math.pi / 6])) for _ in range(n)])
        L.append(a)
        H.append(np.minimum(a + w, math.pi))
    periodic = [(j, -math.pi, math.pi) for j in range(n) if data.draw(st.booleans())]
    method = data.draw(st.sampled_from(["auto", "pairs", "sweep", "grid"]))
    got = sorted(group_boxes(L, H, periodic, method=method))
    assert got == _pairwise_groups(L, H, periodic)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.integers(2, 300))
def test_grid_groups_equal_the_sweep_on_random_boxes(seed, n, S):
    # boxes of mixed sizes, some touching exactly (bounds on a coarse lattice), some wide
    from cuik.core.clusters import group_boxes

    rng = np.random.default_rng(seed)
    L = rng.integers(0, 20, size=(S, n)) * 0.25
    H = L + rng.integers(0, 3, size=(S, n)) * 0.25
    wide = rng.random(S) < 0.05
    H[wide] += rng.integers(0, 20, size=(int(wide.sum()), n))
    sweep = sorted(group_boxes(list(L), list(H), method="sweep"))
    assert sorted(group_boxes(list(L), list(H), method="grid")) == sweep
    if S <= 60:
        assert sweep == _pairwise_groups(L, H)


def test_grouping_past_its_deadline_says_so():
    # None, not a partial grouping: a cut-short union would merge too little
    from cuik.core.clusters import group_boxes, ungrouped

    L = np.arange(100.0)[:, None]
    assert group_boxes(L, L + 1, deadline=0.0) is None
    assert len(group_boxes(L, L + 1, deadline=None)) == 1
    assert ungrouped(2) == [[0], [1]]


def test_ten_thousand_boxes_along_a_circle_are_one_cluster():
    # the unit circle covered by 10,000 touching boxes (the time it takes is in
    # benchmarks/bench_clusters.py)
    from cuik.core.clusters import group_boxes

    t = np.linspace(0, 2 * np.pi, 10001)
    p = np.stack([np.cos(t), np.sin(t)], axis=1)
    L, H = np.minimum(p[:-1], p[1:]), np.maximum(p[:-1], p[1:])
    groups = group_boxes(list(L), list(H))
    assert len(groups) == 1 and len(groups[0]) == 10000
