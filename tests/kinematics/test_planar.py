"""The planar loop contractor: the two laws of a contractor, and the tight rotation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik.kinematics import Elementary as E
from cuik.kinematics import inverse
from cuik.kinematics.planar_loop import PlanarLoop
from cuik.kinematics.se2 import arg_box, intersect_mod_2pi, mcos_nsin


def compose(a, b):
    t, x, y = a
    u, p, q = b
    return (t + u, x + math.cos(t) * p - math.sin(t) * q, y + math.sin(t) * p + math.cos(t) * q)


def invert(a):
    t, x, y = a
    return (-t, -(math.cos(t) * x + math.sin(t) * y), -(-math.sin(t) * x + math.cos(t) * y))


def random_loop(rng, m):
    """A loop of m links (x, y, θ), some run backwards, whose values close it exactly."""
    links = [(rng.uniform(-3, 3), rng.uniform(-5, 5), rng.uniform(-5, 5)) for _ in range(m - 1)]
    dirs = rng.integers(0, 2, size=m).astype(bool)
    p = (0.0, 0.0, 0.0)
    for lk, d in zip(links, dirs[:-1]):
        p = compose(p, lk if d else invert(lk))
    links.append(invert(p) if dirs[-1] else p)
    chain, truth = [], {}
    for i, ((t, x, y), d) in enumerate(zip(links, dirs)):
        truth.update({f"x{i}": x, f"y{i}": y, f"t{i}": t})
        lk = (E("Tx", f"x{i}"), E("Ty", f"y{i}"), E("Rz", f"t{i}"))
        chain.extend(lk if d else inverse(lk))
    names = list(truth)
    return chain, {n: i for i, n in enumerate(names)}, np.array([truth[n] for n in names])


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 10 ** 6), m=st.integers(2, 7), scale=st.floats(1e-4, 1.0),
       reduction=st.booleans(), starts=st.sampled_from(["rotations", "all", "first"]))
def test_never_removes_a_point_of_the_loop_and_never_enlarges(seed, m, scale, reduction, starts):
    rng = np.random.default_rng(seed)
    chain, index, truth = random_loop(rng, m)
    w = rng.uniform(0, scale, size=len(truth))
    off = rng.uniform(-1, 1, size=len(truth)) * w
    lo, hi = (truth + off - w)[None], (truth + off + w)[None]
    nlo, nhi = PlanarLoop(chain, index, reduction=reduction, starts=starts).contract(lo, hi)
    assert np.all(nlo[0] <= truth) and np.all(truth <= nhi[0])
    assert np.all(nlo >= lo) and np.all(nhi <= hi)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10 ** 6), m=st.integers(3, 7))
def test_every_start_is_never_wider_than_the_first_and_keeps_the_truth(seed, m):
    """One pass from every frame of the cycle (intersected) against one pass from
    the first: the targets are subsets, and the truth stays in them."""
    rng = np.random.default_rng(seed)
    chain, index, truth = random_loop(rng, m)
    w = rng.uniform(0.01, 0.3, size=len(truth))
    lo, hi = (truth - w)[None], (truth + w)[None]
    first = PlanarLoop(chain, index, starts="first")
    every = PlanarLoop(chain, index)
    flo, fhi, _ = first.targets(lo, hi)
    elo, ehi, bad = every.targets(lo, hi)
    assert not bad.any()
    assert np.all(elo >= flo - 1e-12) and np.all(ehi <= fhi + 1e-12)
    vals = every._values(truth[None], truth[None])[0][:, 0]
    assert np.all(elo[:, 0] <= vals + 1e-9) and np.all(vals <= ehi[:, 0] + 1e-9)


def test_every_start_tightens_a_long_loop():
    # a loop of six links, the last one loose in x and y: the starts inside the
    # cycle group the rotations differently and narrow it further than the first
    rng = np.random.default_rng(1)
    chain, index, truth = random_loop(rng, 6)
    w = np.full(len(truth), 0.05)
    w[-3:-1] = 1.0
    lo, hi = (truth - w)[None], (truth + w)[None]
    a = PlanarLoop(chain, index, starts="first").contract(lo, hi)
    b = PlanarLoop(chain, index).contract(lo, hi)
    assert np.sum(b[1] - b[0]) < np.sum(a[1] - a[0])
    assert np.all(b[0][0] <= truth) and np.all(truth <= b[1][0])


def test_contracts_a_loose_variable_to_the_others():
    # Tx(a) Rz(t) Tx(b) Rz(-t) ... : a + b = 0 when the rotation is exact
    chain = [E("Tx", "a"), E("Tx", "b", -1)]
    lo, hi = PlanarLoop(chain, {"a": 0, "b": 1}).contract(np.array([[0.0, 1.5]]), np.array([[2.0, 3.0]]))
    assert lo[0, 0] == pytest.approx(1.5) and hi[0, 1] == pytest.approx(2.0)


def test_rotation_rule_modulo_two_pi():
    chain = [E("Rz", "a"), E("Rz", "b")]
    lo, hi = PlanarLoop(chain, {"a": 0, "b": 1}).contract(np.array([[3.0, 3.0]]), np.array([[3.5, 3.4]]))
    # a + b = 2π: a ∈ [2π - 3.4, 2π - 3] ∩ [3, 3.5]
    assert lo[0, 0] == pytest.approx(3.0) and hi[0, 0] == pytest.approx(2 * math.pi - 3.0, abs=1e-12)


def test_an_inconsistent_loop_empties_the_box():
    chain = [E("Tx", "a"), E("Tx", "b", -1)]
    lo, hi = PlanarLoop(chain, {"a": 0, "b": 1}).contract(np.array([[0.0, 2.0]]), np.array([[1.0, 3.0]]))
    assert np.any(lo > hi)


def test_inactive_loop_is_the_identity():
    loop = PlanarLoop([E("Tx", "a"), E("Tx", "b", -1)], {"a": 0, "b": 1})
    loop.active = False
    lo, hi = loop.contract(np.array([[0.0, 2.0]]), np.array([[1.0, 3.0]]))
    assert lo.tolist() == [[0.0, 2.0]] and hi.tolist() == [[1.0, 3.0]]


@settings(max_examples=200, deadline=None)
@given(m=st.floats(-10, 10), dm=st.floats(0, 3), n=st.floats(-10, 10), dn=st.floats(0, 3),
       t=st.floats(-20, 20), dt=st.floats(0, 7))
def test_mcos_nsin_encloses_and_is_tight(m, dm, n, dn, t, dt):
    lo, hi = mcos_nsin(np.array(m), np.array(m + dm), np.array(n), np.array(n + dn),
                       np.array(t), np.array(t + dt))
    rng = np.random.default_rng(0)
    mm = np.concatenate([[m, m + dm], rng.uniform(m, m + dm, 40)])
    nn = np.concatenate([[n, n + dn], rng.uniform(n, n + dn, 40)])
    tt = np.concatenate([[t, t + dt], rng.uniform(t, t + dt, 200)])
    grid = mm[:, None, None] * np.cos(tt)[None, None, :] + nn[None, :, None] * np.sin(tt)[None, None, :]
    assert lo <= grid.min() and grid.max() <= hi
    # tight: never wider than the plain [m]cos[θ] + [n]sin[θ], at the corners the exact range
    if dm == 0 and dn == 0:
        dense = np.linspace(t, t + dt, 20001)
        f = m * np.cos(dense) + n * np.sin(dense)
        slack = math.hypot(m, n) * (dt / 20000) ** 2 + 1e-9
        assert f.min() - slack <= lo and hi <= f.max() + slack


def test_intersect_mod_2pi_and_arg_box():
    lo, hi = intersect_mod_2pi(np.array(6.0), np.array(6.5), np.array(-0.5), np.array(0.1))
    assert lo == pytest.approx(6.0) and hi == pytest.approx(2 * math.pi + 0.1)
    lo, hi = intersect_mod_2pi(np.array(1.0), np.array(2.0), np.array(3.0), np.array(4.0))
    assert lo > hi
    a, b, known = arg_box(np.array(-2.0), np.array(-1.0), np.array(-0.5), np.array(0.5))
    assert known and a <= math.atan2(0.5, -1.0) <= b and (b - a) < 1.0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10 ** 6), m=st.integers(1, 9), scale=st.floats(0.0, 0.3))
def test_chain_products_enclose_every_point(seed, m, scale):
    """The prefix and suffix products of se2, in both arithmetics, hold the numeric
    products ``E_0 ⋯ E_{k-1}`` and ``E_k ⋯ E_{n-1}`` of points of the parameter box."""
    from cuik.kinematics.se2 import matrix_products, pose_products
    rng = np.random.default_rng(seed)
    kind = rng.integers(0, 3, size=m)
    mid = rng.uniform(-4, 4, size=(m, 1))
    vlo, vhi = mid - scale, mid + scale
    (pp, ps), (mp, ms) = pose_products(kind, vlo, vhi), matrix_products(kind, vlo, vhi)
    for _ in range(20):
        v = rng.uniform(vlo, vhi)[:, 0]
        elems = [(0.0, v[k], 0.0) if kind[k] == 0 else (0.0, 0.0, v[k]) if kind[k] == 1 else (v[k], 0.0, 0.0)
                 for k in range(m)]
        for k in range(m + 1):
            pre, suf = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            for e in elems[:k]:
                pre = compose(pre, e)
            for e in elems[k:]:
                suf = compose(suf, e)
            for (t, x, y), pose, mat in ((pre, pp, mp), (suf, ps, ms)):
                tol = 1e-9
                assert pose[0][k, 0] - tol <= t <= pose[1][k, 0] + tol
                assert pose[2][k, 0] - tol <= x <= pose[3][k, 0] + tol
                assert pose[4][k, 0] - tol <= y <= pose[5][k, 0] + tol
                assert mat[0][k, 0] - tol <= t <= mat[1][k, 0] + tol
                assert mat[10][k, 0] - tol <= x <= mat[11][k, 0] + tol
                assert mat[12][k, 0] - tol <= y <= mat[13][k, 0] + tol
