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

Backend: the compiled scan is used when :func:`cuik.core.kernel.backend` is
``"numba"`` (numba installed and a writable cache; ``CUIK_KERNEL=numpy`` keeps
numpy). All the compiled code is in this file and its constants are literals
(numba's cache is invalidated by a change of this file only), checked against
:mod:`cuik.kinematics.se2` at load (:func:`check_constants`).
"""

from __future__ import annotations

import math

import numpy as np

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
def _nmin(a, b):
    """``np.minimum``: NaN propagates."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@_jit
def _nmax(a, b):
    """``np.maximum``: NaN propagates."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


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
def _mcos_nsin(mlo, mhi, nlo, nhi, tlo, thi):
    """:func:`cuik.kinematics.se2.mcos_nsin` on scalars: ``(lo, hi)``."""
    if not (math.isfinite(mlo) and math.isfinite(mhi) and math.isfinite(nlo) and math.isfinite(nhi)):
        return -INF, INF
    ca, sa, cb, sb = math.cos(tlo), math.sin(tlo), math.cos(thi), math.sin(thi)
    lo = INF
    hi = -INF
    first = True
    for c in range(4):
        m = mlo if c < 2 else mhi
        n = nlo if c % 2 == 0 else nhi
        fa = m * ca + n * sa
        fb = m * cb + n * sb
        err = TRIG_REL * (abs(m) + abs(n)) + TINY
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
