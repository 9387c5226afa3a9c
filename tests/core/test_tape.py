"""Tapes: the interval value of a compiled expression holds its exact value at every
point of the box (checked with mpmath on random expressions of a small grammar)."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpmath import mp, mpf

from cuik.core import kernel
from cuik.core.tape import Tape, enclose_number
from tests.helpers.strategies import expressions

x, y = sp.symbols("x y", real=True)  # as the store makes them
SYMS = [x, y]


@pytest.fixture(scope="module", autouse=True)
def _precision():
    saved = mp.prec
    mp.dps = 60
    yield
    mp.prec = saved


# -- a small grammar of expressions ------------------------------------------------------

exprs = expressions(SYMS, [sp.Rational(1, 3), sp.Rational(-7, 10), sp.Rational(4077, 10000), sp.pi],
                    powers=(2, 4), rich=True)


@st.composite
def box_with_points(draw, n_points=4):
    lo, hi, pts = [], [], []
    for _ in SYMS:
        a = draw(st.floats(-3.0, 3.0))
        w = draw(st.one_of(st.sampled_from([0.0, 1e-9, 0.5, 6.3]), st.floats(0.0, 4.0)))
        lo.append(a)
        hi.append(a + w)
    for _ in range(n_points):
        p = []
        for a, b in zip(lo, hi):
            t = draw(st.one_of(st.sampled_from([0.0, 1.0]), st.floats(0.0, 1.0)))
            p.append(min(max(a + t * (b - a), a), b))
        pts.append(p)
    return np.array(lo), np.array(hi), pts


def exact_value(e, p):
    """``e`` at the float point ``p``, in mpmath."""
    f = sp.lambdify(SYMS, e, modules="mpmath")
    return f(*[mpf(v) for v in p])


def as_array(v, B):
    return np.broadcast_to(np.asarray(v, dtype=float), (B,))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(e=exprs, box=box_with_points())
def test_forward_encloses_the_value_at_points(e, box):
    lo, hi, pts = box
    tape = Tape([e], SYMS)
    B = len(pts)
    # each row: the whole box, and the point boxes
    LO = np.vstack([lo] + [np.array(p) for p in pts])
    HI = np.vstack([hi] + [np.array(p) for p in pts])
    L, H = tape.forward(LO, HI)
    out = tape.outputs[0]
    rl, rh = as_array(L[out], B + 1), as_array(H[out], B + 1)
    assert not np.isnan(rl).any() and not np.isnan(rh).any()
    for k, p in enumerate(pts):
        v = exact_value(e, p)
        for row in (0, k + 1):
            assert mpf(rl[row]) <= v <= mpf(rh[row]), (e, p, row, rl[row], rh[row], v)


def test_forward_known_values():
    tape = Tape([x * y + x, sp.sin(x) ** 2 + sp.cos(x) ** 2], SYMS)
    L, H = tape.forward(np.array([[1.0, 2.0]]), np.array([[2.0, 3.0]]))
    o1, o2 = tape.outputs
    assert L[o1][0] <= 3.0 and H[o1][0] >= 8.0 and H[o1][0] < 8.0 + 1e-12 and L[o1][0] > 3.0 - 1e-12
    assert L[o2][0] <= 1.0 <= H[o2][0]
    # a point: tight
    L, H = tape.forward(np.array([[0.5, 0.0]]), np.array([[0.5, 0.0]]))
    assert H[o2][0] - L[o2][0] < 1e-14


def test_partial_operations_flag_empty_boxes():
    tape = Tape([sp.sqrt(x) + y, sp.log(y)], SYMS)
    tape.forward(np.array([[-2.0, 1.0], [1.0, 1.0]]), np.array([[-1.0, 2.0], [2.0, 2.0]]))
    assert tape.forward_empty.tolist() == [True, False]
    tape.forward(np.array([[1.0, -2.0]]), np.array([[2.0, 0.0]]))
    assert tape.forward_empty.tolist() == [True]


def test_shared_subexpressions_are_computed_once():
    e = sp.sin(x + y) ** 2 + sp.cos(x + y) * sp.sin(x + y)
    tape = Tape([e], SYMS)
    ops = [ins.op for ins in tape.instructions]
    assert ops.count("sin") == 1 and ops.count("cos") == 1 and ops.count("add") >= 1
    assert "sin" in str(tape)


@pytest.mark.parametrize("value", [sp.Rational(4077, 10000), sp.Rational(1, 3), sp.pi, sp.sqrt(2),
                                   sp.Integer(2) ** 60 + 1, sp.Float("0.1"), sp.Rational(-22, 7)])
def test_enclose_number(value):
    lo, hi = enclose_number(value)
    v = mpmath.mpmathify(sp.N(value, 60))
    assert mpf(lo) <= v <= mpf(hi)
    assert hi - lo <= 2 * np.spacing(abs(float(value))) + 1e-300


def test_enclose_number_keeps_exact_values_as_points():
    assert enclose_number(sp.Integer(3)) == (3.0, 3.0)
    assert enclose_number(sp.Rational(1, 4)) == (0.25, 0.25)


def test_backward_projection_on_a_known_equation():
    """x·y = 6 with x ∈ [2, 3], y ∈ [0, 10] narrows y to [2, 3]."""
    tape = Tape([x * y - 6], SYMS)
    lo, hi = np.array([[2.0, 0.0]]), np.array([[3.0, 10.0]])
    L, H = tape.forward(lo, hi)
    o = tape.outputs[0]
    L[o], H[o] = 0.0, 0.0
    L, H, empty = kernel.backward(kernel.program(tape), L, H)   # the compiled HC4-revise
    assert not empty[0]
    assert 2.0 - 1e-12 < L[1][0] <= 2.0 and 3.0 <= H[1][0] < 3.0 + 1e-12


def test_uncompilable_expression_is_an_error():
    with pytest.raises(ValueError):
        Tape([sp.atan(x)], SYMS)
    assert math.isfinite(1.0)
