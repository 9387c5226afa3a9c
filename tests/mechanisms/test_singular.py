"""``cuik singular`` (issue 22, item 2) against independent truth.

- Four-bars: the loop singularities are the closed form's change points (the four
  joints collinear, :func:`tests.helpers.closed_forms.four_bar_all_collinear`): one
  for the change-point four-bar, none (proved) for the Grashof and non-Grashof
  ones; the input singularities for an output joint are its closed-form turning
  points, each in a certified box; and on every certified box off the set, the
  closed-form configurations in it have a minor of the box's sign, far from 0.
- The 3-RPR: every certified pose cell has, at sampled poses, a non-singular joint
  Jacobian (the 6 × 6 loop Jacobian in the six revolute angles, computed by sympy
  from a copy of the shipped model with its legs free), of one sign per sign of
  ``det A``; the shipped design is cuspidal (a slow test: a certified path between
  two assembly modes, ``det A`` of one sign and the legs in range all along it).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from cuik import SolverOptions
from cuik.app.loading import load_model
from mechanisms.singular import jacobian, singular
from tests.helpers import closed_forms as cf
from tests.helpers.paths import MODELS

FOUR_BARS = {
    "four-bar-curve": (4.0, 1.5, 3.5, 3.0),
    "four-bar-double-crank": (1.5, 4.0, 3.5, 3.0),
    "four-bar-double-rocker": (4.0, 3.5, 1.5, 3.0),
    "four-bar-triple-rocker": (4.0, 3.0, 3.0, 3.5),
    "four-bar-change-point": (4.0, 3.0, 1.5, 2.5),
}


def _load(name):
    model = load_model(MODELS / "linkages" / f"{name}.toml")
    return model, SolverOptions(**model.solve_options)


def _in(lo, hi, q, tol=0.0) -> bool:
    q = lo + np.mod(np.asarray(q) - lo + tol, 2 * math.pi) - tol
    return bool(np.all(lo - tol <= q) and np.all(q <= hi + tol))


@pytest.mark.parametrize("name", sorted(FOUR_BARS))
def test_loop_singularities_are_the_change_points(name):
    model, opts = _load(name)
    s = singular(model.store, "loop", options=opts)
    truth = cf.four_bar_all_collinear(cf.four_bar_lengths(*FOUR_BARS[name]))
    assert s.complete
    assert len(truth) == (1 if name == "four-bar-change-point" else 0)
    # every closed-form change point in a box, every box at one (its float point within 1e-6)
    for q in truth:
        assert any(_in(p.lo, p.hi, q, 1e-12) for p in s.points)
    assert len(s.points) == len(truth)
    for p in s.points:
        assert p.loop and min(float(np.max(np.abs(cf.wrap(p.point - q)))) for q in truth) < 1e-6
        assert float(np.max(p.hi - p.lo)) < 1e-5
    if not truth:
        assert s.status == "infeasible"     # the singular system has no solution: a proof
    # the loop kind's boxes off the set are the cover's certified manifold boxes
    assert s.regular and all(r.sign == 0 for r in s.regular)


def test_input_singularities_are_the_turning_points_and_the_boxes_off_them_are_regular():
    name = "four-bar-curve"
    model, opts = _load(name)
    lengths = cf.four_bar_lengths(*FOUR_BARS[name])
    s = singular(model.store, "input", drive=3, options=opts)      # the rocker O4 as the output
    truth = cf.four_bar_turning(3, lengths)
    assert s.complete and len(truth) == 4 and len(s.points) == 4
    for q in truth:
        assert sum(_in(p.lo, p.hi, q, 1e-12) and p.certified for p in s.points) == 1
    # the minor det J_{-O4} at closed-form configurations inside each certified box
    J = jacobian(model.store)
    minor = sp.lambdify(model.store.symbols, J[:, [0, 1, 2]].det(), "math")
    rng = np.random.default_rng(3)
    checked = 0
    for r in s.regular:
        (k,) = r.parameters
        for v in rng.uniform(r.lo[k], r.hi[k], 3):
            for q in cf.four_bar_given(k, float(v), lengths):
                if _in(r.lo, r.hi, q):
                    value = minor(*q)
                    assert np.sign(value) == r.sign and abs(value) > 1e-9
                    checked += 1
    assert checked > 100


def test_cli_singular_json_and_bad_input(capsys):
    from cuik.__main__ import main

    path = str(MODELS / "linkages/four-bar-change-point.toml")
    assert main(["singular", path, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["kind"] == "loop" and doc["complete"] and len(doc["singular"]) == 1
    assert np.allclose(cf.wrap(np.array(doc["singular"][0]["point"]) - [0.0, math.pi, math.pi, 0.0]), 0, atol=1e-6)
    assert main(["singular", path, "--inputs", "X"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--inputs" in err and "O2, A, B, O4" in err
    assert main(["singular", str(MODELS / "linkages/four-bar.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "four-bar.toml" in err
    assert main(["singular", str(MODELS / "linkages/3rpr.toml"), "--legs", "5,1"]) == 2
    assert "--legs" in capsys.readouterr().err


# -- the 3-RPR -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def free_legs(tmp_path_factory):
    """The shipped 3-RPR with its three legs free over [1, 40]: 9 unknowns, 6 loop equations."""
    text = (MODELS / "linkages/3rpr.toml").read_text()
    for rho in ("14.98", "15.38", "12.0"):
        text = text.replace(f"offset = {rho}\n", "range = [1.0, 40.0]\n")
    path = tmp_path_factory.mktemp("legs") / "3rpr-legs.toml"
    path.write_text(text)
    return path


def test_3rpr_certified_cells_have_a_regular_joint_jacobian(free_legs):
    from mechanisms.parallel import PlanarParallel, classify

    par = PlanarParallel.from_file(free_legs)
    model = load_model(free_legs)
    store = model.store
    angles = [j for j, nm in enumerate(store.names) if not nm.startswith("P")]
    J = sp.lambdify(store.symbols, jacobian(store)[:, angles].tolist(), "math")
    f = sp.lambdify(store.symbols, [e.expr for e in store.primary_equations()], "math")
    grid = classify(par, (24, 24, 24), refine=(2,))
    assert grid.stats["certified_positive"] > 100 and grid.stats["certified_negative"] > 100
    rng = np.random.default_rng(5)
    ratio_signs = set()
    for sgn in (1, -1):
        cells = np.argwhere((grid.sign == sgn) & (grid.inside > 0))
        for c in cells[rng.choice(len(cells), 150, replace=False)]:
            lo, hi = grid.cell_box(tuple(c))
            for q in rng.uniform(lo, hi, (2, 3)):
                x = par.joints(q, store.names)
                assert np.max(np.abs(f(*x))) < 1e-9      # the joint configuration closes
                assert all(1.0 <= r <= 40.0 for r in par.lengths(q))
                d = np.linalg.det(np.array(J(*x), dtype=float))
                scale = float(np.prod(par.lengths(q)))
                assert abs(d) > 1e-9 * scale
                ratio_signs.add(int(np.sign(d)) * sgn)
    assert len(ratio_signs) == 1        # det J_θ and det A have one sign relation on every cell


def test_3rpr_singular_cells_hold_the_concurrent_legs():
    # the closed form of the singular set: det A = 0 where the three leg lines meet in one point.
    # Take poses on the segment between two certified cells of opposite signs: det A changes
    # sign, and the pose where it vanishes lies in an undecided cell, never a certified one
    from mechanisms.parallel import PlanarParallel, classify

    par = PlanarParallel.from_file(MODELS / "linkages/3rpr.toml")
    for leg in par.legs:
        leg.lo, leg.hi = 1.0, 40.0
    grid = classify(par, (24, 24, 24), refine=(2,))
    rng = np.random.default_rng(11)
    pos = np.argwhere((grid.sign > 0) & (grid.inside > 0))
    neg = np.argwhere((grid.sign < 0) & (grid.inside > 0))
    found = 0
    for _ in range(40):
        a = grid.centre(tuple(pos[rng.integers(len(pos))]))
        b = grid.centre(tuple(neg[rng.integers(len(neg))]))
        lo_t, hi_t = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo_t + hi_t)
            if par.det(a + mid * (b - a)) > 0:
                lo_t = mid
            else:
                hi_t = mid
        q = a + lo_t * (b - a)
        # at q the three leg lines are concurrent (or parallel): the lines' pairwise meets coincide
        d = par.leg_vectors(q)
        pts = [np.asarray(leg.a) for leg in par.legs]
        p01 = _meet(pts[0], d[0], pts[1], d[1])
        p02 = _meet(pts[0], d[0], pts[2], d[2])
        if p01 is not None and p02 is not None and np.linalg.norm(p01) < 1e4:
            assert np.linalg.norm(p01 - p02) < 1e-6 * (1 + np.linalg.norm(p01))
        cells = grid.cells_of(q)
        assert all(grid.sign[c] == 0 or grid.inside[c] < 0 for c in cells)
        found += 1
    assert found == 40


def _meet(p, u, q, v):
    m = np.array([u, -v]).T
    if abs(np.linalg.det(m)) < 1e-12:
        return None
    t = np.linalg.solve(m, q - p)
    return p + t[0] * u


@pytest.mark.slow
def test_3rpr_shipped_design_is_cuspidal(tmp_path):
    # Innocenti and Parenti-Castelli's design: modes 2 and 3 (det A > 0) are joined by a
    # certified path; along it det A keeps its sign and every leg stays in [1, 40]
    from mechanisms.parallel import PlanarParallel, densify
    from mechanisms.singular_cli import analyse_parallel

    model = load_model(MODELS / "linkages/3rpr.toml")
    par = PlanarParallel.from_file(MODELS / "linkages/3rpr.toml")
    info = analyse_parallel(model, par, (1.0, 40.0), 48)
    assert len(info["modes"]) == 6
    paths = [(a, b, cn) for a, b, cn in info["links"] if cn.verdict == "path"]
    assert paths
    for _, _, cn in paths:
        pts = densify(cn.path, 0.01)
        dets = par.det(pts)
        assert np.all(np.sign(dets) == cn.sign)
        rho = par.lengths(pts)
        assert np.all((rho >= 1.0) & (rho <= 40.0))
        assert np.allclose(par.lengths(pts[0]), [14.98, 15.38, 12.0]) and np.allclose(par.lengths(pts[-1]),
                                                                                  [14.98, 15.38, 12.0])
    # the assembly-mode change as an animation: every pose drawn in a certified cell of the
    # path's sign, the legs drawn at their lengths, one GIF frame per pose
    from PIL import Image

    from mechanisms.singular_cli import animate_change

    a, b, cn = paths[0]
    poses = animate_change(par, a, b, cn, tmp_path / "change.gif")
    assert Image.open(tmp_path / "change.gif").n_frames == len(poses) >= 10
    grid = info["grid"]
    for q in poses:
        assert any(grid.sign[c] == cn.sign and grid.inside[c] > 0 for c in grid.cells_of(q))
        drawn = par.drawn(q)
        legs = drawn["__segments__"].reshape(3, 2, 2)
        assert np.allclose(np.linalg.norm(legs[:, 1] - legs[:, 0], axis=1), par.lengths(q), atol=1e-12)


def test_3rpr_workspace_of_a_platform_point():
    # the constant-orientation workspace of the platform point (8, 5): inside cells have every
    # leg in [1, 40] at sampled positions, outside cells none, and the closed-form boundary (a
    # leg at 40 or 1, the others strictly inside) lies in boundary cells only
    from mechanisms.parallel import PlanarParallel, slice_boxes

    par = PlanarParallel.from_file(MODELS / "linkages/3rpr.toml")
    for leg in par.legs:
        leg.lo, leg.hi = 1.0, 40.0
    phi, point = 0.4, np.array([8.0, 5.0])
    bounds, sign, inside = slice_boxes(par, phi, (60, 60), point=point)
    step = (bounds[:, 1] - bounds[:, 0]) / 60
    R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])

    def lengths(c):
        return par.lengths(np.array([*(c - R @ point), phi]))

    rng = np.random.default_rng(9)
    for verdict in (1, -1):
        cells = np.argwhere(inside == verdict)
        assert len(cells) > 50
        for i, j in cells[rng.choice(len(cells), 50, replace=False)]:
            for c in bounds[:, 0] + (np.array([i, j]) + rng.uniform(0, 1, (3, 2))) * step:
                ok = np.all((lengths(c) >= 1.0) & (lengths(c) <= 40.0))
                assert ok == (verdict == 1)
    hits = 0
    for leg in par.legs:
        for rho in (1.0, 40.0):
            for t in np.linspace(0, 2 * math.pi, 90, endpoint=False):
                # the point's position c with |c - R·point + R·b - a| = rho for this leg
                c = leg.a + rho * np.array([math.cos(t), math.sin(t)]) + R @ point - R @ leg.b
                others = [r for other, r in zip(par.legs, lengths(c)) if other is not leg]
                if not all(1.0 + 1e-6 < r < 40.0 - 1e-6 for r in others):
                    continue
                k = np.floor((c - bounds[:, 0]) / step).astype(int)
                if np.all((k >= 0) & (k < 60)):
                    assert inside[k[0], k[1]] == 0
                    hits += 1
    assert hits > 20
