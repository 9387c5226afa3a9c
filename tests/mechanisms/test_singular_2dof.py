"""``cuik singular`` beyond one degree of freedom (issue 22, items 2-3): the five-bar's output
(type II) singularities for its inputs ``O1, O5``, against its closed form
(:mod:`tests.helpers.five_bar`, no cuik).

The closed form's singular set: the distal links collinear, stretched (``d = |P_B -
P_A| = 5``, the distal joint at the midpoint) or folded (``P_A = P_B``, a circle of
configurations at ``O1 = O5 = ±acos(3/4)``). Asserted:

- in the square ``[2.0, 2.2]²`` of the inputs (which ``d = 5`` crosses): every sampled
  closed-form singular configuration lies in a reported singular box, none in a box
  proved regular, and every singular box's point is singular (its ``d`` is 5, it closes
  the loop); at closed-form configurations sampled inside each box proved regular the
  model's minor ``det J_{-O1,O5}`` has the box's sign, away from 0, and one sign per
  assembly mode (the minor is a multiple of the sine of the distal joint angle);
- in ``[1.2, 1.6]²`` (``0 < d < 5`` throughout) there is none, proved, and every box is
  regular; the loop singularities (all five joints collinear: impossible with ``P_A``
  off the ground line) are proved absent;
- the CLI (``--inputs O1,O5 --limits ... --json --plot``), and its bad input;
- (slow) over the whole torus of the inputs: every sampled stretched and folded
  singular configuration in a box of the singular set.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from cuik import SolverOptions
from cuik.app.loading import load_model
from mechanisms.singular import jacobian, singular, singular_points
from tests.helpers import five_bar as fb

FIVE_BAR, REGION_A, REGION_B = fb.FIVE_BAR, fb.REGION_A, fb.REGION_B


def _in(x, lo, hi, tol=0.0):
    y = lo + np.mod(np.asarray(x) - lo + tol, 2 * math.pi) - tol
    return bool(np.all(lo - tol <= y) and np.all(y <= hi + tol))


@pytest.fixture(scope="module")
def model():
    return load_model(FIVE_BAR)


@pytest.fixture(scope="module")
def minor(model):
    store = model.store.as_sympy()
    return sp.lambdify(store.symbols, jacobian(model.store)[:, [1, 2, 3]].det(), "math")


@pytest.fixture(scope="module")
def region_b(model):
    return singular(model.store, "output", (0, 4), SolverOptions(), initial=fb.limits(model.store, REGION_B))


def _curve_samples(region, count=80):
    """Closed-form stretched configurations with both inputs in the square."""
    out = []
    for o1 in np.linspace(*region, count):
        o5 = fb.stretched(float(o1), *region)
        if o5 is not None:
            out.append(fb.stretched_configuration(float(o1), o5))
    return out


def test_every_singular_configuration_is_in_a_singular_box(region_b):
    s = region_b
    assert s.complete and s.kind == "output" and s.drive == ["O1", "O5"]
    samples = _curve_samples(REGION_B)
    assert len(samples) > 40
    rlo, rhi = np.array([r.lo for r in s.regular]), np.array([r.hi for r in s.regular])
    for x in samples:
        assert fb.residual(x) <= 1e-12
        assert any(_in(x, p.lo, p.hi, 1e-10) for p in s.points)
        # a box proved regular holds no singular configuration (even on its border)
        y = rlo + np.mod(x[None] - rlo - 1e-9, 2 * math.pi) + 1e-9
        assert not np.any(np.all((rlo + 1e-9 <= y) & (y <= rhi - 1e-9), axis=1))
    assert any(p.certified for p in s.points)
    for p in s.points:
        assert fb.residual(p.point) <= 1e-9
        assert abs(fb.distance(p.point[0], p.point[4]) - 5.0) < 1e-6


def test_boxes_off_the_set_have_the_minor_of_their_sign(region_b, minor):
    s = region_b
    assert sum(r.sign > 0 for r in s.regular) > 50 and sum(r.sign < 0 for r in s.regular) > 50
    rng = np.random.default_rng(5)
    relation, checked = set(), 0
    for r in s.regular:
        for o1, o5 in zip(rng.uniform(r.lo[0], r.hi[0], 12), rng.uniform(r.lo[4], r.hi[4], 12)):
            for mode in (1, -1):
                x = fb.configuration(float(o1), float(o5), mode)
                if x is None or not _in(x, r.lo, r.hi):
                    continue
                value = minor(*x)
                assert np.sign(value) == r.sign and abs(value) > 1e-9
                relation.add(int(np.sign(value)) * fb.mode(x))
                checked += 1
    assert checked > 300 and len(relation) == 1


def test_clean_region_has_none_proved(model, minor):
    limits = fb.limits(model.store, REGION_A)
    t = np.linspace(*REGION_A, 401)
    d = fb.distance(*np.meshgrid(t, t))
    assert d.min() - 2 * (t[1] - t[0]) > 0 and d.max() + 2 * (t[1] - t[0]) < 5     # 0 < d < 5 (Lipschitz 4)
    s = singular(model.store, "output", (0, 4), SolverOptions(), initial=limits)
    assert s.complete and s.status == "infeasible" and not s.points
    assert s.regular and not s.undecided and all(r.sign in (1, -1) for r in s.regular)
    rng = np.random.default_rng(2)
    for r in s.regular[::5]:
        for o1, o5 in zip(rng.uniform(r.lo[0], r.hi[0], 3), rng.uniform(r.lo[4], r.hi[4], 3)):
            for mode in (1, -1):
                x = fb.configuration(float(o1), float(o5), mode)
                if x is not None and _in(x, r.lo, r.hi):
                    assert np.sign(minor(*x)) == r.sign
    # loop singularities: the five joints on one line; P_A = 2 (cos O1, sin O1) is off the ground
    # line for O1 in [2.0, 2.2], so there is none, and the solve proves it
    assert 2 * math.sin(REGION_B[1]) > 0 and 2 * math.sin(REGION_B[0]) > 0
    points, result = singular_points(model.store, "loop", None, SolverOptions(),
                                     initial=fb.limits(model.store, REGION_B))
    assert result.status.value == "infeasible" and not points


def test_cli_singular_five_bar(capsys, tmp_path, model, region_b):
    from cuik.__main__ import main
    from mechanisms.singular_cli import curve_table

    path = str(FIVE_BAR)
    plot = tmp_path / "five-bar-singular.png"
    assert main(["singular", path, "--inputs", "O1,O5", "--limits", "O1=2.06:2.14,O5=2.06:2.14", "--json",
                 "--plot", str(plot)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["kind"] == "output" and doc["drive"] == ["O1", "O5"] and doc["complete"]
    assert doc["singular"] and doc["regular"] and doc["stats"]["dof"] == 2
    samples = _curve_samples((2.06, 2.14), 20)
    assert len(samples) > 10
    for x in samples:
        assert any(all(lo - 1e-10 <= v <= hi + 1e-10 for v, (lo, hi) in zip(x, e["box"])) for e in doc["singular"])
    assert plot.stat().st_size > 10_000
    table = curve_table(model, region_b)
    assert "2 degrees of freedom" in table and "det > 0 on" in table and "certified (one sheet each)" in table
    for argv, flag in ((["--inputs", "O1"], "--inputs"), (["--inputs", "O1,O1"], "--inputs"),
                       (["--outputs", "A,Q"], "--outputs"), (["--limits", "O1=2:1"], "--limits")):
        assert main(["singular", path, *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and flag in err and "Traceback" not in err


@pytest.mark.slow
def test_whole_singular_set_of_the_five_bar(model):
    # the whole torus of the inputs (about 3 minutes): the stretched curve and both folded circles
    points, result = singular_points(model.store, "output", (0, 4), SolverOptions())
    assert result.status.value == "solved"
    lo = np.array([p.lo for p in points])
    hi = np.array([p.hi for p in points])
    samples = fb.folded_configurations(60)
    for o1 in np.linspace(-math.pi, math.pi, 240, endpoint=False):
        for a, b in ((-math.pi, 0.0), (0.0, math.pi)):
            o5 = fb.stretched(float(o1), a, b)
            if o5 is not None:
                samples.append(fb.stretched_configuration(float(o1), o5))
    assert len(samples) > 300
    for x in samples:
        y = lo + np.mod(x[None] - lo + 1e-10, 2 * math.pi) - 1e-10
        assert np.any(np.all((lo - 1e-10 <= y) & (y <= hi + 1e-10), axis=1))
