"""Large pose graphs (issue 23, row 5): read as a stream, the numbers of the lines
that ``--steps`` does not need left unread, and the reading stopped by ``--timeout``.

A 50 MB g2o file (420,000 lines) took about 20 s to read with ``--steps 10``: every
line's numbers were converted and every edge's information matrix inverted.
Now a line about a pose beyond the first ``K`` ids costs its tag, its count of
values and its ids. The whole file is still looked at (an edge between two of
the first ``K`` poses may come anywhere in it, and edges in any order give the
same steps), but only its structure.

The fast tests count what is read on a small synthetic file; the slow one
(``-m slow``) writes a file of the issue's size and runs ``cuik slam`` on it.
"""

import json
import random
import subprocess
import sys
import time

import pytest

from cuik.__main__ import main
from cuik.core.errors import ModelError
from slam import datasets
from slam.datasets import read_pose_graph
from tests.helpers import ROOT


def write_pose_graph(path, poses: int, *, closures: int = 1, seed: int = 0) -> None:
    """A g2o file of a straight drive: its vertices first, then per pose its odometry
    and ``closures`` closures to random earlier poses (as g2o's datasets are laid
    out), every measurement within its ±3σ bounds. 140,000 poses and one closure
    each make the issue's file: 420,000 lines, about 47 MB."""
    rnd = random.Random(seed)
    with open(path, "w", encoding="ascii") as f:
        for i in range(poses):
            f.write(f"VERTEX_SE2 {i} {float(i):.9f} {rnd.uniform(-1, 1):.9f} {rnd.uniform(-3, 3):.9f}\n")
        for i in range(1, poses):
            f.write(f"EDGE_SE2 {i - 1} {i} {1 + rnd.uniform(-0.1, 0.1):.9f} {rnd.uniform(-0.1, 0.1):.9f} "
                    f"{rnd.uniform(-0.05, 0.05):.9f} 400.000000000 0.000000000 0.000000000 400.000000000 "
                    f"0.000000000 2500.000000000\n")
            for _ in range(closures):
                j = rnd.randrange(0, i)
                f.write(f"EDGE_SE2 {j} {i} {i - j + rnd.uniform(-0.2, 0.2):.9f} {rnd.uniform(-0.2, 0.2):.9f} "
                        f"{rnd.uniform(-0.1, 0.1):.9f} 100.000000000 0.000000000 0.000000000 100.000000000 "
                        f"0.000000000 400.000000000\n")


@pytest.fixture
def graph(tmp_path):
    p = tmp_path / "drive.g2o"
    write_pose_graph(p, 3000)
    return p


def _count_numbers(monkeypatch):
    """The lines whose numbers are read: every number goes through ``_numbers`` (before
    the stream, through ``_Reader.number``)."""
    calls = []
    name = "_numbers" if hasattr(datasets, "_numbers") else None
    if name:
        real = datasets._numbers

        def numbers(r, toks, line, what):
            calls.append(line)
            return real(r, toks, line, what)
        monkeypatch.setattr(datasets, "_numbers", numbers)
    else:
        real = datasets._Reader.number

        def number(self, tok, line, what):
            calls.append(line)
            return real(self, tok, line, what)
        monkeypatch.setattr(datasets._Reader, "number", number)
    return calls


def test_steps_read_the_numbers_of_the_lines_they_need_only(graph, monkeypatch):
    calls = _count_numbers(monkeypatch)
    sc = read_pose_graph(graph, max_poses=10)
    assert len(sc.steps) == 10 and sc.pose_ids == [str(i) for i in range(10)]
    lines = set(calls)
    assert lines
    # the 10 vertices and the edges among the first 10 poses (18 with the closures, at most)
    assert len(lines) <= 10 + 2 * 9, len(lines)
    assert max(lines) < 9000, "a line about a later pose was read"   # 3000 vertex lines, then 2 edges a pose


def test_steps_give_the_steps_of_the_whole_file_cut(graph):
    # the same first steps as reading every number (edges in any order: the file's
    # closures to the first poses come late in it, after every vertex)
    whole = read_pose_graph(graph)
    cut = read_pose_graph(graph, max_poses=25)
    assert cut.steps == whole.steps[:25] and cut.pose_ids == whole.pose_ids[:25]
    assert sum(len(st.closures) for st in cut.steps) > 0


def test_steps_out_of_order_ids_and_late_closures(tmp_path):
    # ids out of order, a closure among the first poses on the last line: still found
    text = ("EDGE_SE2 7 9 1 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2 3 5 1 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2 5 7 1 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2 9 11 1 0 0 100 0 0 100 0 400\n"
            "EDGE_SE2 3 7 2 0 0 100 0 0 100 0 400\n")
    p = tmp_path / "g.g2o"
    p.write_text(text)
    sc = read_pose_graph(p, max_poses=3)
    assert sc.pose_ids == ["3", "5", "7"]
    assert sc.steps[2].odometry == (1.0, 0.0, 0.0) and [c.other for c in sc.steps[2].closures] == [1]
    assert read_pose_graph(p).steps[:3] == sc.steps


def test_a_line_beyond_the_steps_is_checked_for_its_form_not_its_numbers(graph, tmp_path):
    text = graph.read_text()
    bad_number = tmp_path / "number.g2o"
    bad_number.write_text(text + "EDGE_SE2 2998 2999 one 0 0 100 0 0 100 0 400\n")
    assert len(read_pose_graph(bad_number, max_poses=10).steps) == 10      # its numbers are not read
    with pytest.raises(ModelError, match="expected a number"):
        read_pose_graph(bad_number)
    bad_form = tmp_path / "form.g2o"
    bad_form.write_text(text + "EDGE_SE2 2998 2999 1 0 0 100 0 0 100 0\n")
    with pytest.raises(ModelError, match="takes 11 values") as err:
        read_pose_graph(bad_form, max_poses=10)
    assert err.value.field == f"line {len(text.splitlines()) + 1}"


def test_the_reading_stops_at_a_deadline(graph):
    with pytest.raises(datasets.ReadStopped) as stop:
        read_pose_graph(graph, deadline=time.perf_counter() - 1.0)
    assert stop.value.line == 0


def test_cli_timeout_while_reading_reports_the_stop(graph, monkeypatch, capsys):
    # the command's clock started long ago: its --timeout has passed when the file is opened
    import slam.cli
    monkeypatch.setattr(slam.cli, "command_start", lambda: time.perf_counter() - 100.0)
    assert main(["slam", str(graph), "--timeout", "50", "--json"]) == 3
    out = capsys.readouterr()
    doc = json.loads(out.out)
    assert doc["steps"] == 0 and doc["poses"] == [] and doc["stats"]["stopped"] == "timeout"
    assert not doc["stats"]["complete"] and "while the pose graph was read" in out.err
    assert main(["slam", str(graph), "--timeout", "50"]) == 3
    assert "stopped by --timeout while the file was read" in capsys.readouterr().out


@pytest.mark.slow
def test_a_50_mb_graph_with_steps_10_runs_within_its_timeout(tmp_path):
    # before: about 20 s to read, 0 steps done under --timeout 15 (exit 3); now a few seconds
    p = tmp_path / "big.g2o"
    write_pose_graph(p, 140_000)
    assert p.stat().st_size > 40e6
    run = subprocess.run([sys.executable, "-m", "cuik", "slam", str(p), "--steps", "10", "--timeout", "15",
                          "--json"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["steps"] == 10 and doc["stats"]["complete"]
    # the whole file: read (every number) and run until the limit, which holds
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "cuik", "slam", str(p), "--timeout", "30", "--json"],
                         capture_output=True, text=True, timeout=180, cwd=ROOT)
    assert run.returncode == 3 and json.loads(run.stdout)["steps"] > 0
    assert time.perf_counter() - t0 < 30 + 3 + 15      # the limit and its grace, with room for a loaded machine
