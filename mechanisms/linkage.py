"""The ``linkage`` reader: a planar mechanism of rigid bodies and joints.

Each joint is a kinematic link from its first body's frame to its second's:

- revolute: ``Trans(pA) · Rot(θ) · Trans(-pB)``, θ the joint's angle;
- prismatic: ``Trans(pA) · Trans(d · u) · Rot(angle) · Trans(-pB)``, ``u`` the unit
  axis, written ``Tx Ty · Rz(α) Tx(d) Rz(angle - α) · Tx Ty`` with ``α = atan2(u)``.

Every independent cycle of the body–joint graph (a breadth-first expansion tree
from the ground; see :mod:`cuik.kinematics`) is a planar loop equation. The
unknowns are the joint values that are not fixed, named by their joints.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from cuik.core.errors import ModelError
from cuik.core.interval import PI
from cuik.kinematics import KinematicGraph, add_loops, link
from cuik.app.models import Model, check_fields, interval, number, short, vector
from cuik.core.store import ConstraintStore

from .mechanism import Joint, Mechanism, to_model

TOP_FIELDS = {"kind", "name", "ground", "bodies", "joints", "solve", "description"}
JOINT_FIELDS = {
    "revolute": {"name", "type", "bodies", "points", "angle", "range"},
    "prismatic": {"name", "type", "bodies", "points", "axis", "angle", "range", "offset"},
}
#: the default range of an unknown angle: [-π, π] rounded outward, so that a
#: configuration at exactly ±π (outside [-3.141592653589793, 3.141592653589793]) is kept
FULL_CIRCLE = (-PI[1], PI[1])


def load(path: Path, data: dict[str, Any]) -> Model:
    """Compile a ``linkage`` model into a :class:`~cuik.app.models.Model`.

    Raises
    ------
    ModelError
        On an unknown field or body, a malformed joint, an empty range, a body
        no loop constrains or a body not connected to the ground.
    """
    return to_model(build(path, data), "linkage", path, data)


def _text(value: Any, *, file: Path, field: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"expected a non-empty string, got {value!r}", file=str(file), field=field)
    return value


def build(path: Path, data: dict[str, Any]) -> Mechanism:
    """The :class:`~mechanisms.mechanism.Mechanism` of a ``linkage`` model's data."""
    path = Path(path)
    f = str(path)
    check_fields(data, TOP_FIELDS, file=path)
    name = _text(data.get("name", path.stem), file=path, field="name")
    ground = _text(data.get("ground", "ground"), file=path, field="ground")
    declared = None
    if "bodies" in data:
        if not isinstance(data["bodies"], list):
            raise ModelError("expected a list of body names", file=f, field="bodies")
        declared = [_text(b, file=path, field=f"bodies[{i}]") for i, b in enumerate(data["bodies"])]
        if ground not in declared:
            raise ModelError(f"the ground {ground!r} is not among the bodies", file=f, field="bodies")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints:
        raise ModelError("a linkage needs at least one [[joints]] table", file=f, field="joints")

    store = ConstraintStore(name=name)
    graph = KinematicGraph(ground)
    mech = Mechanism(name=name, graph=graph, store=store)
    anchors: dict[str, list[np.ndarray]] = {}
    seen: set[str] = set()
    nxg = nx.MultiGraph()
    for k, joint in enumerate(joints):
        where = f"joints[{k}]"
        if not isinstance(joint, dict):
            raise ModelError("expected a table", file=f, field=where)
        jtype = joint.get("type")
        if not isinstance(jtype, str) or jtype not in JOINT_FIELDS:
            raise ModelError(f"type must be 'revolute' or 'prismatic', got {short(jtype)}", file=f, field=f"{where}.type")
        check_fields(joint, JOINT_FIELDS[jtype], file=path, where=where)
        if "name" not in joint:
            raise ModelError("missing field 'name'", file=f, field=f"{where}.name")
        jname = _text(joint["name"], file=path, field=f"{where}.name")
        where = f"joints[{k}] ({jname})"
        if jname in seen:
            raise ModelError(f"joint name {jname!r} used twice", file=f, field=f"{where}.name")
        seen.add(jname)
        bodies = joint.get("bodies")
        if not isinstance(bodies, list) or len(bodies) != 2:
            raise ModelError("expected two body names [A, B]", file=f, field=f"{where}.bodies")
        a, b = (_text(x, file=path, field=f"{where}.bodies") for x in bodies)
        if a == b:
            raise ModelError(f"a joint connects two different bodies, got {a!r} twice", file=f, field=f"{where}.bodies")
        for body in (a, b):
            if declared is not None and body not in declared:
                raise ModelError(f"unknown body {body!r} (bodies are {', '.join(declared)})",
                                 file=f, field=f"{where}.bodies")
        points = joint.get("points", [[0.0, 0.0], [0.0, 0.0]])
        if not isinstance(points, list) or len(points) != 2:
            raise ModelError("expected two points [[xA, yA], [xB, yB]]", file=f, field=f"{where}.points")
        pa = vector(points[0], 2, file=path, field=f"{where}.points[0]")
        pb = vector(points[1], 2, file=path, field=f"{where}.points[1]")

        if jtype == "revolute":
            if "angle" in joint and "range" in joint:
                raise ModelError("give either a fixed 'angle' or a 'range', not both", file=f, field=f"{where}.range")
            if "angle" in joint:
                theta: Any = number(joint["angle"], file=path, field=f"{where}.angle")
            else:
                lo, hi = interval(joint.get("range", list(FULL_CIRCLE)), file=path, field=f"{where}.range")
                store.add_variable(jname, lo, hi, periodic=True)
                mech.joints.append(Joint(jname, "angle", lo, hi))
                theta = jname
            chain = link(("Tx", pa[0]), ("Ty", pa[1]), ("Rz", theta), ("Tx", -pb[0]), ("Ty", -pb[1]))
        else:
            if "axis" not in joint:
                raise ModelError("missing field 'axis'", file=f, field=f"{where}.axis")
            ax = vector(joint["axis"], 2, file=path, field=f"{where}.axis")
            if math.hypot(*ax) == 0.0:
                raise ModelError("the axis is the zero vector", file=f, field=f"{where}.axis")
            alpha = math.atan2(ax[1], ax[0])
            angle = number(joint.get("angle", 0.0), file=path, field=f"{where}.angle")
            if ("range" in joint) == ("offset" in joint):
                raise ModelError("give exactly one of 'range' (unknown displacement) or 'offset' (fixed)",
                                 file=f, field=f"{where}.range")
            if "offset" in joint:
                d: Any = number(joint["offset"], file=path, field=f"{where}.offset")
            else:
                lo, hi = interval(joint["range"], file=path, field=f"{where}.range")
                store.add_variable(jname, lo, hi)
                mech.joints.append(Joint(jname, "length", lo, hi))
                d = jname
            chain = link(("Tx", pa[0]), ("Ty", pa[1]), ("Rz", alpha), ("Tx", d), ("Rz", angle - alpha),
                         ("Tx", -pb[0]), ("Ty", -pb[1]))
        graph.add_link(a, b, chain, name=jname)
        nxg.add_edge(a, b, key=jname)
        anchors.setdefault(a, []).append(np.array([pa[0], pa[1], 0.0]))
        anchors.setdefault(b, []).append(np.array([pb[0], pb[1], 0.0]))
        if jtype == "prismatic":
            mech.segments.append((a, np.array([pa[0], pa[1], 0.0]), b, np.array([pb[0], pb[1], 0.0])))

    if ground not in nxg:
        raise ModelError(f"no joint connects the ground {ground!r}", file=f, field="ground")
    graph.rebuild_tree()
    loose = graph.unreachable()
    if loose:
        raise ModelError(f"body {loose[0]!r} is not connected to the ground {ground!r}", file=f, field="joints")
    _check_constrained(nxg, ground, file=f)
    mech.anchors = {body: _dedupe(pts) for body, pts in anchors.items()}
    add_loops(store, graph)
    return mech


def _dedupe(points: list[np.ndarray]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for p in points:
        if not any(np.allclose(p, q) for q in out):
            out.append(p)
    return out


def _check_constrained(g: nx.MultiGraph, ground: str, *, file: str) -> None:
    """Every body must lie on a cycle with the ground's part of the graph.

    A bridge (an edge on no cycle) leaves the bodies beyond it, away from the
    ground, free: no loop equation constrains them.
    """
    simple = nx.Graph()
    simple.add_nodes_from(g.nodes)
    for u, v in g.edges():
        simple.add_edge(u, v)
    multi = {(u, v) for u, v in g.edges() if g.number_of_edges(u, v) > 1}
    for u, v in nx.bridges(simple) if simple.number_of_edges() else []:
        if (u, v) in multi or (v, u) in multi:
            continue
        h = g.copy()
        h.remove_edge(u, v)
        far = v if nx.has_path(h, ground, u) else u
        side = sorted(nx.node_connected_component(h, far))
        joint = next(iter(g.get_edge_data(u, v)))
        raise ModelError(f"body {side[0]!r} is on no loop: no loop equation constrains it "
                         f"(joint {joint!r} is its only connection)", file=file, field="joints")
