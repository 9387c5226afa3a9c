"""SLAM scenarios: the ``kind = "slam"`` model files, read and written.

A scenario is a list of steps; step 1 is the initial pose (the reference
frame), every later step has the odometry measured from the previous pose
and/or loop closures to earlier poses, and every step has its landmark
observations. A measurement ``[x, y, θ]`` with half-widths ``[ex, ey, eθ]``
stands for the link ``Tx(x') Ty(y') Rz(θ')`` with ``x' ∈ [x - ex, x + ex]`` and
so on (see the model-format reference, ``docs/slam.md``).

Observations come in three kinds (:data:`OBSERVATION_KINDS`):

``pose``
    ``[x, y, θ]``: the frame of the landmark (a door: a point and a direction),
    the link ``Tx(x) Ty(y) Rz(θ)``.
``point``
    ``[x, y]``: the position of a point landmark, the link ``Tx(x) Ty(y) Rz(φ)``
    with ``φ`` free (a point has no heading).
``bearing_range``
    ``[bearing, range]``: the paper's sensor model, the link
    ``Rz(bearing) Tx(range) Rz(φ)`` with ``φ`` free.

A closure (:class:`Closure`) is a measured relative pose between the step's
pose and an earlier one: a pose-to-pose loop closure, read from the edges of
a pose graph (g2o, TORO; :mod:`slam.datasets`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cuik.app.models import check_fields, read_toml, short, vector
from cuik.core.errors import ModelError

Triple = tuple[float, float, float]

#: the observation kinds, with the number of components of their measurement
OBSERVATION_KINDS = {"pose": 3, "point": 2, "bearing_range": 2}
#: the kinds whose landmark is a point (no heading): their link ends in a free ``Rz``
POINT_KINDS = frozenset({"point", "bearing_range"})

DEFAULT_ODOMETRY_NOISE = (0.25, 0.25, 0.0872664626)
DEFAULT_OBSERVATION_NOISE = (0.025, 0.025, 0.00872664626)
#: bearing ±0.5°, range ±2.5 cm (the default sensor of the paper: ten times
#: better than the odometry)
DEFAULT_BEARING_RANGE_NOISE = (0.00872664626, 0.025)


@dataclass
class Observation:
    """A landmark seen from the robot.

    ``pose`` is the measurement, in the robot's frame: ``(x, y, θ)`` for a
    ``"pose"`` observation (the landmark's frame), ``(x, y)`` for a
    ``"point"`` and ``(bearing, range)`` for a ``"bearing_range"`` one;
    ``noise`` has one half-width per component.
    """

    landmark: str
    pose: tuple
    noise: tuple
    kind: str = "pose"
    #: the line of the file that gave it (a pose graph's; None for a TOML scenario)
    line: int | None = None


@dataclass
class Closure:
    """A measured relative pose between this step's pose and pose ``other`` (an
    earlier step, numbered from 1), with half-widths ``noise``.

    ``outgoing=False``: the link ``other -> this pose`` (``pose`` is this
    step's pose in the frame of pose ``other``, as odometry is);
    ``outgoing=True``: the link ``this pose -> other``.
    """

    other: int
    pose: Triple
    noise: Triple
    outgoing: bool = False
    #: the line of the file that gave it (a pose graph's; None for a TOML scenario)
    line: int | None = None


@dataclass
class Step:
    """One time slice: the odometry from the previous pose (None for step 1, or
    for a step linked by closures only), the observations made from the new
    pose and its closures to earlier poses.

    ``hypotheses`` are other values of the odometry, with its bounds (the
    ambiguous edges of City10000: the measurement is one of them): a run uses
    the first value only, unless it weighs them all (``cuik slam --outliers
    minimal``, :mod:`slam.outliers`)."""

    odometry: Triple | None
    odometry_noise: Triple | None
    observations: list[Observation] = field(default_factory=list)
    closures: list[Closure] = field(default_factory=list)
    hypotheses: list[Triple] = field(default_factory=list)
    #: the line of the file that gave the odometry (a pose graph's; None for a TOML scenario)
    odometry_line: int | None = None


@dataclass
class Truth:
    """Ground truth in the frame of pose 1: one pose per step, landmarks by name
    (``(x, y)`` for a point landmark)."""

    poses: list[Triple]
    landmarks: dict[str, tuple]


@dataclass
class Scenario:
    """A SLAM scenario (see the module docstring).

    ``pose_ids`` names the poses as the source file does (a pose graph's vertex
    ids), or is None (poses are named by their step number).
    """

    name: str
    odometry_noise: Triple
    observation_noise: Triple
    steps: list[Step]
    truth: Truth | None = None
    point_noise: tuple[float, float] | None = None
    bearing_range_noise: tuple[float, float] = DEFAULT_BEARING_RANGE_NOISE
    pose_ids: list[str] | None = None

    @property
    def landmarks(self) -> list[str]:
        """Landmark names, in the order they are first seen."""
        seen: dict[str, None] = {}
        for s in self.steps:
            for o in s.observations:
                seen.setdefault(o.landmark)
        return list(seen)

    @property
    def point_landmarks(self) -> set[str]:
        """The landmarks observed as points (no heading)."""
        return {o.landmark for s in self.steps for o in s.observations if o.kind in POINT_KINDS}

    def default_noise(self, kind: str) -> tuple:
        """The half-widths of an observation of ``kind`` that gives none."""
        if kind == "pose":
            return self.observation_noise
        if kind == "point":
            return self.point_noise or tuple(self.observation_noise[:2])
        return self.bearing_range_noise


def _noise(value: Any, *, file: Path, field: str, size: int = 3) -> tuple:
    """``size`` half-widths: finite numbers (``vector`` checks that) and >= 0."""
    v = vector(value, size, file=file, field=field)
    for i, e in enumerate(v):
        if e < 0:
            raise ModelError(f"a bound must be finite and >= 0, got {e}", file=str(file), field=f"{field}[{i}]")
    return tuple(v)


def _measure(value: Any, *, file: Path, field: str, size: int = 3) -> tuple:
    """A measurement of ``size`` finite numbers (``[x, y, theta]`` by default)."""
    return tuple(vector(value, size, file=file, field=field))


def _observation(o: Any, ow: str, file: Path, defaults) -> Observation:
    if not isinstance(o, dict):
        raise ModelError("an observation must be a table", file=str(file), field=ow)
    check_fields(o, {"landmark", "noise", *OBSERVATION_KINDS}, file=file, where=ow)
    lm = o.get("landmark")
    if not isinstance(lm, str) or not lm:
        raise ModelError("expected a landmark name", file=str(file), field=f"{ow}.landmark")
    given = [k for k in o if k in OBSERVATION_KINDS]
    if len(given) != 1:
        what = "missing field 'pose' (or 'point', 'bearing_range')" if not given else \
            f"give one of 'pose', 'point', 'bearing_range', not {' and '.join(repr(g) for g in given)}"
        raise ModelError(what, file=str(file), field=f"{ow}.{given[-1] if given else 'pose'}")
    kind = given[0]
    size = OBSERVATION_KINDS[kind]
    value = _measure(o[kind], file=file, field=f"{ow}.{kind}", size=size)
    if kind == "bearing_range" and value[1] < 0:
        raise ModelError(f"a range is >= 0, got {value[1]}", file=str(file), field=f"{ow}.{kind}[1]")
    noise = _noise(o["noise"], file=file, field=f"{ow}.noise", size=size) if "noise" in o else defaults(kind)
    return Observation(lm, value, noise, kind)


def _closure(c: Any, cw: str, k: int, file: Path, default: Triple) -> Closure:
    if not isinstance(c, dict):
        raise ModelError("a closure must be a table", file=str(file), field=cw)
    check_fields(c, {"from", "to", "pose", "noise"}, file=file, where=cw)
    ends = [e for e in ("from", "to") if e in c]
    if len(ends) != 1:
        raise ModelError("give the other pose as 'from = STEP' (a link from it) or 'to = STEP'",
                         file=str(file), field=f"{cw}.{ends[-1] if ends else 'from'}")
    end = ends[0]
    other = c[end]
    if isinstance(other, bool) or not isinstance(other, int) or not 1 <= other < k:
        raise ModelError(f"expected an earlier step, from 1 to {k - 1}, got {other!r}", file=str(file),
                         field=f"{cw}.{end}")
    if "pose" not in c:
        raise ModelError("missing field 'pose'", file=str(file), field=f"{cw}.pose")
    pose = _measure(c["pose"], file=file, field=f"{cw}.pose")
    noise = _noise(c["noise"], file=file, field=f"{cw}.noise") if "noise" in c else default
    return Closure(other, pose, noise, outgoing=end == "to")


def check_landmark_kinds(steps: list[Step], fail) -> None:
    """A landmark is a frame (``pose`` observations) or a point (``point`` and
    ``bearing_range``), never both: ``fail(k, j, message)`` is called on the
    first observation ``j`` of step ``k`` (from 0) that mixes them."""
    first: dict[str, tuple[str, int]] = {}
    for k, st in enumerate(steps):
        for j, o in enumerate(st.observations):
            point = o.kind in POINT_KINDS
            seen = first.setdefault(o.landmark, (o.kind, k))
            if (seen[0] in POINT_KINDS) != point:
                fail(k, j, f"landmark {o.landmark!r} is observed as a {seen[0]} at step {seen[1] + 1} and as "
                           f"a {o.kind} here: a point has no heading, a pose has one")


#: the kinds of model that ``cuik solve`` runs (said when one is given to ``cuik slam``)
SOLVE_KINDS = {"equations": "an equations model", "linkage": "a linkage", "urdf": "a URDF model"}


def check_kind(data: dict, file: Path) -> None:
    """A scenario has ``kind = "slam"``; another model is named as such, with the
    command that runs it (checked before the fields, whose names then differ).

    Raises
    ------
    ModelError
        On field ``kind``.

    Examples
    --------
    >>> try:
    ...     check_kind({"kind": "linkage"}, Path("four-bar.toml"))
    ... except ModelError as exc:
    ...     print(exc.field, "|", exc.message.split(";")[0])
    kind | not a SLAM scenario: this is a linkage (kind = "linkage")
    """
    kind = data.get("kind")
    if kind == "slam":
        return
    if kind is None:
        msg = 'missing field \'kind\' (a SLAM scenario has kind = "slam")'
    elif isinstance(kind, str) and kind in SOLVE_KINDS:
        msg = (f'not a SLAM scenario: this is {SOLVE_KINDS[kind]} (kind = "{kind}"); '
               f'run it with `cuik solve {file}` (a scenario has kind = "slam")')
    else:
        msg = f'kind must be "slam" for `cuik slam`, got {short(kind)}'
    raise ModelError(msg, file=str(file), field="kind")


def parse_scenario(data: dict, file: Path) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML; every fault is a :class:`ModelError`."""
    check_kind(data, file)
    check_fields(data, {"kind", "name", "noise", "steps", "truth"}, file=file)
    name = data.get("name", file.stem)
    if not isinstance(name, str):
        raise ModelError("expected a string", file=str(file), field="name")
    noise = data.get("noise", {})
    if not isinstance(noise, dict):
        raise ModelError("[noise] must be a table", file=str(file), field="noise")
    check_fields(noise, {"odometry", "observation", "point", "bearing_range", "closure"}, file=file,
                 where="noise")
    odo_noise = _noise(noise.get("odometry", list(DEFAULT_ODOMETRY_NOISE)), file=file, field="noise.odometry")
    obs_noise = _noise(noise.get("observation", list(DEFAULT_OBSERVATION_NOISE)), file=file,
                       field="noise.observation")
    point_noise = _noise(noise["point"], file=file, field="noise.point", size=2) if "point" in noise else None
    br_noise = _noise(noise.get("bearing_range", list(DEFAULT_BEARING_RANGE_NOISE)), file=file,
                      field="noise.bearing_range", size=2)
    closure_noise = _noise(noise["closure"], file=file, field="noise.closure") if "closure" in noise else None
    sc = Scenario(name, odo_noise, obs_noise, [], None, point_noise, br_noise)
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise ModelError("expected a non-empty array of [[steps]]", file=str(file), field="steps")
    steps = []
    for k, raw in enumerate(raw_steps):
        where = f"steps[{k}]"
        if not isinstance(raw, dict):
            raise ModelError("a step must be a table", file=str(file), field=where)
        check_fields(raw, {"odometry", "odometry_noise", "odometry_hypotheses", "observations", "closures"},
                     file=file, where=where)
        if k == 0:
            for f in ("odometry", "odometry_noise", "odometry_hypotheses", "closures"):
                if f in raw:
                    raise ModelError("step 1 is the reference frame: it has no odometry and no closures",
                                     file=str(file),
                                     field=f"{where}.{f}")
            odo = odn = None
        else:
            odo = _measure(raw["odometry"], file=file, field=f"{where}.odometry") if "odometry" in raw else None
            odn = _noise(raw["odometry_noise"], file=file, field=f"{where}.odometry_noise") \
                if "odometry_noise" in raw else None
            if odo is None and odn is not None:
                raise ModelError("odometry_noise without odometry", file=str(file), field=f"{where}.odometry_noise")
        hyps = []
        if "odometry_hypotheses" in raw:
            hw = f"{where}.odometry_hypotheses"
            if odo is None:
                raise ModelError("odometry_hypotheses without odometry", file=str(file), field=hw)
            if not isinstance(raw["odometry_hypotheses"], list):
                raise ModelError("expected an array of [x, y, theta]", file=str(file), field=hw)
            hyps = [_measure(h, file=file, field=f"{hw}[{j}]") for j, h in enumerate(raw["odometry_hypotheses"])]
        cl_raw = raw.get("closures", [])
        if not isinstance(cl_raw, list):
            raise ModelError("expected an array of closures", file=str(file), field=f"{where}.closures")
        closures = [_closure(c, f"{where}.closures[{j}]", k + 1, file, closure_noise or odo_noise)
                    for j, c in enumerate(cl_raw)]
        if k > 0 and odo is None and not closures:
            raise ModelError("missing field 'odometry' (a step after the first needs odometry or a closure "
                             "to an earlier pose)", file=str(file), field=f"{where}.odometry")
        obs_raw = raw.get("observations", [])
        if not isinstance(obs_raw, list):
            raise ModelError("expected an array of observations", file=str(file), field=f"{where}.observations")
        observations, names = [], set()
        for j, o in enumerate(obs_raw):
            ow = f"{where}.observations[{j}]"
            ob = _observation(o, ow, file, sc.default_noise)
            if ob.landmark in names:
                raise ModelError(f"landmark {ob.landmark!r} named twice in one step", file=str(file),
                                 field=f"{ow}.landmark")
            names.add(ob.landmark)
            observations.append(ob)
        steps.append(Step(odo, odn, observations, closures, hyps))

    def fail(k, j, message):
        raise ModelError(message, file=str(file), field=f"steps[{k}].observations[{j}]")
    check_landmark_kinds(steps, fail)
    sc.steps = steps
    if "truth" in data:
        t = data["truth"]
        if not isinstance(t, dict):
            raise ModelError("[truth] must be a table", file=str(file), field="truth")
        check_fields(t, {"poses", "landmarks"}, file=file, where="truth")
        poses_raw = t.get("poses", [])
        if not isinstance(poses_raw, list) or len(poses_raw) != len(steps):
            raise ModelError(f"expected one pose per step ({len(steps)})", file=str(file), field="truth.poses")
        poses = [_measure(p, file=file, field=f"truth.poses[{i}]") for i, p in enumerate(poses_raw)]
        lms_raw = t.get("landmarks", {})
        if not isinstance(lms_raw, dict):
            raise ModelError("expected a table of landmark poses", file=str(file), field="truth.landmarks")
        points = sc.point_landmarks
        lms = {k: _measure(v, file=file, field=f"truth.landmarks.{k}", size=2 if k in points else 3)
               for k, v in lms_raw.items()}
        sc.truth = Truth(poses, lms)
    return sc


def read_scenario(path: str | Path) -> Scenario:
    """Read a ``kind = "slam"`` file.

    Raises
    ------
    ModelError
        On any fault, naming the file and the field.
    """
    path = Path(path)
    return parse_scenario(read_toml(path), path)


def _num(v: float) -> str:
    return repr(float(v))


def _arr(t) -> str:
    return "[" + ", ".join(_num(v) for v in t) + "]"


def _key(name: str) -> str:
    if name.replace("_", "").replace("-", "").isalnum() and name.isascii():
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_toml(s: Scenario) -> str:
    """The scenario as TOML text (floats written exactly, so truth survives the trip).

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> import tomllib
    >>> sc = lobby(1)
    >>> back = parse_scenario(tomllib.loads(to_toml(sc)), Path("lobby.toml"))
    >>> back.steps[3].observations == sc.steps[3].observations
    True
    """
    out = ['kind = "slam"', f"name = {_str(s.name)}", "", "[noise]",
           f"odometry = {_arr(s.odometry_noise)}", f"observation = {_arr(s.observation_noise)}"]
    if s.point_noise is not None:
        out.append(f"point = {_arr(s.point_noise)}")
    if tuple(s.bearing_range_noise) != DEFAULT_BEARING_RANGE_NOISE:
        out.append(f"bearing_range = {_arr(s.bearing_range_noise)}")
    out.append("")
    for k, st in enumerate(s.steps):
        label = f"pose {k + 1}" + (f" (id {s.pose_ids[k]})" if s.pose_ids else "")
        out.append(f"[[steps]]  # {label}")
        if st.odometry is not None:
            out.append(f"odometry = {_arr(st.odometry)}")
        if st.odometry_noise is not None:
            out.append(f"odometry_noise = {_arr(st.odometry_noise)}")
        if st.hypotheses:
            out.append("odometry_hypotheses = [" + ", ".join(_arr(h) for h in st.hypotheses) + "]")
        if st.closures:
            cl = []
            for c in st.closures:
                extra = f", noise = {_arr(c.noise)}" if tuple(c.noise) != tuple(s.odometry_noise) else ""
                cl.append(f"  {{ {'to' if c.outgoing else 'from'} = {c.other}, pose = {_arr(c.pose)}{extra} }},")
            out.append("closures = [\n" + "\n".join(cl) + "\n]")
        obs = []
        for o in st.observations:
            extra = f", noise = {_arr(o.noise)}" if tuple(o.noise) != tuple(s.default_noise(o.kind)) else ""
            obs.append(f"  {{ landmark = {_str(o.landmark)}, {o.kind} = {_arr(o.pose)}{extra} }},")
        out.append("observations = [" + ("\n" + "\n".join(obs) + "\n]" if obs else "]"))
        out.append("")
    if s.truth is not None:
        out.append("[truth]")
        out.append("poses = [\n" + "\n".join(f"  {_arr(p)}," for p in s.truth.poses) + "\n]")
        out.append("[truth.landmarks]")
        for k, v in s.truth.landmarks.items():
            out.append(f"{_key(k)} = {_arr(v)}")
    return "\n".join(out) + "\n"
