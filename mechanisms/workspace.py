"""The boundary of a planar arm's workspace, certified (``cuik singular MODEL --workspace POINT``).

A planar serial arm with joint values ``q = (q_1, …, q_k)`` in the box ``Q`` of their
ranges carries a point to ``p(q) ∈ R²`` (forward kinematics). Its workspace is
``W = p(Q)`` and the boundary ``∂W`` lies in the images of the *critical sets* of the
faces of ``Q`` (a face ``F`` holds some joints at a limit, the others free):

    ∂W ⊂ ⋃_F p({q ∈ F : rank J_F(q) < 2}),    J_F = ∂p/∂q_F  (2 × |F|)

Where ``J_F`` has rank 2 at a point of the (relative) interior of ``F``, ``p`` restricted
to ``F`` is a submersion there and maps a neighbourhood of it onto a neighbourhood of
its image: that image point is interior to ``W``. A face with at most one free joint is
critical all over (an arc, or a point). A joint whose range is a whole turn has no
limit, hence no faces of its own: without limits there is only the interior face.

**The rank condition, square.** Let ``q_f`` be the first free joint of a face (every
joint before it is held). The arm is ``p = t + R·A(q_f)·r(q_rest)`` with ``R, t``
constant and ``A`` a rotation (revolute) or a translation (prismatic), so

    J_F(q) = R·Rz(q_f)·Rᵀ · J_F(q)|_{q_f = 0}   (revolute),   J_F(q) = J_F(q)|_{q_f = 0}   (prismatic):

the rank does not depend on ``q_f``. The critical set is ``[range of q_f] × S`` with
``S`` the solution set of, in the other free joints ``q'``:

- two free joints: ``det Ĵ(q') = 0`` (one equation in one unknown);
- ``m ≥ 3`` free joints: ``Ĵ(q')ᵀ λ = 0`` and ``λ_1² + λ_2² = 1``, ``λ`` a unit null
  vector of ``Ĵᵀ`` (``m + 1`` equations in ``m + 1`` unknowns),

``Ĵ = J_F|_{q_f = 0}``. Both are square: a regular root's box is **certified** by the
solver (exactly one root in it), and for an arm in general position ``S`` is a finite set
of points. A root ``(q', λ)`` comes with ``(q', -λ)``: the two are merged.

**The output** (:func:`workspace`): per face, the configuration boxes ``[range of q_f] ×
(box of S) × (held values)`` that enclose its critical set (every critical configuration
lies in one of them when the solves end: ``complete``), and their images in the plane,
the forward kinematics evaluated in interval arithmetic over sub-boxes of the
configuration boxes (every operation rounded outward, the model's constants enclosed):
interval boxes whose union holds ``∂W``. They also hold the images of critical
configurations that map *inside* ``W`` (a 3R arm with links 1, 0.8, 0.5 has critical
circles of radii 0.3, 0.7 and 1.3 inside its disc of radius 2.3).

**Boundary or interior** (:func:`classify_boundary`, ``--classify``). A point ``y`` of a
critical image is on ``∂W`` iff each of its neighbourhoods holds points outside ``W``.
Each image box is sampled at ``y = p(q*)``, ``q*`` the midpoint of its configuration box
(so ``y ∈ W``), and probed at ``y ± δ·n``, ``n`` the curve's unit normal (``nᵀ J_F(q*) =
0``) and ``δ`` small (:data:`DELTA` of the workspace's size). A probe is *reachable* when
joints within the limits are found whose image, enclosed in interval arithmetic, is
within :data:`IK_TOLERANCE` of it; *unreachable* when the solver proves ``p(q) = probe``
has no solution in ``Q`` (every box emptied). One probe proved unreachable makes the box
**boundary**: ``W`` is closed and holds ``y``, so the segment from ``y`` to the probe
crosses ``∂W``, within ``δ`` of ``y`` (a proof). Both probes reached make it **interior**:
``W`` holds points on both sides at ``δ`` (evidence, not a proof: a crack of ``W``
narrower than ``δ`` could still touch ``y``). Otherwise **undecided**.

A 2R arm with lengths ``l1, l2`` and no limits: ``S = {q2 = 0, q2 = π}``, the images
the circles of radii ``l1 + l2`` and ``|l1 - l2|``, the whole boundary of the annulus.

Planar serial arms come from URDF models (:mod:`mechanisms.urdf`): a ``kind = "urdf"``
model (its ``urdf`` and ``[fixed]``; its closures are left out, the workspace is the
open chain's) or an ``.urdf`` file itself. Every transform on the chain from the root to
the point must be planar (``Tx Ty Rz``; a ``Tz`` offset moves no point in the plane and
is dropped). Linkage files have no open chains (every body is on a loop).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp

from cuik.core import interval as iv
from cuik.core.errors import CuikInputError, ModelError
from cuik.core.store import ConstraintStore
from cuik.kinematics import Elementary, planar_closure

from .singular import interval_eval

#: the shift of a whole-turn unknown's range in the reduced systems: their roots at 0 and
#: π (a straight or folded arm) are then inside the range, not on its ends (there a root
#: at π came as two sets, at -π and at π, and the 4R arm took 311 boxes and 1.1 s, not
#: 243 and 0.22 s)
TURN_SHIFT = 0.5
#: the range of each component of the null vector ``λ`` (wider than the unit circle, so
#: that ``λ = (±1, 0)`` is inside it)
LAMBDA_RANGE = 1.25
#: a configuration box is not split further once its widest splittable side is below this
MIN_SPLIT = 1e-9
#: halvings of an unfinished set's box for its images, at most (2^8 pieces)
UNFINISHED_DEPTH = 8
#: faces of the joint box at most (each limited joint: free, at its lower or its upper limit)
MAX_FACES = 729

# the classification of the critical images (:func:`classify_boundary`)
#: the labels of an image box
LABELS = ("boundary", "interior", "undecided")
#: the probes' distance ``δ`` from a curve, as a fraction of the larger side of the
#: workspace's bounding box (:func:`bounding_box`)
DELTA = 1e-3
#: a probe counts as reached when the interval enclosure of ``p(q)``, at the joints ``q``
#: found within the limits, lies within this (times the bounding box's side) of it
IK_TOLERANCE = 1e-9
#: starting points of the numerical inverse kinematics per probe, and its iterations
IK_SEEDS = 16
IK_ITERATIONS = 80
#: one probe's emptiness proof: its solver boxes and seconds at most, and the width at
#: which a box that the contractors cannot empty is given up (then: undecided)
PROBE_MAX_BOXES = 2_000
PROBE_SECONDS = 5.0
PROBE_EPSILON = 1e-9
#: directions probed about a sample whose Jacobian vanishes (its image a point: no normal)
POINT_DIRECTIONS = 8


# -- the arm -----------------------------------------------------------------------

@dataclass
class ArmJoint:
    """One joint of the chain: ``kind`` ``"angle"`` or ``"length"``, its range, and whether
    the range is a whole turn (``periodic``: no limits)."""

    name: str
    kind: str
    lo: float
    hi: float
    periodic: bool = False


@dataclass
class PlanarArm:
    """A planar serial chain from the root frame to a point.

    ``x, y`` are sympy expressions of the point's position in the joints' symbols
    (:func:`cuik.kinematics.planar_closure`: angle sums kept unexpanded, constants in
    40 digits).
    """

    name: str
    joints: list[ArmJoint]
    x: sp.Expr
    y: sp.Expr
    link: str = "tool"
    offset: tuple[float, float] = (0.0, 0.0)
    file: str | None = None
    #: the model file's ``[solve]`` table
    solve_options: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def symbols(self) -> list[sp.Symbol]:
        return [sp.Symbol(j.name) for j in self.joints]

    def ranges(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint ranges as two arrays ``(k,)``."""
        return (np.array([j.lo for j in self.joints], dtype=float),
                np.array([j.hi for j in self.joints], dtype=float))

    def image(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        """``p`` over the configuration boxes ``lo, hi`` (``(B, k)``): two arrays ``(B, 2)``
        that hold ``p(q)`` for every ``q`` in each box (interval arithmetic, outward)."""
        lo, hi = np.atleast_2d(np.asarray(lo, dtype=float)), np.atleast_2d(np.asarray(hi, dtype=float))
        env = {s: (lo[:, c], hi[:, c]) for c, s in enumerate(self.symbols)}
        cache: dict = {}
        out_lo, out_hi = np.empty((len(lo), 2)), np.empty((len(lo), 2))
        for r, e in enumerate((self.x, self.y)):
            a, b = interval_eval(sp.sympify(e), env, cache)
            out_lo[:, r], out_hi[:, r] = np.broadcast_to(a, len(lo)), np.broadcast_to(b, len(lo))
        return out_lo, out_hi

    def position(self, q) -> np.ndarray:
        """``p(q)`` in floats for configurations ``q`` (``(B, k)``): ``(B, 2)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        f = sp.lambdify(self.symbols, [self.x, self.y], "numpy")
        x, y = f(*q.T)
        return np.stack([np.broadcast_to(x, len(q)), np.broadcast_to(y, len(q))], axis=1).astype(float)


def serial_arm(lengths, limits=None, name: str = "arm") -> PlanarArm:
    """The planar nR arm ``Rz(q1) Tx(l1) Rz(q2) Tx(l2) …``, the point at the end of the last link.

    Parameters
    ----------
    lengths : sequence of float
    limits : sequence of (lo, hi) or None, optional
        Each joint's range; None (or a whole turn) for none.

    Examples
    --------
    >>> arm = serial_arm([1.0, 0.5])
    >>> arm.names, [j.periodic for j in arm.joints]
    (['q1', 'q2'], [True, True])
    >>> arm.position([[0.0, 0.0]]).round(12).tolist()
    [[1.5, 0.0]]
    """
    from cuik.kinematics import FULL_CIRCLE

    names = [f"q{i + 1}" for i in range(len(lengths))]
    chain = []
    for n, length in zip(names, lengths):
        chain += [Elementary("Rz", n), Elementary("Tx", float(length))]
    joints = []
    for i, n in enumerate(names):
        lim = None if limits is None else limits[i]
        if lim is None or lim[1] - lim[0] >= 2 * math.pi:
            joints.append(ArmJoint(n, "angle", *FULL_CIRCLE, periodic=True))
        else:
            joints.append(ArmJoint(n, "angle", float(lim[0]), float(lim[1])))
    _, x, y = planar_closure(chain, {n: sp.Symbol(n) for n in names})
    return PlanarArm(name, joints, x, y, link=f"link{len(lengths)}")


def parse_point(text: str | None) -> tuple[str | None, tuple[float, float]]:
    """``--workspace``'s value: ``""`` (the end link's origin), ``LINK`` or ``LINK:X,Y``
    (a point of ``LINK``'s frame).

    Examples
    --------
    >>> parse_point(""), parse_point("tool"), parse_point("link2:0.5,-0.25")
    ((None, (0.0, 0.0)), ('tool', (0.0, 0.0)), ('link2', (0.5, -0.25)))
    """
    text = (text or "").strip()
    link, sep, xy = text.partition(":")
    offset = (0.0, 0.0)
    if sep:
        try:
            offset = tuple(float(v) for v in xy.split(","))
        except ValueError:
            offset = ()
        if len(offset) != 2 or not all(math.isfinite(v) for v in offset):
            raise CuikInputError(f"expected LINK or LINK:X,Y, got {text!r}", field="--workspace")
    return (link or None), offset


def load_arm(path, point: str | None = None) -> PlanarArm:
    """The planar arm of an URDF model (``kind = "urdf"``) or an ``.urdf`` file, to ``point``.

    Raises
    ------
    ModelError
        A model that is no URDF arm, a chain that is not planar, an unknown link
        (one line: the file and the field).
    """
    from cuik.app.models import read_toml, solve_options
    from cuik.kinematics import KinematicGraph

    from . import urdf
    from .mechanism import Mechanism
    from .values import exact_data

    path = Path(path)
    f = str(path)
    link, offset = parse_point(point)
    if path.suffix.lower() == ".urdf":
        data: dict = {}
        urdf_file, fixed, name = path, {}, path.stem
    else:
        data = read_toml(path)
        if data.get("kind") != "urdf":
            raise ModelError(f"--workspace takes a planar serial arm: an URDF model (kind = \"urdf\") or an .urdf "
                             f"file, not kind {data.get('kind')!r} (a linkage's bodies are all on loops)",
                             file=f, field="kind")
        data = exact_data(path, data)
        name = urdf._model_name(data, file=path)
        urdf_file = urdf._urdf_file(data, file=path)
    robot, xml = urdf._read_urdf(urdf_file, path)
    joints = robot.robot.joints
    if data:
        fixed, _ = urdf._fixed_and_closures(data, joints, file=path)
    links = set(robot.link_map)
    root = urdf._root_link(links, joints, file=path)
    mech = Mechanism(name=name, graph=KinematicGraph(root), store=ConstraintStore(name=name),
                     anchors={lk: [np.zeros(3)] for lk in links}, fk_graph=KinematicGraph(root))
    for j in joints:
        urdf._add_urdf_joint(mech, j, xml[j.name], fixed, file=path)
    mech.fk_graph.rebuild_tree()
    parents = {j.parent for j in joints}
    if link is None:
        leaves = sorted(lk for lk in links if lk not in parents and lk != root)
        if len(leaves) != 1:
            raise ModelError(f"the URDF has {len(leaves)} end links ({urdf._listing(leaves)}): name the point's "
                             "link, --workspace LINK or LINK:X,Y", file=f, field="--workspace")
        link = leaves[0]
    if link not in links:
        raise ModelError(f"no link {link!r} in the URDF (its links: {urdf._listing(sorted(links))})",
                         file=f, field="--workspace")
    graph = mech.fk_graph
    chain: list[Elementary] = []
    for eid, forward in graph.path_from_root(link):
        edge = graph.edges[eid]
        for e in (edge.link if forward else tuple(x.inverse() for x in reversed(edge.link))):
            if e.kind == "Tz":
                continue   # along the joints' axes: moves no point in the plane
            if e.kind not in ("Tx", "Ty", "Rz"):
                raise ModelError(f"joint {edge.name!r} is not planar ({e.kind} on the chain from {root!r} to "
                                 f"{link!r}): every axis must be along z, every <origin> rpy a yaw",
                                 file=f, field="urdf")
            chain.append(e)
    chain += [Elementary("Tx", offset[0]), Elementary("Ty", offset[1])]
    _, x, y = planar_closure(chain, {j.name: sp.Symbol(j.name) for j in mech.joints})
    # the joints that move the point (a joint at the point itself, a link's last, does not)
    used = {s.name for s in sp.sympify(x).free_symbols | sp.sympify(y).free_symbols}
    # a whole turn has no limits (the store marks every angle periodic, limited or not)
    arm_joints = [ArmJoint(j.name, j.kind, j.lo, j.hi, j.kind == "angle" and j.hi - j.lo >= 2 * math.pi * (1 - 1e-12))
                  for j in mech.joints if j.name in used]
    if not arm_joints:
        raise ModelError(f"no joint between {root!r} and {link!r} moves the point", file=f, field="--workspace")
    return PlanarArm(name, arm_joints, x, y, link=link, offset=offset, file=f,
                     solve_options=solve_options(data, file=path) if data else {})


# -- the critical sets -------------------------------------------------------------

@dataclass
class CriticalSet:
    """Configurations of one face that may map to the boundary, in one box.

    ``kind``: ``"singular"`` (a root of the face's square rank system: ``rank J_F < 2``),
    ``"edge"`` (one free joint: the whole arc), ``"vertex"`` (every joint held),
    ``"whole"`` (the face's Jacobian has rank < 2 everywhere), or ``"unfinished"``
    (a box a limit left unprocessed: critical configurations may lie in it).
    ``certified``: exactly one root of the rank system in the box (up to the sign of λ).
    ``spread``: the columns the set spans whole (the first free joint, and free joints
    the rank condition does not involve), split for the images.
    """

    face: dict[str, str]
    free: list[str]
    kind: str
    lo: np.ndarray
    hi: np.ndarray
    certified: bool
    spread: tuple[int, ...]

    @property
    def point(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)


@dataclass
class ImageBox:
    """A configuration box (``lo, hi``, part of :attr:`CriticalSet` ``set``) and an interval box
    ``(xlo, ylo), (xhi, yhi)`` holding its image in the plane."""

    set: int
    lo: np.ndarray
    hi: np.ndarray
    image_lo: np.ndarray
    image_hi: np.ndarray
    #: :func:`classify`'s verdict on the piece: ``"boundary"``, ``"interior"``,
    #: ``"undecided"``, or None (not classified)
    label: str | None = None
    #: the sample ``y = p(q*)`` (``q*`` the box's midpoint) and the probes ``y ± δ·n``
    #: (:class:`Probe`), when classified
    sample: np.ndarray | None = None
    probes: list = field(default_factory=list)


@dataclass
class Workspace:
    """What :func:`workspace` found: the critical sets of every face, their image boxes,
    and whether every solve ended (``complete``: every critical configuration lies in a
    box of :attr:`sets`, so ``∂W`` lies in the union of :attr:`images`)."""

    arm: PlanarArm
    sets: list[CriticalSet]
    images: list[ImageBox]
    complete: bool
    width: float
    stats: dict = field(default_factory=dict)
    #: the probes' distance from the curves (:func:`classify`), None if not classified
    delta: float | None = None

    @property
    def classified(self) -> bool:
        return self.delta is not None

    def set_label(self, k: int) -> str | None:
        """Set ``k``'s label: its pieces' common label, ``"mixed"`` when some are boundary
        and some interior (a curve that bounds ``W`` along part of its length only), else
        ``"undecided"`` (None if not classified)."""
        labels = {b.label for b in self.images if b.set == k}
        if not self.classified:
            return None
        if len(labels) == 1:
            return labels.pop()
        return "mixed" if {"boundary", "interior"} <= labels else "undecided"

    def set_counts(self, k: int) -> dict[str, int]:
        """Set ``k``'s pieces per label."""
        out = dict.fromkeys(LABELS, 0)
        for b in self.images:
            if b.set == k and b.label in out:
                out[b.label] += 1
        return out


def faces(arm: PlanarArm):
    """Every face of the joint box: ``{joint: "lower" | "upper"}`` for the held joints (the
    interior face ``{}`` first). A whole-turn joint is never held.

    Examples
    --------
    >>> [f for f in faces(serial_arm([1.0, 1.0], limits=[None, (0.0, 2.0)]))]
    [{}, {'q2': 'lower'}, {'q2': 'upper'}]
    """
    limited = [j.name for j in arm.joints if not j.periodic]
    for choice in itertools.product((None, "lower", "upper"), repeat=len(limited)):
        yield {n: c for n, c in zip(limited, choice) if c is not None}


def rank_system(arm: PlanarArm, face: dict[str, str]):
    """The square system whose roots are the critical set of ``face`` beyond its first free joint.

    Returns
    -------
    store : ConstraintStore or None
        In the free joints after the first that the rank condition involves (and
        ``λ1, λ2`` for three free joints or more); None when no unknown is left.
    entries : sympy Matrix
        ``Ĵ = J_F|_{q_f = 0}`` with the held joints at their limits (``2 × |F|``).
    free : list of int
        The free joints' columns.
    """
    syms = arm.symbols
    held = {}
    for c, j in enumerate(arm.joints):
        if j.name in face:
            held[syms[c]] = sp.Float(j.lo if face[j.name] == "lower" else j.hi, 17)
    free = [c for c, j in enumerate(arm.joints) if j.name not in face]
    pos = sp.Matrix([arm.x, arm.y]).subs(held)
    J = sp.Matrix([[sp.diff(pos[r], syms[c]) for c in free] for r in range(2)])
    if not free:
        return None, J, free
    J = J.subs(syms[free[0]], 0)   # the rank does not depend on the first free joint
    involved = [c for c in free[1:] if syms[c] in J.free_symbols]
    if not involved:
        return None, J, free
    store = ConstraintStore(name=f"{arm.name}-workspace")
    names = {}
    for c in involved:
        j = arm.joints[c]
        lo, hi = j.lo, j.hi
        if j.periodic:   # a whole turn, shifted: roots at 0 and π inside the range
            lo, hi = float(iv.down(lo + TURN_SHIFT)), float(iv.up(hi + TURN_SHIFT))
        names[syms[c]] = store.add_variable(j.name, lo, hi, periodic=j.periodic)
    J = J.subs(names)
    if len(free) == 2:
        store.add_equation(J.det(method="berkowitz"), name="det J", source="workspace")
    else:
        lam = [store.add_variable(f"lambda{i + 1}", -LAMBDA_RANGE, LAMBDA_RANGE) for i in range(2)]
        for k, c in enumerate(free):
            store.add_equation(J[0, k] * lam[0] + J[1, k] * lam[1], name=f"(J^T lambda)_{arm.joints[c].name}",
                               source="workspace")
        store.add_equation(lam[0] ** 2 + lam[1] ** 2 - 1, name="|lambda| = 1", source="workspace")
    return store, J, free


def _constant_rank_deficient(J) -> bool:
    """True unless some 2×2 minor of the constant matrix ``J`` is proved non-zero
    (interval evaluation: a rank deficiency is never ruled out by rounding)."""
    if J.shape[1] < 2:
        return True
    z = {sp.Symbol("_"): (np.zeros(1), np.zeros(1))}
    for a, b in itertools.combinations(range(J.shape[1]), 2):
        lo, hi = interval_eval(sp.expand(J[0, a] * J[1, b] - J[0, b] * J[1, a]), z)
        if np.all(lo > 0) or np.all(hi < 0):
            return False
    return True


def _merge(boxes):
    """Groups of boxes ``(lo, hi, certified)`` whose boxes overlap (union-find): the roots
    ``(q', λ)`` and ``(q', -λ)`` are one critical configuration."""
    n = len(boxes)
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a in range(n):
        for b in range(a + 1, n):
            if np.all(boxes[a][0] <= boxes[b][1]) and np.all(boxes[b][0] <= boxes[a][1]):
                parent[find(a)] = find(b)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    out = []
    for members in groups.values():
        lo = np.min([boxes[i][0] for i in members], axis=0)
        hi = np.max([boxes[i][1] for i in members], axis=0)
        out.append((lo, hi, all(boxes[i][2] for i in members) and len(members) <= 2))
    return out


def face_sets(arm: PlanarArm, face: dict[str, str], options=None, deadline: float | None = None):
    """The critical sets of one face, and whether its solve ended: ``(sets, complete, boxes)``."""
    from cuik.core.result import Status
    from cuik.core.solver import Solver, SolverOptions

    lo, hi = arm.ranges()
    for c, j in enumerate(arm.joints):
        if j.name in face:
            lo[c] = hi[c] = j.lo if face[j.name] == "lower" else j.hi
    store, J, free = rank_system(arm, face)
    free_names = [arm.joints[c].name for c in free]
    if len(free) == 0:   # a vertex: in the closed box of each edge that frees one of its joints
        return ([] if arm.joints else [CriticalSet(face, free_names, "vertex", lo, hi, False, ())]), True, 0
    if len(free) == 1:   # critical all along (a 2 × 1 Jacobian): the whole arc
        return [CriticalSet(face, free_names, "edge", lo, hi, False, (free[0],))], True, 0
    if store is None:   # a constant Jacobian (prismatic joints only)
        whole = _constant_rank_deficient(J)
        return ([CriticalSet(face, free_names, "whole", lo, hi, False, tuple(free))] if whole else []), True, 0
    involved = [arm.names.index(n) for n in store.names if not n.startswith("lambda")]
    spread = tuple(c for c in free if c not in involved)
    opts = dataclasses.replace(options or SolverOptions(), manifold=False)
    if deadline is not None:
        left = deadline - time.perf_counter()
        if left <= 0:
            return [CriticalSet(face, free_names, "unfinished", lo, hi, False, tuple(free))], False, 0
        opts = dataclasses.replace(opts, timeout=left if opts.timeout is None else min(opts.timeout, left))
    result = Solver(store, opts).solve()
    k = len(involved)
    roots = [(np.asarray(cl.lo[:k], dtype=float), np.asarray(cl.hi[:k], dtype=float), bool(cl.certified))
             for cl in result.solutions]
    sets = []
    for rlo, rhi, certified in _merge(roots):
        slo, shi = lo.copy(), hi.copy()
        slo[involved], shi[involved] = rlo, rhi
        sets.append(CriticalSet(face, free_names, "singular", slo, shi, certified, spread))
    for ulo, uhi in result.unfinished:
        slo, shi = lo.copy(), hi.copy()
        slo[involved], shi[involved] = np.asarray(ulo[:k]), np.asarray(uhi[:k])
        sets.append(CriticalSet(face, free_names, "unfinished", slo, shi, False, spread))
    complete = result.status in (Status.SOLVED, Status.INFEASIBLE)
    return sets, complete, int(result.stats.get("boxes_processed", 0))


def images(arm: PlanarArm, sets: list[CriticalSet], width: float, max_boxes: int = 100_000) -> list[ImageBox]:
    """Each set's configuration box split along its :attr:`~CriticalSet.spread` columns until
    its image box (:meth:`PlanarArm.image`) is at most ``width`` wide (or the pieces reach
    :data:`MIN_SPLIT`, or ``max_boxes`` pieces in all; an unfinished set's box, which the
    solver did not narrow, in ``2^UNFINISHED_DEPTH`` pieces at most): every piece with its image."""
    out: list[ImageBox] = []
    if not sets:
        return out
    lo = np.array([s.lo for s in sets], dtype=float)
    hi = np.array([s.hi for s in sets], dtype=float)
    owner = np.arange(len(sets))
    depth = np.zeros(len(sets), dtype=int)
    most = np.array([UNFINISHED_DEPTH if s.kind == "unfinished" else 64 for s in sets])
    while len(lo):
        ilo, ihi = arm.image(lo, hi)
        wide = (np.max(ihi - ilo, axis=1) > width) & (depth < most[owner])
        split_col = np.full(len(lo), -1)
        for b in np.nonzero(wide)[0]:
            cols = [c for c in sets[owner[b]].spread if hi[b, c] - lo[b, c] > MIN_SPLIT]
            if cols:
                split_col[b] = max(cols, key=lambda c: hi[b, c] - lo[b, c])
        done = split_col < 0
        if len(out) + 2 * len(lo) > max_boxes:
            done[:] = True
        for b in np.nonzero(done)[0]:
            out.append(ImageBox(int(owner[b]), lo[b].copy(), hi[b].copy(), ilo[b].copy(), ihi[b].copy()))
        idx = np.nonzero(~done)[0]
        if not len(idx):
            break
        col = split_col[idx]
        mid = 0.5 * (lo[idx, col] + hi[idx, col])
        left_hi, right_lo = hi[idx].copy(), lo[idx].copy()
        left_hi[np.arange(len(idx)), col] = mid
        right_lo[np.arange(len(idx)), col] = mid
        lo = np.concatenate([lo[idx], right_lo])
        hi = np.concatenate([left_hi, hi[idx]])
        owner = np.concatenate([owner[idx], owner[idx]])
        depth = np.concatenate([depth[idx] + 1, depth[idx] + 1])
    out.sort(key=lambda b: (b.set, tuple(b.lo)))
    return out


def bounding_box(arm: PlanarArm) -> tuple[np.ndarray, np.ndarray]:
    """An interval box holding the whole workspace (the image of the joint box, split in
    eight along each joint)."""
    lo, hi = arm.ranges()
    edges = [np.linspace(a, b, 9) for a, b in zip(lo, hi)]
    cells = list(itertools.product(*[range(8)] * len(lo))) if len(lo) <= 4 else [(0,) * len(lo)]
    if len(lo) > 4:
        edges = [np.array([a, b]) for a, b in zip(lo, hi)]
    clo = np.array([[edges[c][i] for c, i in enumerate(cell)] for cell in cells])
    chi = np.array([[edges[c][i + 1] for c, i in enumerate(cell)] for cell in cells])
    ilo, ihi = arm.image(clo, chi)
    return ilo.min(axis=0), ihi.max(axis=0)


def workspace(arm: PlanarArm, options=None, *, resolution: int = 48, width: float | None = None,
              deadline: float | None = None, classify: bool = False) -> Workspace:
    """The critical sets of every face of ``arm``'s joint box and their image boxes.

    Parameters
    ----------
    arm : PlanarArm
    options : SolverOptions, optional
        For the faces' rank systems (square: ``manifold`` is off).
    resolution : int
        Image boxes at most ``1/resolution`` of the workspace's bounding box wide
        (:func:`bounding_box`), unless ``width`` is given.
    deadline : float, optional
        A ``time.perf_counter()`` value: the faces not solved by then are kept whole
        (kind ``"unfinished"``), and the result is not ``complete``.
    classify : bool
        Also label each image box boundary, interior or undecided
        (:func:`classify_boundary`, under the same deadline).

    Examples
    --------
    A 2R arm with links 1 and 0.5: the straight and the folded arm, the circles of radii
    1.5 and 0.5:

    >>> ws = workspace(serial_arm([1.0, 0.5]), resolution=16)
    >>> [(s.kind, round(float(s.point[1]), 9) + 0, s.certified) for s in ws.sets]
    [('singular', 0.0, True), ('singular', 3.141592654, True)]
    >>> radii = [np.hypot(*(0.5 * (b.image_lo + b.image_hi))) for b in ws.images]
    >>> ws.complete, bool(np.all(np.minimum(abs(np.array(radii) - 1.5), abs(np.array(radii) - 0.5)) < 0.2))
    (True, True)
    """
    from cuik.core.solver import SolverOptions

    t0 = time.perf_counter()
    options = options or SolverOptions()
    if options.timeout is not None:
        end = t0 + options.timeout
        deadline = end if deadline is None else min(deadline, end)
    limited = sum(not j.periodic for j in arm.joints)
    if 3 ** limited > MAX_FACES:
        raise CuikInputError(f"{limited} joints with limits make {3 ** limited} faces of the joint box "
                             f"(at most {MAX_FACES}): hold some in [fixed]", file=arm.file, field="--workspace")
    if width is None:
        blo, bhi = bounding_box(arm)
        width = float(max(np.max(bhi - blo), 1e-12)) / resolution
    sets: list[CriticalSet] = []
    complete = True
    processed = n_faces = 0
    for face in faces(arm):
        n_faces += 1
        s, done, boxes = face_sets(arm, face, options, deadline)
        sets += s
        complete &= done
        processed += boxes
    t1 = time.perf_counter()
    pieces = images(arm, sets, width)
    stats = {"faces": n_faces, "sets": len(sets), "certified_sets": sum(s.certified for s in sets),
             "image_boxes": len(pieces), "boxes_processed": processed,
             "solve_seconds": round(t1 - t0, 6), "seconds": round(time.perf_counter() - t0, 6)}
    ws = Workspace(arm, sets, pieces, complete, width, stats)
    return classify_boundary(ws, deadline=deadline) if classify else ws


# -- which critical images bound the workspace ---------------------------------------

@dataclass
class Probe:
    """A point ``y ± δ·n`` beside a sample of a critical image, and what is known of it.

    ``verdict``: ``"reachable"`` (joints ``configuration`` within the limits were found
    whose image, enclosed in interval arithmetic, lies within :data:`IK_TOLERANCE` of
    ``point``), ``"unreachable"`` (the solver proved that ``p(q) = point`` has no
    solution in the joint box: every box emptied) or ``"unknown"`` (neither, within the
    budget). ``boxes``: the solver's boxes spent on it.
    """

    point: np.ndarray
    verdict: str = "unknown"
    configuration: np.ndarray | None = None
    boxes: int = 0


class _Kinematics:
    """``p`` and its Jacobian ``∂p/∂q`` (``2 × k``) in floats, over rows of configurations."""

    def __init__(self, arm: PlanarArm):
        syms = arm.symbols
        pos = [sp.sympify(arm.x), sp.sympify(arm.y)]
        self._p = sp.lambdify(syms, pos, "numpy")
        self._j = sp.lambdify(syms, [sp.diff(e, s) for e in pos for s in syms], "numpy")
        self.k = len(syms)

    def position(self, q: np.ndarray) -> np.ndarray:
        out = self._p(*q.T)
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), len(q)) for v in out], axis=1)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        out = self._j(*q.T)
        flat = np.stack([np.broadcast_to(np.asarray(v, dtype=float), len(q)) for v in out], axis=1)
        return flat.reshape(len(q), 2, self.k)


def probe_directions(J: np.ndarray) -> np.ndarray:
    """The directions to probe about a sample, from ``J_F`` there (``2 × m``): the unit
    normal ``±n`` of the image curve, ``n`` the left singular vector of ``J_F``'s smaller
    singular value (the left null vector ``λ`` of a rank-1 ``J_F``, ``λᵀ J_F = 0``);
    :data:`POINT_DIRECTIONS` directions round the circle when ``J_F`` vanishes (the face's
    image is a point there).

    Examples
    --------
    >>> probe_directions(np.array([[0.0, 0.0], [2.0, 1.0]])).round(12).tolist()   # columns along y
    [[1.0, 0.0], [-1.0, 0.0]]
    >>> len(probe_directions(np.zeros((2, 2))))
    8
    """
    J = np.asarray(J, dtype=float).reshape(2, -1)
    if J.shape[1] == 0 or not np.max(np.abs(J)) > 1e-12:
        t = 2 * math.pi * np.arange(POINT_DIRECTIONS) / POINT_DIRECTIONS
        return np.stack([np.cos(t), np.sin(t)], axis=1)
    u, _, _ = np.linalg.svd(J)
    n = u[:, 1] * (1.0 if u[0, 1] > 0 or (u[0, 1] == 0 and u[1, 1] > 0) else -1.0)
    return np.array([n, -n]) + 0.0


def reach(arm: PlanarArm, targets, seeds=None, *, tolerance: float, iterations: int = IK_ITERATIONS,
          rng=None, kin: _Kinematics | None = None):
    """Joints within the limits that carry the point to each of ``targets`` (``(P, 2)``),
    by damped least squares from several starting points, and verified.

    The step from ``q`` (residual ``r = p(q) - t``) is ``Δq = -Jᵀ (J Jᵀ + μ I)⁻¹ r`` (the
    least-norm damped Newton step: the system is underdetermined for ``k > 2``), clipped
    to the limits of the limited joints; ``μ`` shrinks after a step that lowers ``|r|`` and
    grows after one that does not (then the step is refused). The starts: ``seeds``
    (``(P, S0, k)``, e.g. the sample's configuration and perturbations of it) and uniform
    draws in the joint box, :data:`IK_SEEDS` in all.

    Returns
    -------
    found : ndarray of bool, (P,)
        A verified solution: within the limits, and the interval enclosure of ``p`` at it
        (every operation rounded outward) within ``tolerance`` of the target in both
        coordinates. So ``W`` holds a point within ``tolerance`` of the target: a proof.
    q : ndarray, (P, k)
        The solutions (rows where ``found`` is False: the best attempt).

    Examples
    --------
    >>> arm = serial_arm([1.0, 0.5])
    >>> found, q = reach(arm, np.array([[1.2, 0.3], [2.0, 0.0]]), tolerance=1e-9)
    >>> found.tolist(), bool(np.allclose(arm.position(q[:1]), [[1.2, 0.3]], atol=1e-9))
    ([True, False], True)
    """
    kin = kin or _Kinematics(arm)
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    P, k = len(targets), kin.k
    lo, hi = arm.ranges()
    limited = np.array([not j.periodic for j in arm.joints])
    rng = rng if rng is not None else np.random.default_rng(0)
    given = np.zeros((P, 0, k)) if seeds is None else np.asarray(seeds, dtype=float).reshape(P, -1, k)
    extra = max(IK_SEEDS - given.shape[1], 1)
    draws = lo + (hi - lo) * rng.random((P, extra, k))
    start = np.concatenate([given, draws], axis=1)
    S = start.shape[1]
    q = start.reshape(P * S, k).copy()
    q[:, limited] = np.clip(q[:, limited], lo[limited], hi[limited])
    t = np.repeat(targets, S, axis=0)
    r = kin.position(q) - t
    nr = np.hypot(r[:, 0], r[:, 1])
    mu = np.full(len(q), 1e-3)
    eye = np.eye(2)
    for _ in range(iterations):
        live = nr > 1e-3 * tolerance
        if not live.any():
            break
        idx = np.nonzero(live)[0]
        J = kin.jacobian(q[idx])
        A = J @ J.transpose(0, 2, 1) + mu[idx, None, None] * eye
        dq = -np.einsum("nij,ni->nj", J, np.linalg.solve(A, r[idx, :, None])[..., 0])
        qn = q[idx] + dq
        qn[:, limited] = np.clip(qn[:, limited], lo[limited], hi[limited])
        rn = kin.position(qn) - t[idx]
        nrn = np.hypot(rn[:, 0], rn[:, 1])
        better = nrn < nr[idx]
        take = idx[better]
        q[take], r[take], nr[take] = qn[better], rn[better], nrn[better]
        mu[idx] = np.clip(np.where(better, mu[idx] * 0.2, mu[idx] * 5.0), 1e-14, 1e8)
    q, nr = q.reshape(P, S, k), nr.reshape(P, S)
    best = np.argmin(nr, axis=1)
    qb = q[np.arange(P), best]
    found = nr[np.arange(P), best] <= tolerance
    inside = np.all(~limited | ((lo <= qb) & (qb <= hi)), axis=1)
    found &= inside
    if found.any():   # the proof: p at the float joints, enclosed in interval arithmetic
        ilo, ihi = arm.image(qb[found], qb[found])
        tf = targets[found]
        found[np.nonzero(found)[0]] = np.all((tf - tolerance <= ilo) & (ihi <= tf + tolerance), axis=1)
    return found, qb


def reach_norm(arm: PlanarArm):
    """``|p - c|²`` as a sum of cosines of angle sums, free of the first joint, and the
    centre ``c`` of the first joint's rotation: ``(N, c)``, or None (the first joint is not
    an angle, or ``c`` is not constant).

    ``p = c + R·Rz(q_1)·r(q')`` makes ``∂p/∂q_1 = J₉₀ (p - c)`` (``J₉₀`` the quarter turn),
    so ``c = p + J₉₀ ∂p/∂q_1``; writing ``r = Σ_m d_m e^{iφ_m}`` (complex numbers: each
    translation ``d_m`` turned by the angle sum ``φ_m`` before it),

        |r|² = Σ_m Σ_n Re(d_m d̄_n e^{i(φ_m - φ_n)})
             = Σ_m |d_m|² + Σ_{m≠n} (Re(d_m d̄_n) cos(φ_m - φ_n) - Im(d_m d̄_n) sin(φ_m - φ_n)).

    Over a box, ``cos`` of an angle sum near 0 is enclosed to second order (``[cos w, 1]``),
    where the products of ``x² + y²`` lose to dependency: the straight arm's circle is
    the workspace's edge in this form, the extra constraint that makes the probes'
    emptiness proofs short (:class:`_EmptinessProver`).

    Examples
    --------
    >>> n, c = reach_norm(serial_arm([1.0, 0.5]))
    >>> sp.nsimplify(n, tolerance=1e-12), c
    (cos(q2) + 5/4, (0, 0))
    """
    syms = arm.symbols
    if not arm.joints or arm.joints[0].kind != "angle":
        return None
    real = {s: sp.Symbol(s.name, real=True) for s in syms}
    back = {v: k for k, v in real.items()}
    q1 = real[syms[0]]
    x, y = sp.sympify(arm.x).subs(real), sp.sympify(arm.y).subs(real)
    cx, cy = sp.expand(x - sp.diff(y, q1)), sp.expand(y + sp.diff(x, q1))
    if cx.free_symbols or cy.free_symbols:
        return None
    rx, ry = (x - cx).subs(q1, 0), (y - cy).subs(q1, 0)
    z, zc = (sp.expand((rx + s * sp.I * ry).rewrite(sp.exp)) for s in (1, -1))
    out = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(z * zc)):
        fs = sp.Mul.make_args(sp.powsimp(term, combine="exp"))
        angle = sp.expand(sum((f.args[0] for f in fs if isinstance(f, sp.exp)), sp.Integer(0)) / sp.I)
        coeff = sp.Mul(*[f for f in fs if not isinstance(f, sp.exp)])
        out += sp.re(coeff) * sp.cos(angle) - sp.im(coeff) * sp.sin(angle)
    if out.has(sp.I, sp.exp, sp.re, sp.im) or q1 in out.free_symbols:
        return None
    return out.subs(back), (cx, cy)


#: the slack of the redundant constraint ``|N(q') - |probe - c|²| <= NORM_SLACK·(1 + Σ|coefficients|)``:
#: ``N``'s coefficients come from products in 40-digit arithmetic (the model's constants'
#: precision), so ``N`` and ``|p - c|²`` may differ in the 40th digit; the slack keeps the
#: constraint true of every solution
NORM_SLACK = 1e-30


class _EmptinessProver:
    """Proofs that a point is outside ``W``: the system ``p(q) = (u, v)`` has no solution
    with the joints ``q`` in their ranges and ``(u, v)`` the probe (two equations in
    ``k + 2`` unknowns, the probe's two of zero width: the double's exact value), by branch
    and prune (:class:`cuik.Solver`, bisection down to :data:`PROBE_EPSILON`): the status is
    ``infeasible`` only when the contractors emptied every box.

    With a revolute first joint, the redundant constraint ``|N(q') - |(u, v) - c|²| <= η``
    (:func:`reach_norm`; :data:`NORM_SLACK`) joins them: true of every solution, it
    prunes the boxes next to a straight or folded arm, where the coordinates' enclosures
    are loose (the 4R arm's outer circle took 4,000 boxes a probe without it). One store
    and one solver for every probe (its contractors compiled once: a store per probe
    cost about 6 ms more a probe)."""

    def __init__(self, arm: PlanarArm, max_boxes: int = PROBE_MAX_BOXES, seconds: float = PROBE_SECONDS,
                 norm: bool = True):
        from cuik.core.solver import Solver, SolverOptions

        self.seconds = seconds
        store = ConstraintStore(name=f"{arm.name}-probe")
        names = {sp.Symbol(j.name): store.add_variable(j.name, j.lo, j.hi, periodic=j.periodic) for j in arm.joints}
        probe = [store.add_variable(f"probe_{c}", -1.0, 1.0) for c in "xy"]
        for e, v, c in ((arm.x, probe[0], "x"), (arm.y, probe[1], "y")):
            store.add_equation(sp.sympify(e).subs(names) - v, name=f"p_{c} = probe_{c}", source="workspace")
        rn = reach_norm(arm) if norm else None
        if rn is not None:
            n, (cx, cy) = rn
            eta = NORM_SLACK * (1 + sum(abs(float(a)) for a in n.atoms(sp.Float)))
            gap = n.subs(names) - ((probe[0] - cx) ** 2 + (probe[1] - cy) ** 2)
            store.add_equation(gap - eta, name="|p - c|^2 <= N + eta", source="workspace", relation="<=")
            store.add_equation(-gap - eta, name="|p - c|^2 >= N - eta", source="workspace", relation="<=")
        self.lo, self.hi = store.initial_box()
        self.solver = Solver(store, SolverOptions(epsilon=PROBE_EPSILON, max_boxes=max_boxes, manifold=False))

    def unreachable(self, point, deadline: float | None = None) -> tuple[bool | None, int]:
        """``(True, boxes)``: proved outside ``W``; ``(False, boxes)``: not proved (a
        solution box, or the budget ran out); ``(None, 0)``: the deadline has passed."""
        from cuik.core.result import Status

        seconds = self.seconds
        if deadline is not None:
            seconds = min(seconds, deadline - time.perf_counter())
            if seconds <= 0:
                return None, 0
        lo, hi = self.lo.copy(), self.hi.copy()
        lo[-2:] = hi[-2:] = np.asarray(point, dtype=float)
        result = self.solver.with_options(timeout=seconds).solve(initial=(lo, hi))
        return result.status == Status.INFEASIBLE, int(result.stats.get("boxes_processed", 0))


def classify_boundary(ws: Workspace, *, delta: float | None = None, deadline: float | None = None,
                      max_boxes: int = PROBE_MAX_BOXES, seed: int = 0) -> Workspace:
    """Label each image box of ``ws`` ``"boundary"``, ``"interior"`` or ``"undecided"`` (in place).

    For each image box, the sample ``y = p(q*)``, ``q*`` the midpoint of its configuration
    box (a critical configuration, up to the set's box width: ``q* ∈ Q``, so ``y ∈ W``),
    and the probes ``y ± δ·n``, ``n`` the unit normal of the critical image at ``y``: the
    left null vector of the face's Jacobian, ``nᵀ J_F(q*) = 0`` (:func:`probe_directions`;
    :data:`POINT_DIRECTIONS` probes round ``y`` where ``J_F`` vanishes). Each probe is
    *reachable* (:func:`reach`: joints within the limits found, ``p`` at them enclosed
    within :data:`IK_TOLERANCE` of the probe) or *unreachable* (the solver proves ``p(q) =
    probe`` has no solution in ``Q``; tried only where :func:`reach` found none), or
    neither.

    - **boundary**: some probe is proved unreachable. ``W`` is closed, ``y ∈ W`` and the
      probe is not, so the segment between them crosses ``∂W``: a point of the boundary
      lies within ``δ`` of ``y`` (``W``'s complement comes within ``δ`` of the curve).
      This is a proof. It says nothing of the curve's points away from ``y``, and a
      critical curve inside ``W`` but within ``δ`` of ``∂W`` is labelled boundary too.
    - **interior**: every probe is reachable (and ``y`` is). ``W`` holds points on both
      sides of the curve at distance ``δ``: evidence that ``y`` is interior, not a proof
      (a hole or a crack of ``W`` narrower than ``δ`` could still touch ``y``).
    - **undecided**: neither (a probe neither reached nor proved out within
      ``max_boxes`` boxes or :data:`PROBE_SECONDS`; the deadline passed; or the set is
      ``unfinished``, whose box the solver did not narrow to critical configurations).

    Parameters
    ----------
    ws : Workspace
    delta : float, optional
        The probes' distance; default :data:`DELTA` times the larger side of the
        workspace's bounding box.
    deadline : float, optional
        A ``time.perf_counter()`` value: the probes not decided by then are undecided
        (``stats["classification"]["cut_short"]``).
    max_boxes : int
        Solver boxes per emptiness proof, at most.

    Examples
    --------
    The 3R arm with links 1, 0.8, 0.5: its workspace is the disc of radius 2.3; of the
    collinear circles (radii 2.3, 1.3, 0.7, 0.3) only the first bounds it:

    >>> ws = classify_boundary(workspace(serial_arm([1.0, 0.8, 0.5]), resolution=4))
    >>> sorted((round(float(np.hypot(*ws.images[[b.set for b in ws.images].index(k)].sample)), 6),
    ...         ws.set_label(k)) for k in range(len(ws.sets)))
    [(0.3, 'interior'), (0.7, 'interior'), (1.3, 'interior'), (2.3, 'boundary')]
    """
    t0 = time.perf_counter()
    arm = ws.arm
    blo, bhi = bounding_box(arm)
    side = float(max(np.max(bhi - blo), 1e-12))
    delta = DELTA * side if delta is None else float(delta)
    if not (math.isfinite(delta) and delta > 0):
        raise CuikInputError(f"the probes' distance must be positive, got {delta!r}", file=arm.file,
                             field="delta")
    tolerance = IK_TOLERANCE * max(side, 1.0)
    kin = _Kinematics(arm)
    rng = np.random.default_rng(seed)
    pieces = [b for b in ws.images if ws.sets[b.set].kind != "unfinished"]
    for b in ws.images:
        b.label, b.sample, b.probes = "undecided", None, []
    st = {"delta": delta, "probes": 0, "reached": 0, "proved_unreachable": 0, "solves": 0, "solver_boxes": 0,
          "cut_short": False}
    if pieces:
        qs = np.array([0.5 * (b.lo + b.hi) for b in pieces])
        ys = kin.position(qs)
        Js = kin.jacobian(qs)
        owners, points, seeds = [], [], []
        for i, b in enumerate(pieces):
            free = [c for c, j in enumerate(arm.joints) if j.name not in ws.sets[b.set].face]
            b.sample = ys[i]
            for n in probe_directions(Js[i][:, free]):
                pr = Probe(ys[i] + delta * n)
                b.probes.append(pr)
                owners.append(i)
                points.append(pr.point)
                # near the sample's joints first (a probe next to the curve is often reached
                # from them), then away from the critical configuration, where J_F has rank 2
                near = qs[i] + rng.normal(0.0, 1.0, (4, len(qs[i]))) * np.array([[0], [0.02], [0.2], [0.6]])
                seeds.append(near)
        found, qf = reach(arm, np.array(points), np.array(seeds), tolerance=tolerance, rng=rng, kin=kin)
        flat = [pr for b in pieces for pr in b.probes]
        for pr, ok, q in zip(flat, found, qf):
            if ok:
                pr.verdict, pr.configuration = "reachable", q
        st["probes"], st["reached"] = len(flat), int(found.sum())
        prover = _EmptinessProver(arm, max_boxes=max_boxes)
        for b in pieces:
            if all(pr.verdict == "reachable" for pr in b.probes):
                b.label = "interior"
                continue
            for pr in b.probes:
                if pr.verdict == "reachable":
                    continue
                out, boxes = prover.unreachable(pr.point, deadline)
                if out is None:
                    st["cut_short"] = True
                    break
                st["solves"] += 1
                st["solver_boxes"] += boxes
                pr.boxes = boxes
                if out:
                    pr.verdict = "unreachable"
                    st["proved_unreachable"] += 1
                    b.label = "boundary"
                    break   # one proof is enough
    ws.delta = delta
    counts = {lab: sum(b.label == lab for b in ws.images) for lab in LABELS}
    st.update(counts)
    st["sets"] = {lab: sum(ws.set_label(k) == lab for k in range(len(ws.sets)))
                  for lab in (*LABELS[:2], "mixed", LABELS[2])}
    st["seconds"] = round(time.perf_counter() - t0, 6)
    ws.stats["classification"] = st
    return ws


# -- the command line --------------------------------------------------------------

REFUSED = ("inputs", "outputs", "legs", "animate", "point", "orientation", "joints")


def run(args) -> int:
    """``cuik singular MODEL --workspace [POINT]``: the exit status."""
    from types import SimpleNamespace

    from cuik.app.cli import remaining, solver_options
    from cuik.app.exit_codes import exit_code
    from cuik.app.plotting import check_image_path
    from cuik.core.result import Status
    from cuik.core.sigint import sigint_held

    for flag in REFUSED:
        if getattr(args, flag, None) is not None:
            raise CuikInputError(f"--{flag} is not for --workspace (the point is --workspace's LINK:X,Y)",
                                 field=f"--{flag}")
    if args.plot:
        try:
            check_image_path(args.plot)
        except CuikInputError as exc:
            raise CuikInputError(exc.message, file=exc.file, field="--plot") from None
    arm = load_arm(args.model, args.workspace)
    opts = solver_options(args, SimpleNamespace(solve_options=arm.solve_options))
    deadline = None if opts.timeout is None else time.perf_counter() + remaining(opts.timeout, args)
    ws = workspace(arm, opts, resolution=args.resolution, deadline=deadline,
                   classify=bool(getattr(args, "classify", False)))
    import json
    import sys

    with sigint_held():
        print(json.dumps(workspace_json(ws)) if args.json else workspace_table(ws))
        sys.stdout.flush()
    if args.plot:
        from cuik.app.cli import command_timeout
        from cuik.app.deadline import draw_within

        limit = command_timeout(args, SimpleNamespace(solve_options=arm.solve_options))
        if not draw_within(args.plot, lambda: plot_workspace(ws, args.plot), args.started, limit):
            return exit_code(Status.TIME_LIMIT)
        if not args.json:
            print(f"plot written to {args.plot}")
    cut = ws.classified and ws.stats["classification"]["cut_short"]
    return exit_code(Status.SOLVED if ws.complete and not cut else Status.TIME_LIMIT)


def _face_text(s: CriticalSet, arm: PlanarArm) -> str:
    if not s.face:
        return "interior"
    joint = {j.name: j for j in arm.joints}
    return ", ".join(f"{n} at its {w} limit {joint[n].lo if w == 'lower' else joint[n].hi:.6g}"
                     for n, w in s.face.items())


def _radii(ws: Workspace, k: int) -> tuple[float, float]:
    """The distances from the root of the images of set ``k``: ``(min, max)`` over its boxes."""
    lo = [b.image_lo for b in ws.images if b.set == k]
    hi = [b.image_hi for b in ws.images if b.set == k]
    if not lo:
        return math.nan, math.nan
    lo, hi = np.array(lo), np.array(hi)
    near = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    far = np.maximum(np.abs(lo), np.abs(hi))
    return float(np.min(np.hypot(near[:, 0], near[:, 1]))), float(np.max(np.hypot(far[:, 0], far[:, 1])))


def workspace_table(ws: Workspace) -> str:
    """The critical sets and counts, in lines of text."""
    from cuik.app.report import plural

    arm = ws.arm
    out = [f"model {arm.name}: workspace boundary of the point ({arm.offset[0]:g}, {arm.offset[1]:g}) of "
           f"{arm.link}, joints {', '.join(arm.names)}; {plural(ws.stats['faces'], 'face')} of the joint box"]
    for k, s in enumerate(ws.sets, 1):
        shown = [c for c in range(len(arm.joints)) if c not in s.spread]
        at = ", ".join(f"{arm.names[c]} = {0.5 * (s.lo[c] + s.hi[c]):.9g}" if s.hi[c] - s.lo[c] < 1e-6
                       else f"{arm.names[c]} in [{s.lo[c]:.6g}, {s.hi[c]:.6g}]" for c in shown) or "every configuration"
        whole = ", ".join(arm.names[c] for c in s.spread)
        r0, r1 = _radii(ws, k - 1)
        flag = {"singular": "certified" if s.certified else "not certified", "edge": "the whole arc",
                "whole": "rank < 2 throughout", "unfinished": "unfinished"}.get(s.kind, s.kind)
        label = ""
        if ws.classified:
            c = ws.set_counts(k - 1)
            label = (f"; {ws.set_label(k - 1)} ({c['boundary']} boundary, {c['interior']} interior, "
                     f"{c['undecided']} undecided)")
        out.append(f"set {k} ({s.kind}, {_face_text(s, arm)}): {at}"
                   + (f", {whole} over its range" if whole else "")
                   + f" ({flag}); images at distance [{r0:.6g}, {r1:.6g}] from the root" + label)
    out.append(f"{plural(len(ws.images), 'image box', 'image boxes')} at most {ws.width:.3g} wide; "
               f"{ws.stats['seconds']:.3g} s")
    if ws.classified:
        c = ws.stats["classification"]
        out.append(f"classified with probes at delta = {c['delta']:.3g}: {c['boundary']} boundary (proved: the "
                   f"complement of the workspace within delta), {c['interior']} interior (reached on both sides), "
                   f"{c['undecided']} undecided image boxes; sets: {c['sets']['boundary']} boundary, "
                   f"{c['sets']['interior']} interior, {c['sets']['mixed']} mixed, {c['sets']['undecided']} "
                   f"undecided; {plural(c['solves'], 'emptiness proof')} tried, {c['seconds']:.3g} s")
        if c["cut_short"]:
            out.append("classification cut short by the time limit: the probes left are undecided")
    if not ws.complete:
        out.append("incomplete search (a limit cut it short): the unfinished boxes are kept whole, "
                   "the boundary may lie in them")
    return "\n".join(out)


def workspace_json(ws: Workspace) -> dict:
    """The ``cuik singular --workspace --json`` document."""
    from cuik.app.jsonio import box_to_lists

    arm = ws.arm
    doc = {"model": arm.name, "kind": "workspace", "point": {"link": arm.link, "offset": list(arm.offset)},
           "joints": arm.names, "ranges": [[j.lo, j.hi] for j in arm.joints], "complete": ws.complete,
           "width": ws.width,
           "sets": [{"face": s.face, "free": s.free, "kind": s.kind, "certified": s.certified,
                     "box": box_to_lists(s.lo, s.hi), "spread": [arm.names[c] for c in s.spread]}
                    for s in ws.sets],
           "images": [{"set": b.set, "configuration": box_to_lists(b.lo, b.hi),
                       "image": box_to_lists(b.image_lo, b.image_hi)} for b in ws.images],
           "stats": ws.stats, "classified": ws.classified}
    if ws.classified:   # added fields only: the document without --classify is unchanged
        doc["delta"] = ws.delta
        for k, d in enumerate(doc["sets"]):
            d["label"], d["labels"] = ws.set_label(k), ws.set_counts(k)
        for b, d in zip(ws.images, doc["images"]):
            d["label"] = b.label
            d["sample"] = None if b.sample is None else [float(v) for v in b.sample]
            d["probes"] = [{"point": [float(v) for v in pr.point], "verdict": pr.verdict,
                            "configuration": None if pr.configuration is None else [float(v) for v in pr.configuration]}
                           for pr in b.probes]
    return doc


def _legend(s: CriticalSet) -> tuple[str, str]:
    """The legend entry and colour of a set's image boxes."""
    if s.kind == "singular":
        return ("rank J < 2, no joint at a limit", "C0") if not s.face else ("rank J_F < 2 on a limit face", "C2")
    return {"edge": ("a limit face with one free joint (an arc)", "C1"), "vertex": ("every joint at a limit", "C3"),
            "whole": ("a face of rank < 2 throughout", "C4"), "unfinished": ("unfinished (not solved)", "0.4")}[s.kind]


def plot_workspace(ws: Workspace, file, samples: int = 4000) -> None:
    """The image boxes in the plane (by kind of face), over sampled positions of the point."""
    from cuik.app.plotting import pyplot, save_figure

    plt = pyplot()
    arm = ws.arm
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    lo, hi = arm.ranges()
    rng = np.random.default_rng(0)
    q = lo + (hi - lo) * rng.random((samples, len(lo)))
    pts = arm.position(q)
    ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="0.75", label="sampled configurations (not certified)")
    shown = set()
    # classified: a boundary piece solid, an interior one faint and dashed, an undecided one hatched
    style = {None: {"alpha": 0.6}, "boundary": {"alpha": 0.7},
             "interior": {"alpha": 0.8, "ls": ":", "fill": False, "lw": 0.8},
             "undecided": {"alpha": 0.4, "hatch": "xxx"}}
    for b in ws.images:
        s = ws.sets[b.set]
        key, c = _legend(s)
        st = {"lw": 0.4, **style[b.label]}
        ax.add_patch(plt.Rectangle(b.image_lo, *(b.image_hi - b.image_lo), fc=c, ec=c,
                                   label=None if key in shown else key, **st))
        shown.add(key)
    extra = []
    if ws.classified:
        from matplotlib.patches import Patch

        for lab, text in (("boundary", "boundary (proved within delta)"), ("interior", "interior (reached both sides)"),
                          ("undecided", "undecided")):
            if any(b.label == lab for b in ws.images):
                extra.append(Patch(fc="0.3", ec="0.3", label=text, **{"lw": 0.4, **style[lab]}))
    blo, bhi = bounding_box(arm)
    pad = 0.05 * float(np.max(bhi - blo))
    ax.set_xlim(blo[0] - pad, bhi[0] + pad)
    ax.set_ylim(blo[1] - pad, bhi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(handles=ax.get_legend_handles_labels()[0] + extra, loc="best", fontsize=7)
    if ws.classified:
        c = ws.stats["classification"]
        what = (f"{c['boundary']} boundary, {c['interior']} interior, {c['undecided']} undecided "
                f"(probes at delta = {c['delta']:.2g})")
    else:
        what = "holding the boundary (and the interior critical curves)"
    ax.set_title(f"{arm.name}: workspace of {arm.link} ({arm.offset[0]:g}, {arm.offset[1]:g})\n"
                 f"{len(ws.images)} interval boxes{':' if ws.classified else ''} {what}", fontsize=9)
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    save_figure(fig, file)
