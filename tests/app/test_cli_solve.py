"""The `cuik` command: JSON documents, exit codes, and one-line errors for bad input."""

import json
import math
import subprocess
import sys

import pytest

from cuik.app.cli import main
from tests.helpers import MODELS, in_some_box


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json_document(capsys):
    code, out, err = run(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--json"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert doc["model"] == "circle-meets-parabola"
    assert doc["variables"] == ["x", "y"]
    assert doc["bisect"] is True and doc["epsilon"] == 1e-8
    assert len(doc["solutions"]) == 2
    x2 = (1 + math.sqrt(13)) / 2
    for s in (-1, 1):
        assert in_some_box([s * math.sqrt(x2), x2 - 1], [sol["box"] for sol in doc["solutions"]])
    for sol in doc["solutions"]:
        assert sol["certified"] is True and sol["boxes"] >= 1
    assert doc["unfinished"] == []
    assert {"boxes_processed", "bisections", "seconds"} <= set(doc["stats"])


def test_epsilon_flag_overrides_model(capsys):
    code, out, _ = run(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--json",
                        "--epsilon", "1e-3"], capsys)
    assert json.loads(out)["epsilon"] == 1e-3


def test_no_bisect_gives_one_box(capsys):
    code, out, _ = run(["solve", str(MODELS / "equations" / "3rpr.toml"), "--json", "--no-bisect"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["bisect"] is False and len(doc["solutions"]) == 1


def test_compare_json_runs(capsys):
    code, out, _ = run(["compare", str(MODELS / "equations" / "3rpr.toml"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0
    r1, r2 = doc["runs"]
    assert r1["bisect"] is False and len(r1["solutions"]) == 1
    assert r2["bisect"] is True and len(r2["solutions"]) == 6


def test_compare_table(capsys):
    code, out, _ = run(["compare", str(MODELS / "equations" / "circle-parabola.toml")], capsys)
    assert code == 0 and "prune only" in out and "cluster 2" in out


def test_infeasible_exit_1(capsys):
    code, out, _ = run(["solve", str(MODELS / "equations" / "two-circles-apart.toml"), "--json"], capsys)
    assert code == 1 and json.loads(out)["solutions"] == []


def test_limit_exit_3(capsys):
    code, out, _ = run(["solve", str(MODELS / "equations" / "3rpr.toml"), "--json", "--max-boxes", "3"], capsys)
    doc = json.loads(out)
    assert code == 3 and doc["unfinished"]


def test_timeout_exit_3(capsys, tmp_path):
    # a curve held to epsilon (no manifold boxes): the search never ends on its own
    path = tmp_path / "ellipse.toml"
    path.write_text('kind = "equations"\nequations = ["x^2 + 4*y^2 = 1"]\n[variables]\nx = [-2, 2]\n'
                    'y = [-2, 2]\n[solve]\nmanifold = false\n', encoding="utf-8")
    code, out, _ = run(["solve", str(path), "--json", "--timeout", "0.5"], capsys)
    doc = json.loads(out)
    assert code == 3 and doc["unfinished"] and doc["status"] == "limit"


def test_equations_command(capsys):
    code, out, _ = run(["equations", str(MODELS / "equations" / "circle-parabola.toml")], capsys)
    assert code == 0 and "x in [-3, 3]" in out and "= 0" in out
    code, out, _ = run(["equations", str(MODELS / "equations" / "circle-parabola.toml"), "--json"], capsys)
    doc = json.loads(out)
    assert [u["name"] for u in doc["unknowns"]] == ["x", "y"] and len(doc["equations"]) == 2


BAD = {
    "syntax": ('kind = "equations"\nequations = ["x = 1"\n', "TOML syntax error"),
    "unknown-field": ('kind = "equations"\nequations = ["x = 1"]\ncolour = 3\n[variables]\nx = [0, 2]\n',
                      "unknown field 'colour'"),
    "empty-range": ('kind = "equations"\nequations = ["x = 1"]\n[variables]\nx = [3, 1]\n', "variables.x"),
    "nan": ('kind = "equations"\nequations = ["x = 1"]\n[variables]\nx = [nan, 1]\n', "NaN"),
    "no-parse": ('kind = "equations"\nequations = ["x = = 1"]\n[variables]\nx = [0, 2]\n', "equations[0]"),
    "unknown-name": ('kind = "equations"\nequations = ["x = z"]\n[variables]\nx = [0, 2]\n', "unknown name 'z'"),
    "unknown-function": ('kind = "equations"\nequations = ["foo(x) = 1"]\n[variables]\nx = [0, 2]\n',
                         "unknown function"),
    "unknown-kind": ('kind = "spaceship"\n', "kind"),
    "no-kind": ('name = "x"\n', "missing field 'kind'"),
    "three-elements": ('kind = "equations"\nequations = ["x = 1"]\n[variables]\nx = [0, 1, 2]\n', "two elements"),
    "bad-epsilon": ('kind = "equations"\nequations = ["x = 1"]\n[variables]\nx = [0, 2]\n[solve]\nepsilon = -1\n',
                    "solve.epsilon"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_one_line_exit_2(case, tmp_path, capsys):
    text, needle = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    code, out, err = run(["solve", str(path)], capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and needle in lines[0]


def test_missing_file(capsys, tmp_path):
    code, out, err = run(["solve", str(tmp_path / "nope.toml")], capsys)
    assert code == 2 and "no such file" in err and len(err.strip().splitlines()) == 1


def test_injection_is_refused_never_run(tmp_path, capsys):
    marker = tmp_path / "pwned"
    eq = f"__import__('os').system('touch {marker}')"
    path = tmp_path / "evil.toml"
    path.write_text(f'kind = "equations"\nequations = ["{eq}"]\n[variables]\nx = [0, 1]\n')
    code, out, err = run(["solve", str(path)], capsys)
    assert code == 2 and "equations[0]" in err
    assert not marker.exists()


@pytest.mark.parametrize("flags", [["--epsilon", "abc"], ["--epsilon", "0"], ["--max-boxes", "-3"],
                                   ["--timeout", "soon"], ["--frobnicate"], ["--lp", "always"]])
def test_bad_flags_exit_2(flags, capsys):
    code, out, err = run(["solve", str(MODELS / "equations" / "circle-parabola.toml")] + flags, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("mode", ["on", "off", "auto"])
def test_lp_flag(mode, capsys):
    # --lp on: the X-Taylor LP on every box (stats say how many); off and auto (a solve
    # far shorter than the rule's start): none; the same two certified roots either way
    code, out, _ = run(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--json", "--lp", mode], capsys)
    doc = json.loads(out)
    assert code == 0 and len(doc["solutions"]) == 2 and all(s["certified"] for s in doc["solutions"])
    assert ("lp_boxes" in doc["stats"]) == (mode == "on")


def test_console_script_subprocess():
    """The installed entry point: exit status and JSON on stdout only."""
    proc = subprocess.run([sys.executable, "-m", "cuik", "solve",
                           str(MODELS / "equations" / "circle-parabola.toml"), "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert len(json.loads(proc.stdout)["solutions"]) == 2


def test_equations_of_a_slam_scenario(capsys):
    """Every cycle of the lobby's graph is a planar loop: 3 primary equations and 1 more."""
    code, out, _ = run(["equations", str(MODELS / "slam" / "lobby.toml"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0
    primary = [e for e in doc["equations"] if e["primary"]]
    assert len(primary) == 3 * (len(doc["equations"]) - len(primary))
    assert all(u["name"].split(".")[-1] in ("x", "y", "t") for u in doc["unknowns"])


def test_solve_refuses_a_slam_scenario(capsys):
    code, out, err = run(["solve", str(MODELS / "slam" / "lobby.toml")], capsys)
    assert code == 2 and "cuik slam" in err


# -- Minibex files and inequalities --------------------------------------------------------

X2 = (1 + math.sqrt(13)) / 2   # circle x² + y² = 4 meets y = x² - 1 at x = ±√X2, y = X2 - 1


def test_solve_minibex_file(capsys):
    code, out, _ = run(["solve", str(MODELS / "minibex" / "circle-parabola.bch"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["model"] == "circle-parabola" and doc["variables"] == ["p(1)", "p(2)"]
    assert len(doc["solutions"]) == 1 and doc["solutions"][0]["certified"] is True
    assert in_some_box([math.sqrt(X2), X2 - 1], [s["box"] for s in doc["solutions"]])


def test_equations_and_compare_of_a_minibex_file(capsys):
    code, out, _ = run(["equations", str(MODELS / "minibex" / "circle-parabola.bch"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and [e["relation"] for e in doc["equations"]] == ["=", "=", "<="]
    assert [e["primary"] for e in doc["equations"]] == [True, True, False]
    assert doc["unknowns"][0] == {"name": "p(1)", "range": [-3.0, 3.0]}
    code, out, _ = run(["equations", str(MODELS / "minibex" / "circle-parabola.bch")], capsys)
    assert code == 0 and "-p(1) <= 0" in out and "1 inequality" in out
    code, out, _ = run(["compare", str(MODELS / "minibex" / "circle-parabola.bch"), "--json"], capsys)
    runs = json.loads(out)["runs"]
    assert code == 0 and len(runs[0]["solutions"]) == 1 and len(runs[1]["solutions"]) == 1


def test_unsupported_minibex_exit_2_one_line(tmp_path, capsys):
    path = tmp_path / "loop.bch"
    path.write_text("Variables\n  x[3] in [0, 1];\nConstraints\n  for i=1:3;\n    x(i) <= 1;\n  end\nend\n")
    code, out, err = run(["solve", str(path)], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1
    assert lines[0] == f"cuik: {path}: line 4: unsupported construct: a 'for' loop " \
                       "(not in the Minibex subset cuik reads; see docs/minibex.md)"


def test_solve_inequality_toml_model(capsys):
    code, out, _ = run(["solve", str(MODELS / "equations" / "circle-parabola-right.toml"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and len(doc["solutions"]) == 1 and doc["solutions"][0]["certified"] is True
    assert in_some_box([math.sqrt(X2), X2 - 1], [s["box"] for s in doc["solutions"]])
    assert not in_some_box([-math.sqrt(X2), X2 - 1], [s["box"] for s in doc["solutions"]])


@pytest.mark.parametrize("relation, kept", [(">=", 1), ("<=", -1)])
def test_inequality_written_in_a_toml_model(relation, kept, tmp_path, capsys):
    path = tmp_path / "half.toml"
    path.write_text('kind = "equations"\nequations = ["x^2 + y^2 = 4", "y = x^2 - 1", '
                    f'"x {relation} 0"]\n[variables]\nx = [-3, 3]\ny = [-3, 3]\n')
    code, out, _ = run(["solve", str(path), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and len(doc["solutions"]) == 1 and doc["solutions"][0]["certified"]
    assert in_some_box([kept * math.sqrt(X2), X2 - 1], [s["box"] for s in doc["solutions"]])


def test_strict_inequality_in_a_toml_model_exit_2(tmp_path, capsys):
    path = tmp_path / "strict.toml"
    path.write_text('kind = "equations"\nequations = ["x < 1"]\n[variables]\nx = [0, 2]\n')
    code, out, err = run(["solve", str(path)], capsys)
    assert code == 2 and "equations[0]" in err and "strict inequality" in err


def test_an_endless_or_huge_model_file_is_refused_in_one_line(capsys, tmp_path):
    # /dev/zero never ends: a model file is read up to a size cap, then refused
    import os

    if os.path.exists("/dev/zero"):
        for command in ("solve", "equations", "slam"):
            assert main([command, "/dev/zero"]) == 2
            err = capsys.readouterr().err
            # cuik slam looks at the first bytes first (a pose graph is streamed): binary
            assert ("larger than" in err or "a binary file" in err) and err.count("\n") == 1
    big = tmp_path / "big.bch"
    big.write_bytes(b"\0" * (64 * 2**20 + 1))
    assert main(["solve", str(big)]) == 2
    assert "larger than" in capsys.readouterr().err


def test_a_ctrl_c_while_the_document_is_written_loses_nothing(capsys, monkeypatch):
    """SIGINT while the JSON is being made (found by the slow SIGINT tests: exit 3,
    "cuik: interrupted" and nothing on stdout, every box lost): it waits until the
    document is written."""
    import signal

    from cuik.app import jsonio

    made = jsonio.result_to_json

    def interrupted_midway(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)   # a real Ctrl-C, now
        return made(*args, **kwargs)

    monkeypatch.setattr(jsonio, "result_to_json", interrupted_midway)
    code, out, err = run(["solve", str(MODELS / "equations" / "circle-parabola.toml"), "--json"], capsys)
    doc = json.loads(out)
    assert code == 0 and len(doc["solutions"]) == 2 and "interrupted" not in err
