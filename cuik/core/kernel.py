"""The compiled engine's Python side: a tape as data, run by code compiled at install.

A :class:`~cuik.core.tape.Tape` becomes a :class:`Program` — arrays of opcodes,
argument slots and constants — and the C++ engine (:mod:`cuik.core._engine`, wrapped by
:mod:`cuik.core.kernel_ops`, compiled once by ``pip install .``) runs any program over a
batch of boxes in one call. The engine is the package's one implementation of these
algorithms; their naive numpy twins are the tests' reference
(``tests/helpers/reference_engine.py``, ``reference_search.py``, ``se2_reference.py``):

=====================  ===================================================  ==========================
entry point            computes                                             called by
=====================  ===================================================  ==========================
:func:`forward`        every slot over the boxes                            :meth:`Tape.forward`
:func:`backward`       the reverse projections (HC4-revise)                 (tests)
:func:`contract`       forward, roots ``∩`` targets, backward, write-back   :meth:`HC4Contractor.contract`
:func:`propagate`      HC4 of many contractors to a fixpoint                :meth:`Propagator.run`
:func:`shave`          CID shaving                                          :class:`~cuik.core.cid.CIDShaving`
:func:`newton`         one interval Newton step                             :meth:`Krawczyk.contract`
:func:`search`         the whole depth-first branch-and-prune               :class:`cuik.core.solver.Solver`
=====================  ===================================================  ==========================

The program of a tape, on *compact* slots (the variables the tape reads first, then
one slot per instruction)::

    code[i] = (op, out, x, y)      op an opcode of kernel_ops.OPCODES; y = -1 if unary
    ipar[i] = n                    the exponent of ``pow``
    fpar[i] = (lo, hi)             the enclosure of ``const``; (c, c) for ``scale``

Every operation of the tape is compiled (``const neg sqr pow sqrt exp log sin cos tan
abs scale add sub mul div``); an integer power beyond the engine's 62-bit exponents is
written by the tape as squares of smaller ones, so no tape has an instruction the engine
cannot run (:class:`Unsupported` guards the encoding all the same, at compile time).

**The engine is required.** Where it cannot be imported (a source tree never installed),
the first use raises an :class:`ImportError` saying to reinstall (:func:`require`); there
is no fallback.

**Rigor.** The compiled operations are a line-by-line port of the numpy interval
arithmetic (``tests/helpers/reference_interval.py``); results built from ``+ - · / √``
are bit-identical to it, and the transcendental functions carry a wider margin, so that
their enclosures contain numpy's (see :mod:`cuik.core.kernel_ops`).
``tests/core/test_kernel.py`` and ``tests/core/test_engine.py`` check both against the
reference on random expressions, random boxes, every pair of special values and
planted roots.

Examples
--------
>>> import sympy as sp
>>> from cuik.core.tape import Tape
>>> x, y = sp.symbols("x y")
>>> p = Program.of(Tape([x * y - 6], [x, y]))
>>> p.code.tolist()        # s2 = s0·s1, s3 = -6, s4 = s2 + s3 (compact slots: s0 = x, s1 = y)
[[14, 2, 0, 1], [0, 3, -1, -1], [12, 4, 2, 3]]
>>> lo, hi = contract(p, np.array([[2.0, 0.0]]), np.array([[3.0, 10.0]]))
>>> float(lo[0, 1]), float(hi[0, 1])   # x·y = 6, x ∈ [2, 3]: y ∈ [2, 3] (rounded outward)
(1.9999999999999996, 3.000000000000001)
"""

from __future__ import annotations

import numpy as np


class Unsupported(ValueError):
    """An instruction the engine does not run, found when a tape is compiled into a
    :class:`Program` (a tape of :class:`~cuik.core.tape.Tape` has none: it writes an
    exponent beyond :data:`MAX_EXPONENT` as squares of smaller powers)."""


#: the instructions whose result can be empty on a non-empty argument
PARTIAL = frozenset({"sqrt", "log", "div", "pow"})

#: the largest ``|n|`` of an integer power the engine runs as one ``pow`` instruction
MAX_EXPONENT = 2 ** 62 - 1


class Program:
    """A tape encoded as arrays for the compiled interpreter.

    Parameters
    ----------
    instructions : sequence of :class:`~cuik.core.tape.Instruction`
        In order; slots ``0 … nvars-1`` are the variables.
    nvars : int
        The number of variables (box columns) of the tape's store.
    outputs : sequence of int
        The output slots.

    Attributes
    ----------
    code : int64 array (m, 4)
        ``(op, out, x, y)`` per instruction, on compact slots (``y = -1`` if unary).
    ipar : int64 array (m,)
        The exponent of ``pow`` (0 elsewhere).
    fpar : float64 array (m, 2)
        ``(lo, hi)`` of ``const``, ``(c, c)`` of ``scale`` (0 elsewhere).
    var_cols : int64 array (u,)
        The box column of each compact variable slot ``0 … u-1`` (the variables read).
    full_index : int64 array (c,)
        The tape slot of each compact slot.
    is_const : bool array (c,)
        The compact slots holding constants (never written by a binary projection).
    outputs : int64 array
        The output slots, compact.
    nslots : int
        The number of tape slots.
    partial : bool
        Whether some instruction (``sqrt log div pow``) can be empty on a non-empty argument.

    Raises
    ------
    Unsupported
        For an instruction the interpreter does not know.
    """

    def __init__(self, instructions, nvars: int, outputs):
        from . import kernel_ops as ko

        instructions = list(instructions)
        used = sorted({a for ins in instructions for a in ins.args if a < nvars}
                      | {o for o in outputs if o < nvars})
        compact = {v: j for j, v in enumerate(used)}
        for ins in instructions:
            compact[ins.out] = len(compact)
        m = len(instructions)
        code = np.full((m, 4), -1, dtype=np.int64)
        ipar = np.zeros(m, dtype=np.int64)
        fpar = np.zeros((m, 2), dtype=np.float64)
        const = np.zeros(len(compact), dtype=np.bool_)
        partial = False
        for i, ins in enumerate(instructions):
            op = ko.OPCODES.get(ins.op)
            arity = 0 if op == ko.CONST else (2 if op is not None and op >= ko.ADD else 1)
            if op is None or len(ins.args) != arity:
                raise Unsupported(f"instruction {ins}")
            code[i, 0], code[i, 1] = op, compact[ins.out]
            for k, a in enumerate(ins.args):
                code[i, 2 + k] = compact[a]
            if op == ko.CONST:
                fpar[i] = [float(ins.const[0]), float(ins.const[1])]
                const[compact[ins.out]] = True
            elif op == ko.SCALE:
                fpar[i] = float(ins.const)
            elif op == ko.POW:
                n = int(ins.const)
                if abs(n) > MAX_EXPONENT:
                    raise Unsupported(f"exponent {n} beyond the engine's {MAX_EXPONENT}")
                ipar[i] = n
            partial |= ins.op in PARTIAL
        self.code, self.ipar, self.fpar, self.is_const = code, ipar, fpar, const
        self.var_cols = np.array(used, dtype=np.int64)
        self.full_index = np.array(sorted(compact, key=compact.get), dtype=np.int64)
        self.outputs = np.array([compact[o] for o in outputs], dtype=np.int64)
        self.nslots = max([nvars] + [ins.out + 1 for ins in instructions])
        self.partial = partial
        self._targets: dict = {}
        self._native = None

    @property
    def native(self):
        """The engine's forward program (``code, ipar, fpar, var_cols, outputs``), built once:
        what :func:`newton` and :func:`search` take for the Jacobian and ``F``."""
        if self._native is None:
            from . import kernel_ops as ko

            self._native = ko._engine.forward_program(self.code, self.ipar, self.fpar, self.var_cols, self.outputs)
        return self._native

    def __getstate__(self):
        # the engine's copy is not picklable (a store with its tapes travels to Dask
        # workers): it is built again from the arrays on first use
        return {**self.__dict__, "_native": None}

    def targets(self, targets=None) -> np.ndarray:
        """The targets of the outputs as a float array ``(len(outputs), 2)`` (kept per value).

        ``None``: every output ``= 0``.
        """
        key = None if targets is None else tuple((float(a), float(b)) for a, b in targets)
        t = self._targets.get(key)
        if t is None:
            t = np.zeros((len(self.outputs), 2)) if key is None else np.array(key, dtype=np.float64).reshape(-1, 2)
            if t.shape != (len(self.outputs), 2):
                raise ValueError(f"{len(t)} targets for {len(self.outputs)} outputs")
            self._targets[key] = t
        return t

    @classmethod
    def of(cls, tape) -> Program:
        """The program of a :class:`~cuik.core.tape.Tape`."""
        return cls(tape.instructions, tape.nvars, tape.outputs)


# -- the engine -----------------------------------------------------------------------------

def require():
    """The compiled engine :mod:`cuik.core._engine`; an :class:`ImportError` of one line
    when it cannot be imported (a source tree never installed), saying how to build it.

    Every entry point of this module needs it: there is no other implementation.
    """
    from . import kernel_ops as ko

    if ko._engine is None:
        raise ImportError(f"the compiled engine cuik.core._engine cannot be imported ({ko.IMPORT_ERROR}): "
                          "reinstall cuik with `pip install .`")
    return ko._engine


def program(tape) -> Program:
    """The compiled program of ``tape``, built once and kept on it.

    Raises
    ------
    ImportError
        Where the engine is not built (:func:`require`).
    Unsupported
        For an instruction the engine does not run (a tape built by
        :class:`~cuik.core.tape.Tape` has none).
    """
    p = getattr(tape, "_kernel_program", None)
    if p is None:
        require()
        p = tape._kernel_program = Program.of(tape)
    return p


# -- entry points ----------------------------------------------------------------------------

def _as_input(a):
    """``a`` as a C-contiguous, writable float64 array (one compiled specialization)."""
    a = np.asarray(a)
    if a.dtype != np.float64 or not a.flags.c_contiguous or not a.flags.writeable:
        a = np.array(a, dtype=np.float64, order="C")
    return a


def forward(prog: Program, lo, hi):
    """Evaluate every slot of ``prog`` on a batch of boxes ``(B, n)``.

    Returns
    -------
    L, H : float arrays (nslots, B)
        Slot values by tape slot (``L[s]`` as in :meth:`Tape.forward`; NaN for the
        variables the tape does not read).
    empty : bool array (B,) or None
        Where a partial operation had an empty result; None if the tape has none.
    """
    from . import kernel_ops as ko

    L, H, empty = ko.run_forward(prog.code, prog.ipar, prog.fpar, prog.var_cols, prog.full_index,
                                 prog.nslots, _as_input(lo), _as_input(hi))
    return L, H, (empty if prog.partial else None)


def backward(prog: Program, L, H):
    """Project every instruction of ``prog``, in reverse, onto its arguments.

    ``L, H`` are the slot values ``(nslots, B)`` by tape slot (as :func:`forward`
    returns them, the outputs already intersected with their targets); they are
    narrowed in place when they are C-contiguous float64 arrays, else copied.

    Returns
    -------
    L, H : float arrays (nslots, B)
        The narrowed slots.
    empty : bool array (B,)
        Where some slot became empty.
    """
    from . import kernel_ops as ko

    L, H = _as_input(L), _as_input(H)
    empty = ko.run_backward(prog.code, prog.ipar, prog.fpar, prog.is_const, prog.full_index, L, H)
    return L, H, empty


def contract(prog: Program, lo, hi, targets=None):
    """HC4 on a batch of boxes ``(B, n)``, in place: each output of ``prog`` in its target.

    Exactly :meth:`HC4Contractor.contract` (forward, each root ``∩`` its target,
    backward, ``x ← x ∩ [x]_tape``; boxes proved empty get ``[+inf, -inf]`` on the
    variables the tape reads). ``targets``: one ``(lo, hi)`` per output, ``(0, 0)``
    (an equation, the default) or ``(-inf, 0)`` (an inequality ``f <= 0``).
    Returns ``lo, hi`` (the same arrays).
    """
    from . import kernel_ops as ko

    t = prog.targets(targets)
    clo, chi = _as_input(lo), _as_input(hi)
    ko.run_contract(prog.code, prog.ipar, prog.fpar, prog.is_const, prog.var_cols, prog.outputs, t, clo, chi)
    if clo is not lo:
        lo[...] = clo
    if chi is not hi:
        hi[...] = chi
    return lo, hi


# -- fused contractors: propagation, shaving and Newton in one call per batch -----------------

class FusedProgram:
    """A propagator's HC4 contractors as one compiled program (see :mod:`cuik.core.kernel_ops`).

    The per-box fixpoint (:func:`propagate`) and CID shaving (:func:`shave`) then run
    without a Python call per contractor: one call per batch.

    Parameters
    ----------
    programs : sequence of :class:`Program`
        One per contractor, in the propagator's order.
    targets : sequence of float arrays ``(outputs, 2)``
        Each contractor's output targets.
    nvars : int
        The box columns.
    """

    def __init__(self, programs, targets, nvars: int):
        K = len(programs)
        cat = lambda parts, dtype, shape=(0,): (np.concatenate(parts).astype(dtype) if parts  # noqa: E731
                                                else np.zeros(shape, dtype=dtype))
        ptr = lambda sizes: np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)  # noqa: E731
        code = cat([p.code for p in programs], np.int64, (0, 4))
        ipar = cat([p.ipar for p in programs], np.int64)
        fpar = cat([p.fpar for p in programs], np.float64, (0, 2))
        is_const = cat([p.is_const for p in programs], np.bool_)
        var_cols = cat([p.var_cols for p in programs], np.int64)
        outputs = cat([p.outputs for p in programs], np.int64)
        tgt = cat(list(targets), np.float64, (0, 2))
        readers = [[] for _ in range(nvars)]
        for k, p in enumerate(programs):
            for v in p.var_cols.tolist():
                readers[v].append(k)
        self.arrays = (code, ipar, fpar, is_const, var_cols, outputs, tgt,
                       ptr([len(p.code) for p in programs]), ptr([len(p.is_const) for p in programs]),
                       ptr([len(p.var_cols) for p in programs]), ptr([len(p.outputs) for p in programs]),
                       ptr([len(r) for r in readers]), np.array([k for r in readers for k in r], dtype=np.int64),
                       np.arange(K, dtype=np.int64))
        self.everything = self.arrays[13]
        self.nvars = nvars
        self._native = None

    @property
    def native(self):
        """The engine's copy of :attr:`arrays` (built once, on first use)."""
        if self._native is None:
            from . import kernel_ops as ko

            self._native = ko._engine.fused(*self.arrays)
        return self._native

    def __getstate__(self):
        return {**self.__dict__, "_native": None}  # as Program's

    def readers(self, v: int) -> np.ndarray:
        """The contractors that read box column ``v``."""
        rptr, ridx = self.arrays[11], self.arrays[12]
        return ridx[rptr[v]:rptr[v + 1]]


def _is_hc4(c) -> bool:
    """Whether the contractor ``c`` is an HC4 one the engine runs (a tape and targets)."""
    return getattr(c, "tape", None) is not None and hasattr(c, "targets")


def _fuse(contractors, nvars: int) -> FusedProgram:
    programs, targets = [], []
    for c in contractors:
        prog = program(c.tape)
        programs.append(prog)
        targets.append(prog.targets(None if getattr(c, "equalities_only", False) else c.targets))
    return FusedProgram(programs, targets, nvars)


def fused(contractors, nvars: int) -> FusedProgram | None:
    """The :class:`FusedProgram` of ``contractors`` when every one of them is an HC4
    contractor (a tape the engine runs); None when there is none, or some contractor
    lives in Python (:meth:`cuik.core.propagate.Propagator.run` composes them then)."""
    if not contractors or not all(_is_hc4(c) for c in contractors):
        return None
    return _fuse(contractors, nvars)


def _agenda(fp: FusedProgram, agenda) -> np.ndarray:
    return fp.everything if agenda is None else np.asarray(list(agenda), dtype=np.int64)


def propagate(fp: FusedProgram, lo, hi, agenda=None, max_steps: int = 1000, ratio: float = 0.1):
    """HC4 of the fused contractors to a fixpoint on every box ``(B, n)``, in place.

    As :meth:`cuik.core.propagate.Propagator.run`, box by box (``max_steps`` per box).
    Returns ``(lo, hi, steps)``.
    """
    from . import kernel_ops as ko

    clo, chi = _as_input(lo), _as_input(hi)
    steps = ko.run_propagate(fp.native, _agenda(fp, agenda), int(max_steps), float(ratio), clo, chi)
    if clo is not lo:
        lo[...] = clo
    if chi is not hi:
        hi[...] = chi
    return lo, hi, int(steps)


def shave(fp: FusedProgram, lo, hi, columns, slices: int, max_steps: int = 1000, ratio: float = 0.1):
    """CID shaving along ``columns`` with ``slices`` slices each, on every box, in place
    (see :func:`cuik.core.kernel_ops.run_shave`). Returns ``(lo, hi, steps)``."""
    from . import kernel_ops as ko

    clo, chi = _as_input(lo), _as_input(hi)
    steps = ko.run_shave(fp.native, np.asarray(columns, dtype=np.int64), int(slices), int(max_steps),
                         float(ratio), clo, chi)
    if clo is not lo:
        lo[...] = clo
    if chi is not hi:
        hi[...] = chi
    return lo, hi, int(steps)


def newton(j_prog: Program, rows, cols, f_prog: Program, gauss_seidel: bool, max_cond: float, lo, hi):
    """One interval Newton step on every box ``(B, n)`` (see :func:`cuik.core.kernel_ops.run_newton`).

    Returns
    -------
    lo, hi : arrays ``(B, n)``
        New arrays: the contracted boxes (``[+inf, -inf]`` rows: proved empty).
    certified : bool array ``(B,)``
    jacobian : pair of arrays ``(B, n, n)``
        ``J(X)`` of the input boxes.
    """
    from . import kernel_ops as ko

    B, n = lo.shape
    nlo, nhi = np.array(lo, dtype=np.float64, order="C"), np.array(hi, dtype=np.float64, order="C")
    jl, jh = np.empty((B, n, n)), np.empty((B, n, n))
    certified = np.zeros(B, dtype=np.bool_)
    ko.run_newton(j_prog.native, f_prog.native, rows, cols, bool(gauss_seidel), float(max_cond),
                  nlo, nhi, jl, jh, certified)
    return nlo, nhi, certified, (jl, jh)


def make_plan(**fields):
    """The engine's :class:`~cuik.core._engine.Plan`, every field given by name.

    Examples
    --------
    >>> plan = make_plan(epsilon=1e-6, bisect=False)
    >>> plan.epsilon, plan.bisect
    (1e-06, False)
    >>> make_plan(epsilom=1.0)
    Traceback (most recent call last):
    ...
    TypeError: the engine's Plan has no field 'epsilom'
    """
    plan = require().Plan()
    for name, value in fields.items():
        if not hasattr(plan, name):
            raise TypeError(f"the engine's Plan has no field {name!r}")
        setattr(plan, name, value)
    return plan


def search_program(contractors, nvars: int) -> tuple[FusedProgram, list[int]]:
    """The search's compiled contractors: the :class:`FusedProgram` of every HC4
    contractor, and the indices of the others, which run in Python between calls
    (the stage of :func:`search`)."""
    require()
    hc4 = [c for c in contractors if _is_hc4(c)]
    return _fuse(hc4, nvars), [k for k, c in enumerate(contractors) if not _is_hc4(c)]


def search(fp: FusedProgram, newton_programs, rows, cols, columns, free, w0, plan,
           stack_lo, stack_hi, count: int, acid, sol_cap: int = 4096, stack_cap: int = 4096, stage_cap: int = 0):
    """The compiled depth-first branch-and-prune (:func:`cuik.core.kernel_ops.run_search`).

    ``newton_programs`` is ``(J, F)``, the Jacobian's and ``F``'s programs (the
    Jacobian entry ``k`` at ``(rows[k], cols[k])``); ``plan`` the engine's
    :class:`~cuik.core._engine.Plan` (:func:`make_plan`). With ``plan.stage``, every
    contracted box that is not empty is handed back, up to ``stage_cap`` of them, for
    Python's contractors and tests, then placed by :func:`branch`. The stack arrays are
    not changed; ``acid`` (float array (4,)), the adaptive shaving's state, is updated
    in place.
    """
    from . import kernel_ops as ko

    j_prog, f_prog = newton_programs
    return ko.run_search(fp.native, j_prog.native, f_prog.native, rows, cols, columns, free, w0, plan,
                         _as_input(stack_lo), _as_input(stack_hi), int(count), int(sol_cap),
                         int(count) + int(stack_cap), acid, int(stage_cap) if plan.stage else 0)


def branch(plan, staged, empty, final, settled, columns, settled_columns, free, w0, stack_lo, stack_hi, count):
    """Place the staged boxes of :func:`search` (after Python's contractors): a solution
    or two halves pushed, as the search places the boxes it keeps
    (:func:`cuik.core.kernel_ops.run_branch`)."""
    from . import kernel_ops as ko

    return ko.run_branch(plan, staged, empty, final, settled, columns, settled_columns, free, w0,
                         stack_lo, stack_hi, count)
