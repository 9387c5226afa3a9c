"""The constraint store: variables, equations (sympy or strings), contractors."""

import numpy as np
import pytest
import sympy as sp

from cuik import ConstraintStore, ExpressionError


def test_variables_keep_their_order_domains_and_symbols():
    store = ConstraintStore()
    x = store.add_variable("x", -1, 2)
    y = store.add_variable("y", 0, 3.5, periodic=False)
    assert store.names == ["x", "y"]
    assert store.index("y") == 1 and store.symbol("x") == x and store.symbols == [x, y]
    lo, hi = store.initial_box()
    assert lo.tolist() == [-1.0, 0.0] and hi.tolist() == [2.0, 3.5]


@pytest.mark.parametrize("lo, hi", [(3, 1), (float("nan"), 1), (0, float("nan"))])
def test_an_empty_or_undefined_range_is_refused(lo, hi):
    with pytest.raises(ValueError, match="empty range"):
        ConstraintStore().add_variable("x", lo, hi)


def test_a_name_declared_twice_is_refused():
    store = ConstraintStore()
    store.add_variable("x", 0, 1)
    with pytest.raises(ValueError, match="declared twice"):
        store.add_variable("x", 0, 1)


def test_an_equation_string_is_parsed_safely_into_lhs_minus_rhs():
    store = ConstraintStore()
    x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    store.add_equation(y - x)
    assert sp.simplify(store.equations[0].expr - (x**2 + y**2 - 1)) == 0
    assert store.equations[0].source == "x^2 + y^2 = 1"
    assert [e.name for e in store.equations] == ["e1", "e2"]
    with pytest.raises(ExpressionError):
        store.add_equation("__import__('os').system('true') = 0")


def test_an_equation_may_use_store_variables_only():
    store = ConstraintStore()
    store.add_variable("x", 0, 1)
    with pytest.raises(ValueError, match="unknown symbols"):
        store.add_equation(sp.Symbol("z") - 1)
    with pytest.raises(ExpressionError):
        store.add_equation("z = 1")


def test_square_means_as_many_primary_equations_as_unknowns():
    store = ConstraintStore()
    x, y = store.add_variable("x", 0, 1), store.add_variable("y", 0, 1)
    store.add_equation(x - y)
    assert not store.is_square()
    store.add_equation(x + y - 1, primary=False)
    assert not store.is_square() and len(store.primary_equations()) == 1
    store.add_equation(x + y - 1)
    assert store.is_square()


def test_remove_last_variables_undoes_a_step():
    store = ConstraintStore()
    for name in "abc":
        store.add_variable(name, 0, 1)
    store.remove_last_variables(2)
    assert store.names == ["a"]
    store.add_variable("b", 0, 1)  # the name is free again
    assert store.index("b") == 1


def test_a_contractor_is_kept_with_its_variables():
    class Halve:
        variables = np.array([0])

        def contract(self, lo, hi):
            hi[:, 0] = np.minimum(hi[:, 0], 0.5)
            return lo, hi

    store = ConstraintStore()
    store.add_variable("x", 0, 1)
    store.add_contractor(Halve())
    assert len(store.contractors) == 1
