"""The URDF models solve to their independently known solutions."""

import tomllib

import numpy as np

from tests.helpers import mechanism_reference as ref
from tests.helpers.mechanisms import MODELS, check_modes, in_cluster, midpoint, solved


def test_planar_3r_ik_two_solutions():
    model, mech, result = solved("robots/planar-3r-ik.toml")
    assert model.store.names == ["shoulder", "elbow", "wrist"]
    data = tomllib.loads((MODELS / "robots/planar-3r-ik.toml").read_text())
    pose = data["closures"][0]
    sols = ref.planar_3r_ik(pose["xyz"][0], pose["xyz"][1], pose["rpy"][2])
    assert any(np.allclose(s, [0.3, 0.9, -0.6]) for s in sols)  # the target's own configuration
    check_modes(mech, result, sols)


def test_four_bar_urdf_agrees_with_linkage():
    _, mech_u, res_u = solved("robots/four-bar-urdf.toml")
    _, mech_l, res_l = solved("linkages/four-bar.toml")
    assert [j.name for j in mech_u.joints] == [j.name for j in mech_l.joints] == ["A", "B", "O4"]
    modes = ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0)
    check_modes(mech_u, res_u, modes)
    mids_u = sorted(tuple(ref.wrap(midpoint(c))) for c in res_u.solutions)
    mids_l = sorted(tuple(ref.wrap(midpoint(c))) for c in res_l.solutions)
    assert np.allclose(mids_u, mids_l, atol=1e-9)


def test_puma_fk_of_urdf_matches_dh():
    """The URDF, read by cuik, has the forward kinematics of Craig's parameters."""
    from cuik.app.loading import load_model

    mech = load_model(MODELS / "robots/puma560-ik.toml").extra["mechanism"]
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-3, 3, 6)
        assert np.allclose(mech.frames(q)["tool0"], ref.puma_fk(q), atol=1e-12)


def test_puma_ik_eight_solutions():
    data = tomllib.loads((MODELS / "robots/puma560-ik.toml").read_text())
    pose = data["closures"][0]
    target = ref.rpy_matrix(pose["xyz"], pose["rpy"])
    sols = ref.puma_ik(target)
    assert len(sols) == 8
    for s in sols:
        assert np.abs(ref.puma_fk(s) - target).max() < 1e-9
    assert any(np.allclose(s, [0.4, -0.6, 0.3, 0.8, 1.1, -0.5]) for s in sols)
    model, mech, result = solved("robots/puma560-ik.toml")
    assert model.store.names == [f"joint{i}" for i in range(1, 7)]
    check_modes(mech, result, sols)


def test_general_axis_and_prismatic(tmp_path):
    """A slanted revolute axis and a prismatic joint: cuik's FK equals Rodrigues' formula."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="r" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="1 2 2"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="p" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>""")
    model = tmp_path / "arm.toml"
    model.write_text('kind = "urdf"\nurdf = "arm.urdf"\n[[closures]]\ntype = "pose"\nlink = "l2"\n'
                     'xyz = [0.4, 0.5, 0.6]\n')
    from cuik.app.loading import load_model

    mech = load_model(model).extra["mechanism"]
    q, d = 0.7, 0.3
    a = np.array([1.0, 2.0, 2.0]) / 3.0
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    rot = np.eye(4)
    rot[:3, :3] = np.eye(3) + np.sin(q) * k + (1 - np.cos(q)) * k @ k
    slide = ref.trans(0.5, 0, 0) @ ref.trans(0, d / np.sqrt(2), d / np.sqrt(2))
    expect = ref.rpy_matrix([0.1, 0.2, 0.3], [0.3, -0.2, 0.5]) @ rot @ slide
    assert np.allclose(mech.frames([q, d])["l2"], expect, atol=1e-12)


def test_puma_two_joints_over_determined_float_target():
    """The float pose of q with joints 3-6 held at q is solved by q's joint1, joint2, and only by them."""
    data = tomllib.loads((MODELS / "robots/puma560-two-joints.toml").read_text())
    q = [1.525, 1.54] + [data["fixed"][f"joint{i}"] for i in range(3, 7)]
    pose = data["closures"][0]
    assert np.abs(ref.rpy_matrix(pose["xyz"], pose["rpy"]) - ref.puma_fk(q)).max() < 1e-15
    model, mech, result = solved("robots/puma560-two-joints.toml")
    assert model.store.names[:2] == ["joint1", "joint2"]
    assert mech.dof == 2 - 6  # two joints against a spatial pose: the slacks are no degrees of freedom
    assert len(result.solutions) == 1
    assert in_cluster(result.solutions[0], q[:2] + [0.0] * 6, [j.kind for j in mech.joints])
    assert mech.loop_residual(midpoint(result.solutions[0])) < 1e-9
