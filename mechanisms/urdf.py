"""The ``urdf`` reader: a robot from an URDF file (via yourdfpy), with the loops that close it.

Every URDF link is a frame; every joint a kinematic link from its parent's
frame to its child's, ``Origin · Motion(q)``:

- ``Origin = Tx Ty Tz (xyz) · Rz(yaw) Ry(pitch) Rx(roll)`` (the URDF ``<origin>``);
- revolute and continuous: ``Motion = Rot(axis, q)``; about ``±x, ±y, ±z`` this is
  one elementary rotation ``Rk(±q)``, otherwise ``Rz(α) Ry(β) Rz(q) Ry(-β) Rz(-α)``
  with ``axis = (sin β cos α, sin β sin α, cos β)``;
- prismatic: ``Motion = Trans(q · axis)``, written the same way with ``Tk``;
- fixed (or a joint in ``[fixed]``): the motion at its constant value;
- a closure joint may also be spherical (``Rz Ry Rx``) or universal (``Rot(axis) Rot(axis2)``).

The motions are :mod:`mechanisms.joints`' (shared with spatial linkage files).

Every number is the decimal the model writes (:mod:`mechanisms.values`): the
URDF's ``xyz``, ``rpy``, ``axis`` and limits are read from its XML as rationals
(yourdfpy's float matrices are not used), the TOML's targets, ``[fixed]``
values, axes and ranges as the decimals of the file; each constant reaches the
chain as the floats ``hi + lo`` of :func:`~mechanisms.values.parts`, a bound of
a range rounded outward, and the axis angles ``α, β`` of a general axis are
computed in 50-digit arithmetic (:func:`~mechanisms.values.axis_angles`).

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
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from cuik.app.models import Model, check_fields, number, short
from cuik.app.models import name as name_field
from cuik.core.errors import ModelError, caused_by_interrupt
from cuik.core.store import ConstraintStore
from cuik.kinematics import FULL_CIRCLE, PLANAR_KINDS, Elementary, KinematicGraph, add_loops, link

from .joints import (
    UNIVERSAL_SUFFIXES,
    check_two_axes,
    motion_chain,
    read_axis,
    spherical_chain,
    spherical_ranges,
    universal_chain,
)
from .mechanism import Joint, Mechanism
from .model import to_model
from .values import (
    angle,
    angle_range,
    decimal,
    exact_data,
    exact_interval,
    length,
    length_parts,
    length_range,
    outward,
    parts,
    reduce_angle,
    tolerance,
)

TOP_FIELDS = {"kind", "name", "urdf", "fixed", "closures", "solve", "description"}
POSE_FIELDS = {"type", "link", "base", "xyz", "rpy", "tolerance"}
JOINT_FIELDS = {"type", "name", "joint", "parent", "child", "xyz", "rpy", "axis", "axis2", "range"}
#: the kinds of a closure joint (``joint = ...``)
CLOSURE_JOINTS = ("revolute", "prismatic", "fixed", "spherical", "universal")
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

    Each coordinate and angle is a number or a tuple of floats standing for
    their sum: the :func:`~mechanisms.values.parts` ``(hi, lo)`` of a decimal, or
    an angle reduced modulo 2π (:func:`~mechanisms.values.reduce_angle`), which
    give ``Tx(hi) Tx(lo)``, ``Rz(hi) Rz(lo)``.

    Examples
    --------
    >>> [(e.kind, e.value) for e in origin_chain([1.0, 0.0, 0.0], [0.0, 0.0, 0.5])]
    [('Tx', 1.0), ('Rz', 0.5)]
    >>> [(e.kind, e.value) for e in origin_chain([(0.1, -5.551115123125783e-18), 0, 0], [0, 0, (3.0, 1e-17)])]
    [('Tx', 0.1), ('Tx', -5.551115123125783e-18), ('Rz', 3.0), ('Rz', 1e-17)]
    """
    terms = [(kind, v) for kind, a in (("Tx", xyz[0]), ("Ty", xyz[1]), ("Tz", xyz[2]),
                                       ("Rz", rpy[2]), ("Ry", rpy[1]), ("Rx", rpy[0]))
             for v in (a if isinstance(a, tuple) else (a,))]
    return list(link(*terms))


# -- reading -------------------------------------------------------------------------

def _read_urdf(file: Path, model: Path):
    """The ``yourdfpy.URDF`` of ``file`` (named by the model file ``model``), its structure checked
    first, and its ``<joint>`` elements by name (their numbers are read from them, as written)."""
    root = _check_urdf_xml(file, model)
    return _load_yourdfpy(file, model), {el.get("name"): el for el in root.findall("joint")}


def _check_urdf_xml(file: Path, model: Path) -> ET.Element:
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
    return root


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
    Numbers are read as written (see the module's notes): the TOML file at
    ``path`` is read again for its decimals when it gives ``data``.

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
    data = exact_data(path, data)  # the decimals as the file writes them, not their floats
    name = _model_name(data, file=path)
    robot, xml = _read_urdf(_urdf_file(data, file=path), path)
    fixed, closures = _fixed_and_closures(data, robot.robot.joints, file=path)
    targets = _assemble(path, name, robot, xml, fixed, closures, {}, planar=False)
    slack = _pose_tolerances(targets, closures, file=path)
    return _assemble(path, name, robot, xml, fixed, closures, slack, planar=targets.planar) if slack else targets


def _assemble(path: Path, name: str, robot, xml: dict[str, ET.Element], fixed: dict, closures: list,
              slack: dict[int, float], *, planar: bool) -> Mechanism:
    """The mechanism of the URDF's joints (``xml``: their elements by name) and the closures;
    ``slack[k]``: pose closure ``k``'s tolerance (its slack only ``Tx Ty Rz`` when ``planar``)."""
    links = set(robot.link_map)
    joints = robot.robot.joints
    root = _root_link(links, joints, file=path)
    mech = Mechanism(name=name, graph=KinematicGraph(root), store=ConstraintStore(name=name),
                     anchors={lk: [np.zeros(3)] for lk in links}, fk_graph=KinematicGraph(root))
    for j in joints:
        _add_urdf_joint(mech, j, xml[j.name], fixed, file=path)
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
    """A joint's value in a link: a new unknown over ``[lo, hi]`` (floats already rounded outward;
    an angle's range :func:`~mechanisms.values.angle_range`), or its ``[fixed]`` value as written:
    a length's :func:`~mechanisms.values.parts`, or an angle reduced modulo 2π as the pair ``(hi, lo)``."""
    if jname in fixed:
        if kind == "angle":
            return angle(fixed[jname], file=file, field=f"fixed.{jname}")
        return length_parts(fixed[jname], file=file, field=f"fixed.{jname}")
    if jname in mech.store.names:
        raise ModelError(f"joint name {jname!r} used twice", file=str(file), field=field)
    if lo > hi:
        raise ModelError(f"empty range [{lo}, {hi}]", file=str(file), field=field)
    if kind == "angle":
        lo, hi = angle_range(lo, hi)
    mech.store.add_variable(jname, lo, hi, periodic=(kind == "angle"))
    mech.joints.append(Joint(jname, kind, lo, hi))
    return jname


# -- the URDF's joints ---------------------------------------------------------------

def _add_urdf_joint(mech: Mechanism, j, el: ET.Element, fixed: dict, *, file: Path) -> None:
    """Add an URDF joint's link ``Origin · Motion(q)`` to both graphs, and its anchor on the parent
    (``el``: the joint's XML element, whose numbers are read as written)."""
    _check_joint_kind(j, fixed, file=file)
    xyz, rpy, anchor = _joint_origin(j, el, file=file)
    axis = _joint_axis(j, el, file=file)
    _check_limits(j, file=file)
    chain = origin_chain(xyz, rpy) + _joint_motion(mech, j, el, axis, fixed, file=file)
    mech.graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
    mech.fk_graph.add_link(j.parent, j.child, tuple(chain), name=j.name)
    mech.anchors.setdefault(j.parent, []).append(anchor)


def _check_joint_kind(j, fixed: dict, *, file: Path) -> None:
    """Refuse a joint type this reader does not model, and a mimic joint that is not in ``[fixed]``.

    A mimic joint ``q = multiplier · q_other + offset`` held in ``[fixed]`` is
    a fixed joint like any other (its value is the one given, the coupling not
    imposed); the loop equations have no way to tie two unknowns.
    """
    if j.type not in ("revolute", "continuous", "prismatic", "fixed"):
        raise ModelError(f"joint {j.name!r} has type {j.type!r}; supported: revolute, continuous, "
                         "prismatic, fixed", file=str(file), field="urdf")
    if j.mimic is not None and j.name not in fixed:
        m = j.mimic
        rule = f"{j.name} = {m.multiplier:g} * {m.joint} + {m.offset:g}"
        raise ModelError(f"joint {j.name!r} mimics joint {m.joint!r} ({rule}); cuik cannot tie one joint to "
                         f"another: hold {j.name!r} at the value it should take in the model's [fixed] table "
                         f"(for example [fixed] {j.name} = 0.0), or remove the <mimic> and let it move freely",
                         file=str(file), field="urdf")


def _xml_numbers(el: ET.Element | None, attr: str, default: str, count: int, what: str, j, *,
                 file: Path) -> list[Fraction]:
    """The ``count`` numbers of the attribute ``attr`` of ``el`` (``default`` when absent) as written:
    rationals of the decimals (:func:`~mechanisms.values.decimal`)."""
    text = default if el is None else el.get(attr, default)
    values = [decimal(t) for t in text.split()]
    if len(values) != count or any(v is None for v in values):
        raise ModelError(f"joint {j.name!r}: {what} must be {count} finite numbers, got {short(text)}",
                         file=str(file), field="urdf")
    return values


def _joint_origin(j, el: ET.Element, *, file: Path) -> tuple[list, list, np.ndarray]:
    """``xyz, rpy`` of the joint's ``<origin>`` as written (the identity when it has none): each
    coordinate the :func:`~mechanisms.values.parts` of its decimal, each angle reduced modulo 2π
    (:func:`~mechanisms.values.reduce_angle`); and ``xyz`` in floats, a point for the drawings.

    The numbers are the XML's, not yourdfpy's matrix: rebuilding ``rpy`` from a
    float matrix lost them (a pitch within 4.5e-8 of ±π/2 became ±π/2 exactly).
    """
    origin = el.find("origin")
    xyz = _xml_numbers(origin, "xyz", "0 0 0", 3, "<origin xyz>", j, file=file)
    rpy = _xml_numbers(origin, "rpy", "0 0 0", 3, "<origin rpy>", j, file=file)
    for v in xyz:
        length(float(v), file=file, field=f"urdf: joint {j.name} <origin xyz>")
    return [parts(v) for v in xyz], [reduce_angle(a) for a in rpy], np.array([float(v) for v in xyz])


def _joint_axis(j, el: ET.Element, *, file: Path) -> list[Fraction]:
    """The joint's ``<axis>`` as written (default ``x``); non-zero unless the joint is fixed."""
    axis = _xml_numbers(el.find("axis"), "xyz", "1 0 0", 3, "<axis xyz>", j, file=file)
    if j.type != "fixed" and not any(axis):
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


def _limits(j, el: ET.Element) -> tuple[float, float] | None:
    """The joint's ``<limit lower upper>`` as written, rounded outward; None without both."""
    if j.limit is None or j.limit.lower is None or j.limit.upper is None:
        return None
    limit = el.find("limit")
    ends = [decimal(limit.get(b)) if limit is not None and limit.get(b) is not None else None
            for b in ("lower", "upper")]
    lo, hi = (q if q is not None else Fraction(float(v)) for q, v in zip(ends, (j.limit.lower, j.limit.upper)))
    return outward(lo, hi)


def _joint_motion(mech: Mechanism, j, el: ET.Element, axis, fixed: dict, *, file: Path) -> list[Elementary]:
    """``Motion(q)`` of an URDF joint, ``q`` its unknown (or ``[fixed]`` value); empty for a fixed joint.

    A revolute joint's range is its ``<limit>`` (rounded outward) when that
    spans less than a turn, else :data:`~cuik.kinematics.FULL_CIRCLE` (a
    continuous joint's too): :func:`~mechanisms.values.angle_range`.
    """
    field = f"urdf: joint {j.name}"
    limits = _limits(j, el)
    if j.type in ("revolute", "continuous"):
        lo, hi = FULL_CIRCLE
        if j.type == "revolute" and limits is not None:
            lo, hi = limits
        return motion_chain("R", axis, _unknown(mech, fixed, j.name, "angle", lo, hi, file=file, field=field))
    if j.type == "prismatic":
        if limits is None:
            if j.name not in fixed:
                raise ModelError(f"prismatic joint {j.name!r} needs a <limit lower upper>",
                                 file=str(file), field="urdf")
            lo = hi = 0.0
        else:
            lo, hi = limits
        return motion_chain("T", axis, _unknown(mech, fixed, j.name, "length", lo, hi, file=file, field=field))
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


def _xyz_rpy(c: dict, where: str, *, file: Path) -> tuple[list[tuple[float, ...]], list[tuple[float, float]]]:
    """A closure's ``xyz`` (lengths, as their :func:`~mechanisms.values.parts`) and ``rpy`` (angles
    reduced modulo 2π), as written; by default zero."""
    out = []
    for key, read in (("xyz", length_parts), ("rpy", angle)):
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
    if jkind not in CLOSURE_JOINTS:
        raise ModelError(f"joint must be one of {', '.join(CLOSURE_JOINTS)}, got {short(jkind)}",
                         file=str(file), field=f"{where}.joint")
    xyz, rpy = _xyz_rpy(c, where, file=file)
    chain = origin_chain(xyz, rpy) + _closure_motion(mech, c, where, jname, jkind, fixed, file=file)
    mech.graph.add_link(c["parent"], c["child"], tuple(chain), name=jname)
    mech.anchors[c["parent"]].append(np.array([sum(v) for v in xyz]))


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
        for key in ("axis", "axis2", "range"):
            if key in c:
                raise ModelError(f"a fixed closure takes no '{key}'", file=f, field=f"{where}.{key}")
        return []
    if jkind == "spherical":
        return _spherical_motion(mech, c, where, jname, fixed, file=file)
    if jkind == "universal":
        return _universal_motion(mech, c, where, jname, fixed, file=file)
    if "axis2" in c:
        raise ModelError(f"a {jkind} closure takes no 'axis2'", file=f, field=f"{where}.axis2")
    axis = read_axis(c.get("axis", [1.0, 0.0, 0.0]), 3, file=file, field=f"{where}.axis")
    if jkind == "revolute":
        lo, hi = exact_interval(c.get("range", list(FULL_CIRCLE)), file=file, field=f"{where}.range")
        q = _unknown(mech, fixed, jname, "angle", lo, hi, file=file, field=f"{where}.range")
        return motion_chain("R", axis, q)
    if "range" not in c and jname not in fixed:
        raise ModelError("a prismatic closure needs a 'range'", file=f, field=f"{where}.range")
    lo, hi = length_range(c.get("range", 0.0), file=file, field=f"{where}.range")
    q = _unknown(mech, fixed, jname, "length", lo, hi, file=file, field=f"{where}.range")
    return motion_chain("T", axis, q)


def _spherical_motion(mech: Mechanism, c: dict, where: str, jname: str, fixed: dict, *,
                      file: Path) -> list[Elementary]:
    """A spherical closure joint (a ball joint): ``Rz(a) Ry(b) Rx(c)``, its Z-Y-X angles the three
    unknowns ``NAME.z``, ``NAME.y``, ``NAME.x`` (:func:`~mechanisms.joints.spherical_chain`).

    Every rotation is ``Rz(a) Ry(b) Rx(c)`` with ``a, c`` in a whole turn and
    ``b ∈ [-π/2, π/2]`` (the closed range: at ``b = ±π/2``, the gimbal lock, ``a`` and
    ``c`` are one angle's two parts, a curve of solutions, enclosed all the same), so
    ``NAME.y`` ranges there by default: each relative rotation once, not twice.
    ``range`` narrows the three together (:func:`~mechanisms.joints.spherical_ranges`).
    """
    if "axis" in c or "axis2" in c:
        key = "axis" if "axis" in c else "axis2"
        raise ModelError(f"a spherical closure takes no '{key}' (it turns about every axis)",
                         file=str(file), field=f"{where}.{key}")
    given = exact_interval(c["range"], file=file, field=f"{where}.range") if "range" in c else None
    values = [_unknown(mech, fixed, f"{jname}.{suffix}", "angle", lo, hi, file=file, field=f"{where}.range")
              for suffix, lo, hi in spherical_ranges(given)]
    return spherical_chain(values)


def _universal_motion(mech: Mechanism, c: dict, where: str, jname: str, fixed: dict, *,
                      file: Path) -> list[Elementary]:
    """A universal closure joint (a Hooke joint): ``Rot(axis, q1) · Rot(axis2, q2)``, the second
    axis in the frame the first rotation turned (default ``axis`` x, ``axis2`` y; not parallel),
    the unknowns ``NAME.1`` and ``NAME.2`` over ``range`` (default a whole turn):
    :func:`~mechanisms.joints.universal_chain`."""
    first = read_axis(c.get("axis", [1.0, 0.0, 0.0]), 3, file=file, field=f"{where}.axis")
    second = read_axis(c.get("axis2", [0.0, 1.0, 0.0]), 3, file=file, field=f"{where}.axis2")
    check_two_axes(first, second, file=file, field=f"{where}.axis2")
    lo, hi = exact_interval(c["range"], file=file, field=f"{where}.range") if "range" in c else FULL_CIRCLE
    values = [_unknown(mech, fixed, f"{jname}.{k}", "angle", lo, hi, file=file, field=f"{where}.range")
              for k in UNIVERSAL_SUFFIXES]
    return universal_chain(first, second, values)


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
