"""Simulated SLAM scenarios with ground truth (``cuik simulate PRESET``).

Every preset draws the measurement errors uniformly inside their bounds, so the
truth satisfies every link: a rigorous solver must keep it in every box.

Every preset takes ``sensor``: ``"pose"`` (the default: the landmark's frame,
``x, y, θ``), ``"point"`` (its position ``x, y`` only, with the x and y bounds
of the observation noise) or ``"bearing_range"`` (the paper's sensor: bearing
with the θ bound, range with the x bound); with a point sensor the truth of a
landmark is its position ``(x, y)``.

Presets
-------
``lobby``
    The paper's test (section IV): a 30×30 m lobby, 8 poses on a circle of 20 m
    diameter, doors and corridor openings on the walls as landmarks (frame at
    the opening's centre, x along the wall), each pose seeing the two closest,
    odometry errors up to ±25 cm and ±5°, sensor errors ten times smaller; the
    loop closes when pose 8 sees ``door2`` again.
``eight``
    A figure of eight (two circles of 8 m radius) driven twice: 48 steps, four
    loop closures, landmarks scattered around both circles. With
    ``closures=True``, every pose of the second lap also measures its relative
    pose to the same place on the first lap (a pose-to-pose loop closure,
    with the odometry's bounds).
``city``
    A random drive through a grid of 20 m blocks, 2 m per step, landmarks at
    the corners and middles of the blocks; 1,000 steps by default, with many
    revisits (the long benchmark). With ``closures=True``, a pose-to-pose
    closure at every revisit of a place (a Manhattan-style pose graph).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from cuik.core.errors import CuikInputError
from cuik.kinematics import wrap_angle

from .scenario import Closure, Observation, Scenario, Step, Truth

Pose = tuple[float, float, float]  # (x, y, theta) in the world


def compose(a: Pose, b: Pose) -> Pose:
    """``a · b`` for poses ``(x, y, θ)`` (``Tx(x) Ty(y) Rz(θ)``)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def invert(a: Pose) -> Pose:
    """``a⁻¹``."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-(c * a[0] + s * a[1]), -(-s * a[0] + c * a[1]), -a[2])


def relative(a: Pose, b: Pose) -> Pose:
    """``a⁻¹ · b``: the frame ``b`` seen from ``a``, angle wrapped to (-π, π]."""
    r = compose(invert(a), b)
    return (r[0], r[1], wrap_angle(r[2]))


def _noisy(rng: np.random.Generator, value: Pose, bound) -> tuple[float, float, float]:
    u = rng.uniform(-1.0, 1.0, 3) * np.asarray(bound) * (1.0 - 1e-9)
    return (value[0] + float(u[0]), value[1] + float(u[1]), value[2] + float(u[2]))


SENSORS = ("pose", "point", "bearing_range")


def _sense(rng, rel: Pose, observation_noise, sensor: str) -> tuple[tuple, tuple]:
    """A measurement of the landmark frame ``rel`` (in the robot's frame) and its bounds."""
    if sensor == "pose":
        return _noisy(rng, rel, observation_noise), tuple(observation_noise)
    if sensor == "point":
        bound = (observation_noise[0], observation_noise[1])
        m = _noisy(rng, (rel[0], rel[1], 0.0), (*bound, 0.0))
        return (m[0], m[1]), bound
    if sensor == "bearing_range":
        bound = (observation_noise[2], observation_noise[0])
        m = _noisy(rng, (math.atan2(rel[1], rel[0]), math.hypot(rel[0], rel[1]), 0.0), (*bound, 0.0))
        return (m[0], m[1]), bound
    raise CuikInputError(f"unknown sensor {sensor!r}; sensors: {', '.join(SENSORS)}")


def build(name: str, poses: list[Pose], landmarks: dict[str, Pose], visible: list[list[str]],
          odometry_noise, observation_noise, seed: int, *, sensor: str = "pose",
          closures: dict[int, int] | None = None) -> Scenario:
    """A scenario from true world poses, landmark frames and what each pose sees.

    ``closures`` maps a step (from 0) to an earlier one it measures its
    relative pose to (with the odometry's bounds).
    """
    rng = np.random.default_rng(seed)
    steps = []
    kind = "pose" if sensor == "pose" else sensor
    for k, pose in enumerate(poses):
        odo = None if k == 0 else _noisy(rng, relative(poses[k - 1], pose), odometry_noise)
        obs = []
        for lm in visible[k]:
            m, bound = _sense(rng, relative(pose, landmarks[lm]), observation_noise, sensor)
            obs.append(Observation(lm, m, bound, kind))
        cl = []
        if closures and k in closures:
            j = closures[k]
            cl.append(Closure(j + 1, _noisy(rng, relative(poses[j], pose), odometry_noise), tuple(odometry_noise)))
        steps.append(Step(odo, None, obs, cl))
    ref = poses[0]
    seen = {lm for v in visible for lm in v}
    truth = Truth([relative(ref, p) for p in poses],
                  {lm: relative(ref, landmarks[lm])[: 3 if sensor == "pose" else 2]
                   for lm in landmarks if lm in seen})
    sc = Scenario(name, tuple(odometry_noise), tuple(observation_noise), steps, truth)
    if sensor != "pose":
        sc.point_noise = (observation_noise[0], observation_noise[1])
        sc.bearing_range_noise = (observation_noise[2], observation_noise[0])
    return sc


def _closest(poses, landmarks, count: int, radius: float) -> list[list[str]]:
    out = []
    for p in poses:
        d = sorted((math.hypot(q[0] - p[0], q[1] - p[1]), n) for n, q in landmarks.items())
        out.append([n for dist, n in d[:count] if dist <= radius])
    return out


LOBBY_LANDMARKS: dict[str, Pose] = {
    # openings on the walls of a 30×30 m lobby centred on the circle; x along the wall
    "door2": (-1.0, -15.0, 0.0),
    "corridor1": (9.0, -15.0, 0.0),
    "door3": (15.0, -3.0, math.pi / 2),
    "corridor2": (15.0, 9.0, math.pi / 2),
    "door4": (4.0, 15.0, math.pi),
    "door5": (-8.0, 15.0, math.pi),
    "corridor3": (-15.0, 5.0, -math.pi / 2),
    "door1": (-15.0, -9.0, -math.pi / 2),
}


def lobby(seed: int = 1, sensor: str = "pose") -> Scenario:
    """The paper's lobby test (see the module docstring)."""
    poses = []
    for k in range(8):
        a = math.radians(-67.5 + 45.0 * k)
        poses.append((10.0 * math.cos(a), 10.0 * math.sin(a), wrap_angle(a + math.pi / 2)))
    visible = _closest(poses, LOBBY_LANDMARKS, 2, 12.0)
    if "door2" not in visible[0] or "door2" not in visible[7]:
        raise AssertionError("the lobby layout must let poses 1 and 8 see door2")
    return build("lobby", poses, LOBBY_LANDMARKS, visible,
                 (0.25, 0.25, math.radians(5.0)), (0.025, 0.025, math.radians(0.5)), seed, sensor=sensor)


def eight(seed: int = 1, sensor: str = "pose", closures: bool = False) -> Scenario:
    """A figure of eight driven twice (see the module docstring)."""
    rng = np.random.default_rng(seed + 10_000)
    r, per = 8.0, 12
    poses = []
    for _lap in range(2):
        for k in range(per):  # left circle, counter-clockwise, centre (-r, 0)
            a = 2 * math.pi * k / per
            poses.append((-r + r * math.cos(a), r * math.sin(a), wrap_angle(a + math.pi / 2)))
        for k in range(per):  # right circle, clockwise, centre (r, 0)
            a = math.pi - 2 * math.pi * k / per
            poses.append((r + r * math.cos(a), r * math.sin(a), wrap_angle(a - math.pi / 2)))
    landmarks = {}
    for i, (cx, cy) in enumerate([(-r, 0.0), (r, 0.0)]):
        for j in range(7):
            a = 2 * math.pi * j / 7 + rng.uniform(-0.3, 0.3)
            rad = r + rng.choice([-1, 1]) * rng.uniform(2.0, 4.0)
            landmarks[f"L{i * 7 + j + 1}"] = (cx + rad * math.cos(a), cy + rad * math.sin(a),
                                              float(rng.uniform(-math.pi, math.pi)))
    visible = _closest(poses, landmarks, 3, 7.0)
    return build("eight", poses, landmarks, visible,
                 (0.15, 0.15, math.radians(3.0)), (0.02, 0.02, math.radians(0.5)), seed, sensor=sensor,
                 closures={k: k - 2 * per for k in range(2 * per, 4 * per)} if closures else None)


def city(seed: int = 1, steps: int = 1000, blocks: int = 8, sensor: str = "pose", closures: bool = False,
         closure_gap: int = 10) -> Scenario:
    """A random drive through a grid of blocks (see the module docstring).

    With ``closures``, a pose at the place of an earlier one (more than
    ``closure_gap`` steps before) measures its relative pose to the latest such
    visit (a pose-to-pose loop closure with the odometry's bounds): a
    Manhattan-style pose graph.
    """
    rng = np.random.default_rng(seed + 20_000)
    size, stride = 20.0, 2.0
    per_edge = int(size / stride)
    landmarks = {}
    for i in range(blocks):
        for j in range(blocks):
            for tag, (dx, dy) in (("c", (4.0, 4.0)), ("m", (10.0, 4.0))):
                x = i * size + dx + rng.uniform(-1, 1)
                y = j * size + dy + rng.uniform(-1, 1)
                landmarks[f"{tag}{i}_{j}"] = (x, y, float(rng.uniform(-math.pi, math.pi)))
    node = (blocks // 2, blocks // 2)
    heading = 0
    dirs = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    poses = [(node[0] * size, node[1] * size, 0.0)]
    while len(poses) < steps:
        options = []
        for d in range(4):
            if d == (heading + 2) % 4:
                continue
            nx, ny = node[0] + dirs[d][0], node[1] + dirs[d][1]
            if 0 <= nx <= blocks and 0 <= ny <= blocks:
                options.append(d)
        heading = int(rng.choice(options)) if options else (heading + 2) % 4
        th = heading * math.pi / 2
        for s in range(1, per_edge + 1):
            x = node[0] * size + dirs[heading][0] * stride * s
            y = node[1] * size + dirs[heading][1] * stride * s
            poses.append((x, y, wrap_angle(th)))
            if len(poses) >= steps:
                break
        node = (node[0] + dirs[heading][0], node[1] + dirs[heading][1])
    visible = _closest(poses, landmarks, 3, 9.0)
    loops = None
    if closures:
        loops, seen = {}, {}
        for k, p in enumerate(poses):
            place = (round(p[0], 6), round(p[1], 6))
            earlier = [j for j in seen.get(place, []) if j < k - closure_gap]
            if earlier:
                loops[k] = earlier[-1]
            seen.setdefault(place, []).append(k)
    return build("city", poses, landmarks, visible,
                 (0.1, 0.1, math.radians(2.0)), (0.02, 0.02, math.radians(0.5)), seed, sensor=sensor,
                 closures=loops)


PRESETS: dict[str, Callable[..., Scenario]] = {"lobby": lobby, "eight": eight, "city": city}


def simulate(preset: str, seed: int = 1, **options) -> Scenario:
    """The scenario of ``preset`` with measurement errors drawn from ``seed``.

    Raises
    ------
    CuikInputError
        For an unknown preset.
    """
    if preset not in PRESETS:
        raise CuikInputError(f"unknown preset {preset!r}; presets: {', '.join(PRESETS)}")
    return PRESETS[preset](seed, **options)
