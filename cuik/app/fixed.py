"""Fixed variables in the output: constants of the model shown where its variables are listed.

An ``equations`` model may give a variable a fixed value (``c = 2``, or ``c = [2, 2]``):
it is a constant, put into the equations before they are compiled, not an unknown
of the solver (``Model.fixed``). The output still lists it among the variables, in
its declared place, with the value ``[v, v]`` in every box, as it did when it was an
unknown of zero width: :func:`with_fixed` puts it back into a result.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from cuik.core.result import Cluster, SolveResult


def with_fixed(result: SolveResult, fixed: Sequence[tuple[int, str, float]]) -> SolveResult:
    """``result`` with the ``fixed`` variables ``(position, name, value)`` in its variables
    and in every box (its solutions, their members, the unfinished boxes and, where the
    result has them, the manifold, boundary and unknown boxes).

    Examples
    --------
    >>> from cuik.core.result import Status
    >>> r = SolveResult(Status.SOLVED, ["x"], [Cluster(np.array([1.0]), np.array([1.5]), 1, True)], [],
    ...                 {}, True, 1e-8)
    >>> s = with_fixed(r, [(0, "c", 2.0)])
    >>> s.variables, s.solutions[0].lo.tolist(), s.solutions[0].hi.tolist()
    (['c', 'x'], [2.0, 1.0], [2.0, 1.5])
    """
    if not fixed:
        return result
    fixed = sorted(fixed)
    total = len(result.variables) + len(fixed)
    places = {p for p, _, _ in fixed}
    column = [j for j in range(total) if j not in places]  # unknown k -> its place among all
    at = [p - k for k, (p, _, _) in enumerate(fixed)]        # np.insert's indices, in the unknowns' array
    values = np.array([v for _, _, v in fixed], dtype=float)

    def box(lo, hi):
        return (np.insert(np.asarray(lo, dtype=float), at, values),
                np.insert(np.asarray(hi, dtype=float), at, values))

    def cluster(c: Cluster) -> Cluster:
        return dataclasses.replace(c, lo=box(c.lo, c.hi)[0], hi=box(c.lo, c.hi)[1],
                                   members=[box(lo, hi) for lo, hi in c.members])

    names = list(result.variables)
    for p, name, _ in fixed:
        names.insert(p, name)
    changes = {"variables": names, "solutions": [cluster(c) for c in result.solutions],
               "unfinished": [box(lo, hi) for lo, hi in result.unfinished]}
    if getattr(result, "manifold", None):  # boxes crossed by a solution manifold (cuik.core.manifold)
        changes["manifold"] = [dataclasses.replace(b, lo=box(b.lo, b.hi)[0], hi=box(b.lo, b.hi)[1],
                                                   parameters=tuple(column[j] for j in b.parameters))
                               for b in result.manifold]
    for name in ("boundary", "unknown"):  # (lo, hi, cluster) triples
        if getattr(result, name, None):
            changes[name] = [(*box(lo, hi), *rest) for lo, hi, *rest in getattr(result, name)]
    return dataclasses.replace(result, **changes)
