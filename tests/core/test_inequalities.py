"""Inequalities g(x) <= 0: HC4 onto a half-line, proofs on boxes, and mixed systems solved exactly."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cuik import ConstraintStore, Solver, Status
from cuik.core.hc4 import HC4Contractor
from cuik.core.inequality import InequalityCheck
from cuik.core.propagate import Propagator
from tests.helpers.strategies import expressions

x, y = sp.symbols("x y", real=True)
EXPRS = expressions([x, y], [sp.Rational(1, 3), sp.Rational(5, 2)], rich=True, max_leaves=8)
coords = st.floats(-4, 4, allow_nan=False, allow_infinity=False)
widths = st.floats(0, 3, allow_nan=False, allow_infinity=False)
fractions = st.floats(0, 1, allow_nan=False, allow_infinity=False)


def exact(expr, px, py):
    """``expr`` at the float point (px, py), to 50 digits (None where undefined)."""
    with mpmath.workdps(50):
        f = sp.lambdify([x, y], expr, "mpmath")
        try:
            v = f(mpmath.mpf(px), mpmath.mpf(py))
        except (ZeroDivisionError, ValueError, OverflowError):
            return None
        if isinstance(v, mpmath.mpc) or not mpmath.isfinite(v):
            return None
        return v


def above(v, slack):
    """A rational ``c >= v`` (``v`` to 50 digits): ``v`` plus ``slack`` (>= 0) and a hair."""
    with mpmath.workdps(50):
        return sp.Rational(mpmath.nstr(v + slack + mpmath.mpf(10) ** -25 * (1 + abs(v)), 45))


def below(v, slack):
    """A rational ``c <= v``."""
    with mpmath.workdps(50):   # -v at 50 digits, not at mpmath's default 15
        w = -v
    return -above(w, slack)


def box_and_point(bx, by, wx, wy, tx, ty):
    lo = np.array([bx, by])
    hi = np.array([bx + wx, by + wy])
    p = np.minimum(hi, lo + np.array([tx * wx, ty * wy]))
    return lo, hi, p


def keeps(lo, hi, p):
    return bool(np.all(lo <= p) and np.all(p <= hi))


# -- HC4 on an inequality never loses a point that satisfies it --------------------------

slacks = st.one_of(st.just(0.0), st.floats(0, 10, allow_nan=False))


@settings(max_examples=150, deadline=None)
@given(g=EXPRS, bx=coords, by=coords, wx=widths, wy=widths, tx=fractions, ty=fractions, slack=slacks)
def test_hc4_inequality_keeps_every_point_that_satisfies_it(g, bx, by, wx, wy, tx, ty, slack):
    """``g - c <= 0`` with ``c`` just above (or ``slack`` above) ``g(p)``: the point
    satisfies it, often only just; HC4 onto the half-line keeps it."""
    g = g if g.free_symbols else g + x     # a constant: give it an unknown
    lo, hi, p = box_and_point(bx, by, wx, wy, tx, ty)
    v = exact(g, *p)
    assume(v is not None)
    ineq = g - above(v, slack)
    c = HC4Contractor(ineq, [x, y], targets=[(-math.inf, 0.0)])
    nlo, nhi = c.contract(lo[None].copy(), hi[None].copy())
    assert keeps(nlo[0], nhi[0], p), (ineq, p, nlo, nhi, v)


@settings(max_examples=100, deadline=None)
@given(g=EXPRS, bx=coords, by=coords, wx=widths, wy=widths, tx=fractions, ty=fractions,
       grouped=st.booleans(), slack=slacks)
def test_propagation_of_a_mixed_system_keeps_its_solutions(g, bx, by, wx, wy, tx, ty, grouped, slack):
    """``x = px`` (an equation the point satisfies exactly), ``g >= a`` and ``g <= b`` with
    ``a <= g(p) <= b``: the propagator over the store keeps the point."""
    g = g if g.free_symbols else g + x     # a constant: give it an unknown
    lo, hi, p = box_and_point(bx, by, wx, wy, tx, ty)
    v = exact(g, *p)
    assume(v is not None)
    store = ConstraintStore()
    sx = store.add_variable("x", -10, 10)
    sy = store.add_variable("y", -10, 10)
    gs = g.subs({x: sx, y: sy})
    store.add_equation(sx - float(p[0]))
    store.add_equation(gs - below(v, slack), relation=">=")
    store.add_equation(gs - above(v, slack), relation="<=")
    prop = Propagator.from_store(store, grouped=grouped)
    nlo, nhi = prop.run(lo[None].copy(), hi[None].copy())
    assert keeps(nlo[0], nhi[0], p), (g, p, nlo, nhi, v)


@settings(max_examples=100, deadline=None)
@given(g=EXPRS, bx=coords, by=coords, wx=widths, wy=widths, samples=st.lists(st.tuples(fractions, fractions),
                                                                          min_size=1, max_size=5))
def test_a_proof_on_a_box_holds_at_its_points(g, bx, by, wx, wy, samples):
    g = g if g.free_symbols else g + x     # a constant: give it an unknown
    lo, hi, _ = box_and_point(bx, by, wx, wy, 0, 0)
    check = InequalityCheck([g], [x, y])
    if check.holds(lo[None], hi[None])[0]:
        for tx, ty in samples:
            _, _, p = box_and_point(bx, by, wx, wy, tx, ty)
            v = exact(g, *p)
            assert v is not None and v <= 0, (g, p, v)


def test_hc4_inequality_contracts_onto_the_half_line():
    c = HC4Contractor(x - 1, [x], targets=[(-math.inf, 0.0)])   # x <= 1
    lo, hi = c.contract(np.array([[-5.0]]), np.array([[5.0]]))
    assert lo[0, 0] == -5.0 and 1.0 <= hi[0, 0] < 1.0 + 1e-12
    lo, hi = c.contract(np.array([[2.0]]), np.array([[3.0]]))    # x <= 1 nowhere: empty
    assert lo[0, 0] > hi[0, 0]
    lo, hi = c.contract(np.array([[-3.0]]), np.array([[0.5]]))   # proved: untouched
    assert (lo[0, 0], hi[0, 0]) == (-3.0, 0.5)


def test_a_proof_needs_every_partial_operation_defined():
    check = InequalityCheck([sp.sqrt(x) - 5, x - 5], [x])
    proved = check.proved(np.array([[-1.0], [0.0]]), np.array([[1.0], [1.0]]))
    assert proved.tolist() == [[False, True], [True, True]]     # sqrt(x) undefined on [-1, 0)


# -- the store ---------------------------------------------------------------------------

def test_store_relations_and_squareness():
    store = ConstraintStore()
    a = store.add_variable("a", -2, 2)
    store.add_variable("b", -2, 2)
    store.add_equation("a^2 + b^2 = 1")
    store.add_equation("a >= b")
    store.add_equation(a - 1, relation="<=")
    assert [e.relation for e in store.equations] == ["=", "<=", "<="]
    assert sp.expand(store.equations[1].expr - (store.symbol("b") - a)) == 0   # a >= b is b - a <= 0
    assert [e.primary for e in store.equations] == [True, False, False]
    assert not store.is_square()                  # 1 equation, 2 unknowns: inequalities do not count
    store.add_equation("a = b")
    assert store.is_square()
    with pytest.raises(ValueError):
        store.add_equation(a, relation="<")


def test_constant_inequalities():
    store = ConstraintStore()
    store.add_variable("a", 0, 1)
    store.add_equation("a = 1/2")
    store.add_equation("0 <= 1")                   # true: no contractor
    assert Solver(store).solve().status is Status.SOLVED
    store.add_equation("2 <= 1")                   # false: every box is empty
    assert Solver(store).solve().status is Status.INFEASIBLE


# -- mixed systems with known answers ----------------------------------------------------

X2 = (1 + math.sqrt(13)) / 2     # the circle x² + y² = 4 meets y = x² - 1 where x² = (1 + √13)/2
ROOTS = [(-math.sqrt(X2), X2 - 1), (math.sqrt(X2), X2 - 1)]


def circle_parabola(*inequalities):
    store = ConstraintStore()
    store.add_variable("x", -3, 3)
    store.add_variable("y", -3, 3)
    store.add_equation("x^2 + y^2 = 4")
    store.add_equation("y = x^2 - 1")
    for text in inequalities:
        store.add_equation(text)
    return Solver(store).solve()


@pytest.mark.parametrize("inequality, kept", [("x >= 0", [1]), ("x <= 0", [0]), ("0 >= x", [0]),
                                              ("y >= -5", [0, 1]), ("x^2 + y^2 <= 9", [0, 1]),
                                              ("x >= 2", [])])
def test_circle_parabola_cut_by_a_half_plane(inequality, kept):
    result = circle_parabola(inequality)
    assert len(result.solutions) == len(kept)
    for c, k in zip(result.solutions, kept):
        assert c.contains(ROOTS[k])
        assert c.certified                    # Newton on the equations, the inequality proved on the box
        assert np.all(c.hi - c.lo < 1e-9)
    assert result.status is (Status.SOLVED if kept else Status.INFEASIBLE)


@pytest.mark.parametrize("equation, inequality, root", [("x^2 = 2", "x >= sqrt(2)", math.sqrt(2)),
                                                      ("x^2 = 1", "x >= 1", 1.0)])
def test_a_root_on_the_boundary_is_a_solution_but_not_certified(equation, inequality, root):
    """The root satisfies the inequality only just (g = 0 there). Newton proves a unique root
    in a box around it, but that box crosses the boundary g = 0, so the inequality is not
    proved on it: the root might be on the wrong side as far as intervals can tell. The
    cluster is reported (a solution is never dropped), uncertified."""
    store = ConstraintStore()
    store.add_variable("x", -3, 3)
    store.add_equation(equation)
    store.add_equation(inequality)
    result = Solver(store).solve()
    assert len(result.solutions) == 1
    (c,) = result.solutions
    assert c.contains([root]) and not c.certified


def test_a_box_proved_inside_an_inequality_is_a_solution_at_once():
    store = ConstraintStore()
    store.add_variable("x", -1, 1)
    store.add_variable("y", -1, 1)
    store.add_equation("x^2 + y^2 <= 3")          # holds on the whole box [-1, 1]²
    result = Solver(store).solve()
    assert result.stats["boxes_processed"] == 1 and len(result.solutions) == 1
    c = result.solutions[0]
    assert c.lo.tolist() == [-1, -1] and c.hi.tolist() == [1, 1] and not c.certified


def test_an_arc_of_the_circle_cut_by_the_half_plane():
    """x² + y² = 1 and y >= x: the arc from angle π/4 to 5π/4, one connected cluster."""
    store = ConstraintStore()
    store.add_variable("x", -2, 2)
    store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    store.add_equation("y >= x")
    result = Solver(store, epsilon=1e-2).solve()
    assert len(result.solutions) == 1
    c = result.solutions[0]
    h = math.sqrt(0.5)
    expected_lo, expected_hi = np.array([-1.0, -h]), np.array([h, 1.0])
    assert np.all(c.lo <= expected_lo + 1e-12) and np.all(c.hi >= expected_hi - 1e-12)
    assert np.all(c.lo > expected_lo - 0.05) and np.all(c.hi < expected_hi + 0.05)
    for t in np.linspace(math.pi / 4, 5 * math.pi / 4, 9):
        p = [math.cos(t), math.sin(t)]
        assert any(np.all(lo <= p) and np.all(p <= hi) for lo, hi in c.members)
    # no member lies wholly on the wrong side of the line
    assert all(hi[1] >= lo[0] for lo, hi in c.members)
