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
#: range: it is then split along its relatively widest variable, not by smear. Off
#: (infinite) by default: with :data:`NARROW` below, smear from the first box needs
#: fewer boxes (Kin1: 49 against 67 with 0.75; cyclohexane, the 3-RPR and Neveu1 the
#: same; ``benchmarks/bench_engine.py``)
WIDE = np.inf
#: ... but 3/4 when the box is not shaved: HC4 + Newton alone leaves boxes that smear
#: scores badly while they are wide (Kin1: 715 boxes with it, 30,049 without)
WIDE_UNSHAVED = 0.75

#: a variable chosen by smear whose width, relative to its initial range, is below
#: NARROW times another splittable variable's gives way to the relatively widest one:
#: smear-sum-relative weighs each equation's variables against each other only, so a
#: variable alone in its equations scores high however narrow it is, and would be
#: split down to epsilon while another stays wide (the compiled loop does the same)
NARROW = 1e-6


def bisect(lo, hi, epsilon, free=(), w0=None, scores=None):
    """Split every box in two along the variable of highest ``scores`` (default: the
    widest; given ``w0``, the relatively widest one instead where that choice is
    :data:`NARROW` times narrower, relatively), at :data:`SPLIT` of its width; both
    halves share the cut, so no point is lost. Returns the ``2B`` children (right
    halves first).

    The search's own rule, smear-sum-relative on the interval Jacobian
    (``score_j = Σ_i |J_ij| w_j / Σ_k |J_ik| w_k``), runs in the engine
    (``src/engine/search.hpp``); its readable twin, which passes its scores here, is the
    tests' reference (``tests/helpers/reference_search.py``). The package splits with
    this function where no Jacobian is known: the distributed driver's first pieces.

    Parameters
    ----------
    lo, hi : arrays (B, n)
        The boxes.
    epsilon : float or array (B, n)
        A variable at this width or less is never split while another is wider.
    free : sequence of int
        Variables never split (no equation constrains them).
    w0 : array (n,), optional
        The initial widths (for the relative widths of the :data:`NARROW` rule).
    scores : array (B, n), optional
        The choice of each box's variable (default: the widths, ``inf`` as ``1e300``).

    Examples
    --------
    The scores pick ``x``, but ``x`` is a millionth as wide as ``y``, relatively:
    ``y`` is split, at 0.4551 of its width.

    >>> lo, hi = np.array([[0.0, 0.0]]), np.array([[1e-9, 2.0]])
    >>> clo, chi = bisect(lo, hi, 1e-12, w0=np.array([1.0, 2.0]), scores=np.array([[1.5, 0.5]]))
    >>> chi[1].tolist()
    [1e-09, 0.9102]
    """
    w = hi - lo
    if scores is None:
        scores = np.where(np.isfinite(w), w, 1e300)
    # a variable at resolution (``epsilon``: a float, or one per box and variable)
    # is never split while another is wider
    scores = np.where((hi - lo) > epsilon, scores, -np.inf)
    scores[:, list(free)] = -np.inf
    var = np.argmax(scores, axis=1)
    rows = np.arange(len(lo))
    if w0 is not None:
        with np.errstate(all="ignore"):
            relw = (hi - lo) / np.where(np.isfinite(w0) & (w0 > 0), w0, 1.0)
        relw = np.where(np.isfinite(relw) & (scores > -np.inf), relw, -np.inf)
        widest = np.argmax(relw, axis=1)
        most = relw[rows, widest]
        narrow = (scores[rows, var] > -np.inf) & (most > 0) & (relw[rows, var] < NARROW * most)
        var = np.where(narrow, widest, var)
    a, b = lo[rows, var], hi[rows, var]
    with np.errstate(invalid="ignore", over="ignore"):
        cut = a + SPLIT * (b - a)
    cut = np.clip(np.where(np.isfinite(cut), cut, iv.midpoint(a, b)), a, b)
    left_hi = hi.copy()
    left_hi[rows, var] = cut
    right_lo = lo.copy()
    right_lo[rows, var] = cut
    return np.concatenate([right_lo, lo]), np.concatenate([hi, left_hi])
