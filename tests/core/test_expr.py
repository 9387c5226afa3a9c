"""The engine's own expressions (cuik.core.expr) against sympy, an independent algebra.

Every expression is built twice from one random recipe: by the engine's folding
builders and by sympy's evaluating constructors. The two must be the same function
(compared at points, in 40-digit mpmath), their derivatives too (``diff`` against
sympy's ``diff``), and the tape compiled from the engine's nodes must enclose the
40-digit value at every point: the property the solver's guarantee rests on.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik.core import expr as ex
from cuik.core.parse import parse_constraint
from cuik.core.tape import Tape, enclose_number

X, Y = ex.symbol("x"), ex.symbol("y")
SX, SY = sp.Symbol("x", real=True), sp.Symbol("y", real=True)

_rationals = st.fractions(min_value=-5, max_value=5, max_denominator=7)


def _leaf():
    return st.one_of(
        st.just((X, SX)), st.just((Y, SY)),
        _rationals.map(lambda q: (ex.num(q), sp.Rational(q.numerator, q.denominator))),
    )


def _node(children):
    pair = st.tuples(children, children)
    return st.one_of(
        pair.map(lambda p: (ex.add([p[0][0], p[1][0]]), p[0][1] + p[1][1])),
        pair.map(lambda p: (ex.add([p[0][0], ex.neg(p[1][0])]), p[0][1] - p[1][1])),
        pair.map(lambda p: (ex.mul([p[0][0], p[1][0]]), p[0][1] * p[1][1])),
        st.tuples(children, st.integers(0, 3)).map(lambda p: (ex.power(p[0][0], ex.num(p[1])), p[0][1] ** p[1])),
        children.map(lambda c: (ex.call("sin", c[0]), sp.sin(c[1]))),
        children.map(lambda c: (ex.call("cos", c[0]), sp.cos(c[1]))),
        children.map(lambda c: (ex.call("exp", ex.mul([ex.num(Fraction(1, 4)), c[0]])), sp.exp(c[1] / 4))),
    )


expressions = st.recursive(_leaf(), _node, max_leaves=8)
points = st.tuples(st.floats(-2, 2), st.floats(-2, 2))


def _exact(sym_expr, x: float, y: float):
    """The 40-digit value of a sympy expression at (x, y), or None where it is not finite."""
    with mpmath.workdps(40):
        try:
            v = sp.lambdify((SX, SY), sym_expr, "mpmath")(mpmath.mpf(x), mpmath.mpf(y))
        except (ZeroDivisionError, OverflowError, ValueError):
            return None
        v = mpmath.mpf(v) if not isinstance(v, mpmath.mpc) else None
        return v if v is not None and mpmath.isfinite(v) and abs(v) < 1e30 else None


@settings(max_examples=150, deadline=None)
@given(expressions, points)
def test_the_builders_make_sympys_function(pair, point):
    native, symbolic = pair
    value = _exact(symbolic, *point)
    if value is None:
        return
    assert _exact(ex.to_sympy(native), *point) == pytest.approx(value, rel=1e-25, abs=1e-25)
    got = ex.lambdify([X, Y], [native])(*point)[0]
    assert got == pytest.approx(float(value), rel=1e-9, abs=1e-9)


@settings(max_examples=150, deadline=None)
@given(expressions, points)
def test_diff_is_sympys_derivative(pair, point):
    native, symbolic = pair
    for s_native, s_sym in ((X, SX), (Y, SY)):
        value = _exact(sp.diff(symbolic, s_sym), *point)
        if value is None:
            continue
        mine = _exact(ex.to_sympy(ex.diff(native, s_native)), *point)
        assert mine == pytest.approx(value, rel=1e-25, abs=1e-25)


@settings(max_examples=150, deadline=None)
@given(expressions, points)
def test_the_tape_of_the_nodes_encloses_the_value(pair, point):
    """Compiled from the engine's nodes, and from the sympy expression crossed over."""
    native, symbolic = pair
    value = _exact(symbolic, *point)
    if value is None:
        return
    box = np.array([point])
    for tape in (Tape([native], [X, Y]), Tape([symbolic], [SX, SY])):
        with np.errstate(all="ignore"):
            L, H = tape.forward(box, box.copy())
        o = tape.outputs[0]
        lo, hi = float(np.ravel(L[o])[0]), float(np.ravel(H[o])[0])
        assert mpmath.mpf(lo) <= value <= mpmath.mpf(hi)


@settings(max_examples=100, deadline=None)
@given(expressions)
def test_crossing_to_sympy_and_back_keeps_the_function(pair):
    native, _ = pair
    back = ex.from_sympy(ex.to_sympy(native))
    f, g = ex.lambdify([X, Y], [native]), ex.lambdify([X, Y], [back])
    for point in ((0.3, -1.1), (1.7, 0.25)):
        a, b = f(*point)[0], g(*point)[0]
        if math.isfinite(a) and abs(a) < 1e12:
            assert b == pytest.approx(a, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("text, expected", [
    ("x - x + 2*3", "6"),
    ("x*x/y", "x**2/y"),
    ("2*(x + y) - 2*y", "2*x"),
    ("(x*y)^2 / y^2", "x**2"),
    ("sqrt(4) + 8^(1/3)", "4"),
    ("sin(-x) + sin(0)", "sin(-x)"),
    ("0.1 + 0.2 - 3/10", "0"),
])
def test_parsed_expressions_fold_as_sympy_does(text, expected):
    g, _ = parse_constraint(text, {"x": X, "y": Y})
    assert str(g) == expected
    # and sympy, reading the same text through the same parser, agrees
    s, _ = parse_constraint(text, {"x": SX, "y": SY})
    assert sp.simplify(s - ex.to_sympy(g)) == 0


def test_a_division_by_the_number_zero_is_refused_where_it_is_written():
    from cuik.core.errors import ExpressionError

    with pytest.raises(ExpressionError, match="division by zero") as info:
        parse_constraint("x + 1/(2 - 2)", {"x": X})
    assert info.value.position == 5


def test_constants_are_enclosed_rigorously():
    """pi, e and an irrational constant expression: each float bound on its side."""
    with mpmath.workdps(50):
        for node, exact in ((ex.PI, mpmath.pi), (ex.E, mpmath.e), (ex.sqrt(ex.num(2)), mpmath.sqrt(2)),
                            (ex.num(Fraction(1, 10)), mpmath.mpf(1) / 10)):
            lo, hi = enclose_number(node)
            assert mpmath.mpf(lo) <= exact <= mpmath.mpf(hi) and lo < hi


def test_no_sympy_is_imported_to_read_and_solve_a_minibex_file(tmp_path):
    """The point of the module: a Minibex solve runs without sympy (half a second to import)."""
    import subprocess
    import sys

    model = tmp_path / "m.bch"
    model.write_text("Variables x in [-2, 2]; y in [-2, 2];\nConstraints x^2 + y^2 = 1; y = x^3; end\n")
    code = ("import sys\nfrom cuik.app import cli\n"
            f"try:\n    cli.main(['solve', {str(model)!r}])\nexcept SystemExit:\n    pass\n"
            "print('SYMPY' if 'sympy' in sys.modules else 'NO-SYMPY')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "2 solution clusters" in out and out.strip().endswith("NO-SYMPY")


def _constant_leaf():
    return st.one_of(
        st.just((ex.PI, sp.pi)), st.just((ex.E, sp.E)),
        _rationals.map(lambda q: (ex.num(q), sp.Rational(q.numerator, q.denominator))),
    )


constants = st.recursive(_constant_leaf(), _node, max_leaves=6)


@settings(max_examples=200, deadline=None)
@given(constants)
def test_a_constant_expression_is_enclosed_by_the_doubles_around_it(pair):
    """Each bound of a constant (a Minibex domain's ``2*pi - 1e-8``) on its side of the
    50-digit value, and tight: a few ulps."""
    native, symbolic = pair
    with mpmath.workdps(50):
        exact = sp.N(symbolic, 50)
        if not exact.is_real or abs(exact) > 1e30:
            return
        exact = mpmath.mpf(str(exact))
        try:
            lo, hi = enclose_number(native)
        except ValueError:
            return
        assert mpmath.mpf(lo) <= exact <= mpmath.mpf(hi)
        # a few ulps, or the 120-bit arithmetic's own width where the value cancels to 0 (sin(pi))
        assert hi - lo <= 4 * math.ulp(max(abs(lo), abs(hi))) + 1e-30
