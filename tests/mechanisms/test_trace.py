"""Tracing four-bars of every Grashof type (issue 13), against the closed form.

For each four-bar with no input (``models/linkages/four-bar-*.toml``), the closed
form (:mod:`tests.helpers.closed_forms`: the loop solved by circle intersection,
with any joint as the input) gives the configuration curve, its change points
(the four joints collinear: the Jacobian loses rank) and the turning points of
every joint (the other three collinear). Asserted:

- every certified manifold box is crossed by the curve (exactly one closed-form
  configuration in it for values of its parameter across it), and the boxes cover
  every sampled configuration;
- the trace has the closed form's branches (two closed loops for a Grashof
  four-bar, one for a non-Grashof one, two loops through the change point for a
  change-point one), its points close the loop, and its singular and turning
  points are the closed form's, to 1e-6.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from cuik import solve
from cuik.app.loading import load_model
from mechanisms.trace import trace
from tests.helpers import closed_forms as cf
from tests.helpers.paths import MODELS, ROOT

#: model, (ground, crank, coupler, rocker), Grashof type, branches (closed loops or arcs)
FOUR_BARS = [
    ("four-bar-curve", (4.0, 1.5, 3.5, 3.0), "grashof", 2),          # crank-rocker
    ("four-bar-double-crank", (1.5, 4.0, 3.5, 3.0), "grashof", 2),
    ("four-bar-double-rocker", (4.0, 3.5, 1.5, 3.0), "grashof", 2),
    ("four-bar-triple-rocker", (4.0, 3.0, 3.0, 3.5), "non-grashof", 1),
    ("four-bar-change-point", (4.0, 3.0, 1.5, 2.5), "change-point", 2),
]


def _dist(p, q) -> float:
    return float(np.max(np.abs(cf.wrap(np.asarray(p) - np.asarray(q)))))


@pytest.fixture(scope="module", params=FOUR_BARS, ids=[f[0] for f in FOUR_BARS])
def traced(request):
    name, dims, kind, branches = request.param
    model = load_model(MODELS / "linkages" / f"{name}.toml")
    result = solve(model.store, **model.solve_options)
    return name, cf.four_bar_lengths(*dims), kind, branches, model, result, trace(model.store, result)


def test_the_model_is_of_its_grashof_type(traced):
    name, lengths, kind, *_ = traced
    ground, crank, coupler, rocker = -lengths[3], lengths[0], lengths[1], lengths[2]
    assert cf.grashof(ground, crank, coupler, rocker) == kind
    # the shortest link names the Grashof case
    shortest = min(("ground", ground), ("crank", crank), ("coupler", coupler), ("rocker", rocker),
                   key=lambda t: t[1])[0]
    expected = {"four-bar-curve": "crank", "four-bar-double-crank": "ground",
                "four-bar-double-rocker": "coupler", "four-bar-change-point": "coupler"}
    if name in expected:
        assert shortest == expected[name]


def test_every_manifold_box_is_crossed_by_the_curve_and_they_cover_it(traced):
    _, lengths, _, _, model, result, _ = traced
    assert result.status.value == "solved" and result.manifold
    rng = np.random.default_rng(7)
    for box in result.manifold:
        (k,) = box.parameters
        for v in [box.lo[k], box.hi[k], *rng.uniform(box.lo[k], box.hi[k], 3)]:
            confs = cf.four_bar_given(k, float(v), lengths)
            # the configurations, each moved to the turn of the box, that lie in it
            inside = []
            for q in confs:
                q = box.lo + np.mod(q - box.lo, 2 * math.pi)
                q[k] = v
                if np.all(box.lo - 1e-9 <= q) and np.all(q <= box.hi + 1e-9):
                    inside.append(q)
            assert len(inside) == 1, (box, v, confs)
    boxes_lo = np.array([b.lo for b in result.manifold] + [b[0] for b in result.unknown])
    boxes_hi = np.array([b.hi for b in result.manifold] + [b[1] for b in result.unknown])
    for q in cf.four_bar_sample(lengths, 40):
        shifted = boxes_lo + np.mod(q[None] - boxes_lo + 1e-9, 2 * math.pi) - 1e-9
        assert np.any(np.all(shifted <= boxes_hi + 1e-9, axis=1)), q


def test_the_branches_are_those_of_the_closed_form(traced):
    _, lengths, kind, branches, model, result, curve = traced
    assert len(curve.branches) == branches
    singular = cf.four_bar_all_collinear(lengths)
    assert len(curve.singular) == len(singular)
    for s in singular:
        assert any(_dist(p.point, s) < 1e-5 for p in curve.singular), (s, [p.point for p in curve.singular])
    if kind == "change-point":
        # two loops, each leaving the change point and coming back to it
        assert all(b.ends == ("singular", "singular") and b.end_singular == (0, 0) for b in curve.branches)
        assert curve.singular[0].sigma < 1e-6
    else:
        assert all(b.closed for b in curve.branches)
    mech = model.extra["mechanism"]
    for b in curve.branches:
        inner = b.points[1:-1] if b.ends[0] == "singular" else b.points
        assert max(mech.loop_residual(x) for x in inner) < 1e-9
        assert max(cf.four_bar_residual(x, lengths) for x in inner) < 1e-9
    # each configuration of the curve lies on one branch (away from the change point)
    everything = [np.array(b.points) for b in curve.branches]
    for q in cf.four_bar_sample(lengths, 24):
        if any(_dist(q, s) < 0.05 for s in singular):
            continue
        near = [k for k, pts in enumerate(everything)
                if np.min(np.max(np.abs(cf.wrap(pts - q)), axis=1)) < 0.06]
        assert len(near) == 1, (q, near)


def test_the_turning_points_are_those_of_the_closed_form(traced):
    _, lengths, _, _, model, _, curve = traced
    names = model.store.names
    for j, name in enumerate(names):
        expected = cf.four_bar_turning(j, lengths)
        found = [t.point for t in curve.turning if t.variable == j]
        assert len(found) == len(expected), (name, found, expected)
        for q in expected:
            assert any(_dist(p, q) < 1e-6 for p in found), (name, q, found)


def test_a_crank_rocker_crank_turns_fully_and_its_rocker_has_two_limit_positions_per_branch(traced):
    name, lengths, _, _, model, _, curve = traced
    if name != "four-bar-curve":
        pytest.skip("the crank-rocker only")
    o2, o4 = model.store.names.index("O2"), model.store.names.index("O4")
    assert not [t for t in curve.turning if t.variable == o2]
    for k in range(2):
        assert len([t for t in curve.turning if t.variable == o4 and t.branch == k]) == 2
    # the limit positions: the crank and the coupler in line (relative angle A at 0 or π)
    a = model.store.names.index("A")
    for t in curve.turning:
        if t.variable == o4:
            assert min(abs(math.remainder(t.point[a], math.pi)), 1.0) < 1e-7


# -- the command ---------------------------------------------------------------------------

def _trace(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "cuik", "trace", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def test_cuik_trace_json_and_plot(tmp_path):
    png = tmp_path / "curve.png"
    run = _trace("models/linkages/four-bar-curve.toml", "--json", "--plot", str(png), "--joints", "O2,O4",
                 "--point", "coupler:1.75,1.0")
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["variables"] == ["O2", "A", "B", "O4"]
    assert len(doc["branches"]) == 2 and all(b["closed"] for b in doc["branches"])
    assert doc["singular"] == [] and len(doc["turning"]) == 8
    assert {t["variable"] for t in doc["turning"]} == {"B", "O4"}
    lengths = cf.four_bar_lengths(4.0, 1.5, 3.5, 3.0)
    for b in doc["branches"]:
        pts = np.array(b["points"])
        assert np.all(pts >= -math.pi - 1e-9) and np.all(pts <= math.pi + 1e-9)   # wrapped into the ranges
        assert max(cf.four_bar_residual(x, lengths) for x in pts) < 1e-9
    # the coupler point (1.75, 1) of the coupler frame, from the joint angles
    cp = doc["coupler"]
    assert cp["link"] == "coupler" and len(cp["branches"]) == 2
    for b, c in zip(doc["branches"], cp["branches"]):
        for x, q in list(zip(b["points"], c))[::25]:
            p = cf.four_bar_joints(x, lengths)[1]
            phi = x[0] + x[1]
            expect = p + 1.75 * np.array([math.cos(phi), math.sin(phi)]) + np.array([-math.sin(phi), math.cos(phi)])
            assert np.allclose(q, expect, atol=1e-9)
    assert png.stat().st_size > 1000


@pytest.mark.slow  # about 10 s: a solve and a trace in a fresh process (the fixture runs them in this one)
def test_cuik_trace_table_of_the_change_point_four_bar():
    run = _trace("models/linkages/four-bar-change-point.toml")
    assert run.returncode == 0, run.stderr
    assert "branch 1: from singular point 1 to singular point 1" in run.stdout
    assert "singular point 1:" in run.stdout


@pytest.mark.parametrize("args, message", [
    (["models/linkages/four-bar.toml"], "leave 0 degrees of freedom"),
    (["models/linkages/four-bar-curve.toml", "--point", "nowhere:1,2"], "no body 'nowhere'"),
    (["models/linkages/four-bar-curve.toml", "--point", "coupler:1"], "expected LINK:X,Y"),
    (["models/linkages/four-bar-curve.toml", "--joints", "O2,Q"], "expected two different unknowns"),
    (["models/equations/circle-curve.toml", "--point", "coupler:1,2"], "needs a mechanism"),
    (["models/linkages/four-bar-curve.toml", "--plot", "curve.txt"], "a picture is a .png or .svg file"),
])
def test_cuik_trace_bad_input_is_one_line_and_exit_2(args, message):
    run = _trace(*args)
    assert run.returncode == 2, (run.returncode, run.stderr)
    assert message in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_cuik_trace_follows_an_equations_curve():
    run = _trace("models/equations/circle-curve.toml", "--json")
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    (branch,) = doc["branches"]
    pts = np.array(branch["points"])
    assert branch["closed"] and np.allclose(np.hypot(pts[:, 0], pts[:, 1]), 1.0, atol=1e-12)
    assert sorted(t["variable"] for t in doc["turning"]) == ["x", "x", "y", "y"]


def test_building_the_trace_parser_imports_neither_sympy_nor_numpy():
    code = ("import sys\nfrom cuik.__main__ import main\n"
            "try:\n    main(['trace', '--help'])\nexcept SystemExit:\n    pass\n"
            "print('imported:' + ','.join(m for m in ('sympy', 'numpy', 'mechanisms.trace') if m in sys.modules))\n")
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[-1] == "imported:"


def test_an_open_curve_ends_on_the_border_of_the_initial_box():
    """The right half of the unit circle (x in [0, 2]): one branch from (0, 1) to (0, -1)
    (or back), through the one turning point of x, at (1, 0)."""
    from cuik import ConstraintStore

    store = ConstraintStore()
    store.add_variable("x", 0, 2)
    store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    curve = trace(store, solve(store))
    (branch,) = curve.branches
    assert branch.ends == ("boundary", "boundary") and not curve.singular
    ends = sorted([tuple(branch.points[0]), tuple(branch.points[-1])])
    assert np.allclose(ends, [(0.0, -1.0), (0.0, 1.0)], atol=1e-12)
    assert np.allclose(np.hypot(branch.points[:, 0], branch.points[:, 1]), 1.0, atol=1e-12)
    (turn,) = curve.turning
    assert store.names[turn.variable] == "x" and np.allclose(turn.point, [1.0, 0.0], atol=1e-9)
