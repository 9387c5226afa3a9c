"""The mechanisms front end's registration: the ``linkage`` and ``urdf`` model kinds
(entry point ``cuik.frontends: mechanisms``)."""

from __future__ import annotations

from cuik.app.registry import ModelKind, Registry


def _load_linkage(path, data):
    """:func:`mechanisms.linkage.load`, imported when a linkage is first read."""
    from .linkage import load

    return load(path, data)


def _load_urdf(path, data):
    """:func:`mechanisms.urdf.load`, imported when an URDF model is first read."""
    from .urdf import load

    return load(path, data)


def register(registry: Registry) -> None:
    """Add the ``linkage`` and ``urdf`` kinds, both solvable."""
    registry.add_kind(ModelKind("linkage", _load_linkage))
    registry.add_kind(ModelKind("urdf", _load_urdf))
