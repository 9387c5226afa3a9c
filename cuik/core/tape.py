"""sympy expressions compiled into a flat tape of interval operations.

After common-subexpression elimination (``sympy.cse``, for expressions of at
most :data:`CSE_MAX_NODES` nodes), every node of the
expression DAG becomes one instruction ``(op, arguments)`` on a numbered slot;
slots ``0 … n-1`` are the variables. :meth:`Tape.forward` evaluates every slot on
a batch of boxes; :meth:`Tape.backward` walks the instructions in reverse and
projects each result back onto its arguments (HC4-revise). Because the tape is a
topological order of the DAG, a shared subexpression is projected only after all
its users have narrowed it.

The tape is printable (``str(tape)``) so that what the solver runs can be read.

References
----------
F. Benhamou, F. Goualard, L. Granvilliers, J.-F. Puget, "Revising hull and box
consistency", ICLP 1999 (HC4).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np
import sympy as sp

from . import interval as iv
from . import kernel

#: instruction names and their arity (``const`` and ``var`` are leaves)
UNARY = ("neg", "sqr", "pow", "sqrt", "exp", "log", "sin", "cos", "tan", "abs", "scale")
BINARY = ("add", "sub", "mul", "div")
#: instructions whose result can be empty on a non-empty argument
PARTIAL = frozenset({"sqrt", "log", "div", "pow"})


#: the most nodes (counted as a tree) on which a tape runs ``sympy.cse``: its search for
#: common sub-sums and sub-products grows with the square of the size (8,000 nodes: 3 s).
#: Beyond, identical subexpressions are still emitted once (every node is memoised).
CSE_MAX_NODES = 5000
#: ... nor on expressions this small (nothing to share; sympy's cse costs ~0.3 ms a call)
CSE_MIN_NODES = 6

#: the sympy functions of one argument the tape knows, by instruction name
_FUNCTIONS = {sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.exp: "exp", sp.log: "log", sp.Abs: "abs"}


def enclose_number(value: sp.Expr) -> tuple[float, float]:
    """A float interval holding the exact real ``value`` (a sympy number or constant).

    Integers and floats exactly representable stay points; a rational such as
    the decimal ``0.4077`` (parsed exactly) gets the two floats around it.
    """
    if value.is_Integer and abs(int(value)) < 2 ** 53:
        v = float(int(value))
        return v, v
    if value.is_Rational:
        frac = Fraction(int(value.p), int(value.q))
        try:
            v = float(frac)
        except OverflowError:  # beyond the float range
            big = float(np.finfo(float).max)
            return (big, iv.INF) if frac > 0 else (-iv.INF, -big)
        if Fraction(v) == frac:
            return v, v
        return (float(iv.down(v)), v) if Fraction(v) > frac else (v, float(iv.up(v)))
    if value.is_Float:
        v = float(value)
        if Fraction(v) == Fraction(str(sp.Rational(value))):
            return v, v
    v = float(sp.N(value, 30))
    return float(iv.down(v)), float(iv.up(v))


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
    """``{symbol: column}`` for a list of symbols, reused while the same list is passed
    (a propagator builds all its tapes from one list)."""
    if _LAST_INDEX[0] is not symbols or len(_LAST_INDEX[1]) != len(symbols):
        _LAST_INDEX[0], _LAST_INDEX[1] = symbols, {s: i for i, s in enumerate(symbols)}
    return _LAST_INDEX[1]


class Tape:
    """A flat program computing several sympy expressions of the variables.

    Parameters
    ----------
    exprs : sequence of sympy expressions
        The outputs.
    symbols : sequence of sympy symbols
        The variables, in box order (slot ``i`` is variable ``i``).

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> t = Tape([x * y + x], [x, y])
    >>> lo, hi = t.forward(np.array([[1.0, 2.0]]), np.array([[2.0, 3.0]]))
    >>> float(lo[t.outputs[0]][0]) <= 3.0, float(hi[t.outputs[0]][0]) >= 8.0
    (True, True)
    """

    def __init__(self, exprs: Sequence[sp.Expr], symbols: Sequence[sp.Symbol]):
        self.nvars = len(symbols)
        self.instructions: list[Instruction] = []
        exprs = list(exprs)
        index = _symbol_index(symbols)
        free = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
        # only the symbols the expressions read: a store of n equations in n unknowns
        # makes n tapes, and n² dictionary entries would dominate its compile time
        self._slot: dict[sp.Basic, int] = {s: index[s] for s in free if s in index}
        self._nslots = self.nvars
        size = tree_size(exprs, CSE_MAX_NODES)
        if CSE_MIN_NODES < size <= CSE_MAX_NODES:
            replacements, reduced = sp.cse(exprs, optimizations=None)
        else:
            replacements, reduced = [], exprs
        for sym, sub in replacements:
            self._slot[sym] = self._emit(sub)
        self.outputs = [self._emit(e) for e in reduced]
        self._const_slots = frozenset(ins.out for ins in self.instructions if ins.op == "const")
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

    def _const(self, value) -> int:
        key = ("const", value)
        if key not in self._slot:
            self._slot[key] = self._new("const", const=enclose_number(value))
        return self._slot[key]

    def _emit(self, e: sp.Expr) -> int:
        if e in self._slot:
            return self._slot[e]
        slot = self._compile(e)
        self._slot[e] = slot
        return slot

    def _compile(self, e: sp.Expr) -> int:
        """Emit the instructions of the node ``e`` (its arguments through :meth:`_emit`)."""
        if e.is_Number or e.is_NumberSymbol:
            return self._const(e)
        if e.is_Add:
            return self._compile_add(e)
        if e.is_Mul:
            return self._compile_mul(e)
        if e.is_Pow:
            return self._compile_pow(e)
        name = _FUNCTIONS.get(e.func)
        if name is not None and len(e.args) == 1:
            return self._new(name, (self._emit(e.args[0]),))
        if e.func in (sp.sinh, sp.cosh) and len(e.args) == 1:
            # (exp(u) ∓ exp(-u)) / 2 on one slot of u: written out in sympy, u would be copied
            # twice per level, and sinh(sinh(...)) would grow as 2^depth
            u = self._emit(e.args[0])
            both = (self._new("exp", (u,)), self._new("exp", (self._new("neg", (u,)),)))
            return self._new("scale", (self._new("sub" if e.func is sp.sinh else "add", both),), 0.5)
        raise ValueError(f"cannot compile {e!r} ({e.func.__name__}) into interval operations")

    def _compile_add(self, e: sp.Expr) -> int:
        """``c + Σ ±t``: a chain of ``add``/``sub``, negative terms subtracted, not negated."""
        coeff, terms = e.as_coeff_add()
        slot = None
        for t in terms:
            c, _ = t.as_coeff_Mul()
            negative = c.is_Number and c < 0
            s = self._emit(_negated(t, c) if negative else t)
            if slot is None:
                slot = self._new("neg", (s,)) if negative else s
            else:
                slot = self._new("sub" if negative else "add", (slot, s))
        if coeff != 0:
            slot = self._new("add", (slot, self._const(coeff)))
        return slot

    def _product(self, factors) -> int | None:
        """A chain of ``mul`` over the factors (None for no factor)."""
        slot = None
        for f in factors:
            s = self._emit(f)
            slot = s if slot is None else self._new("mul", (slot, s))
        return slot

    def _compile_mul(self, e: sp.Expr) -> int:
        """``c · Π num / Π den``: one division by the product of the negative powers,
        and the coefficient as an exact ``scale`` when it is a double."""
        coeff, factors = e.as_coeff_mul()
        num = [f for f in factors if not (f.is_Pow and f.exp.is_Number and f.exp < 0)]
        den = [f.base ** (-f.exp) for f in factors if f.is_Pow and f.exp.is_Number and f.exp < 0]
        slot = self._product(num)
        if den:
            if slot is None:
                slot = self._const(sp.Integer(1))
            slot = self._new("div", (slot, self._product(den)))
        if coeff != 1:
            lo, hi = enclose_number(coeff)
            if lo == hi:
                slot = self._new("scale", (slot,), lo)
            else:
                slot = self._new("mul", (slot, self._const(coeff)))
        return slot

    def _compile_pow(self, e: sp.Expr) -> int:
        """``b^n`` (``sqr`` for n = 2), ``sqrt`` for ±1/2, else ``exp(e · log b)`` (b > 0)."""
        base, ex = e.args
        b = self._emit(base)
        if ex.is_Integer:
            n = int(ex)
            return self._new("sqr", (b,)) if n == 2 else self._new("pow", (b,), n)
        if ex == sp.Rational(1, 2):
            return self._new("sqrt", (b,))
        if ex == sp.Rational(-1, 2):
            return self._new("div", (self._const(sp.Integer(1)), self._new("sqrt", (b,))))
        # emitted as instructions: sympy would fold exp(e log b) straight back into b^e
        logb = self._new("log", (b,))
        lo, hi = enclose_number(ex) if ex.is_Number else (None, None)
        if lo is not None and lo == hi:
            prod = self._new("scale", (logb,), lo)
        else:
            prod = self._new("mul", (logb, self._emit(ex)))
        return self._new("exp", (prod,))

    # -- evaluation ------------------------------------------------------------
    def forward(self, lo: np.ndarray, hi: np.ndarray):
        """Evaluate every slot on a batch of boxes ``(B, n)``.

        Returns two lists of arrays (or floats for constants) indexed by slot, and
        sets ``self.forward_empty``: True for boxes where some partial operation
        (``sqrt`` of negatives, division by ``[0, 0]``…) had an empty result.
        On the compiled path (:mod:`cuik.core.kernel`) the two are arrays
        ``(nslots, B)``, indexed by slot the same way, computed in one call.
        """
        prog = kernel.program(self)
        if prog is not None:
            L, H, self.forward_empty = kernel.forward(prog, lo, hi)
            return L, H
        L: list = [None] * self._nslots
        H: list = [None] * self._nslots
        for i in self.used_vars:  # only the variables read: a store may hold thousands
            L[i], H[i] = lo[:, i], hi[:, i]
        empty = None
        for ins in self.instructions:
            op, a = ins.op, ins.args
            if op == "const":
                L[ins.out], H[ins.out] = ins.const
                continue
            if op in BINARY:
                f = _FORWARD2[op]
                r = f(L[a[0]], H[a[0]], L[a[1]], H[a[1]])
            elif op == "scale":
                r = iv.scale(ins.const, L[a[0]], H[a[0]])
            elif op == "pow":
                r = iv.pow_int(L[a[0]], H[a[0]], ins.const)
            else:
                r = _FORWARD1[op](L[a[0]], H[a[0]])
            L[ins.out], H[ins.out] = r
            if op in PARTIAL:
                bad = r[0] > r[1]
                empty = bad if empty is None else (empty | bad)
        self.forward_empty = empty
        return L, H

    def backward(self, L: list, H: list, B: int):
        """Project every instruction, in reverse, onto its arguments (in place).

        Expects the output slots already intersected with their target values.
        Returns a boolean array ``(B,)``: True where some slot became empty.
        """
        empty = np.zeros(B, dtype=bool)
        for ins in reversed(self.instructions):
            op, a, o = ins.op, ins.args, ins.out
            if op == "const":
                continue
            zl, zh = L[o], H[o]
            if op in BINARY:
                x, y = a
                nxl, nxh, nyl, nyh = _BACKWARD2[op](zl, zh, L[x], H[x], L[y], H[y])
                if x not in self._const_slots:
                    L[x], H[x] = nxl, nxh
                    np.logical_or(empty, nxl > nxh, out=empty)
                if y not in self._const_slots:
                    L[y], H[y] = iv.intersect(L[y], H[y], nyl, nyh) if x == y else (nyl, nyh)
                    np.logical_or(empty, L[y] > H[y], out=empty)
                continue
            (x,) = a
            if op == "scale":
                r = iv.bwd_scale(ins.const, zl, zh, L[x], H[x])
            elif op == "pow":
                r = iv.bwd_pow_int(zl, zh, L[x], H[x], ins.const)
            else:
                r = _BACKWARD1[op](zl, zh, L[x], H[x])
            L[x], H[x] = r
            np.logical_or(empty, r[0] > r[1], out=empty)
        return empty


def tree_size(exprs: Sequence[sp.Expr], cap: int) -> int:
    """The nodes of ``exprs`` counted as trees (a shared subexpression once per use),
    up to ``cap + 1``.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> tree_size([x * y + 1], 100), tree_size([x * y + 1], 2)
    (5, 3)
    """
    n = 0
    for e in exprs:
        for _ in sp.preorder_traversal(e):
            n += 1
            if n > cap:
                return n
    return n


def _negated(t: sp.Expr, c: sp.Expr) -> sp.Expr:
    """``-t`` for a term ``t = c·r`` with ``c < 0``, without sympy's evaluation when the
    coefficient comes first (as it does in sympy's products): ``r``, or ``(-c)·r``."""
    if t.is_Mul and t.args[0] == c:
        rest = t.args[1:]
        if c == -1:
            return rest[0] if len(rest) == 1 else sp.Mul._from_args(rest, t.is_commutative)
        return sp.Mul._from_args((-c, *rest), t.is_commutative)
    return -t


_FORWARD2 = {"add": iv.add, "sub": iv.sub, "mul": iv.mul, "div": iv.div}
_FORWARD1 = {"neg": iv.neg, "sqr": iv.sqr, "sqrt": iv.sqrt, "exp": iv.exp, "log": iv.log,
             "sin": iv.sin, "cos": iv.cos, "tan": iv.tan, "abs": iv.abs_}
_BACKWARD2 = {"add": iv.bwd_add, "sub": iv.bwd_sub, "mul": iv.bwd_mul, "div": iv.bwd_div}
_BACKWARD1 = {"neg": iv.bwd_neg, "sqr": iv.bwd_sqr, "sqrt": iv.bwd_sqrt, "exp": iv.bwd_exp,
              "log": iv.bwd_log, "sin": iv.bwd_sin, "cos": iv.bwd_cos, "tan": iv.bwd_tan,
              "abs": iv.bwd_abs}
