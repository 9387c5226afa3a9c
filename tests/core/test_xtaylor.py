"""The X-Taylor LP relaxation: contraction with safe bounds never removes a zero."""

import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik.core.newton import Krawczyk
from cuik.core.xtaylor import XTaylor


def test_a_linear_system_is_contracted_to_its_solution():
    # x + y = 1, x - y = 0: the polytope is the point (1/2, 1/2) itself
    x, y = sp.symbols("x y")
    lo, hi = XTaylor(Krawczyk([x + y - 1, x - y], [x, y])).contract(np.array([[-2.0, -2.0]]),
                                                                    np.array([[2.0, 2.0]]))
    assert np.all(lo <= 0.5) and np.all(0.5 <= hi) and np.all(hi - lo < 1e-9)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_a_planted_zero_stays_in_the_box(data):
    # f(x) = A (x - p) + B (x - p)^2 vanishes at p: the contracted box must hold p
    x, y = sp.symbols("x y")
    vals = st.floats(-1, 1, allow_nan=False)
    p = np.array([data.draw(vals), data.draw(vals)])
    A = [[data.draw(st.integers(-3, 3)) for _ in range(2)] for _ in range(2)]
    B = [[data.draw(st.integers(-2, 2)) for _ in range(2)] for _ in range(2)]
    P = [sp.Rational(float(v)) for v in p]  # exactly the float p
    d = [x - P[0], y - P[1]]
    exprs = [sum(A[i][j] * d[j] + B[i][j] * d[j] ** 2 for j in range(2)) + (0 if any(A[i]) or any(B[i]) else d[i])
             for i in range(2)]
    w = data.draw(st.floats(0.01, 2.0))
    lo, hi = (p - w * np.array([data.draw(st.floats(0, 1)), data.draw(st.floats(0, 1))]))[None], None
    hi = (p + w * np.array([data.draw(st.floats(0, 1)), data.draw(st.floats(0, 1))]))[None]
    lo, hi = lo.copy(), hi.copy()
    try:
        op = Krawczyk(exprs, [x, y])
    except ValueError:
        return
    nlo, nhi = XTaylor(op).contract(lo, hi)
    assert np.all(nlo[0] <= p) and np.all(p <= nhi[0]), (p, lo, hi, nlo, nhi)
