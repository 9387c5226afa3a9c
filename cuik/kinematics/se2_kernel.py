"""The suffix products of planar chains, compiled: :func:`cuik.kinematics.se2.pose_suffixes`
in one call.

The sequential scan ``S_k = E_k · S_{k+1}`` of :func:`~cuik.kinematics.se2.pose_suffixes`
costs about twenty numpy calls per element (a tight rotation, :func:`~cuik.kinematics.se2.mcos_nsin`,
on arrays of a few columns), so the planar loop contractor spends most of its time in
numpy's dispatch. Here the same scan is a scalar port compiled by numba (on-disk
cache, ``error_model="numpy"``), the same formulas in the same order: sums rounded
outward by ``nextafter`` (a NaN bound becomes ``±∞``), the extremes of
``m cos θ + n sin θ`` at the corners of ``[m] × [n]`` with ``±hypot`` where ``[θ]``
may hold the angle of the maximum or minimum (the test of
:func:`cuik.core.interval.may_hold_angle`, same margins), ``np.minimum``'s NaN
propagation kept.

Rigor. ``+``, ``·``, ``nextafter``, ``hypot`` and ``atan2`` round as numpy's do (the
first three are IEEE operations; ``hypot`` and ``atan2`` feed only margins and the
tests of :func:`~cuik.core.interval.may_hold_angle`, whose margins are 2^-44 relative).
``cos`` and ``sin`` come from the C library here and from numpy's own
implementations there, an ulp or two apart: the relative margin of the end values is
:data:`TRIG_REL` ``= 16·2^-52``, twice the numpy path's, which covers that
difference with room to spare, so a compiled suffix contains numpy's (tested in
``tests/kinematics/test_se2_kernel.py``, with the exact products of random points).

The second half of the file compiles the pose enclosures of :mod:`slam.enclosure`:
:func:`chain_boxes` (the products of many paths through a map of links, with their
mean value forms, one scalar loop per path) and :func:`sweep_links` (the sweeps
that narrow every frame by its neighbours'). These keep the numpy path's margins
exactly, not wider ones: their boxes are bit-identical to the numpy reference where
the C library's cos, sin and hypot are numpy's (see the comment at that section).

Backend: the compiled scan is used when :func:`cuik.core.kernel.backend` is
``"numba"`` (numba installed and a writable cache; ``CUIK_KERNEL=numpy`` keeps
numpy). All the compiled code is in this file and its constants are literals
(numba's cache is invalidated by a change of this file only), checked against
:mod:`cuik.kinematics.se2` at load (:func:`check_constants`).
"""

from __future__ import annotations

import math

import numpy as np

# the NaN rules of np.minimum / np.maximum / np.fmin / np.fmax, shared with the engine kernel
from cuik.core.kernel_ops import _fmax, _fmin
from cuik.core.kernel_ops import _max as _nmax
from cuik.core.kernel_ops import _min as _nmin

try:  # numba is optional (the ``fast`` extra)
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None

#: codes of :data:`cuik.kinematics.se2.KIND_CODE`
TX, TY, RZ = 0, 1, 2
EPS = 2.0 ** -52
TINY = 2.0 ** -1000
#: twice :data:`cuik.kinematics.se2.TRIG_REL` (the C library's cos and sin against numpy's)
TRIG_REL = 16 * EPS
#: :data:`cuik.core.interval._REL_PERIOD`, ``_ABS_PERIOD`` and ``_INV_TWO_PI``
REL_PERIOD = 2.0 ** -44
ABS_PERIOD = 2.0 ** -40
INV_TWO_PI = 0.15915494309189535
PI = 3.141592653589793
INF = math.inf

CACHED = numba is not None


def _jit(f):
    """``numba.njit(cache=True, error_model="numpy")`` (without a writable cache, the
    same without ``cache``); without numba, ``f`` itself."""
    global CACHED
    if numba is None:
        return f
    try:
        return numba.njit(cache=True, error_model="numpy")(f)
    except RuntimeError:  # no cache locator
        CACHED = False
        return numba.njit(error_model="numpy")(f)


def check_constants(se2) -> list[str]:
    """The names of the constants here that disagree with the numpy path (empty: all agree).

    ``se2`` is :mod:`cuik.kinematics.se2`, passed in by its caller (so that this module,
    which it imports, does not import it back).
    """
    from cuik.core import interval as iv

    pairs = {"TX": (TX, se2.TX), "TY": (TY, se2.TY), "RZ": (RZ, se2.RZ), "EPS": (EPS, se2.EPS),
             "TINY": (TINY, se2.TINY), "TRIG_REL": (TRIG_REL, 2 * se2.TRIG_REL),
             "REL_PERIOD": (REL_PERIOD, iv._REL_PERIOD), "ABS_PERIOD": (ABS_PERIOD, iv._ABS_PERIOD),
             "INV_TWO_PI": (INV_TWO_PI, iv._INV_TWO_PI), "PI": (PI, np.pi)}
    return [name for name, (a, b) in pairs.items() if a != b]


@_jit
def _add_lo(a, b):
    """The lower bound of ``[a] + [b]`` (:func:`cuik.core.interval.add`): NaN → -∞."""
    s = np.nextafter(a + b, -INF)
    return -INF if s != s else s


@_jit
def _add_hi(a, b):
    """The upper bound of ``[a] + [b]``: NaN → +∞."""
    s = np.nextafter(a + b, INF)
    return INF if s != s else s


@_jit
def _may_hold(lo, hi, offset):
    """:func:`cuik.core.interval.may_hold_angle` on scalars."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return True
    ulo = (lo - offset) * INV_TWO_PI
    uhi = (hi - offset) * INV_TWO_PI
    ulo = ulo - (abs(ulo) * REL_PERIOD + ABS_PERIOD)
    uhi = uhi + (abs(uhi) * REL_PERIOD + ABS_PERIOD)
    return math.floor(uhi) >= math.ceil(ulo)


@_jit
def _mcos_nsin_trig(mlo, mhi, nlo, nhi, tlo, thi, ca, sa, cb, sb, rel):
    """:func:`cuik.kinematics.se2.mcos_nsin` on scalars, given ``cos`` and ``sin`` of
    ``tlo`` and ``thi`` (``ca, sa, cb, sb``) and the relative margin ``rel`` of the
    end values: ``(lo, hi)``."""
    if not (math.isfinite(mlo) and math.isfinite(mhi) and math.isfinite(nlo) and math.isfinite(nhi)):
        return -INF, INF
    lo = INF
    hi = -INF
    first = True
    for c in range(4):
        m = mlo if c < 2 else mhi
        n = nlo if c % 2 == 0 else nhi
        fa = m * ca + n * sa
        fb = m * cb + n * sb
        err = rel * (abs(m) + abs(n)) + TINY
        r = math.hypot(m, n) * (1.0 + 4 * EPS) + TINY
        phi = math.atan2(n, m)
        clo = _nmin(fa, fb) - err
        chi = _nmax(fa, fb) + err
        clo = -r if _may_hold(tlo, thi, phi + PI) else _nmax(clo, -r)
        chi = r if _may_hold(tlo, thi, phi) else _nmin(chi, r)
        if first:
            lo, hi = clo, chi
            first = False
        else:
            lo, hi = _nmin(lo, clo), _nmax(hi, chi)
    return lo, hi


@_jit
def _mcos_nsin(mlo, mhi, nlo, nhi, tlo, thi):
    """:func:`cuik.kinematics.se2.mcos_nsin` on scalars: ``(lo, hi)``, with the
    margin :data:`TRIG_REL` (twice the numpy path's)."""
    return _mcos_nsin_trig(mlo, mhi, nlo, nhi, tlo, thi, math.cos(tlo), math.sin(tlo),
                           math.cos(thi), math.sin(thi), TRIG_REL)


@_jit
def _suffixes(kind, vlo, vhi, tlo, thi, xlo, xhi, ylo, yhi):
    n, B = vlo.shape
    for k in range(n - 1, -1, -1):
        kd = kind[k]
        for b in range(B):
            a, e = vlo[k, b], vhi[k, b]
            if kd == RZ:
                tlo[k, b] = _add_lo(a, tlo[k + 1, b])
                thi[k, b] = _add_hi(e, thi[k + 1, b])
                px, qx, py, qy = xlo[k + 1, b], xhi[k + 1, b], ylo[k + 1, b], yhi[k + 1, b]
                # R(v)·(x, y): x cos v - y sin v, then y cos v + x sin v (rotate)
                xlo[k, b], xhi[k, b] = _mcos_nsin(px, qx, -qy, -py, a, e)
                ylo[k, b], yhi[k, b] = _mcos_nsin(py, qy, px, qx, a, e)
            else:
                tlo[k, b], thi[k, b] = tlo[k + 1, b], thi[k + 1, b]
                if kd == TX:
                    xlo[k, b] = _add_lo(a, xlo[k + 1, b])
                    xhi[k, b] = _add_hi(e, xhi[k + 1, b])
                    ylo[k, b], yhi[k, b] = ylo[k + 1, b], yhi[k + 1, b]
                else:
                    xlo[k, b], xhi[k, b] = xlo[k + 1, b], xhi[k + 1, b]
                    ylo[k, b] = _add_lo(a, ylo[k + 1, b])
                    yhi[k, b] = _add_hi(e, yhi[k + 1, b])


def pose_suffixes(kind, vlo, vhi):
    """:func:`cuik.kinematics.se2.pose_suffixes`, compiled (same arguments and results).

    Examples
    --------
    >>> kind = np.array([TX, RZ, TX])                     # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> S = pose_suffixes(kind, v, v)
    >>> [round(float(b[0, 0]), 9) for b in S[2:]]
    [1.0, 1.0, 1.0, 1.0]
    """
    vlo = np.ascontiguousarray(vlo, dtype=np.float64)
    vhi = np.ascontiguousarray(vhi, dtype=np.float64)
    kind = np.ascontiguousarray(kind, dtype=np.int64)
    n, B = vlo.shape
    out = [np.zeros((n + 1, B)) for _ in range(6)]
    _suffixes(kind, vlo, vhi, *out)
    return tuple(out)


_state: dict = {}


def compiled(se2):
    """:func:`pose_suffixes` when the compiled backend is on (numba, cached, constants
    in agreement with ``se2``, the module :mod:`cuik.kinematics.se2`), else None; decided once."""
    if "fn" not in _state:
        fn = None
        if numba is not None and not check_constants(se2):
            from cuik.core import kernel
            if kernel.backend() == "numba":
                fn = pose_suffixes
        _state["fn"] = fn
    return _state["fn"]


# -- the pose enclosures of many paths, and the sweeps (slam.enclosure) -----------------
#
# ``slam.enclosure`` encloses the pose of every frame of a map by the product of the
# links along a path from the root, its translation intersected with the mean value
# form, and then sweeps the links, intersecting every frame with its neighbours' boxes
# moved along them. On the numpy path that is a few dozen numpy calls per element row
# of a batch of paths and per link: O(frames × depth) work in Python. Here each path is
# one scalar loop, the same formulas in the same order as the numpy reference
# (``slam.enclosure._path_boxes_batched``, ``_move``, ``_intersect``): the same
# margins, not wider ones, so that the boxes are bit-identical to numpy's where the
# C library's cos, sin and hypot are numpy's (tested: tests/slam/test_slam_enclosure_speed.py).
# The margins' argument (cos and sin within one ulp, TRIG_REL) holds for the C
# library as for numpy; atan2, which numpy may take from SVML, only places the tests
# "may [θ] hold φ + 2kπ", whose margins (2^-44 relative) cover a few ulps.

#: :data:`cuik.kinematics.se2.TRIG_REL` itself (the path products keep numpy's margins)
SE2_TRIG_REL = 8 * EPS
#: :data:`cuik.core.interval._REL_K` and :data:`~cuik.core.interval.TRIG_ABS`, the
#: margins of ``iv.cos`` and ``iv.sin``
REL_K = 5 * EPS
TRIG_ABS = 2.0 ** -60
#: :data:`cuik.core.interval.TWO_PI` (2π one ulp either side) and the floats ``2*np.pi``,
#: ``4*np.pi`` of :func:`cuik.kinematics.se2.intersect_mod_2pi`
TWO_PI_LO = 6.283185307179585
TWO_PI_HI = 6.283185307179587
TWO_PI = 6.283185307179586
FOUR_PI = 12.566370614359172


def check_path_constants(se2) -> list[str]:
    """As :func:`check_constants`, for the constants of the path products and sweeps."""
    from cuik.core import interval as iv

    pairs = {"SE2_TRIG_REL": (SE2_TRIG_REL, se2.TRIG_REL), "REL_K": (REL_K, iv._REL_K),
             "TRIG_ABS": (TRIG_ABS, iv.TRIG_ABS), "TWO_PI_LO": (TWO_PI_LO, se2.TWO_PI_LO),
             "TWO_PI_HI": (TWO_PI_HI, se2.TWO_PI_HI), "TWO_PI": (TWO_PI, 2 * np.pi),
             "FOUR_PI": (FOUR_PI, 4 * np.pi)}
    return check_constants(se2) + [name for name, (a, b) in pairs.items() if a != b]


@_jit
def _sub_lo(a, b):
    """The lower bound ``a_lo - b_hi`` of ``[a] - [b]`` (:func:`cuik.core.interval.sub`): NaN → -∞."""
    s = np.nextafter(a - b, -INF)
    return -INF if s != s else s


@_jit
def _sub_hi(a, b):
    """The upper bound ``a_hi - b_lo`` of ``[a] - [b]``: NaN → +∞."""
    s = np.nextafter(a - b, INF)
    return INF if s != s else s


@_jit
def _mul(alo, ahi, blo, bhi):
    """:func:`cuik.core.interval.mul` on scalars: the corner products, a NaN corner
    (``0·∞``) skipped, one ulp outward, NaN → ±∞."""
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    lo = np.nextafter(_fmin(_fmin(p1, p2), _fmin(p3, p4)), -INF)
    hi = np.nextafter(_fmax(_fmax(p1, p2), _fmax(p3, p4)), INF)
    return (-INF if lo != lo else lo), (INF if hi != hi else hi)


@_jit
def _may_hold_u(ulo, uhi, shift):
    """``cuik.core.interval._may_hold``: may ``[ulo, uhi]`` hold ``shift + k``, k integer."""
    if shift != 0.0:
        ulo, uhi = ulo - shift, uhi - shift
    ulo = ulo - (abs(ulo) * REL_PERIOD + ABS_PERIOD)
    uhi = uhi + (abs(uhi) * REL_PERIOD + ABS_PERIOD)
    return np.floor(uhi) >= np.ceil(ulo)


@_jit
def _iv_trig(lo, hi, fa, fb, at_max, at_min):
    """:func:`cuik.core.interval.cos` (``at_max, at_min = 0, 0.5``) or ``sin`` (0.25, -0.25)
    of ``[lo, hi]``, given the function's values ``fa, fb`` at ``lo`` and ``hi``: the end
    values widened by ``|v|·REL_K + TRIG_ABS``, and ±1 where ``[lo, hi]/2π`` may hold
    ``at_max`` (``at_min``) modulo 1."""
    rlo, rhi = _nmin(fa, fb), _nmax(fa, fb)
    rlo = rlo - (abs(rlo) * REL_K + TRIG_ABS)
    rhi = rhi + (abs(rhi) * REL_K + TRIG_ABS)
    ulo, uhi = lo * INV_TWO_PI, hi * INV_TWO_PI
    rhi = 1.0 if _may_hold_u(ulo, uhi, at_max) else _nmin(rhi, 1.0)
    rlo = -1.0 if _may_hold_u(ulo, uhi, at_min) else _nmax(rlo, -1.0)
    return rlo, rhi


@_jit
def _sum_lo(s, a, k):
    """The lower bound of :func:`cuik.kinematics.se2.prefix_sums` after ``k`` terms:
    ``s - (2k·EPS·a + k·TINY)``, ``s`` their float sum, ``a`` the sum of their
    ``|lo|`` (in numpy's order of operations); NaN → -∞."""
    kf = float(k)
    v = s - (2.0 * kf * EPS * a + kf * TINY)
    return -INF if v != v else v


@_jit
def _sum_hi(s, a, k):
    """The upper bound of :func:`~cuik.kinematics.se2.prefix_sums` after ``k`` terms; NaN → +∞."""
    kf = float(k)
    v = s + (2.0 * kf * EPS * a + kf * TINY)
    return INF if v != v else v


@_jit
def _extremes_held(tlo, thi, ca, sa, cb, sb, m, n):
    """``(may_hold_angle(tlo, thi, φ), may_hold_angle(tlo, thi, φ + π))`` with
    ``φ = atan2(n, m)``, the tests of :func:`cuik.kinematics.se2.mcos_nsin`,
    without the ``atan2`` where the answer is clear.

    For an interval narrower than π, ``[θ]`` holds the direction of ``v = (m, n)``
    iff ``c1 = |v| sin(φ - θ_lo) = m·(-sin θ_lo) + n cos θ_lo`` and
    ``c2 = |v| sin(θ_hi - φ)`` are both ≥ 0, and that of ``-v`` iff both are ≤ 0.
    When each is ``±`` more than ``ε = 10^-9·(|m| + |n|)`` (far beyond its
    rounding, 10^-15 relative), φ is more than 10^-9 rad inside or outside, where
    the margins of the tests (under 10^-10 rad for angles up to 10^3) cannot
    change their answer: it is theirs. Otherwise (near an end, wide, large or
    infinite angles, tiny vectors) the tests themselves.
    """
    scale = abs(m) + abs(n)
    if (abs(tlo) <= 1e3 and abs(thi) <= 1e3 and 0.0 <= thi - tlo <= 3.0 and 1e-290 < scale < 1e290):
        eps = 1e-9 * scale
        c1 = ca * n - sa * m
        c2 = sb * m - cb * n
        if c1 > eps and c2 > eps:
            return True, False
        if c1 < -eps and c2 < -eps:
            return False, True
        if (c1 < -eps or c2 < -eps) and (c1 > eps or c2 > eps):
            return False, False
    phi = math.atan2(n, m)
    return _may_hold(tlo, thi, phi), _may_hold(tlo, thi, phi + PI)


@_jit
def _corner_range(m, n, r, tlo, thi, ca, sa, cb, sb):
    """The range of ``m cos θ + n sin θ`` over ``[tlo, thi]`` for one corner
    ``(m, n)`` of :func:`cuik.kinematics.se2.mcos_nsin` (``r`` its widened
    ``hypot``), with that function's margins (:data:`SE2_TRIG_REL`)."""
    fa = m * ca + n * sa
    fb = m * cb + n * sb
    err = SE2_TRIG_REL * (abs(m) + abs(n)) + TINY
    has_max, has_min = _extremes_held(tlo, thi, ca, sa, cb, sb, m, n)
    clo = -r if has_min else _nmax(_nmin(fa, fb) - err, -r)
    chi = r if has_max else _nmin(_nmax(fa, fb) + err, r)
    return clo, chi


@_jit
def _rotate_trig(xlo, xhi, ylo, yhi, tlo, thi, ca, sa, cb, sb):
    """:func:`cuik.kinematics.se2.rotate` of ``[x] × [y]`` by ``[tlo, thi]`` (their cos and
    sin given): ``rxlo, rxhi, rylo, ryhi``.

    ``R(θ)(x, y) = (x cos θ - y sin θ, y cos θ + x sin θ)``, each component one
    :func:`~cuik.kinematics.se2.mcos_nsin` over the corners of ``[x] × [y]``: the
    same corners up to order and sign, so the four ``hypot`` serve both (the C
    library's ``hypot`` is exactly symmetric in its arguments and their signs).
    """
    if not (math.isfinite(xlo) and math.isfinite(xhi) and math.isfinite(ylo) and math.isfinite(yhi)):
        return -INF, INF, -INF, INF
    w = 1.0 + 4 * EPS
    r_ll = math.hypot(xlo, ylo) * w + TINY
    r_lh = math.hypot(xlo, yhi) * w + TINY
    r_hl = math.hypot(xhi, ylo) * w + TINY
    r_hh = math.hypot(xhi, yhi) * w + TINY
    # x: m ∈ [x], n ∈ -[y]; the corners (xlo, -yhi), (xlo, -ylo), (xhi, -yhi), (xhi, -ylo)
    lo1, hi1 = _corner_range(xlo, -yhi, r_lh, tlo, thi, ca, sa, cb, sb)
    lo2, hi2 = _corner_range(xlo, -ylo, r_ll, tlo, thi, ca, sa, cb, sb)
    lo3, hi3 = _corner_range(xhi, -yhi, r_hh, tlo, thi, ca, sa, cb, sb)
    lo4, hi4 = _corner_range(xhi, -ylo, r_hl, tlo, thi, ca, sa, cb, sb)
    rxl = _nmin(_nmin(_nmin(lo1, lo2), lo3), lo4)
    rxh = _nmax(_nmax(_nmax(hi1, hi2), hi3), hi4)
    # y: m ∈ [y], n ∈ [x]; the corners (ylo, xlo), (ylo, xhi), (yhi, xlo), (yhi, xhi)
    lo1, hi1 = _corner_range(ylo, xlo, r_ll, tlo, thi, ca, sa, cb, sb)
    lo2, hi2 = _corner_range(ylo, xhi, r_hl, tlo, thi, ca, sa, cb, sb)
    lo3, hi3 = _corner_range(yhi, xlo, r_lh, tlo, thi, ca, sa, cb, sb)
    lo4, hi4 = _corner_range(yhi, xhi, r_hh, tlo, thi, ca, sa, cb, sb)
    ryl = _nmin(_nmin(_nmin(lo1, lo2), lo3), lo4)
    ryh = _nmax(_nmax(_nmax(hi1, hi2), hi3), hi4)
    return rxl, rxh, ryl, ryh


@_jit
def _chain_box(kind, vlo, vhi, n, tl, th, ctl, stl, cth, sth, sxl, sxh, syl, syh, out_lo, out_hi):
    """The box of the product ``E_0 ⋯ E_{n-1}`` of one chain, written to ``out_lo, out_hi``
    (``x, y, θ``): ``slam.enclosure._path_boxes_batched`` for one column.

    The pose form ``P_n = (θ_n, t_n)`` of :func:`cuik.kinematics.se2.pose_prefixes`
    (``θ_k = Σ_{j<k} φ_j``, ``t_n = Σ_j R(θ_j) v_j``, each sum rounded as
    :func:`~cuik.kinematics.se2.prefix_sums` rounds it), its translation intersected
    with the mean value form ``t(c) + Σ_j g_j·([v_j] - c_j)``, ``c`` the midpoints and
    ``g_j`` the derivative: ``R(θ_j)e_x`` (``Tx``), ``R(θ_j)e_y`` (``Ty``) or
    ``J·R(θ_{j+1})s_{j+1}`` (``Rz``), ``s_k`` the translation of the suffix
    ``E_k ⋯ E_{n-1}`` (the sequential scan of :func:`~cuik.kinematics.se2.pose_suffixes`).
    The other arguments are work arrays of length ``n + 1`` at least.
    """
    # the suffix translations s_k, k = n..0 (s_n = 0): Tx, Ty add, Rz rotates
    sxl[n], sxh[n], syl[n], syh[n] = 0.0, 0.0, 0.0, 0.0
    for k in range(n - 1, -1, -1):
        a, e = vlo[k], vhi[k]
        if kind[k] == RZ:
            sxl[k], sxh[k], syl[k], syh[k] = _rotate_trig(
                sxl[k + 1], sxh[k + 1], syl[k + 1], syh[k + 1], a, e,
                math.cos(a), math.sin(a), math.cos(e), math.sin(e))
        elif kind[k] == TX:
            sxl[k], sxh[k] = _add_lo(a, sxl[k + 1]), _add_hi(e, sxh[k + 1])
            syl[k], syh[k] = syl[k + 1], syh[k + 1]
        else:
            sxl[k], sxh[k] = sxl[k + 1], sxh[k + 1]
            syl[k], syh[k] = _add_lo(a, syl[k + 1]), _add_hi(e, syh[k + 1])
    # the angles θ_k before every element (rows 0..n), and their cos and sin where
    # used: by the row's own term (a translation) or by the rotation before it
    s_lo, s_hi, a_lo, a_hi = 0.0, 0.0, 0.0, 0.0
    tl[0], th[0] = _sum_lo(s_lo, a_lo, 0), _sum_hi(s_hi, a_hi, 0)
    for k in range(n):
        d_lo, d_hi = (vlo[k], vhi[k]) if kind[k] == RZ else (0.0, 0.0)
        s_lo, s_hi = s_lo + d_lo, s_hi + d_hi
        a_lo, a_hi = a_lo + abs(d_lo), a_hi + abs(d_hi)
        tl[k + 1], th[k + 1] = _sum_lo(s_lo, a_lo, k + 1), _sum_hi(s_hi, a_hi, k + 1)
    for k in range(n + 1):
        if (k < n and kind[k] != RZ) or (k > 0 and kind[k - 1] == RZ):
            ctl[k], stl[k], cth[k], sth[k] = math.cos(tl[k]), math.sin(tl[k]), math.cos(th[k]), math.sin(th[k])
    # float sums (and sums of |lo|, |hi|) of the terms of x and y of the product (p),
    # of the product at the midpoints (q, with its own angles m) and of the mean value
    # form's (g·d)
    pxl = pxh = pyl = pyh = apxl = apxh = apyl = apyh = 0.0
    qxl = qxh = qyl = qyh = aqxl = aqxh = aqyl = aqyh = 0.0
    ml = mh = aml = amh = 0.0
    gxs_l = gxs_h = gys_l = gys_h = agxl = agxh = agyl = agyh = 0.0
    for k in range(n):
        a, e = vlo[k], vhi[k]
        c = 0.5 * (a + e)
        dlo, dhi = _sub_lo(a, c), _sub_hi(e, c)
        if kind[k] == RZ:
            xl_ = xh_ = yl_ = yh_ = 0.0
            qxl_ = qxh_ = qyl_ = qyh_ = 0.0
            rxl, rxh, ryl, ryh = _rotate_trig(sxl[k + 1], sxh[k + 1], syl[k + 1], syh[k + 1],
                                              tl[k + 1], th[k + 1], ctl[k + 1], stl[k + 1],
                                              cth[k + 1], sth[k + 1])
            gxl, gxh, gyl, gyh = -ryh, -ryl, rxl, rxh      # J·R s = (-y, x)
            m_lo, m_hi = c, c
        else:
            cl, ch = _iv_trig(tl[k], th[k], ctl[k], cth[k], 0.0, 0.5)
            sl, sh = _iv_trig(tl[k], th[k], stl[k], sth[k], 0.25, -0.25)
            vcl, vch = _mul(a, e, cl, ch)
            vsl, vsh = _mul(a, e, sl, sh)
            mtl, mth = _sum_lo(ml, aml, k), _sum_hi(mh, amh, k)
            mcl, mch = _iv_trig(mtl, mth, math.cos(mtl), math.cos(mth), 0.0, 0.5)
            msl, msh = _iv_trig(mtl, mth, math.sin(mtl), math.sin(mth), 0.25, -0.25)
            wcl, wch = _mul(c, c, mcl, mch)
            wsl, wsh = _mul(c, c, msl, msh)
            if kind[k] == TX:   # Tx(v): (v cos θ, v sin θ)
                xl_, xh_, yl_, yh_ = vcl, vch, vsl, vsh
                qxl_, qxh_, qyl_, qyh_ = wcl, wch, wsl, wsh
                gxl, gxh, gyl, gyh = cl, ch, sl, sh
            else:               # Ty(v): (-v sin θ, v cos θ)
                xl_, xh_, yl_, yh_ = -vsh, -vsl, vcl, vch
                qxl_, qxh_, qyl_, qyh_ = -wsh, -wsl, wcl, wch
                gxl, gxh, gyl, gyh = -sh, -sl, cl, ch
            m_lo, m_hi = 0.0, 0.0
        pxl, pxh, pyl, pyh = pxl + xl_, pxh + xh_, pyl + yl_, pyh + yh_
        apxl, apxh, apyl, apyh = apxl + abs(xl_), apxh + abs(xh_), apyl + abs(yl_), apyh + abs(yh_)
        qxl, qxh, qyl, qyh = qxl + qxl_, qxh + qxh_, qyl + qyl_, qyh + qyh_
        aqxl, aqxh = aqxl + abs(qxl_), aqxh + abs(qxh_)
        aqyl, aqyh = aqyl + abs(qyl_), aqyh + abs(qyh_)
        ml, mh, aml, amh = ml + m_lo, mh + m_hi, aml + abs(m_lo), amh + abs(m_hi)
        txl, txh = _mul(gxl, gxh, dlo, dhi)
        tyl, tyh = _mul(gyl, gyh, dlo, dhi)
        gxs_l, gxs_h, gys_l, gys_h = gxs_l + txl, gxs_h + txh, gys_l + tyl, gys_h + tyh
        agxl, agxh, agyl, agyh = agxl + abs(txl), agxh + abs(txh), agyl + abs(tyl), agyh + abs(tyh)
    # t(c) + Σ g·d, then ∩ the product's translation
    mvxl = _add_lo(_sum_lo(qxl, aqxl, n), _sum_lo(gxs_l, agxl, n))
    mvxh = _add_hi(_sum_hi(qxh, aqxh, n), _sum_hi(gxs_h, agxh, n))
    mvyl = _add_lo(_sum_lo(qyl, aqyl, n), _sum_lo(gys_l, agyl, n))
    mvyh = _add_hi(_sum_hi(qyh, aqyh, n), _sum_hi(gys_h, agyh, n))
    out_lo[0] = _nmax(_sum_lo(pxl, apxl, n), mvxl)
    out_lo[1] = _nmax(_sum_lo(pyl, apyl, n), mvyl)
    out_lo[2] = tl[n]
    out_hi[0] = _nmin(_sum_hi(pxh, apxh, n), mvxh)
    out_hi[1] = _nmin(_sum_hi(pyh, apyh, n), mvyh)
    out_hi[2] = th[n]


@_jit
def _chain_boxes(el_off, el_kind, el_col, box_lo, box_hi, node_up, node_link, node_fwd,
                 ends, npad, out_lo, out_hi):
    """:func:`_chain_box` of every path ``ends[p]`` (a node; ``-1`` the empty path),
    padded in front with ``Tx(0)`` to ``npad[p]`` elements."""
    nmax = 1
    for p in range(ends.size):
        nmax = max(nmax, npad[p])
    kind = np.zeros(nmax, np.int64)
    vlo, vhi = np.zeros(nmax), np.zeros(nmax)
    work = np.zeros((10, nmax + 1))
    stack = np.zeros(node_up.size + 1, np.int64)
    for p in range(ends.size):
        depth, node = 0, ends[p]
        m = 0
        while node >= 0:
            stack[depth] = node
            depth += 1
            m += el_off[node_link[node] + 1] - el_off[node_link[node]]
            node = node_up[node]
        if m == 0:
            out_lo[p, :] = 0.0
            out_hi[p, :] = 0.0
            continue
        n = npad[p]
        r = n - m
        kind[:r] = TX
        vlo[:r] = 0.0
        vhi[:r] = 0.0
        for i in range(depth - 1, -1, -1):      # from the root down
            node = stack[i]
            a, b = el_off[node_link[node]], el_off[node_link[node] + 1]
            if node_fwd[node]:
                for q in range(a, b):
                    kind[r], vlo[r], vhi[r] = el_kind[q], box_lo[el_col[q]], box_hi[el_col[q]]
                    r += 1
            else:                               # the inverse: reversed, each E(-v)
                for q in range(b - 1, a - 1, -1):
                    kind[r], vlo[r], vhi[r] = el_kind[q], -box_hi[el_col[q]], -box_lo[el_col[q]]
                    r += 1
        _chain_box(kind, vlo, vhi, n, work[0], work[1], work[2], work[3], work[4], work[5],
                   work[6], work[7], work[8], work[9], out_lo[p], out_hi[p])


def chain_boxes(el_off, el_kind, el_col, box_lo, box_hi, node_up, node_link, node_fwd, ends, npad):
    """The pose boxes of paths through a map of links, compiled.

    A link ``l`` is the chain of elements ``el_off[l] <= q < el_off[l + 1]``, of kinds
    ``el_kind[q]`` (:data:`TX`, :data:`TY`, :data:`RZ`) and parameters
    ``[box_lo, box_hi][el_col[q]]``. A path is a node of a forest: node ``i`` is the
    path of node ``node_up[i]`` (``-1``: the empty path) followed by link
    ``node_link[i]``, forward or, if not ``node_fwd[i]``, inverted (reversed, each
    ``E(v)`` as ``E(-v)``). Path ``p`` ends at node ``ends[p]`` and is padded in front
    with ``Tx(0)`` to ``npad[p]`` elements (the padding of the numpy batches, which
    changes no product, only its rounding).

    Returns
    -------
    lo, hi : ndarray, shape ``(P, 3)``
        The ``(x, y, θ)`` box of each path's product: that of
        ``slam.enclosure._path_boxes_batched`` (zeros for an empty path).

    Examples
    --------
    >>> off, kinds, cols = np.array([0, 3]), np.array([TX, TY, RZ]), np.array([0, 1, 2])
    >>> v = np.array([1.0, 0.0, np.pi / 2])
    >>> lo, hi = chain_boxes(off, kinds, cols, v, v, np.array([-1, 0]), np.array([0, 0]),
    ...                      np.array([True, True]), np.array([1]), np.array([6]))
    >>> [round(float(b), 9) + 0.0 for b in lo[0]]    # twice Tx(1) Rz(π/2)
    [1.0, 1.0, 3.141592654]
    """
    ends = np.ascontiguousarray(ends, dtype=np.int64)
    out_lo, out_hi = np.zeros((ends.size, 3)), np.zeros((ends.size, 3))
    _chain_boxes(np.ascontiguousarray(el_off, dtype=np.int64), np.ascontiguousarray(el_kind, dtype=np.int64),
                 np.ascontiguousarray(el_col, dtype=np.int64), np.ascontiguousarray(box_lo, dtype=np.float64),
                 np.ascontiguousarray(box_hi, dtype=np.float64), np.ascontiguousarray(node_up, dtype=np.int64),
                 np.ascontiguousarray(node_link, dtype=np.int64), np.ascontiguousarray(node_fwd, dtype=np.bool_),
                 ends, np.ascontiguousarray(npad, dtype=np.int64), out_lo, out_hi)
    return out_lo, out_hi


@_jit
def _intersect_mod_2pi(vlo, vhi, tlo, thi):
    """:func:`cuik.kinematics.se2.intersect_mod_2pi` on scalars."""
    k0 = np.rint((0.5 * (vlo + vhi) - 0.5 * (tlo + thi)) / TWO_PI)
    if not (math.isfinite(k0) and (thi - tlo) < TWO_PI and (vhi - vlo) + (thi - tlo) < FOUR_PI):
        return vlo, vhi
    rlo, rhi = INF, -INF
    for d in range(-2, 3):
        k = k0 + d
        # shift_2pi: [t] + k·[2π], rounded outward
        klo, khi = _nmin(k * TWO_PI_LO, k * TWO_PI_HI), _nmax(k * TWO_PI_LO, k * TWO_PI_HI)
        slo = _add_lo(tlo, np.nextafter(klo, -INF))
        shi = _add_hi(thi, np.nextafter(khi, INF))
        ilo, ihi = _nmax(vlo, slo), _nmin(vhi, shi)
        if ilo <= ihi:
            rlo, rhi = _nmin(rlo, ilo), _nmax(rhi, ihi)
    if rlo > rhi:
        return INF, -INF
    return rlo, rhi


@_jit
def _meet(blo, bhi, f, xl, xh, yl, yh, tl, th):
    """``boxes[f] ← boxes[f] ∩ (x, y, θ)`` (θ modulo 2π), unchanged when they do not
    meet (``slam.enclosure._intersect``)."""
    lo0, hi0 = _nmax(blo[f, 0], xl), _nmin(bhi[f, 0], xh)
    lo1, hi1 = _nmax(blo[f, 1], yl), _nmin(bhi[f, 1], yh)
    lo2, hi2 = _intersect_mod_2pi(blo[f, 2], bhi[f, 2], tl, th)
    if lo0 <= hi0 and lo1 <= hi1 and lo2 <= hi2:
        blo[f, 0], blo[f, 1], blo[f, 2] = lo0, lo1, lo2
        bhi[f, 0], bhi[f, 1], bhi[f, 2] = hi0, hi1, hi2


@_jit
def _sweep(src, dst, llo, lhi, root, has, blo, bhi, start, stop):
    for j in range(start, stop):
        s, t = src[j], dst[j]
        if s < 0 or t < 0 or not (has[s] and has[t]):
            continue
        lx, mx, ly, my, lt, mt = llo[j, 0], lhi[j, 0], llo[j, 1], lhi[j, 1], llo[j, 2], lhi[j, 2]
        if t != root:   # the target from the source: P·L
            pt, qt = blo[s, 2], bhi[s, 2]
            rxl, rxh, ryl, ryh = _rotate_trig(lx, mx, ly, my, pt, qt, math.cos(pt), math.sin(pt),
                                              math.cos(qt), math.sin(qt))
            _meet(blo, bhi, t, _add_lo(blo[s, 0], rxl), _add_hi(bhi[s, 0], rxh),
                  _add_lo(blo[s, 1], ryl), _add_hi(bhi[s, 1], ryh), _add_lo(pt, lt), _add_hi(qt, mt))
        if s != root:   # the source from the (narrowed) target: P·L⁻¹
            al, ah = _sub_lo(blo[t, 2], mt), _sub_hi(bhi[t, 2], lt)
            rxl, rxh, ryl, ryh = _rotate_trig(lx, mx, ly, my, al, ah, math.cos(al), math.sin(al),
                                              math.cos(ah), math.sin(ah))
            _meet(blo, bhi, s, _sub_lo(blo[t, 0], rxh), _sub_hi(bhi[t, 0], rxl),
                  _sub_lo(blo[t, 1], ryh), _sub_hi(bhi[t, 1], ryl), al, ah)


def sweep_links(src, dst, llo, lhi, root, has, blo, bhi, start=0, stop=None):
    """One pass of the sweep of ``slam.enclosure.bounded_enclosures`` over the links
    ``start <= j < stop``, compiled; ``blo, bhi`` (frames × ``(x, y, θ)``) narrowed in place.

    Link ``j`` goes from frame ``src[j]`` to ``dst[j]`` with the pose box ``llo[j], lhi[j]``;
    when both frames have a box (``has``), the target's box becomes ``T ∩ S·L`` (unless
    it is ``root``), then the source's ``S ∩ T·L⁻¹`` (unless it is ``root``), each
    intersection θ modulo 2π and skipped when empty (``slam.enclosure._intersect``).

    Examples
    --------
    >>> blo, bhi = np.zeros((2, 3)), np.array([[0.0, 0, 0], [9.0, 9.0, 1.0]])
    >>> sweep_links(np.array([0]), np.array([1]), np.array([[1.0, 0, 0]]), np.array([[1.0, 0, 0]]),
    ...             0, np.array([True, True]), blo, bhi)
    >>> bool(blo[1, 0] < 1.0 < bhi[1, 0] < 1.0 + 1e-12), bool(bhi[1, 1] < 1e-12)   # x ≈ 1, y ≈ 0
    (True, True)
    """
    stop = len(src) if stop is None else stop
    _sweep(np.ascontiguousarray(src, dtype=np.int64), np.ascontiguousarray(dst, dtype=np.int64),
           np.ascontiguousarray(llo, dtype=np.float64), np.ascontiguousarray(lhi, dtype=np.float64),
           int(root), np.ascontiguousarray(has, dtype=np.bool_), blo, bhi, int(start), int(stop))


def paths_compiled(se2) -> bool:
    """True when :func:`chain_boxes` and :func:`sweep_links` run compiled: numba, the
    compiled backend of :mod:`cuik.core.kernel` (checked at every call, so that
    ``kernel.use("numpy")`` selects the numpy reference), the constants in agreement
    with ``se2`` (:mod:`cuik.kinematics.se2`)."""
    if numba is None:
        return False
    if "paths" not in _state:
        _state["paths"] = not check_path_constants(se2)
    from cuik.core import kernel
    return _state["paths"] and kernel.backend() == "numba"
