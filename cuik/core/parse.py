"""Safe parsing of equation strings into sympy, without ``eval``.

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

The :class:`Parser` also serves the Minibex reader (:mod:`cuik.app.minibex`),
which gives it more functions, vectors of variables (``x(1)`` counts from 1,
``x[0]`` from 0, as in IBEX) and IBEX's left-associative ``^``. Sums and
products are built n-ary (one ``sympy.Add`` of all the terms, not one per
``+``), so that a sum of a thousand terms costs a thousand terms, not a
million. sympy's evaluation of a new node asks assumption queries, a tenth of a
millisecond each: an expression of more than :data:`LARGE_TOKENS` tokens (a
sum of thousands of terms) is built *as written* instead (:func:`fast_add`,
:func:`fast_mul`: numbers folded exactly, like terms and like powers collected,
no product distributed over a sum), ten times faster and the same function. A
function of an argument with variables (``sin(3*x + y)``) is built
as written, without sympy's rewriting (``sin(-x)`` stays so, not ``-sin(x)``):
that rewriting asks dozens of assumption queries per call, about a millisecond,
a minute for an equation of 50,000 terms. A function of a number is evaluated
(``sin(0)`` is 0, ``sqrt(4)`` is 2).

Nesting is bounded: more than :data:`MAX_DEPTH` levels of parentheses, calls,
powers and signs (``((((x))))``, ``sin(sin(x))``, ``x^x^x``, ``--x``) is an
:class:`~cuik.core.errors.ExpressionError`, raised before any recursion goes
deeper, so that no later stage (sympy, the tape, derivatives) meets an
expression it cannot walk within Python's recursion limit.
"""

from __future__ import annotations

import re
from typing import Callable, Mapping, Sequence

import sympy as sp
from sympy.core.add import _addsort
from sympy.core.mul import _mulsort

from .errors import ExpressionError

FUNCTIONS: dict[str, Callable] = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sqrt": sp.sqrt,
    "exp": sp.exp, "log": sp.log, "abs": sp.Abs,
}
CONSTANTS = {"pi": sp.pi}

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

#: an expression of more tokens than this is built as written, not by sympy's evaluation
#: (see the module's notes): 50,000 terms in seconds, not minutes
LARGE_TOKENS = 20_000

#: the largest decimal exponent a number may have, and its most digits (``1e400`` is fine:
#: above the doubles, it is enclosed by [max double, inf])
MAX_EXPONENT = 1000

_MINUS_ONE = sp.Integer(-1)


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
    canonical : bool, optional
        Build sums and products by sympy's evaluation (True) or as written
        (False: :func:`fast_add`, :func:`fast_mul`); default: by the size of each
        top-level expression, as written beyond :data:`LARGE_TOKENS` tokens.

    Every error is an :class:`~cuik.core.errors.ExpressionError` whose ``position``
    attribute is the offset in ``text`` of the token at fault and ``detail`` the
    message without the position.

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> p = Parser("x(2) - 2^3^2", {}, vectors={"x": [sp.Symbol("a"), sp.Symbol("b")]})
    >>> p.expr()
    b - 512
    """

    def __init__(self, text: str, symbols: Mapping[str, sp.Expr], *,
                 functions: Mapping[str, Callable] | None = None,
                 vectors: Mapping[str, Sequence[sp.Expr]] | None = None,
                 toks: list | None = None, start: int = 0, right_power: bool = True,
                 canonical: bool | None = None):
        self.text = text
        self.symbols = symbols
        self.functions = FUNCTIONS if functions is None else functions
        self.vectors = {} if vectors is None else vectors
        self.toks = tokens(text) if toks is None else toks
        self.i = start
        self.right_power = right_power
        self._numbers: dict[str, sp.Expr] = {}
        self.depth = 0  # how deeply nested the parse is at the current token (see MAX_DEPTH)
        self.auto = canonical is None
        self.canonical = True if canonical is None else canonical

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
    def constraint(self) -> tuple[sp.Expr, str]:
        """``lhs [rel rhs]`` up to the end of the tokens: ``(g, "=")`` or ``(g, "<=")``."""
        value, relation = self.relation()
        if self.peek()[0] != "end":
            self.fail("expected an operator", self.peek())
        return value, relation

    def relation(self) -> tuple[sp.Expr, str]:
        """``lhs [rel rhs]``, stopping at the first token that cannot continue it."""
        lhs = self.expr()
        canonical = self.canonical  # chosen for the whole statement (rhs included)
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
        self.canonical = canonical
        if op == ">=":
            return self.add([rhs, self.negate(lhs)]), "<="
        return self.add([lhs, self.negate(rhs)]), ("=" if op == "=" else "<=")

    def _tokens_ahead(self) -> int:
        """The tokens from the current one to the end of the statement (the next ``;``),
        counted up to :data:`LARGE_TOKENS` + 1."""
        toks, i = self.toks, self.i
        end = min(len(toks), i + LARGE_TOKENS + 1)
        for j in range(i, end):
            if toks[j][1] == ";":
                return j - i
        return end - i

    def expr(self):
        if self.auto and self.depth == 0:  # a top-level expression: how to build it (see LARGE_TOKENS)
            self.canonical = self._tokens_ahead() <= LARGE_TOKENS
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
                self.i += 1
                factors.append(sp.Pow(self.unary(), _MINUS_ONE))
            else:
                break
        return factors[0] if len(factors) == 1 else self.mul(factors)

    # how the nodes are built (sympy, evaluated: numbers folded exactly, terms collected;
    # or as written, beyond LARGE_TOKENS)
    def add(self, terms: list) -> sp.Expr:
        return sp.Add(*terms) if self.canonical else fast_add(terms)

    def mul(self, factors: list) -> sp.Expr:
        return sp.Mul(*factors) if self.canonical else fast_mul(factors)

    def negate(self, e: sp.Expr) -> sp.Expr:
        return _negate(e) if self.canonical else fast_mul([_MINUS_ONE, e])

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
        if base.is_Rational and exponent.is_Rational and base not in (0, 1, -1):
            # sympy computes a power of two numbers exactly: 2^(10^9) would never end
            bits = max(int(base.p).bit_length(), int(base.q).bit_length())
            if abs(exponent) * bits > 4096:
                self.fail("a power too large to compute", tok)
        return base ** exponent

    def number(self, tok) -> sp.Expr:
        """The exact value of a number token: ``"0.1"`` is the rational 1/10.

        A decimal exponent beyond ``±MAX_EXPONENT`` is refused (far outside the doubles,
        and ``1e4000000000`` would take sympy forever to write out exactly).
        """
        text = tok[1]
        value = self._numbers.get(text)
        if value is None:
            low = text.lower()
            if len(text) > MAX_EXPONENT or ("e" in low and abs(int(low.split("e")[1])) > MAX_EXPONENT):
                self.fail(f"the number {text[:20]}{'...' if len(text) > 20 else ''} is out of range", tok,
                          found=False)
            value = sp.Rational(text) if ("." in text or "e" in low) else sp.Integer(text)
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

    def call(self, name: str, arg: sp.Expr) -> sp.Expr:
        """The function ``name`` of ``arg``: as written when ``arg`` has variables (no
        rewriting, see the module's notes), evaluated when it is a number."""
        function = self.functions[name]
        if isinstance(function, sp.FunctionClass) and not arg.is_number:
            return function(arg, evaluate=False)
        return function(arg)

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


#: a node built as written of at most this many arguments has them in sympy's order (the
#: one sympy's evaluation gives them): ``sin(2*x + y)`` is then the same expression
#: whichever way it was built; the long sums keep the order written (sorting them costs)
SORTED_ARGS = 16


def _coeff_rest(t: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``t`` as ``(c, r)`` with ``t = c·r``, ``c`` a number (1 when ``t`` has none in front)."""
    if t.is_Mul and t.args[0].is_Number:
        rest = t.args[1:]
        return t.args[0], (rest[0] if len(rest) == 1 else _node(sp.Mul, rest))
    return sp.S.One, t


def _times(c: sp.Expr, r: sp.Expr) -> sp.Expr:
    """``c·r`` as written, ``c`` a number."""
    if c == 1:
        return r
    return _node(sp.Mul, (c, *r.args) if r.is_Mul else (c, r))


def _node(cls, args) -> sp.Expr:
    """The ``Add`` or ``Mul`` of ``args`` as they are. Every leaf the parser makes (numbers,
    real symbols, functions of them) commutes: sympy need not ask each argument."""
    return cls._from_args(tuple(args), True)


def fast_add(terms: Sequence[sp.Expr]) -> sp.Expr:
    """The sum of ``terms`` built as written: numbers added exactly, like terms
    collected, sums inside flattened; no sympy evaluation of the result.

    The same function as ``sympy.Add(*terms)``, in a form that can differ (a product
    is not distributed over a sum), at a tenth of its cost on large sums.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> e = fast_add([x, 2 * y, sp.Integer(3), -x, y, sp.Rational(1, 2)])
    >>> e, e == sp.Add(x, 2 * y, 3, -x, y, sp.Rational(1, 2))
    (3*y + 7/2, True)
    >>> fast_add([x, -x])
    0
    """
    const = sp.S.Zero
    coeffs: dict[sp.Expr, sp.Expr] = {}
    stack = list(reversed(terms))
    while stack:
        t = stack.pop()
        if t.is_Number:
            const += t
        elif t.is_Add:
            stack.extend(reversed(t.args))
        else:
            c, r = _coeff_rest(t)
            coeffs[r] = coeffs[r] + c if r in coeffs else c
    args = [_times(c, r) for r, c in coeffs.items() if c != 0]
    if len(args) <= SORTED_ARGS:
        _addsort(args)
    if const != 0 or not args:
        args.insert(0, const)
    return args[0] if len(args) == 1 else _node(sp.Add, args)


def fast_mul(factors: Sequence[sp.Expr]) -> sp.Expr:
    """The product of ``factors`` built as written: numbers multiplied exactly, like
    powers collected (``x·x`` is ``x**2``, ``x/x`` is 1, as sympy has it), products inside
    flattened, the number first; a number times a sum is not distributed.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> fast_mul([sp.Integer(2), x, y, x, sp.Rational(1, 4)])
    x**2*y/2
    >>> fast_mul([sp.Integer(-1), x - y]).args
    (-1, x - y)
    >>> fast_mul([x, 1 / x])
    1
    """
    coeff = sp.S.One
    powers: dict[sp.Expr, sp.Expr] = {}
    stack = list(reversed(factors))
    while stack:
        f = stack.pop()
        if f.is_Number:
            coeff *= f
        elif f.is_Mul:
            stack.extend(reversed(f.args))
        else:
            base, exp = f.as_base_exp() if f.is_Pow and f.exp.is_Number else (f, sp.S.One)
            powers[base] = powers[base] + exp if base in powers else exp
    if coeff == 0:  # 0 times anything (sympy's rule too; 0 times 1/0 is nan, not 0)
        return sp.S.Zero
    args = [b if e == 1 else sp.Pow(b, e) for b, e in powers.items() if e != 0]
    if len(args) <= SORTED_ARGS:
        _mulsort(args)
    if coeff != 1 or not args:
        args.insert(0, coeff)
    return args[0] if len(args) == 1 else _node(sp.Mul, args)


def _negate(e: sp.Expr) -> sp.Expr:
    """``-e``: one ``Mul`` (sympy's own ``-e`` does the same, through more dispatch)."""
    if e.is_Number:
        return -e
    return sp.Mul(_MINUS_ONE, e)


def parse_constraint(text: str, symbols: Mapping[str, sp.Symbol]) -> tuple[sp.Expr, str]:
    """Parse ``"lhs = rhs"``, ``"lhs <= rhs"`` or ``"lhs >= rhs"`` (or a bare expression, ``= 0``).

    Returns ``(g, relation)``: ``g = lhs - rhs`` with relation ``"="`` or ``"<="``
    (the constraint is ``g = 0`` or ``g <= 0``); ``lhs >= rhs`` gives
    ``g = rhs - lhs`` and ``"<="``.

    Raises
    ------
    ExpressionError
        On any syntax error, unknown name or function, a strict inequality
        (``<``, ``>``), or a chain of relations.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> parse_constraint("x^2 + y^2 <= 4", {"x": x, "y": y})
    (x**2 + y**2 - 4, '<=')
    >>> parse_constraint("y >= x", {"x": x, "y": y})
    (x - y, '<=')
    >>> parse_constraint("x = 1", {"x": x})
    (x - 1, '=')
    """
    if not isinstance(text, str):
        raise ExpressionError(f"a constraint must be a string, got {text!r}")
    if not text.strip():
        raise ExpressionError("empty equation")
    return Parser(text, symbols).constraint()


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
        On any syntax error, unknown name or function, or an inequality
        (see :func:`parse_constraint` for those).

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
    parser = Parser(text, symbols)
    lhs = parser.expr()
    canonical = parser.canonical
    tok = parser.peek()
    if tok[1] == "=":
        parser.take()
        rhs = parser.expr()
        parser.canonical = canonical
        lhs = parser.add([lhs, parser.negate(rhs)])
    elif tok[1] in ("<=", ">=", "<", ">"):
        parser.fail("an inequality where an equation is expected", tok)
    if parser.peek()[0] != "end":
        parser.fail("expected an operator", parser.peek())
    return lhs
