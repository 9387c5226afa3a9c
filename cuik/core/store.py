"""The constraint store: variables with domains, equations and loop contractors.

Both front ends compile into this one structure: an ``equations`` model adds its
equations directly, the kinematic layer adds one loop constraint per cycle (as
symbolic equations, and optionally as a dedicated contractor such as the paper's
planar loop contractor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from . import expr as ex
from .parse import RELATIONS, parse_constraint


def _is_sympy(value) -> bool:
    return type(value).__module__.startswith("sympy")


@runtime_checkable
class Contractor(Protocol):
    """A contractor on a batch of boxes: ``contract(lo, hi) -> (lo, hi)``.

    ``variables`` holds the store indices it reads or narrows; the propagation
    agenda re-queues it when one of them shrinks. ``contract`` receives arrays of
    shape ``(B, n)`` (``n`` = number of store variables) and returns arrays of the
    same shape, each box narrowed to a sub-box that still holds every point of
    the box that satisfies the constraint. A box proved empty has ``lo > hi`` in
    some component (emptiness is a value, never an exception).
    """

    variables: np.ndarray

    def contract(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ...


@dataclass
class Variable:
    """An unknown with its initial domain ``[lo, hi]``."""

    name: str
    lo: float
    hi: float
    symbol: object
    periodic: bool = False


@dataclass
class Equation:
    """A constraint: the equation ``expr = 0`` or the inequality ``expr <= 0``.

    ``relation`` is ``"="`` or ``"<="`` (an inequality ``g >= 0`` is stored as
    ``-g <= 0``). ``primary`` equations form the square system handed to
    interval Newton (when their count equals the number of unknowns); the others
    only prune (HC4). An inequality is never primary: it prunes, and a solution
    is certified only where it is proved to hold. ``source`` says where it came
    from, for messages and ``cuik equations``.
    """

    expr: object
    name: str
    primary: bool = True
    source: str = ""
    relation: str = "="

    @property
    def is_inequality(self) -> bool:
        """True for ``expr <= 0``."""
        return self.relation == "<="

    @property
    def target(self) -> tuple[float, float]:
        """The interval ``expr`` must lie in: ``(0, 0)``, or ``(-inf, 0)`` for an inequality."""
        return (-math.inf, 0.0) if self.relation == "<=" else (0.0, 0.0)


@dataclass
class ConstraintStore:
    """Variables with domains, equations ``f(x) = 0``, inequalities ``g(x) <= 0``
    and extra contractors.

    The expressions are sympy's (the default: what the kinematic front ends build), or
    with ``native=True`` the engine's own (:mod:`cuik.core.expr`: what the Minibex
    and ``equations`` readers build, with no sympy imported). An expression of the
    other kind is crossed over when added.

    Examples
    --------
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", -2, 2)
    >>> store.add_equation(x**2 - 1)
    >>> store.add_equation("x^3 = x")
    >>> store.add_equation("x >= 0")                 # an inequality, kept as -x <= 0
    >>> [(str(e.expr), e.relation) for e in store.equations]
    [('x**2 - 1', '='), ('x**3 - x', '='), ('-x', '<=')]
    >>> len(store.primary_equations()), store.is_square()
    (2, False)
    """

    variables: list[Variable] = field(default_factory=list)
    equations: list[Equation] = field(default_factory=list)
    contractors: list[Contractor] = field(default_factory=list)
    name: str = ""
    #: the engine's own expressions (True) or sympy's (False)
    native: bool = False

    # -- variables -------------------------------------------------------------
    def add_variable(self, name: str, lo: float, hi: float, *, periodic: bool = False):
        """Add the unknown ``name`` with domain ``[lo, hi]``; return its symbol (sympy's, or
        the engine's for a ``native`` store).

        ``periodic`` marks an angle whose domain is a whole turn (``hi - lo = 2π``):
        its two ends are the same configuration, so solution boxes touching
        opposite ends are one cluster.
        """
        index = self._index()
        if name in index:
            raise ValueError(f"variable {name!r} declared twice")
        lo, hi = float(lo), float(hi)
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise ValueError(f"variable {name!r}: empty range [{lo}, {hi}]")
        if self.native:
            symbol = ex.symbol(name)
        else:
            import sympy as sp

            symbol = sp.Symbol(name, real=True)
        index[name] = len(self.variables)
        self.variables.append(Variable(name, lo, hi, symbol, periodic))
        return symbol

    def remove_last_variables(self, count: int) -> None:
        """Remove the ``count`` variables added last (an online front end undoing a step)."""
        for _ in range(count):
            v = self.variables.pop()
            self._index().pop(v.name, None)

    def _index(self) -> dict[str, int]:
        # cached, and rebuilt if the list was changed from outside
        cache = self.__dict__.get("_index_cache")
        if cache is None or len(cache) != len(self.variables):
            cache = {v.name: i for i, v in enumerate(self.variables)}
            self.__dict__["_index_cache"] = cache
        return cache

    def index(self, name: str) -> int:
        """Position of variable ``name`` in every box."""
        return self._index()[name]

    def symbol(self, name: str):
        """The symbol of variable ``name``."""
        return self.variables[self.index(name)].symbol

    @property
    def names(self) -> list[str]:
        """The unknowns, in the order of every box's components."""
        return [v.name for v in self.variables]

    @property
    def symbols(self) -> list:
        return [v.symbol for v in self.variables]

    def initial_box(self) -> tuple[np.ndarray, np.ndarray]:
        """The initial domains as two arrays of shape ``(n,)``."""
        lo = np.array([v.lo for v in self.variables], dtype=float)
        hi = np.array([v.hi for v in self.variables], dtype=float)
        return lo, hi

    # -- constraints -----------------------------------------------------------
    def add_equation(self, expr, *, name: str | None = None,
                     primary: bool = True, source: str = "", relation: str = "=") -> None:
        """Add the constraint ``expr = 0`` (or ``expr <= 0``, ``expr >= 0`` by ``relation``),
        or the constraint written in ``expr`` when it is a string.

        A string such as ``"x^2 + y^2 = 1"`` or ``"x^2 + y^2 <= 4"`` is read by the
        safe parser (:func:`cuik.core.parse.parse_constraint`, never ``eval``) over
        the store's variables; its relation is the one written. ``>=`` is stored
        as ``<=`` of the negated expression. An inequality is never primary.

        Raises
        ------
        ValueError
            If ``expr`` uses a symbol that is not a store variable, or ``relation``
            is not one of ``=``, ``<=``, ``>=``.
        ExpressionError
            If the string does not parse.
        """
        if isinstance(expr, str):
            source = source or expr
            expr, relation = parse_constraint(expr, {v.name: v.symbol for v in self.variables})
        expr = self._of_kind(expr)
        if relation == ">=":
            expr, relation = -expr, "<="
        if relation not in RELATIONS:
            raise ValueError(f"relation must be '=', '<=' or '>=', got {relation!r}")
        index = self._index()
        unknown = [s for s in expr.free_symbols
                   if s.name not in index or self.variables[index[s.name]].symbol != s]
        if unknown:
            raise ValueError(f"equation uses unknown symbols {sorted(map(str, unknown))}")
        self.equations.append(Equation(expr, name or f"e{len(self.equations) + 1}",
                                       primary and relation == "=", source, relation))

    def _of_kind(self, expr):
        """``expr`` as an expression of the store's kind."""
        if self.native:
            if isinstance(expr, ex.Expr):
                return expr
            if _is_sympy(expr):
                return ex.from_sympy(expr)
            return ex.num(expr)
        import sympy as sp

        if isinstance(expr, ex.Expr):
            return ex.to_sympy(expr, {v.name: v.symbol for v in self.variables})
        return sp.sympify(expr)

    def as_sympy(self) -> "ConstraintStore":
        """The store with sympy's expressions: itself, or for a ``native`` store a copy with
        the same variables, constraints (crossed by :func:`cuik.core.expr.to_sympy`) and
        contractors. For the symbolic work of the front ends (``lambdify``, ``diff``).

        Examples
        --------
        >>> store = ConstraintStore(native=True)
        >>> x = store.add_variable("x", -2, 2); store.add_equation("x^2 = 2")
        >>> copy = store.as_sympy()
        >>> type(copy.equations[0].expr).__module__.split(".")[0], copy is not store
        ('sympy', True)
        """
        if not self.native:
            return self
        out = ConstraintStore(name=self.name)
        for v in self.variables:
            out.add_variable(v.name, v.lo, v.hi, periodic=v.periodic)
        for e in self.equations:
            out.equations.append(Equation(out._of_kind(e.expr), e.name, e.primary, e.source, e.relation))
        out.contractors = list(self.contractors)
        return out

    def add_contractor(self, contractor: Contractor) -> None:
        """Add a dedicated contractor (for instance a planar loop contractor)."""
        self.contractors.append(contractor)

    def primary_equations(self) -> list[Equation]:
        """The primary equalities: the system interval Newton works on."""
        return [e for e in self.equations if e.primary and e.relation == "="]

    def inequalities(self) -> list[Equation]:
        """The inequalities ``expr <= 0``."""
        return [e for e in self.equations if e.relation == "<="]

    def is_square(self) -> bool:
        """True when the primary equations (equalities only) are as many as the unknowns."""
        return len(self.primary_equations()) == len(self.variables) > 0

