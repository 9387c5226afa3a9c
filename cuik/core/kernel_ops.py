"""The compiled code of the tape interpreter: scalar interval operations and the loops
that run a tape, encoded as arrays, over a batch of boxes.

Everything here is a faithful scalar port of :mod:`cuik.core.interval` (same formulas,
same ``nextafter`` roundings, same handling of ``±inf``, NaN and empty intervals),
compiled by numba (``@njit(cache=True, error_model="numpy")``: ``1/0 = inf``, no
exception). :mod:`cuik.core.kernel` encodes the tapes and calls the three entry points
:func:`run_forward`, :func:`run_backward` and :func:`run_contract`.

All the compiled code lives in this one file on purpose: numba's on-disk cache is
invalidated by a change of the *entry point's* source file only, so a scalar operation
kept elsewhere could be run stale from the cache after an edit. The constants are
literals of this file for the same reason (a compiled global is frozen in the cache);
:func:`cuik.core.kernel.check_constants` verifies at load time that they still agree
with :mod:`cuik.core.interval`.

Rounding and margins
--------------------
The operations ``+ - · /`` and ``√`` are correctly rounded by IEEE 754 in numpy and
here alike (numba does not contract ``a·b + c`` into a fused multiply-add without
``fastmath``), and ``nextafter`` is an inline step of the IEEE bits (the same float
as ``np.nextafter``, tested), so every result built from them alone is
**bit-identical** to the numpy path (up to the sign of a zero bound, which numpy
itself does not keep consistent and no operation depends on).

The other functions (``sin cos tan exp log arccos arctan cbrt pow``) come
from the C math library here and from numpy's own (often SIMD) implementations
there; the two differ by an ulp or a few. Their margin is therefore widened from
``TRANS_ULPS`` to :data:`KERNEL_ULPS` ``= 2·TRANS_ULPS + 1`` ulps: with numpy's value
``v`` within ``TRANS_ULPS`` ulps of the exact value (the assumption the numpy path
already makes) and the C library's ``c`` within :data:`LIBM_ULPS` ``= 1`` (glibc's
accuracy for them; measured here, numpy's and glibc's values are at most one ulp apart
on random arguments, except ``cbrt``, which only enters the roots), ``|c - v| ≤ d = TRANS_ULPS + 1``
ulps, and ``c - (K+1)·|c|·2^-52 ≤ v - (TRANS_ULPS+1)·|v|·2^-52`` holds for
``K ≥ TRANS_ULPS + d`` (the final rounding of the subtraction is monotone): the compiled
enclosure contains numpy's. The roots ``z^(1/n)`` (``n ≥ 3``) get twice numpy's
relative margin (:data:`REL_ROOT`), far more than the few ulps between the two
libraries. Soundness itself only needs the C library within ``K`` ulps.

Without numba the functions run (slowly) as plain Python on numpy floats, for the
doctests; :mod:`cuik.core.kernel` then keeps the solver on the numpy path.

Examples
--------
>>> [float(v) for v in mul(-1.0, 2.0, 3.0, 4.0)]   # [-1, 2]·[3, 4] = [-4, 8], one ulp out
[-4.000000000000001, 8.000000000000002]
>>> [float(v) for v in bwd_mul(6.0, 6.0, 2.0, 3.0, 0.0, 10.0)]   # x·y = 6: y ∈ 6/[2, 3]
[2.0, 3.0, 1.9999999999999998, 3.0000000000000004]
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is optional (the ``fast`` extra)
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None

#: True when the compiled functions are cached on disk (False: compiled each process,
#: or not compiled at all without numba)
CACHED = numba is not None


def _jit(f):
    """``numba.njit(cache=True, error_model="numpy")``; without a writable cache
    directory, the same without ``cache``; without numba, ``f`` in plain Python with
    float arguments made numpy floats (so that ``1/0 = inf`` there too)."""
    global CACHED
    if numba is None:
        def plain(*args):
            with np.errstate(all="ignore"):
                return f(*[np.float64(a) if type(a) is float else a for a in args])
        plain.__doc__, plain.__name__, plain.__wrapped__ = f.__doc__, f.__name__, f
        return plain
    try:
        return numba.njit(cache=True, error_model="numpy")(f)
    except RuntimeError:  # "cannot cache function …: no locator available"
        CACHED = False
        return numba.njit(error_model="numpy")(f)


# -- opcodes ------------------------------------------------------------------------
CONST, NEG, SQR, POW, SQRT, EXP, LOG, SIN, COS, TAN, ABS, SCALE, ADD, SUB, MUL, DIV = range(16)
#: the opcode of each tape instruction name (:data:`cuik.core.tape.UNARY`, ``BINARY``)
OPCODES = {"const": CONST, "neg": NEG, "sqr": SQR, "pow": POW, "sqrt": SQRT, "exp": EXP,
           "log": LOG, "sin": SIN, "cos": COS, "tan": TAN, "abs": ABS, "scale": SCALE,
           "add": ADD, "sub": SUB, "mul": MUL, "div": DIV}

# -- constants (literals of this file, checked against interval.py at load) ------------
INF = math.inf
MAX = 1.7976931348623157e308
#: numpy's margin (``interval.TRANS_ULPS``), the assumed error of the C library, and the
#: compiled margin that covers both (see the module text)
TRANS_ULPS = 4
LIBM_ULPS = 1
KERNEL_ULPS = 2 * TRANS_ULPS + LIBM_ULPS
REL_K = (KERNEL_ULPS + 1) * 2.0 ** -52
TINY_K = KERNEL_ULPS * 2.0 ** -1074
TRIG_ABS = 2.0 ** -60
#: twice ``interval._REL_ROOT``: covers numpy's root error and the C library's
REL_ROOT = 2.0 ** -42
REL_PERIOD = 2.0 ** -44
ABS_PERIOD = 2.0 ** -40
PI_LO, PI_HI = 3.1415926535897927, 3.1415926535897936
TWO_PI_LO, TWO_PI_HI = 6.283185307179585, 6.283185307179587
HALF_PI_LO, HALF_PI_HI = 1.5707963267948963, 1.5707963267948968
FOUR_PI_LO, FOUR_PI_HI = 12.56637061435917, 12.566370614359174
INV_PI = 0.3183098861837907
INV_TWO_PI = 0.15915494309189535
Y_MIN, Y_MAX = -3.0, 12.5


# -- numpy's elementary semantics on scalars --------------------------------------------

@_jit
def _max(a, b):
    """``np.maximum``: NaN propagates; on a tie the second operand."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


@_jit
def _min(a, b):
    """``np.minimum``: NaN propagates; on a tie the second operand."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@_jit
def _fmax(a, b):
    """``np.fmax``: a NaN operand is ignored."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a > b else b


@_jit
def _fmin(a, b):
    """``np.fmin``: a NaN operand is ignored."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a < b else b


if numba is not None:
    from llvmlite import ir as _ir
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _bits(typingctx, x):
        """The IEEE bits of a float64 as an int64 (an LLVM ``bitcast``)."""
        def codegen(context, builder, sig, args):
            return builder.bitcast(args[0], _ir.IntType(64))
        return _types.int64(_types.float64), codegen

    @_intrinsic
    def _float(typingctx, b):
        """The float64 of IEEE bits (inverse of :func:`_bits`)."""
        def codegen(context, builder, sig, args):
            return builder.bitcast(args[0], _ir.DoubleType())
        return _types.float64(_types.int64), codegen

    @_jit
    def _dn(x):
        """``down(x) = nextafter(x, -∞)``, inline: the bits of ``x`` minus one (``x > 0``) or
        plus one (``x < 0``); ``±0 → -2^-1074``; ``-∞`` and NaN stay."""
        if x != x or x == -INF:
            return x
        if x == 0.0:
            return -5e-324
        return _float(_bits(x) + (-1 if x > 0 else 1))

    @_jit
    def _up(x):
        """``up(x) = nextafter(x, +∞)`` (mirror of :func:`_dn`)."""
        if x != x or x == INF:
            return x
        if x == 0.0:
            return 5e-324
        return _float(_bits(x) + (1 if x > 0 else -1))
else:  # pragma: no cover - plain Python
    def _dn(x):
        """``down(x) = nextafter(x, -∞)``."""
        return np.nextafter(x, -INF)

    def _up(x):
        """``up(x) = nextafter(x, +∞)``."""
        return np.nextafter(x, INF)


@_jit
def _lofix(x):
    """``fmax(x, -∞)``: a NaN lower bound becomes ``-∞``."""
    return -INF if x != x else x


@_jit
def _hifix(x):
    """``fmin(x, +∞)``: a NaN upper bound becomes ``+∞``."""
    return INF if x != x else x


@_jit
def _down_k(x):
    """``min(x, MAX) - (|x|·(K+1)·2^-52 + K·2^-1074)``, ``K =`` :data:`KERNEL_ULPS`."""
    x = _min(x, MAX)
    return x - (abs(x) * REL_K + TINY_K)


@_jit
def _up_k(x):
    """``max(x, -MAX) + (|x|·(K+1)·2^-52 + K·2^-1074)`` (mirror of :func:`_down_k`)."""
    x = _max(x, -MAX)
    return x + (abs(x) * REL_K + TINY_K)


# -- forward operations -------------------------------------------------------------------

@_jit
def add(alo, ahi, blo, bhi):
    """``[a] + [b] = [down(a_lo + b_lo), up(a_hi + b_hi)]``, NaN bounds to ``∓∞``."""
    return _lofix(_dn(alo + blo)), _hifix(_up(ahi + bhi))


@_jit
def sub(alo, ahi, blo, bhi):
    """``[a] - [b] = [down(a_lo - b_hi), up(a_hi - b_lo)]``, NaN bounds to ``∓∞``."""
    return _lofix(_dn(alo - bhi)), _hifix(_up(ahi - blo))


@_jit
def mul(alo, ahi, blo, bhi):
    """``[a]·[b] = [down(fmin P), up(fmax P)]``, ``P`` the four endpoint products
    (a NaN corner ``0·∞`` is skipped by ``fmin``/``fmax``)."""
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    lo = _fmin(_fmin(p1, p2), _fmin(p3, p4))
    hi = _fmax(_fmax(p1, p2), _fmax(p3, p4))
    return _lofix(_dn(lo)), _hifix(_up(hi))


@_jit
def div(alo, ahi, blo, bhi):
    """``[a] / [b]``: the endpoint quotients with ``b_lo + 0 = +0``, ``-(0 - b_hi) = -0``
    (one-sided limits), rounded outward; the whole line where ``0 ∈ int [b]``, empty
    where ``[b] = [0, 0]``."""
    bl = blo + 0.0
    bh = -(0.0 - bhi)
    q1, q2, q3, q4 = alo / bl, alo / bh, ahi / bl, ahi / bh
    lo = _dn(_fmin(_fmin(q1, q2), _fmin(q3, q4)))
    hi = _up(_fmax(_fmax(q1, q2), _fmax(q3, q4)))
    if blo < 0 and bhi > 0:
        return -INF, INF
    if blo == 0 and bhi == 0:
        return INF, -INF
    return _lofix(lo), _hifix(hi)


@_jit
def neg(lo, hi):
    """``-[x] = [-x_hi, -x_lo]`` (exact)."""
    return -hi, -lo


@_jit
def scale(c, lo, hi):
    """``c·[x] = [down(c·x_lo), up(c·x_hi)]`` (ends swapped for ``c < 0``; ``[0, 0]`` for ``c = 0``)."""
    if c == 0.0:
        return 0.0, 0.0
    a, b = c * lo, c * hi
    if c < 0:
        a, b = b, a
    return _dn(a), _up(b)


@_jit
def sqr(lo, hi):
    """``[x]² = [max(down(d²), 0), up(m²)]``, ``d = max(x_lo, 0) - min(x_hi, 0)``, ``m = max(-x_lo, x_hi)``."""
    d = _max(lo, 0.0) - _min(hi, 0.0)
    m = _max(-lo, hi)
    return _max(_dn(d * d), 0.0), _up(m * m)


@_jit
def _pow_pos(lo, hi, n):
    """``[x]^n`` for ``n ≥ 1``: ``[x]`` (n = 1), :func:`sqr` (n = 2), the endpoint powers
    (odd ``n``, increasing), or ``[d^n, m^n]`` as in :func:`sqr` (even ``n``), with the margin."""
    if n == 1:
        return lo, hi
    if n == 2:
        return sqr(lo, hi)
    e = float(n)
    if n % 2 == 1:
        return _down_k(np.power(lo, e)), _up_k(np.power(hi, e))
    d = _max(lo, 0.0) - _min(hi, 0.0)
    m = _max(-lo, hi)
    return _max(_down_k(np.power(d, e)), 0.0), _up_k(np.power(m, e))


@_jit
def pow_int(lo, hi, n):
    """``[x]^n`` for an integer ``n``: ``[1, 1]`` (n = 0), :func:`_pow_pos`, or ``1 / [x]^|n|`` (n < 0)."""
    if n == 0:
        return 1.0, 1.0
    if n < 0:
        plo, phi = _pow_pos(lo, hi, -n)
        return div(1.0, 1.0, plo, phi)
    return _pow_pos(lo, hi, n)


@_jit
def sqrt(lo, hi):
    """``√[x] = [max(down √max(x_lo, 0), 0), up √x_hi]``; empty where ``x_hi < 0``."""
    a = np.sqrt(_max(lo, 0.0))
    b = np.sqrt(hi)
    if hi < 0:
        return INF, -INF
    return _max(_dn(a), 0.0), _up(b)


@_jit
def exp(lo, hi):
    """``exp[x] = [max(down_K exp x_lo, 0), up_K exp x_hi]``."""
    return _max(_down_k(np.exp(lo)), 0.0), _up_k(np.exp(hi))


@_jit
def log(lo, hi):
    """``log[x] = [down_K log max(x_lo, 0), up_K log x_hi]``; empty where ``x_hi ≤ 0`` (or NaN)."""
    a = np.log(_max(lo, 0.0))
    b = np.log(hi)
    if not hi > 0:
        return INF, -INF
    return _down_k(a), _up_k(b)


@_jit
def abs_(lo, hi):
    """``|[x]| = [max(x_lo, 0) - min(x_hi, 0), max(-x_lo, x_hi)]`` (exact)."""
    return _max(lo, 0.0) - _min(hi, 0.0), _max(-lo, hi)


@_jit
def _may_hold(ulo, uhi, shift):
    """``⌊u_hi'⌋ ≥ ⌈u_lo'⌉`` on ``[u] - shift`` widened by ``|u|·2^-44 + 2^-40``: may
    ``[u]`` (a computed ``x·s``) hold a point ``shift + k``, ``k`` an integer (conservative)."""
    if shift != 0.0:
        ulo, uhi = ulo - shift, uhi - shift
    ulo = ulo - (abs(ulo) * REL_PERIOD + ABS_PERIOD)
    uhi = uhi + (abs(uhi) * REL_PERIOD + ABS_PERIOD)
    return np.floor(uhi) >= np.ceil(ulo)


@_jit
def _trig_round(a, b):
    """``[r_lo - (|r_lo|·(K+1)·2^-52 + 2^-60), r_hi + (…)]``, ``r = [min(a, b), max(a, b)]``."""
    rlo, rhi = _min(a, b), _max(a, b)
    return rlo - (abs(rlo) * REL_K + TRIG_ABS), rhi + (abs(rhi) * REL_K + TRIG_ABS)


@_jit
def cos(lo, hi):
    """``cos[x]``: the widened endpoint values, clamped to ``[-1, 1]``; ``1`` where
    ``x/2π`` may hold an integer, ``-1`` where it may hold an integer + 1/2."""
    rlo, rhi = _trig_round(np.cos(lo), np.cos(hi))
    ulo, uhi = lo * INV_TWO_PI, hi * INV_TWO_PI
    rhi = 1.0 if _may_hold(ulo, uhi, 0.0) else _min(rhi, 1.0)
    rlo = -1.0 if _may_hold(ulo, uhi, 0.5) else _max(rlo, -1.0)
    return rlo, rhi


@_jit
def sin(lo, hi):
    """``sin[x]``: as :func:`cos`, with maxima at ``x/2π ∈ 1/4 + ℤ`` and minima at ``-1/4 + ℤ``."""
    rlo, rhi = _trig_round(np.sin(lo), np.sin(hi))
    ulo, uhi = lo * INV_TWO_PI, hi * INV_TWO_PI
    rhi = 1.0 if _may_hold(ulo, uhi, 0.25) else _min(rhi, 1.0)
    rlo = -1.0 if _may_hold(ulo, uhi, -0.25) else _max(rlo, -1.0)
    return rlo, rhi


@_jit
def _tan_pole(lo, hi):
    """May ``[x]`` hold a pole ``π/2 + kπ``: :func:`_may_hold` on ``[x]/π``, shift 1/2."""
    return _may_hold(lo * INV_PI, hi * INV_PI, 0.5)


@_jit
def tan(lo, hi):
    """``tan[x] = [down_K tan x_lo - 2^-60, up_K tan x_hi + 2^-60]``; the whole line
    where ``[x]`` may hold a pole."""
    a, b = np.tan(lo), np.tan(hi)
    if _tan_pole(lo, hi):
        return -INF, INF
    return _down_k(a) - TRIG_ABS, _up_k(b) + TRIG_ABS


# -- backward projections ---------------------------------------------------------------------
# Each returns the narrowed arguments of z = f(x[, y]), already intersected with them.

@_jit
def bwd_add(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x + y: ``x ← x ∩ (z - y)``, then ``y ← y ∩ (z - x)``."""
    a, b = sub(zlo, zhi, ylo, yhi)
    nxlo, nxhi = _max(xlo, a), _min(xhi, b)
    a, b = sub(zlo, zhi, nxlo, nxhi)
    return nxlo, nxhi, _max(ylo, a), _min(yhi, b)


@_jit
def bwd_sub(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x - y: ``x ← x ∩ (z + y)``, then ``y ← y ∩ (x - z)``."""
    a, b = add(zlo, zhi, ylo, yhi)
    nxlo, nxhi = _max(xlo, a), _min(xhi, b)
    a, b = sub(nxlo, nxhi, zlo, zhi)
    return nxlo, nxhi, _max(ylo, a), _min(yhi, b)


@_jit
def _rel_div(zlo, zhi, ylo, yhi):
    """``{x | ∃ y ∈ [y], x·y ∈ [z]}`` (hull): the endpoint quotients ``z/y`` with signed
    zeros as in :func:`div`, NaN-propagating ``min``/``max`` (a NaN means the whole line),
    the whole line where ``0 ∈ int [y]``."""
    yl = np.nan if (ylo < 0 and yhi > 0) else ylo + 0.0
    yh = -(0.0 - yhi)
    q1, q2, q3, q4 = zlo / yl, zlo / yh, zhi / yl, zhi / yh
    lo = _min(_min(q1, q2), _min(q3, q4))
    hi = _max(_max(q1, q2), _max(q3, q4))
    return _lofix(_dn(lo)), _hifix(_up(hi))


@_jit
def bwd_mul(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x·y: ``x ← x ∩ z/y``, then ``y ← y ∩ z/x`` (relational division)."""
    qlo, qhi = _rel_div(zlo, zhi, ylo, yhi)
    nxlo, nxhi = _max(xlo, qlo), _min(xhi, qhi)
    qlo, qhi = _rel_div(zlo, zhi, nxlo, nxhi)
    return nxlo, nxhi, _max(ylo, qlo), _min(yhi, qhi)


@_jit
def bwd_div(zlo, zhi, xlo, xhi, ylo, yhi):
    """z = x/y: ``x ← x ∩ z·y``, then ``y ← y ∩ x/z`` (relational)."""
    a, b = mul(zlo, zhi, ylo, yhi)
    nxlo, nxhi = _max(xlo, a), _min(xhi, b)
    qlo, qhi = _rel_div(nxlo, nxhi, zlo, zhi)
    return nxlo, nxhi, _max(ylo, qlo), _min(yhi, qhi)


@_jit
def bwd_scale(c, zlo, zhi, xlo, xhi):
    """z = c·x: ``x ← x ∩ [down(z_lo/c), up(z_hi/c)]`` (ends swapped for ``c < 0``); ``x`` for ``c = 0``."""
    if c == 0:
        return xlo, xhi
    a, b = zlo / c, zhi / c
    if c < 0:
        a, b = b, a
    return _max(xlo, _dn(a)), _min(xhi, _up(b))


@_jit
def bwd_neg(zlo, zhi, xlo, xhi):
    """z = -x: ``x ← x ∩ [-z_hi, -z_lo]``."""
    return _max(xlo, -zhi), _min(xhi, -zlo)


@_jit
def _root(z, n):
    """The real n-th root of ``z`` in floats: ``cbrt z`` (n = 3), else ``sign(z)·|z|^fl(1/n)``."""
    if n == 3:
        return np.cbrt(z)
    s = np.nan if z != z else (1.0 if z > 0 else (-1.0 if z < 0 else 0.0))
    return s * np.power(abs(z), 1.0 / n)


@_jit
def _root_down(z, n):
    """``r - (|r|·2^-42 + K·2^-1074)``, ``r = min(root(z), MAX)``: a lower bound of the root."""
    r = _min(_root(z, n), MAX)
    return r - (abs(r) * REL_ROOT + TINY_K)


@_jit
def _root_up(z, n):
    """``r + (|r|·2^-42 + K·2^-1074)``, ``r = max(root(z), -MAX)``: an upper bound of the root."""
    r = _max(_root(z, n), -MAX)
    return r + (abs(r) * REL_ROOT + TINY_K)


@_jit
def _hull(alo, ahi, blo, bhi):
    """``[a] ∪ [b]`` (hull), an empty operand (``lo > hi``) ignored."""
    if alo > ahi:
        return blo, bhi
    if blo > bhi:
        return alo, ahi
    return _min(alo, blo), _max(ahi, bhi)


@_jit
def _root_hull_even(zlo, zhi, xlo, xhi, n):
    """x^n = z, n even: ``x ← x ∩ (±[r_lo, r_hi])`` (hull of both branches),
    ``r = [max(z_lo, 0), z_hi]^(1/n)`` (``√`` rounded one ulp out for n = 2); empty
    where ``z_hi < 0``."""
    zlo = _max(zlo, 0.0)
    if n == 2:
        rlo = _max(_dn(np.sqrt(zlo)), 0.0)
        rhi = _up(np.sqrt(zhi))
    else:
        rlo = _max(_root_down(zlo, n), 0.0)
        rhi = _root_up(zhi, n)
    if rhi != rhi:
        rhi = INF
    plo, phi = _max(xlo, rlo), _min(xhi, rhi)
    mlo, mhi = _max(xlo, -rhi), _min(xhi, -rlo)
    lo, hi = _hull(mlo, mhi, plo, phi)
    if zhi < 0:
        return INF, -INF
    return lo, hi


@_jit
def bwd_sqr(zlo, zhi, xlo, xhi):
    """z = x²: ``x ← x ∩ (±√[z])`` (:func:`_root_hull_even`, n = 2)."""
    return _root_hull_even(zlo, zhi, xlo, xhi, 2)


@_jit
def bwd_pow_int(zlo, zhi, xlo, xhi, n):
    """z = x^n: ``x`` (n = 0); for ``n < 0``, ``x^|n| ∈ 1/[z]``; then ``x ∩ z`` (n = 1), the
    even roots (:func:`_root_hull_even`) or ``x ∩ [root_down z_lo, root_up z_hi]`` (odd n)."""
    if n == 0:
        return xlo, xhi
    if n < 0:
        zlo, zhi = div(1.0, 1.0, zlo, zhi)
        n = -n
    if n == 1:
        return _max(xlo, zlo), _min(xhi, zhi)
    if n % 2 == 0:
        return _root_hull_even(zlo, zhi, xlo, xhi, n)
    return _max(xlo, _root_down(zlo, n)), _min(xhi, _root_up(zhi, n))


@_jit
def bwd_sqrt(zlo, zhi, xlo, xhi):
    """z = √x: ``x ← x ∩ [max(z_lo, 0), z_hi]²``; empty where ``z_hi < 0``."""
    slo, shi = sqr(_max(zlo, 0.0), zhi)
    lo, hi = _max(xlo, slo), _min(xhi, shi)
    if zhi < 0:
        return INF, -INF
    return lo, hi


@_jit
def bwd_exp(zlo, zhi, xlo, xhi):
    """z = exp x: ``x ← x ∩ log[z]``."""
    a, b = log(zlo, zhi)
    return _max(xlo, a), _min(xhi, b)


@_jit
def bwd_log(zlo, zhi, xlo, xhi):
    """z = log x: ``x ← x ∩ exp[z]``."""
    a, b = exp(zlo, zhi)
    return _max(xlo, a), _min(xhi, b)


@_jit
def bwd_abs(zlo, zhi, xlo, xhi):
    """z = |x|: ``x ← (x ∩ -[z']) ∪ (x ∩ [z'])`` (hull), ``[z'] = [max(z_lo, 0), z_hi]``."""
    zlo = _max(zlo, 0.0)
    plo, phi = _max(xlo, zlo), _min(xhi, zhi)
    mlo, mhi = _max(xlo, -zhi), _min(xhi, -zlo)
    return _hull(mlo, mhi, plo, phi)


@_jit
def _acos_enclosure(zlo, zhi):
    """``[max(acos(min(z_hi, 1))·(1 - ε) - 2^-60, 0), min(acos(max(z_lo, -1))·(1 + ε) + 2^-60, π⁺)]``,
    ``ε = (K+1)·2^-52``; a bound is NaN where ``[z] ∩ [-1, 1]`` is empty."""
    a = np.arccos(_min(zhi, 1.0))
    b = np.arccos(_max(zlo, -1.0))
    return _max(a * (1.0 - REL_K) - TRIG_ABS, 0.0), _min(b * (1.0 + REL_K) + TRIG_ABS, PI_HI)


@_jit
def _meet(nlo, nhi, plo, phi, ylo, yhi, first):
    """Fold the piece ``[p]`` into the hull ``[n]`` where it meets ``[y]``
    (``p_hi ≥ y_lo`` and ``p_lo ≤ y_hi``; never where a bound is NaN)."""
    if phi >= ylo and plo <= yhi:
        clo, chi = plo, phi
    else:
        clo, chi = INF, -INF
    if first:
        return clo, chi
    return _min(nlo, clo), _max(nhi, chi)


@_jit
def _bwd_cos_shifted(zlo, zhi, xlo, xhi, olo, ohi):
    """``x ← x ∩ {x | cos(x - o) ∈ [z]}``, ``o ∈ [o_lo, o_hi]``.

    ``k = ⌊(x_lo - o_lo)/2π⌋``, ``S = o + 2kπ`` and ``[y] = [x] - S`` in interval
    arithmetic; the pieces ``-[a], [a], 2π - [a], 2π + [a], 4π - [a]`` (``[a] = acos[z]``)
    that meet ``[y]`` give ``[x] ∩ (hull ∩ [y] + S)``; no contraction unless
    ``[y] ⊂ [-3, 12.5]``.
    """
    alo, ahi = _acos_enclosure(zlo, zhi)
    if olo == 0.0 and ohi == 0.0:
        k = np.floor(xlo * INV_TWO_PI)
        p0, p1 = k * TWO_PI_LO, k * TWO_PI_HI
        slo = _dn(_min(p0, p1))
        shi = _up(_max(p0, p1))
    else:
        k = np.floor((xlo - olo) * INV_TWO_PI)
        p0, p1 = k * TWO_PI_LO, k * TWO_PI_HI
        slo = _dn(_dn(_min(p0, p1)) + olo)
        shi = _up(_up(_max(p0, p1)) + ohi)
    ylo = _dn(xlo - shi)
    yhi = _up(xhi - slo)
    nlo, nhi = _meet(0.0, 0.0, -ahi, -alo, ylo, yhi, True)
    nlo, nhi = _meet(nlo, nhi, alo, ahi, ylo, yhi, False)
    nlo, nhi = _meet(nlo, nhi, _dn(TWO_PI_LO - ahi), _up(TWO_PI_HI - alo), ylo, yhi, False)
    nlo, nhi = _meet(nlo, nhi, _dn(alo + TWO_PI_LO), _up(ahi + TWO_PI_HI), ylo, yhi, False)
    nlo, nhi = _meet(nlo, nhi, _dn(FOUR_PI_LO - ahi), _up(FOUR_PI_HI - alo), ylo, yhi, False)
    nlo, nhi = _max(nlo, ylo), _min(nhi, yhi)
    blo = _dn(nlo + slo)
    bhi = _up(nhi + shi)
    if ylo >= Y_MIN and yhi <= Y_MAX:
        return _max(xlo, blo), _min(xhi, bhi)
    return xlo, xhi


@_jit
def bwd_cos(zlo, zhi, xlo, xhi):
    """z = cos x: ``x ← x ∩ ⋃_k (±acos[z] + 2kπ)`` (:func:`_bwd_cos_shifted`, o = 0)."""
    return _bwd_cos_shifted(zlo, zhi, xlo, xhi, 0.0, 0.0)


@_jit
def bwd_sin(zlo, zhi, xlo, xhi):
    """z = sin x = cos(x - π/2) (:func:`_bwd_cos_shifted`, ``o = [π/2]``)."""
    return _bwd_cos_shifted(zlo, zhi, xlo, xhi, HALF_PI_LO, HALF_PI_HI)


@_jit
def _rint(x):
    """``np.round(x)``: the nearest integer, ties to even (``(|x| + 2^52) - 2^52``)."""
    if not abs(x) < 4503599627370496.0:  # already an integer, ±inf or NaN
        return x
    r = (abs(x) + 4503599627370496.0) - 4503599627370496.0
    return -r if x < 0 or (x == 0 and np.signbit(x)) else r


@_jit
def bwd_tan(zlo, zhi, xlo, xhi):
    """z = tan x: ``x ← x ∩ ⋃_k (atan[z] + kπ)``, ``atan`` with the margin.

    Pole-free ``[x]``: one branch, ``k = round(mid[x]/π_lo)``. ``[x]`` that may hold a
    pole, finite and narrower than 3: the hull of ``[x] ∩ (atan[z] + k_j π)`` over the
    four branches ``k_j = k_c - 2 … k_c + 1``, ``k_c = ⌊mid[x]/π_lo - 1/2⌋ + 1`` (empty if
    none meets); wider: ``x`` as it is.
    """
    pole = _tan_pole(xlo, xhi)
    alo = _down_k(np.arctan(zlo)) - TRIG_ABS
    ahi = _up_k(np.arctan(zhi)) + TRIG_ABS
    if not pole:
        k = _rint(0.5 * (xlo + xhi) / PI_LO)
        slo, shi = mul(k, k, PI_LO, PI_HI)
        clo, chi = add(alo, ahi, slo, shi)
        return _max(xlo, clo), _min(xhi, chi)
    if not (xhi - xlo < 3.0 and np.isfinite(xlo) and np.isfinite(xhi)):
        return xlo, xhi
    kc = np.floor(0.5 * (xlo + xhi) / PI_LO - 0.5) + 1.0
    plo, phi = INF, -INF
    for j in (-1.0, 0.0, 1.0, 2.0):
        kj = kc + j - 1.0
        slo, shi = mul(kj, kj, PI_LO, PI_HI)
        blo, bhi = add(alo, ahi, slo, shi)
        qlo, qhi = _max(xlo, blo), _min(xhi, bhi)
        if qlo <= qhi:
            plo, phi = _min(plo, qlo), _max(phi, qhi)
    return plo, phi


# -- the interpreter -------------------------------------------------------------------------
# A program: ``code[i] = (op, out, x, y)`` on compact slots (the tape's variables
# first, then one slot per instruction), ``ipar[i]`` the exponent of ``pow``,
# ``fpar[i] = (lo, hi)`` of ``const`` and ``(c, c)`` of ``scale``.

@_jit
def _forward_box(code, ipar, fpar, sl, sh, c0, c1):
    """Evaluate the instructions ``c0 … c1-1`` on one box (slot values
    ``sl``, ``sh``, in place). A row range, not a slice, so that the fused program's
    contractors run through the same compiled function as a single program (numba
    compiles a function again for each layout of its array arguments).

    Returns True where a partial operation (``sqrt log div pow``) has an empty result.
    """
    empty = False
    for i in range(c0, c1):
        op, o, x, y = code[i, 0], code[i, 1], code[i, 2], code[i, 3]
        if op == CONST:
            rl, rh = fpar[i, 0], fpar[i, 1]
        elif op == ADD:
            rl, rh = add(sl[x], sh[x], sl[y], sh[y])
        elif op == SUB:
            rl, rh = sub(sl[x], sh[x], sl[y], sh[y])
        elif op == MUL:
            rl, rh = mul(sl[x], sh[x], sl[y], sh[y])
        elif op == DIV:
            rl, rh = div(sl[x], sh[x], sl[y], sh[y])
        elif op == NEG:
            rl, rh = neg(sl[x], sh[x])
        elif op == SCALE:
            rl, rh = scale(fpar[i, 0], sl[x], sh[x])
        elif op == SQR:
            rl, rh = sqr(sl[x], sh[x])
        elif op == POW:
            rl, rh = pow_int(sl[x], sh[x], ipar[i])
        elif op == SQRT:
            rl, rh = sqrt(sl[x], sh[x])
        elif op == EXP:
            rl, rh = exp(sl[x], sh[x])
        elif op == LOG:
            rl, rh = log(sl[x], sh[x])
        elif op == SIN:
            rl, rh = sin(sl[x], sh[x])
        elif op == COS:
            rl, rh = cos(sl[x], sh[x])
        elif op == TAN:
            rl, rh = tan(sl[x], sh[x])
        else:  # ABS
            rl, rh = abs_(sl[x], sh[x])
        sl[o] = rl
        sh[o] = rh
        if (op == SQRT or op == LOG or op == DIV or op == POW) and rl > rh:
            empty = True
    return empty


@_jit
def _backward_box(code, ipar, fpar, is_const, sl, sh, stop, c0, c1, s0):
    """Project every instruction, in reverse, onto its arguments (one box, in place).

    As :meth:`cuik.core.tape.Tape.backward`: a binary operation leaves a constant
    argument alone, and ``x op x`` intersects both projections. Returns True where
    some slot became empty; with ``stop``, at once (the slots are then left half
    projected: HC4 empties the box whatever they hold). The instructions ``c0 … c1-1``
    only, whose slot ``s`` is constant when ``is_const[s0 + s]``.
    """
    empty = False
    for i in range(c1 - 1, c0 - 1, -1):
        if empty and stop:
            break
        op, o, x, y = code[i, 0], code[i, 1], code[i, 2], code[i, 3]
        if op == CONST:
            continue
        zl, zh = sl[o], sh[o]
        if op >= ADD:
            if op == ADD:
                nxl, nxh, nyl, nyh = bwd_add(zl, zh, sl[x], sh[x], sl[y], sh[y])
            elif op == SUB:
                nxl, nxh, nyl, nyh = bwd_sub(zl, zh, sl[x], sh[x], sl[y], sh[y])
            elif op == MUL:
                nxl, nxh, nyl, nyh = bwd_mul(zl, zh, sl[x], sh[x], sl[y], sh[y])
            else:  # DIV
                nxl, nxh, nyl, nyh = bwd_div(zl, zh, sl[x], sh[x], sl[y], sh[y])
            if not is_const[s0 + x]:
                sl[x] = nxl
                sh[x] = nxh
                if nxl > nxh:
                    empty = True
            if not is_const[s0 + y]:
                if x == y:
                    sl[y] = _max(sl[y], nyl)
                    sh[y] = _min(sh[y], nyh)
                else:
                    sl[y] = nyl
                    sh[y] = nyh
                if sl[y] > sh[y]:
                    empty = True
            continue
        xl, xh = sl[x], sh[x]
        if op == NEG:
            rl, rh = bwd_neg(zl, zh, xl, xh)
        elif op == SCALE:
            rl, rh = bwd_scale(fpar[i, 0], zl, zh, xl, xh)
        elif op == SQR:
            rl, rh = bwd_sqr(zl, zh, xl, xh)
        elif op == POW:
            rl, rh = bwd_pow_int(zl, zh, xl, xh, ipar[i])
        elif op == SQRT:
            rl, rh = bwd_sqrt(zl, zh, xl, xh)
        elif op == EXP:
            rl, rh = bwd_exp(zl, zh, xl, xh)
        elif op == LOG:
            rl, rh = bwd_log(zl, zh, xl, xh)
        elif op == SIN:
            rl, rh = bwd_sin(zl, zh, xl, xh)
        elif op == COS:
            rl, rh = bwd_cos(zl, zh, xl, xh)
        elif op == TAN:
            rl, rh = bwd_tan(zl, zh, xl, xh)
        else:  # ABS
            rl, rh = bwd_abs(zl, zh, xl, xh)
        sl[x] = rl
        sh[x] = rh
        if rl > rh:
            empty = True
    return empty


@_jit
def run_forward(code, ipar, fpar, var_cols, full_index, nslots, lo, hi):
    """Forward evaluation of a program over a batch of boxes.

    Parameters
    ----------
    code, ipar, fpar : arrays
        The program (see :class:`cuik.core.kernel.Program`).
    var_cols : int array (u,)
        The box column of each compact variable slot ``0 … u-1``.
    full_index : int array (c,)
        The tape slot of each compact slot.
    nslots : int
        The number of tape slots.
    lo, hi : float arrays (B, n)
        The boxes.

    Returns
    -------
    L, H : float arrays (nslots, B)
        Every slot's value, by tape slot (NaN for the variables the tape does not read).
    empty : bool array (B,)
        Where a partial operation had an empty result.
    """
    B = lo.shape[0]
    c = full_index.shape[0]
    u = var_cols.shape[0]
    L = np.full((nslots, B), np.nan)
    H = np.full((nslots, B), np.nan)
    empty = np.zeros(B, dtype=np.bool_)
    sl = np.empty(c)
    sh = np.empty(c)
    for b in range(B):
        for j in range(u):
            sl[j] = lo[b, var_cols[j]]
            sh[j] = hi[b, var_cols[j]]
        empty[b] = _forward_box(code, ipar, fpar, sl, sh, 0, code.shape[0])
        for s in range(c):
            L[full_index[s], b] = sl[s]
            H[full_index[s], b] = sh[s]
    return L, H, empty


@_jit
def run_backward(code, ipar, fpar, is_const, full_index, L, H):
    """Backward projection of a program over a batch, on slot values ``L, H`` (nslots, B)
    indexed by tape slot, in place (as :meth:`cuik.core.tape.Tape.backward`).

    Returns
    -------
    empty : bool array (B,)
        Where some slot became empty.
    """
    B = L.shape[1]
    c = full_index.shape[0]
    empty = np.zeros(B, dtype=np.bool_)
    sl = np.empty(c)
    sh = np.empty(c)
    for b in range(B):
        for s in range(c):
            sl[s] = L[full_index[s], b]
            sh[s] = H[full_index[s], b]
        empty[b] = _backward_box(code, ipar, fpar, is_const, sl, sh, False, 0, code.shape[0], 0)
        for s in range(c):
            L[full_index[s], b] = sl[s]
            H[full_index[s], b] = sh[s]
    return empty


@_jit
def run_contract(code, ipar, fpar, is_const, var_cols, outputs, targets, lo, hi):
    """HC4 on a batch of boxes, in place (as :meth:`cuik.core.hc4.HC4Contractor.contract`).

    Per box: forward; every root ``r_k ← [max(r_lo, t_k,lo), min(r_hi, t_k,hi)]`` with
    its target ``targets[k]`` (``[0, 0]`` for an equation, ``[-∞, 0]`` for ``f ≤ 0``); backward;
    ``x ← x ∩ [x]_tape`` on the variables read; a box where something became empty
    gets ``[+∞, -∞]`` on those variables (and, being lost anyway, is not projected further:
    the same result as the numpy path, which projects it to the end).

    Returns
    -------
    empty : bool array (B,)
        The boxes proved empty.
    """
    B = lo.shape[0]
    c = is_const.shape[0]
    u = var_cols.shape[0]
    empty = np.zeros(B, dtype=np.bool_)
    sl = np.empty(c)
    sh = np.empty(c)
    for b in range(B):
        for j in range(u):
            sl[j] = lo[b, var_cols[j]]
            sh[j] = hi[b, var_cols[j]]
        e = _forward_box(code, ipar, fpar, sl, sh, 0, code.shape[0])
        for k in range(outputs.shape[0]):
            r = outputs[k]
            rl, rh = _max(sl[r], targets[k, 0]), _min(sh[r], targets[k, 1])
            if rl > rh:
                e = True
            if r < u:
                sl[r], sh[r] = _max(sl[r], rl), _min(sh[r], rh)
            else:
                sl[r], sh[r] = rl, rh
        if not e:  # an empty box gets [+inf, -inf] whatever the projections give
            e = _backward_box(code, ipar, fpar, is_const, sl, sh, True, 0, code.shape[0], 0)
        for j in range(u):
            col = var_cols[j]
            if e:
                lo[b, col] = INF
                hi[b, col] = -INF
            else:
                lo[b, col] = _max(lo[b, col], sl[j])
                hi[b, col] = _min(hi[b, col], sh[j])
        empty[b] = e
    return empty


# -- a store's contractors fused: HC4 to a fixpoint, CID shaving and interval Newton ------------
#
# A *fused program* is the programs of a propagator's HC4 contractors, concatenated:
# contractor ``k`` owns the rows ``cptr[k]:cptr[k+1]`` of ``code, ipar, fpar``, the compact
# slots ``sptr[k]:sptr[k+1]`` of ``is_const``, the variable slots ``vptr[k]:vptr[k+1]`` of
# ``var_cols`` and the outputs ``optr[k]:optr[k+1]`` of ``outputs, targets`` (all indices
# local to its own program, as in a single one). ``rptr, ridx`` list, for every box column
# ``v``, the contractors that read it (``ridx[rptr[v]:rptr[v+1]]``). The tuple
# ``(code, ipar, fpar, is_const, var_cols, outputs, targets, cptr, sptr, vptr, optr, rptr, ridx)``
# is what :class:`cuik.core.kernel.FusedProgram` passes as ``P``.

@_jit
def _hc4_box(code, ipar, fpar, is_const, var_cols, outputs, targets, blo, bhi, sl, sh,
             c0, c1, s0, v0, v1, o0, o1):
    """HC4 of one program on one box ``blo, bhi`` (rows of a batch), in place.

    As one row of :func:`run_contract`: forward, each root in its target, backward,
    ``x ← x ∩ [x]_tape``; an empty box gets ``[+∞, -∞]`` on the variables read.
    The program is the rows ``c0:c1`` of ``code`` (compact slots from ``s0`` in
    ``is_const``), its variables ``var_cols[v0:v1]``, its outputs ``o0:o1``.
    Returns True when the box was proved empty.
    """
    u = v1 - v0
    for j in range(u):
        sl[j] = blo[var_cols[v0 + j]]
        sh[j] = bhi[var_cols[v0 + j]]
    e = _forward_box(code, ipar, fpar, sl, sh, c0, c1)
    for k in range(o0, o1):
        r = outputs[k]
        rl, rh = _max(sl[r], targets[k, 0]), _min(sh[r], targets[k, 1])
        if rl > rh:
            e = True
        if r < u:
            sl[r], sh[r] = _max(sl[r], rl), _min(sh[r], rh)
        else:
            sl[r], sh[r] = rl, rh
    if not e:
        e = _backward_box(code, ipar, fpar, is_const, sl, sh, True, c0, c1, s0)
    for j in range(u):
        col = var_cols[v0 + j]
        if e:
            blo[col] = INF
            bhi[col] = -INF
        else:
            blo[col] = _max(blo[col], sl[j])
            bhi[col] = _min(bhi[col], sh[j])
    return e


@_jit
def _contractor_box(P, k, blo, bhi, sl, sh):
    """HC4 of the fused program's contractor ``k`` on one box; True when proved empty."""
    code, ipar, fpar, is_const, var_cols, outputs, targets, cptr, sptr, vptr, optr = P[:11]
    return _hc4_box(code, ipar, fpar, is_const, var_cols, outputs, targets, blo, bhi, sl, sh,
                    cptr[k], cptr[k + 1], sptr[k], vptr[k], vptr[k + 1], optr[k], optr[k + 1])


@_jit
def _propagate_box(P, blo, bhi, agenda, max_steps, ratio, sl, sh, queue, queued, wold):
    """HC4 of the fused contractors to a fixpoint on one box, in place (AC3).

    Starting from the contractors ``agenda``, each one run puts back every
    contractor reading a variable it narrowed by more than ``ratio`` of its width
    (or made finite), until the agenda is empty or ``max_steps`` calls were made
    (as :meth:`cuik.core.propagate.Propagator.run`, per box). Returns
    ``(empty, steps)``.
    """
    var_cols, vptr, rptr, ridx = P[4], P[9], P[11], P[12]
    K = vptr.shape[0] - 1
    head, count = 0, 0
    for a in range(agenda.shape[0]):
        k = agenda[a]
        if not queued[k]:
            queue[count] = k
            queued[k] = True
            count += 1
    steps = 0
    empty = False
    while count > 0 and steps < max_steps:
        k = queue[head]
        head = (head + 1) % K
        count -= 1
        queued[k] = False
        v0, v1 = vptr[k], vptr[k + 1]
        for j in range(v0, v1):
            wold[j - v0] = bhi[var_cols[j]] - blo[var_cols[j]]
        steps += 1
        if _contractor_box(P, k, blo, bhi, sl, sh):
            empty = True
            break
        for j in range(v0, v1):
            col = var_cols[j]
            ow = wold[j - v0]
            nw = bhi[col] - blo[col]
            if nw < ow * (1.0 - ratio) or (ow == INF and nw < INF):
                for r in range(rptr[col], rptr[col + 1]):
                    q = ridx[r]
                    if not queued[q]:
                        queue[(head + count) % K] = q
                        queued[q] = True
                        count += 1
    for a in range(count):  # leave the flags clear for the next box
        queued[queue[(head + a) % K]] = False
    return empty, steps


@_jit
def _scratch(P, n):
    """Work arrays for the fused routines: slot values, agenda, widths, a box."""
    sptr, vptr = P[8], P[9]
    K = vptr.shape[0] - 1
    most_slots, most_vars = 1, 1
    for k in range(K):
        most_slots = max(most_slots, sptr[k + 1] - sptr[k])
        most_vars = max(most_vars, vptr[k + 1] - vptr[k])
    return (np.empty(most_slots), np.empty(most_slots), np.empty(max(K, 1), dtype=np.int64),
            np.zeros(max(K, 1), dtype=np.bool_), np.empty(most_vars))


@_jit
def run_propagate(P, agenda, max_steps, ratio, lo, hi):
    """:func:`_propagate_box` on every box of a batch ``(B, n)``, in place.

    Returns
    -------
    steps : int
        The contractor calls made, over the batch.
    """
    sl, sh, queue, queued, wold = _scratch(P, lo.shape[1])
    steps = 0
    for b in range(lo.shape[0]):
        empty, s = _propagate_box(P, lo[b], hi[b], agenda, max_steps, ratio, sl, sh, queue, queued, wold)
        steps += s
    return steps


@_jit
def _shave_box(P, cols, slices, max_steps, ratio, blo, bhi, S, T):
    """CID shaving of one box along ``cols``, in place (see :func:`run_shave`).

    ``S`` is the propagation scratch (:func:`_scratch`), ``T`` four work boxes.
    Returns ``(empty, steps)``.
    """
    n = blo.shape[0]
    rptr, ridx = P[11], P[12]
    sl, sh, queue, queued, wold = S
    tlo, thi, hlo, hhi = T
    steps = 0
    for c in range(cols.shape[0]):
        j = cols[c]
        a, z = blo[j], bhi[j]
        w = z - a
        if not (w > 0.0 and w < INF):
            continue
        agenda = ridx[rptr[j]:rptr[j + 1]]
        alive = False
        for s in range(slices):
            tlo[:] = blo
            thi[:] = bhi
            tlo[j] = a if s == 0 else a + (s / slices) * w
            thi[j] = z if s == slices - 1 else a + ((s + 1) / slices) * w
            empty, k = _propagate_box(P, tlo, thi, agenda, max_steps, ratio, sl, sh, queue, queued, wold)
            steps += k
            if empty or _is_empty(tlo, thi):
                continue
            if not alive:
                hlo[:] = tlo
                hhi[:] = thi
                alive = True
            else:
                for i in range(n):
                    hlo[i] = _min(hlo[i], tlo[i])
                    hhi[i] = _max(hhi[i], thi[i])
        if not alive:
            blo[j] = INF
            bhi[j] = -INF
            return True, steps
        for i in range(n):
            blo[i] = _max(blo[i], hlo[i])
            bhi[i] = _min(bhi[i], hhi[i])
    return False, steps


@_jit
def _slice_box(P, j, a, w, z, s, slices, agenda, max_steps, ratio, blo, bhi, S, tlo, thi):
    """Propagate the slice ``s`` (of ``slices``) of the box along column ``j`` into ``tlo, thi``;
    returns ``(alive, steps)``."""
    sl, sh, queue, queued, wold = S
    tlo[:] = blo
    thi[:] = bhi
    tlo[j] = a if s == 0 else a + (s / slices) * w
    thi[j] = z if s == slices - 1 else a + ((s + 1) / slices) * w
    empty, k = _propagate_box(P, tlo, thi, agenda, max_steps, ratio, sl, sh, queue, queued, wold)
    return not (empty or _is_empty(tlo, thi)), k


@_jit
def _hull_into(hlo, hhi, tlo, thi, first):
    if first:
        hlo[:] = tlo
        hhi[:] = thi
    else:
        for i in range(hlo.shape[0]):
            hlo[i] = _min(hlo[i], tlo[i])
            hhi[i] = _max(hhi[i], thi[i])


@_jit
def _bcid_box(P, cols, slices, max_steps, ratio, blo, bhi, S, T):
    """3BCID of one box along ``cols``, in place (Trombettoni & Chabert 2007).

    Per column ``j`` (of finite, non-zero width), cut into ``slices`` slices: the
    slices are propagated from the left end until one survives, then from the right
    end until one survives, and the slices between those two are propagated as one
    block; the box becomes the hull of the three results (every slice is empty or
    in one of them). Two or three propagations a column where the box is tight,
    against ``slices`` for :func:`_shave_box`. Returns ``(empty, steps)``.
    """
    n = blo.shape[0]
    rptr, ridx = P[11], P[12]
    tlo, thi, hlo, hhi = T
    steps = 0
    for c in range(cols.shape[0]):
        j = cols[c]
        a, z = blo[j], bhi[j]
        w = z - a
        if not (w > 0.0 and w < INF):
            continue
        agenda = ridx[rptr[j]:rptr[j + 1]]
        left = -1
        for s in range(slices):
            alive, k = _slice_box(P, j, a, w, z, s, slices, agenda, max_steps, ratio, blo, bhi, S, tlo, thi)
            steps += k
            if alive:
                _hull_into(hlo, hhi, tlo, thi, True)
                left = s
                break
        if left < 0:
            blo[j] = INF
            bhi[j] = -INF
            return True, steps
        right = left
        for s in range(slices - 1, left, -1):
            alive, k = _slice_box(P, j, a, w, z, s, slices, agenda, max_steps, ratio, blo, bhi, S, tlo, thi)
            steps += k
            if alive:
                _hull_into(hlo, hhi, tlo, thi, False)
                right = s
                break
        if right - left > 1:  # the slices left + 1 … right - 1 in one block
            sl, sh, queue, queued, wold = S
            tlo[:] = blo
            thi[:] = bhi
            tlo[j] = a + ((left + 1) / slices) * w
            thi[j] = a + (right / slices) * w
            empty, k = _propagate_box(P, tlo, thi, agenda, max_steps, ratio, sl, sh, queue, queued, wold)
            steps += k
            if not (empty or _is_empty(tlo, thi)):
                _hull_into(hlo, hhi, tlo, thi, False)
        for i in range(n):
            blo[i] = _max(blo[i], hlo[i])
            bhi[i] = _min(bhi[i], hhi[i])
    return False, steps


@_jit
def _is_empty(lo, hi):
    """True when some component is empty (``lo > hi``) or NaN."""
    for i in range(lo.shape[0]):
        if not (lo[i] <= hi[i]):
            return True
    return False


@_jit
def _work_boxes(n):
    return np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@_jit
def run_shave(P, cols, slices, max_steps, ratio, lo, hi):
    """CID shaving of every box of a batch ``(B, n)`` along the columns ``cols``, in place.

    For each column ``j`` in turn (of finite, non-zero width), the box is cut into
    ``slices`` equal slices along ``j`` (cut points ``a + (s/slices)(b - a)``, the ends
    exact), each slice is propagated from the contractors reading ``j``, and the box
    becomes the hull of what survives; no slice surviving proves the box empty.
    Each column works on the box the previous ones left (as 3BCID's loop).

    Returns
    -------
    steps : int
        The contractor calls made, over the batch.
    """
    S = _scratch(P, lo.shape[1])
    T = _work_boxes(lo.shape[1])
    steps = 0
    for b in range(lo.shape[0]):
        empty, k = _shave_box(P, cols, slices, max_steps, ratio, lo[b], hi[b], S, T)
        steps += k
    return steps


@_jit
def _inverse(A, C):
    """``C ← A⁻¹`` by Gauss-Jordan elimination with partial pivoting (a float
    preconditioner, no rounding control needed); False when a pivot is zero or
    the result is not finite."""
    n = A.shape[0]
    M = A.copy()
    for i in range(n):
        for j in range(n):
            C[i, j] = 1.0 if i == j else 0.0
    for col in range(n):
        p = col
        best = abs(M[col, col])
        for r in range(col + 1, n):
            if abs(M[r, col]) > best:
                best = abs(M[r, col])
                p = r
        if not best > 0.0:
            return False
        if p != col:
            for j in range(n):
                M[col, j], M[p, j] = M[p, j], M[col, j]
                C[col, j], C[p, j] = C[p, j], C[col, j]
        d = M[col, col]
        for j in range(n):
            M[col, j] /= d
            C[col, j] /= d
        for r in range(n):
            if r != col:
                f = M[r, col]
                if f != 0.0:
                    for j in range(n):
                        M[r, j] -= f * M[col, j]
                        C[r, j] -= f * C[col, j]
    for i in range(n):
        for j in range(n):
            if not (abs(C[i, j]) < INF):
                return False
    return True


@_jit
def _norm_inf(A):
    """``max_i Σ_j |A_ij|``."""
    best = 0.0
    for i in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += abs(A[i, j])
        best = max(best, s)
    return best


@_jit
def _newton_work(J, F, n):
    """Work arrays of :func:`_newton_box`."""
    jcode, fcode = J[0], F[0]
    js = J[3].shape[0] + jcode.shape[0] + 1
    fs = F[3].shape[0] + fcode.shape[0] + 1
    return (np.empty(js), np.empty(js), np.empty(fs), np.empty(fs), np.empty(n), np.empty(n), np.empty(n),
            np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n)),
            np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n))


@_jit
def _newton_box(J, F, jrow, jcol, gauss_seidel, max_cond, blo_, bhi_, jl, jh, W):
    """One interval Newton step on one box, in place (see :func:`run_newton`);
    ``jl, jh`` ``(n, n)`` receive ``J(X)``. Returns True when the box is certified."""
    n = blo_.shape[0]
    jcode, jipar, jfpar, jvars, jouts = J
    fcode, fipar, ffpar, fvars, fouts = F
    jsl, jsh, fsl, fsh, m, fl, fh, Jm, C, alo, ahi, blo, bhi, ylo, yhi, klo, khi = W
    for i in range(n):
        for j in range(n):
            jl[i, j] = 0.0
            jh[i, j] = 0.0
    for v in range(jvars.shape[0]):
        jsl[v] = blo_[jvars[v]]
        jsh[v] = bhi_[jvars[v]]
    _forward_box(jcode, jipar, jfpar, jsl, jsh, 0, jcode.shape[0])
    finite = True
    for k in range(jrow.shape[0]):  # (an identically zero Jacobian has no entries, one output)
        a, z = jsl[jouts[k]], jsh[jouts[k]]
        jl[jrow[k], jcol[k]] = a
        jh[jrow[k], jcol[k]] = z
        if not (abs(a) < INF and abs(z) < INF and a <= z):
            finite = False
    for i in range(n):
        x0, x1 = blo_[i], bhi_[i]
        if not (abs(x0) < INF and abs(x1) < INF and x0 <= x1):
            finite = False
    if not finite:
        return False
    for i in range(n):  # as interval.midpoint on a finite interval
        m[i] = _min(_max(0.5 * blo_[i] + 0.5 * bhi_[i], blo_[i]), bhi_[i])
    for v in range(fvars.shape[0]):
        fsl[v] = m[fvars[v]]
        fsh[v] = m[fvars[v]]
    _forward_box(fcode, fipar, ffpar, fsl, fsh, 0, fcode.shape[0])
    for i in range(n):
        fl[i] = fsl[fouts[i]]
        fh[i] = fsh[fouts[i]]
        if not (abs(fl[i]) < INF and abs(fh[i]) < INF and fl[i] <= fh[i]):
            return False
    for i in range(n):
        for j in range(n):
            Jm[i, j] = 0.5 * (jl[i, j] + jh[i, j])
    if not _inverse(Jm, C):
        return False
    if not (_norm_inf(Jm) * _norm_inf(C) < max_cond):
        return False
    for i in range(n):  # A = C·J(X), b = -C·F(m), rounded outward
        sl_, sh_ = 0.0, 0.0
        for k in range(n):
            pl, ph = mul(C[i, k], C[i, k], fl[k], fh[k])
            sl_, sh_ = add(sl_, sh_, pl, ph)
        blo[i], bhi[i] = -sh_, -sl_
        for j in range(n):
            sl_, sh_ = 0.0, 0.0
            for k in range(n):
                if jl[k, j] != 0.0 or jh[k, j] != 0.0:
                    pl, ph = mul(C[i, k], C[i, k], jl[k, j], jh[k, j])
                    sl_, sh_ = add(sl_, sh_, pl, ph)
            alo[i, j], ahi[i, j] = sl_, sh_
    for i in range(n):
        ylo[i], yhi[i] = sub(blo_[i], bhi_[i], m[i], m[i])
    inside = True
    if gauss_seidel:
        for i in range(n):
            sl_, sh_ = blo[i], bhi[i]
            for j in range(n):
                if j != i and (alo[i, j] != 0.0 or ahi[i, j] != 0.0):
                    tl, th = mul(alo[i, j], ahi[i, j], ylo[j], yhi[j])
                    sl_, sh_ = sub(sl_, sh_, tl, th)
            dl, dh = alo[i, i], ahi[i, i]
            regular = dl > 0.0 or dh < 0.0
            ql, qh = div(sl_, sh_, dl, dh)
            if not (regular and ylo[i] < ql and qh < yhi[i]):
                inside = False
            nl, nh, _, _ = bwd_mul(sl_, sh_, ylo[i], yhi[i], dl, dh)
            ylo[i], yhi[i] = nl, nh
        for i in range(n):
            klo[i], khi[i] = add(ylo[i], yhi[i], m[i], m[i])
    else:
        for i in range(n):
            sl_, sh_ = 0.0, 0.0
            for j in range(n):
                d = 1.0 if i == j else 0.0
                rl, rh = sub(d, d, alo[i, j], ahi[i, j])
                tl, th = mul(rl, rh, ylo[j], yhi[j])
                sl_, sh_ = add(sl_, sh_, tl, th)
            kl, kh = sub(m[i], m[i], -bhi[i], -blo[i])
            klo[i], khi[i] = add(kl, kh, sl_, sh_)
            if not (abs(klo[i]) < INF and abs(khi[i]) < INF):
                return False
        for i in range(n):
            if not (blo_[i] < klo[i] and khi[i] < bhi_[i]):
                inside = False
    empty = False
    for i in range(n):
        nl, nh = _max(blo_[i], klo[i]), _min(bhi_[i], khi[i])
        if not (nl <= nh):
            empty = True
        klo[i], khi[i] = nl, nh
    for i in range(n):
        blo_[i] = INF if empty else klo[i]
        bhi_[i] = -INF if empty else khi[i]
    return inside and not empty


@_jit
def run_newton(J, F, jrow, jcol, gauss_seidel, max_cond, lo, hi, jl, jh, certified):
    """One interval Newton step on every box of a batch ``(B, n)``, in place.

    ``J`` and ``F`` are the forward programs ``(code, ipar, fpar, var_cols, outputs)``
    of the Jacobian's structurally non-zero entries (output ``k`` is the entry
    ``(jrow[k], jcol[k])``) and of ``F``. Per box ``X`` with ``m = mid X``,
    ``C ≈ mid(J(X))⁻¹`` (skipped when ``J(X)``, ``F(m)`` or ``X`` is not finite, or
    ``‖mid J‖∞·‖C‖∞ ≥ max_cond``), ``A = C·J(X)``, ``b = -C·F(m)``, ``y = X - m``:

    - Hansen-Sengupta (``gauss_seidel``): ``y_i ← y_i ∩ (b_i - Σ_{j≠i} A_ij y_j) / A_ii``
      for ``i = 1 … n`` (relational division); certified when every quotient lies in the
      interior of the old ``y_i`` and ``0 ∉ A_ii``;
    - Krawczyk: ``K = m + b + (I - A)·y``; certified when ``K ⊂ int X``;

    then ``X ← X ∩ (m + y)`` (resp. ``X ∩ K``), an empty result giving ``[+∞, -∞]``
    everywhere — exactly :class:`cuik.core.newton.HansenSengupta` and
    :class:`~cuik.core.newton.Krawczyk`, with every sum and product rounded outward
    (:func:`add`, :func:`mul`, :func:`bwd_mul`). ``jl, jh`` ``(B, n, n)`` receive ``J(X)``
    of every input box (zeros outside the structure), ``certified`` the proofs.
    """
    W = _newton_work(J, F, lo.shape[1])
    for b in range(lo.shape[0]):
        certified[b] = _newton_box(J, F, jrow, jcol, gauss_seidel, max_cond, lo[b], hi[b], jl[b], jh[b], W)


# -- the whole depth-first branch-and-prune, compiled ---------------------------------------------
#
# ``iopts = (budget, slices, shave_rounds, newton_steps, has_newton, gauss_seidel, bisect, max_boxes, bcid)``
# ``fopts = (ratio, shave_gain, epsilon, max_cond, split, wide, resolution_ulps)``

@_jit
def _contract_search_box(P, J, F, jrow, jcol, cols, iopts, fopts, blo, bhi, jl, jh, S, T, W, before, acid):
    """The solver's contraction of one box (as ``cuik.core.solver._Run._contract``), in place.

    Propagation with the budget; CID rounds while one narrows some width by more
    than the gain; interval Newton steps while a step halves some width (and the box
    is certified or not yet at epsilon), the first one followed by a propagation.
    Returns ``(empty, certified, has_jacobian, steps)``.
    """
    budget, slices, rounds, newton_steps = iopts[0], iopts[1], iopts[2], iopts[3]
    ratio, gain, eps = fopts[0], fopts[1], fopts[2]
    n = blo.shape[0]
    sl, sh, queue, queued, wold = S
    empty, steps = _propagate_box(P, blo, bhi, P[13], budget, ratio, sl, sh, queue, queued, wold)
    if empty or _is_empty(blo, bhi):
        return True, False, False, steps
    if slices > 0 and iopts[8] == 2:
        empty, k = _acid_box(P, cols, slices, budget, ratio, blo, bhi, S, T, jl, jh, acid, before)
        steps += k
        if empty or _is_empty(blo, bhi):
            return True, False, False, steps
    elif slices > 0:
        for _ in range(rounds):
            for i in range(n):
                before[i] = bhi[i] - blo[i]
            if iopts[8] == 1:
                empty, k = _bcid_box(P, cols, slices, budget, ratio, blo, bhi, S, T)
            else:
                empty, k = _shave_box(P, cols, slices, budget, ratio, blo, bhi, S, T)
            steps += k
            if empty or _is_empty(blo, bhi):
                return True, False, False, steps
            moved = False
            for i in range(n):
                if bhi[i] - blo[i] < (1.0 - gain) * before[i]:
                    moved = True
                    break
            if not moved:
                break
    certified, has_jac = False, False
    if iopts[4]:
        for step in range(newton_steps):
            for i in range(n):
                before[i] = bhi[i] - blo[i]
            cert = _newton_box(J, F, jrow, jcol, iopts[5] != 0, fopts[3], blo, bhi, jl, jh, W)
            has_jac = True
            if _is_empty(blo, bhi):
                return True, False, has_jac, steps
            certified = certified or cert
            halved, shrunk, at_eps = False, False, True
            for i in range(n):
                w = bhi[i] - blo[i]
                if w < 0.5 * before[i]:
                    halved = True
                if w < 0.9 * before[i]:
                    shrunk = True
                if not (w <= eps):
                    at_eps = False
            # on, while it halves a width of a box not at epsilon, or while it narrows a
            # certified box (it converges quadratically there: full precision in a few steps)
            if not ((halved and not at_eps) or (certified and shrunk)):
                break
            if step == 0:
                empty, k = _propagate_box(P, blo, bhi, P[13], budget, ratio, sl, sh, queue, queued, wold)
                steps += k
                if empty or _is_empty(blo, bhi):
                    return True, False, has_jac, steps
    if iopts[4] and not certified and _tight(blo, bhi):
        # a box shaved or narrowed down to the rounding level cannot show K(X) ⊂ int X:
        # try an inflated X' ⊇ X (as clusters.certify_hull); if X' holds exactly one
        # zero, it lies in X' ∩ K(X'), which then replaces X (every zero of X is in X')
        tlo, thi = T[0], T[1]
        for attempt in range(INFLATIONS):
            delta, eta = (0.1, 1e-12) if attempt == 0 else (1.0, 1e-10)
            for i in range(n):
                mid = 0.5 * blo[i] + 0.5 * bhi[i]
                r = 0.5 * (bhi[i] - blo[i]) * (1.0 + delta) + eta * (1.0 + abs(mid))
                tlo[i] = _dn(_min(blo[i], mid - r))
                thi[i] = _up(_max(bhi[i], mid + r))
            if _newton_box(J, F, jrow, jcol, iopts[5] != 0, fopts[3], tlo, thi, jl, jh, W):
                blo[:] = tlo
                bhi[:] = thi
                return False, True, True, steps
    return False, certified, has_jac, steps


#: the inflations tried on a tight box Newton did not certify, and what "tight" is:
#: every width at most TIGHT·(1 + |x|)
INFLATIONS = 2
TIGHT = 1e-6


@_jit
def _tight(lo, hi):
    """Every width at most :data:`TIGHT` ``·(1 + |x|)``."""
    for i in range(lo.shape[0]):
        if not (hi[i] - lo[i] <= TIGHT * (1.0 + max(abs(lo[i]), abs(hi[i])))):
            return False
    return True


#: ACID: every ACID_CYCLE boxes, the next ACID_LEARN ones shave every column and learn
#: how many of them (in smear order) gained more than ACID_GAIN of the widths
ACID_CYCLE = 50
ACID_LEARN = 10
ACID_GAIN = 0.01


@_jit
def _gain(lo, hi, before):
    """The mean relative narrowing of the finite, non-zero widths ``before``."""
    total, count = 0.0, 0
    for i in range(lo.shape[0]):
        b = before[i]
        if b > 0.0 and b < INF:
            total += (b - (hi[i] - lo[i])) / b
            count += 1
    return total / count if count else 0.0


@_jit
def _acid_box(P, cols, slices, max_steps, ratio, blo, bhi, S, T, jl, jh, acid, before):
    """Adaptive 3BCID (ACID, after Neveu, Trombettoni & Araya 2015) on one box, in place.

    The columns are taken in decreasing smear-relative impact ``Σ_i |J_ij| w_j / Σ_k |J_ik| w_k``
    (``J`` the last interval Jacobian seen; the widths alone before there is one), and
    only the first ``k`` are shaved by :func:`_bcid_box`. ``acid = (k, boxes, learned
    sum, learned count)``: on learning boxes every column is shaved and the position
    of the last one whose shaving narrowed the box by more than :data:`ACID_GAIN`
    is recorded; at the end of each learning phase ``k`` becomes their mean (rounded up).
    Shaving fewer columns only contracts less: nothing is lost. Returns ``(empty, steps)``.
    """
    n = blo.shape[0]
    m = cols.shape[0]
    score = np.empty(m)
    for c in range(m):
        j = cols[c]
        w = bhi[j] - blo[j]
        total = 0.0
        for i in range(jl.shape[0]):
            tot_i = 0.0
            for k2 in range(n):
                tot_i += max(abs(jl[i, k2]), abs(jh[i, k2])) * (bhi[k2] - blo[k2])
            r = max(abs(jl[i, j]), abs(jh[i, j])) * w / tot_i
            if r == r and abs(r) < INF:
                total += r
        score[c] = total if total > 0 else (w if abs(w) < INF else 1e300) * 1e-300
    order = np.argsort(-score)
    phase = int(acid[1]) % ACID_CYCLE
    learning = phase < ACID_LEARN
    acid[1] += 1
    k = m if learning else min(m, max(1, int(math.ceil(acid[0]))))
    last = 0
    steps = 0
    one = np.empty(1, dtype=np.int64)
    for p in range(k):
        one[0] = cols[order[p]]
        for i in range(n):
            before[i] = bhi[i] - blo[i]
        empty, s = _bcid_box(P, one, slices, max_steps, ratio, blo, bhi, S, T)
        steps += s
        if empty or _is_empty(blo, bhi):
            return True, steps
        if _gain(blo, bhi, before) > ACID_GAIN:
            last = p + 1
    if learning:
        acid[2] += last
        acid[3] += 1
        if phase == ACID_LEARN - 1:
            acid[0] = acid[2] / acid[3]
            acid[2] = 0.0
            acid[3] = 0.0
    return False, steps


@_jit
def _ulp(x):
    """The gap above ``|x|`` (0 where it is not finite), as ``np.spacing``."""
    a = abs(x)
    u = _up(a) - a
    return u if u < INF else 0.0


@_jit
def _midpoint(a, b):
    """As :func:`cuik.core.interval.midpoint` for one interval."""
    if a == -INF and b == INF:
        m = 0.0
    elif a == -INF:
        m = b - 1.0 - abs(b)
    elif b == INF:
        m = a + 1.0 + abs(a)
    else:
        m = 0.5 * a + 0.5 * b
    return _min(_max(m, a), b)


#: a variable chosen by smear whose relative width is below NARROW times the largest
#: relative width of a splittable variable gives way to that one (:func:`_split_variable`;
#: :data:`cuik.core.bisection.NARROW`, the same)
NARROW = 1e-6


@_jit
def _split_variable(lo, hi, res, jl, jh, has_jac, w0, free, wide_ratio, score, w):
    """The variable to bisect, as :func:`cuik.core.bisection.bisect` picks it."""
    n = lo.shape[0]
    finite_w = True
    for j in range(n):
        w[j] = hi[j] - lo[j]
        score[j] = w[j] if abs(w[j]) < INF else 1e300
        if not (abs(w[j]) < INF):
            finite_w = False
    if has_jac and finite_w:
        good = True
        for j in range(n):
            score[j] = 0.0
        for i in range(n):
            total = 0.0
            for k in range(n):
                total += max(abs(jl[i, k]), abs(jh[i, k])) * w[k]
            for j in range(n):
                r = max(abs(jl[i, j]), abs(jh[i, j])) * w[j] / total
                if r == r:  # nansum
                    score[j] += r
        ssum = 0.0
        for j in range(n):
            if not (abs(score[j]) < INF):
                good = False
            ssum += score[j]
        if good and ssum > 0:
            for j in range(n):
                if not (w[j] > 0):
                    score[j] = -1.0
        else:  # back to the widths
            for j in range(n):
                score[j] = w[j] if abs(w[j]) < INF else 1e300
    widest = 0.0
    for j in range(n):
        d = w0[j] if (abs(w0[j]) < INF and w0[j] > 0) else 1.0
        r = w[j] / d
        if abs(r) < INF:
            widest = max(widest, r)
    if widest > wide_ratio:
        for j in range(n):
            d = w0[j] if (abs(w0[j]) < INF and w0[j] > 0) else 1.0
            r = w[j] / d
            score[j] = r if abs(r) < INF else 1e300
    for j in range(n):
        if not (w[j] > res[j]):
            score[j] = -INF
    for j in range(free.shape[0]):
        score[free[j]] = -INF
    best = 0
    for j in range(1, n):
        if score[j] > score[best]:
            best = j
    # smear-sum-relative weighs each equation's variables against each other, not
    # against the rest: a variable alone in its equations scores high however narrow
    # it is. Chosen far narrower (relatively) than another splittable variable, it
    # would be split down to epsilon while the other stays wide: split that one.
    widest, most = -1, 0.0
    for j in range(n):
        if score[j] > -INF:
            d = w0[j] if (abs(w0[j]) < INF and w0[j] > 0) else 1.0
            r = w[j] / d
            if abs(r) < INF and r > most:
                widest, most = j, r
    if widest >= 0 and score[best] > -INF:
        d = w0[best] if (abs(w0[best]) < INF and w0[best] > 0) else 1.0
        if w[best] / d < NARROW * most:
            best = widest
    return best


@_jit
def run_search(P, J, F, jrow, jcol, cols, free, w0, iopts, fopts, stack_lo, stack_hi, count, sol_cap, stack_cap,
               acid):
    """Depth-first branch-and-prune from the ``count`` boxes on a stack, compiled.

    Per box (the newest first): :func:`_contract_search_box`; an empty box is
    dropped; a box certified, or at resolution (every column of ``cols`` at most
    ``max(ε, resolution_ulps·ulp)`` wide), or any box without bisection, is a
    solution; the others are split along :func:`_split_variable` at ``split`` of
    the width, both halves pushed (the left one on top). Stops after
    ``iopts[7]`` boxes, when ``sol_cap`` solutions are held or the stack holds
    ``stack_cap`` boxes, or when the stack is empty. The input stack is not
    changed (an interrupted call loses nothing); ``acid`` is the adaptive
    shaving's state (:func:`_acid_box`), updated in place.

    Returns
    -------
    stack_lo, stack_hi, count
        The boxes left (new arrays), and how many.
    sol_lo, sol_hi, sol_cert, nsol
        The solution boxes found, their certification, and how many.
    stats : int array (4,)
        Boxes processed, bisections, boxes proved empty, contractor calls.
    """
    n = stack_lo.shape[1]
    cap = max(stack_cap, count + 2)
    slo = np.empty((cap, n))
    shi = np.empty((cap, n))
    slo[:count] = stack_lo[:count]
    shi[:count] = stack_hi[:count]
    out_lo = np.empty((sol_cap, n))
    out_hi = np.empty((sol_cap, n))
    out_cert = np.zeros(sol_cap, dtype=np.bool_)
    nsol = 0
    stats = np.zeros(4, dtype=np.int64)
    S = _scratch(P, n)
    T = _work_boxes(n)
    nn = n if iopts[4] else 0  # no Newton: no n×n work arrays (a large system has none)
    W = _newton_work(J, F, nn)
    jl = np.zeros((nn, n))
    jh = np.zeros((nn, n))
    before = np.empty(n)
    res = np.empty(n)
    score = np.empty(n)
    w = np.empty(n)
    blo = np.empty(n)
    bhi = np.empty(n)
    eps, split, wide, ulps = fopts[2], fopts[4], fopts[5], fopts[6]
    while count > 0 and stats[0] < iopts[7] and nsol < sol_cap and count + 2 <= cap:
        count -= 1
        blo[:] = slo[count]
        bhi[:] = shi[count]
        stats[0] += 1
        empty, cert, has_jac, k = _contract_search_box(P, J, F, jrow, jcol, cols, iopts, fopts, blo, bhi,
                                                       jl, jh, S, T, W, before, acid)
        stats[3] += k
        if empty or _is_empty(blo, bhi):
            stats[2] += 1
            continue
        for j in range(n):
            res[j] = max(eps, ulps * max(_ulp(blo[j]), _ulp(bhi[j])))
        small = True
        for c in range(cols.shape[0]):
            j = cols[c]
            if not (bhi[j] - blo[j] <= res[j]):
                small = False
                break
        if small or cert or not iopts[6]:
            out_lo[nsol] = blo
            out_hi[nsol] = bhi
            out_cert[nsol] = cert
            nsol += 1
            continue
        v = _split_variable(blo, bhi, res, jl, jh, has_jac, w0, free, wide, score, w)
        a, b = blo[v], bhi[v]
        cut = a + split * (b - a)
        if not (abs(cut) < INF):
            cut = _midpoint(a, b)
        cut = _min(_max(cut, a), b)
        slo[count] = blo          # the right half
        shi[count] = bhi
        slo[count, v] = cut
        slo[count + 1] = blo      # the left half, on top
        shi[count + 1] = bhi
        shi[count + 1, v] = cut
        count += 2
        stats[1] += 1
    return slo, shi, count, out_lo, out_hi, out_cert, nsol, stats
