"""The ``linkage`` reader: a mechanism of rigid bodies and joints, planar or spatial.

Each joint is a kinematic link from its first body's frame to its second's. In a
planar linkage (the default, ``space = "planar"``), points ``[x, y]``:

- revolute: ``Trans(pA) · Rot(θ) · Trans(-pB)``, θ the joint's angle;
- prismatic: ``Trans(pA) · Trans(d · u) · Rot(angle) · Trans(-pB)``, ``u`` the unit
  axis, written ``Tx Ty · Rz(α) Tx(d) Rz(angle - α) · Tx Ty`` with ``α = atan2(u)``.

In a spatial linkage (``space = "spatial"``), points ``[x, y, z]``, every joint
``Trans(pA) · Motion · Trans(-pB)`` with the motions of :mod:`mechanisms.joints`
(those of the URDF closure joints), so that at zero joint values the two bodies'
frames are parallel and their points ``pA``, ``pB`` coincide:

- revolute: ``Motion = Rot(u, θ)``, ``u`` the ``axis`` (in the first body's frame,
  which is also the second's: the rotation keeps it);
- prismatic: ``Motion = Trans(d · u / |u|)``;
- spherical: ``Motion = Rz(a) Ry(b) Rx(c)``, the unknowns ``NAME.z, NAME.y, NAME.x``
  with ``b ∈ [-π/2, π/2]`` (rounded outward): each relative rotation once;
- universal: ``Motion = Rot(u, q1) Rot(v, q2)``, ``u`` the ``axis`` in the first
  body's frame, ``v`` the ``axis2`` in the second's; the unknowns ``NAME.1, NAME.2``.

Numbers are the decimals the file writes (:mod:`mechanisms.values`): a point's
coordinate, a fixed offset or angle reaches the chain as the floats ``hi + lo``
of its decimal, a range is rounded outward, and an axis's angle ``α`` is computed
in 50-digit arithmetic (:func:`~mechanisms.values.axis_angles`).

Every independent cycle of the body–joint graph (a breadth-first expansion tree
from the ground; see :mod:`cuik.kinematics`) is a loop equation: planar (``x, y``
and the angle) when every link of it is planar, else spatial (``SE(3)``: the
translation and the rotation, :func:`cuik.kinematics.loop_equations`). The
unknowns are the joint values that are not fixed, named by their joints.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cuik.app.models import Model, check_fields, short, vector
from cuik.core.errors import ModelError
from cuik.core.store import ConstraintStore
from cuik.kinematics import FULL_CIRCLE, KinematicGraph, Link, add_loops, link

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
    axis_angles,
    exact,
    exact_data,
    exact_interval,
    length_parts,
    length_range,
)

TOP_FIELDS = {"kind", "name", "space", "ground", "bodies", "joints", "solve", "description"}
#: the values of ``space``: the default, and the linkage in 3-D
SPACES = ("planar", "spatial")
#: the fields of each joint type, in a planar linkage
JOINT_FIELDS = {
    "revolute": {"name", "type", "bodies", "points", "angle", "range"},
    "prismatic": {"name", "type", "bodies", "points", "axis", "angle", "range", "offset"},
}
#: the fields of each joint type, in a spatial linkage
SPATIAL_JOINT_FIELDS = {
    "revolute": {"name", "type", "bodies", "points", "axis", "angle", "range"},
    "prismatic": {"name", "type", "bodies", "points", "axis", "range", "offset"},
    "spherical": {"name", "type", "bodies", "points", "range"},
    "universal": {"name", "type", "bodies", "points", "axis", "axis2", "range"},
}


def load(path: Path, data: dict[str, Any]) -> Model:
    """Compile a ``linkage`` model into a :class:`~cuik.app.models.Model`.

    Raises
    ------
    ModelError
        On an unknown field or body, a malformed joint, an empty range, a body
        no loop constrains or a body not connected to the ground; in a spatial
        linkage also a missing axis, an axis of zero length, a universal joint
        with parallel axes.
    """
    return to_model(build(path, data), "linkage", path, data)


def _text(value: Any, *, file: Path, field: str) -> str:
    """``value`` as a non-empty string, or a :class:`ModelError` on ``field``."""
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"expected a non-empty string, got {value!r}", file=str(file), field=field)
    return value


def build(path: Path, data: dict[str, Any]) -> Mechanism:
    """The :class:`~mechanisms.mechanism.Mechanism` of a ``linkage`` model's data.

    Parameters
    ----------
    path : Path
        The model file (for messages, and the default name: its stem).
    data : dict
        The file's parsed TOML.

    Returns
    -------
    Mechanism
        One store variable per joint that is not fixed, in the order of the
        joints (three for a spherical joint, two for a universal one); one loop
        equation per independent cycle.

    Raises
    ------
    ModelError
        As :func:`load`.

    Examples
    --------
    A four-bar with its crank angle given (``models/linkages/four-bar.toml``):

    >>> joints = [
    ...     {"name": "O2", "type": "revolute", "bodies": ["ground", "crank"], "angle": 0.7},
    ...     {"name": "A", "type": "revolute", "bodies": ["crank", "coupler"], "points": [[1.5, 0], [0, 0]]},
    ...     {"name": "B", "type": "revolute", "bodies": ["coupler", "rocker"], "points": [[3.5, 0], [0, 0]]},
    ...     {"name": "O4", "type": "revolute", "bodies": ["rocker", "ground"], "points": [[3, 0], [4, 0]]},
    ... ]
    >>> mech = build(Path("four-bar.toml"), {"kind": "linkage", "joints": joints})
    >>> mech.name, [j.name for j in mech.joints], mech.dof
    ('four-bar', ['A', 'B', 'O4'], 0)

    A spatial linkage: a crank about z whose tip a ball joint ties to a rod
    hanging from a Hooke joint on the ground (an R-S-U chain closed by the ground):

    >>> joints = [
    ...     {"name": "O", "type": "revolute", "bodies": ["ground", "crank"], "axis": [0, 0, 1]},
    ...     {"name": "A", "type": "spherical", "bodies": ["crank", "rod"], "points": [[1, 0, 0], [0, 0, 0]]},
    ...     {"name": "U", "type": "universal", "bodies": ["rod", "ground"], "axis": [1, 0, 0], "axis2": [0, 1, 0],
    ...      "points": [[0, 0, 2], [1, 0, 2]]},
    ... ]
    >>> mech = build(Path("rsu.toml"), {"kind": "linkage", "space": "spatial", "joints": joints})
    >>> [j.name for j in mech.joints], mech.planar, mech.dof
    (['O', 'A.z', 'A.y', 'A.x', 'U.1', 'U.2'], False, 0)
    """
    path = Path(path)
    check_fields(data, TOP_FIELDS, file=path)
    data = exact_data(path, data)  # the decimals as the file writes them, not their floats
    name = _text(data.get("name", path.stem), file=path, field="name")
    space = _space(data, file=path)
    ground = _text(data.get("ground", "ground"), file=path, field="ground")
    declared = _declared_bodies(data, ground, file=path)
    joints = _joint_tables(data, file=path)
    mech = Mechanism(name=name, graph=KinematicGraph(ground), store=ConstraintStore(name=name))
    nxg = _BodyGraph()
    seen: set[str] = set()
    for k, joint in enumerate(joints):
        _add_joint(mech, nxg, joint, k, seen, declared, spatial=space == "spatial", file=path)
    _check_connected(mech.graph, nxg, file=path)
    mech.anchors = {body: _dedupe(pts) for body, pts in mech.anchors.items()}
    add_loops(mech.store, mech.graph)
    return mech


def _space(data: dict[str, Any], *, file: Path) -> str:
    """The ``space`` field: ``"planar"`` (the default) or ``"spatial"``."""
    space = data.get("space", "planar")
    if not isinstance(space, str) or space not in SPACES:
        raise ModelError(f"space must be 'planar' or 'spatial', got {short(space)}", file=str(file), field="space")
    return space


def _declared_bodies(data: dict[str, Any], ground: str, *, file: Path) -> list[str] | None:
    """The optional ``bodies`` list (``None`` when absent); it must hold the ground."""
    if "bodies" not in data:
        return None
    if not isinstance(data["bodies"], list):
        raise ModelError("expected a list of body names", file=str(file), field="bodies")
    declared = [_text(b, file=file, field=f"bodies[{i}]") for i, b in enumerate(data["bodies"])]
    if ground not in declared:
        raise ModelError(f"the ground {ground!r} is not among the bodies", file=str(file), field="bodies")
    return declared


def _joint_tables(data: dict[str, Any], *, file: Path) -> list:
    """The ``[[joints]]`` tables: a non-empty list."""
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints:
        raise ModelError("a linkage needs at least one [[joints]] table", file=str(file), field="joints")
    return joints


def _add_joint(mech: Mechanism, nxg: _BodyGraph, joint: Any, k: int, seen: set[str],
               declared: list[str] | None, *, spatial: bool, file: Path) -> None:
    """Add joint number ``k`` to ``mech`` (its link, unknowns, anchors) and to the body graph ``nxg``."""
    jtype, jname, where = _joint_head(joint, k, seen, spatial, file=file)
    a, b = _joint_bodies(joint, where, declared, file=file)
    pa, pb = _joint_points(joint, where, 3 if spatial else 2, file=file)
    if spatial:
        chain = _spatial_link(mech, joint, jtype, jname, where, pa, pb, file=file)
    elif jtype == "revolute":
        chain = _revolute_link(mech, joint, jname, where, pa, pb, file=file)
    else:
        chain = _prismatic_link(mech, joint, jname, where, pa, pb, file=file)
    mech.graph.add_link(a, b, chain, name=jname)
    nxg.add_joint(a, b, jname)
    at_a, at_b = (np.array([sum(c) for c in p] + [0.0] * (3 - len(p))) for p in (pa, pb))  # drawn: floats will do
    mech.anchors.setdefault(a, []).append(at_a)
    mech.anchors.setdefault(b, []).append(at_b)
    if jtype == "prismatic":
        mech.segments.append((a, at_a, b, at_b))


def _joint_head(joint: Any, k: int, seen: set[str], spatial: bool, *, file: Path) -> tuple[str, str, str]:
    """Joint number ``k``'s type and (new) name, and ``where`` it is for messages."""
    f = str(file)
    where = f"joints[{k}]"
    if not isinstance(joint, dict):
        raise ModelError("expected a table", file=f, field=where)
    jtype = joint.get("type")
    fields = SPATIAL_JOINT_FIELDS if spatial else JOINT_FIELDS
    if not isinstance(jtype, str) or jtype not in fields:
        if spatial:
            raise ModelError(f"type must be 'revolute', 'prismatic', 'spherical' or 'universal', got {short(jtype)}",
                             file=f, field=f"{where}.type")
        hint = (f" (a {jtype} joint is spatial: write space = \"spatial\" and give points [x, y, z])"
                if isinstance(jtype, str) and jtype in SPATIAL_JOINT_FIELDS else "")
        raise ModelError(f"type must be 'revolute' or 'prismatic', got {short(jtype)}{hint}",
                         file=f, field=f"{where}.type")
    if jtype == "spherical":
        for key in ("axis", "axis2"):
            if key in joint:
                raise ModelError(f"a spherical joint takes no '{key}' (it turns about every axis)",
                                 file=f, field=f"{where}.{key}")
    check_fields(joint, fields[jtype], file=file, where=where)
    if "name" not in joint:
        raise ModelError("missing field 'name'", file=f, field=f"{where}.name")
    jname = _text(joint["name"], file=file, field=f"{where}.name")
    where = f"joints[{k}] ({jname})"
    if jname in seen:
        raise ModelError(f"joint name {jname!r} used twice", file=f, field=f"{where}.name")
    seen.add(jname)
    return jtype, jname, where


def _joint_bodies(joint: dict, where: str, declared: list[str] | None, *, file: Path) -> tuple[str, str]:
    """The two different bodies ``[A, B]`` a joint connects (declared ones, if ``bodies`` is given)."""
    f = str(file)
    bodies = joint.get("bodies")
    if not isinstance(bodies, list) or len(bodies) != 2:
        raise ModelError("expected two body names [A, B]", file=f, field=f"{where}.bodies")
    a, b = (_text(x, file=file, field=f"{where}.bodies") for x in bodies)
    if a == b:
        raise ModelError(f"a joint connects two different bodies, got {a!r} twice", file=f, field=f"{where}.bodies")
    for body in (a, b):
        if declared is not None and body not in declared:
            raise ModelError(f"unknown body {body!r} (bodies are {', '.join(declared)})",
                             file=f, field=f"{where}.bodies")
    return a, b


def _joint_points(joint: dict, where: str, dim: int, *, file: Path) -> tuple[list[tuple], list[tuple]]:
    """The joint's point ``pA`` on its first body and ``pB`` on its second (default: both origins),
    ``dim`` coordinates each, every coordinate as the :func:`~mechanisms.values.parts` of its decimal."""
    points = joint.get("points", [[0.0] * dim, [0.0] * dim])
    if not isinstance(points, list) or len(points) != 2:
        shape = "[[xA, yA], [xB, yB]]" if dim == 2 else "[[xA, yA, zA], [xB, yB, zB]]"
        raise ModelError(f"expected two points {shape}", file=str(file), field=f"{where}.points")
    return tuple(_point(p, dim, file=file, field=f"{where}.points[{i}]") for i, p in enumerate(points))


def _point(value: Any, dim: int, *, file: Path, field: str) -> list[tuple[float, ...]]:
    """A point ``[x, y]`` (``[x, y, z]`` when ``dim`` is 3) of :func:`~mechanisms.values.length` s,
    as their parts."""
    if not isinstance(value, list) or len(value) != dim:
        where = "" if dim == 2 else " (a spatial linkage's points are [x, y, z])"
        raise ModelError(f"expected {dim} numbers, got {short(value)}{where}", file=str(file), field=field)
    return [length_parts(v, file=file, field=f"{field}[{i}]") for i, v in enumerate(value)]


def _trans(p, sign: int) -> list[tuple[str, float]]:
    """``Trans(±p)`` of a point given as parts: ``Tx(±x_hi) Tx(±x_lo) Ty(±y_hi) Ty(±y_lo)``
    (and ``Tz(±z_hi) Tz(±z_lo)`` for a point in 3-D)."""
    return [(kind, sign * v) for kind, c in zip(("Tx", "Ty", "Tz"), p) for v in c]


def _revolute_link(mech: Mechanism, joint: dict, jname: str, where: str, pa, pb, *, file: Path) -> Link:
    """``Trans(pA) · Rz(θ) · Trans(-pB)``: θ the fixed ``angle``, or an unknown over ``range``.

    A fixed angle of more than a turn is reduced modulo 2π (``Rz(θ)`` becomes
    ``Rz(hi) Rz(lo)``, :func:`~mechanisms.values.reduce_angle`); a range is
    :func:`~mechanisms.values.angle_range` of the one given (the full circle
    when it spans a turn or more).
    """
    if "angle" in joint and "range" in joint:
        raise ModelError("give either a fixed 'angle' or a 'range', not both", file=str(file), field=f"{where}.range")
    if "angle" in joint:
        rotation = [("Rz", a) for a in angle(joint["angle"], file=file, field=f"{where}.angle")]
    else:
        lo, hi = angle_range(*exact_interval(joint.get("range", list(FULL_CIRCLE)), file=file,
                                             field=f"{where}.range"))
        mech.store.add_variable(jname, lo, hi, periodic=True)
        mech.joints.append(Joint(jname, "angle", lo, hi))
        rotation = [("Rz", jname)]
    return link(*_trans(pa, 1), *rotation, *_trans(pb, -1))


def _prismatic_link(mech: Mechanism, joint: dict, jname: str, where: str, pa, pb, *, file: Path) -> Link:
    """``Trans(pA) · Rz(α) Tx(d) Rz(angle - α) · Trans(-pB)``: d the fixed ``offset``, or an unknown.

    ``Rz(angle - α)`` is written ``Rz(angle) Rz(-α)`` (no rounding of the
    difference), the angle reduced modulo 2π as a revolute joint's; ``α`` is
    ``atan2`` of the axis as written, in 50 digits, kept as two floats
    (:func:`~mechanisms.values.axis_angles`).
    """
    f = str(file)
    if "axis" not in joint:
        raise ModelError("missing field 'axis'", file=f, field=f"{where}.axis")
    vector(joint["axis"], 2, file=file, field=f"{where}.axis")
    ax = [exact(v) for v in joint["axis"]]
    if not any(ax):
        raise ModelError("the axis is the zero vector", file=f, field=f"{where}.axis")
    alpha, _ = axis_angles([ax[0], ax[1], 0])
    turn = [("Rz", a) for a in angle(joint.get("angle", 0.0), file=file, field=f"{where}.angle")]
    if ("range" in joint) == ("offset" in joint):
        raise ModelError("give exactly one of 'range' (unknown displacement) or 'offset' (fixed)",
                         file=f, field=f"{where}.range")
    if "offset" in joint:
        slide = [("Tx", v) for v in length_parts(joint["offset"], file=file, field=f"{where}.offset")]
    else:
        lo, hi = length_range(joint["range"], file=file, field=f"{where}.range")
        mech.store.add_variable(jname, lo, hi)
        mech.joints.append(Joint(jname, "length", lo, hi))
        slide = [("Tx", jname)]
    return link(*_trans(pa, 1), *(("Rz", v) for v in alpha), *slide, *turn,
                *(("Rz", -v) for v in reversed(alpha)), *_trans(pb, -1))


def _spatial_link(mech: Mechanism, joint: dict, jtype: str, jname: str, where: str, pa, pb, *,
                  file: Path) -> Link:
    """A spatial linkage's joint: ``Trans(pA) · Motion · Trans(-pB)``.

    ``Motion`` is :mod:`mechanisms.joints`' (the URDF closure joints'):
    ``Rot(u, θ)`` (revolute), ``Trans(d · u / |u|)`` (prismatic), ``Rz(a) Ry(b) Rx(c)``
    (spherical), ``Rot(u, q1) Rot(v, q2)`` (universal), with ``u`` the ``axis`` and
    ``v`` the ``axis2``, read as written (:func:`~mechanisms.joints.read_axis`).
    """
    f = str(file)
    if jtype == "revolute":
        axis = _required_axis(joint, "axis", where, file=file)
        if "angle" in joint and "range" in joint:
            raise ModelError("give either a fixed 'angle' or a 'range', not both", file=f, field=f"{where}.range")
        if "angle" in joint:
            q = angle(joint["angle"], file=file, field=f"{where}.angle")
        else:
            lo, hi = exact_interval(joint.get("range", list(FULL_CIRCLE)), file=file, field=f"{where}.range")
            q = _unknown(mech, jname, "angle", lo, hi, file=file, field=f"{where}.name")
        motion = motion_chain("R", axis, q)
    elif jtype == "prismatic":
        axis = _required_axis(joint, "axis", where, file=file)
        if ("range" in joint) == ("offset" in joint):
            raise ModelError("give exactly one of 'range' (unknown displacement) or 'offset' (fixed)",
                             file=f, field=f"{where}.range")
        if "offset" in joint:
            q = length_parts(joint["offset"], file=file, field=f"{where}.offset")
        else:
            lo, hi = length_range(joint["range"], file=file, field=f"{where}.range")
            q = _unknown(mech, jname, "length", lo, hi, file=file, field=f"{where}.name")
        motion = motion_chain("T", axis, q)
    elif jtype == "spherical":
        given = exact_interval(joint["range"], file=file, field=f"{where}.range") if "range" in joint else None
        motion = spherical_chain([_unknown(mech, f"{jname}.{suffix}", "angle", lo, hi, file=file,
                                           field=f"{where}.name") for suffix, lo, hi in spherical_ranges(given)])
    else:
        first = _required_axis(joint, "axis", where, file=file)
        second = _required_axis(joint, "axis2", where, file=file)
        check_two_axes(first, second, file=file, field=f"{where}.axis2")
        lo, hi = exact_interval(joint.get("range", list(FULL_CIRCLE)), file=file, field=f"{where}.range")
        motion = universal_chain(first, second, [_unknown(mech, f"{jname}.{k}", "angle", lo, hi, file=file,
                                                          field=f"{where}.name") for k in UNIVERSAL_SUFFIXES])
    return link(*_trans(pa, 1)) + tuple(motion) + link(*_trans(pb, -1))


def _required_axis(joint: dict, key: str, where: str, *, file: Path) -> list:
    """The joint's axis ``key`` (three numbers, not all zero), as written; it has no default."""
    if key not in joint:
        what = "the second axis, in the second body's frame" if key == "axis2" else "in the first body's frame"
        raise ModelError(f"missing field '{key}' (a spatial {joint['type']} joint needs it: [ux, uy, uz], {what})",
                         file=str(file), field=f"{where}.{key}")
    return read_axis(joint[key], 3, file=file, field=f"{where}.{key}")


def _unknown(mech: Mechanism, name: str, kind: str, lo: float, hi: float, *, file: Path, field: str) -> str:
    """A new unknown ``name`` over ``[lo, hi]`` (rounded outward already; an angle's range is
    :func:`~mechanisms.values.angle_range` of it), added to the store and to the joints."""
    if name in mech.store.names:
        raise ModelError(f"unknown name {name!r} used twice (a joint's, or a spherical or universal "
                         "joint's NAME.z ... NAME.2)", file=str(file), field=field)
    if kind == "angle":
        lo, hi = angle_range(lo, hi)
    mech.store.add_variable(name, lo, hi, periodic=kind == "angle")
    mech.joints.append(Joint(name, kind, lo, hi))
    return name


def _check_connected(graph: KinematicGraph, nxg: _BodyGraph, *, file: Path) -> None:
    """Grow the expansion tree; every body must reach the ground and lie on a loop."""
    f = str(file)
    ground = graph.root
    if ground not in nxg.bodies:
        raise ModelError(f"no joint connects the ground {ground!r}", file=f, field="ground")
    graph.rebuild_tree()
    loose = graph.unreachable()
    if loose:
        raise ModelError(f"body {loose[0]!r} is not connected to the ground {ground!r}", file=f, field="joints")
    _check_constrained(nxg, ground, file=f)


def _dedupe(points: list[np.ndarray]) -> list[np.ndarray]:
    """``points`` without repeats (up to ``np.allclose``), in their first order."""
    out: list[np.ndarray] = []
    for p in points:
        if not any(np.allclose(p, q) for q in out):
            out.append(p)
    return out


class _BodyGraph:
    """The bodies and the joints between them (a multigraph: two joints may join the
    same two bodies), for the checks of :func:`_check_constrained`."""

    def __init__(self):
        self.bodies: set[str] = set()
        self.joints: list[tuple[str, str, str]] = []   # (body, body, joint name), in file order

    def add_joint(self, a: str, b: str, name: str) -> None:
        self.bodies.update((a, b))
        self.joints.append((a, b, name))

    def reached(self, start: str, without: int | None = None) -> set[str]:
        """The bodies reached from ``start``, the joint of index ``without`` left out."""
        near: dict[str, list[str]] = {}
        for k, (a, b, _) in enumerate(self.joints):
            if k != without:
                near.setdefault(a, []).append(b)
                near.setdefault(b, []).append(a)
        seen, todo = {start}, [start]
        while todo:
            for nxt in near.get(todo.pop(), ()):
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen


def _check_constrained(g: _BodyGraph, ground: str, *, file: str) -> None:
    """Every body must lie on a cycle with the ground's part of the graph.

    A bridge (a joint on no cycle: without it, its two bodies fall apart) leaves the
    bodies beyond it, away from the ground, free: no loop equation constrains them.
    A linkage has tens of joints, so each is tried in turn (a search per joint).
    """
    for k, (u, v, joint) in enumerate(g.joints):
        if u == v:
            continue
        from_u = g.reached(u, without=k)
        if v in from_u:
            continue   # on a cycle
        far = v if ground in from_u else u
        side = sorted(g.reached(far, without=k))
        raise ModelError(f"body {side[0]!r} is on no loop: no loop equation constrains it "
                         f"(joint {joint!r} is its only connection)", file=file, field="joints")
