"""The numpy implementations of cuik's interval operations: the test reference.

These are the vectorised numpy functions that ``cuik.core.interval`` held before
its operations became thin wrappers over the compiled engine (``cuik.core._engine``,
``src/engine/vector_ops.hpp`` looping over the scalar functions of
``src/engine/interval.hpp``). They are kept verbatim, naive and readable, under the
same names, so that tests can compare the compiled operations with them:
``+ - · / sqrt`` (and the operations built from them alone) bit for bit, the
transcendental ones (whose compiled margin, ``KERNEL_ULPS``, is wider) by containment.

The set helpers with no compiled twin (``quiet``, ``intersect``, ``hull``, the
enclosures of π) and the margins (``TRANS_ULPS``, ``TRIG_ABS``, ``_REL_K`` …, documented
there) are taken from ``cuik.core.interval``, where they still live.
"""

from __future__ import annotations

import numpy as np

from cuik.core.interval import (  # noqa: F401  (re-exported for the tests)
    _ABS_PERIOD,
    _FOUR_PI,
    _INV_PI,
    _INV_TWO_PI,
    _REL_K,
    _REL_PERIOD,
    _REL_ROOT,
    _TINY_K,
    _Y_MAX,
    _Y_MIN,
    HALF_PI,
    INF,
    MAX,
    PI,
    TRANS_ULPS,
    TRIG_ABS,
    TWO_PI,
    contains,
    fix_nan,
    hull,
    intersect,
    is_empty,
    midpoint,
    quiet,
    width,
)

_nextafter = np.nextafter
_minimum, _maximum, _fmin, _fmax = np.minimum, np.maximum, np.fmin, np.fmax
_where = np.where


def down(x):
    """The next float below ``x`` (one ulp outward); ``-inf`` stays ``-inf``."""
    return _nextafter(x, -INF)


def up(x):
    """The next float above ``x`` (one ulp outward); ``+inf`` stays ``+inf``."""
    return _nextafter(x, INF)


def _down_k(x, k=TRANS_ULPS):
    """``x`` lowered by at least ``k`` ulps: ``x - (|x|·(k+1)·2^-52 + k·2^-1074)``.

    ``+inf`` (an overflow) becomes ``(1 - ε)·MAX``, ``-inf`` stays; NaN stays NaN.
    """
    x = _minimum(x, MAX)
    return x - (np.abs(x) * ((k + 1) * 2.0 ** -52) + k * 2.0 ** -1074)


def _up_k(x, k=TRANS_ULPS):
    """``x`` raised by at least ``k`` ulps (mirror of :func:`_down_k`)."""
    x = _maximum(x, -MAX)
    return x + (np.abs(x) * ((k + 1) * 2.0 ** -52) + k * 2.0 ** -1074)


# -- arithmetic -------------------------------------------------------------------
# The private helpers ``_add``, ``_sub``, ``_mul``… expect the caller to have
# silenced the floating-point warnings (one ``np.errstate`` per public call).

def _add(alo, ahi, blo, bhi):
    return (_fmax(_nextafter(np.add(alo, blo), -INF), -INF),
            _fmin(_nextafter(np.add(ahi, bhi), INF), INF))


def _sub(alo, ahi, blo, bhi):
    return (_fmax(_nextafter(np.subtract(alo, bhi), -INF), -INF),
            _fmin(_nextafter(np.subtract(ahi, blo), INF), INF))


def _mul(alo, ahi, blo, bhi):
    p1, p2 = np.multiply(alo, blo), np.multiply(alo, bhi)
    p3, p4 = np.multiply(ahi, blo), np.multiply(ahi, bhi)
    # fmin/fmax skip the NaN of a corner 0·∞, which the other corner on the same
    # edge (0·finite = 0, or ±∞) dominates; all four NaN only for [0,0]·[-∞,∞]
    lo = _fmin(_fmin(p1, p2), _fmin(p3, p4))
    hi = _fmax(_fmax(p1, p2), _fmax(p3, p4))
    return _fmax(_nextafter(lo, -INF), -INF), _fmin(_nextafter(hi, INF), INF)


def neg(lo, hi):
    """``-[x] = [-x_hi, -x_lo]`` (exact)."""
    return -np.asarray(hi), -np.asarray(lo)


def add(alo, ahi, blo, bhi):
    """``[a] + [b] = [a_lo + b_lo, a_hi + b_hi]``, rounded outward.

    A NaN bound (``∞ - ∞``, only with an empty or infinite-point operand) becomes ±∞.
    """
    with quiet():
        return _add(alo, ahi, blo, bhi)


def sub(alo, ahi, blo, bhi):
    """``[a] - [b] = [a_lo - b_hi, a_hi - b_lo]``, rounded outward."""
    with quiet():
        return _sub(alo, ahi, blo, bhi)


def mul(alo, ahi, blo, bhi):
    """``[a]·[b] = [min, max]`` of the four endpoint products, rounded outward.

    The convention ``0 · ∞ = 0`` holds: a NaN corner product is dropped (the other
    corner on its edge bounds it), and a result with no finite corner is the whole line.
    """
    with quiet():
        return _mul(alo, ahi, blo, bhi)


def scale(c: float, lo, hi):
    """``c·[x]`` for a float constant ``c`` (exact in ``c``), rounded outward."""
    c = float(c)
    if c == 0.0:  # 0 · x = 0, also for x = ±inf
        z = np.zeros(np.broadcast(lo, hi).shape)
        return z, z.copy()
    with quiet():
        a, b = np.multiply(c, lo), np.multiply(c, hi)
    if c < 0:
        a, b = b, a
    return _nextafter(a, -INF), _nextafter(b, INF)


def _div(alo, ahi, blo, bhi):
    # a zero lower bound of [b] is +0 (b tends to 0 from above), a zero upper bound
    # is -0, so that a/0 gets the sign of the one-sided limit
    bl = np.add(blo, 0.0)
    bh = np.negative(np.subtract(0.0, bhi))
    q1, q2, q3, q4 = alo / bl, alo / bh, ahi / bl, ahi / bh
    # NaN corners (0/0, ∞/∞) are dominated by the other corner on their edge
    lo = _nextafter(_fmin(_fmin(q1, q2), _fmin(q3, q4)), -INF)
    hi = _nextafter(_fmax(_fmax(q1, q2), _fmax(q3, q4)), INF)
    straddle = (blo < 0) & (bhi > 0)
    point_zero = (blo == 0) & (bhi == 0)
    lo = _where(straddle, -INF, _where(point_zero, INF, _fmax(lo, -INF)))
    hi = _where(straddle, INF, _where(point_zero, -INF, _fmin(hi, INF)))
    return lo, hi


def div(alo, ahi, blo, bhi):
    """``[a] / [b] = hull {a/b | a ∈ [a], b ∈ [b], b ≠ 0}``, rounded outward.

    Where ``[b]`` holds 0 in its interior the result is the whole line; where ``[b]``
    touches 0 only at an endpoint it is the hull of the endpoint quotients with the
    one-sided limits ``a/0⁺ = ±∞``, ``a/0⁻ = ∓∞`` (a half-line when ``0 ∉ [a]``, and
    ``[0, 0]`` when ``[a] = [0, 0]``); where ``[b] = [0, 0]`` the set is empty.
    """
    with quiet():
        return _div(alo, ahi, blo, bhi)


def sqr(lo, hi):
    """``[x]² = [min x², max x²]`` (0 when ``0 ∈ [x]``), rounded outward."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with quiet():
        # distance of [x] to 0, and the largest magnitude (both exact)
        d = _maximum(lo, 0.0) - _minimum(hi, 0.0)
        m = _maximum(-lo, hi)
        return _maximum(_nextafter(d * d, -INF), 0.0), _nextafter(m * m, INF)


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
    with quiet():
        if n % 2:  # odd: increasing
            return _down_k(np.power(lo, n)), _up_k(np.power(hi, n))
        d = _maximum(lo, 0.0) - _minimum(hi, 0.0)
        m = _maximum(-lo, hi)
        return _maximum(_down_k(np.power(d, n)), 0.0), _up_k(np.power(m, n))


def sqrt(lo, hi):
    """``√[x]`` over ``[x] ∩ [0, ∞)``; empty where ``x_hi < 0``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with quiet():
        a, b = np.sqrt(_maximum(lo, 0.0)), np.sqrt(hi)
    rlo = _maximum(down(a), 0.0)
    rhi = up(b)
    empty = hi < 0
    return _where(empty, INF, rlo), _where(empty, -INF, rhi)


def exp(lo, hi):
    """``exp[x]`` (increasing), with the margin :data:`TRANS_ULPS`."""
    with quiet():
        a, b = np.exp(lo), np.exp(hi)
        return _maximum(_down_k(a), 0.0), _up_k(b)


def log(lo, hi):
    """``log[x]`` over ``[x] ∩ (0, ∞)``; empty where ``x_hi <= 0``."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with quiet():
        a = np.log(_maximum(lo, 0.0))  # log 0 = -inf
        b = np.log(hi)
        rlo, rhi = _down_k(a), _up_k(b)
    empty = ~(hi > 0)
    return _where(empty, INF, rlo), _where(empty, -INF, rhi)


def abs_(lo, hi):
    """``|[x]|`` (exact)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with quiet():  # (an empty [x] may overflow)
        return _maximum(lo, 0.0) - _minimum(hi, 0.0), _maximum(-lo, hi)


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


def _trig_round(a, b):
    """``[min(a, b), max(a, b)]`` of two sin/cos values widened by the margin
    (relative :data:`TRANS_ULPS` and absolute :data:`TRIG_ABS`)."""
    rlo, rhi = _minimum(a, b), _maximum(a, b)
    return (rlo - (np.abs(rlo) * _REL_K + TRIG_ABS),
            rhi + (np.abs(rhi) * _REL_K + TRIG_ABS))


def cos(lo, hi):
    """``cos[x]``: the endpoint values widened by the margin, and ±1 where the
    interval may hold a multiple of 2π (max) or an odd multiple of π (min)."""
    with quiet():
        rlo, rhi = _trig_round(np.cos(lo), np.cos(hi))
        # x/(2π) an integer: maximum; an integer + 1/2: minimum
        ulo, uhi = np.multiply(lo, _INV_TWO_PI), np.multiply(hi, _INV_TWO_PI)
        has_max = _may_hold(ulo, uhi, 0.0)
        has_min = _may_hold(ulo, uhi, 0.5)
    rhi = _where(has_max, 1.0, _minimum(rhi, 1.0))
    rlo = _where(has_min, -1.0, _maximum(rlo, -1.0))
    return rlo, rhi


def sin(lo, hi):
    """``sin[x]``: as :func:`cos`, with maxima at ``π/2 + 2kπ`` and minima at ``-π/2 + 2kπ``."""
    with quiet():
        rlo, rhi = _trig_round(np.sin(lo), np.sin(hi))
        ulo, uhi = np.multiply(lo, _INV_TWO_PI), np.multiply(hi, _INV_TWO_PI)
        has_max = _may_hold(ulo, uhi, 0.25)
        has_min = _may_hold(ulo, uhi, -0.25)
    rhi = _where(has_max, 1.0, _minimum(rhi, 1.0))
    rlo = _where(has_min, -1.0, _maximum(rlo, -1.0))
    return rlo, rhi


def _tan_pole(lo, hi):
    """True where ``[lo, hi]`` may hold a pole ``π/2 + kπ`` of tan (conservative)."""
    return _may_hold(np.multiply(lo, _INV_PI), np.multiply(hi, _INV_PI), 0.5)


def tan(lo, hi):
    """``tan[x]``: the whole line where ``[x]`` may hold a pole ``π/2 + kπ``,
    else the (increasing) endpoint values with the margin."""
    with quiet():
        a, b = np.tan(lo), np.tan(hi)
        pole = _tan_pole(lo, hi)
        return _where(pole, -INF, _down_k(a) - TRIG_ABS), _where(pole, INF, _up_k(b) + TRIG_ABS)


# -- backward (projection) operators ---------------------------------------------
# Each returns the narrowed arguments of z = f(x[, y]); the caller intersects.

def bwd_add(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x + y: ``x ← x ∩ (z - y)``, ``y ← y ∩ (z - x)``."""
    with quiet():
        a, b = _sub(zlo, zhi, ylo, yhi)
        nxlo, nxhi = _maximum(xlo, a), _minimum(xhi, b)
        a, b = _sub(zlo, zhi, nxlo, nxhi)
    return nxlo, nxhi, _maximum(ylo, a), _minimum(yhi, b)


def bwd_sub(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x - y: ``x ← x ∩ (z + y)``, ``y ← y ∩ (x - z)``."""
    with quiet():
        a, b = _add(zlo, zhi, ylo, yhi)
        nxlo, nxhi = _maximum(xlo, a), _minimum(xhi, b)
        a, b = _sub(nxlo, nxhi, zlo, zhi)
    return nxlo, nxhi, _maximum(ylo, a), _minimum(yhi, b)


def _rel_div(zlo, zhi, ylo, yhi):
    """``{x | ∃ y ∈ [y], x·y ∈ [z]}`` as an interval (hull), warnings silenced.

    The whole line where ``0 ∈ [z]`` and ``0 ∈ [y]`` (y = 0 satisfies any x), and
    where ``0`` is interior to ``[y]``; elsewhere the hull of the endpoint quotients,
    with the one-sided limits ``z/0⁺``, ``z/0⁻`` where ``[y]`` touches 0. A 0/0
    corner (0 an endpoint of both) and an ∞/∞ corner make the result the whole
    line (sound; the latter only loses tightness on unbounded operands).
    """
    straddle = (ylo < 0) & (yhi > 0)
    yl = _where(straddle, np.nan, np.add(ylo, 0.0))  # NaN: the whole line below
    yh = np.negative(np.subtract(0.0, yhi))           # a zero upper bound is -0
    q1, q2, q3, q4 = zlo / yl, zlo / yh, zhi / yl, zhi / yh
    lo = _minimum(_minimum(q1, q2), _minimum(q3, q4))  # NaN propagates
    hi = _maximum(_maximum(q1, q2), _maximum(q3, q4))
    return _fmax(_nextafter(lo, -INF), -INF), _fmin(_nextafter(hi, INF), INF)


def bwd_mul(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x·y: ``x ← x ∩ z/y``, ``y ← y ∩ z/x`` (relational division)."""
    with quiet():
        qlo, qhi = _rel_div(zlo, zhi, ylo, yhi)
        nxlo, nxhi = _maximum(xlo, qlo), _minimum(xhi, qhi)
        qlo, qhi = _rel_div(zlo, zhi, nxlo, nxhi)
    return nxlo, nxhi, _maximum(ylo, qlo), _minimum(yhi, qhi)


def bwd_scale(c: float, zlo, zhi, xlo, xhi):
    """z = c·x (c a float): ``x ← x ∩ z/c``; no contraction for c = 0."""
    c = float(c)
    if c == 0:
        return xlo, xhi
    with quiet():   # z/c, and a step past the largest float, may overflow to ±inf: no warning
        a, b = np.divide(zlo, c), np.divide(zhi, c)
        if c < 0:
            a, b = b, a
        return _maximum(xlo, _nextafter(a, -INF)), _minimum(xhi, _nextafter(b, INF))


def bwd_div(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x/y: ``x ← x ∩ z·y``, ``y ← y ∩ x/z`` (relational)."""
    with quiet():
        a, b = _mul(zlo, zhi, ylo, yhi)
        nxlo, nxhi = _maximum(xlo, a), _minimum(xhi, b)
        qlo, qhi = _rel_div(nxlo, nxhi, zlo, zhi)
    return nxlo, nxhi, _maximum(ylo, qlo), _minimum(yhi, qhi)


def bwd_neg(zlo, zhi, xlo, xhi):
    """z = -x: ``x ← x ∩ -z``."""
    return intersect(xlo, xhi, -np.asarray(zhi), -np.asarray(zlo))


def _root_hull_even(zlo, zhi, xlo, xhi, n):
    """x ∩ {x | x^n ∈ [z]} for even n: x ∈ ±[z_lo^(1/n), z_hi^(1/n)], hull of both sides."""
    zlo = np.maximum(zlo, 0.0)
    with quiet():
        if n == 2:
            rlo, rhi = np.sqrt(zlo), np.sqrt(zhi)
            rlo, rhi = np.maximum(down(rlo), 0.0), up(rhi)
        else:
            rlo = np.maximum(_root_down(zlo, n), 0.0)
            rhi = _root_up(zhi, n)
    rhi = np.where(np.isnan(rhi), INF, rhi)
    plo, phi = intersect(xlo, xhi, rlo, rhi)
    mlo, mhi = intersect(xlo, xhi, -rhi, -rlo)
    lo, hi = hull(mlo, mhi, plo, phi)
    empty = zhi < 0
    return np.where(empty, INF, lo), np.where(empty, -INF, hi)


def _root(z, n):
    """The real n-th root of ``z`` (odd n: signed), in floats."""
    if n == 3:
        return np.cbrt(z)
    return np.sign(z) * np.power(np.abs(z), 1.0 / n)


def _root_down(z, n):
    """A lower bound of the real n-th root of ``z``, with the margin :data:`_REL_ROOT`."""
    r = _minimum(_root(z, n), MAX)
    return r - (np.abs(r) * _REL_ROOT + _TINY_K)


def _root_up(z, n):
    r = _maximum(_root(z, n), -MAX)
    return r + (np.abs(r) * _REL_ROOT + _TINY_K)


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
    with quiet():
        return intersect(xlo, xhi, _root_down(zlo, n), _root_up(zhi, n))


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
    """``[acos z_hi, acos z_lo]`` over ``[z] ∩ [-1, 1]``, with the margin.

    A bound is NaN where ``[z] ∩ [-1, 1]`` is empty (``z_hi < -1`` or ``z_lo > 1``).
    """
    a = np.arccos(_minimum(zhi, 1.0))   # NaN where z_hi < -1
    b = np.arccos(_maximum(zlo, -1.0))  # NaN where z_lo > 1
    # both are ≥ 0: the relative margin is a product
    return (_maximum(a * (1.0 - _REL_K) - TRIG_ABS, 0.0),
            _minimum(b * (1.0 + _REL_K) + TRIG_ABS, PI[1]))



def _bwd_cos_shifted(zlo, zhi, xlo, xhi, olo, ohi):
    """``x ← x ∩ {x | cos(x - o) ∈ [z]}`` for an offset ``o ∈ [olo, ohi]``.

    With ``k = ⌊(x_lo - o)/2π⌋`` and ``S = o + 2kπ`` (an interval), the reduced
    argument ``[y] = [x] - S`` lies near ``[0, 2π + w)``; the solutions of
    ``cos y ∈ [z]`` in ``[-π, 4π]`` lie in the five pieces ``-[a]``, ``[a]``,
    ``2π - [a]``, ``2π + [a]``, ``4π - [a]`` with ``[a] = acos([z] ∩ [-1, 1])``.
    The result is ``[x] ∩ (hull_i([y] ∩ piece_i) + S)``, all in outward-rounded
    interval arithmetic. Where ``[y]`` leaves ``[-3, 12.5] ⊂ [-π, 4π]`` (a wide or
    unbounded ``[x]``) there is no contraction.
    """
    alo, ahi = _acos_enclosure(zlo, zhi)
    if olo == 0.0 and ohi == 0.0:
        k = np.floor(np.multiply(xlo, _INV_TWO_PI))
        p0, p1 = k * TWO_PI[0], k * TWO_PI[1]
        slo = _nextafter(_minimum(p0, p1), -INF)
        shi = _nextafter(_maximum(p0, p1), INF)
    else:
        k = np.floor(np.multiply(np.subtract(xlo, olo), _INV_TWO_PI))
        p0, p1 = k * TWO_PI[0], k * TWO_PI[1]
        slo = _nextafter(_nextafter(_minimum(p0, p1), -INF) + olo, -INF)
        shi = _nextafter(_nextafter(_maximum(p0, p1), INF) + ohi, INF)
    ylo = _nextafter(xlo - shi, -INF)
    yhi = _nextafter(xhi - slo, INF)
    pieces = (
        (-ahi, -alo),
        (alo, ahi),
        (_nextafter(TWO_PI[0] - ahi, -INF), _nextafter(TWO_PI[1] - alo, INF)),
        (_nextafter(alo + TWO_PI[0], -INF), _nextafter(ahi + TWO_PI[1], INF)),
        (_nextafter(_FOUR_PI[0] - ahi, -INF), _nextafter(_FOUR_PI[1] - alo, INF)),
    )
    nlo = nhi = None
    for plo, phi in pieces:
        meets = (phi >= ylo) & (plo <= yhi)  # False where a bound is NaN (no piece)
        clo, chi = _where(meets, plo, INF), _where(meets, phi, -INF)
        if nlo is None:
            nlo, nhi = clo, chi
        else:
            nlo, nhi = _minimum(nlo, clo), _maximum(nhi, chi)
    nlo, nhi = _maximum(nlo, ylo), _minimum(nhi, yhi)
    blo = _nextafter(nlo + slo, -INF)
    bhi = _nextafter(nhi + shi, INF)
    ok = (ylo >= _Y_MIN) & (yhi <= _Y_MAX)  # False for NaN (unbounded [x])
    return _where(ok, _maximum(xlo, blo), xlo), _where(ok, _minimum(xhi, bhi), xhi)


def bwd_cos(zlo, zhi, xlo, xhi):
    """z = cos x: ``x ← x ∩ ⋃_k (±acos[z] + 2kπ)``, as the hull of the pieces in [x].

    Where ``[x]`` is too wide (about 3π, or unbounded) it is left as it is.
    The shift by ``2kπ`` is done in interval arithmetic, so it never loses a point.
    """
    with quiet():
        return _bwd_cos_shifted(zlo, zhi, xlo, xhi, 0.0, 0.0)


def bwd_sin(zlo, zhi, xlo, xhi):
    """z = sin x = cos(x - π/2): as :func:`bwd_cos`, on ``x - π/2`` (in interval arithmetic)."""
    with quiet():
        return _bwd_cos_shifted(zlo, zhi, xlo, xhi, HALF_PI[0], HALF_PI[1])


def bwd_tan(zlo, zhi, xlo, xhi):
    """z = tan x: ``x ← x ∩ ∪_k (atan[z] + kπ)``.

    On a branch free of poles, one k. A box narrower than 3 that may hold a pole
    meets at most two branches: the hull of its parts on the four branches around
    its middle (the pole itself is no solution: a box around a pole whose values
    near the pole miss ``z`` is proved empty). Wider boxes are left as they are.
    """
    xlo, xhi, zlo, zhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (xlo, xhi, zlo, zhi)))
    with quiet():
        pole = _tan_pole(xlo, xhi)
        alo = _down_k(np.arctan(zlo)) - TRIG_ABS
        ahi = _up_k(np.arctan(zhi)) + TRIG_ABS
        k = np.round(np.where(pole, 0.0, 0.5 * (xlo + xhi)) / PI[0])
        slo, shi = _mul(k, k, PI[0], PI[1])
        clo, chi = _add(alo, ahi, slo, shi)
        lo, hi = intersect(xlo, xhi, clo, chi)
        # around a pole: the branches kc - 1 … kc + 2, kc the branch left of the middle's pole
        narrow = pole & (xhi - xlo < 3.0) & np.isfinite(xlo) & np.isfinite(xhi)
        plo, phi = np.full(xlo.shape, INF), np.full(xlo.shape, -INF)
        if np.any(narrow):
            kc = np.floor(np.where(narrow, 0.5 * (xlo + xhi), 0.0) / PI[0] - 0.5) + 1.0
            for j in (-1.0, 0.0, 1.0, 2.0):
                kj = kc + j - 1.0
                slo, shi = _mul(kj, kj, PI[0], PI[1])
                blo, bhi = _add(alo, ahi, slo, shi)
                qlo, qhi = _maximum(xlo, blo), _minimum(xhi, bhi)
                hit = qlo <= qhi
                plo = _where(hit, _minimum(plo, qlo), plo)
                phi = _where(hit, _maximum(phi, qhi), phi)
    lo = _where(pole, _where(narrow, plo, xlo), lo)
    hi = _where(pole, _where(narrow, phi, xhi), hi)
    return lo, hi
