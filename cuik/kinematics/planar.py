"""The paper's planar loop contractor (section III of the CuikSLAM paper).

A planar loop is a chain of elementary transforms ``E_0 · E_1 · … · E_{n-1} = I``,
each ``Tx(v)``, ``Ty(v)`` or ``Rz(v)`` with ``v`` a store variable (possibly
negated) or a constant. For the element ``E_k`` holding a variable, the products
of the elements before it, ``A = E_0 ⋯ E_{k-1}``, and after it,
``B = E_{k+1} ⋯ E_{n-1}``, give the update rules of the paper:

* rotation (the angles of the loop sum to a multiple of 2π)::

      Rz(v):   v ∈ -(θ_A + θ_B) + 2πℤ

* translation (``A · Tx(x) · B = I`` ⇔ ``(x, 0) = -R(-θ_A) a - b``)::

      Tx(x):   x ∈ [-R(-θ_A) a - b]_x      and 0 ∈ [-R(-θ_A) a - b]_y
      Ty(y):   y ∈ [-R(-θ_A) a - b]_y      and 0 ∈ [-R(-θ_A) a - b]_x

  where ``-θ_A`` may be replaced by ``θ_B`` (the start of the cycle moved
  right after ``E_k``); the reduced mode uses their intersection modulo 2π;

* the angle from the translation equation (``a + R(θ_A + v) b = 0``)::

      Rz(v):   v ∈ arg(-a) - arg(b) - θ_A + 2πℤ     (when 0 ∉ a and 0 ∉ b).

The rules of every start of the cycle (``E_s ⋯ E_{n-1} E_0 ⋯ E_{s-1} = I``, the
paper's N equations of a cycle) are intersected. The prefix products ``A`` of
all elements and all starts come from one cumulative sum; the suffix products
``B`` from one backward scan (see :meth:`PlanarLoop.targets`): O(n) numpy calls
per pass for a loop of n elements, on arrays of n × starts.

Two arithmetics are offered:

* ``reduction=True`` (the paper's overestimation reductions): a planar interval
  transform is kept as ``(θ, x, y)`` intervals, so its rotation part stays a
  rotation (``M11 = M22``, ``M12 = -M21``, ``M11² + M21² = 1`` hold by
  construction), and a rotated vector uses the tight range of
  ``m cos θ + n sin θ`` (:func:`mcos_nsin`);
* ``reduction=False``: plain interval arithmetic on 3×3 homogeneous interval
  matrices whose entries are independent intervals (``--no-reduction``).

Every bound is rounded outward (through :mod:`cuik.core.interval` or with the margins
documented here), so the contractor never removes a point of the box that
satisfies the loop equation.

References
----------
J. M. Porta, J. Andrade-Cetto, F. Thomas, "CuikSLAM: A Kinematics-based Approach
to SLAM", section III.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np

from cuik.core import interval as iv
from .links import Elementary

EPS = 2.0 ** -52
TINY = 2.0 ** -1000
#: relative margin of the endpoint values of ``m cos θ + n sin θ`` (numpy's cos and
#: sin are within one ulp; two products and a sum add three roundings)
TRIG_REL = 8 * EPS
#: a variable shrank (locally, inside one contractor) when it lost this fraction
LOCAL_RATIO = 0.01
TWO_PI_LO, TWO_PI_HI = iv.TWO_PI
PI_LO, PI_HI = iv.PI

_CODE = {"Tx": 0, "Ty": 1, "Rz": 2}


# -- angle helpers ------------------------------------------------------------------

def _may_hold(lo, hi, offset):
    """True where ``[lo, hi]`` may hold ``offset + 2kπ`` for an integer k.

    ``offset`` is a float array known to a few ulps; any doubt answers True.
    """
    with iv.quiet():
        k = np.ceil((lo - offset) / TWO_PI_HI - 1e-9)
        point = offset + k * TWO_PI_LO
        point = np.minimum(point, offset + k * TWO_PI_HI)
        slack = 1e-12 * (1.0 + np.abs(point))
        out = point - slack <= hi
    wide = ~((hi - lo) < 6.0) | ~np.isfinite(lo) | ~np.isfinite(hi)
    return out | wide


def shift_2pi(lo, hi, k):
    """``[lo, hi] + k·[2π]`` for integer arrays ``k``, rounded outward."""
    k = np.asarray(k, dtype=float)
    slo = np.minimum(k * TWO_PI_LO, k * TWO_PI_HI)
    shi = np.maximum(k * TWO_PI_LO, k * TWO_PI_HI)
    return iv.add(lo, hi, iv.down(slo), iv.up(shi))


def intersect_mod_2pi(vlo, vhi, tlo, thi):
    """``[v] ∩ ([t] + 2πℤ)``, as one interval (the hull of the pieces).

    Returns ``[v]`` unchanged where ``[t]`` or ``[v]`` is too wide to say anything
    (the pieces would be many); an empty result has ``lo > hi``.
    """
    vlo, vhi, tlo, thi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (vlo, vhi, tlo, thi)))
    with iv.quiet():
        k0 = np.round((0.5 * (vlo + vhi) - 0.5 * (tlo + thi)) / (2 * np.pi))
    with iv.quiet():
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
        has_max = _may_hold(tlo, thi, phi)
        has_min = _may_hold(tlo, thi, phi + np.pi)
        lo = np.minimum(fa, fb) - err
        hi = np.maximum(fa, fb) + err
    lo = np.where(has_min, -r, np.maximum(lo, -r)).min(axis=0)
    hi = np.where(has_max, r, np.minimum(hi, r)).max(axis=0)
    finite = np.isfinite(mlo) & np.isfinite(mhi) & np.isfinite(nlo) & np.isfinite(nhi)
    return np.where(finite, lo, -np.inf), np.where(finite, hi, np.inf)


def rotate(tlo, thi, xlo, xhi, ylo, yhi):
    """``R(θ)·(x, y) = (x cos θ - y sin θ, x sin θ + y cos θ)``, each component tight."""
    rx = mcos_nsin(xlo, xhi, -yhi, -ylo, tlo, thi)
    ry = mcos_nsin(ylo, yhi, xlo, xhi, tlo, thi)
    return rx + ry


def arg_box(xlo, xhi, ylo, yhi):
    """An enclosure of the angles ``atan2(y, x)`` over a box, and where it is known.

    A box that does not hold the origin subtends less than π; its extreme angles
    are at corners. The angles are returned near ``atan2`` of the box's centre,
    widened by ``1e-14`` rad. Returns ``(lo, hi, known)``; where ``known`` is
    False (the box may hold the origin) ``lo, hi`` are meaningless.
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


def _cumsum_out(lo, hi):
    """Cumulative sums along axis 0 with a leading zero row, rounded outward.

    Recursive summation of k terms errs by at most ``(k-1)·u·Σ|x_i|``; the bound
    ``2k·EPS·Σ|x_i|`` (plus a tiny absolute term) is subtracted/added.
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
    return _fix(slo - elo, shi + ehi)


def _fix(lo, hi):
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


# -- the two arithmetics of planar interval transforms -------------------------------

def _prefixes_reduced(kind, vlo, vhi):
    """Prefix products ``P_k = E_0 ⋯ E_{k-1}``, k = 0..n, as ``(θ, x, y)`` intervals.

    ``θ_k = Σ_{j<k} θ_j`` and ``t_k = Σ_{j<k} R(θ_j) v_j`` where ``v_j`` is the
    translation of ``E_j``: each term is rotated by its own angle interval, which
    is exactly the sequential product in ``(θ, x, y)`` form.
    """
    is_r, is_x, is_y = kind == 2, kind == 0, kind == 1
    z = np.zeros_like(vlo)
    dlo = np.where(is_r[:, None], vlo, z)
    dhi = np.where(is_r[:, None], vhi, z)
    tlo, thi = _cumsum_out(dlo, dhi)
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
    xlo, xhi = _cumsum_out(*xx)
    ylo, yhi = _cumsum_out(*yy)
    return tlo, thi, xlo, xhi, ylo, yhi


def _suffixes_reduced(kind, vlo, vhi):
    """Suffix products ``S_k = E_k ⋯ E_{n-1}``, k = 0..n, by the sequential scan
    ``S_k = E_k · S_{k+1}``: ``Tx(v)·S`` and ``Ty(v)·S`` add ``v`` to a translation
    component, ``Rz(v)·S = (v + θ_S, R(v) t_S)`` rotates it by ``v`` alone (tight)."""
    n, B = vlo.shape
    tlo, thi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    xlo, xhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    ylo, yhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    for k in range(n - 1, -1, -1):
        a, b = vlo[k], vhi[k]
        if kind[k] == 2:
            tlo[k], thi[k] = iv.add(a, b, tlo[k + 1], thi[k + 1])
            xlo[k], xhi[k], ylo[k], yhi[k] = rotate(a, b, xlo[k + 1], xhi[k + 1], ylo[k + 1], yhi[k + 1])
        else:
            tlo[k], thi[k] = tlo[k + 1], thi[k + 1]
            if kind[k] == 0:
                xlo[k], xhi[k] = iv.add(a, b, xlo[k + 1], xhi[k + 1])
                ylo[k], yhi[k] = ylo[k + 1], yhi[k + 1]
            else:
                xlo[k], xhi[k] = xlo[k + 1], xhi[k + 1]
                ylo[k], yhi[k] = iv.add(a, b, ylo[k + 1], yhi[k + 1])
    return tlo, thi, xlo, xhi, ylo, yhi


def _transforms_reduced(kind, vlo, vhi):
    """Prefix products ``P_k`` (one cumulative sum) and suffix products ``S_k``
    (a sequential scan) in ``(θ, x, y)`` form."""
    return _prefixes_reduced(kind, vlo, vhi), _suffixes_reduced(kind, vlo, vhi)


def _transforms_plain(kind, vlo, vhi):
    """Prefix and suffix products as 3×3 interval matrices (plain interval arithmetic).

    A transform is ``(θ, r00, r01, r10, r11, x, y)``: its angle sum (for the
    rotation rule) and its matrix entries, each an independent interval.
    """
    n, B = vlo.shape
    one, zero = (np.ones(B), np.ones(B)), (np.zeros(B), np.zeros(B))

    def elem(k):
        v = (vlo[k], vhi[k])
        if kind[k] == 2:
            c, s = iv.cos(*v), iv.sin(*v)
            return [v, c, iv.neg(*s), s, c, zero, zero]
        if kind[k] == 0:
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


# -- the contractor -------------------------------------------------------------------

#: at most this many starts per cycle (spread evenly over a longer cycle), so
#: that a pass stays O(n) numpy calls on arrays of at most n × MAX_STARTS
MAX_STARTS = 16


def _starts(kind: np.ndarray, which: str, limit: int = MAX_STARTS) -> np.ndarray:
    """The starts of the cycle whose rules are combined: ``"all"`` elements,
    ``"rotations"`` (0 and right after every ``Rz``: the frames of the cycle) or
    ``"first"`` (0 only); at most ``limit`` of them, spread evenly."""
    n = len(kind)
    if which == "first" or n == 0:
        return np.zeros(1, dtype=int)
    if which == "all":
        out = np.arange(n)
    elif which == "rotations":
        after = [j for j in range(1, n) if kind[j - 1] == 2]
        out = np.array([0] + after, dtype=int)
    else:
        raise ValueError(f"starts is 'all', 'rotations' or 'first', not {which!r}")
    if len(out) > limit:
        out = out[np.unique(np.linspace(0, len(out) - 1, limit).round().astype(int))]
    return out


class PlanarLoop:
    """Contractor of the planar loop ``E_0 · E_1 · … · E_{n-1} = I``.

    Parameters
    ----------
    chain : sequence of :class:`~cuik.kinematics.Elementary`
        ``Tx``, ``Ty`` and ``Rz`` transforms; a string value names a store variable.
    index : mapping or callable
        Store index of a variable name.
    reduction : bool
        True: the paper's ``(θ, x, y)`` transforms and tight ``m cos θ + n sin θ``;
        False: plain interval arithmetic on 3×3 matrices.
    name : str
        For messages.
    max_passes : int
        Passes of the update rules inside one call (until no variable shrank by
        :data:`LOCAL_RATIO`).
    starts : str
        The starts of the cycle whose rules are intersected (see :meth:`targets`):
        ``"rotations"`` (default: the frames of the cycle), ``"all"`` or ``"first"``.

    Notes
    -----
    ``contract`` never removes a point that satisfies the loop (every rule is an
    outward-rounded enclosure of a consequence of the loop equation). Setting
    ``active = False`` turns it into the identity (a withdrawn constraint).

    Examples
    --------
    >>> from cuik.kinematics import Elementary as E
    >>> loop = PlanarLoop([E("Tx", "a"), E("Tx", "b", -1)], {"a": 0, "b": 1})
    >>> lo, hi = loop.contract(np.array([[0.0, 1.5]]), np.array([[2.0, 3.0]]))
    >>> bool(abs(lo[0, 0] - 1.5) < 1e-12 and abs(hi[0, 1] - 2.0) < 1e-12)
    True
    """

    def __init__(self, chain: Sequence[Elementary], index: Mapping[str, int] | Callable[[str], int],
                 *, reduction: bool = True, name: str = "", max_passes: int = 4,
                 starts: str = "rotations"):
        get = index if callable(index) else index.__getitem__
        for e in chain:
            if e.kind not in _CODE:
                raise ValueError(f"{e.kind} is not a planar transform")
        self.name = name
        self.reduction = reduction
        self.max_passes = max_passes
        self.active = True
        self.kind = np.array([_CODE[e.kind] for e in chain], dtype=int)
        self.sign = np.array([float(e.sign) for e in chain])
        self.is_var = np.array([e.is_variable for e in chain], dtype=bool)
        self.col = np.array([get(e.value) if e.is_variable else -1 for e in chain], dtype=int)
        self.const = np.array([0.0 if e.is_variable else float(e.value) for e in chain])
        self.variables = np.unique(self.col[self.is_var])
        self.starts = _starts(self.kind, starts)
        self.calls = 0

    def __len__(self) -> int:
        return len(self.kind)

    def _values(self, lo, hi):
        """The signed parameter interval of every element, shape ``(n, B)``."""
        B = lo.shape[0]
        cols = np.where(self.is_var, self.col, 0)
        a, b = lo[:, cols].T, hi[:, cols].T
        s = self.sign[:, None]
        vlo = np.where(s > 0, a, -b)
        vhi = np.where(s > 0, b, -a)
        c = (self.sign * self.const)[:, None] * np.ones((1, B))
        return np.where(self.is_var[:, None], vlo, c), np.where(self.is_var[:, None], vhi, c)

    def targets(self, lo, hi):
        """One pass of the update rules from every start of the cycle: the
        enclosure of every element's signed parameter implied by the others,
        shape ``(n, B)`` each, and the boxes proved empty (``(B,)``).

        The loop ``E_0 ⋯ E_{n-1} = I`` also reads ``E_s ⋯ E_{n-1} E_0 ⋯ E_{s-1} = I``
        for every start ``s`` (the paper: "for a cycle with N links we can define N
        equations"); each start groups the products ``A`` and ``B`` differently,
        so its rules overestimate differently, and the rule of every element is
        the intersection over the starts. All starts are evaluated at once: on
        the chain written twice, ``E_0 ⋯ E_{n-1} E_0 ⋯ E_{n-1}``, the start ``s`` is
        a column whose elements outside ``[s, s + n)`` are the identity, so one
        cumulative sum gives all prefixes and one backward scan all suffixes
        (O(n) numpy calls on arrays of n × starts).
        """
        vlo, vhi = self._values(lo, hi)
        n, B = vlo.shape
        starts = self.starts
        S = len(starts)
        m = n + int(starts.max())              # rows needed: up to s + n - 1
        p = np.arange(m)
        e = p % n
        active = (p[:, None] >= starts[None, :]) & (p[:, None] < starts[None, :] + n)   # (m, S)
        act = np.repeat(active, B, axis=1)                                               # (m, S·B)
        Vlo = np.where(act, np.tile(vlo[e], (1, S)), 0.0)
        Vhi = np.where(act, np.tile(vhi[e], (1, S)), 0.0)
        kind = self.kind[e]
        rtl, rth, rbad, whole = self._rules(kind, Vlo, Vhi)
        # element k of start s sits at row k (k >= s) or k + n (k < s)
        k = np.arange(n)
        rows = k[:, None] + n * (k[:, None] < starts[None, :])                          # (n, S)
        cols = np.arange(S)[None, :]
        tl = rtl.reshape(m, S, B)[rows, cols]                                            # (n, S, B)
        th = rth.reshape(m, S, B)[rows, cols]
        bad = rbad.reshape(m, S, B)[rows, cols].any(axis=(0, 1))
        # the whole loop (the prefix of n elements of every start) holds the identity
        wrow = (starts + n)
        w = [a.reshape(m + 1, S, B)[wrow, np.arange(S)] for a in whole]                  # (S, B)
        wtl, wth = intersect_mod_2pi(np.zeros_like(w[0]), np.zeros_like(w[0]), w[0], w[1])
        bad |= np.any(wtl > wth, axis=0)
        bad |= np.any(~((w[2] <= 0) & (w[3] >= 0) & (w[4] <= 0) & (w[5] >= 0)), axis=0)
        tlo, thi = tl.max(axis=1), th.min(axis=1)
        kr = (self.kind == 2)[:, None]
        bad |= np.any(kr & (tlo > thi), axis=0)
        return tlo, thi, bad

    def _rules(self, kind, vlo, vhi):
        """The update rules of every element of the chain ``kind`` (length m) for
        the columns of ``vlo, vhi`` (m, C): targets ``(m, C)``, the rows proved
        inconsistent ``(m, C)``, and the whole product ``(θ, x, y)`` rows (m+1, C)."""
        if self.reduction:
            P, S = _transforms_reduced(kind, vlo, vhi)
            A = tuple(a[:-1] for a in P)      # before element k
            Bt = tuple(s[1:] for s in S)      # after element k
            atl, ath, axl, axh, ayl, ayh = A
            btl, bth, bxl, bxh, byl, byh = Bt
            # rotation that brings a into the frame of element k: -θ_A, or θ_B
            psil, psih = intersect_mod_2pi(-ath, -atl, btl, bth)
            ra = rotate(psil, psih, axl, axh, ayl, ayh)
            whole = P
        else:
            P, S = _transforms_plain(kind, vlo, vhi)
            A = tuple(a[:-1] for a in P)
            Bt = tuple(s[1:] for s in S)
            atl, ath = A[0], A[1]
            btl, bth = Bt[0], Bt[1]
            axl, axh, ayl, ayh = A[10], A[11], A[12], A[13]
            bxl, bxh, byl, byh = Bt[10], Bt[11], Bt[12], Bt[13]
            # R_A^T a
            r00, r01, r10, r11 = (A[2], A[3]), (A[4], A[5]), (A[6], A[7]), (A[8], A[9])
            ax, ay = (axl, axh), (ayl, ayh)
            ra = (iv.add(*iv.mul(*r00, *ax), *iv.mul(*r10, *ay))
                  + iv.add(*iv.mul(*r01, *ax), *iv.mul(*r11, *ay)))
            whole = (P[0], P[1], P[10], P[11], P[12], P[13])
        # u = -R(ψ) a - b: the translation of element k
        uxl, uxh = iv.sub(*iv.neg(ra[0], ra[1]), bxl, bxh)
        uyl, uyh = iv.sub(*iv.neg(ra[2], ra[3]), byl, byh)
        # rotation rule
        rtl, rth = iv.neg(*iv.add(atl, ath, btl, bth))
        rtl, rth = intersect_mod_2pi(vlo, vhi, rtl, rth)
        # angle from the translation equation: θ_A + v ∈ arg(-a) - arg(b)
        gl, gh, gk = arg_box(-axh, -axl, -ayh, -ayl)
        hl, hh, hk = arg_box(bxl, bxh, byl, byh)
        al, ah = iv.sub(*iv.sub(gl, gh, hl, hh), atl, ath)
        known = gk & hk
        al, ah = np.where(known, al, -np.inf), np.where(known, ah, np.inf)
        rtl, rth = intersect_mod_2pi(rtl, rth, al, ah)
        kx, ky = (kind == 0)[:, None], (kind == 1)[:, None]
        tlo = np.where(kx, uxl, np.where(ky, uyl, rtl))
        thi = np.where(kx, uxh, np.where(ky, uyh, rth))
        # consistency: the other translation component of u holds 0
        bad = (kx & ~((uyl <= 0) & (uyh >= 0))) | (ky & ~((uxl <= 0) & (uxh >= 0)))
        return tlo, thi, bad, whole

    def contract(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Narrow the boxes ``(B, n)`` by the update rules, to a local fixpoint."""
        if not self.active or len(self.kind) == 0:
            return lo, hi
        lo, hi = lo.copy(), hi.copy()
        var = self.is_var
        cols = self.col[var]
        s = self.sign[var][:, None]
        for _ in range(self.max_passes):
            self.calls += 1
            alive = ~np.any(lo > hi, axis=1)
            if not alive.any():
                break
            tlo, thi, bad = self.targets(lo, hi)
            # unsign: s·v ∈ [t]  ⇔  v ∈ s·[t]
            nlo = np.where(s > 0, tlo[var], -thi[var])
            nhi = np.where(s > 0, thi[var], -tlo[var])
            old_w = hi[:, self.variables] - lo[:, self.variables]
            # consistency of the constants: c ∈ [t]
            cm = ~var
            if cm.any():
                c = (self.sign * self.const)[cm][:, None]
                bad |= np.any((c < tlo[cm]) | (c > thi[cm]), axis=0)
            for j, col in enumerate(cols.tolist()):
                lo[:, col] = np.maximum(lo[:, col], nlo[j])
                hi[:, col] = np.minimum(hi[:, col], nhi[j])
            bad |= np.isnan(lo).any(axis=1) | np.isnan(hi).any(axis=1)
            if bad.any():
                lo[bad, self.variables[0] if len(self.variables) else 0] = np.inf
                hi[bad, self.variables[0] if len(self.variables) else 0] = -np.inf
            new_w = hi[:, self.variables] - lo[:, self.variables]
            with iv.quiet():
                shrunk = new_w < old_w * (1.0 - LOCAL_RATIO)
            if not shrunk[~np.any(lo > hi, axis=1)].any():
                break
        return lo, hi
