"""Expressions compiled into a flat tape of interval operations.

The tape compiles the engine's own expressions (:mod:`cuik.core.expr`); a sympy
expression is first crossed over (:func:`~cuik.core.expr.from_sympy`), after sympy's
common-subexpression elimination (``sympy.cse``, for expressions of at most
:data:`CSE_MAX_NODES` nodes), which finds shared sub-sums and sub-products. Every
node of the expression DAG becomes one instruction ``(op, arguments)`` on a numbered
slot (equal nodes once); slots ``0 … n-1`` are the variables. The compiled engine runs
the tape (:mod:`cuik.core.kernel`): :meth:`Tape.forward` evaluates every slot on a batch
of boxes, and HC4 (:class:`cuik.core.hc4.HC4Contractor`) walks the instructions in
reverse, projecting each result back onto its arguments (HC4-revise). Because the tape
is a topological order of the DAG, a shared subexpression is projected only after all
its users have narrowed it. (The numpy evaluation of a tape, instruction by
instruction, is the tests' reference: ``tests/helpers/reference_engine.py``.)

The tape is printable (``str(tape)``) so that what the solver runs can be read.

References
----------
F. Benhamou, F. Goualard, L. Granvilliers, J.-F. Puget, "Revising hull and box
consistency", ICLP 1999 (HC4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np

from . import expr as ex
from . import interval as iv
from . import kernel

#: instruction names and their arity (``const`` and ``var`` are leaves)
UNARY = ("neg", "sqr", "pow", "sqrt", "exp", "log", "sin", "cos", "tan", "abs", "scale")
BINARY = ("add", "sub", "mul", "div")


#: the most nodes (counted as a tree) on which a tape runs ``sympy.cse``: its search for
#: common sub-sums and sub-products grows with the square of the size (8,000 nodes: 3 s).
#: Beyond, identical subexpressions are still emitted once (every node is memoised).
CSE_MAX_NODES = 5000
#: ... nor on expressions this small (nothing to share; sympy's cse costs ~0.3 ms a call)
CSE_MIN_NODES = 6

#: the functions of one argument the tape runs as one instruction
_FUNCTIONS = ("sin", "cos", "tan", "exp", "log", "abs")

#: the real constants, as the doubles next to them
_CONSTANTS = {"pi": math.pi, "E": math.e}


def _is_sympy(value) -> bool:
    return type(value).__module__.startswith("sympy")


def enclose_number(value) -> tuple[float, float]:
    """A float interval holding the exact real ``value``: a number or constant node
    (:mod:`cuik.core.expr`), a :class:`~fractions.Fraction`, an int, or a sympy number.

    Integers and floats exactly representable stay points; a rational such as
    the decimal ``0.4077`` (parsed exactly) gets the two floats around it; ``pi`` and
    ``E`` the floats on either side of the nearest double. Another constant
    expression (``2*pi``, ``sqrt(2)``) is its value in 120-bit interval arithmetic,
    rounded outward to the doubles (:func:`_enclose_constant`).

    Examples
    --------
    >>> enclose_number(Fraction(1, 4)), enclose_number(3)
    ((0.25, 0.25), (3.0, 3.0))
    >>> lo, hi = enclose_number(Fraction(1, 10)); lo < hi and Fraction(lo) < Fraction(1, 10) < Fraction(hi)
    True
    """
    if _is_sympy(value):
        value = ex.from_sympy(value)
    if isinstance(value, ex.Expr):
        if value.op in _CONSTANTS:
            v = _CONSTANTS[value.op]
            return float(iv.down(v)), float(iv.up(v))
        if value.op != "num":
            return _enclose_constant(value)
        value = value.value
    frac = Fraction(value)
    if frac.denominator == 1 and abs(frac.numerator) < 2 ** 53:
        v = float(frac.numerator)
        return v, v
    try:
        v = float(frac)
    except OverflowError:  # beyond the float range
        big = float(np.finfo(float).max)
        return (big, iv.INF) if frac > 0 else (-iv.INF, -big)
    if Fraction(v) == frac:
        return v, v
    return (float(iv.down(v)), v) if Fraction(v) > frac else (v, float(iv.up(v)))


#: the bits of the interval arithmetic in which a constant expression is enclosed
CONSTANT_BITS = 120


def _enclose_constant(e: ex.Expr) -> tuple[float, float]:
    """The doubles around the constant expression ``e``: its value in mpmath's interval
    arithmetic at :data:`CONSTANT_BITS` bits, each end rounded outward to a double (about
    an ulp each side, where the tape's double arithmetic would widen at every step).

    Raises
    ------
    ValueError
        Where ``e`` has no real value (``sqrt(-1)``, ``log(0)``) or no enclosure here.

    Examples
    --------
    >>> lo, hi = _enclose_constant(ex.mul([ex.num(2), ex.PI]))
    >>> lo < 2 * math.pi < hi or lo <= 2 * math.pi <= hi, math.nextafter(lo, math.inf) >= hi or hi - lo < 2e-15
    (True, True)
    """
    import mpmath

    ctx = mpmath.iv
    funcs = {"sin": ctx.sin, "cos": ctx.cos, "tan": ctx.tan, "exp": ctx.exp}
    old = ctx.prec
    ctx.prec = CONSTANT_BITS
    try:
        val: dict[int, object] = {}
        for node in ex._postorder(e):
            op = node.op
            args = [val[id(a)] for a in node.args]
            if op == "num":
                v = ctx.mpf(node.value.numerator) / node.value.denominator
            elif op == "pi":
                v = ctx.pi
            elif op == "E":
                v = ctx.e
            elif op == "add":
                v = args[0]
                for a in args[1:]:
                    v = v + a
            elif op == "mul":
                v = args[0]
                for a in args[1:]:
                    v = v * a
            elif op == "pow":
                base, n = args[0], node.args[1]
                if n.op == "num" and n.value.denominator == 1:
                    k = int(n.value)
                    if k < 0 and base.a <= 0 <= base.b:
                        raise ValueError("division by zero")
                    v = base ** k
                else:
                    if base.a < 0 or (base.a == 0 and n.op == "num" and n.value < 0):
                        raise ValueError("a non-integer power of a negative number")
                    v = ctx.sqrt(base) if n == Fraction(1, 2) else (ctx.exp(args[1] * ctx.log(base)) if base.a > 0
                                                                   else ctx.mpf(0) if base.b == 0 else None)
                    if v is None:
                        raise ValueError("a power of an interval around 0")
            elif op == "log":
                if args[0].a <= 0:
                    raise ValueError("log of a number not positive")
                v = ctx.log(args[0])
            elif op in ("sinh", "cosh"):
                u = ctx.exp(args[0])
                v = (u - 1 / u) / 2 if op == "sinh" else (u + 1 / u) / 2
            elif op == "abs":
                a = args[0]
                v = a if a.a >= 0 else (-a if a.b <= 0 else ctx.mpf([0, max(-a.a, a.b)]))
            elif op in funcs:
                v = funcs[op](args[0])
            else:
                raise ValueError(f"no enclosure of {op}")
            val[id(node)] = v
        v = val[id(e)]
        with mpmath.mp.workprec(CONSTANT_BITS):  # the ends exactly: at 53 bits they would be rounded
            a, b = mpmath.mpf(v.a), mpmath.mpf(v.b)
            if not (mpmath.isfinite(a) and mpmath.isfinite(b)):
                raise ValueError("not a finite number")
            lo, hi = float(a), float(b)
            if mpmath.mpf(lo) > a:
                lo = math.nextafter(lo, -math.inf)
            if mpmath.mpf(hi) < b:
                hi = math.nextafter(hi, math.inf)
    finally:
        ctx.prec = old
    return lo, hi


@dataclass
class Instruction:
    op: str
    out: int
    args: tuple[int, ...] = ()
    const: float | int | tuple[float, float] | None = None

    def __str__(self) -> str:
        args = ", ".join(f"s{a}" for a in self.args)
        if self.op == "const":
            return f"s{self.out} = {self.const}"
        extra = f"{self.const}, " if self.const is not None else ""
        return f"s{self.out} = {self.op}({extra}{args})"


_LAST_INDEX: list = [None, None]  # (the symbols list, its index): one entry, kept alive


def _symbol_index(symbols) -> dict:
    """``{name: column}`` for a list of symbols (sympy's or :mod:`cuik.core.expr`'s),
    reused while the same list is passed (a propagator builds all its tapes from one list)."""
    if _LAST_INDEX[0] is not symbols or len(_LAST_INDEX[1]) != len(symbols):
        _LAST_INDEX[0], _LAST_INDEX[1] = symbols, {s.name: i for i, s in enumerate(symbols)}
    return _LAST_INDEX[1]


def _crossed(exprs: list) -> tuple[list, list]:
    """sympy expressions as nodes: ``(replacements, reduced)`` after sympy's ``cse``, each
    replacement ``(its symbol's node, its node)``."""
    import sympy as sp

    size = tree_size(exprs, CSE_MAX_NODES)
    if CSE_MIN_NODES < size <= CSE_MAX_NODES:
        replacements, reduced = sp.cse(exprs, optimizations=None)
    else:
        replacements, reduced = [], exprs
    taken = {s.name for s in set().union(*(e.free_symbols for e in exprs))} if exprs else set()
    nodes: dict = {}
    out = []
    for sym, sub in replacements:
        node = ex.from_sympy(sub, nodes)
        # the cse symbol's own name, unless a variable has it
        nodes[sym] = ex.symbol(sym.name if sym.name not in taken else f"{sym.name}__cse")
        out.append((nodes[sym], node))
    return out, [ex.from_sympy(e, nodes) for e in reduced]


class Tape:
    """A flat program computing several expressions of the variables.

    Parameters
    ----------
    exprs : sequence of expressions
        The outputs: nodes of :mod:`cuik.core.expr`, or sympy expressions.
    symbols : sequence of symbols
        The variables, in box order (slot ``i`` is variable ``i``), matched by name.

    Examples
    --------
    >>> x, y = ex.symbol("x"), ex.symbol("y")
    >>> t = Tape([x * y + x], [x, y])
    >>> lo, hi = t.forward(np.array([[1.0, 2.0]]), np.array([[2.0, 3.0]]))
    >>> float(lo[t.outputs[0]][0]) <= 3.0, float(hi[t.outputs[0]][0]) >= 8.0
    (True, True)
    """

    def __init__(self, exprs: Sequence, symbols: Sequence):
        self.nvars = len(symbols)
        self.instructions: list[Instruction] = []
        exprs = list(exprs)
        index = _symbol_index(symbols)
        self._nslots = self.nvars
        self._slot: dict = {}
        replacements: list = []
        if any(_is_sympy(e) for e in exprs):
            replacements, exprs = _crossed([e if _is_sympy(e) else ex.to_sympy(e) for e in exprs])
        free = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
        free |= set().union(*(e.free_symbols for _, e in replacements)) if replacements else set()
        # only the symbols the expressions read: a store of n equations in n unknowns
        # makes n tapes, and n² dictionary entries would dominate its compile time
        for s in free:
            if s.name in index:
                self._slot[s] = index[s.name]
        for sym, sub in replacements:
            self._slot[sym] = self._emit(sub)
        self.outputs = [self._emit(e) for e in exprs]
        self.used_vars = sorted({a for ins in self.instructions for a in ins.args if a < self.nvars}
                                | {o for o in self.outputs if o < self.nvars})

    def __str__(self) -> str:
        lines = [str(ins) for ins in self.instructions]
        lines.append("outputs: " + ", ".join(f"s{o}" for o in self.outputs))
        return "\n".join(lines)

    # -- compilation -----------------------------------------------------------
    def _new(self, op, args=(), const=None) -> int:
        out = self._nslots
        self._nslots += 1
        self.instructions.append(Instruction(op, out, tuple(args), const))
        return out

    def _const(self, value: ex.Expr) -> int:
        key = ("const", value)
        if key not in self._slot:
            self._slot[key] = self._new("const", const=enclose_number(value))
        return self._slot[key]

    def _emit(self, e: ex.Expr) -> int:
        slot = self._slot.get(e)
        if slot is not None:
            return slot
        # the arguments first, so that a deep expression is not compiled by deep recursion
        for node in ex._postorder(e)[:-1]:
            if node not in self._slot:
                self._slot[node] = self._compile(node)
        slot = self._compile(e)
        self._slot[e] = slot
        return slot

    def _compile(self, e: ex.Expr) -> int:
        """Emit the instructions of the node ``e`` (its arguments through :meth:`_emit`)."""
        op = e.op
        if op in ("num", "pi", "E"):
            return self._const(e)
        if op == "sym":
            raise ValueError(f"the variable {e.name!r} is not one of the tape's")
        if op == "add":
            return self._compile_add(e)
        if op == "mul":
            return self._compile_mul(e)
        if op == "pow":
            return self._compile_pow(e)
        if op in _FUNCTIONS:
            return self._new(op, (self._emit(e.args[0]),))
        if op in ("sinh", "cosh"):
            # (exp(u) ∓ exp(-u)) / 2 on one slot of u: written out, u would be copied
            # twice per level, and sinh(sinh(...)) would grow as 2^depth
            u = self._emit(e.args[0])
            both = (self._new("exp", (u,)), self._new("exp", (self._new("neg", (u,)),)))
            return self._new("scale", (self._new("sub" if op == "sinh" else "add", both),), 0.5)
        raise ValueError(f"cannot compile {e} ({op}) into interval operations")

    def _compile_add(self, e: ex.Expr) -> int:
        """``c + Σ ±t``: a chain of ``add``/``sub``, negative terms subtracted, not negated."""
        args = e.args
        coeff = args[0] if args[0].op == "num" else None
        slot = None
        for t in args[1:] if coeff is not None else args:
            c = t.args[0].value if t.op == "mul" and t.args[0].op == "num" else 1
            negative = c < 0
            s = self._emit(_negated(t) if negative else t)
            if slot is None:
                slot = self._new("neg", (s,)) if negative else s
            else:
                slot = self._new("sub" if negative else "add", (slot, s))
        if coeff is not None and coeff.value != 0:
            slot = self._new("add", (slot, self._const(coeff)))
        return slot

    def _product(self, factors) -> int | None:
        """A chain of ``mul`` over the factors (None for no factor)."""
        slot = None
        for f in factors:
            s = self._emit(f)
            slot = s if slot is None else self._new("mul", (slot, s))
        return slot

    def _compile_mul(self, e: ex.Expr) -> int:
        """``c · Π num / Π den``: one division by the product of the negative powers,
        and the coefficient as an exact ``scale`` when it is a double."""
        args = e.args
        coeff = args[0] if args[0].op == "num" else None
        factors = args[1:] if coeff is not None else args

        def inverse(f):  # b^(-n) as b^n, for a number n < 0
            return f.op == "pow" and f.args[1].op == "num" and f.args[1].value < 0

        num = [f for f in factors if not inverse(f)]
        den = [ex.power(f.args[0], ex.num(-f.args[1].value)) for f in factors if inverse(f)]
        slot = self._product(num)
        if den:
            if slot is None:
                slot = self._const(ex.num(1))
            slot = self._new("div", (slot, self._product(den)))
        if coeff is not None and coeff.value != 1:
            lo, hi = enclose_number(coeff)
            if lo == hi:
                slot = self._new("scale", (slot,), lo)
            else:
                slot = self._new("mul", (slot, self._const(coeff)))
        return slot

    def _compile_pow(self, e: ex.Expr) -> int:
        """``b^n`` (``sqr`` for n = 2), ``sqrt`` for ±1/2, else ``exp(e · log b)`` (b > 0)."""
        base, exponent = e.args
        b = self._emit(base)
        n = exponent.value if exponent.op == "num" else None
        if n is not None and n.denominator == 1:
            return self._integer_power(b, int(n))
        if n == Fraction(1, 2):
            return self._new("sqrt", (b,))
        if n == Fraction(-1, 2):
            return self._new("div", (self._const(ex.num(1)), self._new("sqrt", (b,))))
        logb = self._new("log", (b,))
        lo, hi = enclose_number(exponent) if n is not None else (None, None)
        if lo is not None and lo == hi:
            prod = self._new("scale", (logb,), lo)
        else:
            prod = self._new("mul", (logb, self._emit(exponent)))
        return self._new("exp", (prod,))

    def _integer_power(self, b: int, n: int) -> int:
        """``b^n`` for an integer ``n``: ``sqr`` for 2, one ``pow`` up to the engine's
        :data:`~cuik.core.kernel.MAX_EXPONENT`; beyond, ``b^n = (b^(n//2))² · b^(n mod 2)``
        and ``b^-n = 1 / b^n`` (sound, if less tight by the one product), so that every
        instruction is one the engine runs.

        Examples
        --------
        >>> x = ex.symbol("x")
        >>> [ins.op for ins in Tape([x ** (2 ** 63 + 1)], [x]).instructions if ins.op != "const"]
        ['pow', 'sqr', 'sqr', 'mul']
        """
        if n == 2:
            return self._new("sqr", (b,))
        if abs(n) <= kernel.MAX_EXPONENT:
            return self._new("pow", (b,), n)
        if n < 0:
            return self._new("div", (self._const(ex.num(1)), self._integer_power(b, -n)))
        square = self._new("sqr", (self._integer_power(b, n // 2),))
        return self._new("mul", (square, b)) if n % 2 else square

    # -- evaluation ------------------------------------------------------------
    def forward(self, lo: np.ndarray, hi: np.ndarray):
        """Evaluate every slot on a batch of boxes ``(B, n)``, compiled, in one call.

        Returns two arrays ``(nslots, B)`` indexed by slot (NaN for the variables the
        tape does not read), and sets ``self.forward_empty``: True for boxes where some
        partial operation (``sqrt`` of negatives, division by ``[0, 0]``…) had an empty
        result, None when the tape has no partial operation.
        """
        L, H, self.forward_empty = kernel.forward(kernel.program(self), lo, hi)
        return L, H


def tree_size(exprs: Sequence, cap: int) -> int:
    """The nodes of ``exprs`` (sympy's or :mod:`cuik.core.expr`'s) counted as trees (a
    shared subexpression once per use), up to ``cap + 1``.

    Examples
    --------
    >>> x, y = ex.symbol("x"), ex.symbol("y")
    >>> tree_size([x * y + 1], 100), tree_size([x * y + 1], 2)
    (5, 3)
    """
    exprs = list(exprs)
    if any(_is_sympy(e) for e in exprs):
        import sympy as sp

        n = 0
        for e in exprs:
            for _ in sp.preorder_traversal(e):
                n += 1
                if n > cap:
                    return n
        return n
    return ex.tree_size(exprs, cap)


def _negated(t: ex.Expr) -> ex.Expr:
    """``-t`` for a term ``t = c·r`` with a number ``c < 0`` first: ``r``, or ``(-c)·r``
    (sympy's order kept: not rebuilt by the folding builders)."""
    c, rest = t.args[0].value, t.args[1:]
    if c == -1:
        return rest[0] if len(rest) == 1 else ex.Expr("mul", rest)
    return ex.Expr("mul", (ex.num(-c), *rest))
