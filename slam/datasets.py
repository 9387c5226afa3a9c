"""Pose graphs as SLAM scenarios: 2-D g2o, TORO and GTSAM's text formats.

``cuik slam FILE`` reads a pose graph directly, whatever its extension: a file
whose first line starts with one of the tags below (and has no ``=``) is a pose
graph (:func:`is_pose_graph`), anything else a TOML scenario. The lines read:

==============================================  =============================================
line                                            meaning
==============================================  =============================================
``VERTEX_SE2 id x y θ`` (also ``VERTEX2``,       a pose (its values are an initial guess,
``VERTEX``)                                     not a measurement: only the id is used)
``VERTEX_XY id x y``                            a point landmark (g2o: ids shared with poses)
``EDGE_SE2 i j x y θ I11 I12 I13 I22 I23 I33``  pose ``j`` measured in the frame of pose
                                                ``i``; g2o's information matrix, upper triangle
``EDGE2 i j x y θ Ixx Ixy Iyy Iθθ Ixθ Iyθ``      the same, TORO's order of the information
                                                matrix (a diagonal one in g2o's order,
                                                ``a 0 0 b 0 c``, is read as GTSAM reads it)
``EDGE2 i k j amb n x y θ …`` (City10000)        pose ``j`` in the frame of ``i``, ``n``
                                                hypotheses: the first one is the
                                                measurement, the others the odometry's
                                                :attr:`~slam.scenario.Step.hypotheses`
                                                (a closure keeps its first); no noise
                                                in the file: σ = (1/30, 1/30, 1/100), as
                                                GTSAM's City10000 examples
``ODOMETRY i j x y θ C…`` (also ``EDGE``)        as ``EDGE_SE2``, with a covariance matrix
                                                (GTSAM's own format, as its ``load2D``
                                                reads it)
``EDGE_SE2_XY i j x y I11 I12 I22``             pose ``i`` sees point ``j`` at ``(x, y)``
``LANDMARK2 i j x y I11 I12 I22``               the same (landmark ids of their own)
``LANDMARK i j x y C11 C12 C22``                the same, with a covariance matrix (GTSAM)
``BR i j bearing range σ_bearing σ_range``       pose ``i`` sees landmark ``j`` (GTSAM)
``EQUIV i j``, ``FIX i``                        no measurement: skipped
==============================================  =============================================

Blank lines and ``#`` comments are skipped; a 3-D line (``VERTEX_SE3:QUAT``,
``EDGE3``…), an unknown tag or a malformed line is a :class:`ModelError` naming
the file and the line.

Bounds. An edge's noise becomes a box of ``±k·σ`` per component, ``σ_i`` the
square root of the diagonal of the covariance (the inverse of the information
matrix): the guarantee of the boxes holds for the data whose errors lie inside
those bounds (k = 3 by default: ``--sigma K``). Correlations between
components are not used (the box holds the ellipsoid of ``k·σ``).

Order. Poses are ordered by id; step ``k`` is the k-th pose. An edge belongs to
the step of its later pose: the edge ``k-1 -> k`` is that step's odometry, any
other one is a closure (:class:`~slam.scenario.Closure`), in the file's
direction, so edges may come in any order. A step without odometry hangs its
pose from its first closure; a pose without an edge to an earlier pose is an
error (an online run hangs every new pose from an earlier one). Landmark
observations belong to the step of the pose that makes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cuik.app.models import read_model_text
from cuik.core.errors import ModelError

from .scenario import Closure, Observation, Scenario, Step, check_landmark_kinds, read_scenario

#: standard deviations of every City10000 edge (the file has none): GTSAM's
#: ``kPoseNoiseModel`` of its City10000 examples
CITY10000_SIGMAS = (1.0 / 30.0, 1.0 / 30.0, 1.0 / 100.0)
#: the default k of the bounds ``±k·σ``
DEFAULT_SIGMA = 3.0

POSE_VERTEX = {"VERTEX_SE2", "VERTEX2", "VERTEX"}
POINT_VERTEX = {"VERTEX_XY"}
#: pose-pose edges: tag -> (layout of the six noise numbers, information or covariance)
POSE_EDGE = {"EDGE_SE2": ("g2o", "information"), "EDGE2": ("toro", "information"),
             "ODOMETRY": ("auto", "covariance"), "EDGE": ("auto", "covariance")}
#: point observations: tag -> (information or covariance, landmarks share the poses' ids)
POINT_EDGE = {"EDGE_SE2_XY": ("information", True), "LANDMARK2": ("information", False),
              "LANDMARK": ("covariance", False)}
SKIPPED = {"EQUIV", "FIX"}
TAGS = POSE_VERTEX | POINT_VERTEX | set(POSE_EDGE) | set(POINT_EDGE) | SKIPPED | {"BR"}
THREE_D = ("VERTEX_SE3", "EDGE_SE3", "VERTEX3", "EDGE3", "VERTEX_TRACKXYZ", "EDGE_SE3_TRACKXYZ")


@dataclass
class PoseEdge:
    """A pose-pose edge of the file: pose ``b`` measured in the frame of pose ``a``."""

    a: int
    b: int
    value: tuple[float, float, float]
    sigma: tuple[float, float, float]
    line: int
    hypotheses: tuple = ()      # City10000: the other hypotheses of the measurement


@dataclass
class Sighting:
    """A landmark observation of the file: pose ``pose`` sees ``landmark``."""

    pose: int
    landmark: str
    kind: str
    value: tuple[float, float]
    sigma: tuple[float, float]
    line: int


def _first_line(path: Path) -> str | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            # a bounded look: /dev/zero or a binary file has no line end
            for line in f.read(1 << 16).splitlines():
                text = line.split("#", 1)[0].strip()
                if text:
                    return text
    except OSError:
        return None
    return None


def is_pose_graph(path: str | Path) -> bool:
    """True when the file reads as a pose graph (its first line starts with a tag).

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "g.txt")
    ...     _ = open(p, "w").write("VERTEX_SE2 0 0 0 0\\n")
    ...     is_pose_graph(p)
    True
    """
    text = _first_line(Path(path))
    if text is None or "=" in text or text.startswith("["):
        return False
    tag = text.split()[0]
    return tag in TAGS or tag.startswith(THREE_D) or (tag.isupper() and tag.replace("_", "").replace(":", "")
                                                       .isalnum())


class _Reader:
    def __init__(self, path: Path):
        self.path = path
        self.layout2: str | None = None   # "toro" or "city" for EDGE2 lines, from the first one

    def fail(self, line: int, message: str):
        raise ModelError(message, file=str(self.path), field=f"line {line}")

    def number(self, tok: str, line: int, what: str) -> float:
        try:
            v = float(tok)
        except ValueError:
            self.fail(line, f"{what}: expected a number, got {tok!r}")
        if not math.isfinite(v):
            self.fail(line, f"{what}: expected a finite number, got {tok!r}")
        return v

    def ident(self, tok: str, line: int, what: str = "id") -> int:
        try:
            v = int(tok)
        except ValueError:
            self.fail(line, f"{what}: expected a non-negative integer, got {tok!r}")
        if v < 0:
            self.fail(line, f"{what}: expected a non-negative integer, got {tok!r}")
        return v

    def count(self, tag: str, args: list[str], n: int, line: int, form: str) -> None:
        if len(args) != n:
            self.fail(line, f"{tag} takes {n} values ({form}), got {len(args)}")

    def sigmas(self, m: np.ndarray, kind: str, line: int) -> tuple:
        """Standard deviations from an information or covariance matrix (positive definite)."""
        try:
            np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            self.fail(line, f"the {kind} matrix is not positive definite")
        cov = np.linalg.inv(m) if kind == "information" else m
        return tuple(float(math.sqrt(c)) for c in np.diag(cov))


def _matrix3(v: list[float], layout: str) -> np.ndarray:
    """The symmetric 3×3 matrix of six numbers: g2o's upper triangle or TORO's order."""
    if layout == "toro":       # xx xy yy θθ xθ yθ
        return np.array([[v[0], v[1], v[4]], [v[1], v[2], v[5]], [v[4], v[5], v[3]]])
    return np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])


def _auto_layout(v: list[float], default: str) -> str:
    """GTSAM's guess of the layout of six noise numbers (``load2D``, NoiseFormatAUTO)."""
    if v[0] != 0 and v[1] == 0 and v[2] != 0 and v[3] != 0 and v[4] == 0 and v[5] == 0:
        return "toro"
    if v[0] != 0 and v[1] == 0 and v[2] == 0 and v[3] != 0 and v[4] == 0 and v[5] != 0:
        return "g2o"
    return default


def parse_lines(path: str | Path) -> tuple[list[int], list[PoseEdge], list[Sighting]]:
    """The poses (ids, sorted), pose-pose edges and landmark sightings of a file,
    with their standard deviations (see the module docstring).

    Raises
    ------
    ModelError
        For a file that cannot be read, or the first malformed line (``field``
        is ``"line N"``).
    """
    path = Path(path)
    r = _Reader(path)
    try:
        text = read_model_text(path)
    except ModelError as exc:
        if "is a directory" in exc.message:
            raise ModelError("is a directory, not a pose graph", file=str(path)) from None
        raise
    poses: set[int] = set()
    points: dict[int, int] = {}        # g2o point ids -> the line that made them points
    pose_line: dict[int, int] = {}     # id -> the first line that made it a pose
    edges: list[PoseEdge] = []
    sightings: list[Sighting] = []

    def as_pose(i: int, line: int):
        if i in points:
            r.fail(line, f"id {i} is a point landmark (line {points[i]}), not a pose")
        poses.add(i)
        pose_line.setdefault(i, line)

    def as_point(i: int, line: int):
        if i in pose_line:
            r.fail(line, f"id {i} is a pose (line {pose_line[i]}), not a point landmark")
        points.setdefault(i, line)

    for n, raw in enumerate(text.splitlines(), start=1):
        toks = raw.split("#", 1)[0].split()
        if not toks:
            continue
        tag, args = toks[0], toks[1:]
        if tag in SKIPPED:
            continue
        if tag.startswith(THREE_D):
            r.fail(n, f"{tag} is 3-D: only planar (SE(2)) pose graphs are read")
        if tag in POSE_VERTEX:
            r.count(tag, args, 4, n, "id x y theta")
            i = r.ident(args[0], n)
            [r.number(a, n, "value") for a in args[1:]]
            as_pose(i, n)
        elif tag in POINT_VERTEX:
            r.count(tag, args, 3, n, "id x y")
            i = r.ident(args[0], n)
            [r.number(a, n, "value") for a in args[1:]]
            as_point(i, n)
        elif tag == "EDGE2" and _city_layout(r, args):
            a, b = r.ident(args[0], n), r.ident(args[2], n)
            k = r.ident(args[4], n, "number of hypotheses")
            if k < 1 or len(args) != 5 + 3 * k:
                r.fail(n, f"EDGE2 (City10000) takes 5 + 3·n values (i k j ambiguous n, then n hypotheses "
                          f"x y theta), got {len(args)}")
            values = [tuple(r.number(x, n, "measurement") for x in args[5 + 3 * h:8 + 3 * h]) for h in range(k)]
            as_pose(a, n)
            as_pose(b, n)
            edges.append(PoseEdge(a, b, values[0], CITY10000_SIGMAS, n, tuple(values[1:])))
        elif tag in POSE_EDGE:
            layout, meaning = POSE_EDGE[tag]
            r.count(tag, args, 11, n, "i j x y theta and six noise numbers")
            a, b = r.ident(args[0], n), r.ident(args[1], n)
            value = tuple(r.number(x, n, "measurement") for x in args[2:5])
            v = [r.number(x, n, "noise") for x in args[5:]]
            if layout != "g2o":
                layout = _auto_layout(v, "toro" if layout == "toro" else "g2o")
            if a == b:
                r.fail(n, f"an edge from pose {a} to itself")
            as_pose(a, n)
            as_pose(b, n)
            edges.append(PoseEdge(a, b, value, r.sigmas(_matrix3(v, layout), meaning, n), n))
        elif tag in POINT_EDGE:
            meaning, shared = POINT_EDGE[tag]
            r.count(tag, args, 7, n, "pose landmark x y and three noise numbers")
            a, j = r.ident(args[0], n), r.ident(args[1], n, "landmark id")
            value = tuple(r.number(x, n, "measurement") for x in args[2:4])
            v = [r.number(x, n, "noise") for x in args[4:]]
            m = np.array([[v[0], v[1]], [v[1], v[2]]])
            as_pose(a, n)
            if shared:
                as_point(j, n)
            sightings.append(Sighting(a, str(j) if shared else f"L{j}", "point", value,
                                      r.sigmas(m, meaning, n), n))
        elif tag == "BR":
            r.count(tag, args, 6, n, "pose landmark bearing range sigma_bearing sigma_range")
            a, j = r.ident(args[0], n), r.ident(args[1], n, "landmark id")
            b, rng, sb, sr = (r.number(x, n, "value") for x in args[2:])
            if rng < 0:
                r.fail(n, f"a range is >= 0, got {rng}")
            if sb < 0 or sr < 0:
                r.fail(n, "a standard deviation is >= 0")
            as_pose(a, n)
            sightings.append(Sighting(a, f"L{j}", "bearing_range", (b, rng), (sb, sr), n))
        else:
            r.fail(n, f"unknown line type {tag!r} (read: {', '.join(sorted(TAGS))})")
    if not poses:
        raise ModelError("no pose in the file", file=str(path))
    return sorted(poses), edges, sightings


def _city_layout(r: _Reader, args: list[str]) -> bool:
    """True for the EDGE2 lines of City10000 (``i k j ambiguous n x y θ …``), decided on
    the first EDGE2 line of the file; TORO's EDGE2 has 11 values."""
    if r.layout2 is None:
        def is_int(t):
            return t.lstrip("-").isdigit()
        city = (len(args) >= 8 and len(args) != 11 and all(is_int(args[i]) for i in (0, 1, 2, 3, 4))
                and int(args[4]) >= 1 and len(args) == 5 + 3 * int(args[4]))
        r.layout2 = "city" if city else "toro"
    return r.layout2 == "city"


def read_pose_graph(path: str | Path, *, sigma: float = DEFAULT_SIGMA,
                    max_poses: int | None = None) -> Scenario:
    """A pose graph as a :class:`~slam.scenario.Scenario` (see the module docstring).

    Parameters
    ----------
    path : str or Path
        A g2o, TORO or GTSAM text file.
    sigma : float
        The bounds are ``±sigma·σ`` per component (> 0).
    max_poses : int, optional
        Read the first ``max_poses`` poses (by id) only, and the edges and
        observations among them.

    Returns
    -------
    Scenario
        Its ``pose_ids`` are the file's ids; a landmark is named by its id
        (g2o's ``VERTEX_XY``) or ``L`` and its id (``BR``, ``LANDMARK``,
        ``LANDMARK2``: GTSAM's ``L(j)``).

    Raises
    ------
    ModelError
        On a malformed line (naming it), a pose without an edge to an earlier
        one, or a ``sigma`` that is not positive.

    Examples
    --------
    >>> import tempfile, os
    >>> text = ("VERTEX_SE2 0 0 0 0\\nVERTEX_SE2 1 1 0 0\\nVERTEX_SE2 2 2 0 0\\n"
    ...         "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\\nEDGE_SE2 1 2 1 0 0 100 0 0 100 0 400\\n"
    ...         "EDGE_SE2 2 0 -2 0 0 100 0 0 100 0 400\\n")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "tiny.g2o")
    ...     _ = open(p, "w").write(text)
    ...     sc = read_pose_graph(p)
    >>> len(sc.steps), sc.steps[1].odometry, [round(e, 6) for e in sc.steps[1].odometry_noise]
    (3, (1.0, 0.0, 0.0), [0.3, 0.3, 0.15])
    >>> c = sc.steps[2].closures[0]
    >>> c.other, c.outgoing, c.pose
    (1, True, (-2.0, 0.0, 0.0))
    """
    path = Path(path)
    if not (isinstance(sigma, (int, float)) and math.isfinite(sigma) and sigma > 0):
        raise ModelError(f"the number of standard deviations must be positive, got {sigma!r}", file=str(path))
    ids, edges, sightings = parse_lines(path)
    if max_poses is not None:
        ids = ids[:max_poses]
    rank = {i: k for k, i in enumerate(ids, start=1)}
    steps = [Step(None, None) for _ in ids]
    for e in edges:
        if e.a not in rank or e.b not in rank:
            continue
        ra, rb = rank[e.a], rank[e.b]
        later = max(ra, rb)
        bound = tuple(sigma * s for s in e.sigma)
        st = steps[later - 1]
        if ra == later - 1 and rb == later and st.odometry is None:
            st.odometry, st.odometry_noise = e.value, bound
            st.hypotheses = list(e.hypotheses)
        else:
            st.closures.append(Closure(min(ra, rb), e.value, bound, outgoing=ra == later))
    for s in sightings:
        if s.pose in rank:
            steps[rank[s.pose] - 1].observations.append(
                Observation(s.landmark, s.value, tuple(sigma * x for x in s.sigma), s.kind))
    for k, st in enumerate(steps[1:], start=2):
        if st.odometry is None and not st.closures:
            raise ModelError(f"pose {ids[k - 1]} has no edge to an earlier pose (an online run hangs every "
                             f"new pose from an earlier one)", file=str(path), field=f"pose {ids[k - 1]}")

    def fail(k, j, message):
        line = next(s.line for s in sightings if s.pose == ids[k] and s.landmark == steps[k].observations[j].landmark)
        raise ModelError(message.replace(" here", f" at step {k + 1}"), file=str(path), field=f"line {line}")
    check_landmark_kinds(steps, fail)
    first = next((st.odometry_noise for st in steps if st.odometry_noise is not None), None)
    odo = first or next((c.noise for st in steps for c in st.closures), None) or (0.0, 0.0, 0.0)
    obs = next((o.noise for st in steps for o in st.observations), (0.0, 0.0))
    return Scenario(path.stem, tuple(odo), (obs[0], obs[1], 0.0), steps, None, None,
                    pose_ids=[str(i) for i in ids])


def read_any(path: str | Path, *, sigma: float | None = None, max_poses: int | None = None) -> Scenario:
    """A TOML scenario or a pose graph (:func:`is_pose_graph`), read by its content.

    ``sigma`` and ``max_poses`` apply to pose graphs (``sigma=None``: the
    default k); a scenario is read whole (its steps are cut by the caller).
    """
    if is_pose_graph(path):
        return read_pose_graph(path, sigma=DEFAULT_SIGMA if sigma is None else sigma, max_poses=max_poses)
    return read_scenario(path)
