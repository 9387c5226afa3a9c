"""Joint motions as elementary chains, shared by the readers of spatial joints.

The ``urdf`` reader (its joints and ``[[closures]]``) and the spatial ``linkage``
files write a joint's motion the same way, through this module:

- revolute: ``Rot(u, q)`` about the axis ``u``; about ``±x, ±y, ±z`` one elementary
  rotation ``Rk(±q)``, otherwise ``Rz(α) Ry(β) · Rz(q) · Ry(-β) Rz(-α)`` with
  ``u / |u| = (sin β cos α, sin β sin α, cos β)`` (:func:`motion_chain`);
- prismatic: ``Trans(q · u / |u|)``, written the same way with ``Tk``;
- spherical (a ball joint): ``Rz(a) · Ry(b) · Rx(c)``, its Z-Y-X angles three unknowns
  named ``NAME.z``, ``NAME.y``, ``NAME.x``, ``b`` over ``[-π/2, π/2]`` rounded outward
  (:data:`HALF_TURN`), so that each rotation is found once (:func:`spherical_chain`);
- universal (a Hooke joint): ``Rot(u, q1) · Rot(v, q2)``, ``v`` in the frame the first
  rotation turned, the unknowns ``NAME.1``, ``NAME.2`` (:func:`universal_chain`).

An axis is read as the rationals the file writes (:func:`read_axis`); the angles
``α, β`` of an axis that is not a coordinate axis are computed from them in 50
digits (:func:`~mechanisms.values.axis_angles`) and kept as two floats each.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import Any, Sequence

from cuik.app.models import vector
from cuik.core.errors import ModelError
from cuik.kinematics import FULL_CIRCLE, Elementary, link

from .values import axis_angles, exact

#: the range of a spherical joint's middle (``y``) angle: ``[-π/2, π/2]``, each end one float
#: outward of ``math.pi / 2`` (which is below π/2), so that every rotation keeps its angles
HALF_TURN = (math.nextafter(-math.pi / 2, -math.inf), math.nextafter(math.pi / 2, math.inf))

#: a spherical joint's angles: the suffix of each unknown's name and the axis it turns about, in order
SPHERICAL_AXES = (("z", (0, 0, 1)), ("y", (0, 1, 0)), ("x", (1, 0, 0)))

#: a universal joint's angles: the suffixes of its two unknowns
UNIVERSAL_SUFFIXES = ("1", "2")


def read_axis(value: Any, size: int, *, file: Path, field: str) -> list[Fraction]:
    """An axis of ``size`` numbers, as the rationals the file writes (:func:`~mechanisms.values.exact`).

    Raises
    ------
    ModelError
        On anything but ``size`` finite numbers, or on the zero vector.

    Examples
    --------
    >>> read_axis([0, 1, 1], 3, file=Path("m.toml"), field="joints[0].axis")
    [Fraction(0, 1), Fraction(1, 1), Fraction(1, 1)]
    >>> read_axis([0.0, 0.0, 0.0], 3, file=Path("m.toml"), field="joints[0].axis")
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: m.toml: joints[0].axis: the axis is the zero vector
    """
    vector(value, size, file=file, field=field)
    axis = [exact(v) for v in value]
    if not any(axis):
        raise ModelError("the axis is the zero vector", file=str(file), field=field)
    return axis


def check_two_axes(axis: Sequence[Fraction], axis2: Sequence[Fraction], *, file: Path, field: str) -> None:
    """Refuse a universal joint whose two axes are parallel: ``axis × axis2 = 0``, exactly.

    ``Rot(u, q1) · Rot(v, q2)`` with ``v ∥ u`` is ``Rot(u, q1 ± q2)``: one degree of
    freedom written with two unknowns, a line of solutions for every configuration.

    Examples
    --------
    >>> check_two_axes([1, 0, 0], [-2, 0, 0], file=Path("m.toml"), field="joints[1].axis2")
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: m.toml: joints[1].axis2: the two axes are parallel (a universal joint ...
    """
    u, v = [Fraction(c) for c in axis], [Fraction(c) for c in axis2]
    cross = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    if not any(cross):
        raise ModelError("the two axes are parallel (a universal joint turns about two different axes: "
                         "about one, it is a revolute joint)",
                         file=str(file), field=field)


def motion_chain(kind: str, axis, value) -> list[Elementary]:
    """``Rot(axis, value)`` (kind ``"R"``) or ``Trans(value · axis / |axis|)`` (kind ``"T"``).

    ``value`` is the name of an unknown, a number, or a tuple of floats
    standing for their sum (a fixed value's parts). ``axis`` is read exactly
    (rationals, or floats as their binary values). About a coordinate axis
    (two components exactly zero) this is one elementary transform; otherwise
    the axis is turned onto ``z`` and back, ``Rz(α) Ry(β) · Rz(value) · Ry(-β) Rz(-α)``
    with the angles of :func:`~mechanisms.values.axis_angles`. (An axis near a coordinate axis is
    not that axis: ``(0, 1e-6, 1)`` once counted as ``z``.)

    Examples
    --------
    >>> motion_chain("R", [0.0, 0.0, -2.0], "q")
    [Elementary(kind='Rz', value='q', sign=-1)]
    >>> [e.kind for e in motion_chain("T", [1.0, 1.0, 0.0], "d")]
    ['Rz', 'Rz', 'Ry', 'Ry', 'Tz', 'Ry', 'Ry', 'Rz', 'Rz']
    """
    a = [Fraction(c) for c in axis]
    values = value if isinstance(value, tuple) else (value,)
    along = [k for k in range(3) if a[k] != 0]
    if len(along) == 1:
        k = along[0]
        sign = 1 if a[k] > 0 else -1
        if isinstance(value, str):
            return [Elementary(kind + "xyz"[k], value, sign)]
        return list(link(*((kind + "xyz"[k], sign * v) for v in values)))
    core = [Elementary(kind + "z", value)] if isinstance(value, str) else list(link(*((kind + "z", v) for v in values)))
    if not core:
        return []
    alpha, beta = axis_angles(a)
    turn = list(link(*(("Rz", v) for v in alpha), *(("Ry", v) for v in beta)))
    back = list(link(*(("Ry", -v) for v in reversed(beta)), *(("Rz", -v) for v in reversed(alpha))))
    return turn + core + back


def spherical_ranges(given: tuple[float, float] | None = None) -> list[tuple[str, float, float]]:
    """The unknowns of a spherical joint: ``(suffix, lo, hi)`` for its ``z``, ``y`` and ``x`` angles.

    By default ``a, c`` range over the whole circle and ``b`` over
    :data:`HALF_TURN`: every rotation is ``Rz(a) Ry(b) Rx(c)`` with ``b ∈ [-π/2, π/2]``,
    and only one triple has ``|b| < π/2`` (at ``b = ±π/2``, the gimbal lock, ``a`` and
    ``c`` are one angle's two parts, a curve of solutions, enclosed all the same). A
    ``given`` range (already rounded outward) narrows the three together.

    Examples
    --------
    >>> [(s, round(lo, 4), round(hi, 4)) for s, lo, hi in spherical_ranges()]
    [('z', -3.1416, 3.1416), ('y', -1.5708, 1.5708), ('x', -3.1416, 3.1416)]
    """
    out = []
    for suffix, _ in SPHERICAL_AXES:
        if given is not None:
            lo, hi = given
        else:
            lo, hi = HALF_TURN if suffix == "y" else FULL_CIRCLE
        out.append((suffix, lo, hi))
    return out


def spherical_chain(values: Sequence) -> list[Elementary]:
    """``Rz(a) · Ry(b) · Rx(c)`` of a spherical joint's three ``values`` ``(a, b, c)`` (each an
    unknown's name, a number, or a fixed value's parts: as :func:`motion_chain`).

    Examples
    --------
    >>> [(e.kind, e.value) for e in spherical_chain(["S.z", "S.y", "S.x"])]
    [('Rz', 'S.z'), ('Ry', 'S.y'), ('Rx', 'S.x')]
    """
    chain: list[Elementary] = []
    for (_, axis), q in zip(SPHERICAL_AXES, values, strict=True):
        chain += motion_chain("R", axis, q)
    return chain


def universal_chain(axis, axis2, values: Sequence) -> list[Elementary]:
    """``Rot(axis, q1) · Rot(axis2, q2)`` of a universal joint's two ``values`` ``(q1, q2)``:
    ``axis2`` is in the frame the first rotation turned (the second body's, at ``q2 = 0``).

    Examples
    --------
    >>> [(e.kind, e.value) for e in universal_chain([0, 0, 1], [0, 1, 0], ["U.1", "U.2"])]
    [('Rz', 'U.1'), ('Ry', 'U.2')]
    """
    q1, q2 = values
    return motion_chain("R", axis, q1) + motion_chain("R", axis2, q2)
