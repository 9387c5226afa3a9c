"""The consistency margin of a closure: how far its bound could shrink before the data
contradicts it (issue 20, item 3).

After a run, a link's variables hold its **contracted** box ``C``: every
configuration of the map consistent with all the bounds has the link's
``(x, y, θ)`` in ``C`` (the contractors are sound), and ``C`` lies in the
measured box ``[v - e, v + e]``. Shrink the bound to ``s·e`` about the
measurement ``v``: once ``[v_c - s·e_c, v_c + s·e_c]`` misses ``C_c`` in some
component c, the shrunk bound is proved inconsistent with the map. That happens
for every ``s < s*``,

    s* = max_c dist(v_c, C_c) / e_c,

and the **margin** is ``1 - s*`` (:func:`margin`): 1 when ``C`` holds the
measured value itself (the data fits the measurement exactly, as far as the
contractors see), 0 when the data needs the whole bound. No propagation beyond
the run's own: ``C`` is read off the session's box. ``C`` over-approximates what
the data allows, so ``s*`` is a lower bound of the true shrink to contradiction
and the margin an upper bound: a small margin is proved, a large one may be the
contractors' slack.

A correct closure with Gaussian errors and ±3σ bounds has its true value about
1σ = e/3 from ``v`` and inside ``C``, so its margin is typically above 2/3; a
false closure that the feasible set absorbs is pushed to the edge of its bound,
so its margin is small. :func:`suspects` ranks the accepted closures by margin:
a cheap detector beside the proved contradictions (``benchmarks/bench_slam_outliers.py``
reports its precision and recall).
"""

from __future__ import annotations

import math

from .online import LinkRecord, SlamSession


def margin(session: SlamSession, rec: LinkRecord) -> float:
    """``1 - max_c dist(v_c, C_c) / e_c`` of an accepted pose link (see the module
    docstring): in ``[0, 1]``, small when the data needs nearly the whole bound.

    Examples
    --------
    >>> from slam.simulate import eight
    >>> s = SlamSession.run(eight(1, closures=True), landmarks=False)
    >>> ms = [margin(s, r) for r in s.links if r.key and r.key[0] == "closure"]
    >>> len(ms) > 0 and all(0.0 <= m <= 1.0 for m in ms)
    True
    """
    if not rec.is_pose_form:
        raise ValueError("a margin is defined for pose links (odometry, closures)")
    cols = list(rec.cols)
    lo, hi = session.lo[0, cols], session.hi[0, cols]
    worst = 0.0
    for v, e, a, b in zip(rec.value, rec.noise, lo, hi):
        if not e > 0:
            continue
        d = max(float(a) - v, v - float(b), 0.0)
        worst = max(worst, d / e)
    return max(0.0, 1.0 - worst) if math.isfinite(worst) else 0.0


def margins(session: SlamSession) -> dict[tuple, float]:
    """The margin of every accepted closure, by :func:`~slam.online.link_key`."""
    return {rec.key: margin(session, rec) for rec in session.links
            if rec.key is not None and rec.key[0] == "closure" and rec.is_pose_form}


def suspects(session: SlamSession, threshold: float = 0.2) -> set[tuple]:
    """The accepted closures whose margin is below ``threshold`` (the detector)."""
    return {k for k, m in margins(session).items() if m < threshold}
