"""Reading model files: TOML, dispatched on the top-level ``kind``.

A front end registers a loader ``load(path, data) -> Model`` for its kinds in the
:mod:`~cuik.app.registry`; :func:`cuik.app.loading.load_model` dispatches on the
kind. Every error a model file can cause is a :class:`~cuik.core.errors.ModelError`
naming the file and field; the field helpers below say so in one line.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from cuik.core.errors import ModelError
from cuik.core.store import ConstraintStore


@dataclass
class Model:
    """A model compiled into a constraint store.

    ``describe(result) -> list[str]`` optionally renders solutions in the front
    end's own terms (joint values by joint name); ``plot(result, file)``
    optionally draws them. ``solve_options`` holds the file's ``[solve]`` table.
    ``cell(name, lo, hi) -> str | None`` optionally says how the tables show the
    interval of the unknown ``name`` (a mechanism: an angle in ``(-π, π]``; None: as it is).
    ``fixed`` lists the declared variables that are constants, not unknowns of the
    store, as ``(position, name, value)``: ``position`` is their place among all the
    declared variables, where the output shows them (:mod:`cuik.app.fixed`).
    """

    name: str
    kind: str
    path: Path
    store: ConstraintStore
    solve_options: dict[str, Any] = field(default_factory=dict)
    describe: Callable[..., list[str]] | None = None
    plot: Callable[..., None] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    fixed: list[tuple[int, str, float]] = field(default_factory=list)
    cell: Callable[[str, float, float], str | None] | None = None
    #: ``advice(options) -> str | None``: the front end's one-line warning for a solve with
    #: ``options`` that would not end or mislead (:func:`cuik.app.advice.model_warnings`)
    advice: Callable[[Any], str | None] | None = None


#: the largest model file read (a model is kilobytes; this stops ``cuik solve /dev/zero``)
MAX_MODEL_BYTES = 64 * 2**20


def read_model_text(path: str | Path) -> str:
    """The text of a model file, at most :data:`MAX_MODEL_BYTES`; every failure a one-line
    :class:`ModelError` (no such file, a directory, too large, not UTF-8)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_MODEL_BYTES + 1)
    except FileNotFoundError:
        raise ModelError("no such file", file=str(path)) from None
    except IsADirectoryError:
        raise ModelError("is a directory, not a model file", file=str(path)) from None
    except OSError as exc:
        raise ModelError(f"cannot read: {exc}", file=str(path)) from None
    if len(data) > MAX_MODEL_BYTES:
        raise ModelError(f"larger than {MAX_MODEL_BYTES // 2**20} MiB: not a model file", file=str(path))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(f"cannot read: {exc}", file=str(path)) from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file, turning every failure into a one-line :class:`ModelError`; a
    file of another format (an URDF, a pose graph, a binary file) is named as such
    (:func:`cuik.app.formats.foreign_format`)."""
    from .formats import HEAD_BYTES, foreign_format

    path = Path(path)
    try:
        text = read_model_text(path)
    except ModelError as exc:
        if not exc.message.startswith("cannot read: 'utf-8'"):
            raise
        with open(path, "rb") as f:
            raise ModelError(foreign_format(path, f.read(HEAD_BYTES)) or exc.message, file=str(path)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        other = foreign_format(path, text[:HEAD_BYTES].encode("utf-8"))
        raise ModelError(other or f"TOML syntax error: {exc}", file=str(path)) from None


# -- field helpers shared by the loaders -------------------------------------------

def check_fields(table: dict, allowed: set[str], *, file: Path, where: str = "") -> None:
    """Reject a field the format does not know (never silently ignore it)."""
    for key in table:
        if key not in allowed:
            name = f"{where}.{key}" if where else key
            raise ModelError(f"unknown field '{key}'", file=str(file), field=name)


def number(value: Any, *, file: Path, field: str) -> float:
    """A finite real number, or a clear error."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError(f"expected a number, got {short(value)}", file=str(file), field=field)
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the floats
        raise ModelError("the number is too large", file=str(file), field=field) from None
    if math.isnan(value):
        raise ModelError("NaN is not a value", file=str(file), field=field)
    if math.isinf(value):
        raise ModelError("expected a finite number, got inf", file=str(file), field=field)
    return value


def name(value: Any, *, file: Path, field: str) -> str:
    """A non-empty string (a name of a link, body, joint...), or a clear error."""
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"expected a non-empty name, got {short(value)}", file=str(file), field=field)
    return value


def short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to one short line, for error messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def interval(value: Any, *, file: Path, field: str) -> tuple[float, float]:
    """A range ``[lo, hi]`` (``lo <= hi``) or a plain number (a point range)."""
    if isinstance(value, list):
        if len(value) != 2:
            raise ModelError(f"a range has two elements [lo, hi], got {len(value)}", file=str(file), field=field)
        lo = number(value[0], file=file, field=field)
        hi = number(value[1], file=file, field=field)
        if lo > hi:
            raise ModelError(f"empty range [{value[0]}, {value[1]}]", file=str(file), field=field)
        return lo, hi
    x = number(value, file=file, field=field)
    return x, x


def vector(value: Any, size: int, *, file: Path, field: str) -> list[float]:
    """A list of ``size`` finite numbers."""
    if not isinstance(value, list) or len(value) != size:
        raise ModelError(f"expected {size} numbers, got {short(value)}", file=str(file), field=field)
    return [number(v, file=file, field=f"{field}[{i}]") for i, v in enumerate(value)]


def solve_options(data: dict, *, file: Path) -> dict[str, Any]:
    """The optional ``[solve]`` table: ``epsilon``, ``bisect``, ``max_boxes``, ``timeout``,
    ``shave`` (CID slices per variable, 0 = off), ``manifold`` (certified manifold boxes
    with fewer equations than unknowns; default true)."""
    table = data.get("solve", {})
    if not isinstance(table, dict):
        raise ModelError("[solve] must be a table", file=str(file), field="solve")
    check_fields(table, {"epsilon", "bisect", "max_boxes", "timeout", "shave", "manifold"}, file=file, where="solve")
    out: dict[str, Any] = {}
    if "epsilon" in table:
        eps = number(table["epsilon"], file=file, field="solve.epsilon")
        if eps <= 0:
            raise ModelError("epsilon must be positive", file=str(file), field="solve.epsilon")
        out["epsilon"] = eps
    if "bisect" in table:
        if not isinstance(table["bisect"], bool):
            raise ModelError("expected true or false", file=str(file), field="solve.bisect")
        out["bisect"] = table["bisect"]
    if "manifold" in table:
        if not isinstance(table["manifold"], bool):
            raise ModelError("expected true or false", file=str(file), field="solve.manifold")
        out["manifold"] = table["manifold"]
    if "max_boxes" in table:
        n = table["max_boxes"]
        if isinstance(n, bool) or not isinstance(n, int) or n <= 0:
            raise ModelError("expected a positive integer", file=str(file), field="solve.max_boxes")
        out["max_boxes"] = n
    if "shave" in table:
        n = table["shave"]
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 64:
            raise ModelError("expected an integer from 0 to 64 (slices per variable; 0 = off)",
                             file=str(file), field="solve.shave")
        out["shave_slices"] = n
    if "timeout" in table:
        t = number(table["timeout"], file=file, field="solve.timeout")
        if t <= 0:
            raise ModelError("timeout must be positive", file=str(file), field="solve.timeout")
        out["timeout"] = t
    return out
