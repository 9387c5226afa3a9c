"""Steps the trace cannot certify, and what counts as a singular point (issue 23, row 4).

``cuik trace models/linkages/four-bar-curve.toml --step 1e-8`` used to report 86
branches, 86 singular points (sigma 0.16 to 0.39: regular) and 0 certified steps,
status solved, exit 0. The cause: a largest step below ``MIN_STEP`` (1e-7) let the
tracer try no step at all, every seed ended where it started, and every such
"stalled" end was made a singular point whatever its singular value. Asserted here,
against values known without cuik:

- a ``--step`` below 1e-7 is refused before the solve (one line, exit 2), and one
  too small for the curve's length is refused after it, with a step to use that
  follows from the closed-form length of the crank-rocker's two circuits (19.42);
- where steps cannot be certified at regular points (the certification switched
  off in a band of the crank angle), the branches end ``stalled``, the trace is
  unfinished (exit 3, and the table says why), and the singular points are exactly
  the closed form's: none for a crank-rocker, the one change point for the
  change-point four-bar;
- plane curves (one equation: the Jacobian has a single singular value): the node
  of a nodal cubic and of a lemniscate are found where they are, once each.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from cuik import ConstraintStore, solve
from cuik.app.loading import load_model
from tests.helpers import closed_forms as cf
from tests.helpers.paths import MODELS, ROOT

#: the crank-rocker of four-bar-curve.toml: ground 4, crank 1.5, coupler 3.5, rocker 3
CRANK_ROCKER = cf.four_bar_lengths(4.0, 1.5, 3.5, 3.0)
#: the change-point four-bar of four-bar-change-point.toml
CHANGE_POINT = cf.four_bar_lengths(4.0, 3.0, 1.5, 2.5)
#: the crank angles where the certification is switched off to make the trace stall
BAND = (0.45, 0.55)

_SOLVED: dict = {}


def _solved(name: str):
    """The model and its solve, once per test module."""
    if name not in _SOLVED:
        model = load_model(MODELS / "linkages" / f"{name}.toml")
        _SOLVED[name] = model, solve(model.store, **model.solve_options)
    return _SOLVED[name]


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "cuik", "trace", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def crank_rocker_length(samples: int = 20000) -> float:
    """The length of the crank-rocker's configuration curve, in the closed form.

    The crank turns fully, so each circuit is a graph over the crank angle O2: the
    two configurations at each O2 (the two circle meets, in the same order all
    around) are joined into two polylines and their lengths added.
    """
    v = np.linspace(-math.pi, math.pi, samples + 1)
    confs = np.array([cf.four_bar_given(0, x, CRANK_ROCKER) for x in v])      # (samples + 1, 2, 4)
    seg = np.linalg.norm(cf.wrap(np.diff(confs, axis=0)), axis=2)
    assert seg.max() < 20 * math.tau / samples   # no jump from one circuit to the other
    return float(seg.sum())


def test_the_closed_form_length_of_the_crank_rocker():
    # two circuits of the same length (mirror images in the ground line)
    assert crank_rocker_length() == pytest.approx(19.4211, abs=1e-3)
    assert crank_rocker_length(2000) == pytest.approx(crank_rocker_length(), rel=1e-5)


# -- steps refused ---------------------------------------------------------------------------

@pytest.mark.parametrize("step", ["1e-8", "1e-10", "9.9e-8"])
def test_a_step_below_the_smallest_the_trace_tries_is_refused_at_once(step):
    run = _cli("models/linkages/four-bar-curve.toml", "--step", step, "--json")
    assert run.returncode == 2, (run.returncode, run.stdout[-300:])
    assert run.stdout == ""
    (line,) = run.stderr.strip().splitlines()
    assert "--step" in line and "1e-07" in line and "Traceback" not in line


def test_a_step_too_small_for_the_curve_is_refused_with_the_step_to_use():
    from mechanisms.trace import MAX_STEPS, STEP_BUDGET

    # before: 1e-6 ran 20,000 steps per walk, ending each branch at the limit, for hours
    run = _cli("models/linkages/four-bar-curve.toml", "--step", "1e-6", "--timeout", "30")
    assert run.returncode == 2, (run.returncode, run.stdout[-300:])
    (line,) = run.stderr.strip().splitlines()
    assert "--step" in line and "200,000" in line
    length = crank_rocker_length()
    assert float(line.split("(about ", 1)[1].split()[0]) == pytest.approx(length, abs=1)   # 2 digits
    # the step to use: the length over the share of the step budget a trace may use, to 5 %,
    # rounded up to two digits
    suggested = float(line.rsplit("use ", 1)[1].split()[0])
    assert 0.95 <= suggested / (length / (STEP_BUDGET * MAX_STEPS)) <= 1.05 * 1.1


def test_the_step_messages_are_the_ones_docs_cli_quotes():
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    quoted = re.findall(r"^\$ cuik trace (\S+) --step (\S+)\n(cuik: .*)$", text, flags=re.M)
    assert [q[1] for q in quoted] == ["1e-8", "1e-6"]
    for model, step, message in quoted:
        run = _cli(model, "--step", step)
        assert run.returncode == 2 and run.stderr.strip() == message


def test_the_step_suggested_is_accepted_and_the_one_below_it_refused():
    from mechanisms.trace import StepError, check_step, smallest_step

    model, result = _solved("four-bar-curve")
    smallest = smallest_step(model.store, result)
    check_step(model.store, result, smallest)
    with pytest.raises(StepError) as info:
        check_step(model.store, result, 0.9 * smallest)
    assert info.value.smallest == smallest


def test_curve_length_agrees_with_the_closed_forms():
    from mechanisms.trace import curve_length

    model, result = _solved("four-bar-curve")
    assert curve_length(model.store, result) == pytest.approx(crank_rocker_length(), rel=0.05)
    store = ConstraintStore()
    store.add_variable("x", -2, 2)
    store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    assert curve_length(store, solve(store)) == pytest.approx(2 * math.pi, rel=0.05)


def test_the_library_refuses_a_step_below_min_step():
    from mechanisms import trace_cli
    from mechanisms.trace import MAX_STEP, MIN_STEP, StepError, trace

    model, result = _solved("four-bar-curve")
    with pytest.raises(StepError, match="below 1e-07"):
        trace(model.store, result, max_step=1e-8)
    # the parser's copies (it imports neither numpy nor the tracer)
    assert (trace_cli.DEFAULT_STEP, trace_cli.SMALLEST_STEP) == (MAX_STEP, MIN_STEP)


# -- stalled ends are not singular points -----------------------------------------------------

@pytest.fixture
def stall_in_band(monkeypatch):
    """No step box that reaches the crank angles of :data:`BAND` is certified (a regular stretch
    of the curve: the trace stalls on both sides of it, at regular points)."""
    from mechanisms import trace as tr

    certify = tr._Curve.certify_step

    def in_band(v):
        return abs(math.remainder(v - 0.5 * (BAND[0] + BAND[1]), math.tau)) <= 0.5 * (BAND[1] - BAND[0])

    def patched(self, x, y):
        if in_band(x[0]) or in_band(y[0]):
            return None
        return certify(self, x, y)

    monkeypatch.setattr(tr._Curve, "certify_step", patched)


@pytest.mark.parametrize("name, lengths", [("four-bar-curve", CRANK_ROCKER), ("four-bar-change-point", CHANGE_POINT)])
def test_ends_where_no_step_is_certified_are_stalled_not_singular(stall_in_band, name, lengths):
    from mechanisms.trace import trace

    model, result = _solved(name)
    curve = trace(model.store, result)
    expected = cf.four_bar_all_collinear(lengths)      # the change points: none for a crank-rocker
    assert len(curve.singular) == len(expected), [(s.point, s.sigma) for s in curve.singular]
    for s in expected:
        assert any(float(np.max(np.abs(cf.wrap(p.point - s)))) < 1e-5 for p in curve.singular)
    stalled = [b.points[0] if side == 0 else b.points[-1]
               for b in curve.branches for side in (0, 1) if b.ends[side] == "stalled"]
    assert stalled and not curve.finished
    assert curve.stats["stalled_ends"] == len(stalled)
    for x in stalled:
        # on the curve, by the band, and far from every change point
        assert cf.four_bar_residual(x, lengths) < 1e-9
        assert abs(math.remainder(x[0] - 0.5, math.tau)) < 0.1
        assert all(float(np.max(np.abs(cf.wrap(x - s)))) > 0.1 for s in expected)
    if name == "four-bar-curve":
        assert all(e == "stalled" for b in curve.branches for e in b.ends)


def test_cuik_trace_of_an_unfinished_trace_exits_3_and_says_why(stall_in_band, monkeypatch, capsys):
    from cuik.__main__ import main

    monkeypatch.chdir(ROOT)
    assert main(["trace", "models/linkages/four-bar-curve.toml"]) == 3
    out = capsys.readouterr().out
    assert "no singular point" in out and "an uncertified point (stalled)" in out
    assert "unfinished trace:" in out and "no step could be certified" in out
    assert main(["trace", "models/linkages/four-bar-curve.toml", "--json"]) == 3
    doc = json.loads(capsys.readouterr().out)
    assert doc["singular"] == [] and doc["finished"] is False and doc["stats"]["stalled_ends"] >= 2


# -- plane curves: one equation, one singular value ------------------------------------------

def _plane_trace(equation: str):
    from mechanisms.trace import trace

    store = ConstraintStore()
    store.add_variable("x", -2, 2)
    store.add_variable("y", -2, 2)
    store.add_equation(equation)
    return trace(store, solve(store, epsilon=0.01))


@pytest.mark.parametrize("equation, node, branches", [
    ("y^2 = (x - 0.3)^2*(x + 0.7)", (0.3, 0.0), 3),               # the loop, and two arcs to the border
    ("(x^2 + y^2)^2 = 2*(x^2 - y^2)", (0.0, 0.0), 2),             # Bernoulli's lemniscate: two lobes
    ("((x - 0.1)^2 + (y + 0.2)^2)^2 = 2*((x - 0.1)^2 - (y + 0.2)^2)", (0.1, -0.2), 2),
])
def test_the_node_of_a_plane_curve_is_its_one_singular_point(equation, node, branches):
    from mechanisms.trace import SINGULAR_SIGMA

    curve = _plane_trace(equation)
    (s,) = curve.singular
    assert np.max(np.abs(s.point - node)) < 1e-5 and s.sigma <= SINGULAR_SIGMA
    assert len(curve.branches) == branches and curve.finished
    assert all(e in ("singular", "boundary") for b in curve.branches for e in b.ends)


def test_a_regular_plane_curve_has_no_singular_point():
    curve = _plane_trace("x^2 + 4*y^2 = 1")
    assert not curve.singular and not curve.unresolved and curve.finished


@pytest.mark.slow  # about 30 s: 10,000 certified steps
def test_a_small_step_traces_the_two_circuits():
    run = _cli("models/linkages/four-bar-curve.toml", "--step", "2e-3", "--json")
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert len(doc["branches"]) == 2 and all(b["closed"] for b in doc["branches"])
    assert doc["singular"] == [] and doc["finished"] is True
    assert doc["stats"]["steps"] == pytest.approx(crank_rocker_length() / 2e-3, rel=0.02)
