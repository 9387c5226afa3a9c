"""Minibex domain bounds that are constant expressions hold the number written (issue 23, row 1's audit).

A bound such as ``2*pi`` or ``1 + exp(-100)`` is not a rational; it was enclosed
from sympy's 30-digit value, which for an unsimplified zero is noise
(``sin(pi/7)^2 + cos(pi/7)^2 - 1`` evaluates to ``-1.4e-166``): the first test
failed before the fix; the others hold the enclosures that were right.
"""

from fractions import Fraction

import mpmath as mp
import sympy as sp

from cuik import solve
from cuik.app.minibex import read_minibex


def test_an_unsimplified_zero_bound_holds_zero():
    # was: the domain [-1, -1.36e-166], and "no solution" (INFEASIBLE) for x = 0
    store = read_minibex("Variables x in [-1, sin(pi/7)^2 + cos(pi/7)^2 - 1]; Constraints x = 0; end")
    assert store.variables[0].hi >= 0
    result = solve(store)
    assert any(c.lo[0] <= 0 <= c.hi[0] for c in result.solutions)


def test_a_bound_next_to_a_double_is_widened():
    # 1 + exp(-100) is 1.0 to 30 digits: the bound must not be the point 1.0, above the number
    store = read_minibex("Variables x in [1 + exp(-100), 2]; Constraints x = 1 + exp(-100); end")
    lo = store.variables[0].lo
    with mp.workdps(60):
        assert mp.mpf(lo) <= 1 + mp.exp(-100)
    result = solve(store)
    with mp.workdps(60):
        assert any(mp.mpf(c.lo[0]) <= 1 + mp.exp(-100) <= mp.mpf(c.hi[0]) for c in result.solutions)


def test_bounds_still_exact_and_tight():
    store = read_minibex("Variables x in [0.1, 2*pi]; y in [-pi, 1/3]; Constraints x = y + 1; end")
    x, y = store.variables
    assert Fraction(x.lo) <= Fraction(1, 10) < Fraction(x.hi) and x.hi - 2 * float(sp.pi) < 1e-15
    assert Fraction(y.hi) >= Fraction(1, 3) and y.lo <= -float(sp.pi) and y.hi - 1 / 3 < 1e-15
