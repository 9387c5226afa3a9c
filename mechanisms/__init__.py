"""Front ends for mechanisms: planar linkages (TOML) and URDF robots with closures.

Each reader turns a model file into a kinematic graph
(:class:`cuik.kinematics.KinematicGraph`) whose cycles become loop equations in a
:class:`cuik.core.store.ConstraintStore`:

- :mod:`mechanisms.linkage` reads ``kind = "linkage"``;
- :mod:`mechanisms.urdf` reads ``kind = "urdf"`` (with yourdfpy);
- :mod:`mechanisms.mechanism` maps solutions back to joint values;
- :mod:`mechanisms.plot` draws assembly modes and configuration curves.
"""
