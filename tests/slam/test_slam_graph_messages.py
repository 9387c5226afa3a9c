"""The messages of ``cuik slam`` on pose graph files that are not quite one (issue 23,
row 8, the g2o parts): a binary file is named binary, with what ``cuik slam``
reads; a vertex id declared twice is an error naming both lines; text that is not
UTF-8 names its line. Each is one line on stderr, exit 2, no traceback.
"""

import pytest

from cuik.__main__ import main
from cuik.core.errors import ModelError
from slam.datasets import read_pose_graph

EDGE = "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\n"


def _one_line_error(capsys, path):
    out = capsys.readouterr()
    err = out.err.strip()
    assert out.out == "" and len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(path) in err
    return err


def test_a_binary_g2o_is_named_binary_with_what_slam_reads(tmp_path, capsys):
    p = tmp_path / "map.g2o"
    p.write_bytes(bytes(range(256)) * 8)
    assert main(["slam", str(p)]) == 2
    err = _one_line_error(capsys, p)
    assert "binary" in err and "pose graph" in err and "g2o" in err and "TOML syntax" not in err


@pytest.mark.parametrize("text,line,first", [
    ("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 1 2 0 0\n" + EDGE, 3, 2),
    ("VERTEX2 0 0 0 0\n" + EDGE + "VERTEX2 0 5 5 0\n", 3, 1),
    ("VERTEX_SE2 0 0 0 0\nVERTEX_XY 7 1 1\nVERTEX_XY 7 1 2\n" + EDGE, 3, 2),
])
def test_a_vertex_id_declared_twice_is_an_error(tmp_path, capsys, text, line, first):
    # before: accepted silently (the second line's values, an initial guess, ignored)
    p = tmp_path / "dup.g2o"
    p.write_text(text)
    with pytest.raises(ModelError) as err:
        read_pose_graph(p)
    assert err.value.field == f"line {line}" and f"first on line {first}" in err.value.message
    assert main(["slam", str(p)]) == 2
    assert f"line {line}:" in _one_line_error(capsys, p)


def test_a_vertex_and_edges_naming_it_are_no_duplicate(tmp_path):
    # an id named by edges (before or after its vertex) is one pose, not a second declaration
    p = tmp_path / "g.g2o"
    p.write_text(EDGE + "VERTEX_SE2 1 1 0 0\nVERTEX_SE2 0 0 0 0\n" + EDGE)
    sc = read_pose_graph(p)
    assert sc.pose_ids == ["0", "1"] and len(sc.steps[1].closures) == 1


def test_text_that_is_not_utf8_names_its_line(tmp_path, capsys):
    p = tmp_path / "latin.g2o"
    p.write_bytes(("VERTEX_SE2 0 0 0 0\n" + EDGE).encode() + b"# caf\xe9\n" + EDGE.encode())
    with pytest.raises(ModelError) as err:
        read_pose_graph(p)
    assert err.value.field == "line 3" and "UTF-8" in err.value.message
    assert main(["slam", str(p)]) == 2
    _one_line_error(capsys, p)


def test_a_line_without_end_is_not_read_whole(tmp_path, capsys):
    p = tmp_path / "long.g2o"
    p.write_text("VERTEX_SE2 0 0 0 0 " + "0 " * 200_000)
    with pytest.raises(ModelError, match="longer than"):
        read_pose_graph(p)
    assert main(["slam", str(p)]) == 2
    _one_line_error(capsys, p)
