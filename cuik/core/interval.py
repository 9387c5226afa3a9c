"""Rigorous interval arithmetic over numpy arrays.

An interval is a pair of float arrays ``(lo, hi)``; every function works
element-wise on arrays of any (broadcastable) shape, so one call processes a
whole batch of boxes. Every result is rounded *outward*: the computed interval
contains the exact real range of the operation over its arguments.

The operations (``add sub mul div neg scale sqr pow_int sqrt exp log abs_ sin cos
tan`` and the projections ``bwd_*``) exist once, in C++: each function here
broadcasts its arguments and calls the compiled loop (``src/engine/vector_ops.hpp``)
over the scalar operation of ``src/engine/interval.hpp`` that the tape, the
propagation and the search use too. ``+ - · /`` and ``√`` are correctly rounded and
stepped one ulp outward (``nextafter``); the transcendental functions, which the C
library evaluates to within an ulp or so, get the margin ``KERNEL_ULPS = 2·TRANS_ULPS + 1``
ulps (see :mod:`cuik.core.kernel_ops`). The set helpers (:func:`intersect`,
:func:`hull`, :func:`width`, …) and the roundings :func:`down` and :func:`up` are numpy.
The numpy implementations the operations had before are the tests' reference
(``tests/helpers/reference_interval.py``).

Backward operators ``bwd_*`` are the projections used by forward-backward (HC4)
contraction: for ``z = f(x, y)`` they return the narrowed ``x`` (and ``y``)::

    x ← x ∩ {x | ∃ y ∈ [y], f(x, y) ∈ [z]}

Empty intervals are those with ``lo > hi`` (or NaN); emptiness is a value, never
an exception.

References
----------
R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval Analysis*, SIAM 2009.
"""

from __future__ import annotations

import math

import numpy as np

from .kernel_ops import IMPORT_ERROR as _IMPORT_ERROR
from .kernel_ops import _engine as _E

if _E is None or not hasattr(_E, "vec_add"):
    raise ImportError(f"cuik's compiled engine (cuik.core._engine) is missing or out of date"
                      f"{': ' + _IMPORT_ERROR if _IMPORT_ERROR else ''}; reinstall cuik with `pip install .`")


INF = np.inf
#: the largest finite float
MAX = float(np.finfo(float).max)

#: the margin, in ulps, of numpy's sin, cos, tan, exp, log, power (the reference's); the
#: compiled operations add ``KERNEL_ULPS = 2·TRANS_ULPS + 1`` (:mod:`cuik.core.kernel_ops`)
TRANS_ULPS = 4
#: absolute margin added to sin/cos results (guards results near 0, whose ulp is tiny)
TRIG_ABS = 2.0 ** -60

#: relative form of the margin: ``|x| · _REL_K`` is at least ``TRANS_ULPS + 1`` ulps of
#: any float of magnitude up to ``2|x|`` (an ulp of ``x`` is at most ``|x| · 2^-52``),
#: so it still covers :data:`TRANS_ULPS` ulps after the rounding of the subtraction
_REL_K = (TRANS_ULPS + 1) * 2.0 ** -52
#: absolute form of the margin (results in the subnormal range)
_TINY_K = TRANS_ULPS * 2.0 ** -1074
#: relative margin of a root computed as ``z ** fl(1/n)``: the exponent is off by at
#: most ``2^-53 / n``, which moves the result by ``|log z| · 2^-53 / n < 2^-44`` relative
_REL_ROOT = 2.0 ** -43
#: relative and absolute margins of the tests "may [x] hold a point where x·s - c is an
#: integer" (the product x·s carries a relative error below 2^-51)
_REL_PERIOD = 2.0 ** -44
_ABS_PERIOD = 2.0 ** -40

_nextafter = np.nextafter
_ndarray, _F8 = np.ndarray, np.dtype(np.float64)
_fmin, _fmax = np.fmin, np.fmax


class quiet:
    """numpy's floating-point warnings off (inf - inf, 0 · inf and 1/0, which the code handles).

    Nested regions cost nothing: only the outermost enters ``np.errstate``, so a
    whole solve or SLAM step enters it once and every operation inside is free.
    Every interval operation, and other interval-like numpy code (the planar
    contractor), runs inside one.

    Examples
    --------
    >>> with quiet():
    ...     float(np.float64(1.0) / 0.0)
    inf
    """

    __slots__ = ("state",)
    depth = 0  # how many regions are open

    def __enter__(self):
        if quiet.depth:
            self.state = None
        else:
            self.state = np.errstate(invalid="ignore", divide="ignore", over="ignore")
            self.state.__enter__()
        quiet.depth += 1
        return self

    def __exit__(self, *exc):
        quiet.depth -= 1
        if self.state is not None:
            self.state.__exit__(*exc)


def down(x):
    """The next float below ``x`` (one ulp outward); ``-inf`` stays ``-inf``."""
    return _nextafter(x, -INF)


def up(x):
    """The next float above ``x`` (one ulp outward); ``+inf`` stays ``+inf``."""
    return _nextafter(x, INF)


def _enclose_const(value: float) -> tuple[float, float]:
    return float(down(value)), float(up(value))


#: enclosures of π, 2π and π/2 (each one ulp either side of the float)
PI = _enclose_const(math.pi)
TWO_PI = _enclose_const(2 * math.pi)
HALF_PI = _enclose_const(math.pi / 2)
_FOUR_PI = _enclose_const(4 * math.pi)
#: floats near 1/π and 1/(2π) (used only in conservative tests, with a margin)
_INV_PI = 1.0 / math.pi
_INV_TWO_PI = 0.5 / math.pi


def fix_nan(lo, hi):
    """Replace NaN bounds produced by ``inf - inf`` or ``0 * inf`` by the sound ±inf.

    Examples
    --------
    >>> fix_nan(np.array([np.nan, 1.0]), np.array([2.0, np.nan]))
    (array([-inf,   1.]), array([ 2., inf]))
    """
    return _fmax(lo, -INF), _fmin(hi, INF)


# -- set operations and predicates ----------------------------------------------

def intersect(alo, ahi, blo, bhi):
    """``[a] ∩ [b]`` (empty where ``lo > hi``)."""
    return np.maximum(alo, blo), np.minimum(ahi, bhi)


def hull(alo, ahi, blo, bhi):
    """The smallest interval holding ``[a] ∪ [b]``; an empty operand is ignored."""
    ea, eb = alo > ahi, blo > bhi
    lo = np.where(ea, blo, np.where(eb, alo, np.minimum(alo, blo)))
    hi = np.where(ea, bhi, np.where(eb, ahi, np.maximum(ahi, bhi)))
    return lo, hi


def is_empty(lo, hi, axis=-1):
    """True for every box (row along ``axis``) with an empty component."""
    bad = ~(np.asarray(lo) <= np.asarray(hi))  # NaN counts as empty
    return bad.any(axis=axis) if bad.ndim else bad


def width(lo, hi):
    return np.asarray(hi) - np.asarray(lo)


def midpoint(lo, hi):
    """A point inside every non-empty interval (also for unbounded ones)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with quiet():
        m = 0.5 * lo + 0.5 * hi
        m = np.where(np.isneginf(lo) & np.isposinf(hi), 0.0, m)
        m = np.where(np.isneginf(lo) & np.isfinite(hi), hi - 1.0 - np.abs(hi), m)
        m = np.where(np.isfinite(lo) & np.isposinf(hi), lo + 1.0 + np.abs(lo), m)
    return np.clip(m, lo, hi)


def contains(lo, hi, x):
    """True where the point ``x`` lies in ``[lo, hi]``."""
    return (np.asarray(lo) <= x) & (x <= np.asarray(hi))


def is_subset_interior(alo, ahi, blo, bhi):
    """True where ``[a]`` lies strictly inside ``[b]`` (``b_lo < a_lo`` and ``a_hi < b_hi``)."""
    return (blo < alo) & (ahi < bhi)


# -- the compiled operations ---------------------------------------------------------
# Each operation below broadcasts its arguments and runs the engine's loop over the
# scalar function of src/engine/interval.hpp (vector_ops.hpp); see the module text.


def _arrays(args):
    """The arguments as arrays, each of their broadcast shape or of size 1 (which the
    engine reads as a scalar). The engine converts other dtypes and strides to
    C-contiguous float64 (a copy)."""
    out = [a if type(a) is _ndarray else np.asarray(a, dtype=_F8) for a in args]
    shape, ndim1 = None, 0
    for a in out:
        if a.size == 1:
            ndim1 = max(ndim1, a.ndim)
        elif shape is None:
            shape = a.shape
        elif a.shape != shape:
            break
    else:
        if shape is None or ndim1 <= len(shape):
            return out
    shape = np.broadcast_shapes(*(a.shape for a in out))
    return [a if a.shape == shape or a.size == 1 else np.ascontiguousarray(np.broadcast_to(a, shape))
            for a in out]


def _run(fn, *args):
    """``fn`` (an engine loop) on the broadcast arguments; scalars (0-d) for 0-d results."""
    r = fn(*_arrays(args))
    return r if r[0].ndim else tuple(v[()] for v in r)


def _run_n(fn, n, *args):
    """As :func:`_run`, for a loop whose last argument is the integer ``n``."""
    r = fn(*_arrays(args), n)
    return r if r[0].ndim else tuple(v[()] for v in r)


# -- arithmetic -------------------------------------------------------------------------

def neg(lo, hi):
    """``-[x] = [-x_hi, -x_lo]`` (exact).

    Examples
    --------
    >>> [float(v) for v in neg(1.0, 2.0)]
    [-2.0, -1.0]
    """
    return _run(_E.vec_neg, lo, hi)


def add(alo, ahi, blo, bhi):
    """``[a] + [b] = [a_lo + b_lo, a_hi + b_hi]``, rounded outward.

    A NaN bound (``∞ - ∞``, only with an empty or infinite-point operand) becomes ±∞.

    Examples
    --------
    >>> lo, hi = add(np.array([0.1, 1.0]), np.array([0.2, 2.0]), 0.2, 0.3)
    >>> bool(lo[0] <= 0.1 + 0.2 <= hi[0]), hi[1] > 2.3
    (True, np.True_)
    """
    return _run(_E.vec_add, alo, ahi, blo, bhi)


def sub(alo, ahi, blo, bhi):
    """``[a] - [b] = [a_lo - b_hi, a_hi - b_lo]``, rounded outward.

    Examples
    --------
    >>> [float(v) for v in sub(1.0, 2.0, 1.0, 1.0)]   # [0, 1], one ulp out
    [-5e-324, 1.0000000000000002]
    """
    return _run(_E.vec_sub, alo, ahi, blo, bhi)


def mul(alo, ahi, blo, bhi):
    """``[a]·[b] = [min, max]`` of the four endpoint products, rounded outward.

    The convention ``0 · ∞ = 0`` holds: a NaN corner product is dropped (the other
    corner on its edge bounds it), and a result with no finite corner is the whole line.

    Examples
    --------
    >>> [float(v) for v in mul(-1.0, 2.0, 3.0, 4.0)]
    [-4.000000000000001, 8.000000000000002]
    >>> [float(v) for v in mul(0.0, 0.0, 1.0, np.inf)]   # 0 · [1, ∞] = 0
    [-5e-324, 5e-324]
    """
    return _run(_E.vec_mul, alo, ahi, blo, bhi)


def scale(c: float, lo, hi):
    """``c·[x]`` for a float constant ``c`` (exact in ``c``), rounded outward.

    Examples
    --------
    >>> [float(v) for v in scale(-2.0, 1.0, 3.0)]
    [-6.000000000000001, -1.9999999999999998]
    """
    return _run(_E.vec_scale, float(c), lo, hi)


def div(alo, ahi, blo, bhi):
    """``[a] / [b] = hull {a/b | a ∈ [a], b ∈ [b], b ≠ 0}``, rounded outward.

    Where ``[b]`` holds 0 in its interior the result is the whole line; where ``[b]``
    touches 0 only at an endpoint it is the hull of the endpoint quotients with the
    one-sided limits ``a/0⁺ = ±∞``, ``a/0⁻ = ∓∞`` (a half-line when ``0 ∉ [a]``, and
    ``[0, 0]`` when ``[a] = [0, 0]``); where ``[b] = [0, 0]`` the set is empty.

    Examples
    --------
    >>> [float(v) for v in div(1.0, 1.0, 0.0, 2.0)]   # 1/[0, 2] = [1/2, ∞)
    [0.49999999999999994, inf]
    >>> [float(v) for v in div(1.0, 1.0, -1.0, 2.0)]
    [-inf, inf]
    """
    return _run(_E.vec_div, alo, ahi, blo, bhi)


def sqr(lo, hi):
    """``[x]² = [min x², max x²]`` (0 when ``0 ∈ [x]``), rounded outward.

    Examples
    --------
    >>> [float(v) for v in sqr(-1.0, 3.0)]
    [0.0, 9.000000000000002]
    """
    return _run(_E.vec_sqr, lo, hi)


def pow_int(lo, hi, n: int):
    """``[x]^n`` for an integer ``n`` (negative: ``1 / [x]^|n|``), rounded outward.

    ``n = 2`` is :func:`sqr`; other powers ``|n| ≥ 3`` use ``pow`` of the C library,
    with the margin ``KERNEL_ULPS``.

    Examples
    --------
    >>> lo, hi = pow_int(-2.0, 1.0, 3)
    >>> bool(lo <= -8.0 < 1.0 <= hi), float(hi) < 1.0 + 1e-14
    (True, True)
    >>> [float(v) for v in pow_int(2.0, 4.0, 0)]
    [1.0, 1.0]
    """
    return _run_n(_E.vec_pow_int, int(n), lo, hi)


def sqrt(lo, hi):
    """``√[x]`` over ``[x] ∩ [0, ∞)``; empty where ``x_hi < 0``.

    Examples
    --------
    >>> [float(v) for v in sqrt(-1.0, 4.0)]
    [0.0, 2.0000000000000004]
    >>> [float(v) for v in sqrt(-2.0, -1.0)]   # empty
    [inf, -inf]
    """
    return _run(_E.vec_sqrt, lo, hi)


def exp(lo, hi):
    """``exp[x]`` (increasing), with the margin ``KERNEL_ULPS``.

    Examples
    --------
    >>> lo, hi = exp(0.0, 1.0)
    >>> bool(lo <= 1.0 and float(np.e) <= hi < float(np.e) + 1e-14)
    True
    """
    return _run(_E.vec_exp, lo, hi)


def log(lo, hi):
    """``log[x]`` over ``[x] ∩ (0, ∞)``; empty where ``x_hi <= 0``.

    Examples
    --------
    >>> lo, hi = log(0.0, 1.0)
    >>> float(lo), bool(0.0 <= hi < 1e-300)
    (-inf, True)
    >>> [float(v) for v in log(-2.0, 0.0)]   # empty
    [inf, -inf]
    """
    return _run(_E.vec_log, lo, hi)


def abs_(lo, hi):
    """``|[x]|`` (exact).

    Examples
    --------
    >>> [float(v) for v in abs_(-3.0, 2.0)]
    [0.0, 3.0]
    """
    return _run(_E.vec_abs_, lo, hi)


def cos(lo, hi):
    """``cos[x]``: the endpoint values widened by the margin, and ±1 where the
    interval may hold a multiple of 2π (max) or an odd multiple of π (min).

    Examples
    --------
    >>> [float(v) for v in cos(-0.5, 4.0)]   # holds 0 and π
    [-1.0, 1.0]
    >>> lo, hi = cos(1.0, 2.0)
    >>> bool(lo <= np.cos(2.0) < np.cos(1.0) <= hi)
    True
    """
    return _run(_E.vec_cos, lo, hi)


def sin(lo, hi):
    """``sin[x]``: as :func:`cos`, with maxima at ``π/2 + 2kπ`` and minima at ``-π/2 + 2kπ``.

    Examples
    --------
    >>> lo, hi = sin(0.0, 2.0)
    >>> bool(lo <= 0.0), float(hi)
    (True, 1.0)
    """
    return _run(_E.vec_sin, lo, hi)


def tan(lo, hi):
    """``tan[x]``: the whole line where ``[x]`` may hold a pole ``π/2 + kπ``,
    else the (increasing) endpoint values with the margin.

    Examples
    --------
    >>> [float(v) for v in tan(1.0, 2.0)]   # holds π/2
    [-inf, inf]
    >>> lo, hi = tan(0.0, 0.5)
    >>> bool(lo <= 0.0 and np.tan(0.5) <= hi)
    True
    """
    return _run(_E.vec_tan, lo, hi)


def _may_hold(ulo, uhi, shift):
    """True where ``[ulo, uhi]`` (values of ``x·s`` computed in floats, ``s`` a float
    near the inverse of a period) may hold a point ``c + k``, k integer.

    Conservative: the computed ``x·s`` is widened by :data:`_REL_PERIOD` relative and
    :data:`_ABS_PERIOD` absolute, which covers the rounding of ``s`` and of the
    product, so any doubt answers True (an extremum wrongly included only widens a
    result, it never loses a point). ``±∞`` bounds answer True.
    """
    if shift:
        ulo, uhi = ulo - shift, uhi - shift
    ulo = ulo - (np.abs(ulo) * _REL_PERIOD + _ABS_PERIOD)
    uhi = uhi + (np.abs(uhi) * _REL_PERIOD + _ABS_PERIOD)
    return np.floor(uhi) >= np.ceil(ulo)


def may_hold_angle(lo, hi, offset):
    """True where ``[lo, hi]`` may hold ``offset + 2kπ`` for an integer k.

    ``offset`` is a float or float array known to a few ulps (an ``atan2``, a sum
    with π); the test is :func:`_may_hold` on ``(x - offset)/2π``, whose margins
    cover those errors, so any doubt answers True. NaN and ±∞ bounds answer True.

    Examples
    --------
    >>> may_hold_angle(np.array([6.0, 1.0]), np.array([6.5, 2.0]), 0.0)
    array([ True, False])
    """
    with quiet():
        ulo = np.multiply(np.subtract(lo, offset), _INV_TWO_PI)
        uhi = np.multiply(np.subtract(hi, offset), _INV_TWO_PI)
        out = _may_hold(ulo, uhi, 0.0)
    return out | ~(np.isfinite(lo) & np.isfinite(hi))


#: bounds of the reduced argument ``y = x - 2kπ`` within which :func:`_bwd_cos_shifted`
#: contracts: the five pieces it looks at cover every solution in ``[-π, 4π]``
_Y_MIN, _Y_MAX = -3.0, 12.5


# -- backward (projection) operators ---------------------------------------------
# Each returns the narrowed arguments of z = f(x[, y]) (already intersected with them).

def bwd_add(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x + y: ``x ← x ∩ (z - y)``, ``y ← y ∩ (z - x)``.

    Examples
    --------
    >>> [float(v) for v in bwd_add(1.0, 1.0, 0.0, 5.0, 0.0, 0.5)]   # x ∈ 1 - [0, 0.5]
    [0.49999999999999994, 1.0000000000000002, 0.0, 0.5]
    """
    return _run(_E.vec_bwd_add, zlo, zhi, xlo, xhi, ylo, yhi)


def bwd_sub(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x - y: ``x ← x ∩ (z + y)``, ``y ← y ∩ (x - z)``.

    Examples
    --------
    >>> [float(v) for v in bwd_sub(1.0, 1.0, 0.0, 5.0, 0.0, 0.5)]   # x ∈ 1 + [0, 0.5]
    [0.9999999999999999, 1.5000000000000002, 0.0, 0.5]
    """
    return _run(_E.vec_bwd_sub, zlo, zhi, xlo, xhi, ylo, yhi)


def bwd_mul(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x·y: ``x ← x ∩ z/y``, ``y ← y ∩ z/x`` (relational division).

    The whole line where ``0 ∈ [z]`` and ``0 ∈ [y]`` (y = 0 satisfies any x), and where
    ``0`` is interior to ``[y]``; elsewhere the hull of the endpoint quotients, with the
    one-sided limits ``z/0⁺``, ``z/0⁻`` where ``[y]`` touches 0.

    Examples
    --------
    >>> [float(v) for v in bwd_mul(6.0, 6.0, 2.0, 3.0, 0.0, 10.0)]   # y ∈ 6/[2, 3]
    [2.0, 3.0, 1.9999999999999998, 3.0000000000000004]
    """
    return _run(_E.vec_bwd_mul, zlo, zhi, xlo, xhi, ylo, yhi)


def bwd_scale(c: float, zlo, zhi, xlo, xhi):
    """z = c·x (c a float): ``x ← x ∩ z/c``; no contraction for c = 0.

    Examples
    --------
    >>> [float(v) for v in bwd_scale(2.0, 2.0, 4.0, 0.0, 10.0)]
    [0.9999999999999999, 2.0000000000000004]
    """
    return _run(_E.vec_bwd_scale, float(c), zlo, zhi, xlo, xhi)


def bwd_div(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x/y: ``x ← x ∩ z·y``, ``y ← y ∩ x/z`` (relational).

    Examples
    --------
    >>> [float(v) for v in bwd_div(2.0, 2.0, 0.0, 10.0, 1.0, 2.0)]   # x ∈ 2·[1, 2]
    [1.9999999999999998, 4.000000000000001, 1.0, 2.0]
    """
    return _run(_E.vec_bwd_div, zlo, zhi, xlo, xhi, ylo, yhi)


def bwd_neg(zlo, zhi, xlo, xhi):
    """z = -x: ``x ← x ∩ -z``.

    Examples
    --------
    >>> [float(v) for v in bwd_neg(1.0, 2.0, -5.0, -1.5)]
    [-2.0, -1.5]
    """
    return _run(_E.vec_bwd_neg, zlo, zhi, xlo, xhi)


def bwd_sqr(zlo, zhi, xlo, xhi):
    """z = x²: ``x ← x ∩ (±√z)`` (hull of the two branches); empty where ``z_hi < 0``.

    Examples
    --------
    >>> [float(v) for v in bwd_sqr(4.0, 9.0, -10.0, 2.5)]   # [-3, -2] ∪ [2, 2.5]
    [-3.0000000000000004, 2.5]
    """
    return _run(_E.vec_bwd_sqr, zlo, zhi, xlo, xhi)


def bwd_pow_int(zlo, zhi, xlo, xhi, n: int):
    """z = x^n, n an integer: ``x`` narrowed to the real n-th roots of ``z``.

    Odd ``n``: one branch; even ``n``: the hull of both; negative ``n``: the roots of
    ``1/z``; ``n = 0``: no contraction. The roots ``n ≥ 3`` carry the relative margin
    ``REL_ROOT``.

    Examples
    --------
    >>> lo, hi = bwd_pow_int(8.0, 27.0, -10.0, 10.0, 3)
    >>> bool(lo <= 2.0 and 3.0 <= hi < 3.0 + 1e-10)
    True
    """
    return _run_n(_E.vec_bwd_pow_int, int(n), zlo, zhi, xlo, xhi)


def bwd_sqrt(zlo, zhi, xlo, xhi):
    """z = √x: ``x ← x ∩ [z_lo², z_hi²]`` over ``z ≥ 0``.

    Examples
    --------
    >>> [float(v) for v in bwd_sqrt(2.0, 3.0, 0.0, 100.0)]
    [3.9999999999999996, 9.000000000000002]
    """
    return _run(_E.vec_bwd_sqrt, zlo, zhi, xlo, xhi)


def bwd_exp(zlo, zhi, xlo, xhi):
    """z = exp x: ``x ← x ∩ log z``.

    Examples
    --------
    >>> lo, hi = bwd_exp(1.0, np.e, -5.0, 5.0)
    >>> bool(lo <= 0.0 and 1.0 <= hi < 1.0 + 1e-14)
    True
    """
    return _run(_E.vec_bwd_exp, zlo, zhi, xlo, xhi)


def bwd_log(zlo, zhi, xlo, xhi):
    """z = log x: ``x ← x ∩ exp z``.

    Examples
    --------
    >>> lo, hi = bwd_log(0.0, 1.0, -5.0, 5.0)
    >>> bool(lo <= 1.0 and float(np.e) <= hi < float(np.e) + 1e-14)
    True
    """
    return _run(_E.vec_bwd_log, zlo, zhi, xlo, xhi)


def bwd_abs(zlo, zhi, xlo, xhi):
    """z = |x|: ``x ← x ∩ ([z] ∪ -[z])``.

    Examples
    --------
    >>> [float(v) for v in bwd_abs(1.0, 2.0, -5.0, 1.5)]   # [-2, -1] ∪ [1, 1.5]
    [-2.0, 1.5]
    """
    return _run(_E.vec_bwd_abs, zlo, zhi, xlo, xhi)


def bwd_cos(zlo, zhi, xlo, xhi):
    """z = cos x: ``x ← x ∩ ⋃_k (±acos[z] + 2kπ)``, as the hull of the pieces in [x].

    With ``k = ⌊x_lo/2π⌋`` and ``S = 2kπ`` (an interval), the reduced argument
    ``[y] = [x] - S`` lies near ``[0, 2π + w)``; the solutions of ``cos y ∈ [z]`` in
    ``[-π, 4π]`` lie in the five pieces ``-[a]``, ``[a]``, ``2π - [a]``, ``2π + [a]``,
    ``4π - [a]`` with ``[a] = acos([z] ∩ [-1, 1])``. Where ``[y]`` leaves
    ``[-3, 12.5]`` (an ``[x]`` about 3π wide, or unbounded) ``[x]`` is left as it is.
    The shift by ``2kπ`` is done in interval arithmetic, so it never loses a point.

    Examples
    --------
    >>> lo, hi = bwd_cos(1.0, 1.0, -1.0, 1.0)   # cos x = 1 on [-1, 1]: x = 0
    >>> bool(lo <= 0.0 <= hi and hi - lo < 1e-8)
    True
    """
    return _run(_E.vec_bwd_cos, zlo, zhi, xlo, xhi)


def bwd_sin(zlo, zhi, xlo, xhi):
    """z = sin x = cos(x - π/2): as :func:`bwd_cos`, on ``x - π/2`` (in interval arithmetic).

    Examples
    --------
    >>> lo, hi = bwd_sin(1.0, 1.0, 0.0, 3.0)   # sin x = 1 on [0, 3]: x = π/2
    >>> bool(lo <= np.pi / 2 <= hi and hi - lo < 1e-7)
    True
    """
    return _run(_E.vec_bwd_sin, zlo, zhi, xlo, xhi)


def bwd_tan(zlo, zhi, xlo, xhi):
    """z = tan x: ``x ← x ∩ ∪_k (atan[z] + kπ)``.

    On a branch free of poles, one k. A box narrower than 3 that may hold a pole
    meets at most two branches: the hull of its parts on the four branches around
    its middle (the pole itself is no solution: a box around a pole whose values
    near the pole miss ``z`` is proved empty). Wider boxes are left as they are.

    Examples
    --------
    >>> lo, hi = bwd_tan(1.0, 1.0, 3.0, 4.0)   # tan x = 1 on [3, 4]: x = 5π/4
    >>> bool(lo <= 5 * np.pi / 4 <= hi and hi - lo < 1e-14)
    True
    """
    return _run(_E.vec_bwd_tan, zlo, zhi, xlo, xhi)
