"""Helpers shared by the mechanism tests: solve a model, match solutions to references."""

from __future__ import annotations

import math

import numpy as np

from cuik import solve
from cuik.app.loading import load_model

from .paths import MODELS


def solved(relpath: str, **overrides):
    """Load ``models/<relpath>``, solve it with its own options; return ``(model, mechanism, result)``."""
    model = load_model(MODELS / relpath)
    opts = dict(model.solve_options)
    opts.update(overrides)
    return model, model.extra["mechanism"], solve(model.store, **opts)


def midpoint(cluster) -> np.ndarray:
    return (np.asarray(cluster.lo) + np.asarray(cluster.hi)) / 2


def in_cluster(cluster, point, kinds, tol=1e-7) -> bool:
    """True when ``point`` lies in the cluster's hull, angles compared modulo 2π."""
    lo, hi = np.asarray(cluster.lo), np.asarray(cluster.hi)
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    for m, h, p, kind in zip(mid, half, point, kinds):
        d = p - m
        if kind == "angle":
            d = math.remainder(d, 2 * math.pi)
        if abs(d) > h + tol:
            return False
    return True


def check_modes(mech, result, references, tol=1e-7):
    """Exactly one cluster per reference solution, each closing its loops at its midpoint."""
    kinds = [j.kind for j in mech.joints]
    assert len(result.solutions) == len(references), (len(result.solutions), len(references))
    for cluster in result.solutions:
        assert mech.loop_residual(midpoint(cluster)) < 1e-9
    for ref in references:
        hits = [c for c in result.solutions if in_cluster(c, ref, kinds, tol)]
        assert len(hits) == 1, (ref, [(c.lo, c.hi) for c in result.solutions])
