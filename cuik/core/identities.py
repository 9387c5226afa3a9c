"""Equations that hold everywhere: ``sin(x)^2 + cos(x)^2 = 1`` constrains nothing.

Such an equation defeats every numeric test: its interval value always holds 0 and
its gradient vanishes, so no box is ever discarded nor certified, and the solver
would cover the whole domain with ε-boxes. :func:`is_identity` proves it
symbolically instead, in exact arithmetic, so that a loader can drop it:

- the expression is built from ``+ - ·``, non-negative integer powers, ``sin``,
  ``cos`` and ``exp`` only: defined and smooth on the whole space (no ``sqrt``,
  ``log``, ``tan``, ``abs`` or division by an unknown, whose domains or kinks
  would make "constant" a local statement);
- every partial derivative simplifies to exactly 0: the expression is constant;
- its exact value at the origin is 0.

Then the expression is 0 everywhere. Each step is exact (sympy's rational and
symbolic arithmetic), and an expression the simplifier cannot prove constant is
kept as it is: a false "no" costs time, never a solution.

A loader that drops the equations this proves (``cuik.app.equations_model``, next to
its ``1 = 1`` case) makes their unknowns free: the whole range is one solution box.
It is not wired in yet: ``cuik solve`` warns of such an equation instead
(``cuik.app.advice``).
"""

from __future__ import annotations

import sympy as sp

#: the functions an identity may use (smooth and defined everywhere)
_SMOOTH = (sp.sin, sp.cos, sp.exp)
#: larger expressions are not tried (simplification would cost more than it saves)
MAX_OPERATIONS = 200


def _smooth_everywhere(expr: sp.Expr) -> bool:
    """Built from numbers, symbols, ``+``, ``·``, non-negative integer powers and ``sin cos exp``."""
    if expr.is_Number or expr.is_Symbol or expr in (sp.pi, sp.E):
        return bool(expr.is_finite) if expr.is_Number else True
    if isinstance(expr, (sp.Add, sp.Mul)):
        return all(_smooth_everywhere(a) for a in expr.args)
    if isinstance(expr, sp.Pow):
        base, exp = expr.args
        if exp.is_Integer and exp >= 0:
            return _smooth_everywhere(base)
        return not base.free_symbols and _smooth_everywhere(base) and bool(exp.is_number)
    if isinstance(expr, _SMOOTH):
        return _smooth_everywhere(expr.args[0])
    return False


def is_identity(expr: sp.Expr) -> bool:
    """True when ``expr = 0`` holds for every real value of its symbols (proved exactly).

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> is_identity(sp.sin(x)**2 + sp.cos(x)**2 - 1)
    True
    >>> is_identity(sp.sin(x + y) - sp.sin(x)*sp.cos(y) - sp.cos(x)*sp.sin(y))
    True
    >>> is_identity(x**2 + y**2 - 1), is_identity(sp.sqrt(x)**2 - x), is_identity(sp.sin(x)**2 + sp.cos(x)**2)
    (False, False, False)
    """
    symbols = sorted(expr.free_symbols, key=str)
    if not symbols or sp.count_ops(expr) > MAX_OPERATIONS or not _smooth_everywhere(expr):
        return False
    # a quick look first: an expression far from 0 at a few points is no identity
    # (only a hint: the proof below is exact, this only spares it the common case)
    f = sp.lambdify(symbols, expr, "math")
    for k in range(3):
        point = [0.37 + 0.61 * k + 0.29 * i for i in range(len(symbols))]
        try:
            if abs(f(*point)) > 1e-6:
                return False
        except (OverflowError, ValueError, ZeroDivisionError):
            break
    try:
        for s in symbols:
            d = sp.diff(expr, s)
            if d != 0 and sp.simplify(sp.expand_trig(d)) != 0:
                return False
        value = sp.simplify(expr.subs({s: 0 for s in symbols}))
    except (TypeError, ValueError, RecursionError):  # a simplifier failure proves nothing
        return False
    return value == 0
