"""What a solve returns: how it ended, its clusters of solution boxes, what is left.

These are plain data: the application layer turns them into tables, JSON and exit
codes (:mod:`cuik.app.jsonio`, :mod:`cuik.app.exit_codes`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


class Status(enum.Enum):
    """How a run ended.

    The three ways a run can stop early (:attr:`TIME_LIMIT`, :attr:`BOX_LIMIT`,
    :attr:`INTERRUPTED`) all leave unfinished boxes; :attr:`stopped` tells them
    from the two conclusive ends.
    """

    SOLVED = "solved"              #: every box processed; at least one solution box
    INFEASIBLE = "infeasible"      #: every box was discarded: proved, no solution in the initial box
    TIME_LIMIT = "time_limit"      #: stopped by the timeout; unfinished boxes remain
    BOX_LIMIT = "box_limit"        #: stopped by the box budget; unfinished boxes remain
    INTERRUPTED = "interrupted"    #: stopped by Ctrl-C (KeyboardInterrupt); unfinished boxes remain

    @property
    def stopped(self) -> bool:
        """True when a limit or an interruption ended the run before its end."""
        return self in (Status.TIME_LIMIT, Status.BOX_LIMIT, Status.INTERRUPTED)


@dataclass
class Cluster:
    """Solution boxes that touch or overlap: their hull and how many they are.

    ``certified`` is true when the solver proved that the hull holds exactly one
    solution (an interval Newton test).
    """

    lo: np.ndarray
    hi: np.ndarray
    boxes: int
    certified: bool
    members: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list, repr=False)

    def contains(self, point, periodic: tuple[int, ...] = ()) -> bool:
        """True when ``point`` lies in the hull (the ``periodic`` components modulo 2π).

        Examples
        --------
        >>> import numpy as np
        >>> c = Cluster(np.array([0.0, 6.0]), np.array([1.0, 6.5]), 1, True)
        >>> c.contains([0.5, 6.2]), c.contains([0.5, 6.2 - 2 * np.pi], periodic=(1,))
        (True, True)
        """
        point = np.asarray(point, dtype=float).copy()
        for j in periodic:  # bring the angle to the turn that starts at lo
            point[j] = self.lo[j] + np.mod(point[j] - self.lo[j], 2 * np.pi)
        return bool(np.all(self.lo <= point) and np.all(point <= self.hi))


@dataclass
class SolveResult:
    """The outcome of :meth:`cuik.core.solver.Solver.solve`.

    Attributes
    ----------
    status : Status
    variables : list of str
        The unknowns, in the order of every box's components.
    solutions : list of Cluster
        Sorted by their lower corners.
    unfinished : list of (lo, hi)
        Boxes a limit left unprocessed: a solution may lie in them.
    stats : dict
        ``boxes_processed``, ``bisections``, ``empty_boxes``, ``solution_boxes``,
        ``certified_boxes``, ``seconds`` (and ``interrupted`` after Ctrl-C).
    bisect, epsilon
        The options of the run.
    manifold : list of ManifoldBox
        With fewer equations than unknowns (:mod:`cuik.core.manifold`): the boxes
        proved to be crossed by the solution manifold, each with its parameters and
        its cluster; every one is also a member of its cluster.
    boundary, unknown : list of (lo, hi, cluster)
        With fewer equations than unknowns: the solution boxes (narrower than
        epsilon) that could not be proved, on the initial box's border or not.
    """

    status: Status
    variables: list[str]
    solutions: list[Cluster]
    unfinished: list[tuple[np.ndarray, np.ndarray]]
    stats: dict
    bisect: bool
    epsilon: float
    manifold: list = field(default_factory=list)
    boundary: list = field(default_factory=list)
    unknown: list = field(default_factory=list)
