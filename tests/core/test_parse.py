"""The safe equation parser: grammar, errors, and refusal of anything but arithmetic."""

from __future__ import annotations

import os
import tempfile

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik.core.errors import CuikInputError, ExpressionError
from cuik.core.parse import parse_equation

x, y, z = sp.symbols("x y z")
SYMS = {"x": x, "y": y, "z": z}


def P(text):
    return parse_equation(text, SYMS)


@pytest.mark.parametrize("text, expected", [
    ("x + y * z", x + y * z),
    ("(x + y) * z", (x + y) * z),
    ("x - y - z", x - y - z),            # left-associative
    ("x / y / z", x / y / z),
    ("x / y * z", x * z / y),
    ("x ^ 2", x ** 2),
    ("x ** 2", x ** 2),
    ("2 ^ 3 ^ 2", sp.Integer(512)),      # right-associative: 2^(3^2)
    ("x ^ y ^ z", x ** (y ** z)),
    ("-x ^ 2", -(x ** 2)),               # power binds tighter than unary minus
    ("x ^ -2", x ** -2),                 # the exponent may carry a sign
    ("2 * -x", -2 * x),
    ("--x", x),
    ("+x", x),
    ("-(x + y)", -x - y),
    ("x = y", x - y),
    ("x^2 + y^2 = 4", x ** 2 + y ** 2 - 4),
    ("sin(x)^2 + cos(x)^2", sp.sin(x) ** 2 + sp.cos(x) ** 2),
    ("sqrt(x) + exp(y) + log(z) + tan(x) + abs(y)",
     sp.sqrt(x) + sp.exp(y) + sp.log(z) + sp.tan(x) + sp.Abs(y)),
    ("2*pi*x", 2 * sp.pi * x),
    ("0.5 * x", sp.Rational(1, 2) * x),
    ("1e-3 * x", sp.Rational(1, 1000) * x),
    (".25", sp.Rational(1, 4)),
    ("0.4077", sp.Rational(4077, 10000)),   # exact decimal, not a float
    ("  x\t+\n1 ", x + 1),
])
def test_grammar(text, expected):
    assert sp.simplify(P(text) - expected) == 0
    assert P(text) == expected or sp.expand(P(text)) == sp.expand(expected)


def test_decimals_are_exact_rationals():
    e = P("0.1 + 0.2 - 0.3")
    assert e == 0
    assert isinstance(P("0.4077"), sp.Rational)


@pytest.mark.parametrize("text", [
    "", "   ", "x +", "* x", "x y", "(x", "x)", "sin x", "sin()", "sin(x, y)", "foo(x)",
    "w + 1", "x = y = z", "x == y", "x ^", "x $ y", "x; y", "1..2", "sin", "pi(x)",
    "x [0]", "x, y", "'x'", '"x"', "x # comment", "@x", "x % 2", "x & y", "x | y",
    "~x", "x < y", "!x", "x\\y",
])
def test_errors_are_expression_errors(text):
    with pytest.raises(ExpressionError):
        P(text)


def test_expression_error_is_an_input_error_with_one_line():
    with pytest.raises(CuikInputError) as info:
        P("x +\n* y")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("bad", [None, 3, b"x + 1", ["x"]])
def test_non_string_is_refused(bad):
    with pytest.raises(ExpressionError):
        parse_equation(bad, SYMS)


def test_injection_attempts_are_refused():
    target = os.path.join(tempfile.mkdtemp(), "pwned")
    attempts = [
        f"__import__('os').system('touch {target}')",
        f"__import__(\"os\").system(\"touch {target}\")",
        "__import__",
        "x.__class__",
        "x.__class__.__bases__",
        "eval(x)",
        "exec(x)",
        "lambda: 0",
        "lambda x: x",
        "open(x)",
        "getattr(x, y)",
        "globals()",
        "__builtins__",
        "x.real",
        "[x for x in y]",
        "x if y else z",
        "sin.__globals__",
        "Symbol(x)",
        "sympify(x)",
        "S(1)",
        "Integer(1)",
        "E",
        "I",
        "oo",
        "zoo",
    ]
    for text in attempts:
        with pytest.raises(ExpressionError):
            P(text)
    assert not os.path.exists(target)


def test_sympy_names_do_not_leak():
    """Names that sympy's own parser would accept are unknown here, as are undeclared symbols."""
    for name in ("E", "I", "oo", "nan", "Abs", "Rational", "N"):
        with pytest.raises(ExpressionError):
            P(f"{name} + x")
    assert P("pi") == sp.pi


def test_symbols_of_the_caller_are_used():
    a = sp.Symbol("a", real=True)
    e = parse_equation("a^2 = 2", {"a": a})
    assert e.free_symbols == {a}


# random expressions printed in the grammar parse back to the same expression
leaf = st.sampled_from(["x", "y", "z", "2", "3", "0.5", "pi"])


def _expr(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*"]), children).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        st.tuples(children, st.sampled_from(["2", "3"])).map(lambda t: f"({t[0]})^{t[1]}"),
        st.tuples(st.sampled_from(["sin", "cos", "exp"]), children).map(lambda t: f"{t[0]}({t[1]})"),
        children.map(lambda c: f"-{c}"),
    )


exprs = st.recursive(leaf, _expr, max_leaves=8)

_PY = {"sin": sp.sin, "cos": sp.cos, "exp": sp.exp, "pi": sp.pi, "x": x, "y": y, "z": z}


@settings(max_examples=60, deadline=None)
@given(text=exprs)
def test_round_trip_against_independent_evaluation(text):
    """The parser agrees with Python's own evaluation of the same text (Python syntax,
    ``^`` spelled ``**``), done here under our control on trusted, generated text."""
    py = text.replace("^", "**").replace("0.5", "sp.Rational(1, 2)")
    expected = eval(py, {"sp": sp, "__builtins__": {}}, _PY)  # noqa: S307 - generated text
    assert sp.simplify(P(text) - expected) == 0
