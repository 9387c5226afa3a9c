"""The Minibex reader: every construct of the subset, every refusal, and IBEX's own files."""

from __future__ import annotations

import math
import time
from fractions import Fraction
from pathlib import Path

import mpmath
import pytest
import sympy as sp

from cuik import Solver
from cuik.app.loading import load_model
from cuik.app.minibex import read_minibex
from cuik.core.errors import ModelError
from cuik.core.expr import to_sympy
from tests.helpers import MODELS
from tests.helpers.paths import ROOT

SHARED = ROOT / "benchmarks"  # IBEX's systems and solver suite, shipped (LGPL-3.0)
SUITE = SHARED / "ibex-suite"


def read(text, file="t.bch"):
    return read_minibex(text, file=file)


def value(store, k, **point):
    """Constraint ``k`` evaluated exactly (by sympy) at a point given by variable name."""
    e = expr_of(store, k)
    return e.subs({sp.Symbol(n, real=True): v for n, v in point.items()})


def expr_of(store, k):
    """Constraint ``k`` as a sympy expression (the reader builds the engine's own)."""
    return to_sympy(store.equations[k].expr)


# -- what is read ------------------------------------------------------------------------

def test_constants_are_exact_and_may_use_earlier_ones():
    store = read("""
Constants
  h = 1/961;
  a = 2; b = a^2 + 1;
  f in 0;
  g in [3, 3];
  t = 2*pi;
Variables
  x in [-1, 1];
Constraints
  h*x + b + f + g = t;
end""")
    e = expr_of(store, 0)
    x = sp.Symbol("x", real=True)
    assert sp.simplify(e - (x / 961 + 8 - 2 * sp.pi)) == 0
    assert sp.Rational(1, 961) in e.atoms(sp.Rational)      # not a float


def test_vectors_and_both_index_styles():
    """x(i) counts from 1 and x[i] from 0, as in IBEX (its parser: brackets are C-style)."""
    store = read("""
Variables
  x[3] in [0, 1];
  y;
Constraints
  x(1) + x[1] = 1;     // x(1) and x(2)
  x(3) - x[2] = 0;     // the same element: the constraint is 0 = 0 and dropped
  y = x(3);
end""")
    assert store.names == ["x(1)", "x(2)", "x(3)", "y"]
    assert [v.lo for v in store.variables[:3]] == [0.0] * 3
    assert len(store.equations) == 2
    assert value(store, 0, **{"x(1)": 0.25, "x(2)": 0.75}) == 0
    assert value(store, 1, **{"x(3)": 0.5, "y": 0.5}) == 0


def test_a_variable_without_domain_ranges_over_the_whole_line():
    store = read("Variables\n  x;\n  y in [-oo, 0];\n  z in [1, +oo];\nConstraints\n  x + y + z = 0;\nend")
    assert [(v.lo, v.hi) for v in store.variables] == [(-math.inf, math.inf), (-math.inf, 0.0), (1.0, math.inf)]


def test_domains_are_constant_expressions_rounded_outward():
    store = read("Variables\n x in [1.e-8, 2*pi - 1.e-8];\n y in [-10^8, 10^8];\n z in 0.1;\n"
                 "Constraints\n x + y + z = 1;\nend")
    x, y, z = store.variables
    assert Fraction(x.lo) <= Fraction(1, 10 ** 8) and x.lo > 0.99e-8
    with mpmath.workdps(50):
        upper = 2 * mpmath.pi - mpmath.mpf(1) / 10 ** 8
        assert mpmath.mpf(x.hi) >= upper and mpmath.mpf(x.hi) - upper < 1e-15
    assert (y.lo, y.hi) == (-1e8, 1e8)
    assert Fraction(z.lo) <= Fraction(1, 10) <= Fraction(z.hi) and z.lo < z.hi   # 0.1 is no double


def test_relations_and_inequalities_normalised():
    store = read("Variables x in [0, 4]; y in [0, 4];\nConstraints\n x + y <= 3;\n x*y >= 1;\n x = y;\nend")
    rel = [e.relation for e in store.equations]
    assert rel == ["<=", "<=", "="]
    x, y = sp.symbols("x y", real=True)
    assert sp.expand(expr_of(store, 0) - (x + y - 3)) == 0
    assert sp.expand(expr_of(store, 1) - (1 - x * y)) == 0      # x*y >= 1 is 1 - x*y <= 0
    assert len(store.primary_equations()) == 1


def test_comments_keywords_and_separators():
    store = read("""/* a block comment
   over three lines */ VARIABLES
  a in [0, 1], b in [0, 1] ,   // commas between declarations, as in IBEX
  c in [0, 1];
constraints  // keywords in lower case, capitalised or upper case
  a + b + c = 1;
  a = b
;
END""")
    assert store.names == ["a", "b", "c"] and len(store.equations) == 2


def test_functions_of_the_subset():
    store = read("Variables x in [0.5, 2];\nConstraints\n"
                 "sqr(x) + ln(x) + log(x) + sinh(x) + cosh(x) + tanh(x) + sqrt(x) + exp(x) + sin(x) + cos(x)"
                 " + tan(x) + abs(x) = 0;\nend")
    v = 0.7
    expected = (v * v + 2 * math.log(v) + math.sinh(v) + math.cosh(v) + math.tanh(v) + math.sqrt(v) + math.exp(v)
                + math.sin(v) + math.cos(v) + math.tan(v) + abs(v))
    assert abs(float(value(store, 0, x=v)) - expected) < 1e-12


def test_power_is_left_associative_as_in_ibex():
    store = read("Variables x in [0, 100];\nConstraints\n x = 2^3^2;\n x = 2^-1*4;\nend")
    assert value(store, 0, x=64) == 0                      # (2^3)^2, not 2^(3^2) = 512
    assert value(store, 1, x=sp.Rational(1, 16)) == 0      # IBEX: 2^(-(1*4))


def test_a_constraint_may_span_lines():
    store = read("Variables x in [0, 1];\n  y in [0, 1];\nConstraints\n  x\n  + y\n  = 1;\nend")
    assert value(store, 0, x=0.5, y=0.5) == 0


def test_a_thousand_unknowns_read_quickly():
    """A Trigo1-like file of 1,001 unknowns (one sum of 1,000 terms): well under a second on
    these machines; the bound here only catches a return to quadratic building."""
    n = 1000
    lines = ["Variables", f"x[{n}] in [0.1, 2*pi];", "SE[1] in [-1000, 1000];", "Constraints"]
    lines += [f"{n} + {i}*(1 - cos(x({i}))) + SE(1) - sin(x({i})) = 0;" for i in range(1, n + 1)]
    lines += [" + ".join(f"-cos(x({i}))" for i in range(1, n + 1)) + " - SE(1) = 0;", "end"]
    t = time.perf_counter()
    store = read("\n".join(lines))
    assert time.perf_counter() - t < 10
    assert len(store.variables) == n + 1 and len(store.equations) == n + 1
    assert len(store.equations[-1].expr.args) == n + 1


# -- what is refused ---------------------------------------------------------------------

UNSUPPORTED = {
    "for-loop": ("Variables\n x[3] in [0, 1];\nConstraints\n for i=1:3;\n  x(i) <= 1;\n end\nend", 4, "'for' loop"),
    "function": ("function f(x)\n return x^2;\nend\nVariables x in [0, 1];\nConstraints f(x) = 0; end", 1,
                 "auxiliary function"),
    "minimize": ("Variables\n x in [0, 1];\nMinimize\n x;\nConstraints\n x >= 0;\nend", 3, "Minimize"),
    "parameters": ("Variables x in [0, 1];\nParameters p;\nConstraints x = p; end", 2, "Parameters"),
    "vector-constant": ("Constants\n  c[2] = (0; 1);\nVariables x in [0, 1];\nConstraints x = 1; end", 2,
                        "vector constant"),
    "interval-constant": ("Constants\n  e in [0.5, 0.6];\nVariables x in [0, 1];\nConstraints x = e; end", 2,
                          "interval constant"),
    "matrix": ("Variables\n\n  m[2][2] in [0, 1];\nConstraints m(1) = 0; end", 3, "matrix"),
    "atan2": ("Variables x in [0, 1];\n y in [0, 1];\nConstraints\n  atan2(y, x) = 1;\nend", 4, "'atan2'"),
    "max": ("Variables x in [0, 1];\nConstraints\n\n  max(x, 0.5) = 1;\nend", 4, "'max'"),
    "acos": ("Variables x in [0, 1];\nConstraints\n  acos(x) = 1;\nend", 3, "'acos'"),
    "begin": ("Variables x in [0, 1];\nConstraints\n begin x = 1; end\nend", 3, "'begin'"),
}


@pytest.mark.parametrize("case", sorted(UNSUPPORTED))
def test_unsupported_construct_names_file_line_and_construct(case):
    text, line, construct = UNSUPPORTED[case]
    with pytest.raises(ModelError) as info:
        read(text, file=f"{case}.bch")
    message = str(info.value)
    assert message.startswith(f"{case}.bch: line {line}: unsupported construct"), message
    assert construct in message and "\n" not in message


BAD = {
    "strict": ("Variables x in [0, 1];\nConstraints\n x < 1;\nend", 3, "strict inequality"),
    "unknown-name": ("Variables x in [0, 1];\nConstraints\n\n x = w;\nend", 4, "unknown name 'w'"),
    "index-range": ("Variables x[2] in [0, 1];\nConstraints\n x(3) = 1;\nend", 3, "out of range"),
    "index-zero": ("Variables x[2] in [0, 1];\nConstraints\n x(0) = 1;\nend", 3, "out of range"),
    "whole-vector": ("Variables x[2] in [0, 1];\nConstraints\n x = 1;\nend", 3, "is a vector"),
    "empty-domain": ("Variables\n x in [2, 1];\nConstraints x = 1; end", 2, "empty domain"),
    "no-end": ("Variables x in [0, 1];\nConstraints\n x = 1;\n", 4, "expected 'end'"),
    "after-end": ("Variables x in [0, 1];\nConstraints x = 1;\nend\nx = 2;", 4, "after 'end'"),
    "no-constraints": ("Variables x in [0, 1];\nend", 2, "Constraints"),
    "twice": ("Variables x in [0, 1];\n x in [0, 2];\nConstraints x = 1; end", 2, "declared twice"),
    "variable-in-domain": ("Variables x in [0, 1];\n y in [0, x(1)];\nConstraints x = 1; end", 2, None),
    "character": ("Variables x in [0, 1];\nConstraints\n x = 1 $ 2;\nend", 3, "unexpected character"),
    "two-relations": ("Variables x in [0, 1];\nConstraints\n 0 <= x <= 1;\nend", 3, "one relation"),
    "comment": ("Variables x in [0, 1];\n/* open\nConstraints x = 1; end", 2, "unterminated"),
    "division-by-zero": ("Variables x in [0, 1];\nConstraints\n x = 1/0;\nend", 3, "division by zero"),
    "no-variables": ("Constraints x = 1; end", 1, "Variables"),
    "huge-number": ("Variables x in [0, 1];\nConstraints\n x = 1e4007677115;\nend", 3, "out of range"),
    "huge-index": ("Variables x[2] in [0, 1];\nConstraints\n x(3^2000) = 1;\nend", 3, "out of range"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_is_one_line_naming_the_line(case):
    text, line, needle = BAD[case]
    with pytest.raises(ModelError) as info:
        read(text, file=f"{case}.bch")
    message = str(info.value)
    assert message.startswith(f"{case}.bch: line {line}: "), message
    assert needle is None or needle in message
    assert "\n" not in message


def test_no_eval_of_file_text(tmp_path):
    marker = tmp_path / "pwned"
    text = f"Variables x in [0, 1];\nConstraints\n __import__('os').system('touch {marker}') = 0;\nend"
    with pytest.raises(ModelError):
        read(text)
    assert not marker.exists()


# -- loading and solving -------------------------------------------------------------------

def test_load_model_dispatches_on_the_suffix():
    model = load_model(MODELS / "minibex" / "circle-parabola.bch", solvable=True)
    assert model.kind == "minibex" and model.name == "circle-parabola"
    assert model.store.names == ["p(1)", "p(2)"]


def test_shipped_minibex_model_solves_to_the_one_root_with_x_positive():
    model = load_model(MODELS / "minibex" / "circle-parabola.bch")
    result = Solver(model.store).solve()
    x2 = (1 + math.sqrt(13)) / 2
    assert len(result.solutions) == 1
    (c,) = result.solutions
    assert c.certified and c.contains([math.sqrt(x2), x2 - 1])


def test_ibex_cyclohexane_16_solutions_with_an_unbounded_variable():
    """IBEX's cyclohexan3D.bch (x declared without a domain: the whole line): 16 solutions,
    the published count, all certified."""
    model = load_model(SHARED / "ibex" / "cyclohexan3D.bch")
    assert (model.store.variables[0].lo, model.store.variables[0].hi) == (-math.inf, math.inf)
    result = Solver(model.store, timeout=120).solve()
    assert result.status.value == "solved"
    assert len(result.solutions) == 16 and all(c.certified for c in result.solutions)


def _suite_files():
    return sorted(SUITE.rglob("*.bch")) + sorted((SHARED / "ibex").glob("*.bch"))


@pytest.mark.slow   # 200 files: 10-20 s
def test_every_file_of_the_shared_suite_is_read_or_refused_cleanly():
    files = _suite_files()
    assert len(files) >= 190
    read_ok = 0
    for path in files:
        try:
            store = load_model(path).store
        except ModelError as exc:   # a refusal: one line, naming the file and a line
            text = str(exc)
            assert text.startswith(f"{path}: line ") and "\n" not in text, text
            continue
        read_ok += 1
        assert store.variables and store.equations, path
        assert all(e.relation in ("=", "<=") for e in store.equations)
    assert read_ok == len(files)   # the whole suite is inside the subset today


def test_suite_file_with_inequalities_is_read_with_them():
    store = load_model(SUITE / "polynom" / "Fredtest.bch").store
    assert [e.relation for e in store.equations].count("<=") == 2
    assert store.is_square()          # 6 equations in 6 unknowns; the inequalities do not count
    assert Path(store.name).name == "Fredtest"
