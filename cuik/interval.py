"""Rigorous interval arithmetic over numpy arrays.

An interval is a pair of float arrays ``(lo, hi)``; every function works
element-wise on arrays of any (broadcastable) shape, so one call processes a
whole batch of boxes. Every result is rounded *outward*: the computed interval
contains the exact real range of the operation over its arguments. Rounding
lives in two helpers, :func:`down` and :func:`up` (one ulp outward with
``np.nextafter``); the transcendental functions, which numpy evaluates to within
a few ulps but not correctly rounded, get the documented margin :data:`TRANS_ULPS`.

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

INF = np.inf

#: margin, in ulps, added outward to numpy's sin, cos, tan, exp, log, sqrt, power
TRANS_ULPS = 4
#: absolute margin added to sin/cos results (guards results near 0, whose ulp is tiny)
TRIG_ABS = 2.0 ** -60

def _quiet():
    """Silence the warnings of inf - inf, 0 · inf and 1/0, which the code handles."""
    return np.errstate(invalid="ignore", divide="ignore", over="ignore")


def down(x):
    """The next float below ``x`` (one ulp outward); ``-inf`` stays ``-inf``."""
    return np.nextafter(x, -INF)


def up(x):
    """The next float above ``x`` (one ulp outward); ``+inf`` stays ``+inf``."""
    return np.nextafter(x, INF)


def _down_k(x, k=TRANS_ULPS):
    x = np.asarray(x, dtype=float)
    return x - k * np.spacing(np.abs(x)) - (k * 2.0 ** -1074)


def _up_k(x, k=TRANS_ULPS):
    x = np.asarray(x, dtype=float)
    return x + k * np.spacing(np.abs(x)) + (k * 2.0 ** -1074)


def _enclose_const(value: float) -> tuple[float, float]:
    return float(down(value)), float(up(value))


#: enclosures of π, 2π and π/2 (each one ulp either side of the float)
PI = _enclose_const(math.pi)
TWO_PI = _enclose_const(2 * math.pi)
HALF_PI = _enclose_const(math.pi / 2)


def _fix(lo, hi):
    """Replace NaN bounds produced by ``inf - inf`` or ``0 * inf`` by the sound ±inf."""
    lo = np.where(np.isnan(lo), -INF, lo)
    hi = np.where(np.isnan(hi), INF, hi)
    return lo, hi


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
    with _quiet():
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


# -- arithmetic -------------------------------------------------------------------

def neg(lo, hi):
    """``-[x] = [-x_hi, -x_lo]`` (exact)."""
    return -np.asarray(hi), -np.asarray(lo)


def add(alo, ahi, blo, bhi):
    """``[a] + [b] = [a_lo + b_lo, a_hi + b_hi]``, rounded outward."""
    with _quiet():
        return _fix(down(np.add(alo, blo)), up(np.add(ahi, bhi)))


def sub(alo, ahi, blo, bhi):
    """``[a] - [b] = [a_lo - b_hi, a_hi - b_lo]``, rounded outward."""
    with _quiet():
        return _fix(down(np.subtract(alo, bhi)), up(np.subtract(ahi, blo)))


def _prod(a, b):
    """Endpoint product with the interval convention ``0 · ∞ = 0``."""
    with _quiet():
        p = np.multiply(a, b)
    return np.where(np.isnan(p), 0.0, p)


def mul(alo, ahi, blo, bhi):
    """``[a]·[b] = [min, max]`` of the four endpoint products, rounded outward."""
    p1, p2, p3, p4 = _prod(alo, blo), _prod(alo, bhi), _prod(ahi, blo), _prod(ahi, bhi)
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return down(lo), up(hi)


def scale(c: float, lo, hi):
    """``c·[x]`` for a float constant ``c`` (exact in ``c``), rounded outward."""
    if c >= 0:
        a, b = _prod(c, lo), _prod(c, hi)
    else:
        a, b = _prod(c, hi), _prod(c, lo)
    return down(a), up(b)


def div(alo, ahi, blo, bhi):
    """``[a] / [b] = hull {a/b | a ∈ [a], b ∈ [b], b ≠ 0}``, rounded outward.

    Where ``[b]`` holds 0 in its interior the result is the whole line (unless
    ``[a]`` lies on one side of 0 and ``[b]`` touches 0 only at an endpoint, when it
    is a half-line); where ``[b] = [0, 0]`` the set is empty.
    """
    alo, ahi, blo, bhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alo, ahi, blo, bhi)))
    with _quiet():
        # 1/[b] where 0 ∉ [b]
        ilo, ihi = down(1.0 / bhi), up(1.0 / blo)
        ilo = np.where(np.isinf(bhi) & (bhi > 0), 0.0, ilo)  # 1/+inf = 0, keep sign-safe
        ihi = np.where(np.isinf(blo) & (blo < 0), 0.0, ihi)
    # rounding of 1/b is outward already; the product rounds again
    lo, hi = mul(alo, ahi, ilo, ihi)
    pos_b = blo > 0
    neg_b = bhi < 0
    out_lo = np.where(pos_b | neg_b, lo, -INF)
    out_hi = np.where(pos_b | neg_b, hi, INF)
    # b = [0, b_hi] with b_hi > 0
    with _quiet():
        q_lo_pos = down(alo / bhi)   # a > 0: [a_lo / b_hi, +inf)
        q_hi_neg = up(ahi / bhi)     # a < 0: (-inf, a_hi / b_hi]
        r_hi_pos = up(alo / blo)     # b = [b_lo, 0], a > 0: (-inf, a_lo / b_lo]
        r_lo_neg = down(ahi / blo)   # b = [b_lo, 0], a < 0: [a_hi / b_lo, +inf)
    zero_lo = (blo == 0) & (bhi > 0)
    zero_hi = (bhi == 0) & (blo < 0)
    a_pos, a_neg = alo > 0, ahi < 0
    out_lo = np.where(zero_lo & a_pos, np.nan_to_num(q_lo_pos, nan=0.0), out_lo)
    out_hi = np.where(zero_lo & a_neg, np.nan_to_num(q_hi_neg, nan=0.0), out_hi)
    out_hi = np.where(zero_hi & a_pos, np.nan_to_num(r_hi_pos, nan=0.0), out_hi)
    out_lo = np.where(zero_hi & a_neg, np.nan_to_num(r_lo_neg, nan=0.0), out_lo)
    # b = [0, 0]: no real quotient
    point_zero = (blo == 0) & (bhi == 0)
    out_lo = np.where(point_zero, INF, out_lo)
    out_hi = np.where(point_zero, -INF, out_hi)
    return out_lo, out_hi


def sqr(lo, hi):
    """``[x]² = [min x², max x²]`` (0 when ``0 ∈ [x]``), rounded outward."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = lo * lo, hi * hi
    mn = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(a, b))
    return np.maximum(down(mn), 0.0), up(np.maximum(a, b))


def pow_int(lo, hi, n: int):
    """``[x]^n`` for an integer ``n`` (negative: ``1 / [x]^|n|``), rounded outward."""
    n = int(n)
    if n == 0:
        return np.ones_like(np.asarray(lo, dtype=float)), np.ones_like(np.asarray(hi, dtype=float))
    if n < 0:
        plo, phi = pow_int(lo, hi, -n)
        return div(1.0, 1.0, plo, phi)
    if n == 1:
        return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if n == 2:
        return sqr(lo, hi)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = np.power(lo, n), np.power(hi, n)
    if n % 2:  # odd: increasing
        return _down_k(a), _up_k(b)
    mn = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(a, b))
    return np.maximum(_down_k(mn), 0.0), _up_k(np.maximum(a, b))


def sqrt(lo, hi):
    """``√[x]`` over ``[x] ∩ [0, ∞)``; empty where ``x_hi < 0``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = np.sqrt(np.maximum(lo, 0.0)), np.sqrt(hi)
    rlo = np.maximum(down(a), 0.0)
    rhi = up(b)
    return np.where(hi < 0, INF, rlo), np.where(hi < 0, -INF, rhi)


def exp(lo, hi):
    """``exp[x]`` (increasing), with the margin :data:`TRANS_ULPS`."""
    with _quiet():
        a, b = np.exp(lo), np.exp(hi)
    return np.maximum(_down_k(a), 0.0), _up_k(b)


def log(lo, hi):
    """``log[x]`` over ``[x] ∩ (0, ∞)``; empty where ``x_hi <= 0``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a = np.where(lo > 0, np.log(np.where(lo > 0, lo, 1.0)), -INF)
        b = np.log(hi)
    rlo, rhi = _down_k(a), _up_k(b)
    empty = hi <= 0
    return np.where(empty, INF, rlo), np.where(empty, -INF, rhi)


def abs_(lo, hi):
    """``|[x]|`` (exact)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    mn = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return mn, np.maximum(np.abs(lo), np.abs(hi))


def _contains_point_of(lo, hi, offset_lo, offset_hi, period_lo, period_hi):
    """True where ``[lo, hi]`` may hold a point ``offset + k·period``, k integer.

    Conservative: the offset and period are enclosures, and any doubt answers True
    (an extremum wrongly included only widens a result, it never loses a point).
    """
    with _quiet():
        k = np.ceil((lo - offset_hi) / period_lo - 1e-9 * (1.0 + np.abs(lo) / period_lo))
        k = np.where(np.isfinite(k), k, 0.0)
        # smallest point offset + k·period candidate ≥ lo (enclosed), check ≤ hi
        point_lo = np.minimum(k * period_lo, k * period_hi) + offset_lo
        point_lo = point_lo - 1e-12 * (1.0 + np.abs(point_lo))
    return point_lo <= hi


def cos(lo, hi):
    """``cos[x]``: the endpoint values widened by the margin, and ±1 where the
    interval may hold a multiple of 2π (max) or an odd multiple of π (min)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = np.cos(lo), np.cos(hi)
    rlo = np.minimum(a, b)
    rhi = np.maximum(a, b)
    rlo = _down_k(rlo) - TRIG_ABS
    rhi = _up_k(rhi) + TRIG_ABS
    with _quiet():
        wide = ~((hi - lo) < 6.0) | ~np.isfinite(lo) | ~np.isfinite(hi)
    has_max = wide | _contains_point_of(lo, hi, 0.0, 0.0, TWO_PI[0], TWO_PI[1])
    has_min = wide | _contains_point_of(lo, hi, PI[0], PI[1], TWO_PI[0], TWO_PI[1])
    rhi = np.where(has_max, 1.0, np.minimum(rhi, 1.0))
    rlo = np.where(has_min, -1.0, np.maximum(rlo, -1.0))
    return rlo, rhi


def sin(lo, hi):
    """``sin[x]``: as :func:`cos`, with maxima at ``π/2 + 2kπ`` and minima at ``-π/2 + 2kπ``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = np.sin(lo), np.sin(hi)
    rlo = _down_k(np.minimum(a, b)) - TRIG_ABS
    rhi = _up_k(np.maximum(a, b)) + TRIG_ABS
    with _quiet():
        wide = ~((hi - lo) < 6.0) | ~np.isfinite(lo) | ~np.isfinite(hi)
    has_max = wide | _contains_point_of(lo, hi, HALF_PI[0], HALF_PI[1], TWO_PI[0], TWO_PI[1])
    has_min = wide | _contains_point_of(lo, hi, -HALF_PI[1], -HALF_PI[0], TWO_PI[0], TWO_PI[1])
    rhi = np.where(has_max, 1.0, np.minimum(rhi, 1.0))
    rlo = np.where(has_min, -1.0, np.maximum(rlo, -1.0))
    return rlo, rhi


def tan(lo, hi):
    """``tan[x]``: the whole line where ``[x]`` may hold a pole ``π/2 + kπ``,
    else the (increasing) endpoint values with the margin."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with _quiet():
        a, b = np.tan(lo), np.tan(hi)
    with _quiet():
        pole = ~((hi - lo) < 3.0) | ~np.isfinite(lo) | ~np.isfinite(hi) | \
            _contains_point_of(lo, hi, HALF_PI[0], HALF_PI[1], PI[0], PI[1])
    return np.where(pole, -INF, _down_k(a) - TRIG_ABS), np.where(pole, INF, _up_k(b) + TRIG_ABS)


# -- backward (projection) operators ---------------------------------------------
# Each returns the narrowed arguments of z = f(x[, y]); the caller intersects.

def bwd_add(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x + y: ``x ← x ∩ (z - y)``, ``y ← y ∩ (z - x)``."""
    nxlo, nxhi = intersect(xlo, xhi, *sub(zlo, zhi, ylo, yhi))
    nylo, nyhi = intersect(ylo, yhi, *sub(zlo, zhi, nxlo, nxhi))
    return nxlo, nxhi, nylo, nyhi


def bwd_sub(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x - y: ``x ← x ∩ (z + y)``, ``y ← y ∩ (x - z)``."""
    nxlo, nxhi = intersect(xlo, xhi, *add(zlo, zhi, ylo, yhi))
    nylo, nyhi = intersect(ylo, yhi, *sub(nxlo, nxhi, zlo, zhi))
    return nxlo, nxhi, nylo, nyhi


def _bwd_mul_one(zlo, zhi, xlo, xhi, ylo, yhi):
    """``x ← x ∩ {x | ∃ y ∈ [y], x·y ∈ [z]}``: no contraction where 0 ∈ [z] and 0 ∈ [y]."""
    qlo, qhi = div(zlo, zhi, ylo, yhi)
    free = (zlo <= 0) & (zhi >= 0) & (ylo <= 0) & (yhi >= 0)
    qlo = np.where(free, -INF, qlo)
    qhi = np.where(free, INF, qhi)
    return intersect(xlo, xhi, qlo, qhi)


def bwd_mul(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x·y: ``x ← x ∩ z/y``, ``y ← y ∩ z/x`` (relational division)."""
    nxlo, nxhi = _bwd_mul_one(zlo, zhi, xlo, xhi, ylo, yhi)
    nylo, nyhi = _bwd_mul_one(zlo, zhi, ylo, yhi, nxlo, nxhi)
    return nxlo, nxhi, nylo, nyhi


def bwd_scale(c: float, zlo, zhi, xlo, xhi):
    """z = c·x (c a float): ``x ← x ∩ z/c``; no contraction for c = 0."""
    if c == 0:
        return xlo, xhi
    return intersect(xlo, xhi, *div(zlo, zhi, c, c))


def bwd_div(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x/y: ``x ← x ∩ z·y``, ``y ← y ∩ x/z`` (relational)."""
    nxlo, nxhi = intersect(xlo, xhi, *mul(zlo, zhi, ylo, yhi))
    nylo, nyhi = _bwd_mul_one(nxlo, nxhi, ylo, yhi, zlo, zhi)
    return nxlo, nxhi, nylo, nyhi


def bwd_neg(zlo, zhi, xlo, xhi):
    """z = -x: ``x ← x ∩ -z``."""
    return intersect(xlo, xhi, -np.asarray(zhi), -np.asarray(zlo))


def _root_hull_even(zlo, zhi, xlo, xhi, n):
    """x ∩ {x | x^n ∈ [z]} for even n: x ∈ ±[z_lo^(1/n), z_hi^(1/n)], hull of both sides."""
    zlo = np.maximum(zlo, 0.0)
    with _quiet():
        if n == 2:
            rlo, rhi = np.sqrt(zlo), np.sqrt(zhi)
            rlo, rhi = np.maximum(down(rlo), 0.0), up(rhi)
        else:
            rlo = np.maximum(_down_k(np.power(zlo, 1.0 / n)), 0.0)
            rhi = _up_k(np.power(zhi, 1.0 / n))
    rhi = np.where(np.isnan(rhi), INF, rhi)
    plo, phi = intersect(xlo, xhi, rlo, rhi)
    mlo, mhi = intersect(xlo, xhi, -rhi, -rlo)
    lo, hi = hull(mlo, mhi, plo, phi)
    empty = zhi < 0
    return np.where(empty, INF, lo), np.where(empty, -INF, hi)


def bwd_sqr(zlo, zhi, xlo, xhi):
    """z = x²: ``x ← x ∩ (±√z)`` (hull of the two branches)."""
    return _root_hull_even(zlo, zhi, xlo, xhi, 2)


def bwd_pow_int(zlo, zhi, xlo, xhi, n: int):
    """z = x^n, n an integer: ``x`` narrowed to the real n-th roots of ``z``."""
    n = int(n)
    if n == 0:
        return xlo, xhi
    if n < 0:  # z = 1/x^|n|  =>  x^|n| = 1/z
        wlo, whi = div(1.0, 1.0, zlo, zhi)
        return bwd_pow_int(wlo, whi, xlo, xhi, -n)
    if n == 1:
        return intersect(xlo, xhi, zlo, zhi)
    if n % 2 == 0:
        return _root_hull_even(zlo, zhi, xlo, xhi, n)
    with _quiet():
        rlo = np.sign(zlo) * np.power(np.abs(zlo), 1.0 / n)
        rhi = np.sign(zhi) * np.power(np.abs(zhi), 1.0 / n)
    return intersect(xlo, xhi, _down_k(rlo), _up_k(rhi))


def bwd_sqrt(zlo, zhi, xlo, xhi):
    """z = √x: ``x ← x ∩ [z_lo², z_hi²]`` over ``z ≥ 0``."""
    zlo = np.maximum(zlo, 0.0)
    slo, shi = sqr(zlo, zhi)
    lo, hi = intersect(xlo, xhi, slo, shi)
    empty = np.asarray(zhi) < 0
    return np.where(empty, INF, lo), np.where(empty, -INF, hi)


def bwd_exp(zlo, zhi, xlo, xhi):
    """z = exp x: ``x ← x ∩ log z``."""
    return intersect(xlo, xhi, *log(zlo, zhi))


def bwd_log(zlo, zhi, xlo, xhi):
    """z = log x: ``x ← x ∩ exp z``."""
    return intersect(xlo, xhi, *exp(zlo, zhi))


def bwd_abs(zlo, zhi, xlo, xhi):
    """z = |x|: ``x ← x ∩ ([z] ∪ -[z])``."""
    zlo = np.maximum(zlo, 0.0)
    plo, phi = intersect(xlo, xhi, zlo, zhi)
    mlo, mhi = intersect(xlo, xhi, -np.asarray(zhi), -np.asarray(zlo))
    return hull(mlo, mhi, plo, phi)


def _acos_enclosure(zlo, zhi):
    """``[acos z_hi, acos z_lo]`` over ``[z] ∩ [-1, 1]``, with the margin."""
    zlo, zhi = np.clip(zlo, -1.0, 1.0), np.clip(zhi, -1.0, 1.0)
    with _quiet():
        a, b = np.arccos(zhi), np.arccos(zlo)
    return np.maximum(_down_k(a) - TRIG_ABS, 0.0), np.minimum(_up_k(b) + TRIG_ABS, PI[1])


def bwd_cos(zlo, zhi, xlo, xhi):
    """z = cos x: ``x ← x ∩ ⋃_k (±acos[z] + 2kπ)``, as the hull of the pieces in [x].

    Where ``[x]`` is wider than 2π (or unbounded) only ``z ∩ [-1, 1]`` is used.
    The shift by ``2kπ`` is done in interval arithmetic, so it never loses a point.
    """
    xlo, xhi, zlo, zhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (xlo, xhi, zlo, zhi)))
    empty = (zhi < -1.0) | (zlo > 1.0)
    with _quiet():
        ok = np.isfinite(xlo) & np.isfinite(xhi) & ((xhi - xlo) < 6.0)
    alo, ahi = _acos_enclosure(zlo, zhi)
    with _quiet():
        k = np.floor(np.where(ok, xlo, 0.0) / TWO_PI[1])
    # the k-th period starts at k·2π; candidate pieces: ±[a] + 2(k+j)π, j = 0, 1, and -[a] + 2(k+2)π
    out_lo = np.full(xlo.shape, INF)
    out_hi = np.full(xlo.shape, -INF)
    for j in (-1, 0, 1, 2):
        slo, shi = mul(k + j, k + j, TWO_PI[0], TWO_PI[1])
        for plo, phi in ((alo, ahi), (-ahi, -alo)):
            clo, chi = add(plo, phi, slo, shi)
            ilo, ihi = intersect(xlo, xhi, clo, chi)
            out_lo, out_hi = hull(out_lo, out_hi, ilo, ihi)
    lo = np.where(ok, out_lo, xlo)
    hi = np.where(ok, out_hi, xhi)
    return np.where(empty, INF, lo), np.where(empty, -INF, hi)


def bwd_sin(zlo, zhi, xlo, xhi):
    """z = sin x = cos(x - π/2): project through :func:`bwd_cos` on ``x - π/2``."""
    ylo, yhi = sub(xlo, xhi, HALF_PI[0], HALF_PI[1])
    nylo, nyhi = bwd_cos(zlo, zhi, ylo, yhi)
    blo, bhi = add(nylo, nyhi, HALF_PI[0], HALF_PI[1])
    lo, hi = intersect(xlo, xhi, blo, bhi)
    empty = nylo > nyhi
    return np.where(empty, INF, lo), np.where(empty, -INF, hi)


def bwd_tan(zlo, zhi, xlo, xhi):
    """z = tan x: on a branch free of poles, ``x ← x ∩ (atan[z] + kπ)``."""
    xlo, xhi, zlo, zhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (xlo, xhi, zlo, zhi)))
    with _quiet():
        pole = ~((xhi - xlo) < 3.0) | ~np.isfinite(xlo) | ~np.isfinite(xhi) | \
            _contains_point_of(xlo, xhi, HALF_PI[0], HALF_PI[1], PI[0], PI[1])
    with _quiet():
        k = np.round(np.where(pole, 0.0, 0.5 * (xlo + xhi)) / PI[0])
        alo = _down_k(np.arctan(zlo)) - TRIG_ABS
        ahi = _up_k(np.arctan(zhi)) + TRIG_ABS
    slo, shi = mul(k, k, PI[0], PI[1])
    clo, chi = add(alo, ahi, slo, shi)
    lo, hi = intersect(xlo, xhi, clo, chi)
    return np.where(pole, xlo, lo), np.where(pole, xhi, hi)
