"""The Panda's self-motion (issue 22, item 5): the curve of inverse-kinematics solutions of a
7-dof arm for one flange pose, traced by ``cuik trace`` and checked without cuik.

The forward kinematics here is read from the URDF directly (``Trans(xyz) Rz Ry Rx(rpy) Rz(q)``
per joint, numpy): every point of the trace puts the flange at the target pose to 1e-9, and a
numerical inverse kinematics (scipy's least squares inside the joint limits, from random
seeds) lands only on the traced curve: every converged solution lies in a certified step box
of the trace. The solve and the trace take a few minutes (marked slow); the model's target
itself is checked fast.
"""

from __future__ import annotations

import math
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tests.helpers.paths import MODELS

URDF = MODELS / "robots/panda.urdf"
MODEL = MODELS / "robots/panda-self-motion.toml"
Q0 = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]


def _rot(axis, a):
    c, s = math.cos(a), math.sin(a)
    R = np.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def _joints():
    out = []
    for j in ET.parse(URDF).getroot().findall("joint"):
        o = j.find("origin")
        xyz = [float(v) for v in o.get("xyz").split()]
        r, p, y = (float(v) for v in o.get("rpy").split())
        T = np.eye(4)
        T[:3, 3] = xyz
        limit = j.find("limit")
        out.append((T @ _rot("z", y) @ _rot("y", p) @ _rot("x", r), j.get("type") == "revolute",
                    j.find("child").get("link"),
                    None if limit is None else (float(limit.get("lower")), float(limit.get("upper")))))
    return out


JOINTS = _joints()
LIMITS = np.array([lim for _, rev, _, lim in JOINTS if rev])


def fk(q, link="panda_link8"):
    T, k = np.eye(4), 0
    for origin, revolute, child, _ in JOINTS:
        T = T @ origin
        if revolute:
            T = T @ _rot("z", q[k])
            k += 1
        if child == link:
            return T
    raise KeyError(link)


def target():
    data = tomllib.loads(MODEL.read_text())
    (c,) = data["closures"]
    roll, pitch, yaw = c["rpy"]
    T = _rot("z", yaw) @ _rot("y", pitch) @ _rot("x", roll)
    T[:3, 3] = c["xyz"]
    return T


def pose_error(q, T=None) -> float:
    T = target() if T is None else T
    F = fk(q)
    return float(max(np.max(np.abs(F[:3, 3] - T[:3, 3])), np.max(np.abs(F[:3, :3] - T[:3, :3]))))


def test_the_target_is_the_pose_of_q0():
    assert pose_error(Q0) < 1e-15 * 10
    assert np.all((LIMITS[:, 0] <= Q0) & (Q0 <= LIMITS[:, 1]))


@pytest.fixture(scope="module")
def traced():
    from cuik import solve
    from cuik.app.loading import load_model
    from mechanisms.trace import trace

    model = load_model(MODEL)
    result = solve(model.store, **model.solve_options)
    return model, result, trace(model.store, result)


@pytest.mark.slow
def test_every_traced_point_reaches_the_pose(traced):
    model, result, curve = traced
    assert model.store.names == [f"panda_joint{i}" for i in range(1, 8)]
    assert result.status.value == "solved" and curve.finished and curve.branches
    T = target()
    count = 0
    for b in curve.branches:
        for q in b.points:
            assert pose_error(q, T) <= 1e-9
            assert np.all((LIMITS[:, 0] - 1e-9 <= q) & (q <= LIMITS[:, 1] + 1e-9))
            count += 1
    assert count > 200
    # q0, the configuration the pose came from, is on the curve
    assert _in_step_box(curve, np.array(Q0))


def _in_step_box(curve, q, tol=1e-9) -> bool:
    for b in curve.branches:
        for box in b.boxes:
            if box is not None and np.all(box[0] - tol <= q) and np.all(q <= box[1] + tol):
                return True
    return False


@pytest.mark.slow
def test_a_numerical_ik_lands_only_on_the_traced_curve(traced):
    from scipy.optimize import least_squares

    _, _, curve = traced
    T = target()

    def residual(q):
        F = fk(q)
        return np.concatenate([F[:3, 3] - T[:3, 3], (F[:3, :3] - T[:3, :3]).ravel()])

    rng = np.random.default_rng(22)
    landed = 0
    for _ in range(40):
        seed = rng.uniform(LIMITS[:, 0], LIMITS[:, 1])
        sol = least_squares(residual, seed, bounds=(LIMITS[:, 0], LIMITS[:, 1]), xtol=1e-15, ftol=1e-15,
                            gtol=1e-15, max_nfev=2000)
        if pose_error(sol.x, T) > 1e-10:
            continue        # a local minimum: the pose is not reached from this seed
        landed += 1
        assert _in_step_box(curve, sol.x), sol.x
    assert landed >= 5
