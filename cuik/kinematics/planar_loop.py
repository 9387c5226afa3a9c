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

The products are those of :mod:`cuik.kinematics.se2`, in one of its two arithmetics:

* ``reduction=True`` (the paper's overestimation reductions): the pose form
  ``(θ, x, y)`` (:func:`~cuik.kinematics.se2.pose_products`), whose rotation part
  stays a rotation, with the tight range of ``m cos θ + n sin θ``
  (:func:`~cuik.kinematics.se2.mcos_nsin`);
* ``reduction=False``: plain interval arithmetic on 3×3 homogeneous interval
  matrices whose entries are independent intervals
  (:func:`~cuik.kinematics.se2.matrix_products`, ``--no-reduction``).

Every bound is rounded outward (through :mod:`cuik.core.interval` and
:mod:`cuik.kinematics.se2`), so the contractor never removes a point of the box
that satisfies the loop equation.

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
from .se2 import KIND_CODE, RZ, TX, TY, arg_box, intersect_mod_2pi, matrix_products, pose_products, rotate

#: a variable shrank (locally, inside one contractor) when it lost this fraction
LOCAL_RATIO = 0.01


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
        after = [j for j in range(1, n) if kind[j - 1] == RZ]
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
            if e.kind not in KIND_CODE:
                raise ValueError(f"{e.kind} is not a planar transform")
        self.name = name
        self.reduction = reduction
        self.max_passes = max_passes
        self.active = True
        self.kind = np.array([KIND_CODE[e.kind] for e in chain], dtype=int)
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
        kr = (self.kind == RZ)[:, None]
        bad |= np.any(kr & (tlo > thi), axis=0)
        return tlo, thi, bad

    def _rules(self, kind, vlo, vhi):
        """The update rules of every element of the chain ``kind`` (length m) for
        the columns of ``vlo, vhi`` (m, C): targets ``(m, C)``, the rows proved
        inconsistent ``(m, C)``, and the whole product ``(θ, x, y)`` rows (m+1, C)."""
        if self.reduction:
            P, S = pose_products(kind, vlo, vhi)
            A = tuple(a[:-1] for a in P)      # before element k
            Bt = tuple(s[1:] for s in S)      # after element k
            atl, ath, axl, axh, ayl, ayh = A
            btl, bth, bxl, bxh, byl, byh = Bt
            # rotation that brings a into the frame of element k: -θ_A, or θ_B
            psil, psih = intersect_mod_2pi(-ath, -atl, btl, bth)
            ra = rotate(psil, psih, axl, axh, ayl, ayh)
            whole = P
        else:
            P, S = matrix_products(kind, vlo, vhi)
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
        kx, ky = (kind == TX)[:, None], (kind == TY)[:, None]
        tlo = np.where(kx, uxl, np.where(ky, uyl, rtl))
        thi = np.where(kx, uxh, np.where(ky, uyh, rth))
        # consistency: the other translation component of u holds 0
        bad = (kx & ~((uyl <= 0) & (uyh >= 0))) | (ky & ~((uxl <= 0) & (uxh >= 0)))
        return tlo, thi, bad, whole

    def contract(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Narrow the boxes by the update rules, to a local fixpoint.

        Parameters
        ----------
        lo, hi : ndarray, shape ``(B, n)``
            A batch of boxes of the store's variables (not changed).

        Returns
        -------
        lo, hi : ndarray, shape ``(B, n)``
            The narrowed boxes; a box proved empty has ``lo > hi`` in one variable.
        """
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
