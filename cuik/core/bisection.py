"""Bisection: which variable of a box to split, and where.

A box is split along one variable at :data:`SPLIT` of its width; both halves
share the cut, so no point of the box is lost.
"""

from __future__ import annotations

import numpy as np

from . import interval as iv

#: a bisection splits a variable at this fraction of its width (not 1/2, so that
#: symmetric problems do not put their roots on the cut)
SPLIT = 0.4551

#: a box is "wide" while some variable spans more than this fraction of its initial
#: range (contraction has learned little about it): it is then split along its
#: relatively widest variable, not by smear
WIDE = 0.75


def bisection_scores(lo, hi, jac, w0=None):
    """Which variable to split.

    While some variable is wider than :data:`WIDE` of its initial range ``w0``,
    the relatively widest one: there the interval Jacobian overestimates so much
    that it says little. Then *smear-sum-relative* where the Jacobian is finite,
    ``score_j = Σ_i |J_ij| w_j / Σ_k |J_ik| w_k`` with ``|J_ij|`` the magnitude of
    the interval derivative and ``w`` the widths (Kearfott's smear heuristic);
    else the widest variable.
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
        wide = np.max(np.where(np.isfinite(relw), relw, 0.0), axis=1) > WIDE
        scores = np.where(wide[:, None], np.where(np.isfinite(relw), relw, 1e300), scores)
    return scores


def bisect(lo, hi, jac, epsilon, free=(), w0=None):
    """Split every box in two along its best variable (:func:`bisection_scores`),
    at :data:`SPLIT` of its width; both halves share the cut, so no point is lost.
    Returns the ``2B`` children (right halves first)."""
    scores = bisection_scores(lo, hi, jac, w0)
    # a variable at resolution (``epsilon``: a float, or one per box and variable)
    # is never split while another is wider
    scores = np.where((hi - lo) > epsilon, scores, -np.inf)
    scores[:, list(free)] = -np.inf
    var = np.argmax(scores, axis=1)
    rows = np.arange(len(lo))
    a, b = lo[rows, var], hi[rows, var]
    with np.errstate(invalid="ignore", over="ignore"):
        cut = a + SPLIT * (b - a)
    cut = np.clip(np.where(np.isfinite(cut), cut, iv.midpoint(a, b)), a, b)
    left_hi = hi.copy()
    left_hi[rows, var] = cut
    right_lo = lo.copy()
    right_lo[rows, var] = cut
    return np.concatenate([right_lo, lo]), np.concatenate([hi, left_hi])
