"""Issue 10, "Reliability at the edges": large equations and the timeout (row 5, parsing),
fixed variables (row 6), deep nesting (row 7), never-ending solves (row 14), the
command's manners (row 15)."""

import json
import math
import os
import random
import subprocess
import sys
import time
from types import SimpleNamespace

import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cuik.app import cli
from cuik.app.cli import main
from cuik.app.report import interval_text, plural
from cuik.core import expr as ex
from cuik.core.errors import ExpressionError
from cuik.core.parse import MAX_DEPTH, Parser, parse_constraint
from tests.helpers import MODELS, ROOT


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def write_model(path, equations, variables="x = [-1, 1]\ny = [-1, 1]\n", extra=""):
    path.write_text('kind = "equations"\nequations = ' + json.dumps(equations) + "\n[variables]\n" + variables + extra)
    return path


def big_sum(n, seed=1):
    """A sum of ``n`` distinct terms, about 28 characters each (50,000 terms: 1.4 MB)."""
    rnd = random.Random(seed)
    return " + ".join(f"{rnd.uniform(0.1, 9):.6f}*sin({i + 1}*x + y)" for i in range(n)) + " = 1"


def cuik(*args, timeout=120, env=None):
    """``python -m cuik ARGS``: (exit status, stdout, stderr, seconds of wall time)."""
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "cuik", *args], cwd=ROOT, capture_output=True, text=True,
                       timeout=timeout, env=None if env is None else {**os.environ, **env})
    return p.returncode, p.stdout, p.stderr, time.perf_counter() - t


# -- row 5: a large equation parses in linear time; --timeout bounds reading and compiling ------

def test_a_sum_of_20000_terms_parses_in_seconds():
    """Was 1 ms a term (sympy's evaluation of every sin and product: a minute for 50,000
    terms); the engine's own nodes cost a term a term, and so does crossing them to sympy."""
    x, y = sp.symbols("x y", real=True)
    text = big_sum(20_000)
    t = time.perf_counter()
    expr, relation = parse_constraint(text, {"x": ex.symbol("x"), "y": ex.symbol("y")})
    assert time.perf_counter() - t < 15
    assert relation == "=" and len(expr.args) == 20_001
    expr, relation = parse_constraint(text, {"x": x, "y": y})
    assert time.perf_counter() - t < 30
    assert relation == "=" and len(expr.args) == 20_001


def test_a_large_expression_is_sympys_sum():
    """The parsed nodes, crossed to sympy, have the terms sympy's own evaluation gives."""
    x, y = sp.symbols("x y", real=True)
    text = " + ".join(f"{i % 7 + 1}*sin({i}*x + y)*x^2/y - cos(x*y*{i}) + (x - {i})^2 + {i}" for i in range(300))
    by_sympy = sp.Add(*[(i % 7 + 1) * sp.sin(i * x + y) * x ** 2 / y - sp.cos(x * y * i) + (x - i) ** 2 + i
                        for i in range(300)])
    parsed = Parser(text, {"x": ex.symbol("x"), "y": ex.symbol("y")}).expr()
    assert set(ex.to_sympy(parsed, {"x": x, "y": y}).args) == set(by_sympy.args)
    assert Parser("x - x + 2*3", {"x": ex.symbol("x")}).expr() == 6


def test_a_large_equation_prints_without_sorting_its_terms():
    """sympy's sorted printing of a sum of 50,000 functions took tens of gigabytes."""
    from cuik.app.report import expr_text

    x, y = sp.symbols("x y", real=True)
    expr, _ = parse_constraint(big_sum(5000), {"x": x, "y": y})
    t = time.perf_counter()
    text = expr_text(expr)
    assert time.perf_counter() - t < 30 and text.count("sin(") == 5000


def test_timeout_stops_the_reading_of_a_large_model(tmp_path):
    """--timeout 1 on a model that takes many seconds to read: exit 3 a few seconds later,
    the initial box unfinished (was: read, compiled and differentiated for minutes)."""
    model = write_model(tmp_path / "big.toml", [big_sum(40_000), "x = y"])
    rc, out, err, seconds = cuik("solve", str(model), "--timeout", "1", "--json")
    assert rc == 3, err
    doc = json.loads(out)
    assert doc["status"] == "limit" and doc["stopped_by"] == "timeout"
    assert doc["variables"] == ["x", "y"] and doc["unfinished"] == [[[-1.0, 1.0], [-1.0, 1.0]]]
    assert seconds < 1 + 2 + 5, seconds   # T, the grace, and the start of a Python process


def test_timeout_stops_the_compiling_of_a_large_model(tmp_path):
    """Read in a second or two, then tapes and derivatives for a minute: the alarm stops
    the command at T + max(2 s, 10 %) with the limit status."""
    model = write_model(tmp_path / "big.toml", [big_sum(1500), "x = y"])
    rc, out, err, seconds = cuik("solve", str(model), "--timeout", "6", "--json")
    assert rc == 3, err
    doc = json.loads(out)
    assert doc["status"] == "limit" and doc["stopped_by"] == "timeout"
    assert doc["unfinished"] or doc["solutions"]
    assert seconds < 6 + 2 + 5, seconds


# -- row 6: a fixed value is a constant, not an unknown ----------------------------------------

@pytest.mark.parametrize("value", ["2", "[2, 2]"])
def test_a_fixed_variable_is_substituted_and_still_shown(tmp_path, capsys, value):
    model = write_model(tmp_path / "m.toml", ["x^2 = c"], f"x = [0, 3]\nc = {value}\n")
    code, out, _ = run(["solve", str(model), "--json"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert doc["variables"] == ["x", "c"]                  # the names, in the declared order
    [sol] = doc["solutions"]
    assert sol["certified"]                                # x^2 = 2 alone: a regular root
    assert sol["box"][1] == [2.0, 2.0] and sol["box"][0][0] <= 2 ** 0.5 <= sol["box"][0][1]
    code, out, _ = run(["solve", str(model)], capsys)
    assert "1 unknown, c fixed" in out and "yes" in out
    code, out, _ = run(["equations", str(model), "--json"], capsys)
    doc = json.loads(out)
    assert [u["name"] for u in doc["unknowns"]] == ["x", "c"] and doc["unknowns"][1]["fixed"] is True
    assert doc["equations"][0]["expr"] == "x**2 - 2"


def test_fixed_variables_keep_their_declared_place(tmp_path, capsys):
    model = write_model(tmp_path / "m.toml", ["x^2 + y^2 = r^2", "y = x"], "r = 1\nx = [0, 2]\ny = [0, 2]\n")
    code, out, _ = run(["solve", str(model), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["variables"] == ["r", "x", "y"]
    [sol] = doc["solutions"]
    assert sol["certified"] and sol["box"][0] == [1.0, 1.0]


def test_a_constant_equation_that_fails_is_infeasible(tmp_path, capsys):
    model = write_model(tmp_path / "m.toml", ["x^2 = 2", "c = 3"], "x = [0, 3]\nc = 2\n")
    code, out, _ = run(["solve", str(model)], capsys)
    assert code == 1 and "no solution" in out


def test_a_model_of_fixed_values_only_is_checked(tmp_path, capsys):
    model = write_model(tmp_path / "m.toml", ["c^2 = 4"], "c = 2\n")
    code, out, _ = run(["solve", str(model), "--json"], capsys)
    assert code == 0 and json.loads(out)["variables"] == ["c"]


# -- row 7: deep nesting is a clear error, exit 2 -----------------------------------------------

DEEP = {
    "parentheses": "(" * 200 + "x" + ")" * 200 + " = 1",
    "sin": "sin(" * 5000 + "x" + ")" * 5000 + " = 0.5",
    "tower": "^".join(["x"] * 3000) + " = 2",
    "signs": "-" * 3000 + "x = 1",
}


@pytest.mark.parametrize("case", sorted(DEEP))
def test_deep_nesting_is_one_line_exit_2(tmp_path, capsys, case):
    model = write_model(tmp_path / "deep.toml", [DEEP[case]], "x = [0.5, 1.5]\n")
    code, out, err = run(["solve", str(model)], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert "deep.toml: equations[0]: expression nested too deeply" in err and f"{MAX_DEPTH} levels" in err
    assert len(err) < 400   # the text around the fault, not the whole equation


@pytest.mark.parametrize("text", ["(" * 99 + "x" + ")" * 99 + " = 1", "sin(" * 99 + "x" + ")" * 99 + " = 0.1",
                                  "^".join(["x"] * 99) + " = 2"], ids=["parentheses", "sin", "tower"])
def test_nesting_up_to_the_limit_solves(tmp_path, capsys, text):
    model = write_model(tmp_path / "deep.toml", [text], "x = [0.5, 1.5]\n")
    code, out, err = run(["solve", str(model), "--timeout", "60"], capsys)
    assert code in (0, 1), err
    code, out, err = run(["equations", str(model)], capsys)
    assert code == 0, err


def test_the_parser_refuses_deep_nesting_before_recursing():
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse_constraint("(" * 100_000 + "x" + ")" * 100_000, {"x": sp.Symbol("x")})


def test_minibex_nesting_is_bounded_and_hyperbolic_functions_do_not_blow_up(tmp_path):
    deep = tmp_path / "deep.bch"
    deep.write_text("Variables\n x in [0, 1];\nConstraints\n " + "(" * 300 + "x" + ")" * 300 + " = 0.5;\nend\n")
    rc, out, err, _ = cuik("solve", str(deep))
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "nested too deeply" in err
    # sinh(u) written with exp copied u twice a level: 2^25 copies; now a slot of the tape
    nested = tmp_path / "sinh.bch"
    nested.write_text("Variables\n x in [0, 1];\nConstraints\n " + "sinh(" * 25 + "x" + ")" * 25 + " = 0.5;\nend\n")
    rc, out, err, _ = cuik("equations", str(nested), timeout=60)
    assert rc == 0 and out.count("sinh(") == 25, err
    rc, out, err, _ = cuik("solve", str(nested), "--timeout", "60", timeout=120)
    assert rc == 0 and "yes" in out, err


def test_recursion_error_is_one_line_exit_2_naming_the_file(capsys, monkeypatch):
    import cuik.app.loading

    def deep(*args, **kwargs):
        raise RecursionError("maximum recursion depth exceeded")

    monkeypatch.setattr(cuik.app.loading, "load_model", deep)
    path = str(MODELS / "equations" / "circle-parabola.toml")
    code, out, err = run(["equations", path], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"cuik: {path}: ") and "nested too deeply" in err


# -- row 14: a warning before a solve that would not end -----------------------------------------

def _stopped(solver):
    from cuik.app.deadline import stopped_result

    return stopped_result(solver.store, solver.options)


def test_an_identity_gets_a_one_line_warning_on_stderr_only(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_run", _stopped)   # the real solve would never end
    model = write_model(tmp_path / "trig.toml", ["sin(x)^2 + cos(x)^2 = 1"], "x = [-2, 2]\n")
    code, out, err = run(["solve", str(model), "--json"], capsys)
    json.loads(out)                                          # stdout: the JSON document alone
    [line] = err.strip().splitlines()
    assert line.startswith("cuik: warning: 1 unknown, 1 equation") and "identity" in line
    assert "--timeout" in line and "--max-boxes" in line and "4e8 boxes" in line
    for limit in (["--timeout", "5"], ["--max-boxes", "10"], ["--epsilon", "0.1"], ["--no-bisect"]):
        code, out, err = run(["solve", str(model), "--json", *limit], capsys)
        assert "warning" not in err, limit


def test_fewer_equations_than_unknowns_are_warned_of():
    from cuik.app.advice import size_warning
    from cuik.core.store import ConstraintStore

    store = ConstraintStore()
    store.add_variable("x", -2, 2)
    store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    options = SimpleNamespace(bisect=True, timeout=None, max_boxes=None, epsilon=1e-6, manifold=False)
    text = size_warning(store, options)
    assert text.startswith("2 unknowns, 1 equation: the solutions form a curve; at epsilon 1e-06")
    assert "about 4e6 boxes" in text
    assert size_warning(store, SimpleNamespace(**{**vars(options), "epsilon": 1e-3})) is None   # 4,000 boxes
    assert size_warning(store, SimpleNamespace(**{**vars(options), "max_boxes": 1000})) is None
    store.add_equation("y = x^2")                             # square: isolated roots
    assert size_warning(store, SimpleNamespace(**{**vars(options), "epsilon": 1e-8})) is None


# -- row 15: --version, bare cuik, one table, plurals, digits -----------------------------------

def test_version(capsys):
    import cuik

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"cuik {cuik.__version__}"


def test_bare_cuik_prints_the_usage_and_one_line(capsys):
    code, out, err = run([], capsys)
    assert code == 2
    assert out.startswith("usage: cuik") and "solve" in out and "equations" in out
    assert len(err.strip().splitlines()) == 1 and "cuik: cuik" not in err
    code, out, err = run(["solve"], capsys)
    assert code == 2 and err.startswith("cuik: solve: ") and "cuik: cuik" not in err


def test_mechanism_results_are_one_table(capsys):
    code, out, err = run(["solve", str(MODELS / "linkages" / "four-bar.toml")], capsys)
    assert code == 0
    assert "solution 1 (" not in out                    # no second listing after the table
    assert sum(line.split()[2:3] == ["yes"] for line in out.splitlines()) == 2
    assert "2 solution clusters, 2 certified" in out and "1 bisection," in out


def test_counts_agree_with_their_nouns(tmp_path, capsys):
    model = write_model(tmp_path / "m.toml", ["x^2 = 2"], "x = [0, 3]\n")
    code, out, _ = run(["solve", str(model)], capsys)
    assert "1 solution cluster, 1 certified" in out and "1 box processed, 0 bisections" in out
    assert "(s)" not in out and "(es)" not in out
    code, out, _ = run(["equations", str(model)], capsys)
    assert "1 unknown, 1 equation (1 primary)" in out
    assert [plural(1, "cycle"), plural(2, "box"), plural(2, "inequality")] == ["1 cycle", "2 boxes", "2 inequalities"]


def _text_holds(lo, hi, text):
    """The decimals of ``m ± r``, read exactly, hold ``[lo, hi]``."""
    from decimal import Decimal

    m, r = text.split(" ± ")
    return Decimal(m) - Decimal(r) <= Decimal(lo) and Decimal(hi) <= Decimal(m) + Decimal(r)


def test_a_printed_interval_holds_its_box():
    # were "0 ± 0", "1 ± 2.2e-16" and "0 ± 3": each missed a bound of its box
    for lo, hi in [(-5.9e-321, 5.9e-321), (1.0 - 2.2e-16, 1.0 + 2.2e-16), (-3.0000000000000004, 3.0),
                   (-2.680243775168357, -2.680243775168208), (0.9999999999993068, 0.9999999999993069)]:
        assert _text_holds(lo, hi, interval_text(lo, hi)), (lo, hi, interval_text(lo, hi))


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e300, 1e300), st.floats(0.5, 10), st.integers(-15, 2))
def test_a_printed_interval_holds_any_box(lo, scale, exponent):
    hi = lo + scale * 10.0 ** exponent * max(abs(lo), 1e-300)
    assume(lo < hi and math.isfinite(hi))
    assert _text_holds(lo, hi, interval_text(lo, hi))


def test_the_table_holds_a_root_ten_digits_would_miss(tmp_path, capsys):
    # x^(10^12) = 1/2: x = 2^(-10^-12) = 0.99999999999930685…, printed "1 ± 5.6e-17" before
    import mpmath

    root = mpmath.mpf(2) ** (-mpmath.mpf(10) ** -12)
    model = write_model(tmp_path / "m.toml", ["x^1000000000000 = 0.5"], "x = [0, 2]\n")
    code, out, _ = run(["solve", str(model)], capsys)
    assert code == 0
    cell = [line for line in out.splitlines() if line.startswith("1 ")][0].split(None, 3)[3]
    m, r = (mpmath.mpf(part) for part in cell.split(" ± "))
    assert m - r <= root <= m + r, cell
