"""Edge systems: free unknowns, identities, contradictions, epsilon below the rounding level."""

import math

import sympy as sp

from cuik import Status, solve
from cuik.core.store import ConstraintStore


def test_a_free_unknown_is_never_bisected():
    store = ConstraintStore()
    x = store.add_variable("x", -3, 3)
    store.add_variable("y", 0, 10)          # read by no equation: its whole range is solution
    store.add_equation(x**2 - 2)
    result = solve(store)
    assert len(result.solutions) == 2
    for c in result.solutions:
        assert (c.lo[1], c.hi[1]) == (0.0, 10.0)
        assert c.lo[0] <= math.copysign(math.sqrt(2), c.lo[0]) <= c.hi[0]
    assert result.stats["bisections"] <= 2


def test_only_identities_give_the_whole_box():
    store = ConstraintStore()
    store.add_variable("x", -3, 3)
    result = solve(store)
    assert result.status is Status.SOLVED
    assert len(result.solutions) == 1 and (result.solutions[0].lo[0], result.solutions[0].hi[0]) == (-3.0, 3.0)


def test_a_false_constant_equation_is_infeasible():
    store = ConstraintStore()
    x = store.add_variable("x", -3, 3)
    store.add_equation(x - 1)
    store.add_equation(sp.pi - 3)           # pi = 3: false
    result = solve(store)
    assert result.status is Status.INFEASIBLE and result.solutions == []


def test_one_certified_cluster_per_root_at_any_epsilon():
    # Kin1 has 16 solutions (published); below the rounding level a certified box
    # is final instead of being split into pieces too thin to prove empty
    from cuik.app.loading import load_model
    from tests.helpers import MODELS

    store = load_model(MODELS / "equations" / "kin1.toml").store
    for eps in (1e-14, 1e-16):
        result = solve(store, epsilon=eps)
        assert result.status is Status.SOLVED
        assert len(result.solutions) == 16 and all(c.certified for c in result.solutions)


def test_epsilon_below_the_float_spacing_ends_with_one_cluster():
    # x² = 10¹⁶ on [0, 10¹⁰]: the root 10⁸ has a float spacing of 1.5e-8, far above
    # the default epsilon; the box that cannot be split further meets it
    store = ConstraintStore()
    store.add_variable("x", 0, 1e10)
    store.add_equation("x^2 = 1e8^2")
    result = solve(store, timeout=60)
    assert result.status is Status.SOLVED and len(result.solutions) == 1
    assert result.solutions[0].contains([1e8]) and result.solutions[0].certified
    circle = ConstraintStore()
    x, y = circle.add_variable("x", -2, 2), circle.add_variable("y", -2, 2)
    circle.add_equation(x**2 + y**2 - 4)
    circle.add_equation(y - x**2 + 1)
    result = solve(circle, epsilon=1e-16, timeout=60)
    assert result.status is Status.SOLVED
    # y = x² - 1 and x² + y² = 4: y² + y - 3 = 0, y = (√13 - 1)/2, x = ±√(y + 1)
    y0 = (math.sqrt(13) - 1) / 2
    assert len(result.solutions) == 2
    for c, s in zip(result.solutions, (-1, 1)):
        assert c.certified and c.contains([s * math.sqrt(y0 + 1), y0])


def test_the_poles_of_tan_are_not_solutions():
    # tan x = 1 on [-10, 10]: x = π/4 + kπ for k = -3 … 2, six roots; the boxes
    # around the poles π/2 + kπ are proved empty, not kept as uncertified clusters
    store = ConstraintStore()
    store.add_variable("x", -10, 10)
    store.add_equation("tan(x) = 1")
    result = solve(store)
    assert len(result.solutions) == 6 and all(c.certified for c in result.solutions)
    for c, k in zip(result.solutions, range(-3, 3)):
        assert c.contains([math.pi / 4 + k * math.pi])
