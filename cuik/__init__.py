"""cuik: a Cuik-style interval branch-and-prune solver for kinematic loop equations.

Every solution inside the initial box lies in an output box, with a guarantee.
Two equations in two unknowns:

>>> from cuik import ConstraintStore, Solver
>>> store = ConstraintStore()
>>> x, y = store.add_variable("x", -2, 2), store.add_variable("y", -2, 2)
>>> store.add_equation("x^2 + y^2 = 1"); store.add_equation("y = x^2")
>>> result = Solver(store).solve()
>>> len(result.solutions), all(c.certified for c in result.solutions)
(2, True)

The layers, each importing only the ones above it in this list:

- :mod:`cuik.core`: intervals, expressions and tapes, the store, contractors,
  propagation, the solver;
- :mod:`cuik.kinematics`: links, loops, the kinematic graph, planar interval kinematics;
- :mod:`cuik.app`: the ``cuik`` command, model files, reports, JSON, plots;
- the front ends ``mechanisms`` and ``slam``, which register their model kinds
  and commands with the application layer.

The names below are imported on first use, so that ``import cuik`` (and
``cuik --help``) stays quick.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> the module that defines it
_API = {
    "ConstraintStore": "cuik.core.store",
    "Solver": "cuik.core.solver",
    "SolverOptions": "cuik.core.solver",
    "DistributedSolver": "cuik.core.distributed",
    "DistributedOptions": "cuik.core.distributed",
    "solve": "cuik.core.solver",
    "SolveResult": "cuik.core.result",
    "Cluster": "cuik.core.result",
    "Status": "cuik.core.result",
    "Propagator": "cuik.core.propagate",
    "CuikError": "cuik.core.errors",
    "CuikInputError": "cuik.core.errors",
    "ModelError": "cuik.core.errors",
    "ExpressionError": "cuik.core.errors",
    "KinematicGraph": "cuik.kinematics.graph",
    "add_loops": "cuik.kinematics.graph",
    "link": "cuik.kinematics.links",
    "inverse": "cuik.kinematics.links",
    "Elementary": "cuik.kinematics.links",
    "load_model": "cuik.app.loading",
}

__all__ = sorted(_API) + ["__version__"]


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value  # once
        return value
    raise AttributeError(f"module 'cuik' has no attribute {name!r}")


def __dir__():
    return __all__
