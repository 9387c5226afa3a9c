"""The search loop, naive and readable: the reference the compiled engine is held to.

The package has one search loop, compiled (``src/engine/search.hpp``, driven by
:class:`cuik.core.solver._Run`). This is the numpy loop it replaced, kept as a test
reference (as stumpy keeps ``tests/naive.py``): batches of boxes, each contracted by the
propagator to a fixpoint, CID shaving rounds, interval Newton steps while they help,
the ε-inflated Newton test of tight boxes, and the LP relaxations where asked; empty
boxes dropped, certified or small boxes kept, the others bisected
(:func:`smear_scores`, cut by :func:`cuik.core.bisection.bisect`). HC4, the propagation, the shaving, Newton and the
ε-inflation are the numpy references of ``tests/helpers/reference_engine.py`` (on the
numpy interval arithmetic of ``tests/helpers/reference_interval.py``), so the comparison
is with an independent implementation. (The X-Taylor LP, a Python contractor of the
package, is the package's.)

It returns the raw solution boxes (no polish, no clusters): tests group them with
:func:`cuik.core.clusters.group_boxes` and compare with :func:`cuik.solve`'s clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cuik.core.bisection import WIDE, WIDE_UNSHAVED, bisect
from cuik.core.clusters import group_boxes
from cuik.core.newton import HansenSengupta, Krawczyk
from cuik.core.propagate import Propagator
from cuik.core.solver import _resolution
from cuik.core.xtaylor import XTaylor
from tests.helpers import reference_engine as ref

NEWTON_STEPS = 8
SHAVE_GAIN = 0.1


@dataclass
class ReferenceResult:
    """The reference loop's raw solution boxes and whether it processed every box."""

    sol_lo: np.ndarray
    sol_hi: np.ndarray
    certified: np.ndarray
    complete: bool
    boxes: int

    def groups(self):
        """The solution boxes grouped as the solver groups them (touching boxes together)."""
        return group_boxes(list(self.sol_lo), list(self.sol_hi), [])

    def holds(self, point, tol: float = 0.0) -> bool:
        """Does some solution box hold ``point`` (within ``tol``)?"""
        p = np.asarray(point, dtype=float)
        return bool(np.any(np.all(self.sol_lo - tol <= p, axis=1) & np.all(p <= self.sol_hi + tol, axis=1)))


def reference_solve(store, *, epsilon: float = 1e-8, slices: int = 16, rounds: int = 2, newton: str = "gauss-seidel",
                    lp: bool = False, max_boxes: int = 5000, batch: int = 64) -> ReferenceResult:
    """Branch-and-prune on ``store``, every step on the numpy references.

    Parameters
    ----------
    store : ConstraintStore
        A square system or not (without Newton when it is not square).
    epsilon : float
        Boxes narrower than this in every constrained column are solutions.
    slices, rounds : int
        CID shaving: slices per variable and rounds at most (0 slices: off).
    newton : {"gauss-seidel", "krawczyk"}
    lp : bool
        The X-Taylor relaxation after Newton, on uncertified boxes.
    max_boxes : int
        Stop after this many boxes (``complete`` False, the rest not reported).
    batch : int
        Boxes contracted together.
    """
    n = len(store.variables)
    prop = ref.Propagator(Propagator.from_store(store, grouped=n <= 12))
    budget = 10 * max(len(prop.contractors), 1)
    shaving = ref.CIDShaving(prop, slices, max_steps=budget) if slices else None
    op = HansenSengupta if newton == "gauss-seidel" else Krawczyk
    N = op([e.expr for e in store.primary_equations()], store.symbols) if store.is_square() else None
    xtaylor = XTaylor(N) if lp and N is not None else None
    N = ref.Newton(N) if N is not None else None
    read = sorted({v for c in prop.contractors for v in np.asarray(c.variables).tolist()})
    cols = np.array(read, dtype=int)
    free = [j for j in range(n) if j not in set(read)]
    lo0, hi0 = store.initial_box()
    w0 = hi0 - lo0
    wide = WIDE if slices else WIDE_UNSHAVED
    stack_lo, stack_hi = [lo0], [hi0]
    sol_lo, sol_hi, sol_cert = [], [], []
    processed = 0
    while stack_lo and processed < max_boxes:
        take = min(batch, len(stack_lo), max_boxes - processed)
        lo = np.array(stack_lo[-take:])
        hi = np.array(stack_hi[-take:])
        del stack_lo[-take:], stack_hi[-take:]
        processed += take
        lo, hi, certified, jac = _contract(prop, budget, shaving, rounds, N, xtaylor, epsilon, lo, hi)
        alive = ~np.any(lo > hi, axis=1) & ~np.any(np.isnan(lo) | np.isnan(hi), axis=1)
        lo, hi, certified = lo[alive], hi[alive], certified[alive]
        if jac is not None:
            jac = (jac[0][alive], jac[1][alive])
        if not len(lo):
            continue
        small = np.all((hi - lo)[:, cols] <= _resolution(lo[:, cols], hi[:, cols], epsilon), axis=1)
        done = small | certified
        sol_lo.extend(lo[done])
        sol_hi.extend(hi[done])
        sol_cert.extend(certified[done])
        rest = ~done
        if rest.any():
            scores = smear_scores(lo[rest], hi[rest], None if jac is None else (jac[0][rest], jac[1][rest]),
                                  w0, wide)
            clo, chi = bisect(lo[rest], hi[rest], _resolution(lo[rest], hi[rest], epsilon), free, w0, scores)
            stack_lo.extend(clo)
            stack_hi.extend(chi)
    shape = (0, n)
    return ReferenceResult(np.array(sol_lo).reshape(shape if not sol_lo else (-1, n)),
                           np.array(sol_hi).reshape(shape if not sol_hi else (-1, n)),
                           np.array(sol_cert, dtype=bool), not stack_lo, processed)


def smear_scores(lo, hi, jac, w0=None, wide=WIDE):
    """Which variable of each box to split: the search's rule (``src/engine/search.hpp``).

    While some variable is wider than ``wide`` of its initial range ``w0`` (never, by
    default: :data:`~cuik.core.bisection.WIDE`), the relatively widest one. Else
    *smear-sum-relative* where the Jacobian ``jac = (jl, jh)``, arrays ``(B, m, n)``, is
    finite, ``score_j = Σ_i |J_ij| w_j / Σ_k |J_ik| w_k`` with ``|J_ij|`` the magnitude
    of the interval derivative and ``w`` the widths (Kearfott's smear heuristic); else
    the widest variable.
    """
    w = hi - lo
    scores = np.where(np.isfinite(w), w, 1e300)
    if jac is not None:
        jl, jh = jac
        mag = np.maximum(np.abs(jl), np.abs(jh))
        with np.errstate(all="ignore"):
            smear = mag * w[:, None, :]
            rel = smear / smear.sum(axis=2, keepdims=True)
            s = np.nansum(rel, axis=1)
        good = np.isfinite(s).all(axis=1) & (s.sum(axis=1) > 0) & np.isfinite(w).all(axis=1)
        # never split a variable already below the resolution when others are not
        s = np.where(w > 0, s, -1.0)
        scores = np.where(good[:, None], s, scores)
    if w0 is not None:
        with np.errstate(all="ignore"):
            relw = w / np.where(np.isfinite(w0) & (w0 > 0), w0, 1.0)
        is_wide = np.max(np.where(np.isfinite(relw), relw, 0.0), axis=1) > wide
        scores = np.where(is_wide[:, None], np.where(np.isfinite(relw), relw, 1e300), scores)
    return scores


def _contract(prop, budget, shaving, rounds, newton, xtaylor, eps, lo, hi):
    """Propagate to a fixpoint, shave while a round helps, then interval Newton while it helps."""
    B = lo.shape[0]
    lo, hi = prop.run(lo, hi, max_steps=budget)
    for _ in range(rounds if shaving is not None else 0):
        alive = ~np.any(lo > hi, axis=1)
        if not alive.any():
            break
        before = hi[alive] - lo[alive]
        lo[alive], hi[alive] = shaving.contract(lo[alive], hi[alive])
        with np.errstate(invalid="ignore"):
            moved = np.any((hi[alive] - lo[alive]) < (1 - SHAVE_GAIN) * before)
        if not moved:
            break
    certified = np.zeros(B, dtype=bool)
    if newton is None:
        return lo, hi, certified, None
    jac = None
    for step in range(NEWTON_STEPS):
        alive = ~np.any(lo > hi, axis=1)
        if not alive.any():
            break
        idx = np.nonzero(alive)[0]
        w_before = hi[idx] - lo[idx]
        nlo, nhi, cert, j = newton.contract(lo[idx], hi[idx])
        if jac is None:
            jac = (np.zeros((B, newton.n, newton.n)), np.zeros((B, newton.n, newton.n)))
        jac[0][idx], jac[1][idx] = j
        lo[idx], hi[idx] = nlo, nhi
        certified[idx] |= cert
        w_after = nhi - nlo
        # on while a step halves a width of a box not at epsilon, or narrows a certified box
        gain = np.any(w_after < 0.5 * w_before, axis=1)
        shrunk = np.any(w_after < 0.9 * w_before, axis=1)
        active = (gain & ~np.all(w_after <= eps, axis=1)) | (certified[idx] & shrunk)
        if not active.any():
            break
        if step == 0:
            lo, hi = prop.run(lo, hi, max_steps=budget)
    ref.certify_tight(newton, lo, hi, certified)
    if xtaylor is not None:
        todo = np.nonzero(~certified & ~np.any(lo > hi, axis=1) & ~np.all(hi - lo <= eps, axis=1))[0]
        if len(todo):
            lo[todo], hi[todo] = xtaylor.contract(lo[todo], hi[todo])
            lo[todo], hi[todo] = prop.run(lo[todo], hi[todo], max_steps=budget)
    return lo, hi, certified, jac
