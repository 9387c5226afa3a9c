"""Front ends for mechanisms: planar linkages (TOML) and URDF robots with closures.

Each reader turns a model file into a kinematic graph
(:class:`cuik.kinematics.KinematicGraph`) whose cycles become loop equations in a
:class:`cuik.core.store.ConstraintStore`:

- :mod:`mechanisms.linkage` reads ``kind = "linkage"``;
- :mod:`mechanisms.urdf` reads ``kind = "urdf"`` (with yourdfpy);
- :mod:`mechanisms.mechanism` holds what both build, a
  :class:`~mechanisms.mechanism.Mechanism`, and maps solutions back to joint values;
- :mod:`mechanisms.plot` draws assembly modes and configuration curves;
- :mod:`mechanisms.model` wraps a mechanism into a :class:`cuik.app.models.Model`
  (its store, described and drawn in joint terms);
- :mod:`mechanisms.values` reads their numbers: lengths (bounded), angles
  (reduced modulo 2π), angle ranges and pose tolerances;
- :mod:`mechanisms.trace` follows a one-dof curve (``cuik trace``);
  :mod:`mechanisms.singular` finds its singular configurations and
  :mod:`mechanisms.parallel` a 3-RPR's, in the platform's pose (``cuik singular``);
  :mod:`mechanisms.plan` joins two configurations by a certified path or proves none
  exists (``cuik plan``); :mod:`mechanisms.animate` draws a path moving (``--animate``);
  their ``*_cli`` modules hold the commands;
- :mod:`mechanisms.frontend` registers the two kinds and the commands with the application.

Imports run one way: ``linkage``, ``urdf`` -> ``model`` -> ``plot`` ->
``mechanism``, and ``linkage``, ``urdf`` -> ``values``.
"""
