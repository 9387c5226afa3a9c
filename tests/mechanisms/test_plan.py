"""``cuik plan`` (issue 22, item 3) on the four-bars of every Grashof type, against the closed form.

The circuits are told apart without cuik: on a Grashof four-bar the two joints that
are not on the shortest link never become flat, so the sign of the sine of one of
them is constant on each circuit and opposite on the two (on the change-point
four-bar the two circuits meet only at the change point, where it is 0). The
configurations are the closed form's (circle intersections,
:func:`tests.helpers.closed_forms.four_bar_given`). Asserted:

- two configurations on one circuit: a path, every point of which closes the loop to
  1e-9 (the closed form's residual), every two consecutive points in one certified
  step box, from the start to the goal;
- on different circuits of a Grashof four-bar: no path, proved (different components
  of the complete cover); the non-Grashof four-bar has one circuit (a path between its
  two assembly modes); the change-point four-bar's path passes through the change
  point, and none is found clear of it (undecided, not proved: the circuits do meet).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cuik import solve
from cuik.app.loading import load_model
from mechanisms.plan import plan
from mechanisms.trace import trace
from tests.helpers import closed_forms as cf
from tests.helpers.paths import MODELS

#: model, (ground, crank, coupler, rocker), a joint off the shortest link (its sine's sign is the circuit)
FOUR_BARS = {
    "four-bar-curve": ((4.0, 1.5, 3.5, 3.0), 2),
    "four-bar-double-crank": ((1.5, 4.0, 3.5, 3.0), 1),
    "four-bar-double-rocker": ((4.0, 3.5, 1.5, 3.0), 3),
    "four-bar-triple-rocker": ((4.0, 3.0, 3.0, 3.5), None),
    "four-bar-change-point": ((4.0, 3.0, 1.5, 2.5), 3),
}


@pytest.fixture(scope="module", params=sorted(FOUR_BARS))
def case(request):
    name = request.param
    dims, off = FOUR_BARS[name]
    model = load_model(MODELS / "linkages" / f"{name}.toml")
    result = solve(model.store, **model.solve_options)
    return name, cf.four_bar_lengths(*dims), off, model, result, trace(model.store, result)


def _pick(lengths, off, rng, same: bool):
    """Two closed-form configurations, away from the change point, on one circuit (``same``) or not."""
    pts = cf.four_bar_sample(lengths, 40)
    singular = cf.four_bar_all_collinear(lengths)
    pts = np.array([p for p in pts if all(np.max(np.abs(cf.wrap(p - s))) > 0.2 for s in singular)])
    for _ in range(1000):
        a, b = pts[rng.integers(len(pts))], pts[rng.integers(len(pts))]
        if np.max(np.abs(cf.wrap(a - b))) < 0.5:
            continue
        if off is None or (np.sign(math.sin(a[off])) == np.sign(math.sin(b[off]))) == same:
            return a, b
    raise AssertionError("no pair")


def _check_path(p, start, goal, lengths, periodic=(0, 1, 2, 3)):
    assert p.verdict == "path"
    assert np.allclose(cf.wrap(p.points[0] - start), 0, atol=1e-12)
    assert np.allclose(cf.wrap(p.points[-1] - goal), 0, atol=1e-12)
    for x in p.points:
        assert cf.four_bar_residual(x, lengths) <= 1e-9
    assert len(p.boxes) == len(p.points) - 1
    for k, (x, y, box) in enumerate(zip(p.points[:-1], p.points[1:], p.boxes)):
        if box is None:      # a step into or out of a singular point: one end is it
            assert k in p.singular or k + 1 in p.singular
            continue
        lo, hi = box
        for z in (x, y):
            z = lo + np.mod(z - lo + 1e-9, 2 * math.pi) - 1e-9
            assert np.all(lo - 1e-9 <= z) and np.all(z <= hi + 1e-9)


def test_a_path_on_one_circuit(case):
    name, lengths, off, model, result, curve = case
    rng = np.random.default_rng(1)
    for _ in range(3):
        start, goal = _pick(lengths, off, rng, same=True)
        p = plan(model.store, result, curve, start, goal, avoid_singular=True)
        _check_path(p, start, goal, lengths)
        assert not p.singular
        mech = model.extra["mechanism"]
        assert max(mech.loop_residual(x) for x in p.points) <= 1e-9


def test_different_circuits(case):
    name, lengths, off, model, result, curve = case
    if off is None:   # non-Grashof: one circuit, both assembly modes of a crank angle on it
        a, b = cf.four_bar_given(0, 0.3, lengths)
        p = plan(model.store, result, curve, a, b)
        _check_path(p, a, b, lengths)
        return
    rng = np.random.default_rng(2)
    start, goal = _pick(lengths, off, rng, same=False)
    p = plan(model.store, result, curve, start, goal)
    if cf.grashof(-lengths[3], *lengths[:3]) == "grashof":
        assert p.verdict == "no-path" and p.points.size == 0
        assert p.components[0] and p.components[1] and not (p.components[0] & p.components[1])
        return
    # the change point: the only way from one circuit to the other
    _check_path(p, start, goal, lengths)
    (cp,) = cf.four_bar_all_collinear(lengths)
    assert p.singular and all(np.max(np.abs(cf.wrap(p.points[i] - cp))) < 1e-6 for i in p.singular)
    q = plan(model.store, result, curve, start, goal, avoid_singular=True)
    assert q.verdict == "undecided" and "not proved" in q.reason


def test_cli_plan(capsys, tmp_path):
    from cuik.__main__ import main

    path = str(MODELS / "linkages/four-bar-curve.toml")
    assert main(["plan", path, "--from", "O2=0.5,B=1", "--to", "O2=2.5,B=-1", "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "no-path" and doc["path"] == []
    assert main(["plan", path, "--from", "O2=0.5,B=1", "--to", "O2=2.5,B=1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    lengths = cf.four_bar_lengths(4.0, 1.5, 3.5, 3.0)
    assert doc["verdict"] == "path" and doc["max_loop_residual"] <= 1e-9
    assert all(cf.four_bar_residual(np.array(x), lengths) <= 1e-9 for x in doc["path"])
    assert abs(math.remainder(doc["path"][0][0] - 0.5, 2 * math.pi)) < 1e-12
    assert abs(math.remainder(doc["path"][-1][0] - 2.5, 2 * math.pi)) < 1e-12
    # bad input: one line, exit 2, naming the flag
    for argv, flag in ([["--from", "O2=0.5", "--to", "O2=1"], "--from"],       # two configurations: ambiguous
                       [["--from", "Q=0.5", "--to", "O2=1"], "--from"],
                       [["--from", "O2=0.5,B=1", "--to", "O2=x"], "--to"],
                       [["--from", "O2=0.5,B=1", "--to", "O2=1,B=1", "--animate", str(tmp_path / "a.avi")],
                        "--animate"]):
        assert main(["plan", path, *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err and "Traceback" not in err
    assert main(["plan", str(MODELS / "linkages/four-bar.toml"), "--from", "A=1", "--to", "A=2"]) == 2
    assert "four-bar.toml" in capsys.readouterr().err


def test_joint_limits_cut_a_circuit_as_the_closed_form_says():
    # the crank-rocker with O2 in [-3, 3] and O4 in [-1.4, 1.4]: each circuit, a graph over the
    # crank O2, loses the ends of O2 and the middle where the rocker passes 1.4 in magnitude, so
    # it falls into two arcs (counted on the closed form, O2 every 0.005). Two configurations on
    # one arc: a path inside the limits; on two arcs: no path, proved
    from mechanisms.plan import limited_store

    lengths = cf.four_bar_lengths(4.0, 1.5, 3.5, 3.0)
    model = load_model(MODELS / "linkages/four-bar-curve.toml")
    limits = {0: (-3.0, 3.0), 3: (-1.4, 1.4)}
    store = limited_store(model.store, limits)
    result = solve(store, **model.solve_options)
    curve = trace(store, result)
    rng = np.random.default_rng(4)
    for sign in (1, -1):
        circuit = []
        for o2 in np.arange(-3.0, 3.0, 0.005):
            circuit += [q for q in cf.four_bar_given(0, float(o2), lengths) if np.sign(math.sin(q[2])) == sign]
        circuit = np.array(circuit)
        ok = np.abs(circuit[:, 3]) <= 1.4
        runs = np.cumsum(np.concatenate([[ok[0]], ok[1:] & ~ok[:-1]])) * ok     # 1, 2, ... per arc; 0 outside
        assert runs.max() == 2
        arcs = [circuit[runs == r] for r in (1, 2)]
        for same in (True, False):
            other = arcs[0] if same else arcs[1]
            a = arcs[0][rng.integers(5, len(arcs[0]) - 5)]
            b = other[rng.integers(5, len(other) - 5)]
            p = plan(store, result, curve, a, b)
            if not same:
                assert p.verdict == "no-path"
                continue
            _check_path(p, a, b, lengths)
            for j, (lo, hi) in limits.items():
                assert np.all((p.points[:, j] >= lo - 1e-9) & (p.points[:, j] <= hi + 1e-9))
