"""Edge systems: free unknowns, identities, contradictions."""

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
