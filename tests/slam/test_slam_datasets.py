"""Pose graphs read directly: every line type of g2o, TORO and GTSAM's formats,
the bounds from their noise, edges in any order, and every malformed line."""

import json
import math
import random

import pytest

from cuik.__main__ import main
from cuik.core.errors import ModelError
from slam.datasets import CITY10000_SIGMAS, is_pose_graph, read_pose_graph

G2O = """# a triangle of poses and a point seen twice
VERTEX_SE2 0 0 0 0
VERTEX_SE2 1 1 0 0
VERTEX_SE2 2 2 0 0
VERTEX_XY 7 1 1
EDGE_SE2 0 1 1.0 0.0 0.0 100 0 0 100 0 400
EDGE_SE2 1 2 1.0 0.0 0.0 100 0 0 100 0 400
EDGE_SE2 2 0 -2.0 0.0 0.0 100 0 0 100 0 400
EDGE_SE2_XY 0 7 1.0 1.0 4 0 16
EDGE_SE2_XY 2 7 -1.0 1.0 4 0 16
"""


def write(tmp_path, text, name="g.g2o"):
    p = tmp_path / name
    p.write_text(text)
    return p


def approx(a, b, tol=1e-12):
    return all(abs(x - y) <= tol for x, y in zip(a, b)) and len(a) == len(b)


def test_g2o_vertices_edges_and_points(tmp_path):
    sc = read_pose_graph(write(tmp_path, G2O))
    assert sc.pose_ids == ["0", "1", "2"] and len(sc.steps) == 3
    # information diag(100, 100, 400): σ = (0.1, 0.1, 0.05), bounds ±3σ
    assert sc.steps[1].odometry == (1.0, 0.0, 0.0) and approx(sc.steps[1].odometry_noise, (0.3, 0.3, 0.15))
    c = sc.steps[2].closures[0]          # the edge 2 -> 0: from the new pose to pose 1
    assert (c.other, c.outgoing, c.pose) == (1, True, (-2.0, 0.0, 0.0))
    o1, o3 = sc.steps[0].observations[0], sc.steps[2].observations[0]
    assert (o1.landmark, o1.kind, o1.pose) == ("7", "point", (1.0, 1.0))
    assert approx(o1.noise, (1.5, 0.75)) and o3.pose == (-1.0, 1.0)   # information 4, 16: σ 0.5, 0.25


def test_sigma_scales_every_bound(tmp_path):
    sc = read_pose_graph(write(tmp_path, G2O), sigma=1.0)
    assert approx(sc.steps[1].odometry_noise, (0.1, 0.1, 0.05))
    assert approx(sc.steps[0].observations[0].noise, (0.5, 0.25))


def test_full_information_matrix_uses_the_covariance(tmp_path):
    # information [[2, 1, 0], [1, 2, 0], [0, 0, 1]]: covariance diagonal 2/3, 2/3, 1
    p = write(tmp_path, "EDGE_SE2 0 1 1 0 0 2 1 0 2 0 1\n")
    sc = read_pose_graph(p, sigma=1.0)
    assert approx(sc.steps[1].odometry_noise, (math.sqrt(2 / 3), math.sqrt(2 / 3), 1.0))


def test_toro_vertex_and_edge_orders(tmp_path):
    # TORO's order: xx xy yy θθ xθ yθ -> σ = 1/2, 1/5, 1/10
    p = write(tmp_path, "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0.5 4 0 25 100 0 0\n", "t.graph")
    sc = read_pose_graph(p, sigma=1.0)
    assert sc.steps[1].odometry == (1.0, 0.0, 0.5) and approx(sc.steps[1].odometry_noise, (0.5, 0.2, 0.1))
    # a diagonal in g2o's order (w20000.txt): read as GTSAM reads it
    p = write(tmp_path, "EDGE2 0 1 1 0 0 4 0 0 25 0 100\n", "u.txt")
    assert approx(read_pose_graph(p, sigma=1.0).steps[1].odometry_noise, (0.5, 0.2, 0.1))


def test_gtsam_odometry_landmark_and_bearing_range(tmp_path):
    text = ("ODOMETRY 0 1 0.5 0 0.01 0.0001 0 0 4e-06 0 4e-06\n"     # covariances: σ 0.01, 0.002, 0.002
            "LANDMARK 1 5 11.5 -3.2 0.4 0 0.4\n"                      # covariance 0.4: σ √0.4
            "BR 0 9 0.185 9.13 0.0349 0.1\n")                         # σ given
    sc = read_pose_graph(write(tmp_path, text, "v.txt"), sigma=1.0)
    assert approx(sc.steps[1].odometry_noise, (0.01, 0.002, 0.002))
    lm = sc.steps[1].observations[0]
    assert (lm.landmark, lm.kind, lm.pose) == ("L5", "point", (11.5, -3.2))
    assert approx(lm.noise, (math.sqrt(0.4), math.sqrt(0.4)))
    br = sc.steps[0].observations[0]
    assert (br.landmark, br.kind, br.pose, br.noise) == ("L9", "bearing_range", (0.185, 9.13), (0.0349, 0.1))


def test_landmark2_has_landmark_ids_of_its_own(tmp_path):
    text = "EDGE_SE2 0 1 1 0 0 50 0 0 50 0 100\nLANDMARK2 1 1 -2.6 2.6 10 0 10\n"
    sc = read_pose_graph(write(tmp_path, text), sigma=1.0)
    o = sc.steps[1].observations[0]
    assert (o.landmark, o.kind) == ("L1", "point") and approx(o.noise, (10 ** -0.5, 10 ** -0.5))


def test_city10000_lines_take_the_first_hypothesis(tmp_path):
    text = ("EDGE2 0 1 1 0 1 0.974351 -0.014717 0.024917 \n"
            "EDGE2 1 1 2 0 2 1.001850 0.000800 0.002993 1.523285 -1.472026 0.795015 \n"
            "EDGE2 0 1 2 0 1 2.0 0.0 0.03\n")
    sc = read_pose_graph(write(tmp_path, text, "T1_city.txt"), sigma=1.0)
    assert sc.steps[1].odometry == (0.974351, -0.014717, 0.024917)
    assert sc.steps[2].odometry == (1.001850, 0.000800, 0.002993)
    assert approx(sc.steps[2].odometry_noise, CITY10000_SIGMAS)
    c = sc.steps[2].closures[0]
    assert (c.other, c.outgoing, c.pose) == (1, False, (2.0, 0.0, 0.03))


def test_equiv_fix_comments_and_blank_lines_are_skipped(tmp_path):
    text = "# w100\n\nVERTEX2 0 0 0 0\nFIX 0\nEDGE2 1 0 -1 0 0 1 0 1 1 0 0  # backwards\nEQUIV 1 0\n"
    sc = read_pose_graph(write(tmp_path, text, "w.graph"))
    assert len(sc.steps) == 2 and sc.steps[1].odometry is None
    c = sc.steps[1].closures[0]
    assert (c.other, c.outgoing, c.pose, c.noise) == (1, True, (-1.0, 0.0, 0.0), (3.0, 3.0, 3.0))


def test_edges_in_any_order_give_the_same_steps(tmp_path):
    lines = G2O.strip().splitlines()
    shuffled = lines[:1] + random.Random(4).sample(lines[1:], len(lines) - 1)
    a = read_pose_graph(write(tmp_path, G2O, "a.g2o"))
    b = read_pose_graph(write(tmp_path, "\n".join(shuffled) + "\n", "b.g2o"))

    def without_lines(steps):     # the same measurements, from other lines of the file
        from dataclasses import replace
        return [replace(st, odometry_line=None, closures=[replace(c, line=None) for c in st.closures],
                        observations=[replace(o, line=None) for o in st.observations]) for st in steps]
    assert without_lines(a.steps) == without_lines(b.steps)


def test_max_poses_keeps_the_first_poses_and_their_edges(tmp_path):
    sc = read_pose_graph(write(tmp_path, G2O), max_poses=2)
    assert len(sc.steps) == 2 and sc.pose_ids == ["0", "1"]
    assert sc.steps[1].closures == [] and [o.landmark for o in sc.steps[0].observations] == ["7"]


def test_odometry_free_graph_hangs_poses_from_closures(tmp_path):
    text = "EDGE_SE2 0 2 2 0 0 100 0 0 100 0 400\nEDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\n" \
           "EDGE_SE2 1 2 1 0 0 100 0 0 100 0 400\n"
    sc = read_pose_graph(write(tmp_path, text))
    assert sc.steps[2].odometry == (1.0, 0.0, 0.0) and sc.steps[2].closures[0].other == 1
    text = "EDGE_SE2 0 2 2 0 0 100 0 0 100 0 400\nEDGE_SE2 2 1 -1 0 0 100 0 0 100 0 400\n"
    with pytest.raises(ModelError, match="pose 1 has no edge to an earlier pose"):
        read_pose_graph(write(tmp_path, text, "h.g2o"))


def test_detection_is_by_content(tmp_path):
    toml = write(tmp_path, 'kind = "slam"\n[[steps]]\n', "s.g2o")
    graph = write(tmp_path, G2O, "graph.toml")
    assert not is_pose_graph(toml) and is_pose_graph(graph)
    assert not is_pose_graph(tmp_path / "missing.g2o")


def test_cli_reads_a_pose_graph_and_names_poses_by_id(tmp_path, capsys):
    text = ("EDGE_SE2 1 2 1 0 0 100 0 0 100 0 400\nEDGE_SE2 2 10 1 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2 10 1 -2 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2_XY 1 7 1 1 4 0 16\nEDGE_SE2_XY 10 7 -1 1 4 0 16\n")
    p = write(tmp_path, text, "graph.txt")
    assert main(["slam", str(p), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [q["id"] for q in doc["poses"]] == ["1", "2", "10"] and doc["stats"]["cycles"] == 2
    assert [lm["name"] for lm in doc["landmarks"]] == ["7"]
    assert doc["landmarks"][0]["theta"][1] - doc["landmarks"][0]["theta"][0] > 2 * math.pi   # a point: free
    assert main(["slam", str(p)]) == 0
    assert "        10 " in capsys.readouterr().out


def test_cli_sigma_and_steps(tmp_path, capsys):
    p = write(tmp_path, G2O)
    wide = json.loads((main(["slam", str(p), "--json", "--sigma", "6"]), capsys.readouterr().out)[1])
    narrow = json.loads((main(["slam", str(p), "--json", "--sigma", "1"]), capsys.readouterr().out)[1])
    w = [q["x"][1] - q["x"][0] for q in wide["poses"]]
    n = [q["x"][1] - q["x"][0] for q in narrow["poses"]]
    assert all(a > b > 0 for a, b in zip(w[1:], n[1:]))
    assert main(["slam", str(p), "--json", "--steps", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["steps"] == 2
    assert main(["slam", str(p), "--sigma", "0"]) == 2 and "--sigma" in capsys.readouterr().err


def test_sigma_with_a_toml_scenario_is_bad_input(capsys):
    from tests.helpers import MODELS
    assert main(["slam", str(MODELS / "slam" / "lobby.toml"), "--sigma", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--sigma" in err and len(err.splitlines()) == 1


MALFORMED = [
    ("VERTEX_SE2 0 0 0\n", 1, "VERTEX_SE2 takes 4 values"),
    ("VERTEX_SE2 a 0 0 0\n", 1, "expected a non-negative integer"),
    ("VERTEX_SE2 -1 0 0 0\n", 1, "expected a non-negative integer"),
    ("VERTEX_XY 3 0\n", 1, "VERTEX_XY takes 3 values"),
    ("VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 100 0 0 100 0\n", 2, "EDGE_SE2 takes 11 values"),
    ("EDGE_SE2 0 1 1 zero 0 100 0 0 100 0 400\n", 1, "expected a number, got 'zero'"),
    ("EDGE_SE2 0 1 1 nan 0 100 0 0 100 0 400\n", 1, "expected a finite number"),
    ("EDGE_SE2 0 1 1 0 0 100 0 0 100 0 inf\n", 1, "expected a finite number"),
    ("EDGE_SE2 0 1 1 0 0 100 0 0 -100 0 400\n", 1, "information matrix is not positive definite"),
    ("EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n", 1, "information matrix is not positive definite"),
    ("EDGE_SE2 0 0 1 0 0 100 0 0 100 0 400\n", 1, "from pose 0 to itself"),
    ("EDGE2 0 1 1 0 0 1 0 1 1 0\n", 1, "EDGE2 takes 11 values"),
    ("ODOMETRY 0 1 1 0 0 0 0 0 1 0 1\n", 1, "covariance matrix is not positive definite"),
    ("EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\nEDGE_SE2_XY 1 5 1 1 4 0\n", 2, "EDGE_SE2_XY takes 7 values"),
    ("EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\nEDGE_SE2_XY 1 0 1 1 4 0 4\n", 2, "id 0 is a pose"),
    ("VERTEX_XY 1 0 0\nEDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\n", 2, "id 1 is a point landmark"),
    ("LANDMARK 0 5 1 1 0.4 0 -0.4\n", 1, "covariance matrix is not positive definite"),
    ("LANDMARK2 0 5 1 1 10 0\n", 1, "LANDMARK2 takes 7 values"),
    ("BR 0 5 0.1 9\n", 1, "BR takes 6 values"),
    ("BR 0 5 0.1 -9 0.03 0.1\n", 1, "a range is >= 0"),
    ("BR 0 5 0.1 9 -0.03 0.1\n", 1, "a standard deviation is >= 0"),
    ("EDGE2 0 1 1 0 1 0.97 -0.01 0.02\nEDGE2 1 1 2 0 2 1 0 0\n", 2, "City10000"),
    ("VERTEX_SE2 0 0 0 0\nVERTEX_SE3:QUAT 1 0 0 0 0 0 0 1\n", 2, "3-D"),   # mixed 2-D/3-D
    ("VERTEX_SE2 0 0 0 0\nSPEED 0 3\n", 2, "unknown line type 'SPEED'"),
    ("FIX 0\n", None, "no pose in the file"),
]


@pytest.mark.parametrize("text,line,message", MALFORMED)
def test_malformed_line_names_file_and_line(tmp_path, capsys, text, line, message):
    p = write(tmp_path, text)
    with pytest.raises(ModelError) as err:
        read_pose_graph(p)
    assert message in err.value.message and err.value.file == str(p)
    assert err.value.field == (f"line {line}" if line else None)
    assert main(["slam", str(p)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and len(out.err.strip().splitlines()) == 1
    assert str(p) in out.err and (line is None or f"line {line}:" in out.err)


def test_missing_file_is_bad_input(tmp_path, capsys):
    assert main(["slam", str(tmp_path / "none.g2o")]) == 2
    assert "no such file" in capsys.readouterr().err
