"""Tighter final enclosures: frames' poses as unknowns, shaved by CID (``cuik slam --tight``).

A scratch network, apart from the session's own box: the link variables (with
their contracted ranges), plus three variables ``(X, Y, Θ)`` for every frame
reached from pose 1, starting from the enclosures of
:func:`slam.enclosure.enclosures`. Every link ``s → t`` adds the planar loop

    Tx(X_s) Ty(Y_s) Rz(Θ_s) · L · Rz(-Θ_t) Ty(-Y_t) Tx(-X_t) = I

(pose 1 is the identity), beside the session's cycle loops, so that a frame's
box is the intersection over every path and the links are contracted by the
frames in return. Propagation alone leaves the boxes as they are (they are
already a fixpoint of the sweeps); what helps is constructive interval
disjunction on the pose variables (the engine's :class:`cuik.core.cid.CIDShaving`):
cut one variable into ``slices`` slices, propagate every slice (one batch, from
the contractors that read that variable), keep the hull of what remains. Every
true configuration lies in one slice and survives its propagation, so the hull
holds it: a contraction, not a bisection (nothing is branched on).

Cost: ``3·frames·slices`` propagations of the whole network; seconds on the
lobby, too slow for a long drive (an option for small maps).
"""

from __future__ import annotations

import time

import numpy as np

from cuik.core.cid import CIDShaving
from cuik.core.propagate import Propagator
from cuik.kinematics import Elementary
from cuik.kinematics.planar_loop import PlanarLoop

from .online import SlamSession, pose_frame

#: slices per pose variable, and CID rounds over all of them
SLICES = 4
ROUNDS = 1
#: the scratch propagator's stopping ratio (tighter than the session's)
RATIO = 0.01


def _pose_chain(frame: str, col: dict, inverse: bool = False):
    ch = [Elementary("Tx", col[frame][0]), Elementary("Ty", col[frame][1]), Elementary("Rz", col[frame][2])]
    return [e.inverse() for e in reversed(ch)] if inverse else ch


class _OutOfTime(Exception):
    """The deadline of :func:`tight_enclosures` passed inside a propagation."""


class _Timed:
    """A contractor that raises :class:`_OutOfTime` once a deadline has passed."""

    def __init__(self, contractor, deadline: float):
        self.contractor, self.deadline = contractor, deadline
        self.variables = contractor.variables

    def contract(self, lo, hi):
        if time.perf_counter() > self.deadline:
            raise _OutOfTime
        return self.contractor.contract(lo, hi)


def tight_enclosures(session: SlamSession, boxes: dict, *, slices: int = SLICES,
                     rounds: int = ROUNDS, deadline: float | None = None, with_status: bool = False):
    """The boxes of :func:`~slam.enclosure.enclosures`, narrowed by CID on the pose network.

    Parameters
    ----------
    session : SlamSession
        The run (not changed).
    boxes : dict of str to (ndarray, ndarray)
        ``{frame: (lo, hi)}`` of ``(x, y, θ)``, as :func:`~slam.enclosure.enclosures` gives.
    slices : int
        Slices per pose variable.
    rounds : int
        CID rounds over all the pose variables (each followed by a propagation).
    deadline : float, optional
        A :func:`time.perf_counter` time: past it, the boxes given are returned.
    with_status : bool
        Return ``(boxes, done)``, ``done`` False when the deadline stopped the work.

    Returns
    -------
    dict of str to (ndarray, ndarray)
        The same frames, every box a subset of the one given (the boxes given
        where the network proves nothing, which a consistent session never does).
    """
    try:
        out, done = _tight(session, boxes, slices, rounds, deadline), True
    except _OutOfTime:
        out, done = boxes, False
    return (out, done) if with_status else out


def _tight(session, boxes, slices, rounds, deadline):
    root = pose_frame(1)
    n = session.n
    frames = [f for f in boxes if f != root]
    col = {f: (n + 3 * i, n + 3 * i + 1, n + 3 * i + 2) for i, f in enumerate(frames)}
    col[root] = None
    lo = np.concatenate([session.lo[0], np.concatenate([boxes[f][0] for f in frames] or [np.zeros(0)])])[None]
    hi = np.concatenate([session.hi[0], np.concatenate([boxes[f][1] for f in frames] or [np.zeros(0)])])[None]
    loops = [c for c in session.prop.contractors if getattr(c, "active", True)]
    for rec in session.links:
        if rec.source not in col or rec.target not in col:
            continue
        L = [Elementary(k, str(c)) for k, c in zip(rec.kinds, rec.cols)]
        chain = (([] if rec.source == root else _pose_chain(rec.source, _names(col)))
                 + L + ([] if rec.target == root else _pose_chain(rec.target, _names(col), True)))
        loops.append(PlanarLoop(chain, int, name=f"pose link {rec.source}->{rec.target}"))
    if deadline is not None:
        loops = [_Timed(c, deadline) for c in loops]
    prop = Propagator(loops, ratio=RATIO)
    lo, hi = prop.run(lo.copy(), hi.copy())
    if np.any(lo > hi):      # cannot happen on a consistent session; keep the boxes
        return boxes
    # per pose variable: its slices propagated from the agenda of its readers (the
    # rest of the network is already a fixpoint), the hull of the alive slices kept
    shaving = CIDShaving(prop, slices, columns=range(n, lo.shape[1]), use_agenda=True)
    for _ in range(rounds):
        nlo, nhi = shaving.contract(lo, hi)
        if np.any(nlo > nhi):   # every slice of a variable died: cannot happen either
            return boxes
        lo, hi = prop.run(nlo, nhi)
    out = dict(boxes)
    for f in frames:
        c = list(col[f])
        out[f] = (np.maximum(boxes[f][0], lo[0, c]), np.minimum(boxes[f][1], hi[0, c]))
    return out


def _names(col: dict) -> dict:
    return {f: tuple(str(c) for c in cs) for f, cs in col.items() if cs is not None}
