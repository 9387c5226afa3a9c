"""The solver on systems whose solutions are known in closed form or published."""

import functools
import math

import numpy as np
import pytest

from cuik import Status, solve
from cuik.app.exit_codes import exit_code
from cuik.app.loading import load_model
from cuik.core import expr as ex
from tests.helpers import MODELS


def _solve(name, **kw):
    model = load_model(MODELS / "equations" / name)
    opts = {**model.solve_options, **kw}
    return model, solve(model.store, **opts)


def _assert_one_cluster_per_root(result, roots, names):
    """Exactly one cluster per true root, each containing it."""
    assert len(result.solutions) == len(roots)
    for root in roots:
        point = [root[n] for n in names]
        holders = [c for c in result.solutions if c.contains(point)]
        assert len(holders) == 1, f"root {root} in {len(holders)} clusters"


def test_circle_meets_parabola_closed_form():
    model, result = _solve("circle-parabola.toml")
    x2 = (1 + math.sqrt(13)) / 2
    roots = [{"x": s * math.sqrt(x2), "y": x2 - 1} for s in (-1, 1)]
    _assert_one_cluster_per_root(result, roots, result.variables)
    assert all(c.certified for c in result.solutions)
    assert result.status is Status.SOLVED


def test_signs4_has_eight_closed_form_roots():
    model, result = _solve("signs4.toml")
    roots = [{"x": a, "y": b, "z": c, "w": a * b * c}
             for a in (-1, 1) for b in (-2, 2) for c in (-3, 3)]
    _assert_one_cluster_per_root(result, roots, result.variables)
    assert all(c.certified for c in result.solutions)


def test_trig_grid_closed_form():
    model, result = _solve("trig-grid.toml")
    pi = math.pi
    roots = [{"x": pi / 6, "y": pi / 3}, {"x": pi / 6, "y": 4 * pi / 3},
             {"x": 5 * pi / 6, "y": 2 * pi / 3}, {"x": 5 * pi / 6, "y": 5 * pi / 3}]
    _assert_one_cluster_per_root(result, roots, result.variables)
    assert all(c.certified for c in result.solutions)


@functools.lru_cache(maxsize=None)
def _three_rpr_roots():
    """The 3-RPR direct kinematics solved independently of the solver.

    For a fixed phi, subtracting the first leg equation from the other two leaves
    two equations linear in (x, y); the first equation's residual along phi then
    changes sign at every assembly mode. A fine scan and bisection find them.
    """
    l2, l3, beta = 17.04, 20.84, 0.8824
    r1, r2, r3 = 14.98, 15.38, 12.0
    a2, a3 = np.array([15.91, 0.0]), np.array([0.0, 10.0])

    def xy(phi):
        u = a2 - l2 * np.array([math.cos(phi), math.sin(phi)])          # B1 = P, P - u has length r2
        v = a3 - l3 * np.array([math.cos(phi + beta), math.sin(phi + beta)])
        # |P|^2 - 2 P.u + |u|^2 = r2^2 and |P|^2 = r1^2  =>  2 P.u = r1^2 + |u|^2 - r2^2
        A = 2 * np.array([u, v])
        b = np.array([r1 ** 2 + u @ u - r2 ** 2, r1 ** 2 + v @ v - r3 ** 2])
        return np.linalg.solve(A, b)

    def g(phi):
        p = xy(phi)
        return p @ p - r1 ** 2

    grid = np.linspace(-math.pi, math.pi, 200001)
    vals = np.array([g(p) for p in grid])
    roots = []
    for k in np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]:
        a, b = grid[k], grid[k + 1]
        for _ in range(60):
            m = 0.5 * (a + b)
            if np.sign(g(m)) == np.sign(g(a)):
                a = m
            else:
                b = m
        phi = 0.5 * (a + b)
        x, y = xy(phi)
        roots.append({"x": x, "y": y, "phi": phi})
    return roots


def test_three_rpr_six_assembly_modes():
    roots = _three_rpr_roots()
    assert len(roots) == 6  # the published count, found independently
    model, result = _solve("3rpr.toml")
    # the independent roots are accurate to ~1e-9, wider than the solver's boxes
    assert len(result.solutions) == 6
    for root in roots:
        point = np.array([root[n] for n in result.variables])
        dist = [np.max(np.maximum(c.lo - point, point - c.hi)) for c in result.solutions]
        assert min(dist) < 1e-7
    assert all(c.certified for c in result.solutions)


def test_cyclohexane_sixteen_published():
    model, result = _solve("cyclohexane.toml")
    assert len(result.solutions) == 16
    assert all(c.certified for c in result.solutions)
    # each cluster's midpoint satisfies the equations
    for c in result.solutions:
        x, y, z = 0.5 * (c.lo + c.hi)
        assert abs(y**2 * (1 + z**2) + z * (z - 24 * y) + 13) < 1e-6


def test_kin1_sixteen_published():
    model, result = _solve("kin1.toml")
    assert len(result.solutions) == 16
    assert all(c.certified for c in result.solutions)
    f = ex.lambdify(model.store.symbols, [e.expr for e in model.store.equations])
    for c in result.solutions:
        assert max(abs(v) for v in f(*(0.5 * (c.lo + c.hi)))) < 1e-9


def test_circle_curve_is_one_cluster_on_the_curve():
    model, result = _solve("circle-curve.toml")
    assert len(result.solutions) == 1
    cluster = result.solutions[0]
    # the boxes are certified manifold boxes (cuik.core.manifold), wide, not ε-boxes
    assert cluster.boxes == len(result.manifold) > 5 and not result.unknown and not result.boundary
    assert not cluster.certified
    for lo, hi in cluster.members:
        # the box meets the circle: min r^2 <= 1 <= max r^2 over the box
        lo2 = sum(0.0 if a <= 0 <= b else min(a * a, b * b) for a, b in zip(lo, hi))
        hi2 = sum(max(a * a, b * b) for a, b in zip(lo, hi))
        assert lo2 <= 1.0 <= hi2
    # points of the circle are covered
    for t in np.linspace(0, 2 * np.pi, 37):
        p = np.array([np.cos(t), np.sin(t)])
        assert any(np.all(lo <= p) and np.all(p <= hi) for lo, hi in cluster.members)


def test_two_circles_apart_is_infeasible():
    model, result = _solve("two-circles-apart.toml")
    assert result.status is Status.INFEASIBLE
    assert result.solutions == [] and result.unfinished == []
    assert exit_code(result.status) == 1


def test_without_bisection_one_box_holding_every_root():
    model, result = _solve("3rpr.toml", bisect=False)
    assert len(result.solutions) == 1
    box = result.solutions[0]
    for root in _three_rpr_roots():
        assert box.contains([root[n] for n in result.variables])


def test_limits_report_unfinished_and_lose_nothing():
    roots = _three_rpr_roots()
    model, result = _solve("3rpr.toml", max_boxes=5)
    assert result.status is Status.BOX_LIMIT and result.unfinished
    boxes = [(c.lo, c.hi) for c in result.solutions] + result.unfinished
    for root in roots:
        p = np.array([root[n] for n in result.variables])
        assert any(np.all(lo - 1e-7 <= p) and np.all(p <= hi + 1e-7) for lo, hi in boxes)


@pytest.mark.parametrize("options", [dict(shave_slices=0), dict(shave_method="3bcid", shave_slices=10),
                                     dict(shave_method="acid", shave_slices=10), dict(newton_method="krawczyk"),
                                     dict(lp=True)])
def test_published_counts_by_every_strategy(options):
    # the compiled depth-first loop, each shaving method, and the X-Taylor LP in the
    # Python stage: 16 and 6
    for name, count in (("cyclohexane.toml", 16), ("3rpr.toml", 6)):
        model, result = _solve(name, **options)
        assert len(result.solutions) == count and all(c.certified for c in result.solutions), name


def test_published_counts_by_the_reference_loop():
    # the naive numpy loop (tests/helpers/reference_search.py): 16 and 6 groups, each certified
    from tests.helpers.reference_search import reference_solve

    for name, count in (("cyclohexane.toml", 16), ("3rpr.toml", 6)):
        model = load_model(MODELS / "equations" / name)
        reference = reference_solve(model.store, epsilon=1e-8)
        groups = reference.groups()
        assert reference.complete and len(groups) == count, name
        assert all(all(reference.certified[i] for i in g) for g in groups), name
