"""What a guarantee rests on (issue 20, item 1): every output lists the closures and
sightings accepted and rejected by the file's ids and lines, and states the assumption."""

import json

from cuik.__main__ import main
from slam.datasets import read_pose_graph
from slam.enclosure import contains, report
from slam.online import SlamSession
from slam.report import ASSUMES

INFO = "100 0 0 100 0 400"      # ±0.3 m, ±0.3 m, ±0.15 rad at 3σ


def _graph(tmp_path, false_closure: str):
    """A straight drive of 8 poses with ids 100..107 (ids are not steps), one true
    closure and ``false_closure``; the truth: pose ``100 + k`` at ``(k, 0, 0)``."""
    lines = [f"VERTEX_SE2 {100 + k} {k} 0 0" for k in range(8)]
    lines += [f"EDGE_SE2 {100 + k} {101 + k} 1 0 0 {INFO}" for k in range(7)]
    lines.append(f"EDGE_SE2 100 103 3 0 0 {INFO}")          # true, line 16
    lines.append(false_closure)                               # line 17
    path = tmp_path / "drive.g2o"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_an_accepted_false_closure_is_listed_by_file_id_and_line(tmp_path, capsys):
    # 101 -> 107 measured 2.4 m off the truth: within what six odometry links allow
    # (their headings turn), so nothing contradicts it and it is accepted
    path = _graph(tmp_path, f"EDGE_SE2 101 107 6 2.4 0 {INFO}")
    sc = read_pose_graph(path)
    s = SlamSession.run(sc)
    assert s.rejected == []
    poses, _ = report(s)
    truth = [(k, 0.0, 0.0) for k in range(8)]
    assert not all(contains(b, truth[int(n) - 1]) for n, b in poses)   # the truth has left a box
    assert main(["slam", str(path)]) == 0
    text = capsys.readouterr().out
    assert "accepted: closure 101 -> 107 (line 17), margin " in text
    assert "accepted: closure 100 -> 103 (line 16), margin " in text
    assert f"assumes: {ASSUMES}" in text and "rejected:" not in text
    assert main(["slam", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    false = next(e for e in doc["accepted"] if e["from"] == "101")
    assert {k: false[k] for k in ("kind", "from", "to", "line", "step")} == \
        {"kind": "closure", "from": "101", "to": "107", "line": 17, "step": 8}
    assert 0.0 <= false["margin"] <= 1.0
    assert doc["stats"]["assumes"] == ASSUMES and doc["rejected"] == []


def test_a_rejected_closure_is_named_by_file_id_and_line(tmp_path, capsys):
    path = _graph(tmp_path, f"EDGE_SE2 107 101 -2 4 0 {INFO}")
    assert main(["slam", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["rejected"] == [{"kind": "closure", "from": "107", "to": "101", "line": 17, "step": 8,
                                "reason": "inconsistent with the map"}]
    assert main(["slam", str(path), "--outliers", "minimal"]) == 0
    text = capsys.readouterr().out
    assert "rejected: closure 107 -> 101 (line 17): inconsistent with the map" in text
    assert f"assumes: {ASSUMES}" in text


def test_sightings_are_listed_with_their_lines(tmp_path, capsys):
    lines = ["VERTEX_SE2 0 0 0 0", "VERTEX_SE2 1 1 0 0", "VERTEX_XY 5 2 1",
             f"EDGE_SE2 0 1 1 0 0 {INFO}", "EDGE_SE2_XY 0 5 2 1 100 0 100", "EDGE_SE2_XY 1 5 1 1 100 0 100",
             "EDGE_SE2_XY 1 5 9 9 100 0 100"]
    path = tmp_path / "seen.g2o"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert main(["slam", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"kind": "sighting", "pose": "0", "landmark": "5", "line": 5, "step": 1} in doc["accepted"]
    assert [(r["kind"], r["pose"], r["line"]) for r in doc["rejected"]] == [("sighting", "1", 7)]
