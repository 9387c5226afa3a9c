"""The registry of model kinds and subcommands that front ends fill.

The application layer knows the ``equations`` kind and the commands ``solve``,
``compare`` and ``equations``; everything else comes from front ends, which it
never names: each installed front end declares an entry point in the group
``cuik.frontends`` (``pyproject.toml``) whose target is a function
``register(registry)`` adding its kinds and commands. A program can also call
:meth:`Registry.add_kind` and :meth:`Registry.add_command` itself.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Callable

#: the entry-point group of front ends
ENTRY_POINT_GROUP = "cuik.frontends"


@dataclass(frozen=True)
class ModelKind:
    """A model kind: the value of a model file's ``kind`` field and its loader.

    Attributes
    ----------
    name : str
    load : callable
        ``load(path, data) -> Model`` (``data`` is the parsed TOML); raises
        :class:`~cuik.core.errors.ModelError` on bad input.
    solvable : bool
        Whether ``cuik solve`` and ``cuik compare`` take it.
    hint : str
        Said when a command refuses the kind (``"a slam scenario runs with `cuik slam`"``).
    """

    name: str
    load: Callable[[Path, dict], Any]
    solvable: bool = True
    hint: str = ""


@dataclass(frozen=True)
class Command:
    """A subcommand of ``cuik``.

    ``configure(parser)`` adds its arguments; ``run(args) -> int`` runs it and
    returns the exit status (raising :class:`~cuik.core.errors.CuikInputError`
    for bad input).
    """

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


@dataclass
class Registry:
    """Model kinds and commands by name.

    Examples
    --------
    >>> r = Registry()
    >>> r.add_kind(ModelKind("toy", load=lambda path, data: None, solvable=False))
    >>> r.kind_names(solvable=True), r.kind_names()
    ([], ['toy'])
    """

    kinds: dict[str, ModelKind] = field(default_factory=dict)
    commands: dict[str, Command] = field(default_factory=dict)

    def add_kind(self, kind: ModelKind) -> None:
        if kind.name in self.kinds:
            raise ValueError(f"model kind {kind.name!r} registered twice")
        self.kinds[kind.name] = kind

    def add_command(self, command: Command) -> None:
        if command.name in self.commands:
            raise ValueError(f"command {command.name!r} registered twice")
        self.commands[command.name] = command

    def kind_names(self, solvable: bool = False) -> list[str]:
        """The registered kinds (only those ``cuik solve`` takes, with ``solvable``)."""
        return [k.name for k in self.kinds.values() if k.solvable or not solvable]


_REGISTRY: Registry | None = None


def _load_equations(path, data):
    """The built-in ``equations`` kind, imported when a model needs it (sympy is slow to import)."""
    from .equations_model import load

    return load(path, data)


def registry() -> Registry:
    """The registry of this process: the built-in kind, then every installed front end's.

    Front ends are loaded once, on the first call, in the order of their
    entry-point names.
    """
    global _REGISTRY
    if _REGISTRY is None:
        reg = Registry()
        reg.add_kind(ModelKind("equations", _load_equations))
        seen = set()
        for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            if ep.value not in seen:  # one front end installed twice (a stale copy) counts once
                seen.add(ep.value)
                ep.load()(reg)
        _REGISTRY = reg
    return _REGISTRY
