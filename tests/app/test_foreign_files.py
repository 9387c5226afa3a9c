"""A file of another format given to ``cuik solve`` is named as such (issue 23 row 8:
each said "TOML syntax error"), and a name that ``[variables]`` accepts is one the
equations accept."""

import subprocess
import sys

from tests.helpers import MODELS


def _solve(path):
    run = subprocess.run([sys.executable, "-m", "cuik", "solve", str(path)], capture_output=True, text=True)
    return run.returncode, run.stdout, run.stderr.strip()


def test_an_urdf_is_named_and_the_model_kind_to_write_is_said():
    code, _, err = _solve(MODELS / "robots" / "puma560.urdf")
    assert code == 2 and len(err.splitlines()) == 1
    assert "URDF robot description" in err and 'kind "urdf"' in err and "TOML" not in err


def test_a_pose_graph_is_sent_to_cuik_slam(tmp_path):
    g2o = tmp_path / "graph.g2o"
    g2o.write_text("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\n")
    code, _, err = _solve(g2o)
    assert code == 2 and "pose graph (g2o)" in err and "cuik slam" in err
    code, _, err = _solve(MODELS / "slam" / "city10000-100.txt")   # TORO's EDGE2 lines
    assert code == 2 and "pose graph (TORO)" in err


def test_a_binary_file_is_named_binary(tmp_path):
    blob = tmp_path / "graph.g2o"
    blob.write_bytes(bytes(range(256)) * 8)
    code, _, err = _solve(blob)
    assert code == 2 and "a binary file" in err and "Traceback" not in err


def test_a_unicode_variable_name_works_in_the_equations(tmp_path):
    # θ² = 1/4 on [0, 1]: θ = 1/2, accepted in [variables] and, now, in the equation
    model = tmp_path / "m.toml"
    model.write_text('kind = "equations"\nequations = ["θ^2 = 0.25"]\n[variables]\n"θ" = [0, 1]\n',
                     encoding="utf-8")
    code, out, err = _solve(model)
    assert code == 0, err
    assert "1 solution cluster, 1 certified" in out and "0.5 ±" in out
