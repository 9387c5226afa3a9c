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
(inverse kinematics), followed by a small slack ``Tx Ty Tz Rz Ry Rx`` over
``[-tolerance, tolerance]`` when the target has a tolerance (only ``Tx Ty Rz``
in a planar mechanism); a ``joint`` closure is one more joint link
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
from cuik.core.errors import ModelError, caused_by_interrupt
from cuik.core.store import ConstraintStore
from cuik.kinematics import FULL_CIRCLE, PLANAR_KINDS, Elementary, KinematicGraph, add_loops, link

from .mechanism import Joint, Mechanism
from .model import to_model
from .values import angle, angle_range, length, length_range, tolerance

TOP_FIELDS = {"kind", "name", "urdf", "fixed", "closures", "solve", "description"}
POSE_FIELDS = {"type", "link", "base", "xyz", "rpy", "tolerance"}
JOINT_FIELDS = {"type", "name", "joint", "parent", "child", "xyz", "rpy", "axis", "range"}
#: how close to ±1 a unit axis's component makes it that coordinate axis
AXIS_TOL = 1e-12
#: the tolerance of a pose target without one, when the mechanism is
#: over-determined (more loop equations than unknowns): a target computed in
#: floats is then reachable only up to its rounding (about 1e-16 of the robot's
#: size), which this covers a million times over while staying below the
#: default epsilon 1e-8 (so the slack is never bisected). A target of a square
#: system is exact by default: its solutions are certified.
DEFAULT_TOLERANCE = 1e-9
#: the slack of a pose target: translations along, then rotations about, the
#: target frame's axes (a planar mechanism keeps the planar ones)
SLACK = (("Tx", "dx"), ("Ty", "dy"), ("Tz", "dz"), ("Rz", "rz"), ("Ry", "ry"), ("Rx", "rx"))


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

    Each angle of ``rpy`` is a number or a pair ``(hi, lo)`` standing for
    ``hi + lo`` (an angle reduced modulo 2π, :func:`~mechanisms.values.reduce_angle`):
    ``Rz(hi) Rz(lo)``.

    Examples
    --------
    >>> [(e.kind, e.value) for e in origin_chain([1.0, 0.0, 0.0], [0.0, 0.0, 0.5])]
    [('Tx', 1.0), ('Rz', 0.5)]
    >>> [(e.kind, e.value) for e in origin_chain([0.0, 0.0, 0.0], [0.0, 0.0, (3.0, 1e-17)])]
    [('Rz', 3.0), ('Rz', 1e-17)]
    """
    turns = [(kind, v) for kind, a in (("Rz", rpy[2]), ("Ry", rpy[1]), ("Rx", rpy[0]))
             for v in (a if isinstance(a, tuple) else (a,))]
    return list(link(("Tx", xyz[0]), ("Ty", xyz[1]), ("Tz", xyz[2]), *turns))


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
        if file.is_dir():
            raise ModelError(f"{short(str(file), 200)} is a directory; expected an URDF file (the 'urdf' field "
                             "is relative to the model file's directory)", file=f, field="urdf")
        if not file.is_file():
            raise ModelError(f"no such URDF file: {short(file.name)} (looked for {short(str(file), 200)}; the 'urdf' "
                             "field is relative to the model file's directory)", file=f, field="urdf")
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
    _check_tree(root, f)


def _check_tree(root: ET.Element, f: str) -> None:
    """Refuse an URDF whose joints do not make its links one tree, saying what is wrong: a joint
    naming a link the URDF lacks, a name used twice, a link with two parents, a loop, several roots."""
    links: list[str] = []
    for el in root.findall("link"):
        if el.get("name") in links:
            raise ModelError(f"two <link> elements are named {el.get('name')!r}; link names must be unique",
                             file=f, field="urdf")
        links.append(el.get("name"))
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (joint, parent link)
    joints: set[str] = set()
    for el in root.findall("joint"):
        jname, parent, child = el.get("name"), el.find("parent").get("link"), el.find("child").get("link")
        if jname in joints:
            raise ModelError(f"two <joint> elements are named {jname!r}; joint names must be unique",
                             file=f, field="urdf")
        joints.add(jname)
        for tag, lk in (("parent", parent), ("child", child)):
            if lk not in links:
                raise ModelError(f"joint {jname!r} names the {tag} link {lk!r}, which the URDF does not define "
                                 f"(expected one of its <link> names: {_listing(links)})", file=f, field="urdf")
        if parent == child:
            raise ModelError(f"joint {jname!r} has the link {parent!r} as both parent and child; "
                             "expected two different links", file=f, field="urdf")
        if child in parent_of:
            raise ModelError(f"link {child!r} is the child of two joints, {parent_of[child][0]!r} and {jname!r}; "
                             "an URDF is a tree, each link the child of at most one joint (close a loop with "
                             "a [[closures]] table of type \"joint\" in the model instead)", file=f, field="urdf")
        parent_of[child] = (jname, parent)
    for lk in links:  # with one parent per link, a walk up either reaches a root or goes round a loop
        walk = [lk]
        while walk[-1] in parent_of and parent_of[walk[-1]][1] not in walk:
            walk.append(parent_of[walk[-1]][1])
        if walk[-1] in parent_of:
            start = walk.index(parent_of[walk[-1]][1])
            cycle = walk[start:][::-1] + [walk[-1]]
            raise ModelError(f"the URDF's joints make a loop, {' -> '.join(map(repr, cycle))}; an URDF is a tree "
                             "with one root link (give one joint of the loop as a [[closures]] table of type "
                             "\"joint\" in the model instead)", file=f, field="urdf")
    roots = [lk for lk in links if lk not in parent_of]
    if len(roots) > 1:
        raise ModelError(f"the URDF's links make {len(roots)} separate trees, with the roots {_listing(roots)}; "
                         "expected one tree (every link but one the child of a joint)", file=f, field="urdf")


def _listing(names: list[str], most: int = 8) -> str:
    """``'a', 'b', 'c'`` (at most ``most`` names, then how many more)."""
    shown = ", ".join(short(n, 40) for n in names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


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
        if caused_by_interrupt(exc):  # a Ctrl-C inside its parser, wrapped: still a Ctrl-C
            raise KeyboardInterrupt from exc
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

        A pose target with a tolerance adds its slack unknowns last
        (``tool.dx``, ``tool.dy``, ``tool.rz``, ...: :data:`SLACK`).

    Raises
    ------
    ModelError
        On an unknown field, an unreadable or unsupported URDF, a bad closure,
        or a joint no closure constrains.

    Notes
    -----
    The mechanism is first built with exact targets. A pose closure's
    ``tolerance`` (or :data:`DEFAULT_TOLERANCE` when it gives none and that
    mechanism is over-determined, with more primary loop equations than
    unknowns) then builds it again with the slacks.

    Examples
    --------
    Two joints of the planar 3R arm (``models/robots/planar3r.urdf``), the third
    held, and a full planar pose: over-determined, so the default tolerance
    adds the slack of the target (planar: ``dx, dy, rz``):

    >>> robots = Path(__file__).parents[1] / "models" / "robots"
    >>> closure = {"type": "pose", "link": "tool", "xyz": [1.5, 0.5, 0.0], "rpy": [0.0, 0.0, 0.6]}
    >>> mech = build(robots / "m.toml", {"kind": "urdf", "urdf": "planar3r.urdf",
    ...                                  "fixed": {"wrist": -0.6}, "closures": [closure]})
    >>> mech.store.names
    ['shoulder', 'elbow', 'tool.dx', 'tool.dy', 'tool.rz']
    >>> [(v.lo, v.hi) for v in mech.store.variables][-1]
    (-1e-09, 1e-09)
    """
    path = Path(path)
    check_fields(data, TOP_FIELDS, file=path)
    name = _model_name(data, file=path)
    robot = _read_urdf(_urdf_file(data, file=path), path)
    fixed, closures = _fixed_and_closures(data, robot.robot.joints, file=path)
    exact = _assemble(path, name, robot, fixed, closures, {}, planar=False)
    slack = _pose_tolerances(exact, closures, file=path)
    return _assemble(path, name, robot, fixed, closures, slack, planar=exact.planar) if slack else exact


def _assemble(path: Path, name: str, robot, fixed: dict, closures: list, slack: dict[int, float], *,
              planar: bool) -> Mechanism:
    """The mechanism of the URDF's joints and the closures; ``slack[k]``: pose closure ``k``'s tolerance
    (its slack only ``Tx Ty Rz`` when ``planar``)."""
    links = set(robot.link_map)
    joints = robot.robot.joints
    root = _root_link(links, joints, file=path)
    mech = Mechanism(name=name, graph=KinematicGraph(root), store=ConstraintStore(name=name),
                     anchors={lk: [np.zeros(3)] for lk in links}, fk_graph=KinematicGraph(root))
    for j in joints:
        _add_urdf_joint(mech, j, fixed, file=path)
    slacks: list[tuple[str, str, float]] = []
    # every name an unknown may have: a slack takes none of them
    taken = {j.name for j in joints} | {c.get("name") for c in closures if isinstance(c, dict)}
    for k, c in enumerate(closures):
        where = f"closures[{k}]"
        if isinstance(c, dict) and c.get("type") == "pose":
            _add_pose_closure(mech, c, where, links, slacks, slack.get(k, 0.0), planar, taken, file=path)
        else:
            _add_closure(mech, c, where, fixed, links, joints, file=path)
    for sname, kind, tol in slacks:
        mech.store.add_variable(sname, -tol, tol)
        mech.joints.append(Joint(sname, kind, -tol, tol, slack=True))
    _close_loops(mech, file=path)
    return mech


def _pose_tolerances(exact: Mechanism, closures: list, *, file: Path) -> dict[int, float]:
    """The positive tolerance of each pose closure (by index): its ``tolerance``, else
    :data:`DEFAULT_TOLERANCE` when the mechanism built with exact targets is over-determined."""
    out = {}
    for k, c in enumerate(closures):
        if c.get("type") != "pose":
            continue
        if "tolerance" in c:
            tol = tolerance(c["tolerance"], file=file, field=f"closures[{k}].tolerance")
        else:
            tol = DEFAULT_TOLERANCE if exact.dof < 0 else 0.0
        if tol > 0:
            out[k] = tol
    return out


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
             file: Path, field: str) -> str | tuple[float, ...]:
    """A joint's value in a link: a new unknown over ``[lo, hi]`` (an angle's range
    :func:`~mechanisms.values.angle_range`), or its ``[fixed]`` value: a length, or
    an angle reduced modulo 2π as the pair ``(hi, lo)``."""
    if jname in fixed:
        if kind == "angle":
            return angle(fixed[jname], file=file, field=f"fixed.{jname}")
        return (length(fixed[jname], file=file, field=f"fixed.{jname}"),)
    if jname in mech.store.names:
        raise ModelError(f"joint name {jname!r} used twice", file=str(file), field=field)
    if lo > hi:
        raise ModelError(f"empty range [{lo}, {hi}]", file=str(file), field=field)
    if kind == "angle":
        lo, hi = angle_range(lo, hi)
    mech.store.add_variable(jname, lo, hi, periodic=(kind == "angle"))
    mech.joints.append(Joint(jname, kind, lo, hi))
    return jname


def _motion(kind: str, axis, q: str | tuple[float, ...]) -> list[Elementary]:
    """:func:`motion_chain` of an unknown's name, or of a fixed value given in parts (summed)."""
    if isinstance(q, str):
        return motion_chain(kind, axis, q)
    return [e for k, v in enumerate(q) if k == 0 or v != 0 for e in motion_chain(kind, axis, v)]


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
    xyz, rpy = matrix_rpy(origin)
    for v in xyz:
        length(v, file=file, field=f"urdf: joint {j.name} <origin xyz>")
    return xyz, rpy


def _joint_axis(j, *, file: Path) -> np.ndarray:
    """The joint's ``<axis>`` (default ``x``); non-zero unless the joint is fixed."""
    axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
    if axis.shape != (3,) or not np.isfinite(axis).all():
        raise ModelError(f"joint {j.name!r}: <axis xyz> must be 3 finite numbers", file=str(file), field="urdf")
    if j.type != "fixed" and not np.linalg.norm(axis) > 0:
        raise ModelError(f"joint {j.name!r} has a zero axis", file=str(file), field="urdf")
    return axis


def _check_limits(j, *, file: Path) -> None:
    """Refuse a ``<limit>`` bound that is not finite (or, of a prismatic joint, beyond a length)."""
    if j.limit is None:
        return
    for bound in ("lower", "upper"):
        v = getattr(j.limit, bound)
        if v is not None and not math.isfinite(v):
            raise ModelError(f"joint {j.name!r}: <limit {bound}> must be finite, got {v}",
                             file=str(file), field="urdf")
        if v is not None and j.type == "prismatic":
            length(v, file=file, field=f"urdf: joint {j.name} <limit {bound}>")


def _joint_motion(mech: Mechanism, j, axis: np.ndarray, fixed: dict, *, file: Path) -> list[Elementary]:
    """``Motion(q)`` of an URDF joint, ``q`` its unknown (or ``[fixed]`` value); empty for a fixed joint.

    A revolute joint's range is its ``<limit>`` when that spans less than a
    turn, else :data:`~cuik.kinematics.FULL_CIRCLE` (a continuous joint's too):
    :func:`~mechanisms.values.angle_range`.
    """
    field = f"urdf: joint {j.name}"
    if j.type in ("revolute", "continuous"):
        lo, hi = FULL_CIRCLE
        if j.type == "revolute" and j.limit is not None and j.limit.lower is not None \
                and j.limit.upper is not None:
            lo, hi = float(j.limit.lower), float(j.limit.upper)
        return _motion("R", axis, _unknown(mech, fixed, j.name, "angle", lo, hi, file=file, field=field))
    if j.type == "prismatic":
        if j.limit is None or j.limit.lower is None or j.limit.upper is None:
            if j.name not in fixed:
                raise ModelError(f"prismatic joint {j.name!r} needs a <limit lower upper>",
                                 file=str(file), field="urdf")
            lo = hi = 0.0
        else:
            lo, hi = float(j.limit.lower), float(j.limit.upper)
        return _motion("T", axis, _unknown(mech, fixed, j.name, "length", lo, hi, file=file, field=field))
    return []


# -- closures ------------------------------------------------------------------------

def _add_closure(mech: Mechanism, c: Any, where: str, fixed: dict, links: set[str], joints: list, *,
                 file: Path) -> None:
    """Add one ``[[closures]]`` table that is not a pose closure: a ``joint`` closure."""
    if not isinstance(c, dict):
        raise ModelError("expected a table", file=str(file), field=where)
    ctype = c.get("type")
    if ctype == "joint":
        _add_joint_closure(mech, c, where, fixed, links, joints, file=file)
    else:
        raise ModelError(f"type must be 'pose' or 'joint', got {ctype!r}", file=str(file), field=f"{where}.type")


def _add_pose_closure(mech: Mechanism, c: dict, where: str, links: set[str], slacks: list, tol: float,
                      planar: bool, taken: set, *, file: Path) -> None:
    """Add the link ``base -> link`` of a target pose (``base`` defaults to the root): constant, or
    followed by a slack over ``[-tol, tol]`` when ``tol > 0``, whose unknowns are appended to ``slacks``
    as ``(name, kind, tol)`` (only ``Tx Ty Rz`` when ``planar``), named ``<link>.dx`` ... or, when a
    joint or an earlier slack has such a name, ``closures[k].dx`` ... (``taken``: the joints' names)."""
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
    xyz, rpy = _xyz_rpy(c, where, file=file)
    if "tolerance" in c:
        tolerance(c["tolerance"], file=file, field=f"{where}.tolerance")
    chain = origin_chain(xyz, rpy)
    used = taken | {s[0] for s in slacks}
    prefix = next((p for p in (target, where) if not {f"{p}.{s}" for _, s in SLACK} & used), None)
    if prefix is None and tol > 0:
        raise ModelError(f"the tolerance's unknowns would be named {where}.dx ... but a joint has such a name; "
                         "rename that joint", file=f, field=f"{where}.tolerance")
    for kind, suffix in SLACK if tol > 0 else ():
        if planar and kind not in PLANAR_KINDS:
            continue
        slacks.append((f"{prefix}.{suffix}", "length" if kind[0] == "T" else "angle", tol))
        chain.append(Elementary(kind, f"{prefix}.{suffix}"))
    mech.graph.add_link(base, target, tuple(chain), name=f"pose({target})")


def _xyz_rpy(c: dict, where: str, *, file: Path) -> tuple[list[float], list[tuple[float, float]]]:
    """A closure's ``xyz`` (lengths) and ``rpy`` (angles reduced modulo 2π), by default zero."""
    out = []
    for key, read in (("xyz", length), ("rpy", angle)):
        value = c.get(key, [0.0, 0.0, 0.0])
        if not isinstance(value, list) or len(value) != 3:
            raise ModelError(f"expected 3 numbers, got {short(value)}", file=str(file), field=f"{where}.{key}")
        out.append([read(v, file=file, field=f"{where}.{key}[{i}]") for i, v in enumerate(value)])
    return out[0], out[1]


def _add_joint_closure(mech: Mechanism, c: dict, where: str, fixed: dict, links: set[str], joints: list, *,
                       file: Path) -> None:
    """Add one more joint link ``parent -> child``, ``Origin · Motion(q)``, closing a chain."""
    jname = _closure_joint_name(c, where, links, joints, file=file)
    jkind = c.get("joint", "revolute")
    if jkind not in ("revolute", "prismatic", "fixed"):
        raise ModelError(f"joint must be revolute, prismatic or fixed, got {short(jkind)}",
                         file=str(file), field=f"{where}.joint")
    xyz, rpy = _xyz_rpy(c, where, file=file)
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
        return _motion("R", axis, q)
    if "range" not in c and jname not in fixed:
        raise ModelError("a prismatic closure needs a 'range'", file=f, field=f"{where}.range")
    lo, hi = length_range(c.get("range", 0.0), file=file, field=f"{where}.range")
    q = _unknown(mech, fixed, jname, "length", lo, hi, file=file, field=f"{where}.range")
    return _motion("T", axis, q)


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
