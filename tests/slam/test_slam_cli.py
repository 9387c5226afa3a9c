"""The slam and simulate commands."""

import json

from cuik.__main__ import main
from slam.scenario import read_scenario
from slam.simulate import lobby


def test_simulate_writes_the_preset_with_truth(tmp_path):
    out = tmp_path / "l.toml"
    assert main(["simulate", "lobby", "--seed", "7", "--out", str(out)]) == 0
    sc = read_scenario(out)
    ref = lobby(7)
    assert len(sc.steps) == 8 and sc.truth.poses == [tuple(p) for p in ref.truth.poses]
    assert {o.landmark for o in sc.steps[7].observations} >= {"door2"}


def test_unknown_preset_is_bad_input(capsys):
    assert main(["simulate", "atlantis"]) == 2
    assert "atlantis" in capsys.readouterr().err


def test_slam_json_flags_and_plot(tmp_path, capsys):
    out = tmp_path / "l.toml"
    main(["simulate", "lobby", "--out", str(out)])
    capsys.readouterr()
    assert main(["slam", str(out), "--json", "--steps", "5", "--no-landmarks", "--plot", str(tmp_path / "p.png")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["steps"] == 5 and len(doc["poses"]) == 5 and doc["landmarks"] == []
    assert doc["stats"]["cycles"] == 0 and (tmp_path / "p.png").stat().st_size > 0
    sc = read_scenario(out)
    for p, t in zip(doc["poses"], sc.truth.poses):
        assert p["x"][0] <= t[0] <= p["x"][1] and p["y"][0] <= t[1] <= p["y"][1]
    assert main(["slam", str(out), "--plot", str(tmp_path / "p.gif")]) == 2


def test_slam_table_says_truth_inside(tmp_path, capsys):
    out = tmp_path / "l.toml"
    main(["simulate", "lobby", "--out", str(out)])
    capsys.readouterr()
    assert main(["slam", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count(" yes") == 8 + 8 and " NO" not in text
