"""Reading scenarios: the contract of kind = "slam", and bad input."""

import pytest

from cuik.__main__ import main
from cuik.core.errors import ModelError
from slam.scenario import read_scenario, to_toml
from slam.simulate import lobby

GOOD = """kind = "slam"
name = "tiny"
[noise]
odometry = [0.25, 0.25, 0.1]
observation = [0.025, 0.025, 0.01]
[[steps]]
observations = [ { landmark = "door1", pose = [3.2, 4.1, 1.5708] } ]
[[steps]]
odometry = [7.07, -2.93, 0.785]
observations = [ { landmark = "door1", pose = [2.0, 5.5, -1.2], noise = [0.05, 0.05, 0.01] } ]
"""


def write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_reads_every_field(tmp_path):
    s = read_scenario(write(tmp_path, GOOD))
    assert s.name == "tiny" and len(s.steps) == 2
    assert s.steps[0].odometry is None and s.steps[1].odometry == (7.07, -2.93, 0.785)
    assert s.steps[0].observations[0].noise == (0.025, 0.025, 0.01)
    assert s.steps[1].observations[0].noise == (0.05, 0.05, 0.01)


def test_round_trip_keeps_the_truth_exact(tmp_path):
    s = lobby(3)
    p = tmp_path / "l.toml"
    p.write_text(to_toml(s))
    r = read_scenario(p)
    assert r.truth.poses == [tuple(x) for x in s.truth.poses]
    assert r.steps[4].observations[0].pose == s.steps[4].observations[0].pose


@pytest.mark.parametrize("old,new,field", [
    ("odometry = [7.07, -2.93, 0.785]", "odometry = [7.07, -2.93]", "steps[1].odometry"),
    ("odometry = [0.25, 0.25, 0.1]", "odometry = [0.25, -0.25, 0.1]", "noise.odometry[1]"),
    ("noise = [0.05, 0.05, 0.01]", "noise = [0.05, 0.05, -0.01]", "steps[1].observations[0].noise[2]"),
    ('observations = [ { landmark = "door1", pose = [2.0',
     'observations = [ { landmark = "door1", pose = [1.0, 1.0, 0.0] }, { landmark = "door1", pose = [2.0',
     "steps[1].observations[1].landmark"),
    ('name = "tiny"', 'name = "tiny"\ncolour = "red"', "colour"),
    ("[[steps]]\nodometry", "[[steps]]\nspeed = 3\nodometry", "steps[1].speed"),
    ('{ landmark = "door1", pose = [3.2', '{ landmark = "door1", size = 2, pose = [3.2',
     "steps[0].observations[0].size"),
])
def test_bad_input_names_file_and_field(tmp_path, old, new, field, capsys):
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(ModelError) as err:
        read_scenario(p)
    assert err.value.field == field and err.value.file == str(p)
    assert main(["slam", str(p)]) == 2
    out = capsys.readouterr()
    assert out.out == "" and len(out.err.strip().splitlines()) == 1 and field in out.err


def test_step_one_has_no_odometry(tmp_path):
    p = write(tmp_path, GOOD.replace("[[steps]]\nobservations", "[[steps]]\nodometry = [1, 0, 0]\nobservations", 1))
    with pytest.raises(ModelError, match="reference frame"):
        read_scenario(p)
