"""Soundness of cuik.core.interval (the compiled operations over arrays), of the engine's
scalar operations (cuik.core.kernel_ops) and of the numpy reference
(tests/helpers/reference_interval.py), against mpmath.

Every forward operation must contain the exact value ``f(p)`` at points ``p`` of its
arguments (and, for monotone operations, mpmath.iv's enclosure of the range); every
backward projection must keep every point ``p`` with ``f(p) ∈ [z]``.

mpmath works with 2300 bits (about 700 digits) here, not 50 digits: the sum of two
doubles (say ``1 + 2^-1022``) needs up to 2100 bits to be exact, and an "exact"
value rounded at 50 digits made false alarms at such points.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from mpmath import iv as mpi
from mpmath import mp, mpf

from cuik.core import interval as iv
from cuik.core import kernel_ops as ko
from tests.helpers import reference_interval as ref


@pytest.fixture(scope="module", autouse=True)
def _precision():
    """2300 bits for this module (restored after: other modules share mpmath's context)."""
    saved = mp.prec, mpi.prec
    mp.prec = mpi.prec = 2300
    yield
    mp.prec, mpi.prec = saved


class _Compiled:
    """The compiled engine's scalar operations (:mod:`cuik.core.kernel_ops`) called as the
    numpy path's are: one-element arrays in, one-element arrays out."""

    def __getattr__(self, name):
        f = getattr(ko, name)

        def call(*args):
            r = f(*[float(a[0]) if isinstance(a, np.ndarray) else a for a in args])
            return tuple(np.array([v]) for v in r)
        call.__name__ = name
        return call


@pytest.fixture(scope="module", params=["reference", "interval", "scalar"])
def ops(request):
    """Each test on the numpy reference, the compiled operations over arrays
    (:mod:`cuik.core.interval`) and the engine's scalar operations."""
    return {"reference": ref, "interval": iv, "scalar": _Compiled()}[request.param]


MAX = float(np.finfo(float).max)
INF = math.inf

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# -- strategies ---------------------------------------------------------------------

SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, 2.0, math.pi, -math.pi, math.pi / 2, -math.pi / 2,
           2 * math.pi, 3 * math.pi / 2, 1e-300, -1e-300, 5e-324, 1e-17, 1e300, -1e300, MAX, -MAX,
           709.0, 710.0, -745.0, 1e6 + 0.5]
finite = st.one_of(
    st.floats(-10.0, 10.0),
    st.sampled_from(SPECIAL),
    st.floats(-1e6, 1e6),
    st.floats(allow_nan=False, allow_infinity=False),
    st.integers(-20, 20).map(float),
)
small = st.one_of(st.floats(-10.0, 10.0), st.sampled_from([0.0, 1.0, -1.0, math.pi, -math.pi / 2]))


@st.composite
def intervals(draw, elements=finite, unbounded=False, point=True):
    """A non-empty interval ``(lo, hi)``; sometimes a point, sometimes unbounded."""
    a = draw(elements)
    kind = draw(st.sampled_from(["pair", "pair", "pair", "near", "point"] if point else ["pair", "near"]))
    if kind == "point":
        lo = hi = a
    elif kind == "near":  # a narrow interval, as in a late bisection
        w = abs(a) * draw(st.sampled_from([1e-15, 1e-9, 1e-3])) + draw(st.sampled_from([0.0, 1e-300, 1e-12]))
        lo, hi = a, a + w
        if not math.isfinite(hi):
            hi = a
    else:
        b = draw(elements)
        lo, hi = min(a, b), max(a, b)
    if unbounded:
        side = draw(st.sampled_from(["none", "none", "lo", "hi", "both"]))
        if side in ("lo", "both"):
            lo = -INF
        if side in ("hi", "both"):
            hi = INF
    return float(lo), float(hi)


@st.composite
def points_in(draw, box):
    """A float in ``[lo, hi]`` (an endpoint, or inside; finite)."""
    lo, hi = box
    if lo == -INF and hi == INF:
        return draw(finite)
    if lo == -INF:
        p = hi - abs(draw(finite))
        return p if math.isfinite(p) else hi
    if hi == INF:
        p = lo + abs(draw(finite))
        return p if math.isfinite(p) else lo
    t = draw(st.one_of(st.sampled_from([0.0, 1.0, 0.5]), st.floats(0.0, 1.0)))
    p = lo * (1 - t) + hi * t if math.isfinite(hi - lo) else (lo if t < 0.5 else hi)
    return float(min(max(p, lo), hi))


def box_and_point(elements=finite, unbounded=False):
    return intervals(elements, unbounded).flatmap(lambda b: st.tuples(st.just(b), points_in(b)))


# -- helpers ------------------------------------------------------------------------

def M(x: float):
    return mpf(x)


def _scalar(v) -> float:
    return float(np.asarray(v, dtype=float).reshape(-1)[0])


def holds(r, value) -> bool:
    """True when the interval ``r = (lo, hi)`` (numpy arrays/scalars) holds the mpmath ``value``."""
    lo, hi = _scalar(r[0]), _scalar(r[1])
    assert not (math.isnan(lo) or math.isnan(hi)), f"NaN bound {r}"
    return M(lo) <= value <= M(hi)


def holds_iv(r, j) -> bool:
    lo, hi = _scalar(r[0]), _scalar(r[1])
    assert not (math.isnan(lo) or math.isnan(hi)), f"NaN bound {r}"
    return M(lo) <= j.a and j.b <= M(hi)


def flo(v) -> float:
    """The largest float ≤ v."""
    f = float(v)
    if math.isnan(f):
        raise ValueError(v)
    return float(np.nextafter(f, -INF)) if M(f) > v else f


def fhi(v) -> float:
    f = float(v)
    return float(np.nextafter(f, INF)) if M(f) < v else f


def enclose(v):
    """A float interval around the mpmath value ``v`` (maybe widened at random elsewhere)."""
    return flo(v), fhi(v)


def A(x):
    return np.array([x], dtype=float)


def keeps(r, p) -> bool:
    lo, hi = _scalar(r[0]), _scalar(r[1])
    return lo <= p <= hi


# -- forward operations: binary --------------------------------------------------------

BINARY = {
    "add": ("add", lambda a, b: a + b, lambda a, b: a + b),
    "sub": ("sub", lambda a, b: a - b, lambda a, b: a - b),
    "mul": ("mul", lambda a, b: a * b, lambda a, b: a * b),
    "div": ("div", lambda a, b: a / b, lambda a, b: a / b),
}


@pytest.mark.parametrize("name", list(BINARY))
@SETTINGS
@given(data=st.data())
def test_binary_contains_exact_value(ops, name, data):
    f, exact, _ = BINARY[name]
    f = getattr(ops, f)
    xa, p = data.draw(box_and_point(unbounded=True))
    xb, q = data.draw(box_and_point(unbounded=True))
    if name == "div":
        assume(q != 0.0)
    r = f(A(xa[0]), A(xa[1]), A(xb[0]), A(xb[1]))
    assert holds(r, exact(M(p), M(q))), (xa, xb, p, q, r)


@pytest.mark.parametrize("name", list(BINARY))
@SETTINGS
@given(data=st.data())
def test_binary_contains_mpmath_iv(ops, name, data):
    f, _, ivf = BINARY[name]
    f = getattr(ops, f)
    xa = data.draw(intervals())
    xb = data.draw(intervals())
    if name == "div":
        assume(xb[0] > 0 or xb[1] < 0)
    r = f(A(xa[0]), A(xa[1]), A(xb[0]), A(xb[1]))
    assert holds_iv(r, ivf(mpi.mpf(list(xa)), mpi.mpf(list(xb)))), (xa, xb, r)


def test_div_zero_cases(ops):
    # [b] touching 0 at an endpoint: a half-line, whatever the sign of the zero
    for zero in (0.0, -0.0):
        lo, hi = ops.div(A(1.0), A(2.0), A(zero), A(4.0))
        assert lo[0] <= 0.25 and hi[0] == INF and lo[0] > 0.2
        lo, hi = ops.div(A(1.0), A(2.0), A(-4.0), A(zero))
        assert lo[0] == -INF and -0.25 <= hi[0] < -0.2
        lo, hi = ops.div(A(-2.0), A(-1.0), A(zero), A(4.0))
        assert lo[0] == -INF and -0.25 <= hi[0] < -0.2
    # [b] straddling 0: the whole line; [b] = [0, 0]: empty
    lo, hi = ops.div(A(1.0), A(2.0), A(-1.0), A(1.0))
    assert lo[0] == -INF and hi[0] == INF
    lo, hi = ops.div(A(1.0), A(2.0), A(0.0), A(0.0))
    assert lo[0] > hi[0]
    lo, hi = ops.div(A(-1.0), A(2.0), A(0.0), A(0.0))
    assert lo[0] > hi[0]
    # 0 / [0, 1] = {0}
    lo, hi = ops.div(A(0.0), A(0.0), A(0.0), A(1.0))
    assert lo[0] <= 0.0 <= hi[0] and hi[0] - lo[0] < 1e-300


def test_mul_zero_times_infinity(ops):
    lo, hi = ops.mul(A(0.0), A(0.0), A(-INF), A(INF))
    assert lo[0] <= 0.0 <= hi[0]
    lo, hi = ops.mul(A(0.0), A(1.0), A(1.0), A(INF))
    assert lo[0] <= 0.0 and lo[0] > -1e-300 and hi[0] == INF
    lo, hi = ops.mul(A(-1.0), A(0.0), A(1.0), A(INF))
    assert lo[0] == -INF and 0.0 <= hi[0] < 1e-300


def test_add_overflow_and_rounding(ops):
    lo, hi = ops.add(A(MAX), A(MAX), A(MAX), A(MAX))
    assert lo[0] == MAX and hi[0] == INF
    lo, hi = ops.add(A(0.1), A(0.1), A(0.2), A(0.2))
    assert holds((lo, hi), M(0.1) + M(0.2)) and lo[0] < hi[0]
    lo, hi = ops.sub(A(1.0), A(1.0), A(1.0), A(1.0))
    assert lo[0] < 0.0 < hi[0]


# -- forward operations: unary -------------------------------------------------------

def _mp_pow(n):
    return lambda v: v ** n


UNARY = {
    # name: (function, exact, domain check on the point, iv function or None, bounded?)
    "neg": ("neg", lambda v: -v, None, lambda j: -j, False),
    "sqr": ("sqr", lambda v: v * v, None, lambda j: j ** 2, False),
    "sqrt": ("sqrt", mpmath.sqrt, lambda v: v >= 0, mpi.sqrt, False),
    "exp": ("exp", mpmath.exp, None, mpi.exp, False),
    "log": ("log", mpmath.log, lambda v: v > 0, mpi.log, False),
    "sin": ("sin", mpmath.sin, None, None, False),
    "cos": ("cos", mpmath.cos, None, None, False),
    "tan": ("tan", mpmath.tan, None, None, False),
    "abs_": ("abs_", abs, None, abs, False),
}


@pytest.mark.parametrize("name", list(UNARY))
@SETTINGS
@given(data=st.data())
def test_unary_contains_exact_value(ops, name, data):
    f, exact, domain, _, _ = UNARY[name]
    f = getattr(ops, f)
    x, p = data.draw(box_and_point(unbounded=True))
    if domain is not None:
        assume(domain(p))
    r = f(A(x[0]), A(x[1]))
    assert holds(r, exact(M(p))), (x, p, r)


@pytest.mark.parametrize("name", ["sin", "cos", "tan"])
@SETTINGS
@given(data=st.data())
def test_trig_contains_exact_value_on_small_arguments(ops, name, data):
    """Arguments of a kinematic problem: |x| ≤ 10, intervals around the extrema and poles."""
    f, exact, _, _, _ = UNARY[name]
    f = getattr(ops, f)
    x, p = data.draw(box_and_point(elements=small))
    r = f(A(x[0]), A(x[1]))
    assert holds(r, exact(M(p))), (x, p, r)
    assert -1.0 <= r[0][0] or name == "tan"


@pytest.mark.parametrize("name", ["sqrt", "exp", "log", "neg", "abs_", "sqr"])
@SETTINGS
@given(x=intervals())
def test_monotone_unary_contains_mpmath_iv(ops, name, x):
    f, _, domain, ivf, _ = UNARY[name]
    f = getattr(ops, f)
    if name == "sqrt":
        assume(x[1] >= 0)
        j = ivf(mpi.mpf([max(x[0], 0.0), x[1]]))
    elif name == "log":
        assume(x[0] > 0)
        j = ivf(mpi.mpf(list(x)))
    else:
        j = ivf(mpi.mpf(list(x)))
    r = f(A(x[0]), A(x[1]))
    assert holds_iv(r, j), (x, r, j)


@pytest.mark.parametrize("name", ["sin", "cos"])
@SETTINGS
@given(x=intervals(elements=small))
def test_sin_cos_contain_mpmath_iv(ops, name, x):
    ivf = mpi.sin if name == "sin" else mpi.cos
    r = getattr(ops, name)(A(x[0]), A(x[1]))
    assert holds_iv(r, ivf(mpi.mpf(list(x)))), (x, r)


@SETTINGS
@given(data=st.data(), c=st.one_of(finite, st.sampled_from([0.0, -1.0, 3.0, -0.5])))
def test_scale_contains_exact_value(ops, data, c):
    x, p = data.draw(box_and_point(unbounded=True))
    r = ops.scale(c, A(x[0]), A(x[1]))
    assert holds(r, M(c) * M(p)), (c, x, p, r)


@SETTINGS
@given(data=st.data(), n=st.integers(-5, 7))
def test_pow_int_contains_exact_value(ops, data, n):
    x, p = data.draw(box_and_point(unbounded=True))
    if n < 0:
        assume(p != 0.0)
    r = ops.pow_int(A(x[0]), A(x[1]), n)
    assert holds(r, M(p) ** n), (x, p, n, r)


@SETTINGS
@given(x=intervals(), n=st.integers(1, 7))
def test_pow_int_contains_mpmath_iv(ops, x, n):
    r = ops.pow_int(A(x[0]), A(x[1]), n)
    assert holds_iv(r, mpi.mpf(list(x)) ** n), (x, n, r)


def test_trig_extrema_and_poles(ops):
    # the maximum of cos at 0 and 2π, the minimum at π, sin's at ±π/2
    assert ops.cos(A(-0.1), A(0.1))[1][0] == 1.0
    assert ops.cos(A(6.2), A(6.3))[1][0] == 1.0
    assert ops.cos(A(3.1), A(3.2))[0][0] == -1.0
    assert ops.sin(A(1.5), A(1.6))[1][0] == 1.0
    assert ops.sin(A(-1.6), A(-1.5))[0][0] == -1.0
    # a tight result away from extrema
    lo, hi = ops.cos(A(1.0), A(1.0))
    assert holds((lo, hi), mpmath.cos(1)) and hi[0] - lo[0] < 1e-14
    # tan: the whole line over a pole, finite otherwise
    assert ops.tan(A(1.5), A(1.6))[0][0] == -INF
    lo, hi = ops.tan(A(-1.0), A(1.0))
    assert math.isfinite(lo[0]) and math.isfinite(hi[0])
    # the float nearest π/2 is below π/2: no pole in [1, fl(π/2)] (the bound may still be loose)
    assert holds(ops.tan(A(1.0), A(math.pi / 2)), mpmath.tan(mpf(math.pi / 2)))


def test_unbounded_and_overflowing_results_are_not_nan(ops):
    """Regression: the transcendental margins turned ±inf into NaN (NaN counts as empty)."""
    cases = [
        (ops.exp, (710.0, 720.0), mpmath.exp(715)),
        (ops.exp, (-INF, 0.0), mpf(0.5)),
        (ops.log, (1.0, INF), mpmath.log(10 ** 100)),
        (ops.log, (0.0, 1.0), mpmath.log(mpf("1e-320"))),
        (ops.log, (-1.0, 1.0), mpmath.log(mpf("0.5"))),
    ]
    for f, (lo, hi), v in cases:
        r = f(A(lo), A(hi))
        assert holds(r, v), (f.__name__, lo, hi, r)
    r = ops.pow_int(A(1e200), A(1e201), 3)
    assert holds(r, mpf(1e200) ** 3)
    r = ops.pow_int(A(-INF), A(2.0), 3)
    assert holds(r, mpf(-1e308) ** 3) and holds(r, mpf(8))
    r = ops.pow_int(A(-INF), A(INF), 4)
    assert holds(r, mpf(0)) and holds(r, mpf(10) ** 400)


def test_empty_results(ops):
    lo, hi = ops.sqrt(A(-2.0), A(-1.0))
    assert lo[0] > hi[0]
    lo, hi = ops.log(A(-2.0), A(0.0))
    assert lo[0] > hi[0]
    lo, hi = ops.log(A(-2.0), A(-1.0))
    assert lo[0] > hi[0]
    lo, hi = ops.div(A(1.0), A(1.0), A(0.0), A(0.0))
    assert lo[0] > hi[0]
    assert bool(iv.is_empty(np.array([[0.0, 2.0]]), np.array([[1.0, 1.0]]))[0])
    assert not bool(iv.is_empty(np.array([[0.0, 2.0]]), np.array([[1.0, 2.0]]))[0])
    assert bool(iv.is_empty(np.array([[np.nan]]), np.array([[1.0]]))[0])


def test_sqrt_of_partly_negative_interval(ops):
    lo, hi = ops.sqrt(A(-1.0), A(4.0))
    assert lo[0] == 0.0 and 2.0 <= hi[0] < 2.0 + 1e-15


def test_point_boxes_are_tight(ops):
    """A point argument gives an interval of a few ulps around the exact value."""
    for f, v in [(ops.exp, mpmath.exp(mpf(0.7))), (ops.sin, mpmath.sin(mpf(0.7))),
                 (ops.cos, mpmath.cos(mpf(0.7))), (ops.log, mpmath.log(mpf(0.7))),
                 (ops.sqrt, mpmath.sqrt(mpf(0.7)))]:
        lo, hi = f(A(0.7), A(0.7))
        assert holds((lo, hi), v) and hi[0] - lo[0] < 1e-14, f.__name__
    lo, hi = ops.mul(A(3.0), A(3.0), A(7.0), A(7.0))
    assert lo[0] < 21.0 < hi[0] and hi[0] - lo[0] < 1e-13


def test_batches_broadcast():
    lo, hi = iv.add(np.array([0.0, 1.0, 2.0]), np.array([1.0, 2.0, 3.0]), 1.0, 1.0)
    assert lo.shape == (3,) and np.all(lo < [1.0, 2.0, 3.0]) and np.all(hi > [2.0, 3.0, 4.0])
    lo, hi = iv.cos(np.zeros((2, 3)), np.ones((2, 3)))
    assert lo.shape == (2, 3)


def test_midpoint_and_hull():
    m = iv.midpoint(np.array([-INF, -INF, 1.0, 0.0]), np.array([INF, 2.0, INF, 0.0]))
    assert m[0] == 0.0 and m[1] <= 2.0 and m[2] >= 1.0 and m[3] == 0.0
    lo, hi = iv.hull(np.array([INF]), np.array([-INF]), np.array([1.0]), np.array([2.0]))
    assert (lo[0], hi[0]) == (1.0, 2.0)


# -- backward projections -------------------------------------------------------------

def widen(draw, v):
    """An interval of floats holding the exact value v, sometimes wider."""
    lo, hi = enclose(v)
    mode = draw(st.sampled_from(["tight", "tight", "wide", "left", "right"]))
    if mode == "wide":
        d = draw(st.floats(0.0, 10.0))
        lo, hi = lo - d, hi + d
    elif mode == "left":
        lo = -INF
    elif mode == "right":
        hi = INF
    return lo, hi


BWD2 = {
    "add": ("bwd_add", lambda a, b: a + b),
    "sub": ("bwd_sub", lambda a, b: a - b),
    "mul": ("bwd_mul", lambda a, b: a * b),
    "div": ("bwd_div", lambda a, b: a / b),
}


@pytest.mark.parametrize("name", list(BWD2))
@SETTINGS
@given(data=st.data())
def test_binary_projection_keeps_solutions(ops, name, data):
    f, exact = BWD2[name]
    f = getattr(ops, f)
    el = data.draw(st.sampled_from([finite, small]))
    x, p = data.draw(box_and_point(el, unbounded=data.draw(st.booleans())))
    y, q = data.draw(box_and_point(el, unbounded=data.draw(st.booleans())))
    if name == "div":
        assume(q != 0.0)
    v = exact(M(p), M(q))
    assume(abs(v) < M(MAX))
    z = widen(data.draw, v)
    nxl, nxh, nyl, nyh = f(A(z[0]), A(z[1]), A(x[0]), A(x[1]), A(y[0]), A(y[1]))
    assert keeps((nxl, nxh), p) and keeps((nyl, nyh), q), (x, y, z, p, q, (nxl, nxh, nyl, nyh))


@pytest.mark.parametrize("name", list(BWD2))
def test_binary_projection_zero_products(ops, name):
    """Points where y = 0 (so x·y = 0) or z touches 0: the classic relational cases."""
    f, exact = BWD2[name]
    f = getattr(ops, f)
    rng = np.random.default_rng(7)
    for _ in range(300):
        x = sorted(rng.choice([-2.0, -1.0, 0.0, -0.0, 1.0, 3.0], 2))
        y = sorted(rng.choice([-2.0, -1.0, 0.0, -0.0, 1.0, 3.0], 2))
        p = float(rng.choice([x[0], x[1], 0.5 * (x[0] + x[1])]))
        q = float(rng.choice([y[0], y[1], 0.5 * (y[0] + y[1])]))
        if name == "div" and q == 0:
            continue
        v = exact(M(p), M(q))
        zl, zh = enclose(v)
        if rng.random() < 0.5:
            zl, zh = (0.0, zh) if v >= 0 else (zl, 0.0)
        r = f(A(zl), A(zh), A(x[0]), A(x[1]), A(y[0]), A(y[1]))
        assert keeps(r[:2], p) and keeps(r[2:], q), (name, x, y, zl, zh, p, q, r)


BWD1 = {
    "neg": ("bwd_neg", lambda v: -v, None),
    "sqr": ("bwd_sqr", lambda v: v * v, None),
    "sqrt": ("bwd_sqrt", mpmath.sqrt, lambda v: v >= 0),
    "exp": ("bwd_exp", mpmath.exp, None),
    "log": ("bwd_log", mpmath.log, lambda v: v > 0),
    "abs": ("bwd_abs", abs, None),
    "sin": ("bwd_sin", mpmath.sin, None),
    "cos": ("bwd_cos", mpmath.cos, None),
    "tan": ("bwd_tan", mpmath.tan, None),
}


@pytest.mark.parametrize("name", list(BWD1))
@SETTINGS
@given(data=st.data())
def test_unary_projection_keeps_solutions(ops, name, data):
    f, exact, domain = BWD1[name]
    f = getattr(ops, f)
    el = data.draw(st.sampled_from([finite, small, small]))
    x, p = data.draw(box_and_point(el, unbounded=data.draw(st.booleans())))
    if domain is not None:
        assume(domain(p))
    v = exact(M(p))
    assume(abs(v) < M(MAX))
    z = widen(data.draw, v)
    r = f(A(z[0]), A(z[1]), A(x[0]), A(x[1]))
    assert keeps(r, p), (x, z, p, r)


@pytest.mark.parametrize("name", ["sin", "cos"])
@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_trig_projection_keeps_solutions_on_kinematic_ranges(ops, name, data):
    """Angles in [-4π, 4π], intervals up to 3π wide (wider than a period), tight z."""
    f, exact, _ = BWD1[name]
    f = getattr(ops, f)
    lo = data.draw(st.floats(-4 * math.pi, 4 * math.pi))
    w = data.draw(st.one_of(st.floats(0.0, 3 * math.pi), st.sampled_from([0.0, 1e-12, 2 * math.pi])))
    x = (lo, lo + w)
    p = data.draw(points_in(x))
    z = enclose(exact(M(p)))
    r = f(A(z[0]), A(z[1]), A(x[0]), A(x[1]))
    assert keeps(r, p), (x, z, p, r)


@SETTINGS
@given(data=st.data(), c=st.one_of(finite, st.sampled_from([0.0, -1.0, 3.0, -0.5])))
def test_scale_projection_keeps_solutions(ops, data, c):
    x, p = data.draw(box_and_point(unbounded=True))
    v = M(c) * M(p)
    assume(abs(v) < M(MAX))
    z = widen(data.draw, v)
    r = ops.bwd_scale(c, A(z[0]), A(z[1]), A(x[0]), A(x[1]))
    assert keeps(r, p), (c, x, z, p, r)


@SETTINGS
@given(data=st.data(), n=st.integers(-4, 7))
def test_pow_projection_keeps_solutions(ops, data, n):
    x, p = data.draw(box_and_point(unbounded=data.draw(st.booleans())))
    if n < 0:
        assume(p != 0.0)
    v = M(p) ** n
    assume(abs(v) < M(MAX) and (v == 0 or abs(v) > M(1e-300)))
    z = widen(data.draw, v)
    r = ops.bwd_pow_int(A(z[0]), A(z[1]), A(x[0]), A(x[1]), n)
    assert keeps(r, p), (x, z, p, n, r)


def test_odd_roots_of_huge_and_tiny_values(ops):
    """Regression: z**(1/3) in floats is off by ~60 ulps for z = 1e±300."""
    for z in (1e300, 1e-300, -1e300, 3e200, 7e-250):
        for n in (3, 5, 7):
            p = mpmath.root(abs(mpf(z)), n) * (1 if z > 0 else -1)
            r = ops.bwd_pow_int(A(z), A(z), A(-INF), A(INF), n)
            assert holds(r, p), (z, n, r)
    for z in (1e300, 1e-300):
        r = ops.bwd_pow_int(A(z), A(z), A(0.0), A(INF), 6)
        assert holds(r, mpmath.root(mpf(z), 6))
    r = ops.bwd_pow_int(A(-INF), A(8.0), A(-INF), A(INF), 3)
    assert not math.isnan(r[0][0]) and holds(r, mpf(2)) and holds(r, -mpf(10) ** 100)


def test_consistent_box_is_kept(ops):
    """A box on which the constraint holds everywhere it can is not narrowed."""
    nxl, nxh, nyl, nyh = ops.bwd_add(A(0.0), A(2.0), A(0.0), A(1.0), A(0.0), A(1.0))
    assert (nxl[0], nxh[0], nyl[0], nyh[0]) == (0.0, 1.0, 0.0, 1.0)
    nxl, nxh, nyl, nyh = ops.bwd_mul(A(-4.0), A(4.0), A(-1.0), A(2.0), A(-2.0), A(2.0))
    assert (nxl[0], nxh[0], nyl[0], nyh[0]) == (-1.0, 2.0, -2.0, 2.0)
    lo, hi = ops.bwd_cos(A(-1.0), A(1.0), A(0.5), A(2.5))
    assert (lo[0], hi[0]) == (0.5, 2.5)
    lo, hi = ops.bwd_sqr(A(0.0), A(9.0), A(-3.0), A(3.0))
    assert (lo[0], hi[0]) == (-3.0, 3.0)


def test_point_box_projection(ops):
    """A point box that is a solution stays; one that is not becomes empty."""
    lo, hi = ops.bwd_sin(A(0.0), A(0.0), A(0.0), A(0.0))
    assert lo[0] <= 0.0 <= hi[0]
    lo, hi = ops.bwd_cos(A(1.0), A(1.0), A(0.0), A(0.0))
    assert lo[0] <= 0.0 <= hi[0]
    lo, hi = ops.bwd_cos(A(1.0), A(1.0), A(1.0), A(1.0))
    assert lo[0] > hi[0]
    nxl, nxh, nyl, nyh = ops.bwd_mul(A(6.0), A(6.0), A(2.0), A(2.0), A(3.0), A(3.0))
    assert nxl[0] <= 2.0 <= nxh[0] and nyl[0] <= 3.0 <= nyh[0]


def test_projection_to_empty(ops):
    assert np.greater(*ops.bwd_add(A(10.0), A(11.0), A(0.0), A(1.0), A(0.0), A(1.0))[:2])
    assert np.greater(*ops.bwd_mul(A(5.0), A(6.0), A(0.0), A(1.0), A(0.0), A(1.0))[:2])
    assert np.greater(*ops.bwd_cos(A(2.0), A(3.0), A(0.0), A(1.0)))
    assert np.greater(*ops.bwd_sin(A(-3.0), A(-2.0), A(0.0), A(1.0)))
    assert np.greater(*ops.bwd_sqrt(A(-2.0), A(-1.0), A(0.0), A(4.0)))
    assert np.greater(*ops.bwd_sqr(A(-2.0), A(-1.0), A(-4.0), A(4.0)))
    assert np.greater(*ops.bwd_sqr(A(4.0), A(9.0), A(-1.0), A(1.0)))
    assert np.greater(*ops.bwd_log(A(0.0), A(1.0), A(-2.0), A(0.5)))
    assert np.greater(*ops.bwd_exp(A(-2.0), A(-1.0), A(0.0), A(1.0)))


def test_trig_projection_contracts(ops):
    """The projections are not only sound but narrow: cos x ∈ [0.9, 1], x ∈ [0, 2π]."""
    lo, hi = ops.bwd_cos(A(0.9), A(1.0), A(0.0), A(2 * math.pi))
    assert lo[0] == 0.0 and hi[0] == 2 * math.pi  # both ends are solutions
    lo, hi = ops.bwd_cos(A(0.9), A(1.0), A(0.5), A(6.0))
    a = math.acos(0.9)
    assert abs(lo[0] - (2 * math.pi - a)) < 1e-12 and hi[0] == 6.0
    lo, hi = ops.bwd_sin(A(0.99), A(1.0), A(0.0), A(3.0))
    assert abs(lo[0] - math.asin(0.99)) < 1e-12 and abs(hi[0] - (math.pi - math.asin(0.99))) < 1e-12
    lo, hi = ops.bwd_cos(A(-1.0), A(-0.99), A(-10.0), A(-5.0))
    assert lo[0] < -3 * math.pi + 0.2 and hi[0] < -3 * math.pi + 0.2 and lo[0] > -3 * math.pi - 0.2


@SETTINGS
@given(k=st.integers(-50, 50), left=st.floats(0, 1.4), right=st.floats(0, 1.4), t=st.floats(0, 1),
       d=st.floats(0, 10))
def test_bwd_tan_around_a_pole_keeps_every_preimage(ops, k, left, right, t, d):
    # a box around the pole π/2 + kπ, a point in it, and z around tan(point):
    # the point must stay (computed in 2300-bit arithmetic, far from any pole)
    pole = (k + 0.5) * math.pi
    lo, hi = pole - left, pole + right
    x = lo + t * (hi - lo)
    exact = mpmath.tan(mpf(x))
    assume(abs(exact) < 1e12)
    zlo, zhi = float(exact) - d - 1e-9 * (1 + abs(float(exact))), float(exact) + d + 1e-9 * (1 + abs(float(exact)))
    nlo, nhi = ops.bwd_tan(A(zlo), A(zhi), A(lo), A(hi))
    assert nlo[0] <= x <= nhi[0], (lo, hi, x, zlo, zhi, nlo, nhi)


def test_bwd_tan_empties_a_thin_box_around_a_pole(ops):
    pole = 2.5 * math.pi
    lo, hi = ops.bwd_tan(A(1.0), A(1.0), A(pole - 1e-3), A(pole + 1e-3))
    assert lo[0] > hi[0]
