"""Safe parsing of equation strings into sympy, without ``eval``.

A small recursive-descent parser over a fixed grammar::

    equation := expr [ "=" expr ]
    expr     := term { ("+" | "-") term }
    term     := unary { ("*" | "/") unary }
    unary    := ("-" | "+") unary | power
    power    := atom [ ("^" | "**") unary ]          (right-associative)
    atom     := number | name | name "(" expr ")" | "(" expr ")"

Names are the declared variables, the constant ``pi`` and the functions
``sin cos tan sqrt exp log abs``. Anything else (an attribute, another call,
``__import__``) is an :class:`~cuik.core.errors.ExpressionError`. sympy's own
``sympify``/``parse_expr`` are never used on user text: they call ``eval``.
"""

from __future__ import annotations

import re
from typing import Mapping

import sympy as sp

from .errors import ExpressionError

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sqrt": sp.sqrt,
    "exp": sp.exp, "log": sp.log, "abs": sp.Abs,
}
CONSTANTS = {"pi": sp.pi}

_TOKEN = re.compile(r"""
    (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z_0-9]*)
  | (?P<op>\*\*|[-+*/^()=,])
  | (?P<space>\s+)
  | (?P<bad>.)
""", re.VERBOSE)


def _tokens(text: str):
    out = []
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "space":
            continue
        if kind == "bad":
            raise ExpressionError(f"unexpected character {m.group()!r} at column {m.start() + 1} in {text!r}")
        out.append((kind, m.group(), m.start()))
    out.append(("end", "", len(text)))
    return out


class _Parser:
    def __init__(self, text: str, symbols: Mapping[str, sp.Symbol]):
        self.text = text
        self.symbols = symbols
        self.toks = _tokens(text)
        self.i = 0

    # helpers
    def peek(self):
        return self.toks[self.i]

    def take(self, value=None):
        tok = self.toks[self.i]
        if value is not None and tok[1] != value:
            self.fail(f"expected {value!r}", tok)
        self.i += 1
        return tok

    def fail(self, what, tok):
        found = "end of input" if tok[0] == "end" else repr(tok[1])
        raise ExpressionError(f"{what}, found {found} at column {tok[2] + 1} in {self.text!r}")

    # grammar
    def equation(self):
        lhs = self.expr()
        if self.peek()[1] == "=":
            self.take("=")
            rhs = self.expr()
            result = lhs - rhs
        else:
            result = lhs
        if self.peek()[0] != "end":
            self.fail("expected an operator", self.peek())
        return result

    def expr(self):
        value = self.term()
        while self.peek()[1] in ("+", "-"):
            op = self.take()[1]
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self):
        value = self.unary()
        while self.peek()[1] in ("*", "/"):
            op = self.take()[1]
            rhs = self.unary()
            value = value * rhs if op == "*" else value / rhs
        return value

    def unary(self):
        if self.peek()[1] == "-":
            self.take()
            return -self.unary()
        if self.peek()[1] == "+":
            self.take()
            return self.unary()
        return self.power()

    def power(self):
        base = self.atom()
        if self.peek()[1] in ("^", "**"):
            tok = self.take()
            exponent = self.unary()
            if base.is_Rational and exponent.is_Rational and base not in (0, 1, -1):
                # sympy computes a power of two numbers exactly: 2^(10^9) would never end
                bits = max(int(base.p).bit_length(), int(base.q).bit_length())
                if abs(exponent) * bits > 4096:
                    self.fail("a power too large to compute", tok)
            return base ** exponent
        return base

    def atom(self):
        kind, text, pos = tok = self.take()
        if kind == "number":
            # exact decimal: "0.1" is the rational 1/10, enclosed rigorously later
            return sp.Rational(text) if ("." in text or "e" in text.lower()) else sp.Integer(text)
        if text == "(":
            value = self.expr()
            self.take(")")
            return value
        if kind == "name":
            if self.peek()[1] == "(":
                if text not in FUNCTIONS:
                    self.fail(f"unknown function {text!r}", tok)
                self.take("(")
                arg = self.expr()
                self.take(")")
                return FUNCTIONS[text](arg)
            if text in self.symbols:
                return self.symbols[text]
            if text in CONSTANTS:
                return CONSTANTS[text]
            if text in FUNCTIONS:
                self.fail(f"function {text!r} needs an argument", tok)
            self.fail(f"unknown name {text!r}", tok)
        self.fail("expected a number, a name or '('", tok)


def parse_equation(text: str, symbols: Mapping[str, sp.Symbol]) -> sp.Expr:
    """Parse ``"lhs = rhs"`` (or a bare expression, meaning ``= 0``) into ``lhs - rhs``.

    Parameters
    ----------
    text : str
        The equation.
    symbols : mapping
        The variables that may appear, by name.

    Raises
    ------
    ExpressionError
        On any syntax error, unknown name or function.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> parse_equation("x^2 + y^2 = 4", {"x": x, "y": y})
    x**2 + y**2 - 4
    """
    if not isinstance(text, str):
        raise ExpressionError(f"an equation must be a string, got {text!r}")
    if not text.strip():
        raise ExpressionError("empty equation")
    return _Parser(text, symbols).equation()
