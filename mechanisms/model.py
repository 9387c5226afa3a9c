"""The glue from a :class:`~mechanisms.mechanism.Mechanism` to the application's model.

Both readers (:mod:`mechanisms.linkage`, :mod:`mechanisms.urdf`) build a
mechanism and hand it to :func:`to_model`, which wraps it into a
:class:`cuik.app.models.Model`: the mechanism's constraint store, the file's
``[solve]`` options, angles shown in ``(-π, π]``
(:meth:`~mechanisms.mechanism.Mechanism.cell`) and solutions drawn
(:func:`mechanisms.plot.plot`). This module imports both
:mod:`mechanisms.mechanism` and :mod:`mechanisms.plot`; neither imports it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cuik.app.models import Model, solve_options

from .mechanism import Mechanism
from .plot import plot


def to_model(mech: Mechanism, kind: str, path: str | Path, data: dict[str, Any]) -> Model:
    """The model of a mechanism read from a model file.

    Parameters
    ----------
    mech : Mechanism
        What a reader built from the file.
    kind : str
        The model kind (``"linkage"``, ``"urdf"``).
    path : str or Path
        The model file.
    data : dict
        The file's parsed TOML, for its ``[solve]`` table.

    Returns
    -------
    Model
        With ``plot`` in joint terms, angles shown in ``(-π, π]`` in the tables
        (``cell``), and the mechanism in ``extra["mechanism"]``; the tables name the
        unknowns by their joints already, so there is no ``describe`` (it printed
        every solution a second time).

    Examples
    --------
    >>> from cuik.core.store import ConstraintStore
    >>> from cuik.kinematics import KinematicGraph
    >>> mech = Mechanism("empty", KinematicGraph("ground"), ConstraintStore(name="empty"))
    >>> model = to_model(mech, "linkage", "empty.toml", {})
    >>> model.kind, model.path.name, model.describe, model.cell("A", 0.0, 1.0)
    ('linkage', 'empty.toml', None, None)
    """
    path = Path(path)

    def draw(result, file: str | Path) -> None:
        """Draw ``result``'s solutions of ``mech`` into ``file``."""
        plot(mech, result, file)

    return Model(name=mech.name, kind=kind, path=path, store=mech.store,
                 solve_options=solve_options(data, file=path),
                 cell=mech.cell, plot=draw, advice=mech.advice, extra={"mechanism": mech})
