"""Bad linkage and URDF input: a one-line ModelError naming the file and the field; exit 2."""

import shutil
from pathlib import Path

import pytest

from cuik.app.loading import load_model
from cuik.core.errors import ModelError
from tests.helpers.mechanisms import MODELS

FOUR_BAR = (MODELS / "linkages/four-bar.toml").read_text()


def write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def error(path) -> ModelError:
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    assert "\n" not in str(err)
    assert err.file == str(path)
    return err


def test_unknown_body(tmp_path):
    text = FOUR_BAR.replace('ground = "ground"', 'ground = "ground"\nbodies = ["ground", "crank", "coupler", "rocker"]')
    text = text.replace('bodies = ["coupler", "rocker"]', 'bodies = ["coupler", "rockr"]')
    err = error(write(tmp_path, text))
    assert "rockr" in err.message and err.field.endswith(".bodies")


def test_unknown_field(tmp_path):
    err = error(write(tmp_path, FOUR_BAR.replace("angle = 0.7", "angel = 0.7")))
    assert "angel" in err.message and "angel" in err.field


def test_unknown_top_field(tmp_path):
    err = error(write(tmp_path, "colour = 3\n" + FOUR_BAR))
    assert err.field == "colour"


def test_empty_range(tmp_path):
    text = FOUR_BAR.replace('points = [[3.5, 0.0], [0.0, 0.0]]',
                            'points = [[3.5, 0.0], [0.0, 0.0]]\nrange = [1.0, -1.0]')
    err = error(write(tmp_path, text))
    assert "empty range" in err.message and err.field.endswith(".range")


def test_bad_joint_type(tmp_path):
    err = error(write(tmp_path, FOUR_BAR.replace('type = "revolute"', 'type = "spherical"', 1)))
    assert err.field.endswith(".type")


def test_body_on_no_loop(tmp_path):
    text = FOUR_BAR + ('\n[[joints]]\nname = "P"\ntype = "revolute"\nbodies = ["rocker", "pendulum"]\n'
                       'points = [[1.0, 0.0], [0.0, 0.0]]\n')
    err = error(write(tmp_path, text))
    assert "pendulum" in err.message and err.field == "joints"


def test_body_not_connected_to_ground(tmp_path):
    text = FOUR_BAR + ('\n[[joints]]\nname = "P"\ntype = "revolute"\nbodies = ["u", "v"]\n'
                       '\n[[joints]]\nname = "Q"\ntype = "revolute"\nbodies = ["v", "u"]\n'
                       'points = [[1.0, 0.0], [0.0, 1.0]]\n')
    err = error(write(tmp_path, text))
    assert "not connected" in err.message


def test_prismatic_needs_range_or_offset(tmp_path):
    text = (MODELS / "linkages/slider-crank.toml").read_text().replace("range = [-5.0, 5.0]", "")
    err = error(write(tmp_path, text))
    assert err.field.endswith(".range")


def test_nan_point(tmp_path):
    err = error(write(tmp_path, FOUR_BAR.replace("[[3.0, 0.0], [4.0, 0.0]]", "[[nan, 0.0], [4.0, 0.0]]")))
    assert "points" in err.field


# -- URDF ----------------------------------------------------------------------------

def urdf_model(tmp_path, toml: str, urdf: str = "planar3r.urdf") -> Path:
    shutil.copy(MODELS / "robots" / urdf, tmp_path / urdf)
    return write(tmp_path, toml)


IK = (MODELS / "robots/planar-3r-ik.toml").read_text()


def test_missing_urdf_file(tmp_path):
    err = error(write(tmp_path, IK))  # planar3r.urdf not copied next to it
    assert err.field == "urdf" and "planar3r.urdf" in err.message


def test_closure_names_unknown_link(tmp_path):
    err = error(urdf_model(tmp_path, IK.replace('link = "tool"', 'link = "gripper"')))
    assert "gripper" in err.message and err.field == "closures[0].link"


def test_joint_closure_unknown_link(tmp_path):
    text = (MODELS / "robots/four-bar-urdf.toml").read_text().replace('child = "o4_pivot"', 'child = "o5_pivot"')
    err = error(urdf_model(tmp_path, text, "fourbar.urdf"))
    assert "o5_pivot" in err.message and err.field == "closures[0].child"


def test_unknown_closure_field(tmp_path):
    err = error(urdf_model(tmp_path, IK.replace('base = "base_link"', 'bsae = "base_link"')))
    assert err.field == "closures[0].bsae"


def test_fixed_names_unknown_joint(tmp_path):
    err = error(urdf_model(tmp_path, IK + "\n[fixed]\nknee = 0.3\n"))
    assert err.field == "fixed.knee"


def test_joint_on_no_loop(tmp_path):
    text = IK.replace('link = "tool"', 'link = "link2"')  # the wrist is then free
    err = error(urdf_model(tmp_path, text))
    assert "wrist" in err.message


def test_bad_urdf_xml(tmp_path):
    (tmp_path / "planar3r.urdf").write_text("<robot name='x'><link name='a'>")
    err = error(write(tmp_path, IK))
    assert err.field == "urdf"


def test_cli_exit_2(tmp_path, capsys):
    from cuik.__main__ import main

    path = write(tmp_path, IK)
    assert main(["solve", str(path)]) == 2
    out = capsys.readouterr()
    assert len(out.err.strip().splitlines()) == 1 and "urdf" in out.err
