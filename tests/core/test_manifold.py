"""Certified manifold boxes (issue 13): curves and surfaces against their closed forms.

What is asserted, for a circle, an ellipse, the unit sphere and a torus at the
default settings:

- every certified box is crossed by the set: for values of its parameters across
  the box (corners, middle, random), exactly one closed-form solution of the other
  unknown lies in the box;
- the union covers the set: every sampled closed-form point lies in some box;
- the run ends (the curves in well under 10 s), with no box left at epsilon.

And the parametric Krawczyk test itself, on random boxes (hypothesis): whenever it
certifies a box, the closed form has exactly one solution in it for each value of
the parameters.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik import ConstraintStore, Solver
from cuik.core.manifold import ManifoldBox, ParametricKrawczyk
from tests.helpers import closed_forms as cf
from tests.helpers.paths import ROOT


def _store(equations, variables):
    store = ConstraintStore()
    for name, (lo, hi) in variables.items():
        store.add_variable(name, lo, hi)
    for e in equations:
        store.add_equation(e)
    return store


def _parameter_values(lo, hi, params, rng, count=6):
    """Values of the parameters across the box: its corners, its middle, random points."""
    P = len(params)
    corners = [np.array([(lo if c else hi)[j] for c, j in zip(bits, params)])
               for bits in np.ndindex(*(2,) * P)]
    middle = [np.array([0.5 * (lo[j] + hi[j]) for j in params])]
    rand = [np.array([rng.uniform(lo[j], hi[j]) for j in params]) for _ in range(count)]
    return corners + middle + rand


def check_crossed(boxes, solve_for, rng, tol=1e-12):
    """Each box: for each value of its parameters, exactly one closed-form solution in it.

    ``solve_for(free, params, values)`` returns the closed-form values of the unknown
    ``free`` given the parameters. A solution within ``tol`` of a face counts as in
    (the rounding of the closed form itself).
    """
    for box in boxes:
        free = [j for j in range(len(box.lo)) if j not in box.parameters]
        assert len(free) == 1
        k = free[0]
        for values in _parameter_values(box.lo, box.hi, box.parameters, rng):
            sols = solve_for(k, box.parameters, values)
            inside = [s for s in sols if box.lo[k] - tol <= s <= box.hi[k] + tol]
            strictly = [s for s in sols if box.lo[k] + tol < s < box.hi[k] - tol]
            assert len(inside) >= 1 and len(strictly) <= 1, (box, values, sols)


def check_covered(points, result, tol=1e-12):
    """Every point lies in some box of the result (manifold boxes and boxes at epsilon)."""
    lo = np.array([b.lo for b in result.manifold] + [b[0] for b in result.unknown + result.boundary])
    hi = np.array([b.hi for b in result.manifold] + [b[1] for b in result.unknown + result.boundary])
    inside = np.all((lo[None] - tol <= points[:, None]) & (points[:, None] <= hi[None] + tol), axis=2)
    missed = points[~inside.any(axis=1)]
    assert len(missed) == 0, f"{len(missed)} points in no box, e.g. {missed[0]}"


def _circle_for(a=1.0, b=1.0):
    return lambda k, params, values: cf.circle_solve(params[0], float(values[0]), a, b)


@pytest.mark.parametrize("a, b", [(1.0, 1.0), (1.0, 0.5)], ids=["circle", "ellipse"])
def test_a_plane_curve_is_covered_by_certified_boxes_at_the_default_settings(a, b):
    store = _store([f"(x/{a})^2 + (y/{b})^2 = 1"], {"x": (-2, 2), "y": (-2, 2)})
    result = Solver(store).solve()          # epsilon 1e-8: ends only thanks to the certificates
    assert result.status.value == "solved"
    assert result.stats["seconds"] < 10
    assert result.manifold and not result.unknown and not result.boundary
    assert len(result.solutions) == 1 and not result.solutions[0].certified
    assert all(b_.cluster == 0 for b_ in result.manifold)
    check_crossed(result.manifold, _circle_for(a, b), np.random.default_rng(1))
    t = np.linspace(0, 2 * math.pi, 721)
    check_covered(np.column_stack([a * np.cos(t), b * np.sin(t)]), result)
    # the boxes are wide: a few dozen cover the curve, epsilon bounds none of them
    assert len(result.manifold) < 200
    assert min(max(b_.hi - b_.lo) for b_ in result.manifold) > 1e-3


def test_the_sphere_is_covered_by_certified_boxes():
    store = _store(["x^2 + y^2 + z^2 = 1"], {"x": (-2, 2), "y": (-2, 2), "z": (-2, 2)})
    result = Solver(store).solve()
    assert result.status.value == "solved" and not result.unknown and not result.boundary
    assert all(len(b.parameters) == 2 for b in result.manifold)

    def solve_for(k, params, values):
        return cf.sphere_solve(k, values)

    check_crossed(result.manifold, solve_for, np.random.default_rng(2))
    check_covered(cf.sphere_sample(600), result)


def test_the_torus_is_covered_by_certified_boxes():
    store = _store(["(sqrt(x^2 + y^2) - 2)^2 + z^2 = 1"], {"x": (-4, 4), "y": (-4, 4), "z": (-2, 2)})
    result = Solver(store).solve()
    assert result.status.value == "solved" and not result.unknown and not result.boundary

    def solve_for(k, params, values):
        v = dict(zip(params, values))
        if k == 2:
            return cf.torus_solve(2, (v[0], v[1]))
        return cf.torus_solve(k, (v[1 - k], v[2]))

    check_crossed(result.manifold, solve_for, np.random.default_rng(3))
    check_covered(cf.torus_sample(40), result)


def test_a_curve_leaving_the_initial_box_is_certified_up_to_its_border():
    """The circle on x in [0, 2]: it crosses x = 0 at (0, ±1), where x is a good parameter."""
    store = _store(["x^2 + y^2 = 1"], {"x": (0, 2), "y": (-2, 2)})
    result = Solver(store).solve()
    assert result.status.value == "solved" and not result.unknown
    for box in result.manifold:  # the boxes stay inside the initial box along a bounded unknown
        assert box.lo[0] >= 0.0
    t = np.linspace(-math.pi / 2, math.pi / 2, 181)
    check_covered(np.column_stack([np.cos(t), np.sin(t)]), result)
    check_crossed(result.manifold, _circle_for(), np.random.default_rng(4))


def test_an_inequality_cuts_the_curve_into_an_arc_with_boundary_boxes_at_its_ends():
    """x² + y² = 1 with y >= x: the arc from π/4 to 5π/4; the cut points are
    boundary boxes at epsilon, the arc between them certified boxes where y >= x holds."""
    store = _store(["x^2 + y^2 = 1", "y >= x"], {"x": (-2, 2), "y": (-2, 2)})
    result = Solver(store, epsilon=1e-6).solve()
    assert result.manifold and result.boundary and not result.unknown
    for box in result.manifold:             # y >= x proved on every certified box
        assert box.lo[1] >= box.hi[0]
    h = math.sqrt(0.5)
    for lo, hi, _ in result.boundary:       # at the two ends of the arc
        mid = 0.5 * (lo + hi)
        assert min(np.max(np.abs(mid - [h, h])), np.max(np.abs(mid + [h, h]))) < 1e-5
    t = np.linspace(math.pi / 4, 5 * math.pi / 4, 91)
    check_covered(np.column_stack([np.cos(t), np.sin(t)]), result)


def test_without_manifold_boxes_the_curve_is_held_to_epsilon():
    store = _store(["x^2 + y^2 = 1"], {"x": (-2, 2), "y": (-2, 2)})
    result = Solver(store, epsilon=0.05, manifold=False).solve()
    assert not result.manifold and not result.unknown
    assert all(np.all(hi - lo <= 0.05) for c in result.solutions for lo, hi in c.members)


def test_square_systems_are_untouched_and_certified_to_full_precision():
    store = _store(["x^2 + y^2 = 4", "y = x^2 - 1"], {"x": (-3, 3), "y": (-3, 3)})
    result = Solver(store).solve()
    assert not result.manifold and len(result.solutions) == 2
    for c in result.solutions:
        assert c.certified and np.all(c.hi - c.lo < 1e-13)


# -- the test itself, on random boxes --------------------------------------------------

X, Y = sp.symbols("x y")
CIRCLE = ParametricKrawczyk([X**2 + Y**2 - 1], [X, Y])


@settings(max_examples=300, deadline=None)
@given(st.floats(0, 2 * math.pi), st.floats(-0.3, 0.3), st.floats(1e-4, 0.8), st.floats(1e-4, 0.8))
def test_a_certified_box_holds_exactly_one_point_of_the_circle_per_parameter(t, off, wx, wy):
    r = 1 + off
    cx, cy = r * math.cos(t), r * math.sin(t)
    lo, hi = np.array([[cx - wx / 2, cy - wy / 2]]), np.array([[cx + wx / 2, cy + wy / 2]])
    ok, klo, khi, params = CIRCLE.certify(lo, hi)
    if not ok[0]:
        return
    box = ManifoldBox(klo[0], khi[0], params[0])
    # the reported box holds every solution of the box that was tested
    for s in np.linspace(0, 2 * math.pi, 2001):
        p = np.array([math.cos(s), math.sin(s)])
        if np.all(lo[0] <= p) and np.all(p <= hi[0]):
            assert box.contains(p)
    check_crossed([box], _circle_for(), np.random.default_rng(5), tol=1e-13)


def test_a_box_holding_two_sheets_is_not_certified():
    # the right half of the circle: two y for each x in (0.2, 1), and no x for |y| > 1
    ok, *_ = CIRCLE.certify(np.array([[0.2, -1.2]]), np.array([[1.2, 1.2]]))
    assert not ok[0]


def test_the_parameters_are_the_columns_of_the_steepest_direction():
    """On the circle near (0.6, 0.8), |df/dy| > |df/dx|: y is solved for, x is the parameter."""
    ok, _, _, params = CIRCLE.certify(np.array([[0.55, 0.78]]), np.array([[0.65, 0.85]]))
    assert ok[0] and params[0] == (0,)
    ok, _, _, params = CIRCLE.certify(np.array([[0.78, 0.55]]), np.array([[0.85, 0.65]]))
    assert ok[0] and params[0] == (1,)


# -- the command line --------------------------------------------------------------------

def test_solve_json_lists_the_manifold_boxes_with_their_parameters(tmp_path):
    model = tmp_path / "ellipse.toml"
    model.write_text('kind = "equations"\nname = "ellipse"\nequations = ["x^2 + 4*y^2 = 1"]\n'
                     "[variables]\nx = [-2, 2]\ny = [-2, 2]\n")
    run = subprocess.run([sys.executable, "-m", "cuik", "solve", str(model), "--json"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["status"] == "solved" and doc["unknown"] == [] and doc["boundary"] == []
    assert doc["manifold"] and doc["stats"]["manifold_boxes"] == len(doc["manifold"])
    for entry in doc["manifold"]:
        assert entry["parameters"] in (["x"], ["y"]) and entry["cluster"] == 0
    # every point of the ellipse lies in some manifold box and in the cluster's hull
    boxes = np.array([e["box"] for e in doc["manifold"]])
    t = np.linspace(0, 2 * math.pi, 361)
    pts = np.column_stack([np.cos(t), 0.5 * np.sin(t)])
    inside = np.all((boxes[None, :, :, 0] <= pts[:, None]) & (pts[:, None] <= boxes[None, :, :, 1]), axis=2)
    assert inside.any(axis=1).all()
    hull = np.array(doc["solutions"][0]["box"])
    assert np.all((hull[:, 0] <= pts) & (pts <= hull[:, 1]))


def test_the_solve_table_counts_the_manifold_boxes():
    run = subprocess.run([sys.executable, "-m", "cuik", "solve", "models/equations/circle-curve.toml"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "certified manifold box" in run.stdout


def test_past_its_deadline_the_cover_leaves_the_rest_of_a_batch_uncertified(monkeypatch):
    # the test runs in chunks when a deadline is given, reading the clock between them:
    # boxes it had no time for come back uncertified (sound: they are bisected or
    # reported as they are), never certified without a proof
    import cuik.core.manifold as mf

    monkeypatch.setattr(mf, "CHUNK_ENTRIES", 4 * 2)   # two boxes of n = 2 a chunk
    cover = mf.ManifoldCover(CIRCLE, np.array([-2.0, -2.0]), np.array([2.0, 2.0]))
    t = np.linspace(0.2, 1.2, 6)   # six boxes around points of the circle's first quadrant
    mid = np.stack([np.cos(t), np.sin(t)], axis=1)
    lo, hi = mid - 0.02, mid + 0.02
    everything, found = cover.certify(lo, hi)
    assert everything.all() and len(found) == 6
    late, found = cover.certify(lo, hi, deadline=0.0)   # long past: only the first chunk
    assert late.tolist() == [True, True, False, False, False, False] and len(found) == 2
    on_time, found = cover.certify(lo, hi, deadline=float("inf"))
    assert on_time.all() and len(found) == 6
