"""SLAM scenarios: the ``kind = "slam"`` model files, read and written.

A scenario is a list of steps; step 1 is the initial pose (the reference
frame), every later step has the odometry measured from the previous pose, and
every step has its landmark observations. A measurement ``[x, y, θ]`` with
half-widths ``[ex, ey, eθ]`` stands for the link ``Tx(x') Ty(y') Rz(θ')`` with
``x' ∈ [x - ex, x + ex]`` and so on (see the model-format reference).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cuik.app.models import check_fields, read_toml, vector
from cuik.core.errors import ModelError

Triple = tuple[float, float, float]


@dataclass
class Observation:
    """The frame of ``landmark`` seen in the robot's frame, with half-widths ``noise``."""

    landmark: str
    pose: Triple
    noise: Triple


@dataclass
class Step:
    """One time slice: the odometry from the previous pose (None for step 1) and
    the observations made from the new pose."""

    odometry: Triple | None
    odometry_noise: Triple | None
    observations: list[Observation] = field(default_factory=list)


@dataclass
class Truth:
    """Ground truth in the frame of pose 1: one pose per step, landmarks by name."""

    poses: list[Triple]
    landmarks: dict[str, Triple]


@dataclass
class Scenario:
    """A SLAM scenario (see the module docstring)."""

    name: str
    odometry_noise: Triple
    observation_noise: Triple
    steps: list[Step]
    truth: Truth | None = None

    @property
    def landmarks(self) -> list[str]:
        """Landmark names, in the order they are first seen."""
        seen: dict[str, None] = {}
        for s in self.steps:
            for o in s.observations:
                seen.setdefault(o.landmark)
        return list(seen)


def _noise(value: Any, *, file: Path, field: str) -> Triple:
    """Three half-widths: finite numbers (``vector`` checks that) and >= 0."""
    v = vector(value, 3, file=file, field=field)
    for i, e in enumerate(v):
        if e < 0:
            raise ModelError(f"a bound must be finite and >= 0, got {e}", file=str(file), field=f"{field}[{i}]")
    return tuple(v)


def _measure(value: Any, *, file: Path, field: str) -> Triple:
    """A measurement ``[x, y, theta]`` of three finite numbers."""
    return tuple(vector(value, 3, file=file, field=field))


def parse_scenario(data: dict, file: Path) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML; every fault is a :class:`ModelError`."""
    check_fields(data, {"kind", "name", "noise", "steps", "truth"}, file=file)
    if data.get("kind") != "slam":
        raise ModelError(f"kind must be 'slam', got {data.get('kind')!r}", file=str(file), field="kind")
    name = data.get("name", file.stem)
    if not isinstance(name, str):
        raise ModelError("expected a string", file=str(file), field="name")
    noise = data.get("noise", {})
    if not isinstance(noise, dict):
        raise ModelError("[noise] must be a table", file=str(file), field="noise")
    check_fields(noise, {"odometry", "observation"}, file=file, where="noise")
    odo_noise = _noise(noise.get("odometry", [0.25, 0.25, 0.0872664626]), file=file, field="noise.odometry")
    obs_noise = _noise(noise.get("observation", [0.025, 0.025, 0.00872664626]), file=file,
                       field="noise.observation")
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list) or not raw_steps:
        raise ModelError("expected a non-empty array of [[steps]]", file=str(file), field="steps")
    steps = []
    for k, raw in enumerate(raw_steps):
        where = f"steps[{k}]"
        if not isinstance(raw, dict):
            raise ModelError("a step must be a table", file=str(file), field=where)
        check_fields(raw, {"odometry", "odometry_noise", "observations"}, file=file, where=where)
        if k == 0:
            if "odometry" in raw or "odometry_noise" in raw:
                raise ModelError("step 1 is the reference frame: it has no odometry", file=str(file),
                                 field=f"{where}.odometry")
            odo = odn = None
        else:
            if "odometry" not in raw:
                raise ModelError("missing field 'odometry'", file=str(file), field=f"{where}.odometry")
            odo = _measure(raw["odometry"], file=file, field=f"{where}.odometry")
            odn = _noise(raw["odometry_noise"], file=file, field=f"{where}.odometry_noise") \
                if "odometry_noise" in raw else None
        obs_raw = raw.get("observations", [])
        if not isinstance(obs_raw, list):
            raise ModelError("expected an array of observations", file=str(file), field=f"{where}.observations")
        observations, names = [], set()
        for j, o in enumerate(obs_raw):
            ow = f"{where}.observations[{j}]"
            if not isinstance(o, dict):
                raise ModelError("an observation must be a table", file=str(file), field=ow)
            check_fields(o, {"landmark", "pose", "noise"}, file=file, where=ow)
            lm = o.get("landmark")
            if not isinstance(lm, str) or not lm:
                raise ModelError("expected a landmark name", file=str(file), field=f"{ow}.landmark")
            if lm in names:
                raise ModelError(f"landmark {lm!r} named twice in one step", file=str(file),
                                 field=f"{ow}.landmark")
            names.add(lm)
            if "pose" not in o:
                raise ModelError("missing field 'pose'", file=str(file), field=f"{ow}.pose")
            pose = _measure(o["pose"], file=file, field=f"{ow}.pose")
            on = _noise(o["noise"], file=file, field=f"{ow}.noise") if "noise" in o else obs_noise
            observations.append(Observation(lm, pose, on))
        steps.append(Step(odo, odn, observations))
    truth = None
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
        lms = {k: _measure(v, file=file, field=f"truth.landmarks.{k}") for k, v in lms_raw.items()}
        truth = Truth(poses, lms)
    return Scenario(name, odo_noise, obs_noise, steps, truth)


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


def to_toml(s: Scenario) -> str:
    """The scenario as TOML text (floats written exactly, so truth survives the trip)."""
    out = ['kind = "slam"', f'name = "{s.name}"', "", "[noise]",
           f"odometry = {_arr(s.odometry_noise)}", f"observation = {_arr(s.observation_noise)}", ""]
    for k, st in enumerate(s.steps):
        out.append(f"[[steps]]  # pose {k + 1}")
        if st.odometry is not None:
            out.append(f"odometry = {_arr(st.odometry)}")
        if st.odometry_noise is not None:
            out.append(f"odometry_noise = {_arr(st.odometry_noise)}")
        obs = []
        for o in st.observations:
            extra = f", noise = {_arr(o.noise)}" if tuple(o.noise) != tuple(s.observation_noise) else ""
            obs.append(f'  {{ landmark = "{o.landmark}", pose = {_arr(o.pose)}{extra} }},')
        out.append("observations = [" + ("\n" + "\n".join(obs) + "\n]" if obs else "]"))
        out.append("")
    if s.truth is not None:
        out.append("[truth]")
        out.append("poses = [\n" + "\n".join(f"  {_arr(p)}," for p in s.truth.poses) + "\n]")
        out.append("[truth.landmarks]")
        for k, v in s.truth.landmarks.items():
            out.append(f"{_key(k)} = {_arr(v)}")
    return "\n".join(out) + "\n"
