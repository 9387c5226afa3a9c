"""Proofs that inequalities hold on a whole box.

An inequality ``g(x) <= 0`` holds at every point of a box ``X`` when the forward
interval evaluation of ``g`` over ``X`` has an upper bound ``<= 0`` and every
partial operation of ``g`` (``sqrt``, ``log``, a division, a negative power)
is defined on all of its argument's interval: then ``g(x) <= 0`` for every
``x ∈ X``, rounded outward. A box where every inequality is proved needs them no
more: the solver does not hold their variables to epsilon there, and a
cluster certified by interval Newton for the equations is reported certified
only when every inequality is proved on its certified box.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .tape import Tape


class InequalityCheck:
    """Which inequalities ``g_k(x) <= 0`` are proved to hold on every point of a box.

    Parameters
    ----------
    exprs : sequence of expressions (sympy's or :mod:`cuik.core.expr`'s)
        The ``g_k`` (each inequality is ``g_k <= 0``).
    symbols : sequence of symbols (of the same kind)
        All store variables, in box order.

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> check = InequalityCheck([x**2 + y**2 - 4, sp.sqrt(x) - 2], [x, y])
    >>> lo, hi = np.array([[0.0, 0.0], [-1.0, 0.0]]), np.array([[1.0, 1.0], [1.0, 1.0]])
    >>> check.proved(lo, hi)     # sqrt is not defined on all of [-1, 1]: not proved there
    array([[ True,  True],
           [ True, False]])
    >>> check.holds(lo, hi)
    array([ True, False])
    """

    def __init__(self, exprs: Sequence, symbols: Sequence):
        self.exprs = list(exprs)
        self.tape = Tape(self.exprs, symbols)
        index = {s.name: j for j, s in enumerate(symbols)}
        #: the store columns each inequality reads
        self.columns = [np.array(sorted(index[s.name] for s in e.free_symbols if s.name in index), dtype=int)
                        for e in self.exprs]
        # the partial operations, (argument slot, kind), whose domain must hold their
        # argument's interval, and for each inequality the ones its expression uses
        self._partial = []
        args_of = {}
        for ins in self.tape.instructions:
            args_of[ins.out] = ins.args
            if ins.op in ("sqrt", "log"):
                self._partial.append((ins.out, ins.args[0], ins.op))
            elif ins.op == "div":
                self._partial.append((ins.out, ins.args[1], "nonzero"))
            elif ins.op == "pow" and isinstance(ins.const, int) and ins.const < 0:
                self._partial.append((ins.out, ins.args[0], "nonzero"))
        self._uses = []
        for root in self.tape.outputs:
            seen, todo = set(), [root]
            while todo:
                slot = todo.pop()
                if slot not in seen:
                    seen.add(slot)
                    todo.extend(args_of.get(slot, ()))
            self._uses.append([k for k, (out, _, _) in enumerate(self._partial) if out in seen])

    @classmethod
    def from_store(cls, store) -> "InequalityCheck | None":
        """The check of a store's inequalities with unknowns; None if it has none."""
        exprs = [e.expr for e in store.inequalities() if e.expr.free_symbols]
        return cls(exprs, store.symbols) if exprs else None

    def proved(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """A boolean array ``(B, m)``: inequality ``k`` is proved on box ``b``."""
        lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
        B = lo.shape[0]
        with np.errstate(all="ignore"):
            L, H = self.tape.forward(lo, hi)
            defined = []
            for _, slot, kind in self._partial:  # each partial operation defined on the whole box
                a, b = np.broadcast_to(L[slot], (B,)), np.broadcast_to(H[slot], (B,))
                if kind == "sqrt":
                    defined.append(a >= 0)
                elif kind == "log":
                    defined.append(a > 0)
                else:
                    defined.append((a > 0) | (b < 0))
            out = np.empty((B, len(self.exprs)), dtype=bool)
            for k, root in enumerate(self.tape.outputs):
                ok = np.broadcast_to(H[root], (B,)) <= 0.0   # NaN compares False: not proved
                for u in self._uses[k]:
                    ok = ok & defined[u]
                out[:, k] = ok
        return out

    def holds(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """A boolean array ``(B,)``: every inequality is proved on box ``b``."""
        return np.all(self.proved(lo, hi), axis=1)

    def settled(self, lo: np.ndarray, hi: np.ndarray, epsilon: float) -> np.ndarray:
        """A boolean array ``(B,)``: every inequality is proved on the box or reads
        only variables narrower than ``epsilon`` there (none of them asks for more
        bisection)."""
        w = np.atleast_2d(hi) - np.atleast_2d(lo)
        proved = self.proved(lo, hi)
        ok = np.ones(w.shape[0], dtype=bool)
        for k, cols in enumerate(self.columns):
            ok &= proved[:, k] | np.all(w[:, cols] <= epsilon, axis=1)
        return ok
