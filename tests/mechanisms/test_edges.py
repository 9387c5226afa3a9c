"""Mechanism input at the edges (issue 10, rows 8, 9 and 13, and pose tolerances).

Huge ranges and lengths, angles of many turns, URDFs that are not a tree, and
inverse-kinematics targets given in floats for over-determined chains: each is
solved to its closed-form answer or refused in one line naming the file and
the field.
"""

import json
import math
import shutil
import warnings
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik import solve
from cuik.app.loading import load_model
from cuik.core.errors import ModelError
from tests.helpers import mechanism_reference as ref
from tests.helpers.mechanisms import MODELS, check_modes, in_cluster

FOUR_BAR = (MODELS / "linkages/four-bar.toml").read_text()
SLIDER = (MODELS / "linkages/slider-crank.toml").read_text()
IK = (MODELS / "robots/planar-3r-ik.toml").read_text()
ARM = (MODELS / "robots/planar3r.urdf").read_text()
#: a solve that ran away before these fixes stops here, and the test fails
LIMIT = {"timeout": 20.0}


def write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def solve_file(path, **options):
    model = load_model(path)
    return model, model.extra["mechanism"], solve(model.store, **{**model.solve_options, **LIMIT, **options})


def error(path) -> ModelError:
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    assert "\n" not in str(err) and err.file == str(path)
    return err


def cli(args, capsys):
    from cuik.__main__ import main

    code = main([str(a) for a in args])
    return code, capsys.readouterr()


# -- row 8: ranges and lengths that large ----------------------------------------------

def with_range_on_b(text, rng):
    return text.replace("points = [[3.5, 0.0], [0.0, 0.0]]", f"points = [[3.5, 0.0], [0.0, 0.0]]\nrange = {rng}")


@pytest.mark.parametrize("rng", ["[-1e308, 1e308]", "[-1.7976931348623157e308, 1.7976931348623157e308]",
                                 "[-7.0, 7.0]"])
def test_revolute_range_of_a_turn_or_more_is_the_circle(tmp_path, rng):
    """Each assembly mode once (the closed form), however many turns the range spans."""
    _, mech, result = solve_file(write(tmp_path, with_range_on_b(FOUR_BAR, rng)))
    check_modes(mech, result, ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0))


def solved_json(path, capsys) -> dict:
    """``cuik solve --json`` of ``path``: exit 0, nothing on stderr, the JSON document."""
    code, out = cli(["solve", path, "--json", "--timeout", "20"], capsys)
    assert code == 0 and out.err == "", out.err
    return json.loads(out.out)


def json_modes(doc, references):
    """Each reference configuration in exactly one certified JSON solution box."""
    assert doc["status"] == "solved" and len(doc["solutions"]) == len(references)
    for q in references:
        hits = [s for s in doc["solutions"]
                if in_cluster(SimpleNamespace(lo=[b[0] for b in s["box"]], hi=[b[1] for b in s["box"]]),
                              q, ["angle"] * len(q))]
        assert len(hits) == 1 and hits[0]["certified"]


def test_huge_revolute_range_on_the_cli_solves(tmp_path, capsys):
    doc = solved_json(write(tmp_path, with_range_on_b(FOUR_BAR, "[-1e308, 1e308]")), capsys)
    json_modes(doc, ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0))


def test_huge_prismatic_range_is_refused_in_one_line(tmp_path, capsys):
    path = write(tmp_path, SLIDER.replace("range = [-5.0, 5.0]", "range = [-1e308, 1e308]"))
    err = error(path)
    assert err.field == "joints[3] (S).range" and "1e+308" in err.message
    code, out = cli(["solve", path], capsys)
    assert code == 2 and out.out == "" and len(out.err.strip().splitlines()) == 1


@pytest.mark.parametrize("old, new, field", [
    # the slider's pin and the ground's point both moved 1e20 along x: the same slider-crank, whose
    # loop constants lost every digit to cancellation (a false "no solution" before)
    ("points = [[0.0, 0.5], [0.0, 0.0]]", "points = [[1e20, 0.5], [1e20, 0.0]]", "joints[3] (S).points[0][0]"),
    ("points = [[1.0, 0.0], [0.0, 0.0]]", "points = [[1e308, 0.0], [0.0, 0.0]]", "joints[1] (A).points[0][0]"),
])
def test_huge_lengths_are_refused(tmp_path, old, new, field):
    err = error(write(tmp_path, SLIDER.replace(old, new)))
    assert err.field == field and "at most" in err.message


def test_huge_offset_is_refused(tmp_path):
    text = (MODELS / "linkages/3rpr.toml").read_text().replace("offset = 14.98", "offset = 1e300")
    err = error(write(tmp_path, text))
    assert err.field.endswith(".offset")


def test_describe_never_overflows():
    """The midpoint of a huge box is finite: no overflow warning, no math domain error."""
    mech = load_model(MODELS / "linkages/slider-crank.toml").extra["mechanism"]
    big = 1.7976931348623157e308
    cluster = SimpleNamespace(lo=[-3.0, -3.0, -big], hi=[3.0, 3.0, big], certified=False, boxes=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lines = mech.describe(SimpleNamespace(solutions=[cluster]))
    assert "S = 0 ± 1.8e+308" in lines[0]


# -- row 9: angles of many turns ------------------------------------------------------

def principal(theta):
    """``theta`` as a model file writes it, the decimal ``repr(theta)``, modulo 2π (mpmath, with
    enough digits for its integer part): the readers take that decimal, not its float, and
    ``1e+300`` is 10^300, 5e283 from the float."""
    with mpmath.workdps(max(math.frexp(theta)[1] // 3, 0) + 40):
        x = mpmath.mpf(repr(theta))
        return float(mpmath.atan2(mpmath.sin(x), mpmath.cos(x)))


@pytest.mark.parametrize("theta", [1e300, -1e300, 7.0e22, 12.0])
def test_fixed_angle_of_many_turns(tmp_path, theta):
    """The four-bar with crank angle θ has the assembly modes of θ modulo 2π, found quickly."""
    _, mech, result = solve_file(write(tmp_path, FOUR_BAR.replace("angle = 0.7", f"angle = {theta!r}")))
    check_modes(mech, result, ref.four_bar(principal(theta), 1.5, 3.5, 3.0, 4.0))
    assert all(c.certified for c in result.solutions)


def test_fixed_angle_of_many_turns_on_the_cli(tmp_path, capsys):
    doc = solved_json(write(tmp_path, FOUR_BAR.replace("angle = 0.7", "angle = 1e300")), capsys)
    json_modes(doc, ref.four_bar(principal(1e300), 1.5, 3.5, 3.0, 4.0))


def test_prismatic_angle_of_many_turns(tmp_path):
    """A slider turned by 2πk + 0 is the plain slider-crank (k = 10^6: 2πk is no float)."""
    theta = 2 * math.pi * 1e6  # the float nearest 2π·10^6: its residue is tiny but not zero
    text = SLIDER.replace("angle = 0.0", f"angle = {theta!r}")
    _, mech, result = solve_file(write(tmp_path, text))
    residue = principal(theta)
    assert abs(residue) < 1e-9
    modes = ref.slider_crank(0.9, 1.0, 3.0, 0.5)
    assert len(result.solutions) == 2
    for cluster in result.solutions:
        assert mech.loop_residual((np.asarray(cluster.lo) + np.asarray(cluster.hi)) / 2) < 1e-9
    for q in modes:  # the slider's angle B moves by the residue, the rest by far less than 1e-7
        q = q + np.array([0.0, residue, 0.0])
        assert sum(in_cluster(c, q, ["angle", "angle", "length"], tol=1e-7) for c in result.solutions) == 1


def test_urdf_fixed_joint_of_many_turns(tmp_path):
    shutil.copy(MODELS / "robots/fourbar.urdf", tmp_path / "fourbar.urdf")
    text = (MODELS / "robots/four-bar-urdf.toml").read_text().replace("O2 = 0.7", "O2 = 1e300")
    _, mech, result = solve_file(write(tmp_path, text))
    check_modes(mech, result, ref.four_bar(principal(1e300), 1.5, 3.5, 3.0, 4.0))


def test_angle_range_far_from_zero_is_shifted(tmp_path):
    """A range [2πk - 3, 2πk + 3] holds both modes of the four-bar, found once each."""
    k = 10 ** 12
    lo, hi = 2 * math.pi * k - 3.0, 2 * math.pi * k + 3.0
    _, mech, result = solve_file(write(tmp_path, with_range_on_b(FOUR_BAR, f"[{lo!r}, {hi!r}]")))
    modes = ref.four_bar(0.7, 1.5, 3.5, 3.0, 4.0)
    assert all(abs(m[1]) < 2.5 for m in modes)  # B of both modes lies well inside the range modulo 2π
    check_modes(mech, result, modes)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e308, 1e308, allow_nan=False).filter(lambda t: abs(t) > 7.0))
def test_reduce_angle_agrees_with_the_c_library(theta):
    from mechanisms.values import angle_range, reduce_angle

    hi, lo = reduce_angle(theta)
    assert abs(hi) <= math.pi + 1e-15 and abs(lo) <= 1e-15
    assert abs(math.sin(hi) - math.sin(theta)) <= 4e-16 and abs(math.cos(hi) - math.cos(theta)) <= 4e-16
    a, b = angle_range(theta, theta)
    assert a <= hi <= b and b - a <= 2 * math.ulp(math.pi)


# -- row 13: URDFs that are not one tree -----------------------------------------------

def urdf_model(tmp_path, urdf_text, toml=IK):
    (tmp_path / "planar3r.urdf").write_text(urdf_text)
    return write(tmp_path, toml)


def add_joints(text):
    return ARM.replace("</robot>", text + "</robot>")


def test_urdf_loop_names_the_loop(tmp_path):
    err = error(urdf_model(tmp_path, add_joints(
        '<joint name="back" type="fixed"><parent link="tool"/><child link="base_link"/></joint>\n')))
    assert err.field == "urdf" and "loop" in err.message and "roots []" not in err.message
    for lk in ("base_link", "link1", "link2", "link3", "tool"):
        assert repr(lk) in err.message
    assert "closures" in err.message  # what to do instead


def test_urdf_missing_parent_link(tmp_path):
    err = error(urdf_model(tmp_path, ARM.replace('<parent link="link1"/>', '<parent link="link9"/>')))
    assert "'elbow'" in err.message and "'link9'" in err.message and "parent" in err.message
    assert "does not define" in err.message


def test_urdf_missing_child_link(tmp_path):
    err = error(urdf_model(tmp_path, ARM.replace('<child link="link2"/>', '<child link="link9"/>')))
    assert "'elbow'" in err.message and "'link9'" in err.message and "child" in err.message


def test_urdf_link_with_two_parents_is_refused(tmp_path):
    extra = ('<link name="extra"/>\n'
             '<joint name="j_extra" type="fixed"><parent link="base_link"/><child link="extra"/></joint>\n'
             '<joint name="second" type="revolute"><parent link="extra"/><child link="link2"/>'
             '<origin xyz="1.0 0 0"/><axis xyz="0 0 1"/>'
             '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n')
    err = error(urdf_model(tmp_path, add_joints(extra)))
    assert "'link2'" in err.message and "'elbow'" in err.message and "'second'" in err.message
    assert "tree" in err.message


def test_urdf_two_roots(tmp_path):
    err = error(urdf_model(tmp_path, ARM.replace('<link name="tool"/>', '<link name="tool"/><link name="orphan"/>')))
    assert "'base_link'" in err.message and "'orphan'" in err.message and "tree" in err.message


def test_urdf_joint_joining_a_link_to_itself(tmp_path):
    err = error(urdf_model(tmp_path, add_joints(
        '<joint name="self" type="fixed"><parent link="tool"/><child link="tool"/></joint>\n')))
    assert "'self'" in err.message and "both parent and child" in err.message


def test_urdf_directory(tmp_path, capsys):
    (tmp_path / "planar3r.urdf").mkdir()
    path = write(tmp_path, IK)
    err = error(path)
    assert err.field == "urdf" and "directory" in err.message and "no such" not in err.message
    code, out = cli(["solve", path], capsys)
    assert code == 2 and len(out.err.strip().splitlines()) == 1


def test_urdf_missing_file_says_where_it_looked(tmp_path):
    err = error(write(tmp_path, IK))
    assert "no such URDF file" in err.message and str(tmp_path / "planar3r.urdf") in err.message


# -- pose targets given in floats: the tolerance ----------------------------------------

#: PUMA 560 configurations whose float forward kinematics, with joints 1 and 2 free
#: and the others held, gave a target that the exact equations proved unreachable
OVER_DETERMINED = [
    [1.525, 1.54, 0.077, -1.071, -2.23, -0.583],
    [1.544, -1.736, 1.064, 1.738, -0.494, 0.266],
    [0.007, 0.954, 0.987, -2.471, -2.305, -1.755],
    [-1.432, -1.484, -2.255, -1.414, 0.505, 1.93],
]


def puma_two_joints(tmp_path, q, tolerance=None):
    """joint1, joint2 free, the others held at ``q``; the target: ``q``'s pose, in floats."""
    shutil.copy(MODELS / "robots/puma560.urdf", tmp_path / "puma560.urdf")
    xyz, rpy = ref.matrix_to_rpy(ref.puma_fk(q))
    fixed = "".join(f"joint{i} = {q[i - 1]!r}\n" for i in range(3, 7))
    tol = "" if tolerance is None else f"tolerance = {tolerance!r}\n"
    return write(tmp_path, f'kind = "urdf"\nurdf = "puma560.urdf"\n\n[fixed]\n{fixed}\n'
                           f'[[closures]]\ntype = "pose"\nlink = "tool0"\nxyz = {xyz!r}\nrpy = {rpy!r}\n{tol}')


@pytest.mark.parametrize("q", OVER_DETERMINED)
def test_over_determined_float_target_is_found(tmp_path, q):
    """Its own configuration solves it (to its rounding): one cluster holds ``q``, never "no solution"."""
    model, mech, result = solve_file(puma_two_joints(tmp_path, q))
    assert model.store.names[:2] == ["joint1", "joint2"] and len(model.store.names) == 8
    assert len(result.solutions) == 1
    kinds = [j.kind for j in mech.joints]
    assert in_cluster(result.solutions[0], list(q[:2]) + [0.0] * 6, kinds, tol=1e-7)


def test_tolerance_zero_keeps_the_target_exact(tmp_path):
    model = load_model(puma_two_joints(tmp_path, OVER_DETERMINED[0], tolerance=0.0))
    assert model.store.names == ["joint1", "joint2"]


def test_square_target_is_exact_by_default():
    model = load_model(MODELS / "robots/puma560-ik.toml")
    assert model.store.names == [f"joint{i}" for i in range(1, 7)]


def test_explicit_tolerance_on_a_square_target(tmp_path):
    """planar-3r-ik with a tolerance: the two closed-form solutions, each once."""
    shutil.copy(MODELS / "robots/planar3r.urdf", tmp_path / "planar3r.urdf")
    path = write(tmp_path, IK + "tolerance = 1e-9\n")
    model, mech, result = solve_file(path)
    assert model.store.names == ["shoulder", "elbow", "wrist", "tool.dx", "tool.dy", "tool.rz"]
    pose = {"x": 1.657890500161784, "y": 1.3234727121326382, "phi": 0.6}
    kinds = [j.kind for j in mech.joints]
    assert len(result.solutions) == 2
    for q in ref.planar_3r_ik(**pose):
        hits = [c for c in result.solutions if in_cluster(c, list(q) + [0.0] * 3, kinds, tol=1e-7)]
        assert len(hits) == 1


@pytest.mark.parametrize("value", ["-1e-9", "0.5", "nan", '"small"'])
def test_bad_tolerance(tmp_path, value):
    shutil.copy(MODELS / "robots/planar3r.urdf", tmp_path / "planar3r.urdf")
    err = error(write(tmp_path, IK + f"tolerance = {value}\n"))
    assert err.field == "closures[0].tolerance"
