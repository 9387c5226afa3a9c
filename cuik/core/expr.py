"""The engine's own expressions: a small exact DAG of numbers, variables and operations.

A Minibex or ``equations`` model is read into these nodes and compiled from them
(:class:`cuik.core.tape.Tape`), differentiated on them (:func:`diff`, for interval
Newton's Jacobian) and printed from them, without sympy, whose import alone takes
half a second, more than a whole small solve. sympy is still what the front ends and
the symbolic contractors use (kinematic loops, the quadratic relaxation, identity
proofs): :func:`to_sympy` and :func:`from_sympy` cross between the two, and the tape
compiles a sympy expression by first crossing it over.

The nodes have sympy's shape, so that both compile to the same tape:

- ``num`` (an exact :class:`~fractions.Fraction`), ``pi`` and ``E``, and ``sym`` (a
  variable, by name);
- ``add``: the number first (when not 0), then the terms, each ``c·r`` a ``mul`` with
  the number ``c`` first (when not 1);
- ``mul``: the number first (when not 1), then the factors, a reciprocal as ``pow``
  with exponent -1;
- ``pow`` (base, exponent), and the functions of one argument ``sin cos tan exp log
  abs sinh cosh`` (and ``sign``, which only a derivative of ``abs`` makes).

The builders fold as sympy does on construction, so that an expression read from a
file has the form sympy would give it: numbers are added and multiplied exactly, like
terms collected (``x + 2·x`` is ``3·x``), like powers collected (``x·x`` is ``x²``),
nested sums and products flattened, a number times one sum distributed over it
(``2·(x + y)`` is ``2·x + 2·y``), an integer power of a product distributed over its
factors. A function of an argument with variables is kept as written (``sin(-x)``
stays so); of a number, the exact cases are evaluated (``sin(0)`` is 0).

Equal expressions are equal nodes (structural ``==`` and ``hash``), which is what
the tape's memo needs to emit a shared subexpression once.

Examples
--------
>>> x, y = symbol("x"), symbol("y")
>>> e = add([power(x, num(2)), mul([num(2), x, y]), num(-4)])
>>> print(e)
x**2 + 2*x*y - 4
>>> print(diff(e, x)), print(diff(mul([num(2), add([x, y])]), x))
2*x + 2*y
2
(None, None)
>>> sorted(s.name for s in e.free_symbols), e.is_number, num(3).is_number
(['x', 'y'], False, True)
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Mapping

#: the functions of one argument, by name
FUNCTIONS = ("sin", "cos", "tan", "exp", "log", "abs", "sinh", "cosh", "sign")

#: :func:`to_sympy` puts a sum or product of at most this many arguments in sympy's order
#: (equal to what sympy builds); a longer one keeps the order held (sorting costs)
SYMPY_SORTED_ARGS = 16

ZERO = Fraction(0)
ONE = Fraction(1)


class Expr:
    """One node of an expression (see the module's notes for the kinds).

    Build nodes with :func:`num`, :func:`symbol`, :func:`add`, :func:`mul`,
    :func:`power` and :func:`call`, not with this class. ``op`` is the kind,
    ``args`` the argument nodes, ``value`` the number (``num``) or name (``sym``).
    """

    __slots__ = ("op", "args", "value", "_hash", "_free")

    def __init__(self, op: str, args: tuple = (), value=None):
        self.op = op
        self.args = args
        self.value = value
        # a Fraction's own hash is a modular inverse, microseconds: its two integers are not
        self._hash = hash((op, value.numerator, value.denominator)) if op == "num" else hash((op, args, value))
        self._free = None

    def __reduce__(self):  # the cached fields are rebuilt, not pickled
        return (Expr, (self.op, self.args, self.value))

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other) -> bool:
        if self is other:
            return True
        if isinstance(other, Expr):
            return (self._hash == other._hash and self.op == other.op and self.value == other.value
                    and self.args == other.args)
        if isinstance(other, (int, Fraction)) and not isinstance(other, bool):
            return self.op == "num" and self.value == other
        return NotImplemented

    def __ne__(self, other) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    # -- what the readers and the compiler ask ---------------------------------------------
    @property
    def name(self) -> str:
        """A variable's name."""
        if self.op != "sym":
            raise AttributeError(f"{self.op} node has no name")
        return self.value

    @property
    def free_symbols(self) -> frozenset:
        """The variables (``sym`` nodes) the expression reads."""
        if self._free is None:
            if self.op == "sym":
                self._free = frozenset((self,))
            elif not self.args:
                self._free = frozenset()
            else:
                found: set = set()
                for node in _walk(self):
                    if node.op == "sym":
                        found.add(node)
                    elif node._free is not None:
                        found |= node._free
                self._free = frozenset(found)
        return self._free

    @property
    def is_number(self) -> bool:
        """True when the expression reads no variable (a constant, maybe not a plain number)."""
        return not self.free_symbols

    @property
    def is_Integer(self) -> bool:
        return self.op == "num" and self.value.denominator == 1

    @property
    def is_Number(self) -> bool:
        return self.op == "num"

    def __int__(self) -> int:
        if not self.is_Integer:
            raise TypeError(f"{self} is not an integer")
        return int(self.value)

    def __str__(self) -> str:
        return _text(self, 0)

    def __repr__(self) -> str:
        return str(self)

    # -- arithmetic, for readable code and tests ----------------------------------------
    def __add__(self, other):
        return add([self, _as_expr(other)])

    def __radd__(self, other):
        return add([_as_expr(other), self])

    def __sub__(self, other):
        return add([self, neg(_as_expr(other))])

    def __rsub__(self, other):
        return add([_as_expr(other), neg(self)])

    def __mul__(self, other):
        return mul([self, _as_expr(other)])

    def __rmul__(self, other):
        return mul([_as_expr(other), self])

    def __truediv__(self, other):
        return mul([self, power(_as_expr(other), num(-1))])

    def __rtruediv__(self, other):
        return mul([_as_expr(other), power(self, num(-1))])

    def __neg__(self):
        return neg(self)

    def __pow__(self, other):
        return power(self, _as_expr(other))


def _as_expr(value) -> Expr:
    if isinstance(value, Expr):
        return value
    if isinstance(value, (int, Fraction)) and not isinstance(value, bool):
        return num(value)
    raise TypeError(f"cannot make an expression of {value!r}")


def _walk(root: Expr):
    """Every node under ``root`` once (a DAG is not walked as a tree), without recursion."""
    seen = {id(root)}
    stack = [root]
    while stack:
        node = stack.pop()
        yield node
        for a in node.args:
            if id(a) not in seen:
                seen.add(id(a))
                stack.append(a)


def _postorder(root: Expr) -> list:
    """Every node under ``root`` once, each after its arguments, without recursion."""
    order, done = [], set()
    stack = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if id(node) in done:
            continue
        if expanded or not node.args:
            done.add(id(node))
            order.append(node)
            continue
        stack.append((node, True))
        stack.extend((a, False) for a in node.args if id(a) not in done)
    return order


# -- leaves ------------------------------------------------------------------------------
_NUMS: dict = {}


def num(value) -> Expr:
    """The exact number ``value`` (an int or a :class:`~fractions.Fraction`)."""
    if type(value) is not Fraction:
        value = Fraction(value)
    key = (value.numerator, value.denominator)
    node = _NUMS.get(key)
    if node is None:
        node = Expr("num", (), value)
        if len(_NUMS) < 4096:
            _NUMS[key] = node
    return node


def symbol(name: str) -> Expr:
    """The variable ``name``."""
    return Expr("sym", (), name)


PI = Expr("pi")
E = Expr("E")


# -- builders ----------------------------------------------------------------------------
def _coeff_rest(t: Expr) -> tuple[Fraction, Expr]:
    """``t`` as ``(c, r)``, ``t = c·r`` with ``c`` a number (1 when ``t`` has none in front)."""
    if t.op == "mul" and t.args[0].op == "num":
        rest = t.args[1:]
        return t.args[0].value, rest[0] if len(rest) == 1 else Expr("mul", rest)
    return ONE, t


def _times(c: Fraction, r: Expr) -> Expr:
    """``c·r`` as a term (``r`` not a number)."""
    if c == 1:
        return r
    return Expr("mul", (num(c), *r.args) if r.op == "mul" else (num(c), r))


def add(terms: Iterable[Expr]) -> Expr:
    """The sum of ``terms``: numbers added exactly, like terms collected, sums flattened.

    Examples
    --------
    >>> x, y = symbol("x"), symbol("y")
    >>> print(add([x, mul([num(2), y]), num(3), neg(x), y, num(Fraction(1, 2))]))
    3*y + 7/2
    """
    const = ZERO
    coeffs: dict[Expr, Fraction] = {}
    stack = list(terms)[::-1]
    while stack:
        t = stack.pop()
        if t.op == "num":
            const += t.value
        elif t.op == "add":
            stack.extend(reversed(t.args))
        else:
            c, r = _coeff_rest(t)
            coeffs[r] = coeffs[r] + c if r in coeffs else c
    args = [_times(c, r) for r, c in coeffs.items() if c != 0]
    if not args:
        return num(const)
    if const != 0:
        args.insert(0, num(const))
    return args[0] if len(args) == 1 else Expr("add", tuple(args))


def mul(factors: Iterable[Expr]) -> Expr:
    """The product of ``factors``: numbers multiplied exactly, like powers collected
    (``x·x`` is ``x**2``, ``x/x`` is 1), products flattened, the number first; a number
    times a single sum is distributed over it, as sympy does.

    Raises
    ------
    ZeroDivisionError
        For a division by the number 0.

    Examples
    --------
    >>> x, y = symbol("x"), symbol("y")
    >>> print(mul([num(2), x, y, x, num(Fraction(1, 4))]))
    x**2*y/2
    >>> print(mul([num(-1), add([x, neg(y)])])), print(mul([x, power(x, num(-1))]))
    -x + y
    1
    (None, None)
    """
    coeff = ONE
    powers: dict[Expr, Fraction] = {}
    stack = list(factors)[::-1]
    while stack:
        f = stack.pop()
        if f.op == "num":
            coeff *= f.value
        elif f.op == "mul":
            stack.extend(reversed(f.args))
        else:
            if f.op == "pow" and f.args[1].op == "num":
                base, ex = f.args[0], f.args[1].value
            else:
                base, ex = f, ONE
            if base in powers:
                powers[base] += ex
            else:
                powers[base] = ex
    if coeff == 0:  # 0 times anything (sympy's rule too)
        return num(0)
    args = []
    for b, ex in powers.items():
        if ex == 0:
            continue
        if b.op == "num" and ex.denominator == 1:  # 2^(1/2)·2^(1/2) is the number 2
            coeff *= _exact_power(b.value, int(ex))
            continue
        args.append(b if ex == 1 else Expr("pow", (b, num(ex))))
    if not args:
        return num(coeff)
    if coeff != 1 and len(args) == 1 and args[0].op == "add":
        return add([mul([num(coeff), t]) for t in args[0].args])
    if coeff != 1:
        args.insert(0, num(coeff))
    return args[0] if len(args) == 1 else Expr("mul", tuple(args))


def neg(e: Expr) -> Expr:
    """``-e``."""
    return mul([num(-1), e])


def _exact_power(base: Fraction, n: int) -> Fraction:
    if base == 0 and n < 0:
        raise ZeroDivisionError("division by zero")
    return base ** n


def _exact_root(value: Fraction, k: int) -> Fraction | None:
    """The exact ``k``-th root of a positive rational, when it is one (else None)."""
    out = []
    for part in (value.numerator, value.denominator):
        if part.bit_length() > 2000:
            return None
        r = round(part ** (1.0 / k)) if part.bit_length() < 1000 else None
        if r is None:
            return None
        for cand in (r - 1, r, r + 1):
            if cand >= 0 and cand ** k == part:
                out.append(cand)
                break
        else:
            return None
    return Fraction(out[0], out[1])


def power(base: Expr, ex: Expr) -> Expr:
    """``base ** ex``: exact for numbers (``4^(1/2)`` is 2), ``(x^a)^n`` is ``x^(a·n)`` and
    ``(x·y)^n`` is ``x^n·y^n`` for an integer ``n``, as sympy does.

    Raises
    ------
    ZeroDivisionError
        For a negative power of the number 0.
    """
    if ex.op == "num":
        n = ex.value
        if n == 0:
            return num(1)
        if n == 1:
            return base
        if base.op == "num":
            if n.denominator == 1:
                return num(_exact_power(base.value, int(n)))
            if base.value > 0:
                root = _exact_root(base.value, n.denominator)
                if root is not None:
                    return num(_exact_power(root, n.numerator))
            if base.value == 0 and n > 0:
                return num(0)
            if base.value == 0:
                raise ZeroDivisionError("division by zero")
        if n.denominator == 1:
            if base.op == "pow" and base.args[1].op == "num" and base.args[1].value.denominator == 1:
                return power(base.args[0], num(base.args[1].value * n))
            if base.op == "mul":
                return mul([power(f, ex) for f in base.args])
    return Expr("pow", (base, ex))


def call(name: str, arg: Expr) -> Expr:
    """The function ``name`` of ``arg``: kept as written, except where it has an exact
    value (``sin(0)``, ``cos(0)``, ``exp(0)``, ``log(1)``, ``abs`` of a number).

    Examples
    --------
    >>> print(call("sin", neg(symbol("x")))), print(call("cos", num(0)))
    sin(-x)
    1
    (None, None)
    """
    if name not in FUNCTIONS:
        raise ValueError(f"unknown function {name!r}")
    if arg.op == "num":
        v = arg.value
        if v == 0 and name in ("sin", "tan", "sinh", "abs", "sign"):
            return num(0)
        if v == 0 and name in ("cos", "exp", "cosh"):
            return num(1)
        if v == 1 and name == "log":
            return num(0)
        if name == "abs":
            return num(abs(v))
        if name == "sign":
            return num((v > 0) - (v < 0))
    if name == "exp" and arg.op == "log":
        return arg.args[0]
    return Expr(name, (arg,))


def sqrt(arg: Expr) -> Expr:
    """``arg ** (1/2)``."""
    return power(arg, num(Fraction(1, 2)))


# -- derivatives -------------------------------------------------------------------------
def diff(e: Expr, s: Expr) -> Expr:
    """The derivative ``∂e/∂s`` by the rules of calculus, built with the folding builders:
    ``∂(Σ t) = Σ ∂t``, ``∂(Π f_i) = Σ_i ∂f_i Π_{j≠i} f_j``, ``∂(u^n) = n u^(n-1) ∂u`` for a
    number ``n``, ``∂(u^v) = u^v (∂v log u + v ∂u / u)``, and for the functions
    ``sin' = cos``, ``cos' = -sin``, ``tan' = 1 + tan²``, ``exp' = exp``, ``log'(u) = 1/u``,
    ``sinh' = cosh``, ``cosh' = sinh``, ``|u|' = sign(u)``.

    A shared subexpression is differentiated once (the results are memoised by node).

    Examples
    --------
    >>> x = symbol("x")
    >>> print(diff(call("sin", power(x, num(2))), x))
    2*x*cos(x**2)
    >>> print(diff(power(x, num(Fraction(1, 2))), x))
    1/(2*x**(1/2))
    """
    memo: dict[int, Expr] = {}

    def d(node: Expr) -> Expr:
        key = id(node)
        out = memo.get(key)
        if out is not None:
            return out
        if s not in node.free_symbols:
            out = num(0)
        elif node.op == "sym":
            out = num(1)
        elif node.op == "add":
            out = add([d(t) for t in node.args])
        elif node.op == "mul":
            parts = []
            args = node.args
            for i, f in enumerate(args):
                df = d(f)
                if df != 0:
                    parts.append(mul([*args[:i], df, *args[i + 1:]]))
            out = add(parts)
        elif node.op == "pow":
            u, v = node.args
            if v.op == "num" or s not in v.free_symbols:
                out = mul([v, power(u, add([v, num(-1)])), d(u)])
            else:
                out = mul([node, add([mul([d(v), call("log", u)]), mul([v, d(u), power(u, num(-1))])])])
        else:
            (u,) = node.args
            du = d(u)
            inner = {
                "sin": lambda: call("cos", u),
                "cos": lambda: neg(call("sin", u)),
                "tan": lambda: add([num(1), power(call("tan", u), num(2))]),
                "exp": lambda: node,
                "log": lambda: power(u, num(-1)),
                "sinh": lambda: call("cosh", u),
                "cosh": lambda: call("sinh", u),
                "abs": lambda: call("sign", u),
                "sign": lambda: num(0),
            }[node.op]()
            out = mul([du, inner])
        memo[key] = out
        return out

    for node in _postorder(e):  # the arguments first: the recursion stays one level deep
        d(node)
    return d(e)


# -- printing ----------------------------------------------------------------------------
_PREC = {"add": 1, "mul": 2, "pow": 3}


def _num_text(v: Fraction) -> str:
    return str(v.numerator) if v.denominator == 1 else f"{v.numerator}/{v.denominator}"


def _text(e: Expr, outer: int) -> str:
    """sympy's ``str`` layout: ``x**2 + 2*x*y - 4``, ``-x/4 + y``, ``x**(-1/2)``."""
    op = e.op
    if op == "num":
        text = _num_text(e.value)
        prec = 1 if e.value < 0 else (2 if e.value.denominator != 1 else 4)
    elif op in ("sym", "pi", "E"):
        text, prec = (e.value if op == "sym" else op), 4
    elif op == "add":
        pieces = []
        for i, t in enumerate(e.args if e.args[0].op != "num" else (*e.args[1:], e.args[0])):
            s = _text(t, 1)
            if i and s.startswith("-"):
                pieces.append(" - " + s[1:])
            elif i:
                pieces.append(" + " + s)
            else:
                pieces.append(s)
        text, prec = "".join(pieces), 1
    elif op == "mul":
        c, rest = _coeff_rest(e)
        numer, denom = [], []
        for f in (rest.args if rest.op == "mul" else (rest,)):
            if f.op == "pow" and f.args[1].op == "num" and f.args[1].value < 0:
                denom.append(power(f.args[0], num(-f.args[1].value)))
            else:
                numer.append(f)
        sign = "-" if c < 0 else ""
        c = abs(c)
        top = [_num_text(c.numerator)] if c.numerator != 1 or not numer else []
        top += [_text(f, 2) for f in numer]
        bottom = ([str(c.denominator)] if c.denominator != 1 else []) + [_text(f, 3) for f in denom]
        text = "*".join(top)
        if bottom:
            text += "/" + (bottom[0] if len(bottom) == 1 else "(" + "*".join(bottom) + ")")
        text, prec = sign + text, (1 if sign else 2)
    elif op == "pow":
        b, x = e.args
        bt = _text(b, 4)
        xt = _text(x, 4)
        text, prec = f"{bt}**{xt}", 3
    else:
        text, prec = f"{'Abs' if op == 'abs' else op}({_text(e.args[0], 0)})", 4
    return f"({text})" if prec < outer else text


# -- crossing to and from sympy ----------------------------------------------------------
def to_sympy(e: Expr, symbols: Mapping[str, object] | None = None):
    """The sympy expression of ``e``; a variable is ``symbols[name]`` (default: a real
    ``sympy.Symbol`` of its name). sympy's evaluation folds as :func:`add` and :func:`mul`
    do; a function of an argument with variables is built unevaluated, as written.

    Examples
    --------
    >>> to_sympy(add([power(symbol("x"), num(2)), num(-1)]))
    x**2 - 1
    """
    import sympy as sp
    from sympy.core.add import _addsort
    from sympy.core.mul import _mulsort

    symbols = {} if symbols is None else symbols
    memo: dict[int, object] = {}
    funcs = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "log": sp.log, "abs": sp.Abs,
             "sinh": sp.sinh, "cosh": sp.cosh, "sign": sp.sign}

    def go(node: Expr):
        out = memo.get(id(node))
        if out is not None:
            return out
        op = node.op
        if op == "num":
            v = node.value
            out = sp.Integer(v.numerator) if v.denominator == 1 else sp.Rational(v.numerator, v.denominator)
        elif op == "sym":
            out = symbols.get(node.value)
            if out is None:
                out = sp.Symbol(node.value, real=True)
        elif op == "pi":
            out = sp.pi
        elif op == "E":
            out = sp.E
        elif op in ("add", "mul"):
            # already folded as sympy folds: taken as it is, not evaluated again (sympy's
            # evaluation asks assumption queries of every term, a minute for 50,000); a short
            # one in sympy's order, so that it is equal to what sympy builds
            args = [memo[id(a)] for a in node.args]
            if len(args) <= SYMPY_SORTED_ARGS:
                number = args[0] if args[0].is_Number else None
                args = args[1:] if number is not None else args
                (_addsort if op == "add" else _mulsort)(args)
                if number is not None:
                    args.insert(0, number)
            out = (sp.Add if op == "add" else sp.Mul)._from_args(args, True)
        elif op == "pow":
            out = sp.Pow(memo[id(node.args[0])], memo[id(node.args[1])])
        else:
            a = memo[id(node.args[0])]
            out = funcs[op](a) if a.is_number else funcs[op](a, evaluate=False)
        memo[id(node)] = out
        return out

    for node in _postorder(e):
        go(node)
    return go(e)


def from_sympy(e, symbols: Mapping[object, Expr] | None = None) -> Expr:
    """The node of the sympy expression ``e``, arguments in sympy's order (so that the
    tape compiled from it is the one compiled from ``e``); a sympy symbol becomes
    ``symbols[sym]`` (default: the variable of its name).

    Raises
    ------
    ValueError
        For what the engine has no node of (``sympy.I``, ``zoo``, an unknown function).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> print(from_sympy(sp.sin(2 * x) + sp.Rational(1, 3)))
    sin(2*x) + 1/3
    """
    import sympy as sp

    symbols = {} if symbols is None else symbols
    names = {sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.exp: "exp", sp.log: "log", sp.Abs: "abs",
             sp.sinh: "sinh", sp.cosh: "cosh", sp.sign: "sign"}
    memo: dict = {}

    def go(node):
        out = memo.get(node)
        if out is not None:
            return out
        if node.is_Rational:
            out = num(Fraction(int(node.p), int(node.q)))
        elif node.is_Float:  # its exact binary value
            r = sp.Rational(node)
            out = num(Fraction(int(r.p), int(r.q)))
        elif node.is_Symbol:
            out = symbols.get(node)
            if out is None:
                out = symbol(node.name)
        elif node is sp.pi:
            out = PI
        elif node is sp.E:
            out = E
        elif node.is_Add or node.is_Mul:
            # sympy's order, as it is: not rebuilt by the folding builders
            out = Expr("add" if node.is_Add else "mul", tuple(go(a) for a in node.args))
        elif node.is_Pow:
            out = Expr("pow", (go(node.base), go(node.exp)))
        elif node.func in names and len(node.args) == 1:
            out = Expr(names[node.func], (go(node.args[0]),))
        else:
            raise ValueError(f"cannot compile {node!r} ({node.func.__name__}) into interval operations")
        memo[node] = out
        return out

    for node in sp.postorder_traversal(e):
        go(node)
    return go(e)


def tree_size(exprs: Iterable[Expr], cap: int) -> int:
    """The nodes of ``exprs`` counted as trees (a shared subexpression once per use), up
    to ``cap + 1``.

    Examples
    --------
    >>> x, y = symbol("x"), symbol("y")
    >>> tree_size([add([mul([x, y]), num(1)])], 100), tree_size([add([mul([x, y]), num(1)])], 2)
    (5, 3)
    """
    n = 0
    for e in exprs:
        stack = [e]
        while stack:
            node = stack.pop()
            n += 1
            if n > cap:
                return n
            stack.extend(node.args)
    return n


def derivative(e, s):
    """``∂e/∂s`` for an expression of either kind: :func:`diff` on the engine's nodes,
    sympy's ``diff`` on sympy's (``s`` is then a symbol of the same kind)."""
    if isinstance(e, Expr):
        return diff(e, s)
    import sympy as sp

    return sp.diff(e, s)


def is_zero(e) -> bool:
    """True for the number 0, of either kind."""
    return e == 0


def lambdify(symbols, exprs):
    """A float function of the variables ``symbols`` (in that order) giving the value of
    each of ``exprs`` (nodes of this module), by Python's ``math``: for checks and
    plots, not for enclosures.

    Examples
    --------
    >>> x, y = symbol("x"), symbol("y")
    >>> f = lambdify([x, y], [x * y + 1, call("cos", x)])
    >>> f(2.0, 3.0)
    [7.0, -0.4161468365471424]
    """
    import math

    names = [s.name for s in symbols]
    unary = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "exp": math.exp, "log": math.log,
             "abs": abs, "sinh": math.sinh, "cosh": math.cosh, "sign": lambda v: float((v > 0) - (v < 0))}
    order = []
    seen = set()
    for e in exprs:
        for node in _postorder(e):
            if id(node) not in seen:
                seen.add(id(node))
                order.append(node)

    def f(*values):
        env = dict(zip(names, values))
        val: dict[int, float] = {}
        for node in order:
            op = node.op
            if op == "num":
                v = float(node.value)
            elif op == "sym":
                v = float(env[node.value])
            elif op == "pi":
                v = math.pi
            elif op == "E":
                v = math.e
            elif op == "add":
                v = math.fsum(val[id(a)] for a in node.args)
            elif op == "mul":
                v = 1.0
                for a in node.args:
                    v *= val[id(a)]
            elif op == "pow":
                b, n = val[id(node.args[0])], node.args[1]
                v = b ** int(n.value) if n.op == "num" and n.value.denominator == 1 else b ** val[id(n)]
            else:
                v = unary[op](val[id(node.args[0])])
            val[id(node)] = v
        return [val[id(e)] for e in exprs]

    return f
