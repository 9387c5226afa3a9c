"""The ``spatial`` parallel robots (issue 22, item 1): Dietmaier's Stewart–Gough platform,
a 3-RPS and a Delta robot, each checked against independent truth: the published data
and counts, closed forms, and forward computation in plain numpy."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from cuik import solve
from cuik.app.loading import load_model
from cuik.core.errors import ModelError
from mechanisms.spatial import build
from tests.helpers.paths import MODELS, ROOT

STEWART = MODELS / "spatial" / "stewart-dietmaier.toml"
RPS = MODELS / "spatial" / "3rps.toml"
RPS16 = MODELS / "spatial" / "3rps-16.toml"
DELTA = MODELS / "spatial" / "delta.toml"


def _solved(path, **overrides):
    model = load_model(path)
    opts = dict(model.solve_options)
    opts.update(overrides)
    return model, model.extra["robot"], solve(model.store, **opts)


def _mid(cluster):
    return (np.asarray(cluster.lo) + np.asarray(cluster.hi)) / 2


def _pose(robot, x):
    """The rigid motion ``(R, p)`` that carries the platform points onto the solution's (Kabsch),
    and the largest distance between the moved platform and the solution's points."""
    b = np.array(robot.platform, dtype=float)
    q = robot.platform_points(x)
    bc, qc = b.mean(axis=0), q.mean(axis=0)
    u, _, vt = np.linalg.svd((q - qc).T @ (b - bc))
    r = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt  # the nearest proper rotation
    p = qc - r @ bc
    return r, p, float(np.max(np.abs(b @ r.T + p - q)))


def _legs(robot, r, p):
    """Leg lengths ``|p + R b_i - a_i|`` of the pose ``(R, p)``, in numpy."""
    a, b = np.array(robot.base, dtype=float), np.array(robot.platform, dtype=float)
    return np.linalg.norm(b @ r.T + p - a, axis=1)


# -- Dietmaier's platform: the data ------------------------------------------------------

def _bch_numbers():
    return [float(v) for v in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", (ROOT / "benchmarks" / "ibex" /
                                                                       "Dietmaier.bch").read_text())]


def test_dietmaier_data_are_the_bch_numbers():
    """The model's numbers reproduce IBEX's Dietmaier.bch: sphere centres, squared leg lengths
    and squared platform distances to the bch's 10 digits, points 5 and 6 as its affine combinations."""
    robot = load_model(STEWART).extra["robot"]
    text = (ROOT / "benchmarks" / "ibex" / "Dietmaier.bch").read_text()
    a = np.array(robot.base, dtype=float)
    b = np.array(robot.platform, dtype=float)
    lengths = np.array(robot.lengths, dtype=float)
    consts = [float(c) for c in re.findall(r"- ?(\d\.\d+)=0;", text)]
    assert len(consts) == 12
    assert np.allclose(lengths[:4] ** 2, consts[:4], atol=5e-10)
    assert np.allclose(lengths[4:] ** 2, consts[10:], atol=5e-10)
    dist = [np.sum((b[i] - b[j]) ** 2) for i, j in itertools.combinations(range(4), 2)]
    assert np.allclose(dist, consts[4:10], atol=5e-10)
    for centre in ("1.107915", "0.549094", "0.756063", "0.735077", "0.223935", "0.525991",
                   "0.514188", "0.526063", "0.368418", "0.590473", "0.094733", "0.205018"):
        assert centre in text
    assert np.allclose(a[1:4], [[1.107915, 0, 0], [0.549094, 0.756063, 0], [0.735077, -0.223935, 0.525991]])
    lam5 = [-1.574393890, 4.739721238, -2.242096748, 0.07676939964]
    lam6 = [1.520253264, -1.048484327, 0.2758935157, 0.2523375480]
    assert np.allclose(np.array(lam5) @ b[:4], b[4], atol=5e-9)
    assert np.allclose(np.array(lam6) @ b[:4], b[5], atol=5e-9)
    # the orientation of the bch's 40 assembly modes (docs/engine.md: 40 with det < 0)
    assert np.linalg.det(b[1:4] - b[0]) < 0


def _numeric_mode(robot, seed, mirror=False):
    """One assembly mode by Newton from a random pose (scipy), independent of cuik; with
    ``mirror``, one of the platform's mirror image (``b`` with ``z`` turned over)."""
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation

    a, b = np.array(robot.base, dtype=float), np.array(robot.platform, dtype=float)
    if mirror:
        b = b * np.array([1.0, 1.0, -1.0])
    lengths = np.array(robot.lengths, dtype=float)

    def f(v):
        r = Rotation.from_rotvec(v[:3]).as_matrix()
        return np.linalg.norm(b @ r.T + v[3:] - a, axis=1) - lengths

    rng = np.random.default_rng(seed)
    for _ in range(200):
        fit = least_squares(f, np.concatenate([rng.normal(size=3), rng.normal(size=3) * 0.7]), xtol=1e-15,
                            ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(fit.fun)) < 1e-12:
            r = Rotation.from_rotvec(fit.x[:3]).as_matrix()
            return r, fit.x[3:]
    raise AssertionError("no mode found")


def test_stewart_finds_a_numerical_mode_in_a_small_range():
    """A mode found by least squares from a random pose: the model with the ranges of its
    unknowns cut to ±0.02 around it holds exactly one solution, certified, at that mode."""
    robot = load_model(STEWART).extra["robot"]
    r, p = _numeric_mode(robot, seed=5)
    b = np.array(robot.platform, dtype=float)
    x = robot.unknowns(b @ r.T + p)
    names = robot.store.names
    text = STEWART.read_text() + "\n[ranges]\n" + "".join(
        f"{n} = [{float(v) - 0.02!r}, {float(v) + 0.02!r}]\n" for n, v in zip(names, x))
    data = __import__("tomllib").loads(text)
    small = build(Path("small.toml"), data)
    result = solve(small.store, relax=True)
    assert result.status.value == "solved"
    assert len(result.solutions) == 1 and result.solutions[0].certified
    mid = _mid(result.solutions[0])
    assert np.max(np.abs(mid - x)) < 1e-8
    rr, pp, misfit = _pose(small, mid)
    assert misfit < 1e-9 and np.linalg.det(rr) > 0
    assert np.allclose(_legs(small, rr, pp), np.array(robot.lengths, dtype=float), atol=1e-9)


def _mode_points(robot, seed, mirror=False):
    r, p = _numeric_mode(robot, seed, mirror)
    b = np.array(robot.platform, dtype=float)
    return (b * np.array([1.0, 1.0, -1.0]) if mirror else b) @ r.T + p


def _with_ranges(text, ranges):
    data = __import__("tomllib").loads(text + "\n[ranges]\n" + "".join(
        f"{n} = [{float(lo)!r}, {float(hi)!r}]\n" for n, (lo, hi) in ranges.items()))
    return build(Path("small.toml"), data)


def test_stewart_initial_box_holds_every_mode():
    """The initial box (each frame point within its leg's sphere, each difference within the
    platform's distance) holds the unknowns of modes found by least squares, strictly."""
    robot = load_model(STEWART).extra["robot"]
    lo, hi = robot.store.initial_box()
    for seed in range(6):
        x = robot.unknowns(_mode_points(robot, seed))
        assert np.all(lo < x) and np.all(x < hi)
        assert np.allclose(robot.platform_points(x), _mode_points(robot, seed), atol=1e-12)


def test_stewart_ranges_of_point_coordinates():
    """``[ranges]`` names the coordinates of any platform point (the unknowns of the earlier
    formulation, x3 ... z5 and nx, ny, nz, among them): around a mode, one certified solution, there."""
    robot = load_model(STEWART).extra["robot"]
    q = _mode_points(robot, seed=5)
    ranges = {f"{c}{i + 1}": (q[i][k] - 0.02, q[i][k] + 0.02) for i in range(6) for k, c in enumerate("xyz")}
    o, j, k = robot.chosen[:3]
    n = np.cross(q[j] - q[o], q[k] - q[o])
    ranges.update({f"n{c}": (n[t] - 0.02, n[t] + 0.02) for t, c in enumerate("xyz")})
    small = _with_ranges(STEWART.read_text(), ranges)
    assert any(e.relation == "<=" for e in small.store.equations)
    result = solve(small.store, relax=True)
    assert result.status.value == "solved"
    assert len(result.solutions) == 1 and result.solutions[0].certified
    assert np.max(np.abs(small.platform_points(_mid(result.solutions[0])) - q)) < 1e-8


def test_stewart_mirrored_platform_is_no_solution():
    """A mode of the platform's mirror image keeps every leg length and distance, and the
    orientation equations refuse it: around it the solver proves that there is no solution."""
    robot = load_model(STEWART).extra["robot"]
    q = _mode_points(robot, seed=3, mirror=True)
    a, b = np.array(robot.base, dtype=float), np.array(robot.platform, dtype=float)
    assert np.allclose(np.linalg.norm(q - a, axis=1), np.array(robot.lengths, dtype=float), atol=1e-9)
    for i, j in itertools.combinations(range(6), 2):
        assert abs(np.linalg.norm(q[i] - q[j]) - np.linalg.norm(b[i] - b[j])) < 1e-9
    x = robot.unknowns(q)
    small = _with_ranges(STEWART.read_text(), {n: (v - 0.02, v + 0.02) for n, v in zip(robot.store.names, x)})
    result = solve(small.store, relax=True)
    assert result.status.value == "infeasible"


@pytest.mark.slow
def test_dietmaier_forty_modes():
    """Dietmaier's 40 assembly modes (the published count), each certified once; at each box's
    midpoint the platform is a rigid, unmirrored copy of its design and numpy's leg lengths are
    the published ones; no two boxes hold one pose."""
    model, robot, result = _solved(STEWART)
    assert result.status.value == "solved"
    assert len(result.solutions) == 40
    assert all(c.certified for c in result.solutions)
    poses = []
    for cluster in result.solutions:
        r, p, misfit = _pose(robot, _mid(cluster))
        assert misfit < 1e-9
        assert np.linalg.det(r) > 0
        assert np.allclose(_legs(robot, r, p), np.array(robot.lengths, dtype=float), atol=1e-9)
        poses.append(np.concatenate([r.ravel(), p]))
    poses = np.array(poses)
    gaps = [np.max(np.abs(poses[i] - poses[j])) for i, j in itertools.combinations(range(40), 2)]
    assert min(gaps) > 1e-6


# -- the 3-RPS ------------------------------------------------------------------------------

T = sp.symbols("t1 t2 t3")


def _rps_pair(robot, i, j):
    """``|P_i - P_j|² = d_ij²`` in the half-angle tangents ``t_i, t_j`` of the legs' turns in
    their planes (``P_i = a_i + ρ_i (cos θ_i w_i + sin θ_i k)``), times ``(1 + t_i²)(1 + t_j²)``:
    a polynomial of degree 2 in each, exact rationals."""
    a = [sp.Matrix([sp.Rational(c) for c in p]) for p in robot.base]
    b = [sp.Matrix([sp.Rational(c) for c in p]) for p in robot.platform]
    rho = [sp.Rational(v) for v in robot.lengths]

    def w(k):
        u = [sp.Rational(c) for c in robot.axes[k]]
        assert u[2] == 0
        return sp.Matrix([u[1], -u[0], 0]) / sp.sqrt(u[0] ** 2 + u[1] ** 2)

    ti, tj = T[i], T[j]
    ab = a[i] - a[j]
    d2 = (b[i] - b[j]).dot(b[i] - b[j])
    ci, si, cj, sj = 1 - ti**2, 2 * ti, 1 - tj**2, 2 * tj
    ni, nj = 1 + ti**2, 1 + tj**2
    kz = sp.Matrix([0, 0, 1])
    e = ((ab.dot(ab) + rho[i] ** 2 + rho[j] ** 2 - d2) * ni * nj
         + 2 * rho[i] * (ab.dot(w(i)) * ci + ab.dot(kz) * si) * nj
         - 2 * rho[j] * (ab.dot(w(j)) * cj + ab.dot(kz) * sj) * ni
         - 2 * rho[i] * rho[j] * (w(i).dot(w(j)) * ci * cj + si * sj))
    return sp.expand(e)


def _rps_polynomial(robot):
    """The elimination of ``t2`` and ``t3`` (resultants): a polynomial of degree 16 in ``t1``
    (Kim & Park's bound) with rational coefficients, and the three pair equations."""
    f12, f23, f31 = _rps_pair(robot, 0, 1), _rps_pair(robot, 1, 2), _rps_pair(robot, 2, 0)
    h = sp.Poly(sp.resultant(f12, sp.resultant(f23, f31, T[2]), T[1]), T[0])
    assert h.degree() == 16 and h.domain == sp.QQ
    return h, (f12, f23, f31)


def _rps_reference(robot):
    """Every real assembly mode of the 3-RPS, by elimination (:func:`_rps_polynomial`) and
    back-substitution, as the three platform points."""
    h, (f12, f23, f31) = _rps_polynomial(robot)
    modes = []
    for t1 in h.real_roots():
        x1 = float(t1.evalf(30))
        for r2 in np.roots([float(c) for c in sp.Poly(f12.subs(T[0], x1), T[1]).all_coeffs()]):
            if abs(r2.imag) > 1e-7:
                continue
            for r3 in np.roots([float(c) for c in sp.Poly(f23.subs(T[1], r2.real), T[2]).all_coeffs()]):
                if abs(r3.imag) < 1e-7 and abs(float(f31.subs({T[2]: r3.real, T[0]: x1}))) < 1e-6:
                    modes.append((x1, r2.real, r3.real))
    pts = []
    for t in modes:
        p = []
        for k, tk in enumerate(t):
            u = np.array(robot.axes[k], dtype=float)
            w = np.array([u[1], -u[0], 0.0]) / np.hypot(u[0], u[1])
            th = 2 * np.arctan(tk)
            p.append(np.array(robot.base[k], dtype=float) + float(robot.lengths[k]) * (
                np.cos(th) * w + np.sin(th) * np.array([0.0, 0.0, 1.0])))
        pts.append(np.concatenate(p))
    out = []
    for p in pts:  # a double root of the elimination is one mode
        if all(np.max(np.abs(p - q)) > 1e-6 for q in out):
            out.append(p)
    return out


@pytest.mark.parametrize("path, count", [(RPS, 12), (RPS16, 16)], ids=["3rps", "3rps-16"])
def test_rps_modes_match_the_elimination(path, count):
    """Every real assembly mode of the shipped 3-RPS designs, one certified cluster each, at the
    modes the degree-16 elimination gives; each box's midpoint keeps its legs' lengths and
    planes and the platform's shape. ``3rps-16`` has 16, the degree: every solution real."""
    model, robot, result = _solved(path)
    assert result.status.value == "solved"
    h, _ = _rps_polynomial(robot)
    assert h.is_sqf and h.count_roots() == count  # exact (Sturm): `count` real roots, all simple
    reference = _rps_reference(robot)
    assert len(reference) == count == len(result.solutions)
    assert all(c.certified for c in result.solutions)
    for ref in reference:
        hits = [c for c in result.solutions if np.max(np.abs(_mid(c) - ref)) < 1e-7]
        assert len(hits) == 1
    a, b = np.array(robot.base, dtype=float), np.array(robot.platform, dtype=float)
    for c in result.solutions:
        q = robot.platform_points(_mid(c))
        assert np.allclose(np.linalg.norm(q - a, axis=1), np.array(robot.lengths, dtype=float), atol=1e-9)
        assert np.allclose(np.sum((q - a) * np.array(robot.axes, dtype=float), axis=1), 0, atol=1e-9)
        for i, j in itertools.combinations(range(3), 2):
            assert abs(np.linalg.norm(q[i] - q[j]) - np.linalg.norm(b[i] - b[j])) < 1e-9


def test_rps16_modes_are_mirror_pairs_through_the_base():
    """The base of ``3rps-16`` lies in z = 0 with its axes in that plane, so the mirror image of a
    mode through it is a mode (the polynomial in ``t1`` is even): 8 with the whole platform above
    the base and 8 below; ``ranges.z1 = [0, 3]`` keeps the 8 above, certified. The polynomial
    is irreducible over the rationals: no factor of lower degree to count instead."""
    h, _ = _rps_polynomial(load_model(RPS16).extra["robot"])
    t1 = T[0]
    assert sp.expand(h.as_expr().subs(t1, -t1) - h.as_expr()) == 0
    assert [(g.degree(), m) for g, m in h.factor_list()[1]] == [(16, 1)]
    model, robot, result = _solved(RPS16)
    z = np.array([robot.platform_points(_mid(c))[:, 2] for c in result.solutions])
    assert sorted(np.sign(z).sum(axis=1)) == [-3] * 8 + [3] * 8
    for c in result.solutions:
        q = robot.platform_points(_mid(c)) * [1, 1, -1]
        assert sum(np.max(np.abs(robot.platform_points(_mid(d)) - q)) < 1e-9 for d in result.solutions) == 1
    data = __import__("tomllib").loads(RPS16.read_text() + "\n[ranges]\nz1 = [0, 3]\n")
    upper = solve(build(Path("3rps-16.toml"), data).store, relax=True)
    assert len(upper.solutions) == 8 and all(c.certified for c in upper.solutions)
    assert all(_mid(c)[2] > 0 for c in upper.solutions)


# -- the Delta robot --------------------------------------------------------------------

def _three_spheres(c, r):
    """The (at most two) points at distance ``r`` from the three centres ``c`` (trilateration)."""
    ex = (c[1] - c[0]) / np.linalg.norm(c[1] - c[0])
    i = ex @ (c[2] - c[0])
    ey = c[2] - c[0] - i * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    d = np.linalg.norm(c[1] - c[0])
    j = ey @ (c[2] - c[0])
    x = d / 2  # equal radii: the first two spheres meet in the plane x = d/2
    y = (i * i + j * j - 2 * i * x) / (2 * j)
    z2 = r * r - x * x - y * y
    assert z2 > 0
    return [c[0] + x * ex + y * ey + s * np.sqrt(z2) * ez for s in (1, -1)]


def test_delta_two_positions_by_the_closed_form():
    """Two platform positions (the published count: three spheres meet in two points), at the
    trilateration's, one above the base and one below."""
    model, robot, result = _solved(DELTA)
    centres = robot.elbows() - np.array(robot.platform, dtype=float)
    reference = _three_spheres(centres, float(robot.forearm))
    assert len(result.solutions) == 2 and all(c.certified for c in result.solutions)
    for ref in reference:
        assert sum(np.max(np.abs(_mid(c) - ref)) < 1e-9 for c in result.solutions) == 1
    assert sorted(np.sign([ref[2] for ref in reference])) == [-1, 1]


def test_delta_working_mode_by_its_range():
    """``ranges.z = [-2, 0]`` keeps the mode below the base only."""
    data = __import__("tomllib").loads(DELTA.read_text() + "\n[ranges]\nz = [-2, 0]\n")
    robot = build(Path("delta.toml"), data)
    result = solve(robot.store)
    assert len(result.solutions) == 1 and _mid(result.solutions[0])[2] < 0


# -- bad input --------------------------------------------------------------------------

@pytest.mark.parametrize("change, field", [
    ({"legs": "SSS"}, "legs"),
    ({"lengths": [1, 2]}, "lengths"),
    ({"ranges": {"w1": [0, 1]}}, "ranges.w1"),
    ({"ranges": {"x1": [5, 6]}}, "ranges.x1"),
    ({"wheels": 3}, "wheels"),
])
def test_spatial_bad_input(change, field):
    data = __import__("tomllib").loads(STEWART.read_text())
    data.update(change)
    with pytest.raises(ModelError) as err:
        build(Path("m.toml"), data)
    assert field in str(err.value)


@pytest.mark.parametrize("frame", [[1, 1, 2, 3], [1, 2, 3], [0, 1, 2, 3], [1, 2, 3, 7], "1234"])
def test_spatial_bad_frame(frame):
    """``platform.frame`` names 3 or 4 different platform points (four when the platform has
    four off one plane)."""
    data = __import__("tomllib").loads(STEWART.read_text())
    data["platform"]["frame"] = frame
    with pytest.raises(ModelError) as err:
        build(Path("m.toml"), data)
    assert "platform.frame" in str(err.value)


def test_spatial_default_frame_is_a_wide_tetrahedron():
    """Without ``frame`` the four unknown points give the others by small affine coefficients."""
    data = __import__("tomllib").loads(STEWART.read_text())
    del data["platform"]["frame"]
    robot = build(Path("m.toml"), data)
    b = np.array(robot.platform, dtype=float)
    quad = robot.chosen
    m = np.vstack([b[quad].T, np.ones(4)])
    for i in set(range(6)) - set(quad):
        assert np.abs(np.linalg.solve(m, np.append(b[i], 1.0))).sum() < 2


def test_spatial_solve_cli_runs_the_delta():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "cuik", "solve", str(DELTA)], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "2 solution clusters, 2 certified" in out.stdout
