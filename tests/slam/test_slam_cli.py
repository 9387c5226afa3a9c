"""The slam and simulate commands."""

import json

import pytest

from cuik.__main__ import main
from slam.scenario import read_scenario
from slam.simulate import lobby
from tests.helpers import MODELS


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


def _doc(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_slam_variant_flags(tmp_path, capsys):
    out = tmp_path / "l.toml"
    main(["simulate", "lobby", "--out", str(out)])
    capsys.readouterr()
    full = _doc(capsys, ["slam", str(out), "--json"])
    open_path = _doc(capsys, ["slam", str(out), "--json", "--no-closure"])
    dropped = _doc(capsys, ["slam", str(out), "--json", "--drop", "8:door2"])
    assert open_path["poses"] == dropped["poses"] and open_path["stats"]["cycles"] == full["stats"]["cycles"] - 1
    w = lambda d, k: d["poses"][k]["x"][1] - d["poses"][k]["x"][0]
    assert w(open_path, 7) > 5 * w(full, 7)
    alone = _doc(capsys, ["slam", str(out), "--json", "--only", "door2"])
    assert [lm["name"] for lm in alone["landmarks"]] == ["door2"] and alone["stats"]["cycles"] == 1
    # two drops, and a gap wide enough to keep the closure
    two = _doc(capsys, ["slam", str(out), "--json", "--drop", "8:door2", "--drop", "8:door1"])
    assert two["stats"]["cycles"] == full["stats"]["cycles"] - 2
    kept = _doc(capsys, ["slam", str(out), "--json", "--no-closure", "--closure-gap", "7"])
    assert kept["poses"] == full["poses"]


def test_slam_variant_flags_bad_input(tmp_path, capsys):
    out = tmp_path / "l.toml"
    main(["simulate", "lobby", "--out", str(out)])
    capsys.readouterr()
    for argv in (["--drop", "8door2"], ["--drop", "x:door2"], ["--drop", "0:door2"],
                 ["--drop", "3:door2"], ["--only", "atlantis"], ["--closure-gap", "3"],
                 ["--no-closure", "--closure-gap", "0"]):
        assert main(["slam", str(out), *argv]) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err and "Traceback" not in err, argv
        flag = [a for a in argv if a.startswith("--")][-1]
        assert flag in err and len(err.splitlines()) == 1, argv


def test_the_library_names_no_flag(tmp_path):
    """slam.select and slam.plot raise neutral errors; the command puts the flag on them."""
    from cuik.core.errors import CuikInputError
    from slam.plot import draw
    from slam.select import SelectionError, left_out
    sc = lobby(1)
    for options, argument in (({"drop": [(3, "door2")]}, "drop"), ({"only": ["atlantis"]}, "only"),
                              ({"no_closure": True, "closure_gap": 0}, "closure_gap")):
        with pytest.raises(SelectionError) as err:
            left_out(sc, **options)
        assert err.value.argument == argument and "--" not in str(err.value)
    with pytest.raises(CuikInputError) as err:
        draw([([], [])], tmp_path / "p.gif")
    assert err.value.field is None and "--" not in str(err.value)


def test_figures_use_the_command_flags():
    from slam.figures import configurations, run
    from slam.select import left_out
    sc = lobby(1)
    assert left_out(sc, no_closure=True) == {(8, "door2")}
    s = run(sc, configurations()["closed loop alone"])
    assert s.cycles == 1 and {r.landmark for r in s.links} == {None, "door2"}


def test_ctrl_c_reports_the_steps_done(monkeypatch, capsys):
    """An interrupt in the middle of a run keeps the boxes of the steps already done."""
    from slam.online import SlamSession

    real = SlamSession.add_step
    calls = {"n": 0}

    def interrupted(self, step, noise=None):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real(self, step, noise)

    monkeypatch.setattr(SlamSession, "add_step", interrupted)
    scenario = MODELS / "slam" / "lobby.toml"
    code = main(["slam", str(scenario), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 3 and doc["steps"] == 3 and doc["stats"]["complete"] is False
    assert [p["name"] for p in doc["poses"]] == ["1", "2", "3"]
