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

from cuik.app.models import Model, check_fields, interval, number, short, vector
from cuik.app.models import name as name_field
from cuik.core.errors import ModelError
from cuik.core.store import ConstraintStore
from cuik.kinematics import FULL_CIRCLE, Elementary, KinematicGraph, add_loops, link

from .mechanism import Joint, Mechanism
from .model import to_model

TOP_FIELDS = {"kind", "name", "urdf", "fixed", "closures", "solve", "description"}
POSE_FIELDS = {"type", "link", "base", "xyz", "rpy"}
JOINT_FIELDS = {"type", "name", "joint", "parent", "child", "xyz", "rpy", "axis", "range"}
#: how close to ±1 a unit axis's component makes it that coordinate axis
AXIS_TOL = 1e-12


def load(path: Path, data: dict[str, Any]) -> Model:
    """Compile an ``urdf`` model into a :class:`~cuik.app.models.Model`.

    Raises
    ------
    ModelError
        As :func:`build`.
    """
    return to_model(build(path, data), "urdf", path, data)


# -- elementary chains ---------------------------------------------------------------

def origin_chain(xyz, rpy) -> list[Elementary]:
    """``Trans(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)``, the URDF ``<origin>`` (zero terms left out).

    Examples
    --------
    >>> [(e.kind, e.value) for e in origin_chain([1.0, 0.0, 0.0], [0.0, 0.0, 0.5])]
    [('Tx', 1.0), ('Rz', 0.5)]
    """
    return list(link(("Tx", xyz[0]), ("Ty", xyz[1]), ("Tz", xyz[2]),
                     ("Rz", rpy[2]), ("Ry", rpy[1]), ("Rx", rpy[0])))


def matrix_rpy(m: np.ndarray) -> tuple[list[float], list[float]]:
    """``xyz, rpy`` of a 4×4 transform, ``R = Rz(y) Ry(p) Rx(r)``: the inverse of :func:`origin_chain`.

    Examples
    --------
    >>> from cuik.kinematics import chain_transform
    >>> xyz, rpy = matrix_rpy(chain_transform(origin_chain([1, 2, 3], [0.1, 0.2, 0.3]), {}))
    >>> bool(np.allclose(xyz, [1, 2, 3]) and np.allclose(rpy, [0.1, 0.2, 0.3]))
    True
    """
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
    """``Rot(axis, value)`` (kind ``"R"``) or ``Trans(value · axis)`` (kind ``"T"``).

    ``value`` is a number or the name of an unknown. About a coordinate axis
    this is one elementary transform; otherwise the axis is turned onto ``z``
    and back.

    Examples
    --------
    >>> motion_chain("R", [0.0, 0.0, -2.0], "q")
    [Elementary(kind='Rz', value='q', sign=-1)]
    >>> [e.kind for e in motion_chain("T", [1.0, 1.0, 0.0], "d")]
    ['Rz', 'Ry', 'Tz', 'Ry', 'Rz']
    """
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
    """The ``yourdfpy.URDF`` of ``file`` (named by the model file ``model``), its structure checked first."""
    _check_urdf_xml(file, model)
    return _load_yourdfpy(file, model)


def _check_urdf_xml(file: Path, model: Path) -> None:
    """Refuse a file that is not XML, not a ``<robot>``, or has a nameless link or joint, or a joint
    without parent or child: one-line errors where yourdfpy would give worse ones."""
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


def _load_yourdfpy(file: Path, model: Path):
    """``yourdfpy.URDF.load`` without meshes or scene graphs, its logging and warnings silenced.

    yourdfpy logs its own complaints and numpy warns on NaN attributes: the
    error this reader raises (or the checks after it) are the one line to show.
    """
    import yourdfpy

    log = logging.getLogger("yourdfpy")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            return yourdfpy.URDF.load(str(file), load_meshes=False, build_scene_graph=False,
                                      load_collision_meshes=False, build_collision_scene_graph=False)
    except Exception as exc:  # yourdfpy raises many kinds
        raise ModelError(f"cannot read URDF {file.name}: {short(str(exc), 120)}", file=str(model), field="urdf") \
            from None
    finally:
        log.setLevel(level)


def build(path: Path, data: dict[str, Any]) -> Mechanism:
    """The :class:`~mechanisms.mechanism.Mechanism` of an ``urdf`` model's data.

    Parameters
    ----------
    path : Path
        The model file; the ``urdf`` field is relative to its directory.
    data : dict
        The file's parsed TOML.

    Returns
    -------
    Mechanism
        One store variable per movable joint not in ``[fixed]`` (the URDF's
        joints, then the closure joints, in order); one loop equation per
        independent cycle; :attr:`~mechanisms.mechanism.Mechanism.fk_graph`
        the URDF's own tree.

    Raises
    ------
    ModelError
        On an unknown field, an unreadable or unsupported URDF, a bad closure,
        or a joint no closure constrains.
    """
    path = Path(path)
    check_fields(data, TOP_FIELDS, file=path)
    name = _model_name(data, file=path)
    robot = _read_urdf(_urdf_file(data, file=path), path)
    links = set(robot.link_map)
    joints = robot.robot.joints
    fixed, closures = _fixed_and_closures(data, joints, file=path)
    root = _root_link(links, joints, file=path)
    mech = Mechanism(name=name, graph=KinematicGraph(root), store=ConstraintStore(name=name),
                     anchors={lk: [np.zeros(3)] for lk in links}, fk_graph=KinematicGraph(root))
    for j in joints:
        _add_urdf_joint(mech, j, fixed, file=path)
    for k, c in enumerate(closures):
        _add_closure(mech, c, f"closures[{k}]", fixed, links, joints, file=path)
    _close_loops(mech, file=path)
    return mech


# -- the model file's own fields -----------------------------------------------------

def _model_name(data: dict[str, Any], *, file: Path) -> str:
    """The model's ``name`` (default: the file's stem)."""
    name = data.get("name", file.stem)
    if not isinstance(name, str) or not name:
        raise ModelError("expected a non-empty string", file=str(file), field="name")
    return name


def _urdf_file(data: dict[str, Any], *, file: Path) -> Path:
    """The URDF file the ``urdf`` field names, relative to the model file."""
    if "urdf" not in data:
        raise ModelError("missing field 'urdf' (the URDF file, relative to the model)", file=str(file), field="urdf")
    if not isinstance(data["urdf"], str):
        raise ModelError("expected a file name", file=str(file), field="urdf")
    return file.parent / data["urdf"]


def _fixed_and_closures(data: dict[str, Any], joints: list, *, file: Path) -> tuple[dict, list]:
    """The ``[fixed]`` table (movable joints, URDF or closure, to numbers) and the ``[[closures]]``."""
    f = str(file)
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
        number(value, file=file, field=f"fixed.{jname}")
    return fixed, closures


def _root_link(links: set[str], joints: list, *, file: Path) -> str:
    """The one link that is no joint's child: the root of the URDF's tree."""
    children = {j.child for j in joints}
    roots = sorted(lk for lk in links if lk not in children)
    if len(roots) != 1:
        raise ModelError(f"the URDF's links must form one tree, found roots {roots}", file=str(file), field="urdf")
    return roots[0]


def _unknown(mech: Mechanism, fixed: dict, jname: str, kind: str, lo: float, hi: float, *,
             file: Path, field: str) -> str | float:
    """A joint's value in a link: its ``[fixed]`` value, or a new unknown over ``[lo, hi]``."""
    if jname in fixed:
        return float(fixed[jname])
    if jname in mech.store.names:
        raise ModelError(f"joint name {jname!r} used twice", file=str(file), field=field)
    if lo > hi:
        raise ModelError(f"empty range [{lo}, {hi}]", file=str(file), field=field)
    mech.store.add_variable(jname, lo, hi, periodic=(kind == "angle"))
    mech.joints.append(Joint(jname, kind, lo, hi))
    return jname


# -- the URDF's joints ---------------------------------------------------------------

def _add_urdf_joint(mech: Mechanism, j, fixed: dict, *, file: Path) -> None:
    """Add an URDF joint's link ``Origin · Motion(q)`` to both graphs, and its anchor on the parent."""
    _check_joint_kind(j, file=file)
    xyz, rpy = _joint_origin(j, file=file)
    axis = _joint_axis(j, file=file)
    _check_limits(j, file=file)
    chain = origin_chain(xyz, rpy) + _joint_motion(mech, j, axis, fixed, file=file)
    mech.graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
    mech.fk_graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
    mech.anchors.setdefault(j.parent, []).append(np.array(xyz))


def _check_joint_kind(j, *, file: Path) -> None:
    """Refuse a joint type this reader does not model, and mimic joints."""
    if j.type not in ("revolute", "continuous", "prismatic", "fixed"):
        raise ModelError(f"joint {j.name!r} has type {j.type!r}; supported: revolute, continuous, "
                         "prismatic, fixed", file=str(file), field="urdf")
    if j.mimic is not None:
        raise ModelError(f"joint {j.name!r} mimics another joint; mimic joints are not supported",
                         file=str(file), field="urdf")


def _joint_origin(j, *, file: Path) -> tuple[list[float], list[float]]:
    """``xyz, rpy`` of the joint's ``<origin>`` (the identity when it has none)."""
    origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
    if origin.shape != (4, 4) or not np.isfinite(origin).all():
        raise ModelError(f"joint {j.name!r}: <origin xyz rpy> must be 3 + 3 finite numbers",
                         file=str(file), field="urdf")
    return matrix_rpy(origin)


def _joint_axis(j, *, file: Path) -> np.ndarray:
    """The joint's ``<axis>`` (default ``x``); non-zero unless the joint is fixed."""
    axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
    if axis.shape != (3,) or not np.isfinite(axis).all():
        raise ModelError(f"joint {j.name!r}: <axis xyz> must be 3 finite numbers", file=str(file), field="urdf")
    if j.type != "fixed" and not np.linalg.norm(axis) > 0:
        raise ModelError(f"joint {j.name!r} has a zero axis", file=str(file), field="urdf")
    return axis


def _check_limits(j, *, file: Path) -> None:
    """Refuse a ``<limit>`` bound that is not finite."""
    if j.limit is None:
        return
    for bound in ("lower", "upper"):
        v = getattr(j.limit, bound)
        if v is not None and not math.isfinite(v):
            raise ModelError(f"joint {j.name!r}: <limit {bound}> must be finite, got {v}",
                             file=str(file), field="urdf")


def _joint_motion(mech: Mechanism, j, axis: np.ndarray, fixed: dict, *, file: Path) -> list[Elementary]:
    """``Motion(q)`` of an URDF joint, ``q`` its unknown (or ``[fixed]`` value); empty for a fixed joint.

    A revolute joint's range is its ``<limit>`` when that spans less than a
    turn, else :data:`~cuik.kinematics.FULL_CIRCLE` (a continuous joint's too).
    """
    field = f"urdf: joint {j.name}"
    if j.type in ("revolute", "continuous"):
        lo, hi = FULL_CIRCLE
        if j.type == "revolute" and j.limit is not None and j.limit.lower is not None \
                and j.limit.upper is not None and j.limit.upper - j.limit.lower < 2 * math.pi:
            lo, hi = float(j.limit.lower), float(j.limit.upper)
        return motion_chain("R", axis, _unknown(mech, fixed, j.name, "angle", lo, hi, file=file, field=field))
    if j.type == "prismatic":
        if j.limit is None or j.limit.lower is None or j.limit.upper is None:
            if j.name not in fixed:
                raise ModelError(f"prismatic joint {j.name!r} needs a <limit lower upper>",
                                 file=str(file), field="urdf")
            lo = hi = 0.0
        else:
            lo, hi = float(j.limit.lower), float(j.limit.upper)
        return motion_chain("T", axis, _unknown(mech, fixed, j.name, "length", lo, hi, file=file, field=field))
    return []


# -- closures ------------------------------------------------------------------------

def _add_closure(mech: Mechanism, c: Any, where: str, fixed: dict, links: set[str], joints: list, *,
                 file: Path) -> None:
    """Add one ``[[closures]]`` table: a ``pose`` or a ``joint`` closure."""
    if not isinstance(c, dict):
        raise ModelError("expected a table", file=str(file), field=where)
    ctype = c.get("type")
    if ctype == "pose":
        _add_pose_closure(mech, c, where, links, file=file)
    elif ctype == "joint":
        _add_joint_closure(mech, c, where, fixed, links, joints, file=file)
    else:
        raise ModelError(f"type must be 'pose' or 'joint', got {ctype!r}", file=str(file), field=f"{where}.type")


def _add_pose_closure(mech: Mechanism, c: dict, where: str, links: set[str], *, file: Path) -> None:
    """Add the constant link ``base -> link`` of a target pose (``base`` defaults to the root)."""
    f = str(file)
    check_fields(c, POSE_FIELDS, file=file, where=where)
    if "link" not in c:
        raise ModelError("missing field 'link'", file=f, field=f"{where}.link")
    target = name_field(c["link"], file=file, field=f"{where}.link")
    if target not in links:
        raise ModelError(f"the URDF has no link {target!r}", file=f, field=f"{where}.link")
    base = name_field(c.get("base", mech.graph.root), file=file, field=f"{where}.base")
    if base not in links:
        raise ModelError(f"the URDF has no link {base!r}", file=f, field=f"{where}.base")
    if base == target:
        raise ModelError("a pose closure needs two different links", file=f, field=f"{where}.base")
    xyz = vector(c.get("xyz", [0.0, 0.0, 0.0]), 3, file=file, field=f"{where}.xyz")
    rpy = vector(c.get("rpy", [0.0, 0.0, 0.0]), 3, file=file, field=f"{where}.rpy")
    mech.graph.add_link(base, target, tuple(origin_chain(xyz, rpy)), name=f"pose({target})")


def _add_joint_closure(mech: Mechanism, c: dict, where: str, fixed: dict, links: set[str], joints: list, *,
                       file: Path) -> None:
    """Add one more joint link ``parent -> child``, ``Origin · Motion(q)``, closing a chain."""
    jname = _closure_joint_name(c, where, links, joints, file=file)
    jkind = c.get("joint", "revolute")
    if jkind not in ("revolute", "prismatic", "fixed"):
        raise ModelError(f"joint must be revolute, prismatic or fixed, got {short(jkind)}",
                         file=str(file), field=f"{where}.joint")
    xyz = vector(c.get("xyz", [0.0, 0.0, 0.0]), 3, file=file, field=f"{where}.xyz")
    rpy = vector(c.get("rpy", [0.0, 0.0, 0.0]), 3, file=file, field=f"{where}.rpy")
    chain = origin_chain(xyz, rpy) + _closure_motion(mech, c, where, jname, jkind, fixed, file=file)
    mech.graph.add_link(c["parent"], c["child"], tuple(chain), name=jname)
    mech.anchors[c["parent"]].append(np.array(xyz))


def _closure_joint_name(c: dict, where: str, links: set[str], joints: list, *, file: Path) -> str:
    """A closure joint's fields checked: its new name, and two different links of the URDF."""
    f = str(file)
    check_fields(c, JOINT_FIELDS, file=file, where=where)
    for key in ("name", "parent", "child"):
        if key not in c:
            raise ModelError(f"missing field '{key}'", file=f, field=f"{where}.{key}")
    jname = c["name"]
    if not isinstance(jname, str) or not jname:
        raise ModelError("expected a non-empty string", file=f, field=f"{where}.name")
    if any(j.name == jname for j in joints):
        raise ModelError(f"the URDF already has a joint {jname!r}", file=f, field=f"{where}.name")
    for key in ("parent", "child"):
        name_field(c[key], file=file, field=f"{where}.{key}")
        if c[key] not in links:
            raise ModelError(f"the URDF has no link {c[key]!r}", file=f, field=f"{where}.{key}")
    if c["parent"] == c["child"]:
        raise ModelError("a closure joint needs two different links", file=f, field=f"{where}.child")
    return jname


def _closure_motion(mech: Mechanism, c: dict, where: str, jname: str, jkind: str, fixed: dict, *,
                    file: Path) -> list[Elementary]:
    """``Motion(q)`` of a closure joint about its ``axis`` over its ``range``; empty when ``fixed``."""
    f = str(file)
    if jkind == "fixed":
        for key in ("axis", "range"):
            if key in c:
                raise ModelError(f"a fixed closure takes no '{key}'", file=f, field=f"{where}.{key}")
        return []
    axis = vector(c.get("axis", [1.0, 0.0, 0.0]), 3, file=file, field=f"{where}.axis")
    if not np.linalg.norm(axis) > 0:
        raise ModelError("the axis is the zero vector", file=f, field=f"{where}.axis")
    if jkind == "revolute":
        lo, hi = interval(c.get("range", list(FULL_CIRCLE)), file=file, field=f"{where}.range")
        q = _unknown(mech, fixed, jname, "angle", lo, hi, file=file, field=f"{where}.range")
        return motion_chain("R", axis, q)
    if "range" not in c and jname not in fixed:
        raise ModelError("a prismatic closure needs a 'range'", file=f, field=f"{where}.range")
    lo, hi = interval(c.get("range", 0.0), file=file, field=f"{where}.range")
    q = _unknown(mech, fixed, jname, "length", lo, hi, file=file, field=f"{where}.range")
    return motion_chain("T", axis, q)


# -- the loops -----------------------------------------------------------------------

def _close_loops(mech: Mechanism, *, file: Path) -> None:
    """Grow both expansion trees and add the loop equations; every unknown must be on a loop."""
    f = str(file)
    mech.graph.rebuild_tree()
    mech.fk_graph.rebuild_tree()
    loose = mech.graph.unreachable()
    if loose:
        raise ModelError(f"link {loose[0]!r} is not connected to the root {mech.graph.root!r}", file=f, field="urdf")
    store = mech.store
    add_loops(store, mech.graph)
    used = set().union(*(e.expr.free_symbols for e in store.equations)) if store.equations else set()
    for jt in mech.joints:
        if store.symbol(jt.name) not in used:
            raise ModelError(f"joint {jt.name!r} is on no loop: no closure constrains it "
                             "(hold it in [fixed] or add a closure)", file=f, field="closures")
