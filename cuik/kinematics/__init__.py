"""The kinematic layer: links, loops, the kinematic graph, and planar interval kinematics.

Imports the core only; the front ends build on it::

    links       chains of elementary transforms Tx Ty Tz Rx Ry Rz, numeric and symbolic
    loops       the equations of a loop L1 · L2 · … · Ln = I
    graph       KinematicGraph: frames, links, the cycle basis; add_loops into a store
    angles      FULL_CIRCLE, wrap_angle
    se2         SE(2) interval operations: rotations, angles modulo 2π, and the prefix
                and suffix products of chains Tx Ty Rz (pose form or 3×3 matrices)
    planar_loop PlanarLoop, the paper's planar loop contractor (built on se2)

The names most used are re-exported here (``from cuik.kinematics import link``).
"""

from .angles import FULL_CIRCLE, wrap_angle
from .graph import Cycle, Edge, KinematicGraph, add_loops
from .links import (
    KINDS,
    PLANAR_KINDS,
    Elementary,
    Link,
    chain_matrix,
    chain_transform,
    elementary_matrix,
    elementary_numeric,
    inverse,
    is_planar,
    link,
    planar_closure,
)
from .loops import loop_equations, split_loop
from .planar_loop import PlanarLoop

__all__ = [
    "FULL_CIRCLE", "wrap_angle",
    "Cycle", "Edge", "KinematicGraph", "add_loops",
    "KINDS", "PLANAR_KINDS", "Elementary", "Link", "chain_matrix", "chain_transform",
    "elementary_matrix", "elementary_numeric", "inverse", "is_planar", "link", "planar_closure",
    "loop_equations", "split_loop",
    "PlanarLoop",
]
