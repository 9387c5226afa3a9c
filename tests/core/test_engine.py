"""The compiled engine's fused operations against their numpy references, on random input.

:mod:`tests.core.test_kernel` compares the tape (forward, backward, HC4) operation by
operation and :mod:`tests.core.test_interval` the scalar operations against mpmath.
Here the operations that work on a whole store at once, each against its naive numpy
twin of ``tests/helpers/reference_engine.py``: the propagation to a fixpoint, CID
shaving, one interval Newton step (Hansen-Sengupta and Krawczyk) and the SE(2) suffix
scan of the planar loop contractor (``tests/helpers/se2_reference.py``). Each must keep
a planted solution and never grow a box (both of them: a reference that lost the root
would fail as well); the suffix scan must contain numpy's; and the whole compiled search must count the reference loop's
solutions (``tests/helpers/reference_search.py``) where both certify every cluster.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cuik.core.cid import CIDShaving
from cuik.core.newton import HansenSengupta, Krawczyk
from cuik.core.propagate import Propagator
from cuik.core.store import ConstraintStore
from cuik.kinematics import se2, se2_kernel
from tests.helpers import reference_engine as ref
from tests.helpers import reference_interval as iv
from tests.helpers import se2_reference

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def planted(draw, n_range=(2, 3)):
    """A square system ``f_i(x) = Σ_j A_ij (x_j - p_j) + B_i (x_i - p_i)² + c_i (sin x_k - sin p_k)``
    (``k = i + 1 mod n``) with the root ``p``, as ``(store, exprs, p)``, and a batch of
    boxes around ``p``, with one more anywhere (it may hold no root)."""
    n = draw(st.integers(*n_range))
    # multiples of 1/64: the root is exactly a float, so that a point box at it holds it
    # (at a decimal such as 1.656 the float is not the root, and the box is rightly emptied)
    vals = st.integers(-128, 128).map(lambda k: k / 64)
    p = [draw(vals) for _ in range(n)]
    store = ConstraintStore()
    xs = [store.add_variable(f"x{j}", -10, 10) for j in range(n)]
    P = [sp.Rational(v) for v in p]
    exprs = []
    for i in range(n):
        k = (i + 1) % n
        f = sum(draw(st.integers(-3, 3)) * (xs[j] - P[j]) for j in range(n))
        f += draw(st.integers(-2, 2)) * (xs[i] - P[i]) ** 2 + draw(st.integers(-2, 2)) * (sp.sin(xs[k]) - sp.sin(P[k]))
        exprs.append(f if f != 0 else xs[i] - P[i])
        store.add_equation(exprs[-1])
    B = draw(st.integers(1, 4))
    half = st.one_of(st.sampled_from([0.0, 1e-9, 0.5, 3.0]), st.floats(0.0, 2.0))
    lo = np.array([[p[j] - draw(half) for j in range(n)] for _ in range(B)])
    hi = np.array([[p[j] + draw(half) for j in range(n)] for _ in range(B)])
    shift = draw(st.floats(-3.0, 3.0))
    lo = np.vstack([lo, lo[:1] + shift])
    hi = np.vstack([hi, hi[:1] + shift])
    return store, exprs, np.array(p), lo, hi


def _holds(lo, hi, p):
    """Per box: does it hold the point ``p``."""
    return np.all(lo <= p, axis=1) & np.all(p <= hi, axis=1)


def _check(lo, hi, out_lo, out_hi, p, what):
    """The root kept wherever it was held, no box grown."""
    held = _holds(lo, hi, p)
    assert np.all(_holds(out_lo, out_hi, p)[held]), (what, p, lo, hi, out_lo, out_hi)
    alive = ~np.any(out_lo > out_hi, axis=1)
    assert np.all(out_lo[alive] >= lo[alive]) and np.all(out_hi[alive] <= hi[alive]), what


@SETTINGS
@given(system=planted(), grouped=st.booleans())
def test_compiled_propagation_keeps_the_root_and_never_grows(system, grouped):
    store, exprs, p, lo, hi = system
    prop = Propagator.from_store(store, grouped=grouped)
    assert prop.fused(lo.shape[1]) is not None  # the compiled path runs
    clo, chi = prop.run(lo.copy(), hi.copy())
    with iv.quiet():
        nlo, nhi = ref.Propagator(prop).run(lo.copy(), hi.copy())
    _check(lo, hi, clo, chi, p, exprs)
    _check(lo, hi, nlo, nhi, p, exprs)


@SETTINGS
@given(system=planted(), slices=st.sampled_from([2, 5, 16]))
def test_compiled_cid_shaving_keeps_the_root(system, slices):
    store, exprs, p, lo, hi = system
    prop = Propagator.from_store(store)
    cid = CIDShaving(prop, slices)
    assert prop.fused(lo.shape[1]) is not None  # the compiled shaving runs
    clo, chi = cid.contract(lo.copy(), hi.copy())
    with iv.quiet():
        nlo, nhi = ref.CIDShaving(ref.Propagator(prop), slices).contract(lo.copy(), hi.copy())
    _check(lo, hi, clo, chi, p, exprs)
    _check(lo, hi, nlo, nhi, p, exprs)


@SETTINGS
@given(system=planted(), operator=st.sampled_from([HansenSengupta, Krawczyk]))
def test_compiled_newton_keeps_the_root_and_certifies_only_around_it(system, operator):
    store, exprs, p, lo, hi = system
    newton = operator(exprs, store.symbols)
    clo, chi, cert, _ = newton.contract(lo.copy(), hi.copy())
    with iv.quiet():
        nlo, nhi, ncert, _ = ref.Newton(newton).contract(lo.copy(), hi.copy())
    _check(lo, hi, clo, chi, p, (operator.__name__, exprs))
    _check(lo, hi, nlo, nhi, p, (operator.__name__, exprs))
    # a certified box holds exactly one root: where the input held p, that root is p
    held = _holds(lo, hi, p)
    assert np.all(_holds(clo, chi, p)[cert & held])


# -- the SE(2) suffix scan ------------------------------------------------------------------

@st.composite
def chains(draw):
    """A chain of ``n`` elements (Tx, Ty, Rz) over ``B`` columns of parameter intervals."""
    n = draw(st.integers(1, 8))
    B = draw(st.integers(1, 3))
    kind = np.array([draw(st.sampled_from([se2.TX, se2.TY, se2.RZ])) for _ in range(n)])
    c = np.array([[draw(st.floats(-4.0, 4.0)) for _ in range(B)] for _ in range(n)])
    w = np.array([[draw(st.one_of(st.sampled_from([0.0, 1e-12, 1e-3, 7.0]), st.floats(0.0, 1.0)))
                   for _ in range(B)] for _ in range(n)])
    return kind, c, c + w


def _suffix_points(kind, v):
    """The exact suffixes (θ, x, y) of one column of parameter values, k = 0..n (in floats
    with an error far below the margins checked: 1e-9)."""
    n = len(kind)
    t, x, y = 0.0, 0.0, 0.0
    out = [(t, x, y)]
    for k in range(n - 1, -1, -1):
        a = v[k]
        if kind[k] == se2.RZ:
            t, x, y = a + t, math.cos(a) * x - math.sin(a) * y, math.sin(a) * x + math.cos(a) * y
        elif kind[k] == se2.TX:
            x = a + x
        else:
            y = a + y
        out.append((t, x, y))
    return out[::-1]


@SETTINGS
@given(chain=chains(), t=st.floats(0.0, 1.0))
def test_compiled_suffixes_contain_numpys_and_the_exact_products(chain, t):
    kind, vlo, vhi = chain
    with iv.quiet():
        want = se2_reference.pose_suffixes(kind, vlo, vhi)
    got = se2.pose_suffixes(kind, vlo, vhi)
    assert all(np.array_equal(a, b) for a, b in zip(got, se2_kernel.pose_suffixes(kind, vlo, vhi)))
    for a, b, (nlo, nhi) in zip(got[0::2], got[1::2], zip(want[0::2], want[1::2])):
        assert np.all(a <= nlo) and np.all(nhi <= b)
    for col in range(vlo.shape[1]):
        v = vlo[:, col] + t * (vhi[:, col] - vlo[:, col])
        for k, (tt, xx, yy) in enumerate(_suffix_points(kind, v)):
            for (lo, hi), val in zip(zip(got[0::2], got[1::2]), (tt, xx, yy)):
                tol = 1e-9 * (1.0 + abs(val))
                assert lo[k, col] - tol <= val <= hi[k, col] + tol, (kind, v, k)


# -- the whole search: the same solutions as the reference loop ---------------------------------

@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(system=planted(n_range=(2, 3)), method=st.sampled_from(["cid", "3bcid", "acid"]))
def test_the_compiled_search_finds_the_reference_loops_solutions(system, method):
    """A planted root is found by the compiled loop and by the naive numpy reference
    (``tests/helpers/reference_search.py``); where both end with every cluster certified
    (each holds exactly one solution), they count the same solutions."""
    from cuik import solve
    from tests.helpers.reference_search import reference_solve

    store, exprs, p, _, _ = system
    result = solve(store, epsilon=1e-9, max_boxes=3000, shave_method=method)
    reference = reference_solve(store, epsilon=1e-9, max_boxes=3000)
    boxes = [(cl.lo, cl.hi) for cl in result.solutions] + list(result.unfinished)
    assert any(np.all(lo <= p) and np.all(p <= hi) for lo, hi in boxes), exprs
    if reference.complete:
        assert reference.holds(p), exprs
    groups = reference.groups() if reference.complete else None
    if groups is not None and all(all(reference.certified[i] for i in g) for g in groups) \
            and result.status.value == "solved" and all(c.certified for c in result.solutions):
        assert len(result.solutions) == len(groups), exprs
