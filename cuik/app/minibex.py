"""Minibex, IBEX's modelling language (``.bch`` files): the subset cuik reads.

A file is read, never run: its text is cut into tokens and parsed by the safe
recursive-descent parser of :mod:`cuik.core.parse` (nothing is evaluated by
Python). The blocks, in IBEX's order::

    Constants                     (optional)
      h = 1/961;                  a constant expression, exact (1/961 stays a rational)
      f1 in 0;                    a point "interval" constant
    Variables
      x[30] in [-1e8, 20];        a vector: its elements are x(1) ... x(30)
      y in [0, 2*pi];             bounds are constant expressions, rounded outward
      z;                          no domain: the whole line (-oo, +oo), as in IBEX
      t in [0, +oo];              oo is infinity
    Constraints
      h*exp(x(1)) - 2*x(1) + x(2) = 0;
      x(1) + y <= 3;              inequalities: <= and >=
      y^2 >= x[0];                x[0] is x(1): brackets count from 0, as in IBEX
    end

``//`` and ``/* */`` are comments. Keywords are written as IBEX takes them
(``Variables``, ``variables`` or ``VARIABLES``). Functions: ``sin cos tan exp
ln log sqrt abs sqr sinh cosh tanh`` (the hyperbolic ones through ``exp``) and the
constant ``pi``; ``^`` is a power, left-associative as in IBEX. What IBEX has
and this reader does not (auxiliary functions, ``for`` loops, ``Minimize``,
``Parameters``, vector or interval constants, matrices, ``atan2``, ``max``...)
is refused with one line naming the file, the line and the construct: a
:class:`~cuik.core.errors.ModelError` (exit 2). See ``docs/minibex.md``.
"""

from __future__ import annotations

import bisect
import math
import re
from pathlib import Path

from cuik.core import expr as ex
from cuik.core.errors import ExpressionError, ModelError
from cuik.core.parse import FUNCTIONS, Parser
from cuik.core.store import ConstraintStore
from cuik.core.tape import enclose_number

from .equations_model import check_finite
from .models import Model, read_model_text, short

#: the block keywords, each in the three spellings IBEX takes
SECTIONS = ("constants", "variables", "parameters", "function", "minimize", "constraints", "end")

#: the functions of the subset, by their Minibex names
MINIBEX_FUNCTIONS = {
    **FUNCTIONS,
    "ln": FUNCTIONS["log"],
    "sqr": lambda u: ex.power(u, ex.num(2)),
    "sinh": lambda u: ex.call("sinh", u),  # compiled as (exp(u) -/+ exp(-u))/2 by the tape, u computed once
    "cosh": lambda u: ex.call("cosh", u),
    "tanh": lambda u: 1 - 2 / (ex.call("exp", 2 * u) + 1),
}

#: functions IBEX has that cuik's interval tape does not
IBEX_ONLY_FUNCTIONS = ("acos", "asin", "atan", "atan2", "acosh", "asinh", "atanh", "max", "min", "sign",
                       "floor", "ceil", "integer", "chi", "inf", "mid", "sup", "sum", "diff")

#: statements that are not in the subset, and how a message names them
UNSUPPORTED = {
    "parameters": "a Parameters block",
    "function": "an auxiliary function (function ... end)",
    "minimize": "an objective (Minimize)",
    "for": "a 'for' loop",
    "begin": "a 'begin' block",
    "return": "'return' outside a function",
}

# the tokens of cuik.core.parse, plus those of constructs outside the subset (so that
# their message names the construct, not an unexpected character)
_TOKEN = re.compile(r"""
    (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z_0-9]*)
  | (?P<op>\*\*|<=|>=|:=|[-+*/^()\[\]=,;<>:'{}!#"])
  | (?P<space>\s+)
  | (?P<bad>.)
""", re.VERBOSE)

_COMMENT = re.compile(r"//[^\n\r]*|/\*.*?\*/", re.DOTALL)


def _keyword(text: str) -> str | None:
    """The lower-case keyword ``text`` spells (IBEX takes ``end``, ``End``, ``END``), else None."""
    low = text.lower()
    if text in (low, low.capitalize(), low.upper()):
        return low
    return None


class _MinibexParser(Parser):
    """The expression parser with Minibex's names and messages (positions given as lines)."""

    def where(self, pos: int) -> str:
        return ""

    def unknown_function(self, name: str) -> str:
        if name in IBEX_ONLY_FUNCTIONS:
            return (f"unsupported construct: the function {name!r} "
                    "(not in the Minibex subset cuik reads; see docs/minibex.md)")
        return f"unknown function {name!r}"

    def _exponent(self):
        """IBEX's right operand of ``^``: an atom, or a signed term (``2^-2*x`` is ``2^(-(2*x))``)."""
        op = self.peek()[1]
        if op in ("-", "+"):
            self.take()
            t = self.term()
            return -t if op == "-" else t
        return self.atom()


class _Reader:
    """One pass over the tokens of a file: the blocks, in order, into a store."""

    def __init__(self, text: str, file: str, name: str):
        self.file = file
        self.text = _COMMENT.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), text)
        self.lines = [m.start() for m in re.finditer(r"\n", self.text)]
        if "/*" in self.text:
            self.fail("an unterminated /* comment", self.text.index("/*"))
        self.toks = self._tokens()
        self.store = ConstraintStore(name=name, native=True)
        self.constants: dict[str, ex.Expr] = {}
        self.vectors: dict[str, list[ex.Expr]] = {}
        self.scalars: set[str] = set()
        self.parser = _MinibexParser(self.text, self.constants, functions=MINIBEX_FUNCTIONS,
                                     vectors=self.vectors, toks=self.toks, right_power=False)

    # -- tokens and messages ---------------------------------------------------------
    def _tokens(self):
        out = []
        for m in _TOKEN.finditer(self.text):
            kind = m.lastgroup
            if kind == "space":
                continue
            if kind == "bad":
                self.fail(f"unexpected character {m.group()!r}", m.start())
            out.append((kind, m.group(), m.start()))
        out.append(("end", "", len(self.text)))
        return out

    def line(self, pos: int) -> int:
        return bisect.bisect_left(self.lines, pos) + 1

    def fail(self, message: str, pos: int):
        raise ModelError(message, file=self.file, field=f"line {self.line(pos)}")

    def unsupported(self, what: str, pos: int):
        self.fail(f"unsupported construct: {what} (not in the Minibex subset cuik reads; see docs/minibex.md)", pos)

    @property
    def tok(self):
        return self.toks[self.parser.i]

    def keyword(self) -> str | None:
        kind, text, _ = self.tok
        return _keyword(text) if kind == "name" else None

    def expect(self, value: str, what: str):
        tok = self.tok
        if tok[1] != value:
            found = "the end of the file" if tok[0] == "end" else repr(tok[1])
            self.fail(f"expected {what}, found {found}", tok[2])
        self.parser.i += 1

    def expression(self) -> ex.Expr:
        """An expression at the current token, parse errors as file errors."""
        try:
            return self.parser.expr()
        except ExpressionError as exc:
            self.fail(getattr(exc, "detail", exc.message), getattr(exc, "position", self.tok[2]))

    def constant(self, what: str) -> ex.Expr:
        """A constant expression (no unknowns in it)."""
        pos = self.tok[2]
        value = self.expression()
        if value.free_symbols:
            self.fail(f"{what} must be a constant expression", pos)
        check_finite(value, self.text[pos:self.tok[2]].strip(), file=self.file, field=f"line {self.line(pos)}")
        return value

    def check_statement_start(self):
        """Refuse a keyword of IBEX that starts a construct outside the subset."""
        kw = self.keyword()
        if kw in UNSUPPORTED:
            self.unsupported(UNSUPPORTED[kw], self.tok[2])

    # -- the blocks ------------------------------------------------------------------
    def read(self) -> ConstraintStore:
        self.check_statement_start()
        if self.keyword() == "constants":
            self.parser.i += 1
            self.constants_block()
        self.check_statement_start()
        if self.keyword() != "variables":
            self.fail("expected the Variables block", self.tok[2])
        self.parser.i += 1
        self.variables_block()
        self.check_statement_start()
        if self.keyword() != "constraints":
            self.fail("expected the Constraints block", self.tok[2])
        self.parser.i += 1
        self.constraints_block()
        if self.tok[0] != "end":
            self.fail(f"unexpected {self.tok[1]!r} after 'end'", self.tok[2])
        return self.store

    def _block_over(self) -> bool:
        return self.tok[0] == "end" or self.keyword() in SECTIONS

    def new_name(self) -> tuple[str, int]:
        kind, text, pos = self.tok
        if kind != "name":
            self.fail(f"expected a name, found {text!r}" if kind != "end" else
                      "expected a name, found the end of the file", pos)
        if _keyword(text) in SECTIONS or text in ("pi", "oo", "in") or text in MINIBEX_FUNCTIONS:
            self.fail(f"{text!r} cannot name a constant or a variable", pos)
        if text in self.constants or text in self.vectors or text in self.scalars:
            self.fail(f"{text!r} declared twice", pos)
        self.parser.i += 1
        return text, pos

    def dimension(self, pos: int) -> int | None:
        """``[n]`` after a name: the size of a vector; None for a scalar."""
        if self.tok[1] != "[":
            return None
        self.parser.i += 1
        size = self.constant("a dimension")
        self.expect("]", "']'")
        if self.tok[1] == "[":
            self.unsupported("a matrix (two or more dimensions)", pos)
        if not size.is_Integer or int(size) < 1:
            self.fail(f"a dimension must be a positive integer, got {size}", pos)
        return int(size)

    def constants_block(self):
        while not self._block_over():
            self.check_statement_start()
            name, pos = self.new_name()
            if self.dimension(pos) is not None:
                self.unsupported("a vector constant", pos)
            op = self.tok[1]
            if op not in ("=", "in"):
                self.fail(f"expected '=' or 'in' after the constant {name!r}", self.tok[2])
            self.parser.i += 1
            if op == "in" and self.tok[1] == "[":
                lo, hi = self.interval(f"the constant {name!r}", allow_infinity=False)
                if lo != hi:
                    self.unsupported(f"an interval constant ({name} in [{lo}, {hi}])", pos)
                value = lo
            else:
                value = self.constant(f"the constant {name!r}")
            self.constants[name] = value
            self.separator(";", "constant")

    def separator(self, allowed: str, what: str):
        """``;`` (or ``,`` where allowed) after a declaration; none needed before the next block."""
        if self.tok[1] in allowed:
            self.parser.i += 1
        elif not self._block_over():
            self.fail(f"expected ';' after the {what}, found {self.tok[1]!r}", self.tok[2])

    def interval(self, what: str, allow_infinity: bool = True):
        """``[lo, hi]``: two constant expressions, or ``±oo`` as the floats ``±inf``."""
        self.expect("[", "'['")
        lo = self.bound(what, allow_infinity)
        self.expect(",", "',' between the two bounds")
        hi = self.bound(what, allow_infinity)
        self.expect("]", "']'")
        return lo, hi

    def bound(self, what: str, allow_infinity: bool):
        toks, i = self.toks, self.parser.i
        sign = 1
        if toks[i][1] in ("+", "-") and toks[i + 1][1] == "oo":
            sign = -1 if toks[i][1] == "-" else 1
            i += 1
        if toks[i][1] == "oo":
            if not allow_infinity:
                self.unsupported(f"an infinite bound in {what}", toks[i][2])
            self.parser.i = i + 1
            return math.inf if sign > 0 else -math.inf
        return self.constant(f"a bound of {what}")

    def variables_block(self):
        while not self._block_over():
            self.check_statement_start()
            name, pos = self.new_name()
            size = self.dimension(pos)
            lo, hi = -math.inf, math.inf   # IBEX: a variable without a domain ranges over the whole line
            if self.keyword() == "in" and self.tok[0] == "name":
                self.parser.i += 1
                lo, hi = self.domain(name, pos)
            if size is None:
                self.scalars.add(name)
                self.add_variable(name, lo, hi, pos)
            else:
                self.vectors[name] = [self.add_variable(f"{name}({k})", lo, hi, pos) for k in range(1, size + 1)]
            self.separator(";,", "variable")

    def domain(self, name: str, pos: int) -> tuple[float, float]:
        """The domain after ``in``: ``[lo, hi]`` or one constant, rounded outward."""
        if self.tok[1] == "[":
            lo, hi = self.interval(f"the domain of {name!r}")
        else:
            lo = hi = self.constant(f"the domain of {name!r}")
        flo = lo if isinstance(lo, float) else self.enclose(lo, pos)[0]
        fhi = hi if isinstance(hi, float) else self.enclose(hi, pos)[1]
        if not flo <= fhi:
            self.fail(f"empty domain [{lo}, {hi}] for {name!r}", pos)
        if flo == math.inf or fhi == -math.inf:
            self.fail(f"the domain of {name!r} holds no real number", pos)
        return float(flo), float(fhi)

    def enclose(self, value: ex.Expr, pos: int) -> tuple[float, float]:
        """Floats ``[a, b]`` holding the constant ``value`` (a bound of a domain).

        A number (``0.1`` is the rational 1/10) is enclosed exactly; another constant
        (``2*pi``, ``sqrt(2)``, ``sin(pi/7)^2 + cos(pi/7)^2 - 1``) is the interval value
        of its tape, rounded outward (:func:`~cuik.core.tape.enclose_number`).
        """
        try:
            a, b = enclose_number(value)
        except (ValueError, ArithmeticError):  # a constant the tape cannot compile: refused below
            a = b = math.nan
        if not a <= b:
            self.fail(f"cannot enclose the bound {short(str(value), 60)}", pos)
        return a, b

    def add_variable(self, name: str, lo: float, hi: float, pos: int) -> ex.Expr:
        try:
            return self.store.add_variable(name, lo, hi)
        except ValueError as exc:
            self.fail(str(exc), pos)

    def constraints_block(self):
        symbols = {**self.constants, **{v.name: v.symbol for v in self.store.variables if v.name in self.scalars}}
        self.parser.symbols = symbols
        count = 0
        while True:
            if self.tok[0] == "end":
                self.fail("expected 'end' at the end of the Constraints block", self.tok[2])
            if self.keyword() == "end":
                self.parser.i += 1
                break
            self.check_statement_start()
            pos = self.tok[2]
            try:
                expr, relation = self.parser.relation()
            except ExpressionError as exc:
                self.fail(getattr(exc, "detail", exc.message), getattr(exc, "position", pos))
            source = " ".join(self.text[pos:self.tok[2]].split())
            field = f"line {self.line(pos)}"
            check_finite(expr, source, file=self.file, field=field)
            count += 1
            if expr.free_symbols or expr != 0 or relation != "=":
                self.store.add_equation(expr, name=f"c{count}", source=source, relation=relation)
            if self.tok[1] == ";":
                self.parser.i += 1
            elif self.keyword() != "end":
                found = "the end of the file" if self.tok[0] == "end" else repr(self.tok[1])
                self.fail(f"expected ';' or an operator after the constraint, found {found}", self.tok[2])
        if not count:
            self.fail("the Constraints block is empty", self.tok[2])


def read_minibex(text: str, *, file: str = "<text>", name: str = "minibex") -> ConstraintStore:
    """Compile the Minibex ``text`` into a constraint store.

    Vector elements become unknowns named ``x(1)``, ``x(2)``, ...; constraints
    are named ``c1``, ``c2``, ... in the order of the file.

    Raises
    ------
    ModelError
        On a syntax error, an unknown name, or a construct outside the subset,
        naming ``file`` and the line.

    Examples
    --------
    >>> store = read_minibex('''
    ... Constants
    ...   h = 1/4;                  // exact: the rational 1/4
    ... Variables
    ...   x[2] in [-10, 10];
    ...   y;                        // the whole line
    ... Constraints
    ...   x(1)^2 + x[1]^2 = 1;      // x[1] is x(2): brackets count from 0
    ...   y = h * x(1);
    ...   x(1) >= 0;
    ... end
    ... ''')
    >>> store.names
    ['x(1)', 'x(2)', 'y']
    >>> [(str(e.expr), e.relation) for e in store.equations]
    [('x(1)**2 + x(2)**2 - 1', '='), ('y - x(1)/4', '='), ('-x(1)', '<=')]
    >>> store.variables[2].lo, store.variables[2].hi
    (-inf, inf)
    >>> read_minibex("Variables x; Constraints for i=1:3; x <= i; end end", file="loop.bch")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: loop.bch: line 1: unsupported construct: a 'for' loop (not in the Minibex subset ...)
    """
    return _Reader(text, file, name).read()


def load(path: Path) -> Model:
    """Read the Minibex file at ``path`` (see :func:`read_minibex`) into a :class:`Model`.

    Raises
    ------
    ModelError
        If the file cannot be read, or for anything :func:`read_minibex` refuses.
    """
    path = Path(path)
    text = read_model_text(path)
    store = read_minibex(text, file=str(path), name=path.stem)

    def draw(result, file):
        from .plotting import plot_boxes

        plot_boxes(store, result, file, title=path.stem)

    return Model(name=path.stem, kind="minibex", path=path, store=store, plot=draw)
