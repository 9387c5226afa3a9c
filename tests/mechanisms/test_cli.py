"""The CLI on mechanism models: ``solve --json``, ``--plot``, ``equations``."""

import json

from tests.helpers import mechanism_reference as ref
from tests.helpers.mechanisms import MODELS, in_cluster


def test_solve_json_four_bar(capsys):
    from cuik.__main__ import main

    assert main(["solve", str(MODELS / "linkages/four-bar.toml"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["variables"] == ["A", "B", "O4"]
    assert len(doc["solutions"]) == 2

    class C:  # a cluster from its JSON box
        def __init__(self, box):
            self.lo = [b[0] for b in box]
            self.hi = [b[1] for b in box]

    for q in ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0):
        assert sum(in_cluster(C(s["box"]), q, ["angle"] * 3) for s in doc["solutions"]) == 1


def test_plot_svg(tmp_path, capsys):
    from cuik.__main__ import main

    out = tmp_path / "modes.svg"
    assert main(["solve", str(MODELS / "linkages/slider-crank.toml"), "--plot", str(out)]) == 0
    assert out.read_text().lstrip().startswith("<?xml")


def test_equations_lists_unknowns(capsys):
    from cuik.__main__ import main

    assert main(["equations", str(MODELS / "robots/planar-3r-ik.toml")]) == 0
    out = capsys.readouterr().out
    for name in ("shoulder", "elbow", "wrist"):
        assert name in out
