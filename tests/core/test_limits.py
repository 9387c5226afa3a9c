"""Limits are promises: a longer limit never returns less, and the timeout never throws
away a box already found (issue: a longer ``--timeout`` returned nothing).

The truth used here is the unit sphere ``x² + y² + z² = 1``: points drawn on it in
closed form must lie in a reported box (a solution or an unfinished one), whatever
the limit and wherever it lands.
"""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cuik import solve
from cuik.core.errors import Deadline
from cuik.core.result import Status
from cuik.core.store import ConstraintStore


def _sphere():
    store = ConstraintStore()
    x, y, z = (store.add_variable(v, -2, 2) for v in "xyz")
    store.add_equation(x**2 + y**2 + z**2 - 1)
    return store


def _sphere_points(count, seed=0):
    """Points on the unit sphere (normalised Gaussians: the truth, not cuik's)."""
    p = np.random.default_rng(seed).normal(size=(count, 3))
    return p / np.linalg.norm(p, axis=1)[:, None]


def _boxes(result):
    """Every box the result reports: cluster members and unfinished boxes."""
    members = [m for c in result.solutions for m in (c.members or [(c.lo, c.hi)])]
    return members + list(result.unfinished)


def _holds_all(result, points):
    boxes = _boxes(result)
    lo = np.array([b[0] for b in boxes])
    hi = np.array([b[1] for b in boxes])
    # a point computed in floats may sit an ulp off the sphere: allow that much
    tol = 4e-16
    inside = np.all((lo[None] - tol <= points[:, None]) & (points[:, None] <= hi[None] + tol), axis=2)
    return bool(np.all(inside.any(axis=1)))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(1, 400), st.integers(1, 400), st.sampled_from([0.05, 0.02]))
def test_a_larger_box_budget_never_returns_less(m1, m2, epsilon):
    short, long = sorted((m1, m2))
    store = _sphere()
    a = solve(store, epsilon=epsilon, max_boxes=short, manifold=False)
    b = solve(store, epsilon=epsilon, max_boxes=long, manifold=False)
    assert a.stats["boxes_processed"] <= b.stats["boxes_processed"]
    # the longer run has found every solution box the shorter found (the search is
    # deterministic and depth-first), and more where it went on
    assert a.stats["solution_boxes"] <= b.stats["solution_boxes"]
    points = _sphere_points(200, seed=m1 + m2)
    assert _holds_all(a, points) and _holds_all(b, points)


def test_no_time_to_group_reports_every_box_ungrouped(monkeypatch):
    # the defect: grouping 10^5 boxes outlasted the timeout, and every box was lost.
    # Here the grouping's clock always says "too late"
    import cuik.core.clusters as clusters

    monkeypatch.setattr(clusters, "_past", lambda deadline: deadline is not None)
    result = solve(_sphere(), epsilon=0.05, manifold=False, timeout=1000.0)
    assert result.status is Status.TIME_LIMIT
    assert result.stats["grouped"] is False
    assert len(result.solutions) == result.stats["solution_boxes"] > 100   # one cluster a box
    assert _holds_all(result, _sphere_points(500))


def test_the_alarm_in_the_loop_keeps_what_was_found(monkeypatch):
    # the command's alarm (cuik.app.deadline raises Deadline) landing in the loop:
    # the boxes found and the ones left are all reported, as stopped by the timeout
    import cuik.core.solver as solver

    calls = {"n": 0}
    original = solver._Run._limit_reached

    def limit(self):
        calls["n"] += 1
        if calls["n"] == 5:  # well inside the loop (the compiled engine's whole solve is some 30 calls)
            raise Deadline()
        return original(self)

    monkeypatch.setattr(solver._Run, "_limit_reached", limit)
    result = solve(_sphere(), epsilon=0.02, manifold=False, batch=4)
    assert result.status is Status.TIME_LIMIT
    assert result.stats["solution_boxes"] > 0 and result.unfinished
    assert _holds_all(result, _sphere_points(500))


@pytest.mark.slow
def test_a_longer_timeout_never_returns_less_from_the_command(tmp_path):
    # the case: --timeout 3 gave 30,275 boxes, --timeout 10 none at all
    model = tmp_path / "sphere.toml"
    model.write_text('kind = "equations"\nequations = ["x^2 + y^2 + z^2 = 1"]\n'
                     '[variables]\nx = [-2, 2]\ny = [-2, 2]\nz = [-2, 2]\n'
                     '[solve]\nepsilon = 1e-3\nmanifold = false\n')
    counts = []
    for timeout in (2, 10):
        run = subprocess.run([sys.executable, "-m", "cuik", "solve", str(model), "--json", "--timeout", str(timeout)],
                             capture_output=True, text=True)
        assert run.returncode == 3, run.stderr
        doc = json.loads(run.stdout)
        assert doc["stopped_by"] == "timeout"
        counts.append(sum(s["boxes"] for s in doc["solutions"]))
    assert 0 < counts[0] <= counts[1]


def test_a_ctrl_c_as_the_end_begins_loses_no_box(monkeypatch):
    # found by the slow SIGINT tests: a SIGINT between the loop's end and the end's own
    # holds escaped the solve, every box lost. Here it lands on the first clock read
    import cuik.core.solver as solver

    calls = {"n": 0}
    original = solver._Run._finish_deadline

    def deadline(self):
        calls["n"] += 1
        if calls["n"] == 1:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(solver._Run, "_finish_deadline", deadline)
    result = solve(_sphere(), epsilon=0.05, manifold=False)
    assert result.status is Status.INTERRUPTED and result.stats["interrupted"]
    assert result.stats["solution_boxes"] > 100
    assert _holds_all(result, _sphere_points(500))


# -- the reserve for the report (issue 19, item 5): what the format will really cost --

def _run_holding(n, solutions, unfinished, **options):
    """A run of ``n`` unknowns (one equation) holding that many solution and unfinished boxes."""
    from cuik.core.solver import Solver, _BoxStack, _Run

    store = ConstraintStore()
    xs = [store.add_variable(f"x{i}", -2, 2) for i in range(n)]
    store.add_equation(xs[0] ** 2 - 1)
    run = _Run(Solver(store, manifold=False, **options), None, None)
    lo, hi = np.full((unfinished, n), -1.0), np.full((unfinished, n), 1.0)
    run.stack = _BoxStack(lo, hi)
    run.sol_lo = [np.full(n, 0.5)] * solutions
    run.sol_hi = [np.full(n, 0.5)] * solutions
    return run


def test_the_text_reserve_is_smaller_than_the_json_one_for_the_same_state():
    # the case: BroydenTri-1000 --timeout 10 stopped at 4.9 s, its reserve sized
    # for 3,110 boxes written as JSON numbers, while the text report counts them
    from cuik.core.solver import JSON_REPORT, TEXT_REPORT

    text = _run_holding(1000, 2, 3110, timeout=10.0, report=TEXT_REPORT)
    json_ = _run_holding(1000, 2, 3110, timeout=10.0, report=JSON_REPORT)
    assert text._report_reserve(10.0) < 0.2 < 9.0 == json_._report_reserve(10.0)   # JSON: the cap, 0.9 T
    assert text._search_deadline() - text.t0 > json_._search_deadline() - json_.t0 + 8.8
    # a smaller JSON state is reserved in full: 2n numbers a box
    small = _run_holding(1000, 0, 300, timeout=10.0, report=JSON_REPORT)
    assert small._report_reserve(10.0) == pytest.approx(300 * (2000 * 1.5e-6 + 1e-5))
    assert _run_holding(1000, 0, 300, timeout=10.0, report=TEXT_REPORT)._report_reserve(10.0) \
        == pytest.approx(300 * 1e-5)


def test_the_text_reserve_counts_the_cells_of_the_solution_boxes():
    # the text report writes n cells (mid ± rad, exact decimals: some 34 µs each) a
    # cluster, each solution box taken as a cluster of its own: more than JSON there
    from cuik.core.solver import JSON_REPORT, TEXT_REPORT, TEXT_SECONDS_PER_CELL

    text = _run_holding(200, 100, 0, timeout=60.0, report=TEXT_REPORT)
    assert text._report_reserve(60.0) == pytest.approx(100 * (200 * TEXT_SECONDS_PER_CELL + 1e-5))
    json_ = _run_holding(200, 100, 0, timeout=60.0, report=JSON_REPORT)
    assert text._report_reserve(60.0) > json_._report_reserve(60.0)


def test_the_python_api_keeps_the_json_reserve_by_default():
    from cuik.core.solver import JSON_REPORT, REPORT_SECONDS_PER_NUMBER, SolverOptions

    assert SolverOptions().report == JSON_REPORT
    assert JSON_REPORT.unfinished_per_unknown == JSON_REPORT.solution_per_unknown == 2 * REPORT_SECONDS_PER_NUMBER
    with pytest.raises(ValueError, match="report"):
        SolverOptions(report=0.5)


def test_the_command_reserves_for_the_format_it_writes(tmp_path):
    from cuik.app.cli import build_parser, solver_options
    from cuik.app.loading import load_model
    from cuik.core.solver import JSON_REPORT, TEXT_REPORT

    model = tmp_path / "sphere.toml"
    model.write_text('kind = "equations"\nequations = ["x^2 + y^2 + z^2 = 1"]\n'
                     '[variables]\nx = [-2, 2]\ny = [-2, 2]\nz = [-2, 2]\n')
    loaded = load_model(model, solvable=True)
    for words, report in ((["solve", str(model)], TEXT_REPORT), (["solve", str(model), "--json"], JSON_REPORT),
                          (["compare", str(model), "--json"], JSON_REPORT)):
        args = build_parser(words[0], frontends=False).parse_args(words + ["--timeout", "5"])
        assert solver_options(args, loaded).report == report


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 4000), st.integers(0, 4000), st.floats(0.01, 100.0), st.floats(0.01, 100.0),
       st.sampled_from(["text", "json"]))
def test_a_longer_timeout_never_stops_the_loop_sooner(solutions, unfinished, t1, t2, kind):
    # the same state, two limits: the longer one's deadline is never earlier (the
    # reserve is capped at REPORT_RESERVE_CAP of the timeout), and the loop always keeps the rest
    from cuik.core.solver import JSON_REPORT, REPORT_RESERVE_CAP, TEXT_REPORT

    report = TEXT_REPORT if kind == "text" else JSON_REPORT
    short, long = sorted((t1, t2))
    run = _run_holding(50, solutions, unfinished, timeout=short, report=report)
    first = run._search_deadline() - run.t0
    run.options = dataclasses.replace(run.options, timeout=long)
    second = run._search_deadline() - run.t0
    tol = 1e-9   # the clock's floats: t0 + T - reserve - t0
    assert first <= second + tol
    keep = 1 - REPORT_RESERVE_CAP
    assert short * keep - tol <= first <= short + tol and long * keep - tol <= second <= long + tol


def test_a_text_report_under_a_short_timeout_loses_no_box():
    from cuik.core.solver import TEXT_REPORT

    result = solve(_sphere(), epsilon=0.01, manifold=False, timeout=0.3, report=TEXT_REPORT)
    assert result.status is Status.TIME_LIMIT
    assert _holds_all(result, _sphere_points(500))
