"""The ``urdf`` reader: a robot from an URDF file (via yourdfpy), with the loops that close it.

Every URDF link is a frame; every joint a kinematic link from its parent's
frame to its child's, ``Origin · Motion(q)``:

- ``Origin = Tx Ty Tz (xyz) · Rz(yaw) Ry(pitch) Rx(roll)`` (the URDF ``<origin>``);
- revolute and continuous: ``Motion = Rot(axis, q)``; about ``±x, ±y, ±z`` this is
  one elementary rotation ``Rk(±q)``, otherwise ``Rz(α) Ry(β) Rz(q) Ry(-β) Rz(-α)``
  with ``axis = (sin β cos α, sin β sin α, cos β)``;
- prismatic: ``Motion = Trans(q · axis)``, written the same way with ``Tk``;
- fixed (or a joint in ``[fixed]``): the motion at its constant value.

A ``pose`` closure is the constant link ``base -> link`` of its target pose
(inverse kinematics); a ``joint`` closure is one more joint link
``parent -> child`` (a closed chain). Each independent cycle is one loop
equation (spatial; planar where every link of it is planar).
"""

from __future__ import annotations

import logging
import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from cuik.core.errors import ModelError
from cuik.core.interval import PI
from cuik.kinematics import Elementary, KinematicGraph, add_loops, link
from cuik.app.models import Model, check_fields, interval, name as name_field, number, short, vector
from cuik.core.store import ConstraintStore

from .mechanism import Joint, Mechanism, to_model

TOP_FIELDS = {"kind", "name", "urdf", "fixed", "closures", "solve", "description"}
POSE_FIELDS = {"type", "link", "base", "xyz", "rpy"}
JOINT_FIELDS = {"type", "name", "joint", "parent", "child", "xyz", "rpy", "axis", "range"}
#: the default range of an unknown angle: [-π, π] rounded outward, so that a
#: configuration at exactly ±π (outside [-3.141592653589793, 3.141592653589793]) is kept
FULL_CIRCLE = (-PI[1], PI[1])
AXIS_TOL = 1e-12


def load(path: Path, data: dict[str, Any]) -> Model:
    """Compile an ``urdf`` model into a :class:`~cuik.app.models.Model`."""
    return to_model(build(path, data), "urdf", path, data)


# -- elementary chains ---------------------------------------------------------------

def origin_chain(xyz, rpy) -> list[Elementary]:
    """``Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)``, the URDF ``<origin>``."""
    return list(link(("Tx", xyz[0]), ("Ty", xyz[1]), ("Tz", xyz[2]),
                     ("Rz", rpy[2]), ("Ry", rpy[1]), ("Rx", rpy[0])))


def matrix_rpy(m: np.ndarray) -> tuple[list[float], list[float]]:
    """``xyz, rpy`` of a 4×4 transform, ``R = Rz(y) Ry(p) Rx(r)``."""
    r = m[:3, :3]
    sp_ = -r[2, 0]
    if abs(sp_) >= 1.0 - 1e-15:  # gimbal lock: roll folded into yaw
        pitch = math.copysign(math.pi / 2, sp_)
        yaw = math.atan2(-r[0, 1], r[1, 1])
        roll = 0.0
    else:
        pitch = math.asin(sp_)
        yaw = math.atan2(r[1, 0], r[0, 0])
        roll = math.atan2(r[2, 1], r[2, 2])
    return [float(v) for v in m[:3, 3]], [roll, pitch, yaw]


def motion_chain(kind: str, axis, value) -> list[Elementary]:
    """``Rot(axis, value)`` (kind ``"R"``) or ``Trans(value · axis)`` (kind ``"T"``)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    for k, name in enumerate("xyz"):
        if abs(abs(a[k]) - 1.0) < AXIS_TOL:
            sign = 1 if a[k] > 0 else -1
            if isinstance(value, str):
                return [Elementary(kind + name, value, sign)]
            return list(link((kind + name, sign * value)))
    beta = math.acos(max(-1.0, min(1.0, a[2])))
    alpha = math.atan2(a[1], a[0])
    core = [Elementary(kind + "z", value)] if isinstance(value, str) else list(link((kind + "z", value)))
    return (list(link(("Rz", alpha), ("Ry", beta))) + core + list(link(("Ry", -beta), ("Rz", -alpha))))


# -- reading -------------------------------------------------------------------------

def _read_urdf(file: Path, model: Path):
    import yourdfpy

    f = str(model)
    try:
        if not file.is_file():
            raise ModelError(f"no such URDF file: {short(file.name)}", file=f, field="urdf")
        root = ET.parse(file).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"URDF is not valid XML: {exc}", file=f, field="urdf") from None
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte, unreadable
        raise ModelError(f"cannot read the URDF file: {short(str(exc), 120)}", file=f, field="urdf") from None
    if root.tag != "robot":
        raise ModelError(f"not an URDF: the root element is <{short(root.tag)}>, not <robot>", file=f, field="urdf")
    for k, el in enumerate(root.findall("link")):
        if not el.get("name"):
            raise ModelError(f"<link> number {k + 1} has no name", file=f, field="urdf")
    for k, el in enumerate(root.findall("joint")):
        jname = el.get("name")
        if not jname:
            raise ModelError(f"<joint> number {k + 1} has no name", file=f, field="urdf")
        for tag in ("parent", "child"):
            sub = el.find(tag)
            if sub is None or not sub.get("link"):
                raise ModelError(f"joint {jname!r} has no <{tag} link=...>", file=f, field="urdf")
    # yourdfpy logs its own complaints and numpy warns on NaN attributes: the
    # error this reader raises (or the checks after it) are the one line to show
    log = logging.getLogger("yourdfpy")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            return yourdfpy.URDF.load(str(file), load_meshes=False, build_scene_graph=False,
                                      load_collision_meshes=False, build_collision_scene_graph=False)
    except Exception as exc:  # yourdfpy raises many kinds
        raise ModelError(f"cannot read URDF {file.name}: {short(str(exc), 120)}", file=f, field="urdf") from None
    finally:
        log.setLevel(level)


def build(path: Path, data: dict[str, Any]) -> Mechanism:
    """The :class:`~mechanisms.mechanism.Mechanism` of an ``urdf`` model's data."""
    path = Path(path)
    f = str(path)
    check_fields(data, TOP_FIELDS, file=path)
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise ModelError("expected a non-empty string", file=f, field="name")
    if "urdf" not in data:
        raise ModelError("missing field 'urdf' (the URDF file, relative to the model)", file=f, field="urdf")
    if not isinstance(data["urdf"], str):
        raise ModelError("expected a file name", file=f, field="urdf")
    robot = _read_urdf(path.parent / data["urdf"], path)
    links = set(robot.link_map)
    joints = robot.robot.joints

    fixed = data.get("fixed", {})
    if not isinstance(fixed, dict):
        raise ModelError("[fixed] must be a table of joint = value", file=f, field="fixed")
    closures = data.get("closures", [])
    if not isinstance(closures, list):
        raise ModelError("expected an array of [[closures]] tables", file=f, field="closures")
    closure_names = {c.get("name") for c in closures
                     if isinstance(c, dict) and c.get("type") == "joint" and isinstance(c.get("name"), str)}
    movable = {j.name for j in joints if j.type in ("revolute", "continuous", "prismatic")}
    for jname, value in fixed.items():
        if jname not in movable and jname not in closure_names:
            kind = "a fixed joint" if any(j.name == jname for j in joints) else "not a joint of the URDF"
            raise ModelError(f"{jname!r} is {kind}; [fixed] holds movable joints", file=f, field=f"fixed.{jname}")
        number(value, file=path, field=f"fixed.{jname}")

    children = {j.child for j in joints}
    roots = sorted(lk for lk in links if lk not in children)
    if len(roots) != 1:
        raise ModelError(f"the URDF's links must form one tree, found roots {roots}", file=f, field="urdf")
    root = roots[0]
    store = ConstraintStore(name=name)
    graph = KinematicGraph(root)
    mech = Mechanism(name=name, graph=graph, store=store, fk_graph=KinematicGraph(root))
    anchors: dict[str, list[np.ndarray]] = {lk: [np.zeros(3)] for lk in links}

    def unknown(jname: str, kind: str, lo: float, hi: float, field: str) -> str | float:
        if jname in fixed:
            return float(fixed[jname])
        if jname in store.names:
            raise ModelError(f"joint name {jname!r} used twice", file=f, field=field)
        if lo > hi:
            raise ModelError(f"empty range [{lo}, {hi}]", file=f, field=field)
        store.add_variable(jname, lo, hi, periodic=(kind == "angle"))
        mech.joints.append(Joint(jname, kind, lo, hi))
        return jname

    for j in joints:
        if j.type not in ("revolute", "continuous", "prismatic", "fixed"):
            raise ModelError(f"joint {j.name!r} has type {j.type!r}; supported: revolute, continuous, "
                             "prismatic, fixed", file=f, field="urdf")
        if j.mimic is not None:
            raise ModelError(f"joint {j.name!r} mimics another joint; mimic joints are not supported",
                             file=f, field="urdf")
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
        if origin.shape != (4, 4) or not np.isfinite(origin).all():
            raise ModelError(f"joint {j.name!r}: <origin xyz rpy> must be 3 + 3 finite numbers", file=f, field="urdf")
        xyz, rpy = matrix_rpy(origin)
        chain = origin_chain(xyz, rpy)
        axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
        if axis.shape != (3,) or not np.isfinite(axis).all():
            raise ModelError(f"joint {j.name!r}: <axis xyz> must be 3 finite numbers", file=f, field="urdf")
        if j.type != "fixed" and not np.linalg.norm(axis) > 0:
            raise ModelError(f"joint {j.name!r} has a zero axis", file=f, field="urdf")
        if j.limit is not None:
            for bound in ("lower", "upper"):
                v = getattr(j.limit, bound)
                if v is not None and not math.isfinite(v):
                    raise ModelError(f"joint {j.name!r}: <limit {bound}> must be finite, got {v}",
                                     file=f, field="urdf")
        if j.type in ("revolute", "continuous"):
            lo, hi = FULL_CIRCLE
            if j.type == "revolute" and j.limit is not None and j.limit.lower is not None \
                    and j.limit.upper is not None and j.limit.upper - j.limit.lower < 2 * math.pi:
                lo, hi = float(j.limit.lower), float(j.limit.upper)
            q = unknown(j.name, "angle", lo, hi, field=f"urdf: joint {j.name}")
            chain += motion_chain("R", axis, q)
        elif j.type == "prismatic":
            if j.limit is None or j.limit.lower is None or j.limit.upper is None:
                if j.name not in fixed:
                    raise ModelError(f"prismatic joint {j.name!r} needs a <limit lower upper>", file=f, field="urdf")
                lo = hi = 0.0
            else:
                lo, hi = float(j.limit.lower), float(j.limit.upper)
            q = unknown(j.name, "length", lo, hi, field=f"urdf: joint {j.name}")
            chain += motion_chain("T", axis, q)
        graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
        mech.fk_graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
        anchors.setdefault(j.parent, []).append(np.array(xyz))

    for k, c in enumerate(closures):
        where = f"closures[{k}]"
        if not isinstance(c, dict):
            raise ModelError("expected a table", file=f, field=where)
        ctype = c.get("type")
        if ctype == "pose":
            check_fields(c, POSE_FIELDS, file=path, where=where)
            if "link" not in c:
                raise ModelError("missing field 'link'", file=f, field=f"{where}.link")
            target = name_field(c["link"], file=path, field=f"{where}.link")
            if target not in links:
                raise ModelError(f"the URDF has no link {target!r}", file=f, field=f"{where}.link")
            base = name_field(c.get("base", root), file=path, field=f"{where}.base")
            if base not in links:
                raise ModelError(f"the URDF has no link {base!r}", file=f, field=f"{where}.base")
            if base == target:
                raise ModelError("a pose closure needs two different links", file=f, field=f"{where}.base")
            xyz = vector(c.get("xyz", [0.0, 0.0, 0.0]), 3, file=path, field=f"{where}.xyz")
            rpy = vector(c.get("rpy", [0.0, 0.0, 0.0]), 3, file=path, field=f"{where}.rpy")
            graph.add_link(base, target, tuple(origin_chain(xyz, rpy)), name=f"pose({target})")
        elif ctype == "joint":
            check_fields(c, JOINT_FIELDS, file=path, where=where)
            for key in ("name", "parent", "child"):
                if key not in c:
                    raise ModelError(f"missing field '{key}'", file=f, field=f"{where}.{key}")
            jname = c["name"]
            if not isinstance(jname, str) or not jname:
                raise ModelError("expected a non-empty string", file=f, field=f"{where}.name")
            if any(j.name == jname for j in joints):
                raise ModelError(f"the URDF already has a joint {jname!r}", file=f, field=f"{where}.name")
            for key in ("parent", "child"):
                name_field(c[key], file=path, field=f"{where}.{key}")
                if c[key] not in links:
                    raise ModelError(f"the URDF has no link {c[key]!r}", file=f, field=f"{where}.{key}")
            if c["parent"] == c["child"]:
                raise ModelError("a closure joint needs two different links", file=f, field=f"{where}.child")
            jkind = c.get("joint", "revolute")
            if jkind not in ("revolute", "prismatic", "fixed"):
                raise ModelError(f"joint must be revolute, prismatic or fixed, got {short(jkind)}",
                                 file=f, field=f"{where}.joint")
            xyz = vector(c.get("xyz", [0.0, 0.0, 0.0]), 3, file=path, field=f"{where}.xyz")
            rpy = vector(c.get("rpy", [0.0, 0.0, 0.0]), 3, file=path, field=f"{where}.rpy")
            chain = origin_chain(xyz, rpy)
            if jkind != "fixed":
                axis = vector(c.get("axis", [1.0, 0.0, 0.0]), 3, file=path, field=f"{where}.axis")
                if not np.linalg.norm(axis) > 0:
                    raise ModelError("the axis is the zero vector", file=f, field=f"{where}.axis")
                if jkind == "revolute":
                    lo, hi = interval(c.get("range", list(FULL_CIRCLE)), file=path, field=f"{where}.range")
                    q = unknown(jname, "angle", lo, hi, field=f"{where}.range")
                    chain += motion_chain("R", axis, q)
                else:
                    if "range" not in c and jname not in fixed:
                        raise ModelError("a prismatic closure needs a 'range'", file=f, field=f"{where}.range")
                    lo, hi = interval(c.get("range", 0.0), file=path, field=f"{where}.range")
                    q = unknown(jname, "length", lo, hi, field=f"{where}.range")
                    chain += motion_chain("T", axis, q)
            else:
                for key in ("axis", "range"):
                    if key in c:
                        raise ModelError(f"a fixed closure takes no '{key}'", file=f, field=f"{where}.{key}")
            graph.add_link(c["parent"], c["child"], tuple(chain), name=jname)
            anchors[c["parent"]].append(np.array(xyz))
        else:
            raise ModelError(f"type must be 'pose' or 'joint', got {ctype!r}", file=f, field=f"{where}.type")

    graph.rebuild_tree()
    mech.fk_graph.rebuild_tree()
    loose = graph.unreachable()
    if loose:
        raise ModelError(f"link {loose[0]!r} is not connected to the root {root!r}", file=f, field="urdf")
    add_loops(store, graph)
    used = set().union(*(e.expr.free_symbols for e in store.equations)) if store.equations else set()
    for jt in mech.joints:
        if store.symbol(jt.name) not in used:
            raise ModelError(f"joint {jt.name!r} is on no loop: no closure constrains it "
                             "(hold it in [fixed] or add a closure)", file=f, field="closures")
    mech.anchors = anchors
    return mech
