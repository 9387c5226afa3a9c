"""SE(2) interval operations: planar rigid transforms whose parameters are intervals.

A chain of elementary planar transforms ``E_0 · E_1 ⋯ E_{n-1}``, each ``Tx(v)``,
``Ty(v)`` or ``Rz(v)``, is given by its kind codes (:data:`KIND_CODE`: 0, 1, 2)
and the intervals ``[vlo, vhi]`` of its parameters, arrays of shape ``(n, B)``
(B chains of the same kinds evaluated at once, one per column). Its products
come in two arithmetics:

* the pose form ``(θ, x, y)`` (the paper's overestimation reductions): a
  transform is ``Tx(x) Ty(y) Rz(θ)``, so its rotation part stays a rotation
  (``M11 = M22``, ``M12 = -M21``, ``M11² + M21² = 1`` hold by construction), and
  a rotated vector uses the tight range of ``m cos θ + n sin θ``
  (:func:`mcos_nsin`, :func:`rotate`); see :func:`pose_prefixes`,
  :func:`pose_suffixes` and :func:`pose_products`;
* the matrix form: plain interval arithmetic on 3×3 homogeneous interval
  matrices whose entries are independent intervals (:func:`matrix_products`).

Angles are handled modulo 2π with :func:`shift_2pi` and
:func:`intersect_mod_2pi`, and the angle of a vector box with :func:`arg_box`.
Every bound is rounded outward (through :mod:`cuik.core.interval`, or with the
margins documented here), so every result encloses the exact real one. The
paper's planar loop contractor (:mod:`cuik.kinematics.planar_loop`) and the
pose enclosures of the SLAM front end are built from these.

References
----------
J. M. Porta, J. Andrade-Cetto, F. Thomas, "CuikSLAM: A Kinematics-based Approach
to SLAM", section III.
"""

from __future__ import annotations

import numpy as np

from cuik.core import interval as iv

#: the unit roundoff of a double, times two (one ulp of 1)
EPS = 2.0 ** -52
#: an absolute margin far below any meaningful value (guards results near 0)
TINY = 2.0 ** -1000
#: relative margin of the endpoint values of ``m cos θ + n sin θ`` (numpy's cos and
#: sin are within one ulp; two products and a sum add three roundings)
TRIG_REL = 8 * EPS
TWO_PI_LO, TWO_PI_HI = iv.TWO_PI
PI_LO, PI_HI = iv.PI

#: the code of an elementary planar transform in the ``kind`` arrays
KIND_CODE = {"Tx": 0, "Ty": 1, "Rz": 2}
TX, TY, RZ = KIND_CODE["Tx"], KIND_CODE["Ty"], KIND_CODE["Rz"]


# -- angles ---------------------------------------------------------------------------

def shift_2pi(lo, hi, k):
    """``[lo, hi] + k·[2π]`` for integer arrays ``k``, rounded outward.

    Parameters
    ----------
    lo, hi : array_like
        The interval.
    k : array_like of int
        How many turns to add (broadcast against ``lo``).

    Returns
    -------
    lo, hi : ndarray

    Examples
    --------
    >>> lo, hi = shift_2pi(np.array([0.5]), np.array([1.0]), np.array([-1]))
    >>> bool(lo[0] < 0.5 - 2 * np.pi < 1.0 - 2 * np.pi < hi[0])
    True
    """
    k = np.asarray(k, dtype=float)
    slo = np.minimum(k * TWO_PI_LO, k * TWO_PI_HI)
    shi = np.maximum(k * TWO_PI_LO, k * TWO_PI_HI)
    return iv.add(lo, hi, iv.down(slo), iv.up(shi))


def intersect_mod_2pi(vlo, vhi, tlo, thi):
    """``[v] ∩ ([t] + 2πℤ)``, as one interval (the hull of the pieces).

    The pieces ``[t] + 2kπ`` for ``k`` within two turns of the one nearest to
    ``[v]`` are intersected with ``[v]`` and their hull is returned.

    Parameters
    ----------
    vlo, vhi : array_like
        The interval narrowed.
    tlo, thi : array_like
        The angle it must equal modulo 2π.

    Returns
    -------
    lo, hi : ndarray
        ``[v]`` unchanged where ``[t]`` or ``[v]`` is too wide to say anything
        (the pieces would be many); an empty result has ``lo > hi``.

    Examples
    --------
    >>> lo, hi = intersect_mod_2pi(6.0, 6.5, -0.5, 0.1)    # [6, 6.5] ∩ [2π - 0.5, 2π + 0.1]
    >>> float(lo), round(float(hi - 2 * np.pi), 12)
    (6.0, 0.1)
    """
    vlo, vhi, tlo, thi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (vlo, vhi, tlo, thi)))
    with iv.quiet():
        k0 = np.round((0.5 * (vlo + vhi) - 0.5 * (tlo + thi)) / (2 * np.pi))
        ok = np.isfinite(k0) & ((thi - tlo) < 2 * np.pi) & ((vhi - vlo) + (thi - tlo) < 4 * np.pi)
    k0 = np.where(ok, k0, 0.0)
    rlo = np.full(vlo.shape, np.inf)
    rhi = np.full(vlo.shape, -np.inf)
    for d in (-2, -1, 0, 1, 2):
        slo, shi = shift_2pi(tlo, thi, k0 + d)
        ilo, ihi = np.maximum(vlo, slo), np.minimum(vhi, shi)
        good = ilo <= ihi
        rlo = np.where(good, np.minimum(rlo, ilo), rlo)
        rhi = np.where(good, np.maximum(rhi, ihi), rhi)
    empty = rlo > rhi
    rlo = np.where(empty, np.inf, rlo)
    rhi = np.where(empty, -np.inf, rhi)
    return np.where(ok, rlo, vlo), np.where(ok, rhi, vhi)


def mcos_nsin(mlo, mhi, nlo, nhi, tlo, thi):
    """The tight range of ``m cos θ + n sin θ`` over ``m ∈ [m], n ∈ [n], θ ∈ [θ]``.

    The function is linear in ``(m, n)``, so its extremes over the box lie at a
    corner ``(m0, n0)``; for a corner, ``m0 cos θ + n0 sin θ = R cos(θ - φ)`` with
    ``R = hypot(m0, n0)``, ``φ = atan2(n0, m0)``: its range over ``[θ]`` is spanned
    by the values at the ends of ``[θ]``, and ``±R`` where ``[θ]`` holds
    ``φ + 2kπ`` (max) or ``φ + π + 2kπ`` (min). The end values are widened by
    :data:`TRIG_REL` ``·(|m0| + |n0|)``. This removes the overestimation of
    ``[m]·cos[θ] + [n]·sin[θ]``, where θ would count as two independent variables
    (Castellet's tight evaluation).

    Returns
    -------
    lo, hi : ndarray
        The whole line where a bound of ``[m]`` or ``[n]`` is not finite.

    Examples
    --------
    >>> lo, hi = mcos_nsin(1.0, 1.0, 1.0, 1.0, 0.0, np.pi / 2)   # √2 cos(θ - π/4)
    >>> round(float(lo), 9), round(float(hi), 9)
    (1.0, 1.414213562)
    """
    mlo, mhi, nlo, nhi, tlo, thi = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (mlo, mhi, nlo, nhi, tlo, thi)))
    m = np.stack([mlo, mlo, mhi, mhi])
    n = np.stack([nlo, nhi, nlo, nhi])
    with iv.quiet():
        ca, sa, cb, sb = np.cos(tlo), np.sin(tlo), np.cos(thi), np.sin(thi)
        fa = m * ca + n * sa
        fb = m * cb + n * sb
        err = TRIG_REL * (np.abs(m) + np.abs(n)) + TINY
        r = np.hypot(m, n) * (1.0 + 4 * EPS) + TINY
        phi = np.arctan2(n, m)
        has_max = iv.may_hold_angle(tlo, thi, phi)
        has_min = iv.may_hold_angle(tlo, thi, phi + np.pi)
        lo = np.minimum(fa, fb) - err
        hi = np.maximum(fa, fb) + err
    lo = np.where(has_min, -r, np.maximum(lo, -r)).min(axis=0)
    hi = np.where(has_max, r, np.minimum(hi, r)).max(axis=0)
    finite = np.isfinite(mlo) & np.isfinite(mhi) & np.isfinite(nlo) & np.isfinite(nhi)
    return np.where(finite, lo, -np.inf), np.where(finite, hi, np.inf)


def rotate(tlo, thi, xlo, xhi, ylo, yhi):
    """``R(θ)·(x, y) = (x cos θ - y sin θ, x sin θ + y cos θ)``, each component tight.

    Each component is one :func:`mcos_nsin`, so θ counts once in it.

    Returns
    -------
    rxlo, rxhi, rylo, ryhi : ndarray

    Examples
    --------
    >>> rxlo, rxhi, rylo, ryhi = rotate(np.pi / 2, np.pi / 2, 1.0, 1.0, 0.0, 0.0)
    >>> [round(float(v), 9) + 0.0 for v in (rxlo, rxhi, rylo, ryhi)]
    [0.0, 0.0, 1.0, 1.0]
    """
    rx = mcos_nsin(xlo, xhi, -yhi, -ylo, tlo, thi)
    ry = mcos_nsin(ylo, yhi, xlo, xhi, tlo, thi)
    return rx + ry


def arg_box(xlo, xhi, ylo, yhi):
    """An enclosure of the angles ``atan2(y, x)`` over a box, and where it is known.

    A box that does not hold the origin subtends less than π; its extreme angles
    are at corners. The angles are returned near ``atan2`` of the box's centre,
    widened by ``1e-14`` rad.

    Returns
    -------
    lo, hi : ndarray
        The enclosure; meaningless where ``known`` is False.
    known : ndarray of bool
        False where the box may hold the origin (or is unbounded, or subtends
        3 rad or more).

    Examples
    --------
    >>> lo, hi, known = arg_box(-2.0, -1.0, -0.5, 0.5)     # around the angle π
    >>> bool(known), bool(lo < np.pi < hi), bool(hi - lo < 1.0)
    (True, True, True)
    """
    with iv.quiet():
        cx, cy = 0.5 * (xlo + xhi), 0.5 * (ylo + yhi)
        c = np.arctan2(cy, cx)
        lo = np.full(np.shape(c), np.inf)
        hi = np.full(np.shape(c), -np.inf)
        for px, py in ((xlo, ylo), (xlo, yhi), (xhi, ylo), (xhi, yhi)):
            d = np.arctan2(py, px) - c
            d = np.where(d > np.pi, d - 2 * np.pi, np.where(d < -np.pi, d + 2 * np.pi, d))
            lo, hi = np.minimum(lo, d), np.maximum(hi, d)
        lo = c + lo - 1e-14 * (1.0 + np.abs(c))
        hi = c + hi + 1e-14 * (1.0 + np.abs(c))
    holds0 = (xlo <= 0) & (xhi >= 0) & (ylo <= 0) & (yhi >= 0)
    known = ~holds0 & np.isfinite(xlo) & np.isfinite(xhi) & np.isfinite(ylo) & np.isfinite(yhi) \
        & ((hi - lo) < 3.0)
    return lo, hi, known


# -- sums and products of chains --------------------------------------------------------

def prefix_sums(lo, hi):
    """The partial sums ``S_k = Σ_{i<k} [x_i]``, k = 0..n, along axis 0, rounded outward.

    Recursive summation of k terms errs by at most ``(k-1)·u·Σ|x_i|``; the bound
    ``2k·EPS·Σ|x_i| + k·TINY`` is subtracted from the lower sums and added to the
    upper ones. A NaN bound (``∞ - ∞``) becomes the sound ``∓∞``.

    Parameters
    ----------
    lo, hi : ndarray, shape ``(n, ...)``
        The terms.

    Returns
    -------
    lo, hi : ndarray, shape ``(n + 1, ...)``
        The sums, with the empty sum ``S_0 = 0`` as the first row.

    Examples
    --------
    >>> lo, hi = prefix_sums(np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.2, 0.3]))
    >>> bool(lo[0] == hi[0] == 0 and lo[3] < 0.6 < hi[3] and hi[3] - lo[3] < 1e-14)
    True
    """
    z = np.zeros((1,) + lo.shape[1:])
    with iv.quiet():
        slo = np.cumsum(np.concatenate([z, lo]), axis=0)
        shi = np.cumsum(np.concatenate([z, hi]), axis=0)
        k = np.arange(lo.shape[0] + 1, dtype=float).reshape((-1,) + (1,) * (lo.ndim - 1))
        alo = np.cumsum(np.concatenate([z, np.abs(lo)]), axis=0)
        ahi = np.cumsum(np.concatenate([z, np.abs(hi)]), axis=0)
        elo = 2 * k * EPS * alo + k * TINY
        ehi = 2 * k * EPS * ahi + k * TINY
        return iv.fix_nan(slo - elo, shi + ehi)


def pose_prefixes(kind, vlo, vhi):
    """The prefix products ``P_k = E_0 ⋯ E_{k-1}``, k = 0..n, in the pose form ``(θ, x, y)``.

    ``θ_k = Σ_{j<k} φ_j`` and ``t_k = Σ_{j<k} R(θ_j) v_j``, where ``φ_j`` is the
    angle of ``E_j`` (0 for a translation), ``v_j`` its translation (``(v, 0)``
    for ``Tx(v)``, ``(0, v)`` for ``Ty(v)``, 0 for a rotation) and ``θ_j`` the
    angle before it: each term is rotated by its own angle interval, which is
    exactly the sequential product, and both sums are one :func:`prefix_sums`.

    Parameters
    ----------
    kind : ndarray of int, shape ``(n,)``
        The kind codes (:data:`KIND_CODE`).
    vlo, vhi : ndarray, shape ``(n, B)``
        The parameter of every element, for B chains.

    Returns
    -------
    tlo, thi, xlo, xhi, ylo, yhi : ndarray, shape ``(n + 1, B)``
        Row k is ``P_k``; row 0 is the identity, row n the whole product.

    Examples
    --------
    >>> kind = np.array([TX, RZ, TX])                     # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> P = pose_prefixes(kind, v, v)
    >>> [round(float(b[-1, 0]), 9) for b in P[2:]]          # x and y of the whole product
    [1.0, 1.0, 1.0, 1.0]
    """
    is_r, is_x, is_y = kind == RZ, kind == TX, kind == TY
    z = np.zeros_like(vlo)
    dlo = np.where(is_r[:, None], vlo, z)
    dhi = np.where(is_r[:, None], vhi, z)
    tlo, thi = prefix_sums(dlo, dhi)
    clo, chi = iv.cos(tlo[:-1], thi[:-1])
    slo, shi = iv.sin(tlo[:-1], thi[:-1])
    # Tx(v): (v cos θ, v sin θ); Ty(v): (-v sin θ, v cos θ)
    vc = iv.mul(vlo, vhi, clo, chi)
    vs = iv.mul(vlo, vhi, slo, shi)
    nvs = iv.neg(*vs)
    xx = (np.where(is_x[:, None], vc[0], np.where(is_y[:, None], nvs[0], z)),
          np.where(is_x[:, None], vc[1], np.where(is_y[:, None], nvs[1], z)))
    yy = (np.where(is_x[:, None], vs[0], np.where(is_y[:, None], vc[0], z)),
          np.where(is_x[:, None], vs[1], np.where(is_y[:, None], vc[1], z)))
    xlo, xhi = prefix_sums(*xx)
    ylo, yhi = prefix_sums(*yy)
    return tlo, thi, xlo, xhi, ylo, yhi


def pose_suffixes(kind, vlo, vhi):
    """The suffix products ``S_k = E_k ⋯ E_{n-1}``, k = 0..n, in the pose form ``(θ, x, y)``.

    The sequential scan ``S_n = I``, ``S_k = E_k · S_{k+1}``: ``Tx(v)·S`` and
    ``Ty(v)·S`` add ``v`` to a translation component of ``S``, and
    ``Rz(v)·S = (v + θ_S, R(v) t_S)`` rotates it by ``v`` alone (:func:`rotate`,
    tight).

    Parameters
    ----------
    kind, vlo, vhi
        As in :func:`pose_prefixes`.

    Returns
    -------
    tlo, thi, xlo, xhi, ylo, yhi : ndarray, shape ``(n + 1, B)``
        Row k is ``S_k``; row 0 is the whole product, row n the identity.

    Examples
    --------
    >>> kind = np.array([TX, RZ, TX])                     # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> S = pose_suffixes(kind, v, v)
    >>> [round(float(b[0, 0]), 9) for b in S[2:]]
    [1.0, 1.0, 1.0, 1.0]

    The scan runs compiled (:func:`cuik.kinematics.se2_kernel.pose_suffixes`, one call);
    its numpy form, one :func:`rotate` per rotation, is the tests' reference
    (``tests/helpers/se2_reference.py``).
    """
    from .se2_kernel import pose_suffixes as compiled

    return compiled(kind, vlo, vhi)


def pose_products(kind, vlo, vhi):
    """The prefix and suffix products of a chain in the pose form ``(θ, x, y)``.

    Returns
    -------
    prefixes, suffixes : tuple of six ndarrays each
        :func:`pose_prefixes` (one cumulative sum) and :func:`pose_suffixes`
        (a sequential scan): ``E_0 ⋯ E_{k-1}`` and ``E_k ⋯ E_{n-1}`` in row k.
    """
    return pose_prefixes(kind, vlo, vhi), pose_suffixes(kind, vlo, vhi)


#: the rows of a transform in :func:`matrix_products`: lo at ``2i``, hi at ``2i + 1``
MATRIX_FIELDS = ("theta", "r00", "r01", "r10", "r11", "x", "y")


def matrix_products(kind, vlo, vhi):
    """The prefix and suffix products of a chain as 3×3 interval matrices (plain arithmetic).

    A transform is ``(θ, r00, r01, r10, r11, x, y)`` (:data:`MATRIX_FIELDS`): the
    sum of its angles (for rotation rules) and the entries of the homogeneous
    matrix ``[[r00, r01, x], [r10, r11, y], [0, 0, 1]]``, each an independent
    interval; ``P_{k+1} = P_k · E_k`` and ``S_k = E_k · S_{k+1}`` are plain
    interval matrix products (no overestimation reduction: ``--no-reduction``).

    Parameters
    ----------
    kind, vlo, vhi
        As in :func:`pose_prefixes`.

    Returns
    -------
    prefixes, suffixes : tuple of fourteen ndarrays each, shape ``(n + 1, B)``
        ``lo, hi`` of every field in the order of :data:`MATRIX_FIELDS` (θ at 0, 1;
        x at 10, 11; y at 12, 13). Row k is ``E_0 ⋯ E_{k-1}`` and ``E_k ⋯ E_{n-1}``.

    Examples
    --------
    >>> kind = np.array([TX, RZ, TX])                     # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> pre, suf = matrix_products(kind, v, v)
    >>> [round(float(pre[i][-1, 0]), 9) for i in (10, 11, 12, 13)]
    [1.0, 1.0, 1.0, 1.0]
    """
    n, B = vlo.shape
    one, zero = (np.ones(B), np.ones(B)), (np.zeros(B), np.zeros(B))

    def elem(k):
        v = (vlo[k], vhi[k])
        if kind[k] == RZ:
            c, s = iv.cos(*v), iv.sin(*v)
            return [v, c, iv.neg(*s), s, c, zero, zero]
        if kind[k] == TX:
            return [zero, one, zero, zero, one, v, zero]
        return [zero, one, zero, zero, one, zero, v]

    def mm(P, Q):
        def dot(a, b, c, d):  # a·b + c·d
            return iv.add(*iv.mul(*a, *b), *iv.mul(*c, *d))
        t = iv.add(*P[0], *Q[0])
        r00, r01 = dot(P[1], Q[1], P[2], Q[3]), dot(P[1], Q[2], P[2], Q[4])
        r10, r11 = dot(P[3], Q[1], P[4], Q[3]), dot(P[3], Q[2], P[4], Q[4])
        x = iv.add(*P[5], *dot(P[1], Q[5], P[2], Q[6]))
        y = iv.add(*P[6], *dot(P[3], Q[5], P[4], Q[6]))
        return [t, r00, r01, r10, r11, x, y]

    ident = [zero, one, zero, zero, one, zero, zero]
    pre = [ident]
    for k in range(n):
        pre.append(mm(pre[-1], elem(k)))
    suf = [ident]
    for k in range(n - 1, -1, -1):
        suf.append(mm(elem(k), suf[-1]))
    suf = suf[::-1]

    def stack(ts):
        return tuple(np.stack([t[i][j] for t in ts]) for i in range(7) for j in range(2))
    return stack(pre), stack(suf)
