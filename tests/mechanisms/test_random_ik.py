"""Inverse kinematics never seen: the planar 3R arm of planar3r.urdf at random targets.

A target made by forward kinematics of random joint values is reachable; the
closed form gives its two solutions (elbow up and down), away from the straight
elbow where they merge.
"""

import math
import shutil

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cuik import solve
from cuik.app.loading import load_model
from tests.helpers import mechanism_reference as ref
from tests.helpers.mechanisms import MODELS

angles = st.floats(-2.8, 2.8).map(lambda v: round(v, 3))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                HealthCheck.function_scoped_fixture])
@given(q1=angles, q2=angles, q3=angles)
def test_random_targets_two_solutions(tmp_path, q1, q2, q3):
    assume(abs(math.sin(q2)) > 0.05)  # away from the straight (singular) elbow
    l1, l2, l3 = 1.0, 0.8, 0.5
    x = l1 * math.cos(q1) + l2 * math.cos(q1 + q2) + l3 * math.cos(q1 + q2 + q3)
    y = l1 * math.sin(q1) + l2 * math.sin(q1 + q2) + l3 * math.sin(q1 + q2 + q3)
    phi = math.remainder(q1 + q2 + q3, 2 * math.pi)
    shutil.copy(MODELS / "robots" / "planar3r.urdf", tmp_path / "planar3r.urdf")
    path = tmp_path / "ik.toml"
    path.write_text(f'kind = "urdf"\nname = "random-ik"\nurdf = "planar3r.urdf"\n\n'
                    f'[[closures]]\ntype = "pose"\nlink = "tool"\nbase = "base_link"\n'
                    f'xyz = [{x!r}, {y!r}, 0.0]\nrpy = [0.0, 0.0, {phi!r}]\n')
    model = load_model(path)
    result = solve(model.store, **model.solve_options)
    solutions = ref.planar_3r_ik(x, y, phi)
    assert len(result.solutions) == 2
    for q in solutions:
        holders = [c for c in result.solutions if c.contains(q, periodic=(0, 1, 2))]
        assert len(holders) == 1 and holders[0].certified
