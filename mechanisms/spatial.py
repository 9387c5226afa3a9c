"""The ``spatial`` reader: parallel robots whose legs join a base to a platform through
spherical (S), universal, revolute (R) and prismatic (P) joints, solved for their
forward kinematics.

A ``spatial`` model is a base, a rigid platform and legs, every leg the same string
of joints from the base to the platform (``legs = "SPS"``, ``"RPS"``, ``"RSS"``);
the actuated joint of each leg is given (a leg length, a crank angle) and the
unknowns place the platform. Three kinds of leg are read:

- ``SPS`` (a Stewart–Gough platform, 6-SPS; a universal joint at the base moves the
  platform point as a spherical one does, so a UPS leg is written ``SPS``): the
  platform point ``P_i`` lies on the sphere of the leg length ``L_i`` around the base
  point ``a_i``::

      |P_i - a_i|² = L_i²

- ``RPS`` (the 3-RPS): the base revolute's axis ``u_i`` keeps the leg in the plane
  through ``a_i`` normal to ``u_i``; the spherical joint on the platform is ``P_i``::

      |P_i - a_i|² = L_i²,      (P_i - a_i) · u_i = 0

- ``RSS`` (the Delta robot): the actuated crank of length ``r`` turns by ``θ_i`` about
  its axis at ``a_i``, which puts the elbow at ``e_i = a_i + r (cos θ_i w_i + sin θ_i
  k)``; the forearm (a parallelogram of spherical joints, which keeps the platform's
  orientation: ``motion = "translation"``) has length ``l``::

      |p + b_i - e_i|² = l²

Unknowns (the *point formulation*: the solver works in the positions of the
platform's joint centres, not in a rotation). With a general platform motion and four
platform points off one plane, the *frame* ``[o, j, k, h]`` (``platform.frame``, or
:func:`_tetrahedron`'s choice), they are the base-frame position of the first, ``P_o``
(``x1 y1 z1``), and the differences ``U_m = P_m - P_o`` of the other three (``dx3 dy3
dz3 dx4 …``): 12 unknowns. Every platform point is the fixed combination

    P_m = P_o + α_m U_j + β_m U_k + γ_m U_h,

``(α_m, β_m, γ_m)`` exact rationals from the decimals written (the same combination of
the platform-frame points ``b``). The primary equations are the triangle ``o, j, k``'s
sides, ``|U_j|² = |b_j - b_o|²``, ``|U_k|² = …``, ``|U_j - U_k|² = …``; the three of
the orientation, which place ``P_h``::

    U_h = α U_j + β U_k + γ U_j × U_k,     b_h - b_o = α e_1 + β e_2 + γ e_1 × e_2
                                            (e_1 = b_j - b_o, e_2 = b_k - b_o);

and the six legs'. ``P_h``'s three distances follow from them and only prune. All are of
degree 2, the distances and legs sums of squares of affine forms, so Cuik's linear
relaxation applies (``relax``, on by default for this kind).

Distances cannot tell the platform from its mirror image (IBEX's ``Dietmaier.bch``,
the six distances of four points, has 54 solutions: 40 assembly modes and 14 of the
mirrored platform). The orientation equations hold for the platform moved by a proper
rotation and not for its mirror image (whose cross product turns over): the primary
system has the 40 assembly modes as its solutions, each found once.

A platform of three points, or a planar one, has three frame points, whose positions
are the unknowns (``x1 y1 z1 x2 …``), their distances the shape; with more than three
points, ``n = (P_j - P_i) × (P_k - P_i)`` (``nx ny nz``, three bilinear equations) gives
the others, ``P_m = P_i + α_m (P_j - P_i) + β_m (P_k - P_i) + γ_m n``, and orients the
platform. (Three platform points need no ``n``: a triangle's mirror image is a rotated
copy.) With ``motion = "translation"`` the unknowns are the platform origin's position
``x y z``.

The initial box: each frame point within its leg's sphere, ``a_i ± L_i``, and each
``U_m`` within ``±|b_m - b_o|`` (a rational bound above the square root) and the
difference of the two points' boxes, all exact and rounded outward. ``[ranges]`` cuts an
unknown, or names any platform point's coordinate (``z4``: with the difference
unknowns, two linear inequalities on ``z1 + dz4``) or ``nx``, ``ny``, ``nz`` (of
``U_j × U_k``: two quadratic inequalities).

Numbers are the decimals the file writes (:mod:`mechanisms.values`): they reach the
equations as exact rationals, which the compiler encloses in intervals; ranges are
rounded outward.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from cuik.app.models import Model, check_fields, short, solve_options
from cuik.core.errors import ModelError
from cuik.core.store import ConstraintStore

from .values import exact, exact_data, exact_interval, length, outward

LEG_TYPES = ("SPS", "RPS", "RSS")
TOP_FIELDS = {"kind", "name", "description", "legs", "base", "platform", "lengths", "angles",
              "crank", "forearm", "ranges", "solve"}
BASE_FIELDS = {"points", "axes"}
PLATFORM_FIELDS = {"points", "motion", "frame"}

#: CID slices per variable for this kind when the file's ``[solve]`` does not say (the solver's
#: own default is 32 for the 12 unknowns of a Stewart platform; measured on Dietmaier's 40 modes,
#: the screening of docs/mechanisms.md: 16 slices 3,877 boxes, 98 CPU s; 32 slices 3,749, 101 s;
#: the earlier 15-unknown formulation stopped after 260 s without shaving)
SHAVE_SLICES = 16
SOLVE_FIELDS = {"relax"}  # on top of the common ones (cuik.app.models.solve_options)


@dataclass
class SpatialRobot:
    """A parallel robot read from a ``spatial`` model, and its store.

    Attributes hold the model's numbers as exact rationals (``base``, ``platform``:
    one ``(x, y, z)`` per leg; ``axes``: the revolute axes of R legs; ``lengths``,
    ``angles``, ``crank``, ``forearm``: the actuated joints and fixed links).
    ``basis`` holds each platform point's ``(α, β, γ)`` (general motion).
    """

    name: str
    legs: str
    motion: str
    base: list[tuple[Fraction, ...]]
    platform: list[tuple[Fraction, ...]]
    store: ConstraintStore
    axes: list[tuple[Fraction, ...]] = field(default_factory=list)
    lengths: list[Fraction] = field(default_factory=list)
    angles: list[Fraction] = field(default_factory=list)
    crank: Fraction | None = None
    forearm: Fraction | None = None
    basis: list[tuple[Fraction, Fraction, Fraction]] = field(default_factory=list)
    chosen: list[int] = field(default_factory=list)
    frame_given: Any = None

    # -- forward computation in floats (for tests and reports) ------------------
    def platform_points(self, x) -> np.ndarray:
        """The platform's joint centres in the base frame at the solution ``x`` (one value per
        unknown), shape ``(legs, 3)``: ``P_o + α U_j + β U_k + γ U_h`` (four frame points),
        ``P_i + α (P_j - P_i) + β (P_k - P_i) + γ n`` (three), or ``p + b_i``."""
        x = np.asarray(x, dtype=float)
        if self.motion == "translation":
            return x[:3] + np.array(self.platform, dtype=float)
        if len(self.chosen) == 4:  # P_o, then U_j, U_k, U_h
            p0, u, v, w = x[0:3], x[3:6], x[6:9], x[9:12]
        else:
            p0, u, v = x[0:3], x[3:6] - x[0:3], x[6:9] - x[0:3]
            w = np.cross(u, v)
        return np.array([p0 + float(a) * u + float(b) * v + float(g) * w for a, b, g in self.basis])

    def unknowns(self, points) -> np.ndarray:
        """The values of the store's unknowns that put the platform's joint centres at ``points``
        (base frame, shape ``(legs, 3)``): the inverse of :meth:`platform_points`."""
        q = np.asarray(points, dtype=float)
        if self.motion == "translation":
            return q[0] - np.array(self.platform[0], dtype=float)
        values = {f"{c}{i + 1}": q[i][k] for i in range(len(q)) for k, c in enumerate("xyz")}
        o = self.chosen[0]
        values.update({f"d{c}{i + 1}": q[i][k] - q[o][k] for i in range(len(q)) for k, c in enumerate("xyz")})
        i, j, k = self.chosen[:3]
        n = np.cross(q[j] - q[i], q[k] - q[i])
        values.update(nx=n[0], ny=n[1], nz=n[2])
        return np.array([values[name] for name in self.store.names])

    def elbows(self) -> np.ndarray:
        """The elbows ``e_i = a_i + r (cos θ_i w_i + sin θ_i k)`` of an RSS robot (floats)."""
        out = []
        for a, u, t in zip(self.base, self.axes, self.angles):
            w = _horizontal_normal(u)
            out.append(np.array(a, dtype=float) + float(self.crank) * (
                math.cos(float(t)) * np.array(w, dtype=float) + math.sin(float(t)) * np.array([0.0, 0.0, 1.0])))
        return np.array(out)


def load(path: Path, data: dict[str, Any]) -> Model:
    """Compile a ``spatial`` model into a :class:`~cuik.app.models.Model`.

    The model's ``extra["robot"]`` is the :class:`SpatialRobot`; ``[solve]`` takes
    ``relax`` (default true) beside the common options.

    Raises
    ------
    ModelError
        On an unknown field, a leg type not read, a wrong number of points, lengths
        or angles, a degenerate platform, or an empty range.
    """
    robot = build(path, data)
    table = dict(data.get("solve", {})) if isinstance(data.get("solve", {}), dict) else data.get("solve")
    relax = True
    if isinstance(table, dict) and "relax" in table:
        relax = table.pop("relax")
        if not isinstance(relax, bool):
            raise ModelError("expected true or false", file=str(path), field="solve.relax")
    options = solve_options({"solve": table} if table is not None else {}, file=path)
    options.setdefault("relax", relax)
    options.setdefault("shave_slices", SHAVE_SLICES)
    return Model(name=robot.name, kind="spatial", path=Path(path), store=robot.store,
                 solve_options=options, extra={"robot": robot})


def build(path: Path, data: dict[str, Any]) -> SpatialRobot:
    """The :class:`SpatialRobot` of a ``spatial`` model's data, its store filled.

    Examples
    --------
    A Delta robot's three spheres (``models/spatial/delta.toml`` has the real one):

    >>> data = {"kind": "spatial", "legs": "RSS", "platform": {"motion": "translation",
    ...         "points": [[1, 0, 0], [-0.5, 0.8, 0], [-0.5, -0.8, 0]]},
    ...         "base": {"points": [[2, 0, 0], [-1, 1.7, 0], [-1, -1.7, 0]],
    ...                  "axes": [[0, 1, 0], [-0.85, -0.5, 0], [0.85, -0.5, 0]]},
    ...         "crank": 1, "forearm": 3, "angles": [0.3, 0.3, 0.3]}
    >>> robot = build(Path("delta.toml"), data)
    >>> robot.store.names, len(robot.store.equations)
    (['x', 'y', 'z'], 3)
    """
    path = Path(path)
    f = str(path)
    check_fields(data, TOP_FIELDS, file=path)
    data = exact_data(path, data)
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise ModelError(f"expected a non-empty string, got {short(name)}", file=f, field="name")
    legs = data.get("legs")
    if legs not in LEG_TYPES:
        raise ModelError(f"legs must be one of {', '.join(LEG_TYPES)}, got {short(legs)}", file=f, field="legs")
    base_t = _table(data, "base", BASE_FIELDS, file=path)
    plat_t = _table(data, "platform", PLATFORM_FIELDS, file=path)
    base = _points(base_t.get("points"), file=path, field="base.points")
    platform = _points(plat_t.get("points"), file=path, field="platform.points")
    count = {"SPS": 6, "RPS": 3, "RSS": 3}[legs]
    for what, pts in (("base.points", base), ("platform.points", platform)):
        if len(pts) != count:
            raise ModelError(f"a {legs} robot here has {count} legs: expected {count} points, got {len(pts)}",
                             file=f, field=what)
    motion = plat_t.get("motion", "translation" if legs == "RSS" else "general")
    if motion not in ("general", "translation") or (legs == "RSS") != (motion == "translation"):
        raise ModelError("motion is 'translation' for RSS legs (a Delta's parallelograms) and 'general' "
                         f"for the others, got {short(motion)}", file=f, field="platform.motion")
    robot = SpatialRobot(name=name, legs=legs, motion=motion, base=base, platform=platform,
                         store=ConstraintStore(name=name), frame_given=plat_t.get("frame"))
    if robot.frame_given is not None and motion == "translation":
        raise ModelError("a translating platform has no frame to choose", file=f, field="platform.frame")
    if legs in ("RPS", "RSS"):
        robot.axes = _points(base_t.get("axes"), file=path, field="base.axes")
        if len(robot.axes) != count or any(not any(u) for u in robot.axes):
            raise ModelError(f"expected {count} non-zero axes", file=f, field="base.axes")
        if legs == "RSS" and any(u[2] != 0 for u in robot.axes):
            raise ModelError("a Delta's crank axes lie in the base plane (z = 0)", file=f, field="base.axes")
    else:
        _no(base_t, "axes", legs, file=f, field="base.axes")
    if legs == "RSS":
        robot.angles = _numbers(data.get("angles"), count, file=path, field="angles")
        robot.crank = _positive(data.get("crank"), file=path, field="crank")
        robot.forearm = _positive(data.get("forearm"), file=path, field="forearm")
        for key in ("lengths",):
            _no(data, key, legs, file=f, field=key)
    else:
        robot.lengths = _numbers(data.get("lengths"), count, file=path, field="lengths")
        if any(v <= 0 for v in robot.lengths):
            raise ModelError("leg lengths are positive", file=f, field="lengths")
        for key in ("angles", "crank", "forearm"):
            _no(data, key, legs, file=f, field=key)
    ranges = data.get("ranges", {})
    if not isinstance(ranges, dict):
        raise ModelError("[ranges] must be a table of unknown = [lo, hi]", file=f, field="ranges")
    if motion == "translation":
        _translation_unknowns(robot, ranges, file=path)
    else:
        _general_unknowns(robot, ranges, file=path)
    return robot


# -- reading ------------------------------------------------------------------------------

def _table(data: dict, key: str, fields: set[str], *, file: Path) -> dict:
    t = data.get(key)
    if not isinstance(t, dict):
        raise ModelError(f"missing [{key}] table", file=str(file), field=key)
    check_fields(t, fields, file=file, where=key)
    return t


def _no(table: dict, key: str, legs: str, *, file: str, field: str) -> None:
    if key in table:
        raise ModelError(f"'{key}' is not read for {legs} legs", file=file, field=field)


def _points(value: Any, *, file: Path, field: str) -> list[tuple[Fraction, ...]]:
    """A list of points ``[x, y, z]``, each coordinate the exact decimal written."""
    if not isinstance(value, list) or not value:
        raise ModelError("expected a list of points [x, y, z]", file=str(file), field=field)
    out = []
    for i, p in enumerate(value):
        if not isinstance(p, list) or len(p) != 3:
            raise ModelError(f"expected 3 numbers, got {short(p)}", file=str(file), field=f"{field}[{i}]")
        for j, v in enumerate(p):
            length(v, file=file, field=f"{field}[{i}][{j}]")
        out.append(tuple(exact(v) for v in p))
    return out


def _numbers(value: Any, count: int, *, file: Path, field: str) -> list[Fraction]:
    if not isinstance(value, list) or len(value) != count:
        raise ModelError(f"expected a list of {count} numbers, one per leg", file=str(file), field=field)
    for i, v in enumerate(value):
        length(v, file=file, field=f"{field}[{i}]")
    return [exact(v) for v in value]


def _positive(value: Any, *, file: Path, field: str) -> Fraction:
    if value is None:
        raise ModelError(f"missing field '{field}'", file=str(file), field=field)
    length(value, file=file, field=field)
    if exact(value) <= 0:
        raise ModelError("expected a positive length", file=str(file), field=field)
    return exact(value)


# -- the equations -------------------------------------------------------------------------

def _q(v: Fraction) -> sp.Rational:
    return sp.Rational(v.numerator, v.denominator)


def _dot(u, v):
    return sum(a * b for a, b in zip(u, v))


def _cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _sub(u, v):
    return [a - b for a, b in zip(u, v)]


def _square(u) -> sp.Expr:
    """``Σ u_k²``, each ``u_k`` an affine form kept squared (not expanded): the relaxation
    bounds a square of an affine form by its own range, much narrower than the expanded products."""
    return sum(sp.expand(c) ** 2 for c in u)


def _horizontal_normal(u) -> tuple[Fraction, ...]:
    """``w = u × k`` scaled to unit length in floats' stead: for the Delta's crank plane,
    ``w`` is the horizontal direction normal to the (horizontal) crank axis ``u``."""
    w = (u[1], -u[0], Fraction(0))
    norm = math.hypot(float(w[0]), float(w[1]))
    return tuple(Fraction(c) / Fraction(norm) for c in w)


def _range(ranges: dict, name: str, lo: float, hi: float, *, file: Path) -> tuple[float, float]:
    """``[lo, hi]`` cut by the model's ``ranges.name`` (rounded outward)."""
    if name not in ranges:
        return lo, hi
    rlo, rhi = exact_interval(ranges[name], file=file, field=f"ranges.{name}")
    lo, hi = max(lo, rlo), min(hi, rhi)
    if lo > hi:
        raise ModelError(f"the range of {name} misses every reachable value [{lo:g}, {hi:g}]",
                         file=str(file), field=f"ranges.{name}")
    return lo, hi


def _check_ranges(ranges: dict, names: list[str], *, file: Path) -> None:
    for key in ranges:
        if key not in names:
            raise ModelError(f"unknown {key!r} (the unknowns are {', '.join(names)})", file=str(file),
                             field=f"ranges.{key}")


def _sphere_box(robot: SpatialRobot, i: int) -> list[tuple[float, float]]:
    """The box of the sphere of leg ``i`` (SPS, RPS: ``a_i ± L_i``, exact, rounded outward)."""
    return [outward(a - robot.lengths[i], a + robot.lengths[i]) for a in robot.base[i]]


def _sqrt_up(q) -> Fraction:
    """A rational at least ``√q`` (``q`` a non-negative rational), within 1e-15 of it."""
    q = Fraction(int(sp.numer(q)), int(sp.denom(q)))
    scale = 10 ** 15
    return Fraction(math.isqrt(math.ceil(q * scale * scale)) + 1, scale)


def _outward_sum(a: float, b: float) -> tuple[float, float]:
    """The floats around ``a + b`` (exact sum, rounded outward)."""
    return outward(Fraction(a) + Fraction(b), Fraction(a) + Fraction(b))


def _reach(robot: SpatialRobot, i: int) -> float:
    """A bound on the distance from base point ``a_i`` to platform point ``i``, rounded up."""
    if robot.legs == "RSS":
        return float(robot.crank + robot.forearm) * (1 + 1e-12)
    return float(robot.lengths[i]) * (1 + 1e-12)


def _general_unknowns(robot: SpatialRobot, ranges: dict, *, file: Path) -> None:
    """The point formulation of a platform that translates and rotates (module docstring).

    The unknown points are ``robot.chosen`` (leg indices): four platform points off one
    plane when there are such (:func:`_tetrahedron`), else the first three; every other
    one is an exact combination of them (and of ``n``).
    """
    f = str(file)
    b = [sp.Matrix([_q(c) for c in p]) for p in robot.platform]
    if (b[1] - b[0]).cross(b[2] - b[0]) == sp.zeros(3, 1):
        raise ModelError("the first three platform points are collinear", file=f, field="platform.points")
    robot.chosen = _frame(robot, b, file=file)
    if len(robot.chosen) == 4:
        _tetrahedron_unknowns(robot, b, ranges, file=file)
        return
    # three points (a 3-RPS, a planar platform): their positions, and n for the other points
    c = [b[i] for i in robot.chosen]
    e1, e2 = c[1] - c[0], c[2] - c[0]
    e3 = e1.cross(e2)
    with_n = len(b) > 3  # n tells a platform from its mirror image; three points need none
    robot.basis = [_coefficients([e1, e2, e3], bi - c[0]) for bi in b]
    names = [f"{x}{i + 1}" for i in robot.chosen for x in "xyz"] + (["nx", "ny", "nz"] if with_n else [])
    _check_ranges(ranges, names, file=file)
    st = robot.store
    pts = []
    for i in robot.chosen:
        box = _sphere_box(robot, i)
        pts.append([st.add_variable(f"{x}{i + 1}", *_range(ranges, f"{x}{i + 1}", *box[k], file=file))
                    for k, x in enumerate("xyz")])
    u, v = _sub(pts[1], pts[0]), _sub(pts[2], pts[0])
    if with_n:
        area = float(_sqrt_up(e3.dot(e3)))  # |n| = |e3|: a bound on each component
        n = [st.add_variable(name, *_range(ranges, name, -area, area, file=file)) for name in ("nx", "ny", "nz")]
    # the platform's shape: the distances among the unknown points
    for (i, p), (j, q) in itertools.combinations(zip(robot.chosen, pts), 2):
        d = b[i] - b[j]
        st.add_equation(_square(_sub(p, q)) - d.dot(d), name=f"platform {i + 1}-{j + 1}",
                        source=f"|P{i + 1} - P{j + 1}|^2 = |b{i + 1} - b{j + 1}|^2")
    # n = u × v: the platform placed by a proper rotation only (not its mirror image)
    i0, i1, i2 = (k + 1 for k in robot.chosen[:3])
    for k, x in enumerate(_cross(u, v) if with_n else []):
        st.add_equation(n[k] - sp.expand(x), name=f"n{'xyz'[k]}", source=f"n = (P{i1} - P{i0}) x (P{i2} - P{i0})")
    for i, (al, be, ga) in enumerate(robot.basis):
        if i in robot.chosen:
            p = pts[robot.chosen.index(i)]
        else:
            p = [sp.expand(pts[0][k] + _q(al) * u[k] + _q(be) * v[k] + _q(ga) * n[k]) for k in range(3)]
        _leg(robot, st, i, p)


def _tetrahedron_unknowns(robot: SpatialRobot, b, ranges: dict, *, file: Path) -> None:
    """The difference formulation of a platform with four points off one plane (module docstring).

    ``robot.chosen = [o, j, k, h]``: the unknowns are ``P_o`` and ``U_m = P_m - P_o`` for
    ``m = j, k, h``; the primary equations ``|U_j|²``, ``|U_k|²``, ``|U_j - U_k|²``, the
    orientation ``U_h = α U_j + β U_k + γ U_j × U_k`` and the legs; the three distances
    of ``P_h`` only prune. A range of a platform point's coordinate that is no unknown
    (``x3`` is ``x1 + dx3``) is two linear inequalities, and narrows ``U``'s range.
    """
    f = str(file)
    o, j, k, h = robot.chosen
    c = [b[m] for m in robot.chosen]
    e1, e2 = c[1] - c[0], c[2] - c[0]
    robot.basis = [_coefficients([e1, e2, c[3] - c[0]], bi - c[0]) for bi in b]
    names = [f"{x}{o + 1}" for x in "xyz"] + [f"d{x}{m + 1}" for m in (j, k, h) for x in "xyz"]
    coords = [f"{x}{m + 1}" for m in range(len(b)) for x in "xyz"]
    _check_ranges(ranges, names + [q for q in coords if q not in names] + ["nx", "ny", "nz"], file=file)
    st = robot.store
    # every platform point's box: its sphere's, cut by the file's range of its coordinates
    boxes = []
    for m in range(len(b)):
        box = _sphere_box(robot, m)
        boxes.append([_range(ranges, f"{x}{m + 1}", *box[t], file=file) for t, x in enumerate("xyz")])
    p0 = [st.add_variable(f"{x}{o + 1}", *boxes[o][t]) for t, x in enumerate("xyz")]
    U = {}
    for m in (j, k, h):
        # |U_m| = |b_m - b_o|, and P_m = P_o + U_m in P_m's box: the difference of the boxes
        d = float(_sqrt_up((b[m] - b[o]).dot(b[m] - b[o])))
        rng = []
        for t, x in enumerate("xyz"):
            lo, hi = _outward_sum(boxes[m][t][0], -boxes[o][t][1]), _outward_sum(boxes[m][t][1], -boxes[o][t][0])
            if max(lo[0], -d) > min(hi[1], d):
                raise ModelError(f"platform points {o + 1} and {m + 1} are {d:.6g} apart, which their legs "
                                 "cannot reach (within the ranges)", file=f, field="lengths")
            rng.append(_range(ranges, f"d{x}{m + 1}", max(lo[0], -d), min(hi[1], d), file=file))
        U[m] = [st.add_variable(f"d{x}{m + 1}", *rng[t]) for t, x in enumerate("xyz")]
    uj, uk, ul = U[j], U[k], U[h]
    name = {m: m + 1 for m in range(len(b))}
    # the shape: two sides and their angle fix P_j and P_k around P_o ...
    for (m1, v1), (m2, v2), primary in (((o, None), (j, uj), True), ((o, None), (k, uk), True),
                                        ((j, uj), (k, uk), True), ((o, None), (h, ul), False),
                                        ((j, uj), (h, ul), False), ((k, uk), (h, ul), False)):
        diff = v2 if v1 is None else _sub(v2, v1)
        dd = b[m1] - b[m2]
        st.add_equation(_square(diff) - dd.dot(dd), name=f"platform {name[m1]}-{name[m2]}", primary=primary,
                        source=f"|P{name[m1]} - P{name[m2]}|^2 = |b{name[m1]} - b{name[m2]}|^2")
    # ... and the orientation places P_h: U_h = a U_j + b U_k + c U_j x U_k holds for the
    # platform moved by a proper rotation, not for its mirror image (where the cross
    # product turns over); P_h's distances follow, and only prune
    al, be, ga = _coefficients([e1, e2, e1.cross(e2)], c[3] - c[0])
    cross = _cross(uj, uk)
    for t in range(3):
        st.add_equation(sp.expand(ul[t] - _q(al) * uj[t] - _q(be) * uk[t] - _q(ga) * cross[t]),
                        name=f"orientation {'xyz'[t]}",
                        source=f"P{name[h]} - P{name[o]} = a U{name[j]} + b U{name[k]} + c U{name[j]} x U{name[k]}, "
                               f"U{name[j]} = P{name[j]} - P{name[o]}, U{name[k]} = P{name[k]} - P{name[o]}")
    pts = []
    for i, (a1, a2, a3) in enumerate(robot.basis):
        p = [sp.expand(p0[t] + _q(a1) * uj[t] + _q(a2) * uk[t] + _q(a3) * ul[t]) for t in range(3)]
        pts.append(p)
        _leg(robot, st, i, p)
    # a file's range of a coordinate that is no unknown: two inequalities (x3 = x1 + dx3 in [lo, hi])
    for i, p in enumerate(pts):
        for t, x in enumerate("xyz"):
            key = f"{x}{i + 1}"
            if key in ranges and key not in names:
                lo, hi = exact_interval(ranges[key], file=file, field=f"ranges.{key}")
                st.add_equation(p[t] - hi, name=f"range {key} hi", relation="<=", source=f"{key} <= {hi!r}")
                st.add_equation(lo - p[t], name=f"range {key} lo", relation="<=", source=f"{key} >= {lo!r}")
    # n = U_j x U_k (the earlier formulation's unknowns): a range is two quadratic inequalities
    for t, key in enumerate(("nx", "ny", "nz")):
        if key in ranges:
            lo, hi = exact_interval(ranges[key], file=file, field=f"ranges.{key}")
            q = sp.expand(cross[t])
            st.add_equation(q - hi, name=f"range {key} hi", relation="<=", source=f"{key} <= {hi!r}")
            st.add_equation(lo - q, name=f"range {key} lo", relation="<=", source=f"{key} >= {lo!r}")


def _frame(robot: SpatialRobot, b, *, file: Path) -> list[int]:
    """The platform points whose positions are unknowns (0-based): the file's ``platform.frame``
    (1-based leg numbers: four points off one plane, or three), else :func:`_tetrahedron`'s
    choice, else the first three."""
    f = str(file)
    frame = robot.frame_given
    if frame is None:
        return _tetrahedron(b) or [0, 1, 2]
    if (not isinstance(frame, list) or len(frame) not in (3, 4) or len(set(map(str, frame))) != len(frame)
            or not all(isinstance(k, int) and not isinstance(k, bool) and 1 <= k <= len(b) for k in frame)):
        raise ModelError(f"expected 3 or 4 different point numbers from 1 to {len(b)}, got {short(frame)}",
                         file=f, field="platform.frame")
    pick = [k - 1 for k in frame]
    e3 = (b[pick[1]] - b[pick[0]]).cross(b[pick[2]] - b[pick[0]])
    if e3 == sp.zeros(3, 1):
        raise ModelError("the frame's first three points are collinear", file=f, field="platform.frame")
    if len(pick) == 4 and e3.dot(b[pick[3]] - b[pick[0]]) == 0:
        raise ModelError("the frame's four points are coplanar", file=f, field="platform.frame")
    if len(pick) == 3 and len(b) > 3 and _tetrahedron(b) is not None:
        raise ModelError("the platform has four points off one plane: name four", file=f, field="platform.frame")
    return pick


def _tetrahedron(b) -> list[int] | None:
    """Four platform points off one plane whose affine combinations give the others with the
    smallest coefficients (``max_i Σ_k |λ_ik|``), or None (three points, or a planar platform).

    Why: a point ``P_i = Σ λ_ik P_k`` is as wide, in a box, as ``Σ |λ_ik|`` times the
    unknown points; Dietmaier.bch's points 1-4 give 8.6 for point 5, points 1, 3, 4, 5
    give at most 1.9.
    """
    best, pick = None, None
    for quad in itertools.combinations(range(len(b)), 4):
        m = sp.Matrix.hstack(*(b[k] - b[quad[0]] for k in quad[1:]))
        if m.det() == 0:
            continue
        worst = 0.0
        for i in range(len(b)):
            if i not in quad:
                lam = m.LUsolve(b[i] - b[quad[0]])
                worst = max(worst, abs(1 - float(sum(lam))) + sum(abs(float(x)) for x in lam))
        if best is None or worst < best - 1e-12:
            best, pick = worst, list(quad)
    return pick


def _coefficients(gens, x) -> tuple[Fraction, Fraction, Fraction]:
    """The exact ``(α, β, γ)`` with ``x = α g1 + β g2 + γ g3``."""
    sol = sp.Matrix.hstack(*gens).LUsolve(x)
    return tuple(Fraction(int(c.p), int(c.q)) for c in sol)


def _translation_unknowns(robot: SpatialRobot, ranges: dict, *, file: Path) -> None:
    """A platform that only translates: the unknowns are its origin ``p = (x, y, z)``."""
    names = ["x", "y", "z"]
    _check_ranges(ranges, names, file=file)
    st = robot.store
    reach = max(_reach(robot, i) + max(abs(float(c)) for c in robot.platform[i]) for i in range(3))
    lo = [min(float(a[k]) for a in robot.base) - reach for k in range(3)]
    hi = [max(float(a[k]) for a in robot.base) + reach for k in range(3)]
    p = [st.add_variable(c, *_range(ranges, c, lo[k], hi[k], file=file)) for k, c in enumerate(names)]
    for i in range(3):
        _leg(robot, st, i, [p[k] + _q(robot.platform[i][k]) for k in range(3)])


def _leg(robot: SpatialRobot, st: ConstraintStore, i: int, p) -> None:
    """The equations of leg ``i`` whose platform point is ``p`` (three expressions)."""
    a = [_q(c) for c in robot.base[i]]
    if robot.legs == "RSS":
        # the elbow in 50 digits (cos, sin of the crank angle are irrational): its
        # coordinates as rationals within 1e-45, far inside the floats' enclosure
        import mpmath

        with mpmath.workdps(50):
            w = _horizontal_normal_mp(robot.axes[i])
            t = mpmath.mpf(robot.angles[i].numerator) / robot.angles[i].denominator
            r = mpmath.mpf(robot.crank.numerator) / robot.crank.denominator
            elbow = [mpmath.mpf(a[k].p) / a[k].q + r * (mpmath.cos(t) * w[k] + (mpmath.sin(t) if k == 2 else 0))
                     for k in range(3)]
            e = [sp.Rational(*_mp_ratio(c)) for c in elbow]
        st.add_equation(_square(_sub(p, e)) - _q(robot.forearm) ** 2, name=f"leg {i + 1}",
                        source=f"|p + b{i + 1} - e{i + 1}|^2 = l^2")
        return
    st.add_equation(_square(_sub(p, a)) - _q(robot.lengths[i]) ** 2, name=f"leg {i + 1}",
                    source=f"|P{i + 1} - a{i + 1}|^2 = L{i + 1}^2")
    if robot.legs == "RPS":
        st.add_equation(sp.expand(_dot(_sub(p, a), [_q(c) for c in robot.axes[i]])), name=f"plane {i + 1}",
                        source=f"(P{i + 1} - a{i + 1}) . u{i + 1} = 0")


def _horizontal_normal_mp(u):
    import mpmath

    w = [mpmath.mpf(u[1].numerator) / u[1].denominator, -mpmath.mpf(u[0].numerator) / u[0].denominator]
    norm = mpmath.hypot(*w)
    return [w[0] / norm, w[1] / norm, mpmath.mpf(0)]


def _mp_ratio(v) -> tuple[int, int]:
    """The exact binary value of the mpmath number ``v`` as ``(numerator, denominator)``.

    ``mpf.man_exp`` is the magnitude's (``mpf(-0.5).man_exp == (1, -1)``): the sign is
    taken apart.
    """
    man, exp = v.man_exp
    q = Fraction(int(man)) * Fraction(2) ** int(exp) * (-1 if v < 0 else 1)
    return q.numerator, q.denominator
