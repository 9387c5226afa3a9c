"""Point landmarks, range-bearing observations and pose-to-pose closures as links:
the TOML format, the truth in every box, the heading kept, false closures rejected."""

import copy
import json
import math

import numpy as np
import pytest

from cuik.__main__ import main
from cuik.core.errors import ModelError
from cuik.kinematics import FULL_CIRCLE
from slam.enclosure import contains, report
from slam.online import SlamSession, landmark_frame
from slam.scenario import Closure, read_scenario, to_toml
from slam.simulate import eight, lobby

POINTS = """kind = "slam"
[noise]
odometry = [0.25, 0.25, 0.1]
point = [0.05, 0.05]
bearing_range = [0.01, 0.05]
[[steps]]
observations = [ { landmark = "tree", point = [3.0, 4.0] } ]
[[steps]]
odometry = [1.0, 0.0, 0.0]
observations = [ { landmark = "tree", bearing_range = [1.1071487, 4.472136], noise = [0.02, 0.1] } ]
[[steps]]
odometry = [1.0, 0.0, 0.0]
closures = [ { from = 1, pose = [2.0, 0.0, 0.0] }, { to = 2, pose = [-1.0, 0.0, 0.0], noise = [0.1, 0.1, 0.05] } ]
observations = [ { landmark = "tree", point = [1.0, 4.0] } ]
[truth]
poses = [[0, 0, 0], [1, 0, 0], [2, 0, 0]]
[truth.landmarks]
tree = [3.0, 4.0]
"""


def write(tmp_path, text):
    p = tmp_path / "p.toml"
    p.write_text(text)
    return p


def test_toml_reads_points_bearing_range_and_closures(tmp_path):
    sc = read_scenario(write(tmp_path, POINTS))
    o = [st.observations[0] for st in sc.steps]
    assert [(x.kind, x.pose, x.noise) for x in o] == [
        ("point", (3.0, 4.0), (0.05, 0.05)), ("bearing_range", (1.1071487, 4.472136), (0.02, 0.1)),
        ("point", (1.0, 4.0), (0.05, 0.05))]
    assert sc.steps[2].closures == [Closure(1, (2.0, 0.0, 0.0), (0.25, 0.25, 0.1), False),
                                    Closure(2, (-1.0, 0.0, 0.0), (0.1, 0.1, 0.05), True)]
    assert sc.truth.landmarks == {"tree": (3.0, 4.0)} and sc.point_landmarks == {"tree"}
    back = read_scenario(write(tmp_path, to_toml(sc)))
    assert back.steps == sc.steps and back.truth == sc.truth


def test_points_and_closures_run_with_the_truth_inside(tmp_path):
    sc = read_scenario(write(tmp_path, POINTS))
    s = SlamSession.run(sc)
    assert s.cycles == 2 + 2 and s.rejected == []     # two sightings again, two closures
    poses, lms = report(s)
    assert all(contains(b, t) for (_, b), t in zip(poses, sc.truth.poses))
    (name, (lo, hi)), = lms
    assert name == "tree" and contains((lo, hi), (3.0, 4.0)) and (lo[2], hi[2]) == FULL_CIRCLE


def test_link_chains_free_angle_only_after_the_first_sighting(tmp_path):
    s = SlamSession.run(read_scenario(write(tmp_path, POINTS)))
    obs = [r for r in s.links if r.landmark == "tree"]
    assert [r.kinds for r in obs] == [("Tx", "Ty"), ("Rz", "Tx", "Rz"), ("Tx", "Ty", "Rz")]
    free = s.store.variables[obs[1].cols[2]]
    assert (free.lo, free.hi) == FULL_CIRCLE                     # declared as the whole circle
    # contracted to the heading of the landmark's frame (pose 1's) seen from pose 2, after
    # the bearing: θ1 - θ2 - β = -atan2(4, 2)
    lo, hi = s.lo[0, obs[1].cols[2]], s.hi[0, obs[1].cols[2]]
    assert lo <= -math.atan2(4, 2) <= hi and hi - lo < 0.5
    assert landmark_frame("tree") in s.graph.depth and s.point_landmarks == {"tree"}


@pytest.mark.parametrize("old,new,field", [
    ('point = [3.0, 4.0] }', 'point = [3.0, 4.0, 0.0] }', "steps[0].observations[0].point"),
    ('point = [3.0, 4.0] }', 'point = [3.0, 4.0], pose = [1, 2, 3] }', "steps[0].observations[0].pose"),
    ('{ landmark = "tree", point = [3.0, 4.0] }', '{ landmark = "tree" }', "steps[0].observations[0].pose"),
    ("bearing_range = [1.1071487, 4.472136]", "bearing_range = [1.5708, -4.0]",
     "steps[1].observations[0].bearing_range[1]"),
    ("noise = [0.02, 0.1]", "noise = [0.02, 0.1, 0.1]", "steps[1].observations[0].noise"),
    ("point = [0.05, 0.05]", "point = [0.05, -0.05]", "noise.point[1]"),
    ("{ from = 1,", "{ from = 3,", "steps[2].closures[0].from"),
    ("{ from = 1,", "{ from = 0,", "steps[2].closures[0].from"),
    ("{ from = 1,", "{ from = 1, to = 2,", "steps[2].closures[0].to"),
    ("{ from = 1, pose = [2.0, 0.0, 0.0] }", "{ from = 1 }", "steps[2].closures[0].pose"),
    ("{ from = 1,", "{ from = 1, weight = 2,", "steps[2].closures[0].weight"),
    ('{ landmark = "tree", point = [1.0, 4.0] }', '{ landmark = "tree", pose = [1.0, 4.0, 0.0] }',
     "steps[2].observations[0]"),
    ("tree = [3.0, 4.0]", "tree = [3.0, 4.0, 0.0]", "truth.landmarks.tree"),
])
def test_bad_points_and_closures_name_the_field(tmp_path, capsys, old, new, field):
    assert old in POINTS
    p = write(tmp_path, POINTS.replace(old, new, 1))
    with pytest.raises(ModelError) as err:
        read_scenario(p)
    assert err.value.field == field
    assert main(["slam", str(p)]) == 2 and field in capsys.readouterr().err


def test_a_step_needs_odometry_or_a_closure(tmp_path):
    text = POINTS.replace("odometry = [1.0, 0.0, 0.0]\nclosures", "closures", 1)
    assert read_scenario(write(tmp_path, text)).steps[2].odometry is None     # hangs from its closure
    text = POINTS.replace("odometry = [1.0, 0.0, 0.0]\nobservations", "observations", 1)
    with pytest.raises(ModelError, match="needs odometry or a closure"):
        read_scenario(write(tmp_path, text))


@pytest.mark.parametrize("sensor", ["point", "bearing_range"])
@pytest.mark.parametrize("seed", [3, 4])
def test_lobby_with_point_sensors_truth_in_every_box_at_every_step(sensor, seed):
    sc = lobby(seed, sensor=sensor)
    s = SlamSession(name="lobby", odometry_noise=sc.odometry_noise)
    for st in sc.steps:
        s.add_step(st)
        poses, lms = report(s)
        for name, box in poses:
            assert contains(box, sc.truth.poses[int(name) - 1]), f"pose {name}"
        for name, box in lms:
            assert contains(box, sc.truth.landmarks[name]), f"landmark {name}"
    assert s.rejected == [] and len(sc.truth.landmarks["door2"]) == 2


def test_point_landmarks_keep_the_heading():
    # odometry alone: pose 8's heading is within the sum of seven ±5° bounds, 2·7·5° wide
    sc = lobby(1, sensor="point")
    odo_width = 2 * 7 * math.radians(5.0)
    alone = dict(report(SlamSession.run(sc, landmarks=False))[0])["8"]
    assert alone[1][2] - alone[0][2] == pytest.approx(odo_width, rel=1e-6)
    with_points = dict(report(SlamSession.run(sc))[0])
    assert max(b[1][2] - b[0][2] for b in with_points.values()) < odo_width / 2
    assert with_points["8"][1][2] - with_points["8"][0][2] < odo_width / 2


def test_pose_closures_narrow_the_boxes_and_keep_the_truth():
    sc = eight(21, closures=True)
    steps = 30                         # the closures start at step 25
    plain = copy.deepcopy(sc)
    for st in plain.steps:
        st.closures = []
    s = SlamSession.run(sc, steps=steps, landmarks=False)
    p = SlamSession.run(plain, steps=steps, landmarks=False)
    assert (s.cycles, p.cycles) == (6, 0) and s.rejected == []
    ws, wp = report(s)[0], report(p)[0]
    for (name, b), (_, c) in zip(ws, wp):
        assert contains(b, sc.truth.poses[int(name) - 1])
        assert (b[1][:2] - b[0][:2] <= (c[1][:2] - c[0][:2]) * 1.01 + 1e-9).all()
    assert sum(b[1][0] - b[0][0] for _, b in ws) < 0.9 * sum(c[1][0] - c[0][0] for _, c in wp)


def test_a_false_closure_is_rejected_and_the_run_goes_on():
    sc = eight(21, closures=True)
    bad = copy.deepcopy(sc)
    c = bad.steps[27].closures[0]
    bad.steps[27].closures[0] = Closure(c.other, (c.pose[0] + 5.0, c.pose[1], c.pose[2]), c.noise)
    s = SlamSession.run(bad, steps=30, landmarks=False)
    assert s.rejected == [{"step": 28, "landmark": None, "closure": c.other, "reason": "inconsistent with the map"}]
    for name, box in report(s)[0]:
        assert contains(box, sc.truth.poses[int(name) - 1])


def test_no_closure_leaves_out_pose_closures(tmp_path, capsys):
    out = tmp_path / "e.toml"
    assert main(["simulate", "eight", "--closures", "--out", str(out)]) == 0
    assert main(["slam", str(out), "--json", "--steps", "28", "--no-landmarks"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert main(["slam", str(out), "--json", "--steps", "28", "--no-landmarks", "--no-closure"]) == 0
    none = json.loads(capsys.readouterr().out)
    assert full["stats"]["cycles"] == 4 and none["stats"]["cycles"] == 0


def test_simulate_point_sensors_write_points(tmp_path, capsys):
    out = tmp_path / "l.toml"
    assert main(["simulate", "lobby", "--sensor", "bearing_range", "--out", str(out)]) == 0
    sc = read_scenario(out)
    assert {o.kind for st in sc.steps for o in st.observations} == {"bearing_range"}
    assert main(["simulate", "lobby", "--closures"]) == 2
    assert "--closures" in capsys.readouterr().err
    assert main(["slam", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count(" yes") == 8 + 8 and " NO" not in text
    assert np.isclose(sc.bearing_range_noise, (math.radians(0.5), 0.025)).all()
