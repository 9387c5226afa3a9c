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

    from cuik.app.loading import load_model
    from cuik.core import safe_lp
    from cuik.core.result import Status
    from cuik.core.solver import Solver

    for backend in (safe_lp._HighsLP, safe_lp._LinprogLP):
        solve_lp = backend.solve

        def slow_solve(self, c, solve_lp=solve_lp):
            time.sleep(0.2)   # 2n = 24 LPs a box: 4.8 s
            return solve_lp(self, c)

        monkeypatch.setattr(backend, "solve", slow_solve)
    path = tmp_path / "dietmaier.bch"
    path.write_text(DIETMAIER)
    solver = Solver(load_model(str(path), solvable=True).store).with_options(lp=True, timeout=3.0)
    t = time.perf_counter()
    result = solver.solve()
    assert time.perf_counter() - t < 3.0 + 2.0   # the promise: T + max(2 s, 10 %)
    assert result.status is Status.TIME_LIMIT and result.unfinished


def _box_lp(exprs, symbols, lo, hi, **kw):
    lo, hi = np.array([lo], dtype=float), np.array([hi], dtype=float)
    lp = XTaylor(Krawczyk(exprs, symbols), **kw)
    nlo, nhi = lp.contract(lo.copy(), hi.copy())
    return lp, nlo[0], nhi[0]


def test_an_infeasible_polytope_empties_the_box():
    # x + y = 3 and x - y = 0 meet at (1.5, 1.5), outside [0, 1]^2: the LP's polytope is
    # empty, and the elastic LP proves it (lo > hi), by either backend
    x, y = sp.symbols("x y")
    for backend in ("highs", "linprog"):
        lp, lo, hi = _box_lp([x + y - 3, x - y], [x, y], [0, 0], [1, 1], backend=backend)
        assert np.any(lo > hi) and lp.emptied == 1, backend


def test_the_highs_backend_and_linprog_agree():
    x, y = sp.symbols("x y")
    exprs = [x ** 2 + y ** 2 - 1, x - y ** 3]
    _, lo_h, hi_h = _box_lp(exprs, [x, y], [0.2, 0.2], [1.5, 1.5], backend="highs")
    _, lo_l, hi_l = _box_lp(exprs, [x, y], [0.2, 0.2], [1.5, 1.5], backend="linprog")
    assert np.allclose(lo_h, lo_l, atol=1e-6) and np.allclose(hi_h, hi_l, atol=1e-6)
    assert np.all(hi_h - lo_h < 1.3)   # the LP narrows the box


def test_the_lp_skips_the_bounds_a_primal_point_already_reaches():
    # the zero is the lower corner: the first LP (min x0) ends there, which shows every
    # lower bound reached, so only the 6 upper bounds are optimised after it (7 LPs, not
    # 12), and they take the box down to the zero
    syms = sp.symbols("x0:6")
    exprs = [s - 0.5 * sp.Rational(1, 10 ** 9) * s ** 2 for s in syms]   # zero at 0 only
    lp, lo, hi = _box_lp(exprs, list(syms), [0.0] * 6, [1e-3] * 6)
    assert lp.lps == 7 and np.all(lo <= 0) and np.all(0 <= hi) and np.all(hi < 1e-12)


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_the_point_residual_encloses_the_exact_sum(data):
    from fractions import Fraction

    from cuik.core import safe_lp

    m, n = data.draw(st.integers(1, 12)), data.draw(st.integers(1, 5))
    num = st.floats(-1e6, 1e6, allow_nan=False) | st.sampled_from([0.0, 1e-310, -1e-300, 3.0])
    A = np.array([[data.draw(num) for _ in range(n)] for _ in range(m)])
    lam = np.abs(np.array([data.draw(num) for _ in range(m)]))
    c = np.array([data.draw(num) for _ in range(n)])
    r_lo, r_hi = safe_lp.point_residual(c, lam, A)
    for j in range(n):
        exact = Fraction(c[j]) + sum(Fraction(A[k, j]) * Fraction(lam[k]) for k in range(m))
        assert Fraction(r_lo[j]) <= exact <= Fraction(r_hi[j])


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_the_cleaned_rows_keep_every_point_the_rows_held(data):
    # rows built around a planted point y (exactly: b = a·y in fractions, rounded up),
    # with coefficients 10^-30 to 10^30 apart: after _clean every row still holds y,
    # exactly, or the box is declared empty only if some row excludes it (never here)
    from fractions import Fraction

    from cuik.core import interval as iv

    m, n = data.draw(st.integers(1, 6)), data.draw(st.integers(1, 5))
    coef = st.floats(-10, 10, allow_nan=False).map(lambda v: v * 10.0 ** data.draw(st.integers(-30, 30)))
    A = np.array([[data.draw(coef) for _ in range(n)] for _ in range(m)])
    w = np.array([data.draw(st.floats(1e-3, 1e3)) for _ in range(n)])
    y = np.array([data.draw(st.floats(0, 1)) for _ in range(n)]) * w
    exact = [sum(Fraction(A[i, j]) * Fraction(y[j]) for j in range(n)) for i in range(m)]
    b = np.array([float(e) for e in exact])
    b = np.where([Fraction(v) >= e for v, e in zip(b, exact)], b, iv.up(b))
    cleaned = XTaylor._clean(A, b, w)
    assert not isinstance(cleaned, str)
    A2, b2, _ = cleaned
    assert np.all(np.isfinite(A2))
    for i in range(len(b2)):
        assert b2[i] == np.inf or sum(Fraction(A2[i, j]) * Fraction(y[j]) for j in range(n)) <= Fraction(b2[i])


# -- overdetermined systems (more equations than unknowns: no Newton, the LP still) --------

def _exact_rank(rows):
    """The rank of a matrix of Fractions, by exact Gaussian elimination."""
    from fractions import Fraction

    rows = [[Fraction(v) for v in r] for r in rows]
    rank, cols = 0, len(rows[0])
    for c in range(cols):
        pivot = next((r for r in range(rank, len(rows)) if rows[r][c] != 0), None)
        if pivot is None:
            continue
        rows[rank], rows[pivot] = rows[pivot], rows[rank]
        for r in range(len(rows)):
            if r != rank and rows[r][c] != 0:
                f = rows[r][c] / rows[rank][c]
                rows[r] = [a - f * b for a, b in zip(rows[r], rows[rank])]
        rank += 1
    return rank


#: the linear block of IBEX's Prolog.bch: nine equations ``A (a, b, c, u, v) = 0`` in five
#: unknowns, with a, b, c >= 0.2 and u, v >= 0
PROLOG_BLOCK = [("0.94", "-0.064", "-0.048", "-1", "-2"), ("0.94", "-0.064", "-0.048", "-1.2", "-1.8"),
                ("0.94", "-0.064", "-0.048", "-0.8", "-2.2"), ("0", "0.58", "-0.247", "-2", "-3"),
                ("0", "0.58", "-0.247", "-1.8", "-3.5"), ("0", "0.58", "-0.247", "-2.4", "-2.3"),
                ("-0.244", "-0.172", "0.916", "-3", "-3"), ("-0.244", "-0.172", "0.916", "-2.7", "-3.2"),
                ("-0.244", "-0.172", "0.916", "-3.2", "-2.7")]


def test_an_inconsistent_overdetermined_system_is_emptied_on_its_first_box():
    # A has full column rank (exactly, in rationals): A x = 0 only at x = 0, which
    # a >= 0.2 excludes, so the system has no solution. The polytope of the first box
    # is empty; without the LP, propagation and shaving bisect (Prolog's 283 boxes)
    from cuik import ConstraintStore, Solver, SolverOptions
    from cuik.core.solver import Status

    assert _exact_rank(PROLOG_BLOCK) == 5
    names = ["a", "b", "c", "u", "v"]
    store = ConstraintStore()
    for name in names:
        store.add_variable(name, 0.2 if name in "abc" else 0.0, 1e8)
    for row in PROLOG_BLOCK:
        store.add_equation(" + ".join(f"({c})*{name}" for c, name in zip(row, names)) + " = 0")
    with_lp = Solver(store, SolverOptions()).solve()   # the default: the LP at once, no Newton here
    assert with_lp.status == Status.INFEASIBLE and not with_lp.solutions
    assert with_lp.stats["boxes_processed"] == 1 and with_lp.stats.get("lp_emptied") == 1
    without = Solver(store, SolverOptions(lp=False)).solve()
    assert without.status == Status.INFEASIBLE and without.stats["boxes_processed"] > 1


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_an_overdetermined_planted_zero_is_kept(data):
    # three equations in two unknowns, all vanishing at p (exactly: p is a float, the
    # constants its exact rational powers): the solve with the LP on every box keeps p
    from cuik import ConstraintStore, Solver, SolverOptions

    p = [data.draw(st.integers(-16, 16)) / 8, data.draw(st.integers(-16, 16)) / 8]
    store = ConstraintStore()
    store.add_variable("x", -3, 3), store.add_variable("y", -3, 3)
    for _ in range(3):
        a, b, c = (data.draw(st.integers(-3, 3)) for _ in range(3))
        a = a or 1
        # a x + b y + c x y = a p0 + b p1 + c p0 p1 (exact in binary: p has 4 bits)
        store.add_equation(f"{a}*x + {b}*y + {c}*x*y = {a * p[0] + b * p[1] + c * p[0] * p[1]!r}")
    result = Solver(store, SolverOptions(lp=True, epsilon=1e-6)).solve()
    boxes = [(np.asarray(c.lo), np.asarray(c.hi)) for c in result.solutions]
    assert any(np.all(lo <= p) and np.all(np.asarray(p) <= hi) for lo, hi in boxes), (p, boxes)
