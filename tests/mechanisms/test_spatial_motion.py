"""The spatial RSSR four-bar in motion (issue 22): ``cuik trace``, ``plan`` and ``singular``
on ``models/linkages/rssr.toml`` without its input, against the closed form.

The closed form. The crank turns about the ground's ``z`` axis at the origin, its ball
joint at radius 1: ``A = (cos θ2, sin θ2, 0)``. The rocker turns about the ground's ``x``
axis at ``O4 = (1.5, 2, 1)``, its end 1.5 along its ``z`` at zero:
``B = O4 + Rx(θ4) (0, 0, 1.5) = (1.5, 2 - 1.5 sin θ4, 1 + 1.5 cos θ4)``. The coupler is 3
long, ``|B - A|² = 9``:

    (1.5 - cos θ2)² + (2 - sin θ2 - 1.5 sin θ4)² + (1 + 1.5 cos θ4)² = 9

and since ``(1.5 - c2)² + (2 - s2)² = 7.25 - 3 c2 - 4 s2``, the terms in θ4 are linear:

    A cos θ4 + B sin θ4 = C,   A = 3,   B = 3 sin θ2 - 6,   C = 3 cos θ2 + 4 sin θ2 - 1.5.

Its roots are ``θ4 = atan2(B, A) ± acos(C / √(A² + B²))`` where the discriminant
``Δ(θ2) = A² + B² - C²`` is not negative. Here ``Δ ≥ 8.2`` over the whole turn (bounded
below on a grid with its derivative's bound, ``|Δ'| ≤ 54 + 65``): the crank turns fully,
the two signs ``±`` are two circuits that never meet, and no crank angle is a turning
point (the input ``O2`` has no singular configuration). The Hooke joint ``B`` reaches
each coupler direction twice (its cross turned by a half-turn), so the curve has 4
closed branches, two on each circuit, each a graph over the whole turn of ``θ2``.

Read the other way, the relation is linear in ``cos θ2, sin θ2``:

    A' cos θ2 + B' sin θ2 = C',  A' = -3,  B' = 3 sin θ4 - 4,  C' = 6 sin θ4 - 3 cos θ4 - 1.5,

and the zeros of ``Δ'(θ4) = A'² + B'² - C'²`` are the rocker's limit positions: driven by
the rocker (``--inputs O4``) the mechanism is singular there, four angles ``θ4``, each at
the one crank angle ``θ2 = atan2(B', A') (+ π when C' < 0)``, and each reached twice by
the Hooke joint: 8 singular configurations.

The configurations' other angles (the ball's Z-Y-X angles, the Hooke joint's two) come
from :func:`tests.mechanisms.test_spatial_linkage.rssr_configurations` (50-digit mpmath, none of
cuik's code), and a configuration closes the loop when the two ways from the ground to
the rocker, ``Rz(θ2) Trans(1, 0, 0) Rz(a) Ry(b) Rx(c) Trans(0, 0, 3) Rx(q1) Ry(q2)
Trans(0, 0, -1.5)`` and ``Trans(1.5, 2, 1) Rx(θ4)``, are one pose (numpy, here).

Every test but the first solves the curve (about 12 s of CPU) or a singular system (about 2
minutes): slow.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import subprocess
import sys
from types import SimpleNamespace

import mpmath as mp
import numpy as np
import pytest

from cuik.app.loading import load_model
from cuik.core.solver import Solver, SolverOptions
from mechanisms.plan import plan
from mechanisms.singular import singular
from mechanisms.trace import trace
from tests.helpers.paths import MODELS, ROOT
from tests.mechanisms.test_exact_numbers import holds
from tests.mechanisms.test_spatial_linkage import DPS, dims_of, rssr_configurations

RSSR = MODELS / "linkages/rssr.toml"
NAMES = ["O2", "A.z", "A.y", "A.x", "B.1", "B.2", "O4"]
TWO_PI = 2 * math.pi


# -- the closed form -------------------------------------------------------------------------

def abc(t2):
    """``A, B, C`` of ``A cos θ4 + B sin θ4 = C`` at the crank angle ``θ2``."""
    return 3.0 + 0 * t2, 3 * np.sin(t2) - 6, 3 * np.cos(t2) + 4 * np.sin(t2) - 1.5


def relation(t2, t4):
    """``A cos θ4 + B sin θ4 - C``: zero on the curve."""
    a, b, c = abc(t2)
    return a * np.cos(t4) + b * np.sin(t4) - c


def discriminant(t2):
    a, b, c = abc(t2)
    return a * a + b * b - c * c


def theta4(t2, sign: int):
    """The output angle on circuit ``sign`` (+1 or -1) at the crank angle ``θ2``."""
    a, b, c = abc(t2)
    return np.arctan2(b, a) + sign * np.arccos(c / np.hypot(a, b))


def circuit(t2, t4) -> int:
    """The circuit (+1 or -1) of a configuration: the sign of ``θ4 - atan2(B, A)``, wrapped."""
    a, b, _ = abc(t2)
    return int(np.sign(math.remainder(t4 - math.atan2(b, a), TWO_PI)))


def rocker_discriminant(t4):
    """``A'² + B'² - C'²`` of the relation read as ``A' cos θ2 + B' sin θ2 = C'`` (mpmath or floats)."""
    if isinstance(t4, mp.mpf):
        s, c, half = mp.sin(t4), mp.cos(t4), mp.mpf(3) / 2
    else:
        s, c, half = math.sin(t4), math.cos(t4), 1.5
    b, cc = 3 * s - 4, 6 * s - 3 * c - half
    return 9 + b * b - cc * cc


def rocker_limits() -> list:
    """The zeros of ``Δ'(θ4)`` in ``(-π, π]`` (50 digits) and their crank angles ``θ2``."""
    grid = np.linspace(-math.pi, math.pi, 20001)
    values = np.array([rocker_discriminant(float(t)) for t in grid])
    out = []
    with mp.workdps(DPS):
        for k in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]:
            t4 = mp.findroot(rocker_discriminant, (mp.mpf(grid[k]), mp.mpf(grid[k + 1])), solver="anderson")
            b, c = 3 * mp.sin(t4) - 4, 6 * mp.sin(t4) - 3 * mp.cos(t4) - mp.mpf(3) / 2
            t2 = mp.atan2(b, -3) + (mp.pi if c < 0 else 0)
            out.append((t2, t4))
    return out


def rocker_limit_configurations() -> list[dict]:
    """The 8 configurations at the rocker's limit positions: at each zero of ``Δ'(θ4)`` and its
    crank angle, the two configurations (of the 4 at that crank angle) with that ``θ4``."""
    out = []
    for t2, t4 in rocker_limits():
        with mp.workdps(DPS):
            qs = [q for q in configurations_at(t2) if abs(_wrap_mp(q["O4"] - t4)) < 1e-20]
        assert len(qs) == 2
        out += qs
    return out


def _wrap_mp(x):
    """``x`` modulo 2π, into ``[-π, π]`` (mpmath)."""
    return x - 2 * mp.pi * mp.nint(x / (2 * mp.pi))


def configurations_at(t2) -> list[dict]:
    """The 4 configurations at the crank angle ``θ2`` (a decimal string or an mpf), 50 digits."""
    with mp.workdps(DPS):
        d = dims_of(RSSR)
        d["theta"] = t2
        return [dict(q, **{"O2": mp.mpf(t2)}) for q in rssr_configurations(d)]


def as_vector(q: dict) -> np.ndarray:
    return np.array([float(q[n]) for n in NAMES])


# -- forward kinematics in numpy, both ways to the rocker ---------------------------------------

def _rot(axis: int, q: float) -> np.ndarray:
    c, s = math.cos(q), math.sin(q)
    i, j = (axis + 1) % 3, (axis + 2) % 3   # Rx: (y, z), Ry: (z, x), Rz: (x, y)
    m = np.eye(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _trans(x, y, z) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = x, y, z
    return m


def loop_gap(x) -> float:
    """``max |T1 - T2|``: the rocker's pose through the crank, the ball, the coupler and the Hooke
    joint against its pose about its pivot."""
    o2, a, b, c, q1, q2, o4 = (float(v) for v in x)
    t1 = (_rot(2, o2) @ _trans(1, 0, 0) @ _rot(2, a) @ _rot(1, b) @ _rot(0, c) @ _trans(0, 0, 3)
          @ _rot(0, q1) @ _rot(1, q2) @ _trans(0, 0, -1.5))
    t2 = _trans(1.5, 2, 1) @ _rot(0, o4)
    return float(np.max(np.abs(t1 - t2)))


# -- the shared solve --------------------------------------------------------------------------

def curve_file(tmp_path):
    """``rssr.toml`` without its input: the crank angle an unknown over the whole turn."""
    text, n = re.subn(r"(?m)^angle = 0\.7 .*\n", "", RSSR.read_text())
    assert n == 1
    path = tmp_path / "rssr-curve.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def rssr(tmp_path_factory):
    path = curve_file(tmp_path_factory.mktemp("rssr"))
    model = load_model(path, solvable=True)
    assert model.store.names == NAMES
    opts = dataclasses.replace(SolverOptions(**model.solve_options), manifold=True)
    result = Solver(model.store, opts).solve()
    return SimpleNamespace(path=path, model=model, store=model.store, result=result,
                           curve=trace(model.store, result))


# -- cuik trace ----------------------------------------------------------------------------------

def test_the_rocker_limits_in_closed_form():
    """The four zeros of Δ'(θ4), a double root θ2 each: 8 configurations that close the loop."""
    truths = rocker_limit_configurations()
    assert [round(float(q["O4"]), 4) for q in truths[::2]] == [-1.5314, -0.1508, 1.2433, 2.6531]
    for q in truths:
        assert loop_gap(as_vector(q)) < 1e-12
        t2, t4 = float(q["O2"]), float(q["O4"])
        assert abs(relation(t2, t4)) < 1e-12
        assert abs(rocker_discriminant(t4)) < 1e-9


def test_the_discriminant_stays_positive():
    """Δ(θ2) ≥ 8.2 on a grid of spacing h, and |Δ'| ≤ 119: Δ > 8.2 - 119 h / 2 > 0 everywhere."""
    grid = np.linspace(-math.pi, math.pi, 100001)
    h = grid[1] - grid[0]
    assert discriminant(grid).min() - 119 * h / 2 > 8.2


@pytest.mark.slow
def test_the_traced_curve_satisfies_the_closed_form(rssr):
    curve, store = rssr.curve, rssr.store
    assert rssr.result.status.value == "solved" and curve.finished
    # every traced point is on the curve, the loop closed (numpy) and the closed form's relation
    for b in curve.branches:
        for x in b.points:
            assert abs(relation(x[0], x[6])) < 1e-9
            assert loop_gap(x) < 1e-9
    # every certified manifold box is crossed by the curve: at its midpoint the relation is
    # within its Lipschitz bound (|∂/∂θ2| ≤ 3 + 3 + 4, |∂/∂θ4| ≤ √(9 + 81)) times the half-widths
    assert len(rssr.result.manifold) > 100
    for box in rssr.result.manifold:
        lo, hi = np.asarray(box.lo), np.asarray(box.hi)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        assert abs(relation(mid[0], mid[6])) <= 10 * half[0] + math.sqrt(90) * half[6] + 1e-12
        if 0 in box.parameters:   # over θ2: the closed form's θ4 at the midpoint is in the box
            near = [math.remainder(theta4(mid[0], s) - mid[6], TWO_PI) for s in (1, -1)]
            assert min(abs(v) for v in near) <= half[6] + 1e-12
    assert store.variables[0].periodic


@pytest.mark.slow
def test_the_trace_finds_the_closed_forms_branches(rssr):
    """Δ > 0: two circuits, each reached twice by the Hooke joint: 4 closed branches, each over
    the whole turn of the crank, two on each circuit; no singular point, no turning point of O2."""
    curve = rssr.curve
    assert len(curve.branches) == 4
    assert all(b.closed for b in curve.branches)
    assert not curve.singular and not curve.unresolved
    assert not [t for t in curve.turning if t.variable == 0]
    signs = []
    for b in curve.branches:
        on = {circuit(x[0], x[6]) for x in b.points}
        assert len(on) == 1          # a branch stays on its circuit
        signs.append(on.pop())
        t2 = np.unwrap(b.points[:, 0])
        steps = np.diff(t2)
        assert np.all(steps > 0) or np.all(steps < 0)   # θ2 monotone: no turning point
        assert abs(abs(t2[-1] - t2[0]) - TWO_PI) < 1e-9   # ... and once round the whole turn
    assert sorted(signs) == [-1, -1, 1, 1]
    # the rocker's limit positions: O4's turning points are the zeros of Δ'(θ4), 2 per branch
    limits = sorted(float(t4) for _, t4 in rocker_limits())
    assert len(limits) == 4
    turning = sorted(math.remainder(t.point[6], TWO_PI) for t in curve.turning if t.variable == 6)
    assert len(turning) == 8
    assert np.allclose(turning, sorted(limits * 2), atol=1e-6)


# -- cuik plan -----------------------------------------------------------------------------------

def _on(circuit_sign: int, t2, like=None) -> np.ndarray:
    """The closed form's configuration at ``θ2`` on a circuit; of its two (the Hooke joint's cross
    either way) the one nearest to ``like`` (angles modulo 2π), or the first."""
    qs = [as_vector(q) for q in configurations_at(t2)]
    qs = [x for x in qs if circuit(x[0], x[6]) == circuit_sign]
    assert len(qs) == 2
    if like is None:
        return qs[0]
    return min(qs, key=lambda x: np.abs(np.remainder(x - like + math.pi, TWO_PI) - math.pi).max())


def _followed(start: np.ndarray, t2_goal: float, steps: int = 90) -> np.ndarray:
    """The closed form's configuration at ``t2_goal`` reached from ``start`` by continuity: the
    crank turned in small steps, each time the configuration of the circuit nearest the last."""
    x = start
    sign = circuit(start[0], start[6])
    for t2 in np.linspace(start[0], t2_goal, steps + 1)[1:]:
        y = _on(sign, mp.mpf(float(t2)), like=x)
        assert np.abs(np.remainder(y - x + math.pi, TWO_PI) - math.pi).max() < 0.2   # a small move
        x = y
    return x


@pytest.mark.slow
def test_a_path_on_one_circuit_closes_the_loop(rssr):
    start = _on(1, "0.7")
    goal = _followed(start, 2.5)
    assert loop_gap(start) < 1e-12 and loop_gap(goal) < 1e-12   # the closed form's configurations
    p = plan(rssr.store, rssr.result, rssr.curve, start, goal)
    assert p.verdict == "path", p.reason
    assert np.allclose(np.remainder(p.points[0] - start + math.pi, TWO_PI) - math.pi, 0, atol=1e-9)
    assert np.allclose(np.remainder(p.points[-1] - goal + math.pi, TWO_PI) - math.pi, 0, atol=1e-9)
    assert len(p.points) > 10
    assert max(loop_gap(x) for x in p.points) < 1e-9
    assert max(abs(relation(x[0], x[6])) for x in p.points) < 1e-9
    assert {circuit(x[0], x[6]) for x in p.points} == {1}
    for box, x, y in zip(p.boxes, p.points[:-1], p.points[1:]):   # consecutive points in a step box
        assert box is not None   # no singular point on the way
        lo, hi = (np.asarray(v) for v in box)
        for z in (x, y):
            w = z.copy()
            for j in rssr.curve.periodic:   # the turn of the angle that starts at or after lo
                w[j] = z[j] - TWO_PI * np.floor((z[j] - lo[j] + 1e-9) / TWO_PI)
            assert np.all(lo - 1e-9 <= w) and np.all(w <= hi + 1e-9)


@pytest.mark.slow
def test_the_other_cross_of_the_hooke_joint_is_another_component(rssr):
    """On one circuit, the Hooke joint's two crosses (``q1`` and ``q1 + π``: never one
    configuration) are two branches: followed by continuity once round the crank, the
    closed form's configuration comes back to itself, not to the other cross. From one
    cross to the other, no path either."""
    start = _on(1, "0.7")
    back = _followed(start, 0.7 + TWO_PI, steps=400)
    assert np.abs(np.remainder(back - start + math.pi, TWO_PI) - math.pi).max() < 1e-9
    other = _followed(start, 2.5)
    qs = [as_vector(q) for q in configurations_at("2.5") if circuit(float(q["O2"]), float(q["O4"])) == 1]
    goal = max(qs, key=lambda x: np.abs(np.remainder(x - other + math.pi, TWO_PI) - math.pi).max())
    p = plan(rssr.store, rssr.result, rssr.curve, start, goal)
    assert p.verdict == "no-path", p.reason


@pytest.mark.slow
def test_no_path_between_the_circuits(rssr):
    """The closed form's two circuits never meet (Δ > 0): the plan proves there is no path."""
    start, goal = _on(1, "0.7"), _on(-1, "2.5")
    p = plan(rssr.store, rssr.result, rssr.curve, start, goal)
    assert p.verdict == "no-path", p.reason
    assert rssr.result.status.value == "solved"
    assert p.components[0].isdisjoint(p.components[1])


@pytest.mark.slow
def test_cuik_plan_on_the_spatial_file(rssr):
    """The command on the file: the same two answers, exit 0 and 1."""
    def run(goal: str):
        proc = subprocess.run([sys.executable, "-m", "cuik", "plan", str(rssr.path), "--from",
                               "O2=0.7,O4=-0.0948,B.2=-0.27", "--to", goal, "--json"],
                              capture_output=True, text=True, cwd=ROOT, timeout=600)
        return proc.returncode, json.loads(proc.stdout)

    code, doc = run("O2=2.5,O4=-2.818")            # the other circuit (θ4 = -2.8184 at θ2 = 2.5)
    assert code == 1 and doc["verdict"] == "no-path"
    assert abs(doc["to"][6] - theta4(2.5, -1)) < 1e-9 and abs(doc["from"][6] - theta4(0.7, 1)) < 1e-9


# -- cuik singular -------------------------------------------------------------------------------

def _opts(model):
    return SolverOptions(**model.solve_options)


@pytest.mark.slow
def test_driven_by_the_crank_there_is_no_singular_configuration(tmp_path):
    """Δ(θ2) > 0 everywhere: θ2 never turns back, and the solve proves it (no box, complete)."""
    model = load_model(curve_file(tmp_path), solvable=True)
    s = singular(model.store, "output", drive=0, options=_opts(model))
    assert s.complete and s.status in ("solved", "infeasible")
    assert s.points == []
    assert all(r.sign in (-1, 1) for r in s.regular)


@pytest.mark.slow
def test_driven_by_the_rocker_the_singular_configurations_are_its_limit_positions(tmp_path):
    """The zeros of Δ'(θ4), each at its one crank angle and reached twice by the Hooke joint:
    8 configurations, each in exactly one certified box, and every box holds one."""
    truths = rocker_limit_configurations()
    assert len(truths) == 8
    model = load_model(curve_file(tmp_path), solvable=True)
    s = singular(model.store, "output", drive=6, options=_opts(model))
    assert s.complete and s.status == "solved"
    assert len(s.points) == 8 and all(p.certified for p in s.points)
    boxes = SimpleNamespace(solutions=[SimpleNamespace(lo=p.lo, hi=p.hi) for p in s.points])
    for q in truths:
        assert holds(boxes, model.store, q), q
    for p in s.points:
        one = SimpleNamespace(solutions=[SimpleNamespace(lo=p.lo, hi=p.hi)])
        assert sum(holds(one, model.store, q) for q in truths) == 1


# -- drawings: the animation and the --point curve in 3-D (no solve: the closed form's configurations)

def _closed_form_path(count: int = 8) -> np.ndarray:
    """Configurations along one circuit and one cross of the Hooke joint, by continuity."""
    x = _on(1, "0.7")
    out = [x]
    for t2 in np.linspace(0.7, 0.7 + TWO_PI, count)[1:]:
        x = _on(1, mp.mpf(float(t2)), like=x)
        out.append(x)
    return np.array(out)


def _lengths(points: dict) -> dict:
    return {body: float(np.linalg.norm(p[1] - p[0])) for body, p in points.items() if len(p) == 2}


def test_the_spatial_animation_draws_every_link_at_its_length(tmp_path):
    """Every frame draws the crank (1), the coupler from A to B (3), the rocker from its pivot to
    B (1.5), the ground from O2 to O4 (|(1.5, 2, 1)|), in 3-D, and the points meet at the joints."""
    from mechanisms.animate import animate

    mech = load_model(curve_file(tmp_path), solvable=True).extra["mechanism"]
    X = _closed_form_path()
    anim = animate(mech, X, tmp_path / "rssr.gif", title="rssr")
    assert (tmp_path / "rssr.gif").stat().st_size > 0
    assert len(anim.drawn) == len(X)
    for x, d in zip(anim.configurations, anim.drawn):
        assert all(p.shape[1] == 3 for k, p in d.items() if k != "__segments__")
        lengths = _lengths(d)
        assert math.isclose(lengths["crank"], 1, abs_tol=1e-9)
        assert math.isclose(lengths["coupler"], 3, abs_tol=1e-9)
        assert math.isclose(lengths["rocker"], 1.5, abs_tol=1e-9)
        assert math.isclose(lengths["ground"], math.sqrt(1.5 ** 2 + 4 + 1), abs_tol=1e-9)
        a = np.array([math.cos(x[0]), math.sin(x[0]), 0.0])                             # the closed form's A
        b = np.array([1.5, 2 - 1.5 * math.sin(x[6]), 1 + 1.5 * math.cos(x[6])])      # ... and B
        for body, ends in (("crank", [np.zeros(3), a]), ("coupler", [a, b]), ("rocker", [b, [1.5, 2, 1]])):
            drawn = d[body]
            assert all(min(np.abs(q - e).max() for q in drawn) < 1e-9 for e in ends), (body, drawn, ends)


def test_the_curve_of_a_point_of_a_spatial_linkage_is_in_3d(tmp_path):
    """``--point coupler:0,0,3`` is the ball end B: its curve, in 3-D, is the closed form's B."""
    from mechanisms.trace_cli import coupler_curves, parse_point

    mech = load_model(curve_file(tmp_path), solvable=True).extra["mechanism"]
    X = _closed_form_path()
    link, point = parse_point("coupler:0,0,3", mech)
    (c,) = coupler_curves(mech, SimpleNamespace(branches=[SimpleNamespace(points=X)]), link, point)
    assert c.shape == (len(X), 3)
    b = np.array([[1.5, 2 - 1.5 * math.sin(t4), 1 + 1.5 * math.cos(t4)] for t4 in X[:, 6]])
    assert np.abs(c - b).max() < 1e-9


def _drawn(segments, u, v) -> bool:
    """True when one of the drawn ``segments`` joins ``u`` and ``v`` (either way)."""
    return any(min(np.abs(p - u).max() + np.abs(q - v).max(), np.abs(p - v).max() + np.abs(q - u).max()) < 1e-9
               for p, q in segments)


def test_the_plot_of_the_rssr_draws_the_rocker_to_its_end():
    """``cuik solve rssr.toml --plot``: in each panel a line from A to B (the coupler, 3 long)
    and one from B to the rocker's pivot (1.5): the rocker's end B was once not drawn."""
    from cuik import solve
    from cuik.app.plotting import pyplot
    from mechanisms.plot import _modes_figure

    model = load_model(RSSR)
    mech = model.extra["mechanism"]
    result = solve(model.store, **model.solve_options)
    plt = pyplot()
    fig = _modes_figure(plt, mech, list(result.solutions))
    try:
        panels = [ax for ax in fig.axes if ax.lines]
        assert len(panels) == len(result.solutions) == 4
        for ax, c in zip(panels, result.solutions):
            x = 0.5 * (np.asarray(c.lo) + np.asarray(c.hi))
            t4 = x[5]
            a = np.array([math.cos(0.7), math.sin(0.7), 0.0])
            b = np.array([1.5, 2 - 1.5 * math.sin(t4), 1 + 1.5 * math.cos(t4)])
            pivot = np.array([1.5, 2.0, 1.0])
            segments = []
            for line in ax.lines:
                xs, ys, zs = line.get_data_3d()
                pts = np.column_stack([xs, ys, zs])
                segments += [(p, q) for p, q in zip(pts[:-1], pts[1:])]
            assert _drawn(segments, a, b), "the coupler A-B"
            assert _drawn(segments, b, pivot), "the rocker B-O4"
            assert _drawn(segments, np.zeros(3), a), "the crank O2-A"
    finally:
        plt.close(fig)
