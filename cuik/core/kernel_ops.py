"""The compiled engine's operations: scalar interval arithmetic and the loops that run a
tape, encoded as arrays, over a batch of boxes, the propagation, the shaving, interval
Newton and the whole depth-first search.

The code is C++17 (``src/engine/``), bound with nanobind as :mod:`cuik.core._engine` and
compiled when cuik is installed (``pip install .``, by scikit-build-core): nothing is
compiled when cuik runs. This module names its operations and constants for Python and
wraps its array entry points with the signatures :mod:`cuik.core.kernel` calls
(:func:`run_forward`, :func:`run_backward`, :func:`run_contract`, :func:`run_propagate`,
:func:`run_shave`, :func:`run_newton`, :func:`run_search`): arrays in, arrays out.

The interval arithmetic exists once, here: the scalar operations of
``src/engine/interval.hpp`` serve the tape and the search, and, looped over arrays
(``src/engine/vector_ops.hpp``, the ``vec_*`` functions of the module), the vectorised
:mod:`cuik.core.interval` that the front ends call. They are a faithful port of the
numpy implementations that module had, now the tests' reference
(``tests/helpers/reference_interval.py``): same formulas, same ``nextafter`` roundings,
same handling of ``±inf``, NaN and empty intervals (``np.minimum`` propagates a NaN,
``np.fmin`` skips it, and the port keeps each where the reference has it).

Rounding and margins
--------------------
The operations ``+ - · /`` and ``√`` are correctly rounded by IEEE 754 in numpy and in
the engine alike: it is compiled without ``-ffast-math`` and with ``-ffp-contract=off``
(no ``a·b + c`` fused into one rounding), and ``nextafter`` is an inline step of the IEEE
bits (the same float as ``np.nextafter``, tested). So every result built from them alone
is **bit-identical** to the numpy reference (up to the sign of a zero bound, which numpy
itself does not keep consistent and no operation depends on).

The other functions (``sin cos tan exp log arccos arctan cbrt pow``) come from the C
library there and from numpy's own (often SIMD) implementations here; the two differ by
an ulp or a few. Their margin is therefore widened from ``TRANS_ULPS`` to
:data:`KERNEL_ULPS` ``= 2·TRANS_ULPS + 1`` ulps: with numpy's value ``v`` within
``TRANS_ULPS`` ulps of the exact value (the assumption the numpy reference makes) and
the C library's ``c`` within :data:`LIBM_ULPS` ``= 1`` (glibc's accuracy for them),
``|c - v| ≤ d = TRANS_ULPS + 1`` ulps, and
``c - (K+1)·|c|·2^-52 ≤ v - (TRANS_ULPS+1)·|v|·2^-52`` holds for ``K ≥ TRANS_ULPS + d``
(the final rounding of the subtraction is monotone): the compiled enclosure contains
numpy's. The roots ``z^(1/n)`` (``n ≥ 3``) get twice numpy's relative margin
(:data:`REL_ROOT`). Soundness itself only needs the C library within ``K`` ulps.

The constants live in the C++ source (``src/engine/interval.hpp``, ``search.hpp``) and
are read from the module (:data:`CONSTANTS`); the tests compare them with the numpy
reference's (``tests/helpers/reference_engine.py``, ``constant_mismatches``).

Examples
--------
>>> [float(v) for v in mul(-1.0, 2.0, 3.0, 4.0)]   # [-1, 2]·[3, 4] = [-4, 8], one ulp out
[-4.000000000000001, 8.000000000000002]
>>> [float(v) for v in bwd_mul(6.0, 6.0, 2.0, 3.0, 0.0, 10.0)]   # x·y = 6: y ∈ 6/[2, 3]
[2.0, 3.0, 1.9999999999999998, 3.0000000000000004]
"""

from __future__ import annotations

import numpy as np


def _installed_engine():
    """The engine that ``pip install .`` built into another copy of the package, when this
    one is imported from a source checkout (``python -m pytest`` in a fresh clone after
    ``pip install '.[test]'`` imports the checkout's ``cuik``, the build lives in
    site-packages); None where there is none. It is loaded under this package's name.
    """
    import importlib.machinery
    import importlib.util
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    for entry in sys.path:
        folder = Path(entry or ".").resolve() / "cuik" / "core"
        if folder == here or not folder.is_dir():
            continue
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = folder / f"_engine{suffix}"
            if path.is_file():
                spec = importlib.util.spec_from_file_location(f"{__package__}._engine", path)
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                sys.modules[spec.name] = module
                return module
    return None


try:  # built by `pip install .`
    from . import _engine
except ImportError as exc:
    # a source checkout imported before the installed copy: that copy's build serves
    # (cuik.core.kernel.require says how to build it where there is none)
    _engine = _installed_engine()
    #: why the engine could not be imported (for :func:`cuik.core.kernel.require`)
    IMPORT_ERROR = "" if _engine is not None else f"{exc}"
else:
    IMPORT_ERROR = ""

# -- opcodes (src/engine/tape.hpp, enum Op: the same order) ------------------------------
CONST, NEG, SQR, POW, SQRT, EXP, LOG, SIN, COS, TAN, ABS, SCALE, ADD, SUB, MUL, DIV = range(16)
#: the opcode of each tape instruction name (:data:`cuik.core.tape.UNARY`, ``BINARY``)
OPCODES = {"const": CONST, "neg": NEG, "sqr": SQR, "pow": POW, "sqrt": SQRT, "exp": EXP,
           "log": LOG, "sin": SIN, "cos": COS, "tan": TAN, "abs": ABS, "scale": SCALE,
           "add": ADD, "sub": SUB, "mul": MUL, "div": DIV}

#: the engine's constants by name (margins, enclosures of π, the search's thresholds)
CONSTANTS: dict = dict(_engine.CONSTANTS) if _engine is not None else {}
#: numpy's margin (``interval.TRANS_ULPS``), the assumed error of the C library, and the
#: compiled margin that covers both (see the module text)
TRANS_ULPS = CONSTANTS.get("TRANS_ULPS")
LIBM_ULPS = 1
KERNEL_ULPS = CONSTANTS.get("KERNEL_ULPS")
REL_ROOT = CONSTANTS.get("REL_ROOT")
#: the inflations tried on a tight box Newton did not certify, and what "tight" is
#: (the reference's ``INFLATIONS`` and ``TIGHT``, ``tests/helpers/reference_engine.py``: the same, tested)
INFLATIONS = CONSTANTS.get("INFLATIONS")
TIGHT = CONSTANTS.get("TIGHT")
#: the bisection rule's correction (:data:`cuik.core.bisection.NARROW`, the same)
NARROW = CONSTANTS.get("NARROW")

if _engine is not None:
    # scalar operations on (lo, hi) pairs, for tests and examples (one Python call each)
    add, sub, mul, div, neg, scale, sqr = (_engine.add, _engine.sub, _engine.mul, _engine.div, _engine.neg,
                                           _engine.scale, _engine.sqr)
    pow_int, sqrt, exp, log, abs_, sin, cos, tan = (_engine.pow_int, _engine.sqrt, _engine.exp, _engine.log,
                                                    _engine.abs_, _engine.sin, _engine.cos, _engine.tan)
    bwd_add, bwd_sub, bwd_mul, bwd_div = _engine.bwd_add, _engine.bwd_sub, _engine.bwd_mul, _engine.bwd_div
    bwd_neg, bwd_scale, bwd_sqr, bwd_pow_int = _engine.bwd_neg, _engine.bwd_scale, _engine.bwd_sqr, _engine.bwd_pow_int
    bwd_sqrt, bwd_exp, bwd_log, bwd_abs = _engine.bwd_sqrt, _engine.bwd_exp, _engine.bwd_log, _engine.bwd_abs
    bwd_sin, bwd_cos, bwd_tan = _engine.bwd_sin, _engine.bwd_cos, _engine.bwd_tan
    down, up = _engine.down, _engine.up

#: the unary forward operations by tape name, and their backward projections
UNARY = ("neg", "sqr", "sqrt", "exp", "log", "sin", "cos", "tan", "abs")
BINARY = ("add", "sub", "mul", "div")


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def _i64(a):
    return np.ascontiguousarray(a, dtype=np.int64)


def run_forward(code, ipar, fpar, var_cols, full_index, nslots, lo, hi):
    """Forward evaluation of a program over a batch of boxes.

    Parameters
    ----------
    code, ipar, fpar : arrays
        The program (see :class:`cuik.core.kernel.Program`).
    var_cols : int array (u,)
        The box column of each compact variable slot ``0 … u-1``.
    full_index : int array (c,)
        The tape slot of each compact slot.
    nslots : int
        The number of tape slots.
    lo, hi : float arrays (B, n)
        The boxes.

    Returns
    -------
    L, H : float arrays (nslots, B)
        Every slot's value, by tape slot (NaN for the variables the tape does not read).
    empty : bool array (B,)
        Where a partial operation had an empty result.
    """
    B = lo.shape[0]
    L, H = np.empty((nslots, B)), np.empty((nslots, B))
    empty = np.zeros(B, dtype=np.bool_)
    _engine.forward(code, ipar, fpar, var_cols, full_index, _f64(lo), _f64(hi), L, H, empty)
    return L, H, empty


def run_backward(code, ipar, fpar, is_const, full_index, L, H):
    """Backward projection of a program over a batch, on slot values ``L, H`` ``(nslots, B)``
    indexed by tape slot, in place (HC4-revise, the reference's ``backward``; ``L, H`` must
    be C-contiguous float64). Returns ``empty``, a bool array ``(B,)``: where some slot
    became empty."""
    empty = np.zeros(L.shape[1], dtype=np.bool_)
    _engine.backward(code, ipar, fpar, is_const, full_index, L, H, empty)
    return empty


def run_contract(code, ipar, fpar, is_const, var_cols, outputs, targets, lo, hi):
    """HC4 on a batch of boxes ``(B, n)``, in place (as :meth:`cuik.core.hc4.HC4Contractor.contract`).

    Per box: forward; every root ``r_k ← r_k ∩ t_k`` (``[0, 0]`` for an equation,
    ``[-∞, 0]`` for ``f ≤ 0``); backward; ``x ← x ∩ [x]_tape`` on the variables read; a box
    where something became empty gets ``[+∞, -∞]`` on those variables. Returns ``empty``,
    the boxes proved empty.
    """
    empty = np.zeros(lo.shape[0], dtype=np.bool_)
    _engine.contract(code, ipar, fpar, is_const, var_cols, outputs, _f64(targets), lo, hi, empty)
    return empty


def run_propagate(fused, agenda, max_steps, ratio, lo, hi):
    """HC4 of a fused program's contractors to a fixpoint on every box ``(B, n)``, in place.

    Per box, an AC3 agenda: starting from the contractors ``agenda``, each one run puts
    back every contractor reading a variable it narrowed by more than ``ratio`` of its
    width (or made finite), until the agenda is empty or ``max_steps`` calls were made
    (:meth:`cuik.core.propagate.Propagator.run`, box by box). ``fused`` is the engine's
    :class:`Fused` (:attr:`cuik.core.kernel.FusedProgram.native`). Returns the contractor
    calls made, over the batch.
    """
    return _engine.propagate(fused, _i64(agenda), int(max_steps), float(ratio), lo, hi)


def run_shave(fused, cols, slices, max_steps, ratio, lo, hi):
    """CID shaving of every box ``(B, n)`` along the columns ``cols``, in place.

    For each column ``j`` in turn (of finite, non-zero width ``w``), the box is cut into
    ``slices`` slices (cut points ``a + (s/slices)·w``, the ends exact), each slice is
    propagated from the contractors reading ``j``, and the box becomes the hull of what
    survives; no slice surviving proves the box empty. Returns the contractor calls made.
    """
    return _engine.shave(fused, _i64(cols), int(slices), int(max_steps), float(ratio), lo, hi)


def run_newton(J, F, jrow, jcol, gauss_seidel, max_cond, lo, hi, jl, jh, certified):
    """One interval Newton step on every box of a batch ``(B, n)``, in place.

    ``J`` and ``F`` are the engine's forward programs of the Jacobian's structurally
    non-zero entries (output ``k`` is the entry ``(jrow[k], jcol[k])``) and of ``F``. Per
    box ``X`` with ``m = mid X``, ``C ≈ mid(J(X))⁻¹`` (skipped when ``J(X)``, ``F(m)`` or
    ``X`` is not finite, or ``‖mid J‖∞·‖C‖∞ ≥ max_cond``), ``A = C·J(X)``, ``b = -C·F(m)``,
    ``y = X - m``:

    - Hansen-Sengupta (``gauss_seidel``): ``y_i ← y_i ∩ (b_i - Σ_{j≠i} A_ij y_j) / A_ii``
      (relational division); certified when every quotient lies in the interior of the
      old ``y_i`` and ``0 ∉ A_ii``;
    - Krawczyk: ``K = m + b + (I - A)·y``; certified when ``K ⊂ int X``;

    then ``X ← X ∩ (m + y)`` (resp. ``X ∩ K``), an empty result giving ``[+∞, -∞]``
    everywhere, every sum and product rounded outward. ``jl, jh`` ``(B, n, n)`` receive
    ``J(X)`` of every input box, ``certified`` the proofs.
    """
    _engine.newton(J, F, _i64(jrow), _i64(jcol), bool(gauss_seidel), float(max_cond), lo, hi, jl, jh, certified)


def run_search(fused, J, F, jrow, jcol, cols, free, w0, plan, stack_lo, stack_hi, count, sol_cap, stack_cap, acid,
               stage_cap=0):
    """Depth-first branch-and-prune from the ``count`` boxes on a stack, compiled.

    Per box (the newest first): propagation, shaving (CID, 3BCID or ACID) and Newton
    (``contract_search_box`` in ``src/engine/search.hpp``); an empty box is dropped; a
    box certified, or at resolution (every column of ``cols`` at most
    ``max(ε, resolution_ulps·ulp)`` wide), or any box without bisection, is a solution;
    the others are split along the variable :func:`cuik.core.bisection.bisect` would
    pick, both halves pushed (the left one on top). With ``plan.stage`` the boxes kept
    go to the stage instead (up to ``stage_cap``), for :func:`run_branch` to place.
    Stops after ``plan.max_boxes`` boxes, when ``sol_cap`` solutions are held, the stack
    holds ``stack_cap`` more boxes or the stage is full, or when the stack is empty. The
    input stack is not changed (an interrupted call loses nothing); ``acid``, the
    adaptive shaving's state ``(k, boxes, learned sum, learned count)``, is updated in
    place.

    Returns
    -------
    stack_lo, stack_hi, count
        The boxes left (new arrays, with room for ``2·stage_cap`` more), and how many.
    sol_lo, sol_hi, sol_cert, nsol
        The solution boxes found, their certification, and how many.
    stats : int array (4,)
        Boxes processed, bisections, boxes proved empty, contractor calls.
    staged : tuple
        ``(lo, hi, certified, has_jacobian, jl, jh)`` of the staged boxes (``(S, n)``,
        ``(S,)``, ``(S,)``, ``(S, n, n)`` twice: empty where Newton is off).
    """
    count = int(count)
    n = stack_lo.shape[1]
    stage_cap = int(stage_cap) if plan.stage else 0
    cap = max(int(stack_cap), count + 2) + 2 * stage_cap
    slo, shi = np.empty((cap, n)), np.empty((cap, n))
    slo[:count], shi[:count] = stack_lo[:count], stack_hi[:count]
    out_lo, out_hi = np.empty((sol_cap, n)), np.empty((sol_cap, n))
    out_cert = np.zeros(sol_cap, dtype=np.bool_)
    nj = n if plan.has_newton and stage_cap else 0
    st_lo, st_hi = np.empty((stage_cap, n)), np.empty((stage_cap, n))
    st_cert, st_jac = np.zeros(stage_cap, dtype=np.bool_), np.zeros(stage_cap, dtype=np.bool_)
    st_jl, st_jh = np.zeros((stage_cap, nj, nj)), np.zeros((stage_cap, nj, nj))
    count, nsol, nst, stats = _engine.search(fused, J, F, _i64(jrow), _i64(jcol), _i64(cols), _i64(free), _f64(w0),
                                             plan, slo, shi, count, out_lo, out_hi,
                                             out_cert, acid, st_lo, st_hi, st_cert, st_jac, st_jl, st_jh)
    staged = (st_lo[:nst], st_hi[:nst], st_cert[:nst], st_jac[:nst], st_jl[:nst], st_jh[:nst])
    return slo, shi, count, out_lo, out_hi, out_cert, nsol, np.array(stats, dtype=np.int64), staged


def run_branch(plan, staged, empty, final, settled, cols, settled_cols, free, w0, stack_lo, stack_hi, count):
    """Place the boxes of :func:`run_search`'s stage, in place on the stack (which has
    room for two halves of each): an empty one dropped, a ``final`` one a solution, the
    others as the search places its boxes (resolution judged on ``settled_cols`` where
    ``settled``: inequalities proved there).

    Returns
    -------
    count
        The boxes now on the stack.
    sol_lo, sol_hi, sol_cert
        The staged boxes that are solutions (new arrays).
    bisections : int
    """
    lo, hi, cert, jac, jl, jh = staged
    B, n = lo.shape
    out_lo, out_hi = np.empty((B, n)), np.empty((B, n))
    out_cert = np.zeros(B, dtype=np.bool_)
    b = lambda a: np.ascontiguousarray(a, dtype=np.bool_)  # noqa: E731
    count, nsol, bisections = _engine.branch(plan, _f64(lo), _f64(hi), b(cert), b(jac), _f64(jl), _f64(jh), b(empty),
                                             b(final), b(settled), _i64(cols), _i64(settled_cols), _i64(free),
                                             _f64(w0), stack_lo, stack_hi, int(count), out_lo, out_hi, out_cert, 0)
    return count, out_lo[:nsol], out_hi[:nsol], out_cert[:nsol], bisections
