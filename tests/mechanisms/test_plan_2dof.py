"""``cuik plan`` beyond one degree of freedom (issue 22, items 2-3): the five-bar, against its
closed form (:mod:`tests.helpers.five_bar`: circle intersections, no cuik).

Two regions of the inputs ``(O1, O5)``, each the solve's box (the other joints free):

- **A** ``[1.2, 1.6]²``: the crank ends stay apart, ``0 < d = |P_B - P_A| < 5`` on the
  whole closed square (checked below on a grid with the Lipschitz bound of ``d``), so
  every input has exactly two configurations, one per assembly mode, and the mode (a
  continuous sign that never vanishes there) tells two disjoint sheets apart. Same mode:
  a path (the sheet is a graph over the square, connected); opposite modes: no path,
  proved.
- **B** ``[2.0, 2.2]²``: the curve ``d = 5`` (the distal links stretched, the type II
  singularity of the inputs) crosses the square; there the two modes meet, so the
  configurations form one folded sheet. Opposite modes: a path, which passes the
  singular curve; with ``avoid_singular`` and the inputs, no path (the inputs' minor has
  opposite signs at the two, proved); same mode with ``avoid_singular``: a path on which
  the mode and the minor keep their sign.

Every path is checked point by point: it closes the loop to 1e-9 (the closed form's own
chain), stays in the limits, starts and ends at the two configurations, and every two
consecutive points lie in the certified box reported for that step.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from cuik import Solver
from cuik.app.loading import load_model
from mechanisms.singular import jacobian
from mechanisms.surface import candidate_pairs, plan_surface
from tests.helpers import five_bar as fb

FIVE_BAR, REGION_A, REGION_B = fb.FIVE_BAR, fb.REGION_A, fb.REGION_B


@pytest.fixture(scope="module")
def model():
    return load_model(FIVE_BAR)


@pytest.fixture(scope="module")
def region_a(model):
    limits = fb.limits(model.store, REGION_A)
    return limits, Solver(model.store).solve(initial=limits)


@pytest.fixture(scope="module")
def region_b(model):
    limits = fb.limits(model.store, REGION_B)
    return limits, Solver(model.store).solve(initial=limits)


def _in(x, lo, hi, tol=1e-9):
    y = lo + np.mod(np.asarray(x) - lo + tol, 2 * math.pi) - tol
    return bool(np.all(lo - tol <= y) and np.all(y <= hi + tol))


def _check_path(p, start, goal, limits):
    assert p.verdict == "path", p.reason
    assert np.allclose(fb.wrap(p.points[0] - start), 0, atol=1e-12)
    assert np.allclose(fb.wrap(p.points[-1] - goal), 0, atol=1e-12)
    assert len(p.boxes) == len(p.points) - 1
    lo, hi = limits
    for x in p.points:
        assert fb.residual(x) <= 1e-9
        assert lo[0] - 1e-12 <= x[0] <= hi[0] + 1e-12 and lo[4] - 1e-12 <= x[4] <= hi[4] + 1e-12
    for x, y, (blo, bhi) in zip(p.points[:-1], p.points[1:], p.boxes):
        assert _in(x, blo, bhi) and _in(y, blo, bhi)
    assert p.stats["densified"]


def test_region_a_is_clean_by_the_closed_form():
    # 0 < d < 5 on the closed square: d moves at most 2|dO1| + 2|dO5| <= 2h between a point
    # and its nearest grid node (spacing h)
    t = np.linspace(*REGION_A, 401)
    h = t[1] - t[0]
    d = fb.distance(*np.meshgrid(t, t))
    assert d.min() - 2 * h > 0.5 and d.max() + 2 * h < 5.0 - 1.0


def test_one_sheet_a_path_two_sheets_no_path(model, region_a):
    limits, result = region_a
    rng = np.random.default_rng(7)
    for mode in (1, -1):
        for _ in range(2):
            a = fb.configuration(*rng.uniform(1.25, 1.55, 2), mode)
            b = fb.configuration(*rng.uniform(1.25, 1.55, 2), mode)
            p = plan_surface(model.store, result, a, b, limits=limits)
            _check_path(p, a, b, limits)
            assert {fb.mode(x) for x in p.points} == {mode}
            assert max(model.extra["mechanism"].loop_residual(x) for x in p.points) <= 1e-9
    a = fb.configuration(1.3, 1.35, 1)
    b = fb.configuration(1.5, 1.45, -1)
    for avoid in (False, True):
        p = plan_surface(model.store, result, a, b, limits=limits, avoid_singular=avoid, inputs=(0, 4))
        assert p.verdict == "no-path" and p.points.size == 0
        if not avoid:
            assert "different connected components" in p.reason
            assert p.components[0] and p.components[1] and not (p.components[0] & p.components[1])


def test_the_modes_meet_at_the_singular_curve(model, region_b):
    limits, result = region_b
    assert fb.distance(2.03, 2.03) < 5 and fb.distance(2.05, 2.08) < 5 < fb.distance(2.2, 2.2)
    a, b = fb.configuration(2.03, 2.03, 1), fb.configuration(2.05, 2.08, -1)
    p = plan_surface(model.store, result, a, b, limits=limits)
    _check_path(p, a, b, limits)
    modes = [fb.mode(x) for x in p.points]
    assert modes[0] == 1 and modes[-1] == -1
    # the path reaches the stretched configurations, d = 5, where the sheets meet
    assert min(abs(5.0 - fb.distance(x[0], x[4])) for x in p.points) < 0.05
    # without an output singularity: impossible, the minor's sign differs (proved)
    q = plan_surface(model.store, result, a, b, limits=limits, avoid_singular=True, inputs=(0, 4))
    assert q.verdict == "no-path" and "opposite signs" in q.reason
    # on one side of the curve: a path on which the mode and the model's minor keep their sign
    store = model.store.as_sympy()
    minor = sp.lambdify(store.symbols, jacobian(model.store)[:, [1, 2, 3]].det(), "math")
    for mode, (u, v) in ((1, ((2.02, 2.04), (2.08, 2.03))), (-1, ((2.03, 2.1), (2.1, 2.03)))):
        a, b = fb.configuration(*u, mode), fb.configuration(*v, mode)
        p = plan_surface(model.store, result, a, b, limits=limits, avoid_singular=True, inputs=(0, 4))
        _check_path(p, a, b, limits)
        assert {fb.mode(x) for x in p.points} == {mode}
        signs = {int(np.sign(minor(*x))) for x in p.points}
        assert len(signs) == 1 and 0 not in signs


def test_candidate_pairs_are_every_meeting_pair():
    # random boxes on a torus (two whole-turn joints) and a line: the grid's pairs are the
    # brute force's, shifts included
    rng = np.random.default_rng(3)
    for _ in range(5):
        c = np.column_stack([rng.uniform(-math.pi, math.pi, 300), rng.uniform(-math.pi, math.pi, 300),
                             rng.uniform(-2, 2, 300)])
        w = rng.uniform(0.01, 0.6, (300, 3)) * rng.choice([0.2, 1.0], (300, 1))
        lo, hi = c - w / 2, c + w / 2
        a, b, k = candidate_pairs(lo, hi, (0, 1))
        found = {(int(i), int(j), tuple(int(t) for t in kk)) for i, j, kk in zip(a, b, k)}
        truth = set()
        for k0 in (-1, 0, 1):
            for k1 in (-1, 0, 1):
                s = np.array([k0, k1, 0]) * 2 * math.pi
                meet = np.all(np.maximum(lo[:, None], lo[None] + s) <= np.minimum(hi[:, None], hi[None] + s), axis=2)
                truth |= {(int(i), int(j), (k0, k1, 0)) for i, j in zip(*np.nonzero(np.triu(meet, 1)))}
        assert found == truth and truth


def test_cli_plan_five_bar(capsys):
    from cuik.__main__ import main

    path = str(FIVE_BAR)
    limits = ["--limits", "O1=1.25:1.5,O5=1.25:1.5"]
    # A picks the mode: near -0.13 the mode +1, near -2.5 the mode -1 (the closed form's)
    a, b = fb.configuration(1.3, 1.3, 1), fb.configuration(1.45, 1.4, -1)
    assert abs(a[1] + 0.13) < 0.01 and abs(b[1] + 2.5) < 0.05
    assert main(["plan", path, *limits, "--from", "O1=1.3,O5=1.3,A=0", "--to", "O1=1.45,O5=1.4,A=-2.5",
                 "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "no-path" and doc["path"] == []
    assert main(["plan", path, *limits, "--from", "O1=1.3,O5=1.3,A=0", "--to", "O1=1.45,O5=1.4,A=0",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "path" and doc["max_loop_residual"] <= 1e-9
    pts = np.array(doc["path"])
    assert np.allclose(fb.wrap(pts[0] - a), 0, atol=1e-9)
    assert all(fb.residual(x) <= 1e-9 and fb.mode(x) == 1 for x in pts)
    # bad input: one line, exit 2, naming the flag
    for argv, flag in ([["--from", "O1=1.3", "--to", "O1=1.45,O5=1.4"], "--from"],      # two joints to hold
                       [["--from", "O1=1.3,O5=1.3", "--to", "O1=1.45,O5=1.4"], "--from"],   # two modes: ambiguous
                       [["--from", "O1=1.3,O5=1.3,A=0", "--to", "O1=1.45,O5=1.4,A=0", "--inputs", "O1"],
                        "--inputs"],
                       [["--from", "O1=1.0,O5=1.3,A=0", "--to", "O1=1.45,O5=1.4,A=0"], "--from"]):  # outside
        assert main(["plan", path, *limits, *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err and "Traceback" not in err


@pytest.mark.slow
def test_the_modes_meet_at_the_folded_circle(model):
    # around O1 = O5 = acos(3/4) the crank ends meet (P_A = P_B): there the distal dyad spins
    # about them, a circle of configurations joining the two modes (about 20 s CPU)
    region = (0.55, 0.9)
    assert region[0] < fb.FOLDED < region[1]
    limits = fb.limits(model.store, region)
    result = Solver(model.store).solve(initial=limits)
    a, b = fb.configuration(0.6, 0.62, 1), fb.configuration(0.85, 0.8, -1)
    p = plan_surface(model.store, result, a, b, limits=limits)
    _check_path(p, a, b, limits)
    assert fb.mode(p.points[0]) == 1 and fb.mode(p.points[-1]) == -1
    assert min(fb.distance(x[0], x[4]) for x in p.points) < 0.05       # next to P_A = P_B
    q = plan_surface(model.store, result, a, b, limits=limits, avoid_singular=True, inputs=(0, 4))
    assert q.verdict == "no-path" and "opposite signs" in q.reason
