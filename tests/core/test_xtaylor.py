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


def test_past_its_deadline_the_lp_leaves_the_boxes_as_they_are():
    x, y = sp.symbols("x y")
    lo, hi = np.array([[-2.0, -2.0]]), np.array([[2.0, 2.0]])
    nlo, nhi = XTaylor(Krawczyk([x + y - 1, x - y], [x, y])).contract(lo.copy(), hi.copy(), deadline=0.0)
    assert np.array_equal(nlo, lo) and np.array_equal(nhi, hi)


#: Dietmaier's Stewart platform (IBEX's benchmark set, 40 real solutions): hard
#: enough that a batch of boxes with 2n LPs each outlasts a short timeout
DIETMAIER = """Variables
xb_1 in [-1e2,1e2]; yb_1 in [-1e2,1e2]; zb_1 in [-1e2,1e2];
xb_2 in [-1e2,1e2]; yb_2 in [-1e2,1e2]; zb_2 in [-1e2,1e2];
xb_3 in [-1e2,1e2]; yb_3 in [-1e2,1e2]; zb_3 in [-1e2,1e2];
xb_4 in [-1e2,1e2]; yb_4 in [-1e2,1e2]; zb_4 in [-1e2,1e2];
Constraints
xb_1^2+yb_1^2+zb_1^2-1.0=0;
(xb_2- 1.107915)^2+yb_2^2+zb_2^2- 0.4163798256=0;
(xb_3- 0.549094)^2+(yb_3-0.756063)^2+zb_3^2- 1.180012929=0;
(xb_4- 0.735077)^2+(yb_4+0.223935)^2+(zb_4- 0.525991)^2- 2.260328827=0;
(xb_1-xb_2)^2+(yb_1-yb_2)^2+(zb_1-zb_2)^2- 0.2946372680=0;
(xb_1-xb_3)^2+(yb_1-yb_3)^2+(zb_1-zb_3)^2- 1.195445050=0;
(xb_1-xb_4)^2+(yb_1-yb_4)^2+(zb_1-zb_4)^2- 2.535465199=0;
(xb_2-xb_3)^2+(yb_2-yb_3)^2+(zb_2-zb_3)^2- 0.4512414822=0;
(xb_2-xb_4)^2+(yb_2-yb_4)^2+(zb_2-zb_4)^2- 2.107211052=0;
(xb_3-xb_4)^2+(yb_3-yb_4)^2+(zb_3-zb_4)^2- 2.082590368=0;
(- 1.574393890*xb_1+ 4.739721238*xb_2- 2.242096748*xb_3 + 0.07676939964*xb_4- 0.514188)^2
+(- 1.574393890*yb_1+ 4.739721238*yb_2- 2.242096748 *yb_3 + 0.07676939964*yb_4+ 0.526063)^2
+(- 1.574393890*zb_1+ 4.739721238*zb_2- 2.242096748*zb_3+ 0.07676939964*zb_4+ 0.368418)^2- 1.643352216=0;
( 1.520253264*xb_1 - 1.048484327*xb_2+ 0.2758935157*xb_3+ 0.2523375480*xb_4 - 0.590473)^2
+( 1.520253264*yb_1 - 1.048484327*yb_2+ 0.2758935157*yb_3 + 0.2523375480*yb_4 - 0.094733)^2
+( 1.520253264*zb_1- 1.048484327*zb_2+ 0.2758935157*zb_3+0.2523375480*zb_4+ 0.205018)^2- 0.5945504870=0;
end
"""


def test_a_timeout_bounds_a_solve_with_the_lp(tmp_path, monkeypatch):
    # before: the LPs of a whole batch ran past the limit (60 s asked, 87 s taken);
    # each LP made slow here, so that one batch outlasts the timeout
    import time

    import scipy.optimize

    from cuik.app.loading import load_model
    from cuik.core.result import Status
    from cuik.core.solver import Solver

    linprog = scipy.optimize.linprog

    def slow_linprog(*args, **kwargs):
        time.sleep(0.2)   # 2n = 24 LPs a box: 4.8 s
        return linprog(*args, **kwargs)

    monkeypatch.setattr(scipy.optimize, "linprog", slow_linprog)
    path = tmp_path / "dietmaier.bch"
    path.write_text(DIETMAIER)
    solver = Solver(load_model(str(path), solvable=True).store).with_options(lp=True, timeout=3.0)
    t = time.perf_counter()
    result = solver.solve()
    assert time.perf_counter() - t < 3.0 + 2.0   # the promise: T + max(2 s, 10 %)
    assert result.status is Status.TIME_LIMIT and result.unfinished
