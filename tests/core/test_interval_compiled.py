"""cuik.core.interval's compiled operations against their numpy reference, element by element.

The operations of :mod:`cuik.core.interval` run the engine's loops over the scalar
functions of ``src/engine/interval.hpp``; ``tests/helpers/reference_interval.py`` holds
the numpy implementations they replaced. On random batches (±inf, ±0, empty intervals,
``∞ - ∞`` and ``0·∞`` corners, huge, tiny and subnormal bounds, NaN bounds):

* the operations built from ``+ - · /`` and ``√`` alone are bit-identical to the
  reference (a zero's sign aside, which numpy itself does not keep consistent);
* the transcendental ones (whose compiled margin ``KERNEL_ULPS`` is wider) contain the
  reference's enclosure wherever that is not empty;
* the shapes and types callers see are the reference's (broadcasting, scalars, 0-d);
* and the exact value (mpmath) at points of each argument lies in the compiled enclosure.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cuik.core import interval as iv
from tests.helpers import reference_interval as ref

INF, NAN, MAX = math.inf, math.nan, float(np.finfo(float).max)
TINY = 2.2250738585072014e-308  # the smallest normal float

SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SPECIAL = [0.0, -0.0, INF, -INF, 1.0, -1.0, 0.5, 2.0, 3.0, 5e-324, -5e-324, TINY, -TINY, 1e-300, 1e300,
           -1e300, MAX, -MAX, math.pi, -math.pi, math.pi / 2, -math.pi / 2, 3 * math.pi / 2, 2 * math.pi,
           709.0, 710.0, -745.0, 2.0 ** 53, 1e16 + 2.0, 1e-17]
elements = st.one_of(st.floats(-10.0, 10.0), st.sampled_from(SPECIAL), st.floats(-1e6, 1e6),
                     st.floats(allow_nan=False, allow_infinity=True), st.integers(-20, 20).map(float))
with_nan = st.one_of(elements, st.just(NAN))


@st.composite
def batches(draw, k: int, elements=elements, size=None):
    """``k`` intervals' bounds ``lo_1, hi_1, …`` as float arrays of one length: most
    non-empty (sorted), some points, some as drawn (empty where ``lo > hi``)."""
    n = draw(st.integers(1, 24)) if size is None else size
    out = []
    for _ in range(k):
        a = draw(arrays(np.float64, n, elements=elements))
        b = draw(arrays(np.float64, n, elements=elements))
        kind = draw(arrays(np.int8, n, elements=st.sampled_from([0, 0, 0, 1, 2])))
        lo = np.where(kind == 0, np.fmin(a, b), a)
        hi = np.where(kind == 0, np.fmax(a, b), np.where(kind == 1, a, b))
        out += [lo, hi]
    return out


def same(got, want) -> bool:
    """Bit-identical results: equal values (``-0 == 0``), NaN where the reference's is NaN."""
    return len(got) == len(want) and all(
        np.shape(g) == np.shape(w) and np.array_equal(np.asarray(g), np.asarray(w), equal_nan=True)
        for g, w in zip(got, want))


def contains(got, want, args) -> bool:
    """Every interval of ``want`` (pairs ``lo, hi, …``) lies in ``got``'s, where it and the
    arguments (the intervals ``args``) are not empty: an empty argument's result is
    only a marker, whose bounds carry no meaning."""
    valid = np.ones(np.broadcast_shapes(*(np.shape(a) for a in args)), dtype=bool)
    for k in range(0, len(args), 2):
        valid &= np.asarray(args[k]) <= np.asarray(args[k + 1])
    ok = True
    for k in range(0, len(want), 2):
        glo, ghi, wlo, whi = (np.asarray(v) for v in (got[k], got[k + 1], want[k], want[k + 1]))
        real = valid & (wlo <= whi)
        ok &= bool(np.all(~real | ((glo <= wlo) & (whi <= ghi))))
    return ok


def mismatch(got, want):
    return [np.column_stack([np.asarray(g).reshape(-1), np.asarray(w).reshape(-1)]) for g, w in zip(got, want)]


# -- bit-identical operations --------------------------------------------------------

EXACT_BINARY = ["add", "sub", "mul", "div"]
EXACT_UNARY = ["neg", "sqr", "sqrt", "abs_"]
EXACT_BWD_BINARY = ["bwd_add", "bwd_sub", "bwd_mul", "bwd_div"]
EXACT_BWD_UNARY = ["bwd_neg", "bwd_sqr", "bwd_sqrt", "bwd_abs"]


@pytest.mark.parametrize("name", EXACT_BINARY)
@SETTINGS
@given(data=st.data())
def test_binary_bit_identical(name, data):
    args = data.draw(st.one_of(batches(2), batches(2, with_nan)))
    got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert same(got, want), (args, mismatch(got, want))


@pytest.mark.parametrize("name", EXACT_UNARY)
@SETTINGS
@given(data=st.data())
def test_unary_bit_identical(name, data):
    args = data.draw(st.one_of(batches(1), batches(1, with_nan)))
    with ref.quiet():
        got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert same(got, want), (args, mismatch(got, want))


@SETTINGS
@given(data=st.data(), c=st.one_of(elements, st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.1, -3.0])))
def test_scale_bit_identical(data, c):
    args = data.draw(batches(1))
    with ref.quiet():   # numpy warns where c·x or z/c rounds past the largest float
        want = ref.scale(c, *args)
    got = iv.scale(c, *args)
    assert same(got, want), (c, args, mismatch(got, want))
    z = data.draw(batches(1, size=len(args[0])))
    with ref.quiet():
        want = ref.bwd_scale(c, *z, *args)
    got = iv.bwd_scale(c, *z, *args)
    assert same(got, want), (c, z, args, mismatch(got, want))


@SETTINGS
@given(data=st.data(), n=st.sampled_from([-2, -1, 0, 1, 2]))
def test_low_powers_bit_identical(data, n):
    """``pow_int`` and ``bwd_pow_int`` for ``|n| ≤ 2`` use only ``/``, ``·`` and ``√``."""
    x = data.draw(batches(1))
    with ref.quiet():
        want = ref.pow_int(*x, n)
    assert same(iv.pow_int(*x, n), want), (x, n)
    z = data.draw(batches(1, size=len(x[0])))
    with ref.quiet():
        got, want = iv.bwd_pow_int(*z, *x, n), ref.bwd_pow_int(*z, *x, n)
    assert same(got, want), (z, x, n, mismatch(got, want))


@pytest.mark.parametrize("name", EXACT_BWD_BINARY)
@SETTINGS
@given(data=st.data())
def test_binary_projection_bit_identical(name, data):
    args = data.draw(st.one_of(batches(3), batches(3, with_nan)))
    got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert same(got, want), (args, mismatch(got, want))


@pytest.mark.parametrize("name", EXACT_BWD_UNARY)
@SETTINGS
@given(data=st.data())
def test_unary_projection_bit_identical(name, data):
    args = data.draw(st.one_of(batches(2), batches(2, with_nan)))
    with ref.quiet():
        got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert same(got, want), (args, mismatch(got, want))


# -- the transcendental operations: compiled ⊇ reference -----------------------------

@pytest.mark.parametrize("name", ["exp", "log", "sin", "cos", "tan"])
@SETTINGS
@given(data=st.data())
def test_transcendental_contains_reference(name, data):
    args = data.draw(batches(1))
    with ref.quiet():
        got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert contains(got, want, args), (args, mismatch(got, want))


@pytest.mark.parametrize("name", ["exp", "log", "sin", "cos", "tan"])
@SETTINGS
@given(data=st.data())
def test_transcendental_close_to_reference(name, data):
    """Not much wider either: the two margins differ by a few ulps (plus ``2^-60``)."""
    args = data.draw(batches(1, st.floats(-30.0, 30.0)))
    with ref.quiet():
        got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    for g, w in zip(got, want):
        g, w = np.asarray(g), np.asarray(w)
        fin = np.isfinite(w)
        assert np.all(np.isfinite(g) == fin)
        assert np.all(np.abs(g[fin] - w[fin]) <= 16 * np.spacing(np.abs(w[fin])) + 2.0 ** -58), (args, g, w)


@SETTINGS
@given(data=st.data(), n=st.sampled_from([-5, -4, -3, 3, 4, 5, 7, 10]))
def test_high_powers_contain_reference(data, n):
    x = data.draw(batches(1))
    with ref.quiet():
        got, want = iv.pow_int(*x, n), ref.pow_int(*x, n)
    assert contains(got, want, x), (x, n, mismatch(got, want))
    z = data.draw(batches(1, size=len(x[0])))
    with ref.quiet():
        got, want = iv.bwd_pow_int(*z, *x, n), ref.bwd_pow_int(*z, *x, n)
    assert contains(got, want, [*z, *x]), (z, x, n, mismatch(got, want))


@pytest.mark.parametrize("name", ["bwd_exp", "bwd_log", "bwd_sin", "bwd_cos", "bwd_tan"])
@SETTINGS
@given(data=st.data())
def test_transcendental_projection_contains_reference(name, data):
    small = st.one_of(st.floats(-8.0, 8.0), st.sampled_from([0.0, -0.0, 1.0, -1.0, math.pi, -math.pi / 2]))
    args = data.draw(st.one_of(batches(2), batches(2, small)))
    with ref.quiet():
        got, want = getattr(iv, name)(*args), getattr(ref, name)(*args)
    assert contains(got, want, args), (args, mismatch(got, want))


# -- shapes and types ------------------------------------------------------------------

CASES = [  # (name, arguments) mixing scalars, 0-d, 1-d and 2-d arguments
    ("add", (1.0, 2.0, 3.0, 4.0)),
    ("add", (np.float64(1.0), np.array(2.0), 3, 4)),
    ("mul", (np.arange(3.0), np.arange(3.0) + 1, -1.0, 2.0)),
    ("sub", (np.zeros((2, 1)), np.ones((2, 1)), np.arange(4.0), np.arange(4.0) + 1)),
    ("div", (np.ones((1, 1)), 2.0, np.arange(3.0), 4.0)),
    ("div", ([1.0, 2.0], [3.0, 4.0], 1, 2)),
    ("sin", (np.zeros((2, 3)), np.ones((2, 3)))),
    ("sqrt", (-1.0, 4.0)),
    ("log", (np.zeros(0), np.zeros(0))),
    ("tan", (np.zeros((2, 0)), 1.0)),
    ("exp", (np.arange(6.0).reshape(2, 3).T, np.arange(6.0).reshape(2, 3).T + 1)),  # not contiguous
    ("abs_", (np.arange(-3, 3), np.arange(-3, 3) + 2)),  # integers
    ("bwd_mul", (6.0, 6.0, np.array([1.0, 2.0]), 3.0, 0.0, 10.0)),
    ("bwd_cos", (0.5, 1.0, np.full((2, 2), -1.0), 1.0)),
    ("bwd_tan", (1.0, 1.0, 3.0, 4.0)),
]


@pytest.mark.parametrize("name, args", CASES)
def test_shapes_and_values_as_the_reference(name, args):
    with ref.quiet():
        want = getattr(ref, name)(*args)
    got = getattr(iv, name)(*args)
    shape = np.broadcast_shapes(*(np.shape(a) for a in args if not isinstance(a, int) or name == "abs_"))
    assert isinstance(got, tuple) and len(got) == len(want)
    for g, w in zip(got, want):
        # the arguments' broadcast shape (the reference's, or one it broadcasts to: its
        # projections may return an untouched argument as it came)
        assert np.shape(g) == shape and np.broadcast_shapes(np.shape(w), shape) == shape
        assert np.asarray(g).dtype == np.float64
        if shape == ():  # scalars stay scalars (np.float64: float() and indexing work)
            assert isinstance(g, np.float64)
    want = tuple(np.broadcast_to(w, shape) for w in want)
    if name in ("add", "sub", "mul", "div", "sqrt", "abs_", "bwd_mul"):
        assert same(got, want)
    else:
        assert contains(got, want, [a for a in args if not isinstance(a, int)])


def test_outputs_are_new_arrays():
    lo, hi = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    a, b = iv.add(lo, hi, lo, hi)
    a[:] = 0.0
    assert b[0] > 0.0 and lo[0] == 1.0 and iv.add(lo, hi, lo, hi)[0][0] > 1.9


def test_incompatible_shapes_raise():
    with pytest.raises(ValueError):
        iv.add(np.zeros(2), np.zeros(2), np.zeros(3), np.zeros(3))


def test_engine_is_the_one_arithmetic():
    """The operations are the engine's loops, not numpy code."""
    assert iv._E is not None and iv._E.vec_add is not None
    for name in ["add", "sub", "mul", "div", "neg", "scale", "sqr", "pow_int", "sqrt", "exp", "log", "abs_",
                 "sin", "cos", "tan", "bwd_add", "bwd_sub", "bwd_mul", "bwd_div", "bwd_neg", "bwd_scale",
                 "bwd_sqr", "bwd_pow_int", "bwd_sqrt", "bwd_exp", "bwd_log", "bwd_abs", "bwd_sin", "bwd_cos",
                 "bwd_tan"]:
        assert f"vec_{name}" in getattr(iv, name).__code__.co_names, name


# -- exact values (mpmath) at points of batches --------------------------------------

def _exact(name, p, n=3):
    x = mpmath.mpf(p)
    return {"exp": mpmath.exp, "log": mpmath.log, "sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan,
            "sqrt": mpmath.sqrt, "pow_int": lambda v: v ** n}[name](x)


@pytest.mark.parametrize("name", ["exp", "log", "sin", "cos", "tan", "sqrt", "pow_int"])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.sampled_from([3, 4, 5, -3]))
def test_batch_contains_exact_value(name, data, n):
    """At a random point ``p_i`` of each interval of a batch, the exact ``f(p_i)`` lies in
    the compiled enclosure's element ``i``."""
    if name in ("log", "sqrt"):
        el = st.one_of(st.floats(0.0, 1e6), st.sampled_from([0.0, 5e-324, TINY, 1.0, 1e300, MAX]))
    elif name == "exp":
        el = st.one_of(st.floats(-800.0, 800.0), st.sampled_from([0.0, -745.0, 709.0, 709.78]))
    elif name == "pow_int":
        el = st.one_of(st.floats(-1e4, 1e4), st.sampled_from([0.0, 1.0, -1.0, 1e-100, -1e-100]))
    else:
        el = st.one_of(st.floats(-50.0, 50.0), st.sampled_from([0.0, math.pi / 2, -math.pi, 1e6 + 0.5]),
                       st.floats(-1e15, 1e15))
    lo, hi = data.draw(batches(1, el))
    lo, hi = np.fmin(lo, hi), np.fmax(lo, hi)
    t = data.draw(arrays(np.float64, lo.shape, elements=st.floats(0.0, 1.0)))
    p = np.clip(lo + t * (hi - lo), lo, hi)
    p = np.where(np.isfinite(p), p, lo)
    args = (lo, hi, n) if name == "pow_int" else (lo, hi)
    rlo, rhi = getattr(iv, name)(*args)
    with mpmath.workprec(300):
        for i, pi_ in enumerate(p):
            if name == "tan" and not np.isfinite(rlo[i]):
                continue  # the whole line: holds everything
            if (name == "pow_int" and n < 0 or name == "log") and pi_ == 0.0:
                continue  # a pole: no real value
            v = _exact(name, float(pi_), n)
            assert mpmath.mpf(float(rlo[i])) <= v <= mpmath.mpf(float(rhi[i])), (name, pi_, rlo[i], rhi[i])


@pytest.mark.parametrize("name", ["bwd_sin", "bwd_cos", "bwd_tan", "bwd_exp", "bwd_log", "bwd_pow_int"])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n=st.sampled_from([3, 4, -3]))
def test_batch_projection_keeps_solutions(name, data, n):
    """A point ``x_i`` of ``[x]_i`` and ``[z]_i`` around its exact ``f(x_i)``: the
    projection keeps ``x_i``."""
    el = st.one_of(st.floats(-12.0, 12.0), st.sampled_from([0.0, math.pi / 2, -math.pi, math.pi]))
    if name == "bwd_log":
        el = st.one_of(st.floats(1e-3, 100.0), st.sampled_from([1.0, 2.0]))
    lo, hi = data.draw(batches(1, el))
    lo, hi = np.fmin(lo, hi), np.fmax(lo, hi)
    t = data.draw(arrays(np.float64, lo.shape, elements=st.floats(0.0, 1.0)))
    x = np.clip(lo + t * (hi - lo), lo, hi)
    f = {"bwd_sin": mpmath.sin, "bwd_cos": mpmath.cos, "bwd_tan": mpmath.tan, "bwd_exp": mpmath.exp,
         "bwd_log": mpmath.log, "bwd_pow_int": lambda v: v ** n}[name]
    zlo, zhi = np.empty_like(x), np.empty_like(x)
    with mpmath.workprec(300):
        for i, xi in enumerate(x):
            if (name == "bwd_pow_int" and n < 0 and xi == 0.0) or (name == "bwd_log" and xi <= 0.0):
                zlo[i], zhi[i] = -INF, INF
                continue
            v = f(mpmath.mpf(float(xi)))
            zlo[i] = float(mpmath.mpf(v) - abs(v) * mpmath.mpf(2) ** -40 - mpmath.mpf(2) ** -1000)
            zhi[i] = float(mpmath.mpf(v) + abs(v) * mpmath.mpf(2) ** -40 + mpmath.mpf(2) ** -1000)
            # a value beyond the floats: float() rounds both ends to the same ±inf, which
            # encloses no real number; its enclosure is [-inf, -MAX] (or [MAX, inf]), as the
            # forward operations give (x = -1.34e-104, n = -3: x^n = -4.2e311)
            zlo[i], zhi[i] = min(zlo[i], MAX), max(zhi[i], -MAX)
    args = (zlo, zhi, lo, hi, n) if name == "bwd_pow_int" else (zlo, zhi, lo, hi)
    nlo, nhi = getattr(iv, name)(*args)
    assert np.all((nlo <= x) & (x <= nhi)), (name, x[~((nlo <= x) & (x <= nhi))])


def test_a_power_beyond_the_floats_keeps_its_point():
    """x = -1.34e-104, n = -3: x^n = -4.2e311 lies beyond the floats; the forward
    enclosure is [-inf, -MAX], and the projection through it keeps x (hypothesis found
    this case with a z of [-inf, -inf], which encloses no real number)."""
    x = np.array([-1.33927218e-104])
    zlo, zhi = iv.pow_int(x, x, -3)
    assert zlo[0] == -INF and zhi[0] == -MAX
    nlo, nhi = iv.bwd_pow_int(zlo, zhi, x, np.zeros(1), -3)
    assert nlo[0] <= x[0] <= nhi[0]
