"""Safe parsing of equation strings, without ``eval``.

A small recursive-descent parser over a fixed grammar::

    constraint := expr [ ("=" | "<=" | ">=") expr ]
    expr       := term { ("+" | "-") term }
    term       := unary { ("*" | "/") unary }
    unary      := ("-" | "+") unary | power
    power      := atom [ ("^" | "**") unary ]          (right-associative)
    atom       := number | name | name "(" expr ")" | "(" expr ")"
                | vector "(" index ")" | vector "[" index "]"

Names are the declared variables, the constant ``pi`` and the functions
``sin cos tan sqrt exp log abs``. Anything else (an attribute, another call,
``__import__``) is an :class:`~cuik.core.errors.ExpressionError`. sympy's own
``sympify``/``parse_expr`` are never used on user text: they call ``eval``.

The parser builds the engine's own expressions (:mod:`cuik.core.expr`): numbers are
exact (``0.1`` is the rational 1/10), like terms and like powers are collected as the
nodes are built, a sum of a thousand terms costs a thousand terms, and no sympy is
imported. :func:`parse_constraint` gives a sympy expression instead when the names
it is given are sympy symbols (a store of the kinematic front ends).

The :class:`Parser` also serves the Minibex reader (:mod:`cuik.app.minibex`),
which gives it more functions, vectors of variables (``x(1)`` counts from 1,
``x[0]`` from 0, as in IBEX) and IBEX's left-associative ``^``.

Nesting is bounded: more than :data:`MAX_DEPTH` levels of parentheses, calls,
powers and signs (``((((x))))``, ``sin(sin(x))``, ``x^x^x``, ``--x``) is an
:class:`~cuik.core.errors.ExpressionError`, raised before any recursion goes
deeper, so that no later stage (sympy, the tape, derivatives) meets an
expression it cannot walk within Python's recursion limit.
"""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Callable, Mapping, Sequence

from . import expr as ex
from .errors import ExpressionError


def _function(name: str) -> Callable:
    return lambda u: ex.call(name, u)


FUNCTIONS: dict[str, Callable] = {
    "sin": _function("sin"), "cos": _function("cos"), "tan": _function("tan"), "sqrt": ex.sqrt,
    "exp": _function("exp"), "log": _function("log"), "abs": _function("abs"),
}
CONSTANTS = {"pi": ex.PI}

#: the relations a constraint can have once normalised: ``g = 0`` or ``g <= 0``
RELATIONS = ("=", "<=")

#: a name is a letter of any script or ``_``, then letters, digits and ``_`` (``θ1`` as
#: ``x_2``): the names ``[variables]`` accepts (``str.isidentifier``)
_TOKEN = re.compile(r"""
    (?P<number>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[^\W\d]\w*)
  | (?P<op>\*\*|<=|>=|[-+*/^()\[\]=,;<>])
  | (?P<space>\s+)
  | (?P<bad>.)
""", re.VERBOSE)

#: the most nested levels an expression may have (parentheses, function calls, powers,
#: signs): far above any kinematic equation, and below what sympy, the tape compiler and
#: differentiation can walk within Python's default recursion limit
MAX_DEPTH = 100

#: the largest decimal exponent a number may have, and its most digits (``1e400`` is fine:
#: above the doubles, it is enclosed by [max double, inf])
MAX_EXPONENT = 1000

_MINUS_ONE = ex.num(-1)


def tokens(text: str) -> list[tuple[str, str, int]]:
    """The tokens of ``text``: ``(kind, text, position)``, ending with an ``end`` token.

    ``kind`` is ``number``, ``name``, ``op`` or ``end``; spaces are dropped.

    Raises
    ------
    ExpressionError
        On a character outside the grammar (its ``position`` attribute says where).

    Examples
    --------
    >>> tokens("x <= 2")
    [('name', 'x', 0), ('op', '<=', 2), ('number', '2', 5), ('end', '', 6)]
    """
    out = []
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "space":
            continue
        if kind == "bad":
            exc = ExpressionError(f"unexpected character {m.group()!r} at column {m.start() + 1} in {text!r}")
            exc.position = m.start()
            exc.detail = f"unexpected character {m.group()!r}"
            raise exc
        out.append((kind, m.group(), m.start()))
    out.append(("end", "", len(text)))
    return out


class Parser:
    """A recursive-descent parser of expressions over a list of tokens (see the module's grammar).

    Parameters
    ----------
    text : str
        The text the tokens come from (for messages).
    symbols : mapping
        Names that stand for an expression: the variables (and, for the Minibex
        reader, its constants), by name.
    functions : mapping, optional
        The functions of one argument, by name (default :data:`FUNCTIONS`).
    vectors : mapping, optional
        Vectors of variables by name: ``name(i)`` is element ``i`` counted from 1,
        ``name[i]`` element ``i`` counted from 0.
    toks : list, optional
        The tokens (default: :func:`tokens` of ``text``); the parser reads them
        from ``start``.
    right_power : bool
        ``a^b^c`` is ``a^(b^c)`` (default) or, as in IBEX, ``(a^b)^c``.

    Every error is an :class:`~cuik.core.errors.ExpressionError` whose ``position``
    attribute is the offset in ``text`` of the token at fault and ``detail`` the
    message without the position.

    Examples
    --------
    >>> p = Parser("x(2) - 2^3^2", {}, vectors={"x": [ex.symbol("a"), ex.symbol("b")]})
    >>> print(p.expr())
    b - 512
    """

    def __init__(self, text: str, symbols: Mapping[str, ex.Expr], *,
                 functions: Mapping[str, Callable] | None = None,
                 vectors: Mapping[str, Sequence[ex.Expr]] | None = None,
                 toks: list | None = None, start: int = 0, right_power: bool = True):
        self.text = text
        self.symbols = symbols
        self.functions = FUNCTIONS if functions is None else functions
        self.vectors = {} if vectors is None else vectors
        self.toks = tokens(text) if toks is None else toks
        self.i = start
        self.right_power = right_power
        self._numbers: dict[str, ex.Expr] = {}
        self.depth = 0  # how deeply nested the parse is at the current token (see MAX_DEPTH)

    # helpers
    def peek(self):
        return self.toks[self.i]

    def take(self, value=None):
        tok = self.toks[self.i]
        if value is not None and tok[1] != value:
            self.fail(f"expected {value!r}", tok)
        self.i += 1
        return tok

    def where(self, pos: int) -> str:
        """How a message says where ``pos`` is (a long text by the part around ``pos``)."""
        return f"at column {pos + 1} in {excerpt(self.text, pos)!r}"

    def nest(self, levels: int = 1) -> None:
        """Go ``levels`` deeper (undone by ``self.depth -= levels``); an
        :class:`ExpressionError` beyond :data:`MAX_DEPTH`, before any deeper recursion."""
        self.depth += levels
        if self.depth > MAX_DEPTH:
            self.fail(f"expression nested too deeply (more than {MAX_DEPTH} levels)", self.peek(), found=False)

    def fail(self, what, tok, found: bool = True):
        """Raise the :class:`ExpressionError` ``what`` at the token ``tok`` (saying what was
        found there, unless ``found`` is false)."""
        detail = what
        if found:
            detail += ", found " + ("end of input" if tok[0] == "end" else repr(tok[1]))
        exc = ExpressionError(f"{detail} {self.where(tok[2])}")
        exc.position, exc.detail = tok[2], detail
        raise exc

    # grammar
    def constraint(self) -> tuple[ex.Expr, str]:
        """``lhs [rel rhs]`` up to the end of the tokens: ``(g, "=")`` or ``(g, "<=")``."""
        value, relation = self.relation()
        if self.peek()[0] != "end":
            self.fail("expected an operator", self.peek())
        return value, relation

    def relation(self) -> tuple[ex.Expr, str]:
        """``lhs [rel rhs]``, stopping at the first token that cannot continue it."""
        lhs = self.expr()
        tok = self.peek()
        op = tok[1] if tok[0] == "op" else ""
        if op in ("<", ">"):
            self.fail(f"a strict inequality {op!r} is not supported (write '{op}=')", tok, found=False)
        if op not in ("=", "<=", ">="):
            return lhs, "="
        self.take()
        rhs = self.expr()
        nxt = self.peek()
        if nxt[0] == "op" and nxt[1] in ("=", "<=", ">=", "<", ">"):
            self.fail("one relation per constraint", nxt)
        if op == ">=":
            return self.add([rhs, self.negate(lhs)]), "<="
        return self.add([lhs, self.negate(rhs)]), ("=" if op == "=" else "<=")

    def expr(self):
        terms = [self.term()]
        toks = self.toks
        while True:
            op = toks[self.i][1]
            if op == "+":
                self.i += 1
                terms.append(self.term())
            elif op == "-":
                self.i += 1
                terms.append(self.negate(self.term()))
            else:
                break
        return terms[0] if len(terms) == 1 else self.add(terms)

    def term(self):
        factors = [self.unary()]
        toks = self.toks
        while True:
            op = toks[self.i][1]
            if op == "*":
                self.i += 1
                factors.append(self.unary())
            elif op == "/":
                tok = self.take()
                factors.append(self.reciprocal(self.unary(), tok))
            else:
                break
        return factors[0] if len(factors) == 1 else self.mul(factors)

    # how the nodes are built (numbers folded exactly, like terms and powers collected)
    def add(self, terms: list) -> ex.Expr:
        return ex.add(terms)

    def mul(self, factors: list) -> ex.Expr:
        return ex.mul(factors)

    def negate(self, e: ex.Expr) -> ex.Expr:
        return ex.neg(e)

    def reciprocal(self, e: ex.Expr, tok) -> ex.Expr:
        """``1/e``; the number 0 is refused at the ``/``."""
        if e == 0:
            self.fail("division by zero", tok)
        return ex.power(e, _MINUS_ONE)

    def unary(self):
        # every level of nesting (a parenthesis, a call, an exponent, a sign) comes through here
        self.nest()
        op = self.peek()[1]
        if op == "-":
            self.take()
            value = self.negate(self.unary())
        elif op == "+":
            self.take()
            value = self.unary()
        else:
            value = self.power()
        self.depth -= 1
        return value

    def power(self):
        base = self.atom()
        chain = 0  # a left-associative a^b^c^... nests one level per power
        while self.peek()[1] in ("^", "**"):
            tok = self.take()
            exponent = self.unary() if self.right_power else self._exponent()
            base = self._pow(base, exponent, tok)
            if self.right_power:
                break
            chain += 1
            self.nest()
        self.depth -= chain
        return base

    def _exponent(self):
        """The exponent of a left-associative power: a signed atom."""
        op = self.peek()[1]
        if op in ("-", "+"):
            self.take()
            self.nest()
            e = self._exponent()
            self.depth -= 1
            return self.negate(e) if op == "-" else e
        return self.atom()

    def _pow(self, base, exponent, tok):
        if base.op == "num" and exponent.op == "num" and base.value not in (0, 1, -1):
            # a power of two numbers is computed exactly: 2^(10^9) would never end
            b, n = base.value, exponent.value
            bits = max(b.numerator.bit_length(), b.denominator.bit_length())
            if abs(n) * bits > 4096:
                self.fail("a power too large to compute", tok)
        try:
            return ex.power(base, exponent)
        except ZeroDivisionError:
            self.fail("division by zero", tok)

    def number(self, tok) -> ex.Expr:
        """The exact value of a number token: ``"0.1"`` is the rational 1/10.

        A decimal exponent beyond ``±MAX_EXPONENT`` is refused (far outside the doubles,
        and ``1e4000000000`` would take forever to write out exactly).
        """
        text = tok[1]
        value = self._numbers.get(text)
        if value is None:
            low = text.lower()
            if len(text) > MAX_EXPONENT or ("e" in low and abs(int(low.split("e")[1])) > MAX_EXPONENT):
                self.fail(f"the number {text[:20]}{'...' if len(text) > 20 else ''} is out of range", tok,
                          found=False)
            value = ex.num(Fraction(text) if ("." in text or "e" in low) else int(text))
            self._numbers[text] = value
        return value

    def atom(self):
        kind, text, pos = tok = self.take()
        if kind == "number":
            # exact decimal: "0.1" is the rational 1/10, enclosed rigorously later
            return self.number(tok)
        if text == "(":
            value = self.expr()
            self.take(")")
            return value
        if kind == "name":
            nxt = self.peek()[1]
            if text in self.vectors and nxt in ("(", "["):
                return self.element(text, tok)
            if nxt == "(":
                if text not in self.functions:
                    self.fail(self.unknown_function(text), tok, found=False)
                self.take("(")
                arg = self.expr()
                self.take(")")
                return self.call(text, arg)
            value = self.symbols.get(text)
            if value is not None:
                return value
            if text in CONSTANTS:
                return CONSTANTS[text]
            if text in self.functions:
                self.fail(f"function {text!r} needs an argument", tok, found=False)
            if text in self.vectors:
                self.fail(f"{text!r} is a vector: name one element, {text}(1)", tok, found=False)
            self.fail(f"unknown name {text!r}", tok, found=False)
        self.fail("expected a number, a name or '('", tok)

    def call(self, name: str, arg: ex.Expr) -> ex.Expr:
        """The function ``name`` of ``arg`` (as written: :func:`cuik.core.expr.call`)."""
        return self.functions[name](arg)

    def unknown_function(self, name: str) -> str:
        """The message for a call of a function the grammar does not know."""
        return f"unknown function {name!r}"

    def element(self, name: str, tok):
        """``name(i)`` (from 1) or ``name[i]`` (from 0): an element of a vector."""
        close = ")" if self.take()[1] == "(" else "]"
        at = self.peek()
        index = self.expr()
        self.take(close)
        if not index.is_Integer:
            self.fail("an index must be an integer constant", at)
        elements = self.vectors[name]
        k = int(index) - (1 if close == ")" else 0)
        if not 0 <= k < len(elements):
            first = 1 if close == ")" else 0
            shown = str(int(index)) if abs(int(index)) < 10 ** 12 else "(a huge integer)"
            self.fail(f"index {shown} out of range: {name} has {len(elements)} elements, "
                      f"{name}{'(' if close == ')' else '['}{first}{close} to "
                      f"{name}{'(' if close == ')' else '['}{len(elements) - 1 + first}{close}", at, found=False)
        return elements[k]


def excerpt(text: str, pos: int, width: int = 60) -> str:
    """``text``, or for a long one the ``width`` characters around ``pos`` marked with ``...``.

    Examples
    --------
    >>> excerpt("x + y", 2)
    'x + y'
    >>> excerpt("x" * 100 + " $ " + "y" * 100, 101, width=10)
    '...xxxx $ yyy...'
    """
    if len(text) <= width:
        return text
    lo = max(0, min(pos - width // 2, len(text) - width))
    hi = lo + width
    return ("..." if lo > 0 else "") + text[lo:hi] + ("..." if hi < len(text) else "")


def _native_names(symbols: Mapping) -> tuple[dict, dict | None]:
    """The names as the engine's nodes, and (when they were sympy's) the sympy symbol of
    each variable's name, to cross the parsed expression back."""
    if not any(type(v).__module__.startswith("sympy") for v in symbols.values()):
        return dict(symbols), None
    native, back = {}, {}
    for name, value in symbols.items():
        if type(value).__module__.startswith("sympy"):
            if value.is_Symbol:
                back[value.name] = value
            native[name] = ex.from_sympy(value)
        else:
            native[name] = value
    return native, back


def parse_constraint(text: str, symbols: Mapping) -> tuple:
    """Parse ``"lhs = rhs"``, ``"lhs <= rhs"`` or ``"lhs >= rhs"`` (or a bare expression, ``= 0``).

    Returns ``(g, relation)``: ``g = lhs - rhs`` with relation ``"="`` or ``"<="``
    (the constraint is ``g = 0`` or ``g <= 0``); ``lhs >= rhs`` gives
    ``g = rhs - lhs`` and ``"<="``. ``g`` is of the kind of ``symbols``' values: the
    engine's nodes (:mod:`cuik.core.expr`), or sympy's when they are sympy symbols.

    Raises
    ------
    ExpressionError
        On any syntax error, unknown name or function, a strict inequality
        (``<``, ``>``), a chain of relations, or a division by the number 0.

    Examples
    --------
    >>> x, y = ex.symbol("x"), ex.symbol("y")
    >>> g, rel = parse_constraint("x^2 + y^2 <= 4", {"x": x, "y": y}); print(g, rel)
    x**2 + y**2 - 4 <=
    >>> g, rel = parse_constraint("y >= x", {"x": x, "y": y}); print(g, rel)
    x - y <=
    >>> import sympy as sp
    >>> parse_constraint("x = 1", {"x": sp.Symbol("x")})
    (x - 1, '=')
    """
    if not isinstance(text, str):
        raise ExpressionError(f"a constraint must be a string, got {text!r}")
    if not text.strip():
        raise ExpressionError("empty equation")
    native, back = _native_names(symbols)
    g, relation = Parser(text, native).constraint()
    return (g if back is None else ex.to_sympy(g, back)), relation


def parse_equation(text: str, symbols: Mapping):
    """Parse ``"lhs = rhs"`` (or a bare expression, meaning ``= 0``) into ``lhs - rhs``,
    of the kind of ``symbols``' values (see :func:`parse_constraint`).

    Parameters
    ----------
    text : str
        The equation.
    symbols : mapping
        The variables that may appear, by name.

    Raises
    ------
    ExpressionError
        On any syntax error, unknown name or function, or an inequality
        (see :func:`parse_constraint` for those).

    Examples
    --------
    >>> print(parse_equation("x^2 + y^2 = 4", {"x": ex.symbol("x"), "y": ex.symbol("y")}))
    x**2 + y**2 - 4
    """
    if not isinstance(text, str):
        raise ExpressionError(f"an equation must be a string, got {text!r}")
    if not text.strip():
        raise ExpressionError("empty equation")
    native, back = _native_names(symbols)
    parser = Parser(text, native)
    lhs = parser.expr()
    tok = parser.peek()
    if tok[1] == "=":
        parser.take()
        rhs = parser.expr()
        lhs = parser.add([lhs, parser.negate(rhs)])
    elif tok[1] in ("<=", ">=", "<", ">"):
        parser.fail("an inequality where an equation is expected", tok)
    if parser.peek()[0] != "end":
        parser.fail("expected an operator", parser.peek())
    return lhs if back is None else ex.to_sympy(lhs, back)
