"""Contractors never lose a solution: HC4 on ``f(x) - f(p) = 0`` keeps ``p``; Krawczyk
keeps known zeros and certifies a box around a regular root."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cuik.core.hc4 import HC4Contractor
from cuik.core.newton import Krawczyk
from tests.helpers.strategies import expressions

x, y = sp.symbols("x y", real=True)  # as the store makes them
SYMS = [x, y]

exprs = expressions(SYMS, [sp.Rational(1, 3), sp.Rational(4077, 10000)]).filter(
    lambda e: bool(e.free_symbols))

coords = st.one_of(st.floats(-3.0, 3.0), st.sampled_from([0.0, 1.0, -1.0, 0.5, 1e-300]))


@st.composite
def box_around(draw, p):
    lo, hi = [], []
    for v in p:
        a = draw(st.one_of(st.sampled_from([0.0, 1e-9, 0.3, 2 * math.pi]), st.floats(0.0, 4.0)))
        b = draw(st.one_of(st.sampled_from([0.0, 1e-9, 0.3, 2 * math.pi]), st.floats(0.0, 4.0)))
        lo.append(v - a)
        hi.append(v + b)
    return np.array(lo), np.array(hi)


def inside(lo, hi, p):
    return bool(np.all(lo <= p) and np.all(p <= hi))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), e=exprs, p=st.tuples(coords, coords))
def test_hc4_keeps_a_known_solution(data, e, p):
    """``f(x) - f(p) = 0`` holds at ``p`` (``f(p)`` exact, as a sympy number): ``p`` stays."""
    px, py = (sp.Rational(v) for v in p)  # the float point, exactly
    value = e.subs({x: px, y: py})
    assume(value.is_real is not False and value.is_finite is not False)
    eq = e - value
    assume(bool(eq.free_symbols))
    c = HC4Contractor(eq, SYMS)
    boxes = [data.draw(box_around(p)) for _ in range(3)]
    lo = np.vstack([b[0] for b in boxes] + [np.array(p)])
    hi = np.vstack([b[1] for b in boxes] + [np.array(p)])
    nlo, nhi = c.contract(lo.copy(), hi.copy())
    for k in range(lo.shape[0]):
        assert inside(nlo[k], nhi[k], np.array(p)), (eq, p, lo[k], hi[k], nlo[k], nhi[k])
    # and contraction never grows a box
    assert np.all(nlo >= lo) and np.all(nhi <= hi)


def test_hc4_with_a_constant_beyond_the_float_range():
    c = HC4Contractor(x - sp.Integer(10) ** 400, SYMS)
    lo, hi = c.contract(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))
    assert lo[0, 0] > hi[0, 0]  # no float-sized x equals 10^400


def test_hc4_with_a_fractional_power():
    c = HC4Contractor((1 + x ** 2) ** sp.Rational(3, 2) - 8, SYMS)  # x = ±√3
    lo, hi = c.contract(np.array([[0.0, 0.0]]), np.array([[3.0, 1.0]]))
    assert lo[0, 0] <= math.sqrt(3) <= hi[0, 0]


def test_hc4_contracts_and_empties():
    c = HC4Contractor(x ** 2 + y ** 2 - 1, SYMS)
    lo, hi = c.contract(np.array([[-5.0, -5.0], [2.0, 2.0]]), np.array([[5.0, 5.0], [3.0, 3.0]]))
    assert np.all(lo[0] >= -1.0 - 1e-12) and np.all(hi[0] <= 1.0 + 1e-12)
    assert np.all(lo[1] > hi[1])  # no solution: emptied (every variable of the equation)
    c = HC4Contractor(x - 2 * y, SYMS)
    lo, hi = c.contract(np.array([[0.0, 0.0]]), np.array([[10.0, 1.0]]))
    assert hi[0, 0] <= 2.0 + 1e-12 and lo[0, 0] == 0.0
    # a bare variable: x = 0
    c = HC4Contractor(x, SYMS)
    lo, hi = c.contract(np.array([[-1.0, -1.0]]), np.array([[1.0, 1.0]]))
    assert lo[0, 0] == 0.0 and hi[0, 0] == 0.0 and (lo[0, 1], hi[0, 1]) == (-1.0, 1.0)


def test_hc4_on_trig_kinematics():
    """cos(x) = 0.5 on [0, 2π]: the box narrows to the hull of π/3 and 5π/3, not beyond."""
    c = HC4Contractor(sp.cos(x) - sp.Rational(1, 2), SYMS)
    lo, hi = c.contract(np.array([[0.0, 0.0]]), np.array([[2 * math.pi, 1.0]]))
    assert lo[0, 0] <= math.pi / 3 and hi[0, 0] >= 5 * math.pi / 3
    assert lo[0, 0] > math.pi / 3 - 1e-9 and hi[0, 0] < 5 * math.pi / 3 + 1e-9


# -- Krawczyk -------------------------------------------------------------------------

def test_krawczyk_certifies_sqrt2():
    k = Krawczyk([x ** 2 - 2, y - x], SYMS)
    r = math.sqrt(2)
    lo, hi = np.array([[1.4, 1.4]]), np.array([[1.45, 1.45]])
    nlo, nhi, certified, _ = k.contract(lo, hi)
    assert certified[0]
    assert np.all(nlo[0] <= r) and np.all(r <= nhi[0])
    assert np.all(nhi[0] - nlo[0] < 1e-3)
    # iterating converges to a tiny box, still holding √2
    for _ in range(6):
        nlo, nhi, certified, _ = k.contract(nlo, nhi)
    assert np.all(nlo[0] <= r) and np.all(r <= nhi[0]) and np.all(nhi[0] - nlo[0] < 1e-12)


def test_krawczyk_keeps_both_roots_and_certifies_neither_together():
    k = Krawczyk([x ** 2 - 2, y - x], SYMS)
    lo, hi = np.array([[-2.0, -2.0]]), np.array([[2.0, 2.0]])
    nlo, nhi, certified, _ = k.contract(lo, hi)
    r = math.sqrt(2)
    assert not certified[0]
    for s in (r, -r):
        assert np.all(nlo[0] <= s) and np.all(s <= nhi[0])


def test_krawczyk_empties_a_box_without_root():
    k = Krawczyk([x ** 2 - 2, y - x], SYMS)
    nlo, nhi, certified, _ = k.contract(np.array([[1.6, 1.6]]), np.array([[1.7, 1.7]]))
    assert np.any(nlo[0] > nhi[0]) and not certified[0]


@settings(max_examples=80, deadline=None)
@given(p=st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
       a=st.tuples(*[st.sampled_from([-2, -1, 1, 2, 3])] * 4),
       w=st.sampled_from([1e-6, 1e-3, 0.1, 0.5]),
       nonlinear=st.booleans())
def test_krawczyk_keeps_a_known_zero(p, a, w, nonlinear):
    px, py = (sp.Rational(v) for v in p)
    if nonlinear:
        f1 = a[0] * (x - px) + a[1] * (y - py) + (x - px) ** 2
        f2 = a[2] * (x - px) + a[3] * (y - py) + sp.sin(y) - sp.sin(py)
    else:
        f1 = a[0] * (x - px) + a[1] * (y - py)
        f2 = a[2] * (x - px) + a[3] * (y - py)
    k = Krawczyk([f1, f2], SYMS)
    P = np.array(p)
    lo = np.vstack([P - w, P - 2 * w, P - w / 3])
    hi = np.vstack([P + w, P + w / 5, P + 2 * w])
    nlo, nhi, certified, _ = k.contract(lo, hi)
    for r in range(lo.shape[0]):
        assert np.all(nlo[r] <= P) and np.all(P <= nhi[r]), (f1, f2, lo[r], hi[r], nlo[r], nhi[r])
    if not nonlinear and a[0] * a[3] - a[1] * a[2] != 0:
        assert certified.all()  # a regular linear system: certified on any box around its zero


def test_krawczyk_needs_a_square_system():
    with pytest.raises(ValueError):
        Krawczyk([x - 1], SYMS)
