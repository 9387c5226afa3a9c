"""Loading a model file with the loader its ``kind`` names in the registry.

A Minibex file (IBEX's language, suffix ``.bch``) has no ``kind``: it is read by
:mod:`cuik.app.minibex`.
"""

from __future__ import annotations

from pathlib import Path

from cuik.core.errors import ModelError

from .models import Model, read_toml, short
from .registry import registry


def load_model(path: str | Path, *, solvable: bool = False) -> Model:
    """Read the model file at ``path`` and compile it with the loader of its kind.

    With ``solvable``, only the kinds that ``cuik solve`` takes are accepted. A
    file whose name ends in ``.bch`` is Minibex (:func:`cuik.app.minibex.load`),
    a system of equations and inequalities that ``cuik solve`` takes.
    """
    path = Path(path)
    if path.suffix.lower() == ".bch":
        from .minibex import load as load_minibex  # sympy is slow to import: only when needed

        return load_minibex(path)
    data = read_toml(path)
    kind = data.get("kind")
    reg = registry()
    allowed = reg.kind_names(solvable=solvable)
    if kind is None:
        raise ModelError("missing field 'kind'", file=str(path), field="kind")
    if kind not in allowed:
        known = reg.kinds.get(kind) if isinstance(kind, str) else None
        hint = f"; {known.hint}" if known is not None and known.hint else ""
        raise ModelError(f"kind {short(kind)} is not one of {', '.join(allowed)}{hint}",
                         file=str(path), field="kind")
    return reg.kinds[kind].load(path, data)


def declared_model(path: str | Path) -> Model:
    """What a model file says of itself without compiling it: its name and kind and, for
    an ``equations`` model, its unknowns with their ranges and its fixed variables (an
    empty store for the other kinds, or a file that does not read): what a command
    that a limit stopped while it read the model reports (:mod:`cuik.app.deadline`)."""
    from cuik.core.store import ConstraintStore

    path = Path(path)
    kind = "minibex" if path.suffix.lower() == ".bch" else "?"
    try:
        if kind != "minibex":
            data = read_toml(path)
            kind = data.get("kind") if isinstance(data.get("kind"), str) else kind
            if kind == "equations":
                from .equations_model import declared

                return declared(path, data)
    except ModelError:
        pass
    return Model(name=path.stem, kind=kind, path=path, store=ConstraintStore(name=path.stem))
