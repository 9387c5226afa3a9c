"""The JSON documents of the command line (``cuik solve --json`` and friends).

The fields are the contract of ``docs/cli.md``: ``status`` is ``solved``,
``infeasible`` or ``limit``; ``stopped_by`` (``timeout``, ``max_boxes``,
``interrupt``, or null) says which limit stopped a run.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from cuik.core.result import Cluster, SolveResult, Status

#: the ``stopped_by`` field of a run that a limit or Ctrl-C ended
STOPPED_BY = {Status.TIME_LIMIT: "timeout", Status.BOX_LIMIT: "max_boxes", Status.INTERRUPTED: "interrupt"}


def box_to_lists(lo: Sequence[float], hi: Sequence[float]) -> list[list[float]]:
    """A box as ``[[lo, hi], ...]``.

    Examples
    --------
    >>> box_to_lists([0, 1], [0.5, 2])
    [[0.0, 0.5], [1.0, 2.0]]
    """
    return np.stack([np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)], axis=-1).tolist()


def status_field(status: Status) -> str:
    """``solved``, ``infeasible``, or ``limit`` for every way a run can stop early."""
    return "limit" if status.stopped else status.value


def cluster_to_json(cluster: Cluster) -> dict:
    """``{"box": [[lo, hi], ...], "boxes": k, "certified": bool}``."""
    return {"box": box_to_lists(cluster.lo, cluster.hi), "boxes": cluster.boxes,
            "certified": cluster.certified}


def manifold_to_json(result: SolveResult) -> dict:
    """The fields of a run with fewer equations than unknowns (``docs/cli.md``; empty lists otherwise).

    ``manifold``: the boxes proved to be crossed by the solution set, each with its
    parameters (for every value of them in the box, exactly one value of the other
    unknowns in the box is a solution) and the index of its cluster in ``solutions``;
    ``boundary`` and ``unknown``: the boxes narrower than epsilon that could not be
    proved, on the border of the initial box or not.
    """
    names = list(result.variables)
    return {
        "manifold": [{"box": box_to_lists(b.lo, b.hi), "parameters": [names[j] for j in b.parameters],
                      "cluster": b.cluster} for b in getattr(result, "manifold", [])],
        "boundary": [{"box": box_to_lists(lo, hi), "cluster": k} for lo, hi, k in getattr(result, "boundary", [])],
        "unknown": [{"box": box_to_lists(lo, hi), "cluster": k} for lo, hi, k in getattr(result, "unknown", [])],
    }


def result_to_json(result: SolveResult, model_name: str) -> dict:
    """The ``cuik solve --json`` document."""
    return {
        "model": model_name,
        "bisect": result.bisect,
        "epsilon": result.epsilon,
        "status": status_field(result.status),
        "stopped_by": STOPPED_BY.get(result.status),
        "variables": list(result.variables),
        "solutions": [cluster_to_json(c) for c in result.solutions],
        "unfinished": [box_to_lists(lo, hi) for lo, hi in result.unfinished],
        **manifold_to_json(result),
        "stats": dict(result.stats),
    }
