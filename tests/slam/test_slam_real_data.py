"""Real data read directly: cuts of GTSAM's City10000 and Victoria Park. GTSAM's
Levenberg-Marquardt estimate of the same measurements (computed once offline by
``benchmarks/gtsam_reference.py``, stored beside each file) satisfies every ±3σ
bound, so it is a point of the bounded-error feasible set and must lie in every
cuik box; so must City10000's ground truth."""

import json

import numpy as np
import pytest

from slam.datasets import read_pose_graph
from slam.enclosure import contains, report
from slam.online import SlamSession
from tests.helpers import MODELS

DATA = MODELS / "slam"


def reference(name):
    return json.loads((DATA / f"{name}.gtsam.json").read_text())


@pytest.fixture(scope="module")
def city():
    sc = read_pose_graph(DATA / "city10000-100.txt")
    return sc, SlamSession.run(sc)


@pytest.fixture(scope="module")
def park():
    sc = read_pose_graph(DATA / "victoria-park-100.txt")
    return sc, SlamSession.run(sc)


def test_city10000_cut_reads_as_gtsam_reads_it(city):
    sc, s = city
    ref = reference("city10000-100")
    assert len(sc.steps) == ref["poses_read"] == 100 and ref["sigma"] == 3.0
    assert sum(len(st.closures) for st in sc.steps) == 5 and s.cycles == 5 and s.rejected == []
    assert ref["max_residual_ratio"] <= 1.0 and ref["truth_max_residual_ratio"] <= 1.0   # both feasible


def test_gtsam_estimate_and_truth_in_every_city10000_box(city):
    sc, s = city
    ref = reference("city10000-100")
    poses, _ = report(s)
    assert len(poses) == 100
    for (name, box), lm, truth in zip(poses, ref["poses"], ref["truth"]):
        tol = 1e-12 if name == "1" else 0.0     # pose 1 is the frame; GTSAM's prior leaves 1e-25
        assert contains(box, lm, tol), f"GTSAM's estimate of pose {name}"
        assert contains(box, truth, tol), f"the truth of pose {name}"


def test_gtsam_estimate_in_every_victoria_park_box(park):
    sc, s = park
    ref = reference("victoria-park-100")
    assert ref["max_residual_ratio"] <= 1.0 and len(sc.steps) == ref["poses_read"]
    assert s.point_landmarks == set(ref["landmarks"]) and s.rejected == []
    poses, lms = report(s)
    for (name, box), est in zip(poses, ref["poses"]):
        assert contains(box, est, 1e-12 if name == "1" else 0.0), f"GTSAM's estimate of pose {name}"
    for name, box in lms:
        assert contains(box, ref["landmarks"][name]), f"GTSAM's estimate of landmark {name}"


def test_victoria_park_sightings_never_widen_a_box(park):
    # the sightings' ±3σ = ±1.9 m are loose against 100 steps of ±3 cm odometry (GTSAM's
    # marginals say the same: ±0.109 rad at the last pose with them, ±0.114 without)
    sc, s = park
    alone = report(SlamSession.run(sc, landmarks=False))[0]
    poses = report(s)[0]
    tw = np.array([b[1][2] - b[0][2] for _, b in poses])
    ta = np.array([b[1][2] - b[0][2] for _, b in alone])
    # odometry alone: the heading of the last pose is within the sum of the 91 bounds ±3·0.002 rad
    assert ta[-1] == pytest.approx(2 * 91 * 0.006, rel=1e-9)
    assert (tw <= ta * 1.01 + 1e-12).all()
    xy = np.array([max(b[1][0] - b[0][0], b[1][1] - b[0][1]) for _, b in poses])
    xa = np.array([max(b[1][0] - b[0][0], b[1][1] - b[0][1]) for _, b in alone])
    assert (xy <= xa * 1.01 + 1e-12).all()
