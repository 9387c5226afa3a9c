"""Four-bars never seen: random geometry and crank angle, against the closed form.

The coupler point B is where the circles |B - A| = b and |B - O4| = c cross:
2 assembly modes when |b - c| < |A - O4| < b + c, none when the circles miss.
"""

import math

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from cuik import Status, solve
from cuik.app.loading import load_model
from tests.helpers import mechanism_reference as ref

TEMPLATE = '''kind = "linkage"
name = "random-four-bar"

[[joints]]
name = "O2"
type = "revolute"
bodies = ["ground", "crank"]
points = [[0.0, 0.0], [0.0, 0.0]]
angle = {theta}

[[joints]]
name = "A"
type = "revolute"
bodies = ["crank", "coupler"]
points = [[{a}, 0.0], [0.0, 0.0]]

[[joints]]
name = "B"
type = "revolute"
bodies = ["coupler", "rocker"]
points = [[{b}, 0.0], [0.0, 0.0]]

[[joints]]
name = "O4"
type = "revolute"
bodies = ["rocker", "ground"]
points = [[{c}, 0.0], [{d}, 0.0]]
'''

lengths = st.floats(0.5, 5.0).map(lambda v: round(v, 3))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(a=lengths, b=lengths, c=lengths, d=lengths, theta=st.floats(-3.0, 3.0).map(lambda v: round(v, 3)))
def test_random_four_bar_modes(tmp_path, a, b, c, d, theta):
    pa = a * np.array([math.cos(theta), math.sin(theta)])
    dist = float(np.hypot(*(pa - np.array([d, 0.0]))))
    margin = 1e-3  # stay away from the tangent (double-root) configurations
    assume(abs(dist - (b + c)) > margin and abs(dist - abs(b - c)) > margin and dist > margin)
    path = tmp_path / "fb.toml"
    path.write_text(TEMPLATE.format(theta=theta, a=a, b=b, c=c, d=d))
    model = load_model(path)
    result = solve(model.store, **model.solve_options)
    modes = ref.four_bar(theta, a, b, c, d)
    if abs(b - c) < dist < b + c:
        event("two assembly modes")
        assert len(modes) == 2 and len(result.solutions) == 2
        for q in modes:
            holders = [cl for cl in result.solutions if cl.contains(q, periodic=(0, 1, 2))]
            assert len(holders) == 1, (q, [(cl.lo, cl.hi) for cl in result.solutions])
            assert holders[0].certified
    else:
        event("cannot be assembled")
        assert result.status is Status.INFEASIBLE and result.solutions == []
