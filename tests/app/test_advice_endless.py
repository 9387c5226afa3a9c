"""The "will not end" warning: inequalities alone, unbounded curves, and an epsilon
below a pose target's tolerance (issue 23 row 7: each ran on with no word)."""

import math
import subprocess
import sys

from cuik.app.advice import size_warning
from cuik.core.solver import SolverOptions
from cuik.core.store import ConstraintStore
from tests.helpers import MODELS


def _disk():
    store = ConstraintStore()
    x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    store.add_equation(x**2 + y**2 - 1, relation="<=")
    return store


def test_inequalities_alone_warn_of_the_boundary_cover():
    # x² + y² <= 1: the circle, 2π long, is covered by boxes of 1e-8: about 4e8 of them
    text = size_warning(_disk(), SolverOptions())
    assert text is not None and "region whose boundary" in text and "1 inequality" in text
    assert "4e8 boxes" in text   # (4 / 1e-8)^1: the boundary is a curve
    assert size_warning(_disk(), SolverOptions(epsilon=0.01)) is None   # 400 boxes


def test_an_unbounded_curve_will_not_end_whatever_the_manifold_test():
    store = ConstraintStore()
    x, y = store.add_variable("x", -math.inf, math.inf), store.add_variable("y", -math.inf, math.inf)
    store.add_equation(x - y)
    text = size_warning(store, SolverOptions(manifold=True))
    assert text is not None and "will not end" in text and "x, y unbounded" in text
    assert size_warning(store, SolverOptions(timeout=5.0)) is None   # a limit stops it


def test_a_bounded_regular_curve_with_the_manifold_test_gets_no_warning():
    store = ConstraintStore()
    x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
    store.add_equation(x - y)
    assert size_warning(store, SolverOptions(manifold=True)) is None


def test_epsilon_below_a_pose_tolerance_warns(tmp_path):
    # a 3R arm's tool held to a full planar pose with its elbow fixed: 2 joints, 3
    # equations, over-determined, so the default tolerance (slack unknowns) applies
    model = tmp_path / "ik.toml"
    model.write_text((MODELS / "robots" / "planar-3r-ik.toml").read_text()
                     .replace('urdf = "planar3r.urdf"', f'urdf = "{(MODELS / "robots" / "planar3r.urdf").as_posix()}"')
                     .replace("[[closures]]", "[fixed]\nelbow = 0.9\n\n[[closures]]"))
    run = lambda *flags: subprocess.run([sys.executable, "-m", "cuik", "solve", str(model), *flags],
                                        capture_output=True, text=True)
    default = run("--max-boxes", "2000")
    assert "pose tolerance" not in default.stderr, default.stderr
    fine = run("--epsilon", "1e-14", "--max-boxes", "50")
    assert "epsilon 1e-14 is below the pose tolerance" in fine.stderr, fine.stderr
