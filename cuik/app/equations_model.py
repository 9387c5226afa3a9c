"""The ``equations`` model kind: a system of equations with variable ranges.

The one kind the application layer knows itself (see :mod:`cuik.app.registry`);
the others come from front ends.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

from cuik.core import expr as ex
from cuik.core.errors import ExpressionError, ModelError
from cuik.core.parse import parse_constraint
from cuik.core.store import ConstraintStore

from .models import Model, check_fields, interval, solve_options

FIELDS = {"kind", "name", "equations", "variables", "solve"}


def load(path: Path, data: dict) -> Model:
    """Compile an ``equations`` model (see docs/models.md) into a store.

    Each entry of ``equations`` is an equation (``"lhs = rhs"``, or a bare
    expression meaning ``= 0``) or an inequality (``"lhs <= rhs"``, ``"lhs >= rhs"``).

    A variable given a fixed value (a plain number, or a range ``[v, v]``) is a
    constant, not an unknown: its value is put into the equations before they are
    compiled (:func:`fixed_value`), and the model's ``fixed`` lists it so that the
    output still shows it (:mod:`cuik.app.fixed`). A model whose every variable is
    fixed keeps them as unknowns of zero width: the solver then checks the point.

    Raises
    ------
    ModelError
        For an unknown field, a missing or empty table, a bad range, or an
        equation that does not parse (the message names ``equations[k]``).
    """
    file = str(path)
    name, store, symbols, fixed = _unknowns(path, data)
    equations = data.get("equations")
    if not isinstance(equations, list) or not equations:
        raise ModelError("missing or empty list of equations", file=file, field="equations")
    for k, text in enumerate(equations):
        where = f"equations[{k}]"
        try:
            expr, relation = parse_constraint(text, symbols)
        except ExpressionError as exc:
            raise ModelError(exc.message, file=file, field=where) from None
        check_finite(expr, text, file=file, field=where)
        constant = not expr.free_symbols
        if constant and expr == 0 and relation == "=":
            continue  # an identity such as "1 = 1", or "c = 2" with c fixed at 2
        # a constraint on no unknown only prunes (it holds everywhere or nowhere): never primary
        store.add_equation(expr, name=where, source=str(text), relation=relation, primary=not constant)

    def draw(result, file):
        from .plotting import plot_boxes

        plot_boxes(store, result, file, title=name)

    return Model(name=name, kind="equations", path=path, store=store,
                 solve_options=solve_options(data, file=path), plot=draw, fixed=fixed)


def declared(path: Path, data: dict) -> Model:
    """The model with its unknowns and fixed variables but no equation (none is parsed):
    what a run stopped while the equations were read reports (:mod:`cuik.app.deadline`)."""
    name, store, _, fixed = _unknowns(path, data)
    return Model(name=name, kind="equations", path=path, store=store, fixed=fixed)


def _unknowns(path: Path, data: dict):
    """``(name, store, symbols, fixed)``: the store with the unknowns, the value of every
    variable's name for the parser (a symbol, or a fixed variable's constant), and the
    fixed variables as ``(position, name, value)``."""
    file = str(path)
    check_fields(data, FIELDS, file=path)
    name = data.get("name", path.stem)
    if not isinstance(name, str):
        raise ModelError("expected a string", file=file, field="name")
    variables = data.get("variables")
    if not isinstance(variables, dict) or not variables:
        raise ModelError("missing or empty [variables] table", file=file, field="variables")
    store = ConstraintStore(name=name, native=True)
    ranges = {}
    for var, rng in variables.items():
        if var in ("pi",) or not var.isidentifier():
            raise ModelError(f"{var!r} cannot name a variable", file=file, field=f"variables.{var}")
        ranges[var] = interval(rng, file=path, field=f"variables.{var}")
    all_fixed = all(lo == hi for lo, hi in ranges.values())
    fixed, symbols = [], {}
    for position, (var, (lo, hi)) in enumerate(ranges.items()):
        if lo == hi and not all_fixed:  # a constant: substituted, not an unknown
            fixed.append((position, var, lo))
            symbols[var] = fixed_value(lo)
        else:
            symbols[var] = store.add_variable(var, lo, hi)
    return name, store, symbols, fixed


def fixed_value(value: float) -> ex.Expr:
    """The constant a fixed variable stands for: an integer exactly, another number as
    the decimal it prints as (``0.1`` is 1/10, as a decimal in an equation is).

    Examples
    --------
    >>> fixed_value(2.0), fixed_value(0.1), fixed_value(-1.5e-300) == Fraction(-15, 10**301)
    (2, 1/10, True)
    """
    if value.is_integer():
        return ex.num(int(value))
    return ex.num(Fraction(repr(value)))


def check_finite(expr, text, *, file: str, field: str) -> None:
    """Reject an equation whose constants are not finite real doubles (``x^1e400``,
    ``sqrt(-1)``, ``log(0)``): every number must be a finite double and every constant
    subexpression must have a real value.

    Examples
    --------
    >>> check_finite(ex.sqrt(ex.num(-1)) + ex.symbol("x"), "sqrt(-1) + x", file="m.toml", field="c")
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: m.toml: c: the equation 'sqrt(-1) + x' has an undefined or complex constant ...
    """
    from cuik.core.tape import enclose_number

    for node in ex._postorder(expr):  # one walk of the DAG: an equation may have 50,000 terms
        if node.op == "num":
            try:
                ok = math.isfinite(float(node.value))
            except OverflowError:
                ok = False
            if not ok:
                raise ModelError(f"a number in {text!r} is too large", file=file, field=field)
        elif node.args and node.is_number:
            try:
                lo, hi = enclose_number(node)
            except (ValueError, ArithmeticError):
                lo = hi = math.nan
            if not lo <= hi:
                raise ModelError(f"the equation {text!r} has an undefined or complex constant (such as sqrt(-1))",
                                 file=file, field=field)
