"""Files of another format are named as such (issue 20, item 5): one line, exit 2,
the file and its line, not a TOML syntax error."""

import pytest

from cuik.__main__ import main

CASES = {
    # GTSAM's Plaza2_TD.txt: time, sensor, beacon, range
    "Plaza2_TD.txt": ("3.858e+003 2 5 6.546e+000\n3.858e+003 2 5 6.612e+000\n3.858e+003 2 6 3.587e+000\n",
                      "range-only observations are not supported"),
    # its dead reckoning: time, distance, turn
    "Plaza1_DR.txt": ("3.857e+003 2.348e-004 -5.2e-005\n3.857e+003 2.724e-004 2.6e-005\n",
                      "range-only observations are not supported"),
    # ISAM2_GT_city10000.txt: x y theta per line
    "ISAM2_GT_city10000.txt": ("-1.8e-22 5.4e-22 -1.2e-20\n1 4.7e-07 4.2e-07\n2 1.1e-06 -2.1e-07\n",
                               "a ground-truth file"),
    # 5pointExample1.txt: BAL, cameras points observations, then the observations
    "5pointExample1.txt": ("2 5 10\n\n0 0 0 -0\n1 0 -6.1e-18 -0.1\n0 1 0.1 0.2\n",
                           "a bundle-adjustment file"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_another_format_is_named(tmp_path, capsys, name):
    text, words = CASES[name]
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    assert main(["slam", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and name in err and "line 1" in err
    assert "TOML syntax" not in err
    if name == "ISAM2_GT_city10000.txt":
        assert "not a pose graph" in err


def test_a_toml_scenario_with_a_syntax_error_is_still_one(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text("kind = \"slam\"\n[[steps]\n", encoding="utf-8")
    assert main(["slam", str(path)]) == 2
    assert "TOML" in capsys.readouterr().err
