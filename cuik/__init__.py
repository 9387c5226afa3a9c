"""cuik: a Cuik-style interval branch-and-prune solver for kinematic loop equations.

The engine knows nothing of robots or maps: front ends (``mechanisms``, ``slam``)
compile their kinematic graphs into a :class:`~cuik.store.ConstraintStore`, and
:func:`cuik.solve.solve` contracts and, if asked, bisects it.
"""

__version__ = "0.1.0"
