"""The linkage models solve to their independently known assembly modes."""

import math

import numpy as np
import pytest

from tests.helpers import mechanism_reference as ref
from tests.helpers.mechanisms import check_modes, midpoint, solved

B = 0.8824
RPR_BASE = [(0.0, 0.0), (15.91, 0.0), (0.0, 10.0)]
RPR_PLATFORM = [(0.0, 0.0), (17.04, 0.0), (20.84 * math.cos(B), 20.84 * math.sin(B))]
RPR_RHO = [14.98, 15.38, 12.0]


def test_four_bar_two_modes():
    model, mech, result = solved("linkages/four-bar.toml")
    assert model.store.names == ["A", "B", "O4"]
    modes = ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0)
    assert len(modes) == 2
    check_modes(mech, result, modes)
    assert all(c.certified for c in result.solutions)


def test_four_bar_reference_closes_the_compiled_loop():
    """The closed-form modes, put into the compiled equations, close them (compilation check)."""
    model, mech, _ = solved("linkages/four-bar.toml", max_boxes=1)
    for q in ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0):
        assert mech.loop_residual(q) < 1e-12
        subs = dict(zip(model.store.symbols, q))
        for eq in model.store.equations:
            assert abs(float(eq.expr.subs(subs))) < 1e-12


def test_slider_crank_two_modes():
    model, mech, result = solved("linkages/slider-crank.toml")
    assert model.store.names == ["A", "B", "S"]
    modes = ref.slider_crank(0.9, 1.0, 3.0, 0.5)
    check_modes(mech, result, modes)
    # the slider displacement is a length, not an angle: both roots x = r cos θ ± √…
    xs = sorted(float(midpoint(c)[2]) for c in result.solutions)
    disc = math.sqrt(9.0 - (0.5 - math.sin(0.9)) ** 2)
    assert xs == pytest.approx(sorted([math.cos(0.9) - disc, math.cos(0.9) + disc]), abs=1e-9)


def test_3rpr_six_modes():
    poses = ref.rpr3_modes(RPR_BASE, RPR_PLATFORM, RPR_RHO, starts=60)
    assert len(poses) == 6  # the known count, recounted by a dense Newton scan
    modes = [ref.rpr3_joint_angles(t, psi, RPR_BASE, RPR_PLATFORM, RPR_RHO) for t, psi in poses]
    model, mech, result = solved("linkages/3rpr.toml", epsilon=1e-6)
    assert model.store.names == ["A1", "B1", "A2", "B2", "A3", "B3"]
    check_modes(mech, result, modes)


def test_watt_six_bar_four_modes():
    modes = ref.watt(0.7)
    assert len(modes) == 4
    model, mech, result = solved("linkages/watt-six-bar.toml")
    assert model.store.names == ["A", "B", "O4", "C", "D", "O6"]
    check_modes(mech, result, modes)


def test_four_bar_curve_covers_the_configurations():
    model, mech, result = solved("linkages/four-bar-curve.toml")
    assert model.solve_options["epsilon"] == 0.05
    assert mech.dof == 1
    boxes = [m for c in result.solutions for m in c.members]
    assert boxes
    lo = np.array([b[0] for b in boxes])
    hi = np.array([b[1] for b in boxes])
    # every configuration of the curve, from the closed form, lies in some box
    for t2 in np.linspace(-math.pi + 1e-3, math.pi - 1e-3, 41):
        for q in ref.four_bar(t2, 1.5, 3.5, 3.0, 4.0):
            point = np.array([ref.wrap(t2), *q])
            assert np.any(np.all((lo <= point + 1e-9) & (point - 1e-9 <= hi), axis=1)), point
    # and every box is near the curve: its midpoint nearly closes the loop
    worst = max(mech.loop_residual((a + b) / 2) for a, b in boxes)
    assert worst < 0.5
    # a Grashof crank-rocker's configuration curve has two closed branches (one per
    # assembly mode, each a loop on the torus of angles): two clusters, modulo 2π
    assert len(result.solutions) == 2
    for t2 in (-2.0, 0.5, 2.5):
        q_up, q_down = ref.four_bar(t2, 1.5, 3.5, 3.0, 4.0)
        holders = [k for k, c in enumerate(result.solutions)
                   for p in ([t2, *q_up], [t2, *q_down])
                   if any(np.all((lo_ <= np.array(p) + 1e-9) & (np.array(p) - 1e-9 <= hi_))
                          for lo_, hi_ in c.members)]
        assert sorted(holders) == [0, 1]  # the two modes of one crank angle: one in each branch
