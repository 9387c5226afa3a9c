"""The engine's algorithms in naive numpy: the reference the compiled engine is held to.

The package runs every algorithm of the search once, compiled (``src/engine/``, bound as
``cuik.core._engine`` and wrapped by :mod:`cuik.core.kernel`). These are the numpy
versions it replaced, kept for the tests only (as stumpy keeps ``tests/naive.py``):
readable, one array operation per instruction and per batch, on the numpy interval
arithmetic of :mod:`tests.helpers.reference_interval`, so that a comparison with the
engine is a comparison with an independent implementation.

=====================================  ==========================================
reference                              compiled twin
=====================================  ==========================================
:func:`forward`                        :func:`cuik.core.kernel.forward` (:meth:`Tape.forward`)
:func:`backward`                       :func:`cuik.core.kernel.backward`
:func:`hc4`, :class:`HC4`              :func:`cuik.core.kernel.contract` (:class:`HC4Contractor`)
:func:`Propagator`                     :func:`cuik.core.kernel.propagate` (the package's Python loop)
:func:`CIDShaving`                     :func:`cuik.core.kernel.shave` (the package's Python slicing)
:class:`Newton`                        :func:`cuik.core.kernel.newton` (:class:`Krawczyk`, :class:`HansenSengupta`)
:func:`certify_tight`                  the search's ε-inflation of tight boxes (``src/engine/search.hpp``)
``tests/helpers/reference_search.py``  :func:`cuik.core.kernel.search`
``tests/helpers/se2_reference.py``     the SE(2) path products and suffix scan
=====================================  ==========================================

Structure parallel to the package: a tape (:class:`cuik.core.tape.Tape`) supplies the
instructions, a package contractor its tape and targets; nothing here calls the engine.
The fixpoint and CID's slicing are the package's own Python loops (which compose the
contractors that live in Python), run over the reference HC4: they exist once.
"""

from __future__ import annotations

import numpy as np

from cuik.core.cid import CIDShaving as PackageCIDShaving
from cuik.core.hc4 import HC4Contractor
from cuik.core.kernel import PARTIAL
from cuik.core.newton import MAX_CONDITION, HansenSengupta
from cuik.core.propagate import Propagator as PackagePropagator
from cuik.core.tape import BINARY
from tests.helpers import reference_interval as iv

_FORWARD2 = {"add": iv.add, "sub": iv.sub, "mul": iv.mul, "div": iv.div}
_FORWARD1 = {"neg": iv.neg, "sqr": iv.sqr, "sqrt": iv.sqrt, "exp": iv.exp, "log": iv.log,
             "sin": iv.sin, "cos": iv.cos, "tan": iv.tan, "abs": iv.abs_}
_BACKWARD2 = {"add": iv.bwd_add, "sub": iv.bwd_sub, "mul": iv.bwd_mul, "div": iv.bwd_div}
_BACKWARD1 = {"neg": iv.bwd_neg, "sqr": iv.bwd_sqr, "sqrt": iv.bwd_sqrt, "exp": iv.bwd_exp,
              "log": iv.bwd_log, "sin": iv.bwd_sin, "cos": iv.bwd_cos, "tan": iv.bwd_tan,
              "abs": iv.bwd_abs}


# -- the tape: forward evaluation and HC4-revise --------------------------------------------

def forward(tape, lo, hi):
    """Evaluate every slot of ``tape`` on a batch of boxes ``(B, n)``.

    For each instruction ``s_out = op(s_x[, s_y])`` in order, ``[s_out] = op([s_x], [s_y])``
    in interval arithmetic (outward rounded); slot ``i < n`` is column ``i`` of the boxes.

    Returns
    -------
    L, H : lists indexed by slot
        Arrays ``(B,)`` (or floats, for constants); None for the variables not read.
    empty : bool array (B,) or None
        True where some partial operation (``sqrt log div pow``) had an empty result;
        None when the tape has none.
    """
    L: list = [None] * tape._nslots
    H: list = [None] * tape._nslots
    for i in tape.used_vars:
        L[i], H[i] = lo[:, i], hi[:, i]
    empty = None
    for ins in tape.instructions:
        op, a = ins.op, ins.args
        if op == "const":
            L[ins.out], H[ins.out] = ins.const
            continue
        if op in BINARY:
            r = _FORWARD2[op](L[a[0]], H[a[0]], L[a[1]], H[a[1]])
        elif op == "scale":
            r = iv.scale(ins.const, L[a[0]], H[a[0]])
        elif op == "pow":
            r = iv.pow_int(L[a[0]], H[a[0]], ins.const)
        else:
            r = _FORWARD1[op](L[a[0]], H[a[0]])
        L[ins.out], H[ins.out] = r
        if op in PARTIAL:
            bad = r[0] > r[1]
            empty = bad if empty is None else (empty | bad)
    return L, H, empty


def backward(tape, L, H, B: int):
    """Project every instruction of ``tape``, in reverse, onto its arguments (in place).

    For ``z = op(x, y)``: ``[x] ← [x] ∩ {x | ∃ y ∈ [y], op(x, y) ∈ [z]}``, and the same
    for ``y`` (a constant argument of a binary operation is left as it is). ``L, H`` are
    the slot lists of :func:`forward`, the outputs already intersected with their targets.

    Returns
    -------
    empty : bool array (B,)
        True where some slot became empty.
    """
    consts = {ins.out for ins in tape.instructions if ins.op == "const"}
    empty = np.zeros(B, dtype=bool)
    for ins in reversed(tape.instructions):
        op, a, o = ins.op, ins.args, ins.out
        if op == "const":
            continue
        zl, zh = L[o], H[o]
        if op in BINARY:
            x, y = a
            nxl, nxh, nyl, nyh = _BACKWARD2[op](zl, zh, L[x], H[x], L[y], H[y])
            if x not in consts:
                L[x], H[x] = nxl, nxh
                np.logical_or(empty, nxl > nxh, out=empty)
            if y not in consts:
                L[y], H[y] = iv.intersect(L[y], H[y], nyl, nyh) if x == y else (nyl, nyh)
                np.logical_or(empty, L[y] > H[y], out=empty)
            continue
        (x,) = a
        if op == "scale":
            r = iv.bwd_scale(ins.const, zl, zh, L[x], H[x])
        elif op == "pow":
            r = iv.bwd_pow_int(zl, zh, L[x], H[x], ins.const)
        else:
            r = _BACKWARD1[op](zl, zh, L[x], H[x])
        L[x], H[x] = r
        np.logical_or(empty, r[0] > r[1], out=empty)
    return empty


def hc4(tape, targets, lo, hi):
    """HC4 on a batch of boxes ``(B, n)``, in place: forward, each root ``∩`` its target,
    backward, ``x ← x ∩ [x]_tape``.

    ``targets`` holds one ``(lo, hi)`` per output: ``(0, 0)`` for an equation,
    ``(-inf, 0)`` for an inequality. Boxes proved empty get ``[+inf, -inf]`` on the
    variables the tape reads. Returns ``lo, hi``.
    """
    B = lo.shape[0]
    L, H, fwd_empty = forward(tape, lo, hi)
    empty = np.zeros(B, dtype=bool)
    if fwd_empty is not None:
        empty |= fwd_empty
    for root, (tlo, thi) in zip(tape.outputs, targets):
        rl, rh = iv.intersect(L[root], H[root], tlo, thi)
        np.logical_or(empty, rl > rh, out=empty)
        if root < tape.nvars:  # the equation is a bare variable: x = 0
            L[root], H[root] = np.maximum(L[root], rl), np.minimum(H[root], rh)
        else:
            L[root], H[root] = np.broadcast_to(rl, (B,)), np.broadcast_to(rh, (B,))
    empty |= backward(tape, L, H, B)
    for v in tape.used_vars:
        lo[:, v] = np.maximum(lo[:, v], L[v])
        hi[:, v] = np.minimum(hi[:, v], H[v])
    if empty.any():
        cols = np.array(tape.used_vars, dtype=int)
        lo[np.ix_(empty, cols)] = np.inf
        hi[np.ix_(empty, cols)] = -np.inf
    return lo, hi


class HC4:
    """The reference twin of a package :class:`~cuik.core.hc4.HC4Contractor` (its tape
    and targets, contracted by :func:`hc4`)."""

    def __init__(self, contractor: HC4Contractor):
        self.of = contractor
        self.variables = contractor.variables
        self.name = contractor.name

    def contract(self, lo, hi):
        return hc4(self.of.tape, self.of.targets, lo, hi)


# -- propagation to a fixpoint (AC3 agenda) and CID shaving -------------------------------------

def Propagator(prop) -> PackagePropagator:
    """The fixpoint of the reference contractors: the package's Python agenda loop
    (:meth:`cuik.core.propagate.Propagator.run`, the loop it runs when some contractor
    lives in Python) over the reference twins of ``prop``'s contractors.

    A contractor that narrows a variable by more than ``ratio`` of its width (in some
    box still alive) puts every contractor reading that variable back on the agenda.
    The reference contractors have no tape the engine could fuse, so the loop, not
    :func:`cuik.core.kernel.propagate`, runs them: comparing the two holds the compiled
    fixpoint to the Python loop, and the Python loop to it.

    Parameters
    ----------
    prop : cuik.core.propagate.Propagator
        The package's propagator: its HC4 contractors become :class:`HC4`, the others
        (the contradiction of a false constant equation) are kept.
    """
    twins = [HC4(c) if isinstance(c, HC4Contractor) else c for c in prop.contractors]
    ref = PackagePropagator(twins, ratio=prop.ratio, max_steps=prop.max_steps)
    assert ref.fused(1 + max(ref.readers, default=0)) is None, "the reference must not run compiled"
    return ref


def CIDShaving(propagator, slices: int, max_steps: int | None = None) -> PackageCIDShaving:
    """CID shaving over a reference :func:`Propagator`, all slices in one batch::

        X ← ∩_j hull_k propagate(X with x_j ∈ slice_k)

    Each variable ``j`` is cut into ``slices`` equal slices, every slice propagated;
    the hull of the surviving slices, intersected over the variables, replaces the box
    (Trombettoni & Chabert 2007). This is the package's slicing in Python
    (:class:`cuik.core.cid.CIDShaving`, for propagators with Python contractors) over
    the reference propagation. The compiled :func:`cuik.core.kernel.shave` shaves one
    box at a time, each column on the box the previous one left (tighter): the
    comparisons check that both keep every solution.
    """
    return PackageCIDShaving(propagator, slices, max_steps=max_steps)


# -- interval Newton: Krawczyk and Hansen-Sengupta ------------------------------------------------

def _point_times_interval(C, xlo, xhi):
    """Element-wise ``c · [x]`` for float arrays ``c`` (exact), rounded outward."""
    with np.errstate(invalid="ignore"):
        a, b = C * xlo, C * xhi
    a = np.where(np.isnan(a), 0.0, a)
    b = np.where(np.isnan(b), 0.0, b)
    return iv.down(np.minimum(a, b)), iv.up(np.maximum(a, b))


def _sum_last(lo, hi):
    """``Σ_k [x_k]`` over the last axis, one outward rounding per term."""
    slo, shi = lo[..., 0], hi[..., 0]
    for k in range(1, lo.shape[-1]):
        slo, shi = iv.add(slo, shi, lo[..., k], hi[..., k])
    return slo, shi


def _preconditioned(C, fl, fh, jl, jh):
    """``C·F(m)`` (B, n) and ``C·J(X)`` (B, n, n) for float matrices ``C``, rigorously."""
    cf = _sum_last(*_point_times_interval(C, fl[:, None, :], fh[:, None, :]))
    plo, phi = _point_times_interval(C[:, :, :, None], jl[:, None, :, :], jh[:, None, :, :])
    cj = _sum_last(np.moveaxis(plo, 2, 3), np.moveaxis(phi, 2, 3))  # sum over the middle index
    return cf, cj


class Newton:
    """One interval Newton step, the reference twin of a package
    :class:`~cuik.core.newton.Krawczyk` or :class:`~cuik.core.newton.HansenSengupta`
    (its tapes of ``F`` and ``J``, evaluated by :func:`forward`).

    With ``m = mid X``, ``C ≈ mid(J(X))⁻¹`` (boxes where ``J(X)``, ``F(m)`` are finite
    and ``cond(mid J) < MAX_CONDITION`` only):

    * Krawczyk: ``K(X) = m - C·F(m) + (I - C·J(X))·(X - m)``, ``X ← X ∩ K(X)``,
      certified when ``K(X) ⊂ int X``;
    * Hansen-Sengupta: ``A = C·J(X)``, ``b = -C·F(m)``, ``y = X - m``, for ``i = 1 … n``
      ``y_i ← y_i ∩ (b_i - Σ_{j≠i} A_ij y_j) / A_ii`` (relational division), certified
      when every quotient lies in the interior of the old ``y_i`` and ``0 ∉ A_ii``.
    """

    def __init__(self, newton):
        self.of = newton
        self.n = newton.n
        self.gauss_seidel = isinstance(newton, HansenSengupta)

    def _jacobian(self, lo, hi):
        N = self.of
        B = lo.shape[0]
        jl, jh = np.zeros((B, N.m, N.n)), np.zeros((B, N.m, N.n))
        if len(N.rows):
            L, H, _ = forward(N.j_tape, lo, hi)
            for k, o in enumerate(N.j_tape.outputs):
                jl[:, N.rows[k], N.cols[k]], jh[:, N.rows[k], N.cols[k]] = L[o], H[o]
        return jl, jh

    def _values(self, lo, hi):
        N = self.of
        L, H, _ = forward(N.f_tape, lo, hi)
        B = lo.shape[0]
        fl, fh = np.empty((B, N.m)), np.empty((B, N.m))
        for k, o in enumerate(N.f_tape.outputs):
            fl[:, k], fh[:, k] = L[o], H[o]
        return fl, fh

    def contract(self, lo, hi):
        """``(lo, hi, certified, (jl, jh))`` as :meth:`cuik.core.newton.Krawczyk.contract`."""
        B = lo.shape[0]
        jl, jh = self._jacobian(lo, hi)
        certified = np.zeros(B, dtype=bool)
        m = iv.midpoint(lo, hi)
        fl, fh = self._values(m, m)
        finite = (np.isfinite(jl).all(axis=(1, 2)) & np.isfinite(jh).all(axis=(1, 2))
                  & np.isfinite(fl).all(axis=1) & np.isfinite(fh).all(axis=1)
                  & np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1))
        idx = np.nonzero(finite)[0]
        if len(idx):
            Jm = 0.5 * (jl[idx] + jh[idx])
            with np.errstate(all="ignore"):
                conds = np.linalg.cond(Jm)
            ok = np.isfinite(conds) & (conds < MAX_CONDITION)
            idx = idx[ok]
        if not len(idx):
            return lo, hi, certified, (jl, jh)
        C = np.linalg.inv(0.5 * (jl[idx] + jh[idx]))
        step = self._gauss_seidel if self.gauss_seidel else self._krawczyk
        nlo, nhi, cert = step(lo[idx], hi[idx], C, m[idx], fl[idx], fh[idx], jl[idx], jh[idx])
        empty = np.any(~(nlo <= nhi), axis=1)
        nlo[empty], nhi[empty] = np.inf, -np.inf
        lo, hi = lo.copy(), hi.copy()
        lo[idx], hi[idx] = nlo, nhi
        certified[idx] = cert & ~empty
        return lo, hi, certified, (jl, jh)

    def _krawczyk(self, X_lo, X_hi, C, mm, fl, fh, jl, jh):
        n = self.n
        (cflo, cfhi), (cjlo, cjhi) = _preconditioned(C, fl, fh, jl, jh)
        eye = np.eye(n)[None]
        rlo, rhi = iv.sub(eye, eye, cjlo, cjhi)          # I - C·J(X)
        dlo, dhi = iv.sub(X_lo, X_hi, mm, mm)            # X - m
        qlo, qhi = iv.mul(rlo, rhi, dlo[:, None, :], dhi[:, None, :])
        slo, shi = _sum_last(qlo, qhi)                  # (I - CJ)(X - m)
        klo, khi = iv.sub(mm, mm, cflo, cfhi)            # m - C·F(m)
        klo, khi = iv.add(klo, khi, slo, shi)
        ok = np.isfinite(klo).all(axis=1) & np.isfinite(khi).all(axis=1)
        cert = ok & np.all((X_lo < klo) & (khi < X_hi), axis=1)
        nlo, nhi = iv.intersect(X_lo, X_hi, klo, khi)
        return np.where(ok[:, None], nlo, X_lo), np.where(ok[:, None], nhi, X_hi), cert

    def _gauss_seidel(self, X_lo, X_hi, C, mm, fl, fh, jl, jh):
        n = self.n
        (cflo, cfhi), (alo, ahi) = _preconditioned(C, fl, fh, jl, jh)   # A = C·J(X)
        blo, bhi = -cfhi, -cflo                                   # b = -C·F(m)
        ylo, yhi = iv.sub(X_lo, X_hi, mm, mm)                     # y = X - m
        inside = np.ones(len(X_lo), dtype=bool)
        for i in range(n):
            slo, shi = blo[:, i], bhi[:, i]
            for j in range(n):
                if j != i:
                    tlo, thi = iv.mul(alo[:, i, j], ahi[:, i, j], ylo[:, j], yhi[:, j])
                    slo, shi = iv.sub(slo, shi, tlo, thi)
            diag_lo, diag_hi = alo[:, i, i], ahi[:, i, i]
            regular = (diag_lo > 0) | (diag_hi < 0)
            qlo, qhi = iv.div(slo, shi, diag_lo, diag_hi)
            inside &= regular & (ylo[:, i] < qlo) & (qhi < yhi[:, i])
            nlo, nhi, _, _ = iv.bwd_mul(slo, shi, ylo[:, i], yhi[:, i], diag_lo, diag_hi)
            ylo[:, i], yhi[:, i] = nlo, nhi
        nlo, nhi = iv.add(ylo, yhi, mm, mm)
        nlo, nhi = iv.intersect(X_lo, X_hi, nlo, nhi)
        return nlo, nhi, inside


# -- the ε-inflation of tight boxes ----------------------------------------------------------

#: a box Newton did not certify is "tight" when every width is at most TIGHT·(1 + |x|);
#: the ε-inflations (δ, η) then tried on it, in order (the compiled loop's
#: ``kernel_ops.TIGHT`` and ``INFLATIONS`` are the same: ``tests/core/test_kernel.py``)
TIGHT = 1e-6
INFLATIONS = ((0.1, 1e-12), (1.0, 1e-10))


def certify_tight(newton, lo, hi, certified):
    """ε-inflation (Rump) on the tight boxes Newton did not certify, in place.

    A box shaved or narrowed down to the rounding level cannot show
    ``K(X) ⊂ int X``. On an inflated ``X' = m + (1 + δ)(X - m) ± η(1 + |m|) ⊇ X``,
    if Newton proves that ``X'`` holds exactly one zero, that zero lies in
    ``X' ∩ K(X')``, which replaces ``X``: every zero of ``X`` is in ``X'``, so none is
    lost. ``lo, hi`` (B, n) and ``certified`` (B,) are updated in place.

    Examples
    --------
    √2 in a box two ulps wide: too thin for Newton's test, but its inflation passes.

    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> newton = Newton(HansenSengupta([x ** 2 - 2], [x]))
    >>> r = 2 ** 0.5
    >>> lo, hi = np.array([[np.nextafter(r, 0)]]), np.array([[np.nextafter(r, 2)]])
    >>> bool(newton.contract(lo.copy(), hi.copy())[2][0])
    False
    >>> certified = np.array([False])
    >>> certify_tight(newton, lo, hi, certified)
    >>> bool(certified[0]), bool(lo[0, 0] < r < hi[0, 0]), float(hi[0, 0] - lo[0, 0]) < 1e-12
    (True, True, True)
    """
    with np.errstate(invalid="ignore"):
        scale = 1.0 + np.maximum(np.abs(lo), np.abs(hi))
        todo = ~certified & ~np.any(lo > hi, axis=1) & np.all(hi - lo <= TIGHT * scale, axis=1)
    for delta, eta in INFLATIONS:
        idx = np.nonzero(todo)[0]
        if not len(idx):
            return
        blo, bhi = lo[idx], hi[idx]
        m = iv.midpoint(blo, bhi)
        r = 0.5 * (bhi - blo) * (1.0 + delta) + eta * (1.0 + np.abs(m))
        xlo, xhi = iv.down(np.minimum(blo, m - r)), iv.up(np.maximum(bhi, m + r))
        klo, khi, cert, _ = newton.contract(xlo, xhi)
        ok = idx[cert]
        lo[ok], hi[ok] = klo[cert], khi[cert]
        certified[ok] = True
        todo[ok] = False


# -- the engine's constants ---------------------------------------------------------------------

def constant_mismatches() -> list[str]:
    """The constants of the compiled engine (``kernel_ops.CONSTANTS``, literals of its C++
    source) that disagree with the reference's margins: ``KERNEL_ULPS = 2·TRANS_ULPS + 1``,
    ``REL_ROOT = 2·_REL_ROOT`` (the engine's transcendental margins are wider, so that its
    enclosures contain numpy's), the others equal. Empty: all agree."""
    from cuik.core import kernel_ops as ko

    c = ko.CONSTANTS
    pairs = {
        "TRANS_ULPS": (c.get("TRANS_ULPS"), iv.TRANS_ULPS),
        "KERNEL_ULPS": (c.get("KERNEL_ULPS"), 2 * iv.TRANS_ULPS + 1),
        "REL_K": (c.get("REL_K"), (2 * iv.TRANS_ULPS + 2) * 2.0 ** -52),
        "TINY_K": (c.get("TINY_K"), (2 * iv.TRANS_ULPS + 1) * 2.0 ** -1074),
        "TRIG_ABS": (c.get("TRIG_ABS"), iv.TRIG_ABS),
        "REL_ROOT": (c.get("REL_ROOT"), 2 * iv._REL_ROOT),
        "REL_PERIOD": (c.get("REL_PERIOD"), iv._REL_PERIOD),
        "ABS_PERIOD": (c.get("ABS_PERIOD"), iv._ABS_PERIOD),
        "PI": (c.get("PI"), iv.PI),
        "TWO_PI": (c.get("TWO_PI"), iv.TWO_PI),
        "HALF_PI": (c.get("HALF_PI"), iv.HALF_PI),
        "FOUR_PI": (c.get("FOUR_PI"), iv._FOUR_PI),
        "INV_PI": (c.get("INV_PI"), iv._INV_PI),
        "INV_TWO_PI": (c.get("INV_TWO_PI"), iv._INV_TWO_PI),
        "Y_RANGE": (c.get("Y_RANGE"), (iv._Y_MIN, iv._Y_MAX)),
        "MAX": (c.get("MAX"), iv.MAX),
    }
    return [name for name, (a, b) in pairs.items() if a != b]
