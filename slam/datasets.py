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
``EDGE3``…), an unknown tag, a malformed line or a vertex id declared twice is a
:class:`ModelError` naming the file and the line; so is a binary file
(:func:`not_binary`), text that is not UTF-8 and a line longer than
:data:`MAX_LINE`.

Reading. The file is read as a stream, a chunk at a time (its size is not
bounded, nor the memory by it), and stops at a deadline (:class:`ReadStopped`).
With ``max_poses`` (``--steps K``) every line is still looked at, since an edge
between two of the first K poses may come anywhere in the file, but a line
about a later pose costs its tag, its number of values and its ids only: its
numbers are not read, and its noise matrix not inverted (a 50 MB g2o file: about
2 s with ``--steps 10``, where every number was read in 20 s).

Bounds. An edge's noise becomes a box of ``±k·σ`` per component, ``σ_i`` the
square root of the diagonal of the covariance (the inverse of the information
matrix): the guarantee of the boxes holds for the data whose errors lie inside
those bounds (k = 3 by default: ``--sigma K``). Correlations between
components are not used (the box holds the ellipsoid of ``k·σ``).

Rounding. The matrices are read as the exact rationals of their decimals
(:func:`exact_decimal`); their positive definiteness and the covariance's
diagonal are computed exactly (:func:`variances`), and each bound ``k·σ_i``
rounded up (:func:`bound_above`). A measurement is the float nearest its
decimal; the session's link box encloses that conversion
(:func:`slam.online.measurement_interval`), so the boxes hold the decimals'
own values.

Order. Poses are ordered by id; step ``k`` is the k-th pose. An edge belongs to
the step of its later pose: the edge ``k-1 -> k`` is that step's odometry, any
other one is a closure (:class:`~slam.scenario.Closure`), in the file's
direction, so edges may come in any order. A step without odometry hangs its
pose from its first closure; a pose without an edge to an earlier pose is an
error (an online run hangs every new pose from an earlier one). Landmark
observations belong to the step of the pose that makes them.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from cuik.core.errors import ModelError

from .scenario import Closure, Observation, Scenario, Step, check_landmark_kinds, read_scenario

#: standard deviations of every City10000 edge (the file has none): GTSAM's
#: ``kPoseNoiseModel`` of its City10000 examples
CITY10000_SIGMAS = (1.0 / 30.0, 1.0 / 30.0, 1.0 / 100.0)
#: their variances, exactly (1/30 m, 1/100 rad)
CITY10000_VARIANCES = (Fraction(1, 900), Fraction(1, 900), Fraction(1, 10000))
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
    """A pose-pose edge of the file: pose ``b`` measured in the frame of pose ``a``.

    ``variance`` is the exact diagonal of the covariance (rationals of the file's
    decimals), from which :func:`read_pose_graph` makes the bounds ``±k·σ``;
    ``value`` the measurement, each float the nearest to the file's decimal.
    """

    a: int
    b: int
    value: tuple[float, float, float]
    variance: tuple[Fraction, Fraction, Fraction]
    line: int
    hypotheses: tuple = ()      # City10000: the other hypotheses of the measurement


@dataclass
class Sighting:
    """A landmark observation of the file: pose ``pose`` sees ``landmark``
    (``variance`` as :class:`PoseEdge`'s)."""

    pose: int
    landmark: str
    kind: str
    value: tuple[float, float]
    variance: tuple[Fraction, Fraction]
    line: int


class ReadStopped(Exception):
    """The deadline came while a pose graph was read: nothing of it is used.

    Attributes
    ----------
    path : Path
        The file.
    line : int
        The lines read by then.
    """

    def __init__(self, path: Path, line: int):
        super().__init__(f"{path}: stopped at line {line}")
        self.path, self.line = path, line


#: the head of a file looked at to tell a binary file from text
HEAD_BYTES = 4096
#: the longest line read: a text file without line ends is not a pose graph
MAX_LINE = 1 << 16
#: bytes read at a time (some 10,000 lines; the deadline is looked at between two)
CHUNK_BYTES = 1 << 20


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


def is_binary(path: str | Path) -> bool:
    """True when the head of the file is binary: a NUL byte, or more than a tenth
    control characters other than whitespace (False for a file that cannot be read).

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "g.g2o")
    ...     _ = open(p, "wb").write(bytes(range(256)))
    ...     is_binary(p)
    True
    """
    try:
        with open(path, "rb") as f:
            head = f.read(HEAD_BYTES)
    except OSError:
        return False
    control = sum(1 for b in head if b < 32 and b not in (9, 10, 12, 13))
    return b"\x00" in head or control > len(head) / 10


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


def exact_decimal(text: str) -> Fraction:
    """The exact rational of a number of the file (a decimal as Python's ``float``
    reads it, underscores and all).

    Examples
    --------
    >>> exact_decimal("0.1"), exact_decimal("4e-06"), exact_decimal("-1_0")
    (Fraction(1, 10), Fraction(1, 250000), Fraction(-10, 1))
    """
    return Fraction(text.replace("_", ""))


def variances(m: list[list[Fraction]], meaning: str) -> tuple[Fraction, ...] | None:
    """The diagonal of the covariance of a symmetric 2×2 or 3×3 ``m``, an
    ``"information"`` or a ``"covariance"`` matrix, exactly; None when ``m`` is
    not positive definite.

    Exact rational arithmetic: positive definiteness is Sylvester's criterion
    (every leading minor > 0), and the inverse's diagonal the cofactors over the
    determinant, so neither a near-singular matrix nor rounding can make a
    variance smaller than the file's numbers give.

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> variances([[F(2), F(1), F(0)], [F(1), F(2), F(0)], [F(0), F(0), F(1)]], "information")
    (Fraction(2, 3), Fraction(2, 3), Fraction(1, 1))
    >>> variances([[F(1), F(2)], [F(2), F(1)]], "covariance") is None
    True
    """
    if len(m) == 2:
        (a, b), (_, d) = m
        det = a * d - b * b
        if not (a > 0 and det > 0):
            return None
        return (a, d) if meaning == "covariance" else (d / det, a / det)
    (a, b, c), (_, d, e), (_, _, f) = m
    minor = a * d - b * b
    cof = (d * f - e * e, a * f - c * c, minor)
    det = a * cof[0] - b * (b * f - e * c) + c * (b * e - d * c)
    if not (a > 0 and minor > 0 and det > 0):
        return None
    return (a, d, f) if meaning == "covariance" else tuple(x / det for x in cof)


def bound_above(variance: Fraction, k: float) -> float:
    """A float at least ``k·√variance`` (exactly: the nearest float above, or one ulp
    more), ``inf`` when that is beyond the floats.

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> bound_above(F(1, 100), 3.0) >= 0.3, bound_above(F(1), 3.0), bound_above(F(0), 3.0)
    (True, 3.0, 0.0)
    """
    if variance <= 0:
        return 0.0
    try:
        u = k * math.sqrt(variance)     # within a few ulps of the exact root
    except OverflowError:
        return math.inf
    if not math.isfinite(u):
        return math.inf
    target = Fraction(k) ** 2 * variance
    for _ in range(64):
        if Fraction(u) ** 2 >= target:
            return u
        u = math.nextafter(u, math.inf)
    return math.inf     # not reached: u started a few ulps from the root


class LineReader:
    """The checks of one line of a text pose graph (2-D and 3-D): every failure is a
    one-line :class:`ModelError` naming the file and the line."""

    def __init__(self, path: Path):
        self.path = path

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


class _Reader(LineReader):
    def __init__(self, path: Path):
        super().__init__(path)
        self.layout2: str | None = None   # "toro" or "city" for EDGE2 lines, from the first one
        #: noise numbers -> their variances: a file's edges mostly share one matrix, and
        #: the exact arithmetic costs some 50 µs a matrix
        self.cache: dict[tuple, tuple] = {}

    def count(self, tag: str, args: list[str], n: int, line: int, form: str) -> None:
        if len(args) != n:
            self.fail(line, f"{tag} takes {n} values ({form}), got {len(args)}")

    def noise(self, toks: list[str], layout: str, meaning: str, line: int) -> tuple:
        """The exact variances of the noise numbers ``toks`` (six, or three for a point)."""
        key = (tuple(toks), layout, meaning)
        hit = self.cache.get(key)
        if hit is None:
            v = _numbers(self, toks, line, "noise")
            if layout in ("toro", "auto"):
                layout = _auto_layout(v, "toro" if layout == "toro" else "g2o")
            q = [exact_decimal(t) for t in toks]
            m = [[q[0], q[1]], [q[1], q[2]]] if len(q) == 3 else _matrix3(q, layout)
            hit = variances(m, meaning) or f"the {meaning} matrix is not positive definite"
            if len(self.cache) > 1 << 16:
                self.cache.clear()
            self.cache[key] = hit
        if isinstance(hit, str):
            self.fail(line, hit)
        return hit


def _numbers(r: _Reader, toks: list[str], line: int, what: str) -> tuple[float, ...]:
    """The finite numbers ``toks`` of a line (every number of the file is read here),
    the first that is not one named (:meth:`_Reader.number`)."""
    try:
        v = tuple(map(float, toks))
    except ValueError:
        v = None
    if v is None or not all(map(math.isfinite, v)):
        return tuple(r.number(t, line, what) for t in toks)     # raises, naming the token
    return v


def _matrix3(v: list, layout: str) -> list[list]:
    """The symmetric 3×3 matrix of six numbers: g2o's upper triangle or TORO's order."""
    if layout == "toro":       # xx xy yy θθ xθ yθ
        return [[v[0], v[1], v[4]], [v[1], v[2], v[5]], [v[4], v[5], v[3]]]
    return [[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]]


def _auto_layout(v: list[float], default: str) -> str:
    """GTSAM's guess of the layout of six noise numbers (``load2D``, NoiseFormatAUTO)."""
    if v[0] != 0 and v[1] == 0 and v[2] != 0 and v[3] != 0 and v[4] == 0 and v[5] == 0:
        return "toro"
    if v[0] != 0 and v[1] == 0 and v[2] == 0 and v[3] != 0 and v[4] == 0 and v[5] != 0:
        return "g2o"
    return default


def _batches(path: Path, deadline: float | None):
    """``(number of the first line, lines)``: the file read as a stream, a chunk of
    :data:`CHUNK_BYTES` at a time (a bounded memory whatever its size), with the
    deadline looked at before each chunk (a few ms of work)."""
    try:
        f = open(path, "rb")
    except FileNotFoundError:
        raise ModelError("no such file", file=str(path)) from None
    except IsADirectoryError:
        raise ModelError("is a directory, not a pose graph", file=str(path)) from None
    except OSError as exc:
        raise ModelError(f"cannot read: {exc.strerror or exc}", file=str(path)) from None
    n, rest = 0, b""
    with f:
        while True:
            if deadline is not None and time.perf_counter() > deadline:
                raise ReadStopped(path, n)
            try:
                chunk = f.read(CHUNK_BYTES)
            except OSError as exc:
                raise ModelError(f"cannot read: {exc.strerror or exc}", file=str(path)) from None
            data = rest + chunk
            if chunk:
                cut = data.rfind(b"\n") + 1     # whole lines only: a character is never cut
                if cut == 0:
                    if len(data) > MAX_LINE:
                        raise ModelError(f"a line longer than {MAX_LINE} bytes: not a pose graph",
                                         file=str(path), field=f"line {n + 1}")
                    rest = data
                    continue
                part, rest = data[:cut], data[cut:]
            else:
                part, rest = data, b""
            try:
                text = part.decode("utf-8")
            except UnicodeDecodeError as exc:
                line = n + part.count(b"\n", 0, exc.start) + 1
                raise ModelError("not UTF-8 text: not a pose graph", file=str(path), field=f"line {line}") from None
            lines = text.splitlines()
            yield n + 1, lines
            n += len(lines)
            if not chunk:
                return


def parse_lines(path: str | Path, *, max_poses: int | None = None, deadline: float | None = None,
                ) -> tuple[list[int], list[PoseEdge], list[Sighting]]:
    """The poses (ids, sorted), pose-pose edges and landmark sightings of a file,
    with their exact variances (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file, read as a stream.
    max_poses : int, optional
        Only the poses of the ``max_poses`` smallest ids are wanted: a line that
        concerns another pose is checked (its tag, its number of values, its ids)
        but its numbers are not read.
    deadline : float, optional
        A :func:`time.perf_counter` time: past it, :class:`ReadStopped`.

    Raises
    ------
    ModelError
        For a file that cannot be read, or the first malformed line (``field``
        is ``"line N"``).
    ReadStopped
        When the deadline came first.
    """
    path = Path(path)
    r = _Reader(path)
    poses: set[int] = set()
    points: dict[int, int] = {}        # g2o point ids -> the line that made them points
    pose_line: dict[int, int] = {}     # id -> the first line that made it a pose
    vertex_line: dict[int, int] = {}   # id -> its VERTEX line
    edges: list[PoseEdge] = []
    sightings: list[Sighting] = []
    # the max_poses smallest pose ids seen so far (a max-heap, negated): a line with a pose
    # above the largest of them cannot concern the poses wanted, now or after any later line
    smallest: list[int] = []
    limit = math.inf

    def as_pose(i: int, line: int):
        nonlocal limit
        if i in points:
            r.fail(line, f"id {i} is a point landmark (line {points[i]}), not a pose")
        if i in poses:
            return
        poses.add(i)
        pose_line[i] = line
        if max_poses is not None and i < limit:
            if len(smallest) < max_poses:
                heapq.heappush(smallest, -i)
            else:
                heapq.heapreplace(smallest, -i)
            if len(smallest) == max_poses:
                limit = -smallest[0]

    def as_point(i: int, line: int):
        if i in pose_line:
            r.fail(line, f"id {i} is a pose (line {pose_line[i]}), not a point landmark")
        points.setdefault(i, line)

    def vertex(tag: str, i: int, line: int):
        if i in vertex_line:
            r.fail(line, f"{tag} {i}: the id is declared twice (first on line {vertex_line[i]})")
        vertex_line[i] = line

    def values(toks, n):
        return _numbers(r, toks, n, "measurement")

    for first, lines in _batches(path, deadline):
        for n, raw in enumerate(lines, first):
            toks = (raw.split("#", 1)[0] if "#" in raw else raw).split()
            if not toks:
                continue
            tag, args = toks[0], toks[1:]
            if tag in POSE_EDGE and not (tag == "EDGE2" and _city_layout(r, args)):
                layout, meaning = POSE_EDGE[tag]
                if len(args) != 11:
                    r.count(tag, args, 11, n, "i j x y theta and six noise numbers")
                try:            # the common line, most often about later poses: kept cheap
                    a, b = int(args[0]), int(args[1])
                except ValueError:
                    a, b = r.ident(args[0], n), r.ident(args[1], n)
                if a < 0 or b < 0:
                    r.ident(args[0], n), r.ident(args[1], n)
                if a == b:
                    r.fail(n, f"an edge from pose {a} to itself")
                if a not in poses:
                    as_pose(a, n)
                if b not in poses:
                    as_pose(b, n)
                if a <= limit and b <= limit:
                    value = values(args[2:5], n)
                    edges.append(PoseEdge(a, b, value, r.noise(args[5:], layout, meaning, n), n))
            elif tag in SKIPPED:
                continue
            elif tag in POSE_VERTEX:
                r.count(tag, args, 4, n, "id x y theta")
                i = r.ident(args[0], n)
                vertex(tag, i, n)
                as_pose(i, n)
                if i <= limit:
                    _numbers(r, args[1:], n, "value")
            elif tag in POINT_VERTEX:
                r.count(tag, args, 3, n, "id x y")
                i = r.ident(args[0], n)
                vertex(tag, i, n)
                as_point(i, n)
                _numbers(r, args[1:], n, "value")
            elif tag == "EDGE2":        # City10000's (decided on the first EDGE2 line)
                a, b = r.ident(args[0], n), r.ident(args[2], n)
                k = r.ident(args[4], n, "number of hypotheses")
                if k < 1 or len(args) != 5 + 3 * k:
                    r.fail(n, f"EDGE2 (City10000) takes 5 + 3·n values (i k j ambiguous n, then n hypotheses "
                              f"x y theta), got {len(args)}")
                as_pose(a, n)
                as_pose(b, n)
                if a <= limit and b <= limit:
                    hyps = [values(args[5 + 3 * h:8 + 3 * h], n) for h in range(k)]
                    edges.append(PoseEdge(a, b, hyps[0], CITY10000_VARIANCES, n, tuple(hyps[1:])))
            elif tag in POINT_EDGE:
                meaning, shared = POINT_EDGE[tag]
                r.count(tag, args, 7, n, "pose landmark x y and three noise numbers")
                a, j = r.ident(args[0], n), r.ident(args[1], n, "landmark id")
                as_pose(a, n)
                if shared:
                    as_point(j, n)
                if a <= limit:
                    value = values(args[2:4], n)
                    sightings.append(Sighting(a, str(j) if shared else f"L{j}", "point", value,
                                              r.noise(args[4:], "2x2", meaning, n), n))
            elif tag == "BR":
                r.count(tag, args, 6, n, "pose landmark bearing range sigma_bearing sigma_range")
                a, j = r.ident(args[0], n), r.ident(args[1], n, "landmark id")
                as_pose(a, n)
                if a <= limit:
                    b, rng, sb, sr = _numbers(r, args[2:], n, "value")
                    if rng < 0:
                        r.fail(n, f"a range is >= 0, got {rng}")
                    if sb < 0 or sr < 0:
                        r.fail(n, "a standard deviation is >= 0")
                    var = (exact_decimal(args[4]) ** 2, exact_decimal(args[5]) ** 2)
                    sightings.append(Sighting(a, f"L{j}", "bearing_range", (b, rng), var, n))
            elif tag.startswith(THREE_D):
                r.fail(n, f"{tag} is 3-D: only planar (SE(2)) pose graphs are read")
            else:
                r.fail(n, f"unknown line type {tag!r} (read: {', '.join(sorted(TAGS))})")
    if not poses:
        raise ModelError("no pose in the file", file=str(path))
    ids = sorted(-i for i in smallest) if max_poses is not None and len(smallest) == max_poses else sorted(poses)
    return ids, edges, sightings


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
                    max_poses: int | None = None, deadline: float | None = None) -> Scenario:
    """A pose graph as a :class:`~slam.scenario.Scenario` (see the module docstring).

    Parameters
    ----------
    path : str or Path
        A g2o, TORO or GTSAM text file.
    sigma : float
        The bounds are ``±sigma·σ`` per component (> 0).
    max_poses : int, optional
        Read the first ``max_poses`` poses (by id) only, and the edges and
        observations among them: the other lines are checked for their form,
        their numbers are not read (:func:`parse_lines`).
    deadline : float, optional
        A :func:`time.perf_counter` time: past it, :class:`ReadStopped`.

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
    ReadStopped
        When the deadline came before the file was read.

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
    ids, edges, sightings = parse_lines(path, max_poses=max_poses, deadline=deadline)
    if max_poses is not None:
        ids = ids[:max_poses]
    rank = {i: k for k, i in enumerate(ids, start=1)}
    steps = [Step(None, None) for _ in ids]
    # variances -> bounds: a file mostly has a few, each one tuple shared by its edges (the
    # reader's cache), so they are told apart by identity (hashing rationals costs µs)
    bounds: dict[int, tuple] = {}

    def bound(variance):
        hit = bounds.get(id(variance))
        if hit is None or hit[0] is not variance:
            hit = bounds[id(variance)] = (variance, tuple(bound_above(q, sigma) for q in variance))
        return hit[1]

    for e in edges:
        if e.a not in rank or e.b not in rank:
            continue
        ra, rb = rank[e.a], rank[e.b]
        later = max(ra, rb)
        bound_e = bound(e.variance)
        st = steps[later - 1]
        if ra == later - 1 and rb == later and st.odometry is None:
            st.odometry, st.odometry_noise = e.value, bound_e
            st.hypotheses = list(e.hypotheses)
            st.odometry_line = e.line
        else:
            st.closures.append(Closure(min(ra, rb), e.value, bound_e, outgoing=ra == later, line=e.line))
    for s in sightings:
        if s.pose in rank:
            steps[rank[s.pose] - 1].observations.append(Observation(s.landmark, s.value, bound(s.variance), s.kind,
                                                                        line=s.line))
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


def not_binary(path: str | Path) -> None:
    """Refuse a binary file (:func:`is_binary`) with the message of ``cuik slam``: what
    it reads instead.

    Raises
    ------
    ModelError
        When the file is binary.
    """
    if is_binary(path):
        raise ModelError("a binary file, not a pose graph or a scenario: cuik slam reads 2-D g2o, TORO or "
                         "GTSAM text files and TOML scenarios", file=str(path))


def _numeric_head(path: Path, lines: int = 8) -> list[list[float]] | None:
    """The first ``lines`` non-blank lines of a file as numbers, or None when one of
    them is not a line of numbers (or the file cannot be read)."""
    rows = []
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            for text in f.read(1 << 16).splitlines():
                toks = text.split()
                if not toks:
                    continue
                try:
                    rows.append([float(t) for t in toks])
                except ValueError:
                    return None
                if len(rows) == lines:
                    break
    except OSError:
        return None
    return rows or None


def not_another_format(path: str | Path) -> None:
    """Refuse, by name, a file of numbers in a format ``cuik slam`` does not read: a
    bundle-adjustment file (BAL, GTSAM's ``5pointExample``, ``dubrovnik``), the
    range-only data of GTSAM's Plaza examples (``Plaza*_TD.txt``: time, sensor,
    beacon, range; ``Plaza*_DR.txt``: its dead reckoning) and a ground-truth
    trajectory (``x y θ`` per line, ``ISAM2_GT_city10000.txt``). Without this the
    file would be read as TOML and refused as a TOML syntax error.

    Raises
    ------
    ModelError
        Naming the file, its first line and the format.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "gt.txt")
    ...     _ = open(p, "w").write("0 0 0\\n1 0 0.01\\n2 0.1 0.02\\n")
    ...     try:
    ...         not_another_format(p)
    ...     except ModelError as exc:
    ...         print(exc.message.split(":")[0])
    a ground-truth file (x y theta per line, no measurement), not a pose graph
    """
    path = Path(path)
    rows = _numeric_head(path)
    if rows is None:
        return
    reads = "cuik slam reads 2-D g2o, TORO or GTSAM pose graphs and TOML scenarios"
    first = rows[0]

    def integral(v):
        return v == int(v) and v >= 0

    if len(first) == 3 and all(integral(v) for v in first) and len(rows) > 1 and len(rows[1]) == 4:
        what = "a bundle-adjustment file (BAL: cameras, points, observations), not a pose graph"
    elif all(len(r) == 4 for r in rows) and all(integral(r[1]) and integral(r[2]) for r in rows):
        what = ("range-only observations are not supported (time, sensor, beacon, range per line: "
                "GTSAM's Plaza data)")
    elif all(len(r) == 3 for r in rows) and path.stem.upper().endswith("_DR"):
        what = ("the dead reckoning of a range-only data set (GTSAM's Plaza: time, distance, turn per line): "
                "range-only observations are not supported")
    elif all(len(r) in (3, 4) for r in rows):
        what = "a ground-truth file (x y theta per line, no measurement), not a pose graph"
    else:
        what = "a table of numbers, not a pose graph"
    raise ModelError(f"{what}: {reads}", file=str(path), field="line 1")


def read_any(path: str | Path, *, sigma: float | None = None, max_poses: int | None = None,
             deadline: float | None = None) -> Scenario:
    """A TOML scenario or a pose graph (:func:`is_pose_graph`), read by its content.

    ``sigma``, ``max_poses`` and ``deadline`` apply to pose graphs (``sigma=None``:
    the default k); a scenario is read whole (its steps are cut by the caller).
    A binary file is refused (:func:`not_binary`).
    """
    not_binary(path)
    if is_pose_graph(path):
        return read_pose_graph(path, sigma=DEFAULT_SIGMA if sigma is None else sigma, max_poses=max_poses,
                               deadline=deadline)
    not_another_format(path)
    return read_scenario(path)
