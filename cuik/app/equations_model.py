"""The ``equations`` model kind: a system of equations with variable ranges.

The one kind the application layer knows itself (see :mod:`cuik.app.registry`);
the others come from front ends.
"""

from __future__ import annotations

import math
from pathlib import Path

import sympy as sp

from cuik.core.errors import ExpressionError, ModelError
from cuik.core.parse import parse_constraint
from cuik.core.store import ConstraintStore

from .models import Model, check_fields, interval, solve_options

FIELDS = {"kind", "name", "equations", "variables", "solve"}


def load(path: Path, data: dict) -> Model:
    """Compile an ``equations`` model (see docs/models.md) into a store.

    Each entry of ``equations`` is an equation (``"lhs = rhs"``, or a bare
    expression meaning ``= 0``) or an inequality (``"lhs <= rhs"``, ``"lhs >= rhs"``).

    Raises
    ------
    ModelError
        For an unknown field, a missing or empty table, a bad range, or an
        equation that does not parse (the message names ``equations[k]``).
    """
    file = str(path)
    check_fields(data, FIELDS, file=path)
    name = data.get("name", path.stem)
    if not isinstance(name, str):
        raise ModelError("expected a string", file=file, field="name")
    variables = data.get("variables")
    if not isinstance(variables, dict) or not variables:
        raise ModelError("missing or empty [variables] table", file=file, field="variables")
    equations = data.get("equations")
    if not isinstance(equations, list) or not equations:
        raise ModelError("missing or empty list of equations", file=file, field="equations")
    store = ConstraintStore(name=name)
    for var, rng in variables.items():
        if var in ("pi",) or not var.isidentifier():
            raise ModelError(f"{var!r} cannot name a variable", file=file, field=f"variables.{var}")
        lo, hi = interval(rng, file=path, field=f"variables.{var}")
        store.add_variable(var, lo, hi)
    symbols = {v.name: v.symbol for v in store.variables}
    for k, text in enumerate(equations):
        where = f"equations[{k}]"
        try:
            expr, relation = parse_constraint(text, symbols)
        except ExpressionError as exc:
            raise ModelError(exc.message, file=file, field=where) from None
        check_finite(expr, text, file=file, field=where)
        if not expr.free_symbols and expr == 0 and relation == "=":
            continue  # an identity such as "1 = 1"
        store.add_equation(expr, name=where, source=str(text), relation=relation)

    def draw(result, file):
        from .plotting import plot_boxes

        plot_boxes(store, result, file, title=name)

    return Model(name=name, kind="equations", path=path, store=store,
                 solve_options=solve_options(data, file=path), plot=draw)


def check_finite(expr, text, *, file: str, field: str) -> None:
    """Reject an equation whose constants are not finite doubles (``1/0``, ``x^1e400``).

    Examples
    --------
    >>> check_finite(sp.Integer(1) / 0, "1/0", file="m.toml", field="equations[0]")
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: m.toml: equations[0]: the equation '1/0' has an infinite or undefined constant
    """
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan) or expr.atoms(sp.AccumBounds):
        raise ModelError(f"the equation {text!r} has an infinite or undefined constant", file=file, field=field)
    if expr.has(sp.I):
        raise ModelError(f"the equation {text!r} has a complex constant (such as sqrt(-1))", file=file, field=field)
    for n in expr.atoms(sp.Number):
        try:
            ok = math.isfinite(float(n))
        except (OverflowError, TypeError):
            ok = False
        if not ok:
            raise ModelError(f"a number in {text!r} is too large", file=file, field=field)

