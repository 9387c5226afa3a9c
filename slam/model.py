"""A ``slam`` scenario as a model: its kinematic graph's loop equations in a store.

``cuik slam`` runs a scenario online with the paper's planar loop contractors;
this loader serves ``cuik equations SCENARIO``: it builds the same graph (every
step, in order, with the rejections of inconsistent observations) and adds the
symbolic loop equation of every cycle to the store, next to the contractors.
"""

from __future__ import annotations

from pathlib import Path

from cuik.app.models import Model
from cuik.kinematics import add_loops

from .online import SlamSession
from .scenario import parse_scenario


def load(path: Path, data: dict) -> Model:
    """Compile a ``slam`` scenario; raises ``ModelError`` on bad input."""
    path = Path(path)
    scenario = parse_scenario(data, path)
    session = SlamSession.run(scenario)
    add_loops(session.store, session.graph, session.graph.cycles)
    return Model(name=scenario.name, kind="slam", path=path, store=session.store,
                 extra={"session": session, "scenario": scenario})
