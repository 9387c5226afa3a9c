"""Clusters: touching boxes merge, whole-turn angles wrap, certified hulls hold one root."""

import math

import numpy as np
import sympy as sp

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
