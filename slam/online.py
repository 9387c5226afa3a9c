"""CuikSLAM online: the kinematic graph grown step by step, contracted as it grows.

Each step adds the new pose with its odometry link ``Tx(x) Ty(y) Rz(θ)`` (three
store variables with the measured ranges) and one link per landmark observation.
The expansion tree (:class:`cuik.kinematics.KinematicGraph`) grows breadth-first
with the robot; every link outside it closes a cycle, which becomes a
:class:`cuik.kinematics.planar_loop.PlanarLoop` in the :class:`cuik.core.store.ConstraintStore`.
Only the new cycles go on the propagation agenda, but the propagation goes on
through shared links, so information flows back to old poses and landmarks.
There is no bisection.

An observation whose cycle empties the box is inconsistent with the map (a false
data association, the paper's section V): it is withdrawn, reported, and the run
goes on with the box it had before.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from cuik.core import interval as iv
from cuik.core.propagate import Propagator
from cuik.core.store import ConstraintStore
from cuik.kinematics import KinematicGraph, link
from cuik.kinematics.planar_loop import PlanarLoop

from .scenario import Scenario, Step

REASON = "inconsistent with the map"


def pose_frame(k: int) -> str:
    """The frame of pose ``k`` (poses are named by their step number, from 1)."""
    return str(k)


def landmark_frame(name: str) -> str:
    """The frame of a landmark (prefixed, so that no name clashes with a pose)."""
    return "@" + name


@dataclass
class LinkRecord:
    """A link of the map: ``source -> target``, its three store columns (x, y, θ)."""

    source: str
    target: str
    cols: tuple[int, int, int]
    step: int
    landmark: str | None
    edge: int


@dataclass
class SlamSession:
    """An online CuikSLAM run.

    Parameters
    ----------
    name : str
        The scenario's name.
    reduction : bool
        The paper's overestimation reductions (False: plain interval arithmetic).
    use : callable, optional
        ``use(step, landmark) -> bool`` keeps an observation (default: all);
        ``None`` landmarks at all with ``landmarks=False``.
    landmarks : bool
        False: odometry only.
    odometry_noise : triple
        The scenario's default odometry half-widths.
    reparent : bool
        Hang a new pose from the shallowest frame it is linked to (Prim's
        step of the breadth-first tree), so cycles stay short when the robot
        revisits places.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> s = SlamSession.run(lobby(1))
    >>> len(s.rejected), s.steps
    (0, 8)
    """

    name: str = ""
    reduction: bool = True
    use: Callable[[int, str], bool] | None = None
    landmarks: bool = True
    reparent: bool = True
    odometry_noise: tuple = (0.25, 0.25, 0.0872664626)
    store: ConstraintStore = field(default_factory=ConstraintStore)
    graph: KinematicGraph = field(default_factory=lambda: KinematicGraph(pose_frame(1)))
    prop: Propagator = field(default_factory=Propagator)
    links: list[LinkRecord] = field(default_factory=list)
    rejected: list[dict] = field(default_factory=list)
    steps: int = 0
    cycles: int = 0
    step_seconds: list[float] = field(default_factory=list)

    def __post_init__(self):
        self.store.name = self.name
        self._lo = np.zeros((1, 64))
        self._hi = np.zeros((1, 64))
        self.n = 0

    # -- the box -------------------------------------------------------------------
    @property
    def lo(self) -> np.ndarray:
        return self._lo[:, : self.n]

    @property
    def hi(self) -> np.ndarray:
        return self._hi[:, : self.n]

    def _add_vars(self, prefix: str, value, noise) -> tuple[int, int, int]:
        cols = []
        for comp, v, e in zip(("x", "y", "t"), value, noise):
            if self.n == self._lo.shape[1]:
                self._lo = np.concatenate([self._lo, np.zeros_like(self._lo)], axis=1)
                self._hi = np.concatenate([self._hi, np.zeros_like(self._hi)], axis=1)
            lo, hi = float(v) - float(e), float(v) + float(e)
            lo, hi = float(np.nextafter(lo, -np.inf)), float(np.nextafter(hi, np.inf))
            self.store.add_variable(f"{prefix}.{comp}", lo, hi)
            self._lo[0, self.n], self._hi[0, self.n] = lo, hi
            cols.append(self.n)
            self.n += 1
        return tuple(cols)

    def _drop_vars(self, count: int = 3) -> None:
        self.store.remove_last_variables(count)
        self.n -= count

    def _add_link(self, source: str, target: str, prefix: str, value, noise, step: int,
                  landmark: str | None):
        cols = self._add_vars(prefix, value, noise)
        names = [self.store.variables[c].name for c in cols]
        chain = link(("Tx", names[0]), ("Ty", names[1]), ("Rz", names[2]))
        eid = len(self.graph.edges)
        closed = self.graph.add_link(source, target, chain, name=prefix)
        rec = LinkRecord(source, target, cols, step, landmark, eid)
        return rec, closed

    # -- steps -----------------------------------------------------------------------
    def add_step(self, step: Step, noise=None) -> None:
        """Process one time slice (see the module docstring)."""
        with iv.quiet():  # numpy's warnings off once for the step
            self._add_step(step, noise)

    def _add_step(self, step: Step, noise=None) -> None:
        t0 = time.perf_counter()
        self.steps += 1
        k = self.steps
        pose = pose_frame(k)
        if k > 1:
            if step.odometry is None:
                raise ValueError(f"step {k} has no odometry")
            rec, _ = self._add_link(pose_frame(k - 1), pose, f"odo{k}", step.odometry,
                                    step.odometry_noise or noise or self.odometry_noise, k, None)
            self.links.append(rec)
        known, new = [], []
        for o in step.observations if self.landmarks else ():
            if self.use is not None and not self.use(k, o.landmark):
                continue
            (known if landmark_frame(o.landmark) in self.graph.depth else new).append(o)
        accepted = []
        for o in known:
            rec, closed = self._add_link(pose, landmark_frame(o.landmark), f"obs{k}.{o.landmark}",
                                         o.pose, o.noise, k, o.landmark)
            if self._close(closed):
                self.links.append(rec)
                accepted.append(rec)
            else:
                self.rejected.append({"step": k, "landmark": o.landmark, "reason": REASON})
                self.graph.remove_last_link()   # the edge and the cycle it closed
                self._drop_vars()
        if self.reparent and accepted:
            best = min(accepted, key=lambda r: self.graph.depth[r.target])
            if self.graph.depth[best.target] + 1 < self.graph.depth[pose]:
                self.graph.reparent(pose, best.target, best.edge)
        for o in new:
            rec, _ = self._add_link(pose, landmark_frame(o.landmark), f"obs{k}.{o.landmark}",
                                    o.pose, o.noise, k, o.landmark)
            self.links.append(rec)
        self.step_seconds.append(time.perf_counter() - t0)

    def _close(self, closed) -> bool:
        """Add the loops of the new cycles and propagate from them; False (and the
        box as it was) when they prove the box empty."""
        lo0, hi0 = self._lo.copy(), self._hi.copy()
        col = self.store.index
        agenda, loops = [], []
        for cycle in closed:
            loop = PlanarLoop(cycle.chain(self.graph), col,
                              reduction=self.reduction, name=self.graph.edges[cycle.closing_edge].name)
            loops.append(loop)
            agenda.append(self.prop.add(loop))
            self.store.add_contractor(loop)
        lo, hi = self.prop.run(self.lo.copy(), self.hi.copy(), agenda=agenda)
        if np.any(lo > hi) or np.isnan(lo).any() or np.isnan(hi).any():
            self._lo, self._hi = lo0, hi0
            for loop in loops:
                loop.active = False
                self.store.contractors.pop()
            return False
        self._lo[:, : self.n], self._hi[:, : self.n] = lo, hi
        self.cycles += len(closed)
        return True

    # -- whole runs ---------------------------------------------------------------------
    @classmethod
    def run(cls, scenario: Scenario, steps: int | None = None, **options) -> "SlamSession":
        """Run the first ``steps`` steps (default all) of ``scenario``."""
        s = cls(name=scenario.name, odometry_noise=scenario.odometry_noise, **options)
        for st in scenario.steps[: steps or len(scenario.steps)]:
            s.add_step(st, noise=scenario.odometry_noise)
        return s

    def link_box(self, rec: LinkRecord) -> tuple[np.ndarray, np.ndarray]:
        """The contracted ``(x, y, θ)`` ranges of a link."""
        c = list(rec.cols)
        return self.lo[0, c].copy(), self.hi[0, c].copy()
