"""A compiled mechanism: its kinematic graph, its unknowns, and the way back to joints.

Both readers (:mod:`mechanisms.linkage`, :mod:`mechanisms.urdf`) build a
:class:`Mechanism`; it turns solution boxes back into joint values (``describe``),
evaluates the loops and the frames at a configuration (forward kinematics in
floats), and holds what the plots draw (the anchor points of every body).
:mod:`mechanisms.model` wraps it into the application's model; this module
imports neither that nor the drawings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from cuik.core.store import ConstraintStore
from cuik.kinematics import KinematicGraph, chain_transform, inverse, is_planar, wrap_angle


@dataclass
class Joint:
    """A joint's unknown: ``kind`` is ``"angle"`` (radians) or ``"length"``.

    ``slack`` marks the unknowns of a pose target's tolerance (how far the link
    may be from the target), which are no joint of the mechanism.
    """

    name: str
    kind: str
    lo: float
    hi: float
    slack: bool = False


@dataclass
class Mechanism:
    """Frames, links, unknowns and the drawing of a mechanism.

    ``anchors`` maps each body (frame) to the points, in its own frame, that a
    drawing joins (its joints); ``store`` holds one variable per unknown joint,
    in the order of :attr:`joints`.
    """

    name: str
    graph: KinematicGraph
    store: ConstraintStore
    joints: list[Joint] = field(default_factory=list)
    anchors: dict[str, list[np.ndarray]] = field(default_factory=dict)
    #: segments a drawing shows between two bodies, ``(body_a, p_a, body_b, p_b)``
    #: (a prismatic joint: from its point on one body to its point on the other)
    segments: list[tuple[str, np.ndarray, str, np.ndarray]] = field(default_factory=list)
    #: the tree forward kinematics follows (an URDF's own joints); default :attr:`graph`'s
    fk_graph: KinematicGraph | None = None

    # -- structure -------------------------------------------------------------
    @property
    def planar(self) -> bool:
        """True when every link is planar (``Tx Ty Rz`` only)."""
        return all(is_planar(e.link) for e in self.graph.edges)

    @property
    def dof(self) -> int:
        """Joint unknowns (not the slacks of a tolerance) minus primary equations: 0 for a
        mechanism with isolated assembly modes, negative for an over-determined one."""
        return sum(not j.slack for j in self.joints) - len(self.store.primary_equations())

    def advice(self, options) -> str | None:
        """A one-line warning when ``options.epsilon`` is below a pose target's tolerance.

        A tolerance adds slack unknowns over ``[-t, t]``; while ``2t < ε`` they are
        never bisected. Below that, bisection covers every configuration within the
        tolerance, a region of full dimension in the slacks, box by box: a run that
        may not end, and many clusters for what is one pose (an over-determined SO-101
        target at ε = 1e-12: 16 clusters and 4,652 unfinished boxes after 60 s, against
        one cluster in 2.5 s at the default).

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> from cuik.core.store import ConstraintStore
        >>> from cuik.kinematics import KinematicGraph
        >>> slack = Joint("tool.dx", "length", -1e-10, 1e-10, slack=True)
        >>> m = Mechanism("arm", KinematicGraph("ground"), ConstraintStore(), [slack])
        >>> m.advice(SimpleNamespace(epsilon=1e-8, bisect=True)) is None
        True
        >>> print(m.advice(SimpleNamespace(epsilon=1e-12, bisect=True)))  # doctest: +ELLIPSIS
        epsilon 1e-12 is below the pose tolerance 1e-10 (tool.dx): ... or an epsilon of at least 2e-10
        """
        slacks = [j for j in self.joints if j.slack and j.hi > j.lo]
        if not slacks or not getattr(options, "bisect", True):
            return None
        narrowest = min(slacks, key=lambda j: j.hi - j.lo)
        width = narrowest.hi - narrowest.lo
        if options.epsilon >= width:
            return None
        return (f"epsilon {options.epsilon:g} is below the pose tolerance {width / 2:g} ({narrowest.name}): "
                f"bisection will cover every configuration within the tolerance box by box, a run that may "
                f"not end and many clusters for one pose; use the default epsilon, or an epsilon of at "
                f"least {width:g}")

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """The configuration ``x`` (one value per unknown) by joint name."""
        return {j.name: float(v) for j, v in zip(self.joints, x)}

    # -- forward kinematics ----------------------------------------------------
    def frames(self, x: Sequence[float]) -> dict[str, np.ndarray]:
        """The 4×4 pose of every frame in the root frame at configuration ``x``.

        ``T_f = Π_{steps root ⇝ f} L_e^{±1}`` along the tree of :attr:`fk_graph`
        (forward kinematics of an URDF's open chain), else the expansion tree.
        """
        values = self.values(x)
        graph = self.fk_graph or self.graph
        out = {}
        for frame in graph.depth:
            m = np.eye(4)
            for eid, forward in graph.path_from_root(frame):
                lk = graph.edges[eid].link
                m = m @ chain_transform(lk if forward else inverse(lk), values)
            out[frame] = m
        return out

    def loop_residual(self, x: Sequence[float]) -> float:
        """``max_cycles max |L1 · … · Ln - I|`` at configuration ``x`` (0 when every loop closes)."""
        values = self.values(x)
        worst = 0.0
        for cycle in self.graph.cycles:
            m = chain_transform(cycle.chain(self.graph), values)
            worst = max(worst, float(np.max(np.abs(m - np.eye(4)))))
        return worst

    def points(self, x: Sequence[float]) -> dict[str, np.ndarray]:
        """Every body's anchors in the root frame, an array of shape ``(k, 3)``."""
        frames = self.frames(x)
        out = {}
        for body, pts in self.anchors.items():
            if body in frames and pts:
                p = np.array([np.append(q, 1.0) for q in pts]).T
                out[body] = (frames[body] @ p)[:3].T
        return out

    # -- reporting -------------------------------------------------------------
    def cell(self, name: str, lo: float, hi: float) -> str | None:
        """How the result tables show the interval ``[lo, hi]`` of the unknown ``name``: an
        angle by its midpoint wrapped to ``(-π, π]`` (None for the others: as they are).

        Examples
        --------
        >>> from cuik.core.store import ConstraintStore
        >>> from cuik.kinematics import KinematicGraph
        >>> Mechanism("empty", KinematicGraph("ground"), ConstraintStore()).cell("A", 0.0, 1.0) is None
        True
        """
        from cuik.app.report import interval_text

        joint = next((j for j in self.joints if j.name == name), None)
        if joint is None or joint.kind != "angle":
            return None
        mid = lo / 2 + hi / 2
        return interval_text(lo, hi, mid=wrap_angle(mid) if np.isfinite(mid) else mid)

    def describe(self, result) -> list[str]:
        """Text lines: every solution as joint values by joint name.

        An angle is shown as the midpoint of its interval wrapped to ``(-π, π]``,
        with the half-width of the interval (both computed without overflow).
        """
        from cuik.app.report import plural

        lines = []
        if not self.joints:
            return ["no unknowns: every joint is fixed"]
        for k, cluster in enumerate(result.solutions, 1):
            flag = "certified" if cluster.certified else "not certified"
            lo, hi = np.asarray(cluster.lo, dtype=float), np.asarray(cluster.hi, dtype=float)
            mid, half = lo / 2 + hi / 2, hi / 2 - lo / 2
            parts = []
            for j, m, h in zip(self.joints, mid, half):
                v = wrap_angle(m) if j.kind == "angle" and np.isfinite(m) else m
                parts.append(f"{j.name} = {v:.9g} ± {h:.2g}")
            lines.append(f"solution {k} ({plural(cluster.boxes, 'box')}, {flag}): " + ", ".join(parts))
        if not result.solutions:
            lines.append("no solution")
        return lines

