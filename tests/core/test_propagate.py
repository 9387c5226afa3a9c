"""Propagation to a fixpoint: information flows through shared variables, both ways."""

import numpy as np
import sympy as sp

from cuik import ConstraintStore, Propagator


def _box(store):
    lo, hi = store.initial_box()
    return lo[None].copy(), hi[None].copy()


def test_a_chain_of_equations_is_solved_by_propagation_alone():
    # x = 2y, y = z + 1, z = 3: the fixpoint is the point (8, 4, 3), reached
    # only if the narrowing of z flows back through y to x
    store = ConstraintStore()
    x, y, z = (store.add_variable(n, -100, 100) for n in "xyz")
    store.add_equation(x - 2 * y)
    store.add_equation(y - z - 1)
    store.add_equation(z - 3)
    lo, hi = Propagator.from_store(store).run(*_box(store))
    assert np.allclose(lo[0], [8, 4, 3], atol=1e-9) and np.allclose(hi[0], [8, 4, 3], atol=1e-9)
    assert np.all(lo[0] <= [8, 4, 3]) and np.all([8, 4, 3] <= hi[0])


def test_an_inconsistent_system_empties_the_box():
    store = ConstraintStore()
    x = store.add_variable("x", 0, 1)
    store.add_equation(x - 2)
    lo, hi = Propagator.from_store(store).run(*_box(store))
    assert np.any(lo > hi)


def test_a_false_equation_without_unknowns_is_a_contradiction():
    store = ConstraintStore()
    store.add_variable("x", 0, 1)
    store.add_equation(sp.Integer(1))
    lo, hi = Propagator.from_store(store).run(*_box(store))
    assert np.any(lo > hi)


def test_only_the_readers_of_a_shrunk_variable_are_re_run():
    calls = {"a": 0, "b": 0}

    class Fix:
        def __init__(self, name, column, value):
            self.name, self.variables, self.value = name, np.array([column]), value

        def contract(self, lo, hi):
            calls[self.name] += 1
            c = int(self.variables[0])
            lo[:, c], hi[:, c] = np.maximum(lo[:, c], self.value), np.minimum(hi[:, c], self.value)
            return lo, hi

    prop = Propagator([Fix("a", 0, 0.5), Fix("b", 1, 0.25)])
    lo, hi = prop.run(np.zeros((1, 2)), np.ones((1, 2)), agenda=[0])
    # a reads the variable it narrowed, so it runs again (and then nothing moves);
    # b reads nothing that moved: it never runs
    assert calls == {"a": 2, "b": 0}
    assert lo[0, 0] == hi[0, 0] == 0.5 and (lo[0, 1], hi[0, 1]) == (0.0, 1.0)


def test_the_step_budget_bounds_a_slow_fixpoint():
    # x = y / 2 and y = x / 2 converge to 0 geometrically: without a budget it
    # would take about a thousand steps; with max_steps=4, four
    store = ConstraintStore()
    x, y = store.add_variable("x", 0, 1), store.add_variable("y", 0, 1)
    store.add_equation(2 * x - y)
    store.add_equation(2 * y - x)
    prop = Propagator.from_store(store)
    before = prop.steps
    lo, hi = prop.run(*_box(store), max_steps=4)
    assert prop.steps - before == 4
    assert 0 <= lo[0, 0] and 0 < hi[0, 0] < 1  # narrowed, not yet at the fixpoint, and sound


def test_a_batch_is_contracted_box_by_box():
    store = ConstraintStore()
    x = store.add_variable("x", -3, 3)
    store.add_equation(x**2 - 4)
    prop = Propagator.from_store(store)
    lo, hi = prop.run(np.array([[-3.0], [0.0], [-1.0]]), np.array([[0.0], [3.0], [1.0]]))
    assert lo[0, 0] <= -2 <= hi[0, 0] and hi[0, 0] - lo[0, 0] < 1e-9
    assert lo[1, 0] <= 2 <= hi[1, 0] and hi[1, 0] - lo[1, 0] < 1e-9
    assert lo[2, 0] > hi[2, 0]  # [-1, 1] holds no root
