"""The mechanisms front end's registration: the ``linkage`` and ``urdf`` model kinds
(entry point ``cuik.frontends: mechanisms``)."""

from __future__ import annotations

from cuik.app.registry import ModelKind, Registry


def _load_linkage(path, data):
    from .linkage import load

    return load(path, data)


def _load_urdf(path, data):
    from .urdf import load

    return load(path, data)


def register(registry: Registry) -> None:
    """Add the ``linkage`` and ``urdf`` kinds, both solvable."""
    registry.add_kind(ModelKind("linkage", _load_linkage))
    registry.add_kind(ModelKind("urdf", _load_urdf))
