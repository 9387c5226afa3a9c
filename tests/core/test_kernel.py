"""The compiled tape interpreter against its numpy reference (``tests/helpers/reference_engine.py``).

Results built from ``+ - · / √`` only must be bit-identical (NaN = NaN, ``-0 = +0``);
with transcendental functions the compiled enclosure must contain numpy's (the
compiled margin is wider). Checked operation by operation on every pair of special
endpoint values, and on random expressions and boxes for the forward pass, HC4
contraction and planted solutions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cuik.core import kernel
from cuik.core.hc4 import HC4Contractor
from cuik.core.newton import HansenSengupta
from cuik.core.tape import Instruction, Tape
from tests.helpers import reference_engine as ref
from tests.helpers import reference_interval as iv
from tests.helpers.strategies import expressions

x, y = sp.symbols("x y", real=True)  # as the store makes them
SYMS = [x, y]


@pytest.fixture(autouse=True)
def _quiet():
    with iv.quiet():  # the numpy reference on special values: inf - inf, 1/0, overflow
        yield

#: operations whose compiled results are bit-identical to numpy's
EXACT = {"const", "neg", "sqr", "sqrt", "abs", "scale", "add", "sub", "mul", "div"}
EXACT_POWERS = {-2, -1, 0, 1, 2}


def _exact_tape(exprs):
    """The tape of ``exprs`` when it holds exact operations only (else the example is rejected)."""
    try:
        tape = Tape(exprs, SYMS)
    except ValueError:  # zoo, I: not real
        tape = None
    assume(tape is not None and _exact(tape))
    return tape


def _exact(tape) -> bool:
    return all(ins.op in EXACT or (ins.op == "pow" and ins.const in EXACT_POWERS) for ins in tape.instructions)


# -- comparisons ----------------------------------------------------------------------

def _rows(v, B, dtype=float):
    return np.broadcast_to(np.asarray(v, dtype=dtype), (B,))


def assert_same(c, n, what=""):
    """Bit-identical up to the sign of zero (NaN where NaN)."""
    c, n = np.broadcast_arrays(np.asarray(c, dtype=float), np.asarray(n, dtype=float))
    bad = ~((c == n) | (np.isnan(c) & np.isnan(n)))
    assert not bad.any(), f"{what}: compiled {c[bad][:5]} numpy {n[bad][:5]} at {np.argwhere(bad)[:5].tolist()}"


def assert_encloses(clo, chi, nlo, nhi, what=""):
    """``[c] ⊇ [n]`` element-wise; an empty (or NaN) numpy interval is held by anything,
    and a NaN bound only where numpy has one."""
    clo, chi, nlo, nhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (clo, chi, nlo, nhi)))
    n_empty = ~(nlo <= nhi)
    ok = n_empty | ((clo <= nlo) & (nhi <= chi))
    bad = ~ok
    assert not bad.any(), (f"{what}: compiled [{clo[bad][:4]}, {chi[bad][:4]}] "
                           f"numpy [{nlo[bad][:4]}, {nhi[bad][:4]}]")
    assert not (np.isnan(clo) & ~np.isnan(nlo)).any() and not (np.isnan(chi) & ~np.isnan(nhi)).any(), what


def assert_close(clo, chi, nlo, nhi, what=""):
    """Not much looser than numpy either (a few margins): a projection numpy has and the
    port lacks would show here. Checked where numpy's interval is non-empty and finite."""
    clo, chi, nlo, nhi = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (clo, chi, nlo, nhi)))
    m = (nlo <= nhi) & np.isfinite(nlo) & np.isfinite(nhi)
    tol = lambda v: 2.0 ** -40 * (np.abs(v) + 1.0)
    bad = m & ((nlo - clo > tol(nlo)) | (chi - nhi > tol(nhi)))
    assert not bad.any(), (f"{what}: compiled [{clo[bad][:4]}, {chi[bad][:4]}] "
                           f"numpy [{nlo[bad][:4]}, {nhi[bad][:4]}]")


def assert_box_encloses(clo, chi, nlo, nhi, what=""):
    """Per box: numpy's box empty, or compiled box ⊇ numpy box."""
    n_empty = np.any(~(nlo <= nhi), axis=1)
    ok = n_empty | np.all((clo <= nlo) & (nhi <= chi), axis=1)
    assert ok.all(), f"{what}: {np.nonzero(~ok)[0]}: compiled {clo[~ok]}, {chi[~ok]}; numpy {nlo[~ok]}, {nhi[~ok]}"


# -- one operation on every pair of special values ------------------------------------------

_SPECIAL = [-np.inf, -iv.MAX, -1e300, -10.0, -iv.PI[1], -2.0, -1.0, -0.5, -1e-300, -5e-324, -0.0,
            0.0, 5e-324, 1e-300, 0.5, 1.0, 2.0, iv.PI[0], 2 * math.pi, 10.0, 1e300, iv.MAX, np.inf, np.nan]


def _intervals(seed=0, n_random=200):
    """Every pair (lo, hi) of special values (empty and NaN ones included) and random ordinary ones."""
    lo, hi = np.meshgrid(_SPECIAL, _SPECIAL, indexing="ij")
    rng = np.random.default_rng(seed)
    a = rng.uniform(-8, 8, n_random) * 10.0 ** rng.integers(-3, 3, n_random)
    w = rng.choice([0.0, 1e-12, 1e-3, 0.5, 3.0, 7.0], n_random) * rng.uniform(0, 1, n_random)
    return np.concatenate([lo.ravel(), a]), np.concatenate([hi.ravel(), a + w])


def _single(op, nargs, const=None, same_arg=False):
    """A tape of one instruction ``s2 = op(s0[, s1])`` (both arguments ``s0`` with ``same_arg``)."""
    tape = Tape([x + y], SYMS)
    args = (0,) if nargs == 1 else ((0, 0) if same_arg else (0, 1))
    tape.instructions = [Instruction(op, 2, args, const)]
    tape._nslots, tape.outputs = 3, [2]
    tape.used_vars = [0] if (nargs == 1 or same_arg) else [0, 1]
    return tape


UNARY_CASES = ([(op, None) for op in ("neg", "sqr", "sqrt", "exp", "log", "sin", "cos", "tan", "abs")]
               + [("pow", n) for n in (-3, -2, -1, 0, 1, 2, 3, 4, 5, 8)]
               + [("scale", c) for c in (0.0, 2.0, -0.5, 1e300, -3.0)])
BINARY = ("add", "sub", "mul", "div")


def _exact_case(op, const):
    return op in EXACT or (op == "pow" and const in EXACT_POWERS)


def _check(op, const, c, n, what, valid):
    """Bit-identical for the exact operations; else ``[c] ⊇ [n]`` where the arguments
    are ``valid`` (non-empty: on an empty argument a result means nothing)."""
    if _exact_case(op, const):
        for a, b in zip(c, n):
            assert_same(a, b, what)
    else:
        for k in range(0, len(c), 2):
            assert_encloses(c[k][valid], c[k + 1][valid], n[k][valid], n[k + 1][valid], what)
            assert_close(c[k][valid], c[k + 1][valid], n[k][valid], n[k + 1][valid], what)


def _forward_both(tape, LO, HI):
    L, H, ne = ref.forward(tape, LO, HI)
    prog = kernel.Program.of(tape)
    cL, cH, ce = kernel.forward(prog, LO, HI)
    return (L, H, ne), (cL, cH, ce)


@pytest.mark.parametrize("op,const", UNARY_CASES)
def test_unary_forward_on_special_values(op, const):
    lo, hi = _intervals()
    tape = _single(op, 1, const)
    LO, HI = np.stack([lo, lo], 1), np.stack([hi, hi], 1)
    (L, H, ne), (cL, cH, ce) = _forward_both(tape, LO, HI)
    B = len(lo)
    valid = lo <= hi
    _check(op, const, (cL[2], cH[2]), (_rows(L[2], B), _rows(H[2], B)), f"{op}({const})", valid)
    if ne is not None:
        assert not (ce & ~_rows(ne, B, bool) & valid).any()  # compiled empty ⇒ numpy empty
        if _exact_case(op, const):
            assert (ce == _rows(ne, B, bool)).all()


@pytest.mark.parametrize("op", BINARY)
def test_binary_forward_on_special_value_pairs(op):
    lo, hi = _intervals(n_random=100)
    i, j = np.meshgrid(np.arange(len(lo)), np.arange(len(lo)), indexing="ij")
    LO = np.stack([lo[i.ravel()], lo[j.ravel()]], 1)
    HI = np.stack([hi[i.ravel()], hi[j.ravel()]], 1)
    (L, H, ne), (cL, cH, ce) = _forward_both(_single(op, 2), LO, HI)
    assert_same(cL[2], L[2], op)
    assert_same(cH[2], H[2], op)
    if ne is not None:
        assert (ce == ne).all()


def _backward_both(tape, Z, X, Yv=None):
    """The reference's backward pass and the compiled one on given slot values."""
    slots = [X, Yv, Z] if Yv is not None else [X, X, Z]
    L = [np.array(s[0], dtype=float) for s in slots]
    H = [np.array(s[1], dtype=float) for s in slots]
    ne = ref.backward(tape, L, H, len(Z[0]))
    cL, cH, ce = kernel.backward(kernel.Program.of(tape), np.array([s[0] for s in slots], dtype=float),
                                 np.array([s[1] for s in slots], dtype=float))
    return (L, H, ne), (cL, cH, ce)


@pytest.mark.parametrize("op,const", UNARY_CASES)
def test_unary_backward_on_special_values(op, const):
    lo, hi = _intervals(1)
    i, j = np.random.default_rng(5).integers(0, len(lo), (2, 60_000))  # (z, x) pairs
    (L, H, ne), (cL, cH, ce) = _backward_both(_single(op, 1, const), (lo[i], hi[i]), (lo[j], hi[j]))
    valid = (lo[i] <= hi[i]) & (lo[j] <= hi[j])
    _check(op, const, (cL[0], cH[0]), (L[0], H[0]), f"bwd {op}({const})", valid)
    assert not (ce & ~ne & valid).any()
    if _exact_case(op, const):
        assert (ce == ne).all()


@pytest.mark.parametrize("op", BINARY)
@pytest.mark.parametrize("same_arg", [False, True])
def test_binary_backward_on_special_values(op, same_arg):
    lo, hi = _intervals(2)
    rng = np.random.default_rng(3)
    k = rng.integers(0, len(lo), (3, 60_000))
    z, a, b = ((lo[r], hi[r]) for r in k)
    tape = _single(op, 2, same_arg=same_arg)
    (L, H, ne), (cL, cH, ce) = _backward_both(tape, z, a, None if same_arg else b)
    for s in (0, 1):
        assert_same(cL[s], L[s], f"bwd {op} slot {s}")
        assert_same(cH[s], H[s], f"bwd {op} slot {s}")
    assert (ce == ne).all()


def test_backward_of_a_whole_tape_with_constants():
    """Constants under binary operations stay as they are, under unary ones they narrow:
    as the reference's backward pass (compiled ⊇ numpy, the tape holds ``exp`` and ``log``)."""
    tape = Tape([x * sp.Rational(1, 3) ** x - y, sp.sin(sp.Rational(1, 3)) * y - x / 7], SYMS)
    assert any(ins.op == "const" for ins in tape.instructions)
    lo, hi = _intervals(4)
    LO, HI = np.stack([lo, lo[::-1]], 1), np.stack([hi, hi[::-1]], 1)
    B = len(lo)
    L, H, _ = ref.forward(tape, LO, HI)
    L = [None if v is None else _rows(v, B).copy() for v in L]
    H = [None if v is None else _rows(v, B).copy() for v in H]
    cL = np.array([np.full(B, np.nan) if v is None else v for v in L])
    cH = np.array([np.full(B, np.nan) if v is None else v for v in H])
    for o in tape.outputs:
        L[o], H[o] = iv.intersect(L[o], H[o], 0.0, 0.0)
        cL[o], cH[o] = L[o], H[o]
    ne = ref.backward(tape, L, H, B)
    cL, cH, ce = kernel.backward(kernel.Program.of(tape), cL, cH)
    for s in range(tape._nslots):
        if L[s] is not None:
            assert_encloses(cL[s], cH[s], L[s], H[s], f"slot {s}")
    assert not (ce & ~ne).any()


# -- random expressions and boxes ---------------------------------------------------------------

_CONSTANTS = [sp.Rational(1, 3), sp.Rational(-7, 10), sp.Rational(4077, 10000), sp.pi]


def _extra_nodes(c):
    return st.one_of(c.map(sp.tan), c.map(lambda a: sp.log(1 + a ** 2)), c.map(lambda a: 1 / a),
                     c.map(sp.sqrt), c.map(lambda a: (1 + a ** 2) ** sp.Rational(3, 2)),
                     c.map(lambda a: a ** -2), st.tuples(c, c).map(lambda t: t[0] / t[1]))


EXPRS = st.one_of(
    expressions(SYMS, _CONSTANTS, powers=(-3, 5), rich=True, max_leaves=8),
    st.recursive(st.sampled_from(SYMS), lambda c: st.one_of(_extra_nodes(c), st.tuples(c, c).map(sum)),
                 max_leaves=5),
)
#: polynomial and rational expressions only: the compiled path must match bit for bit
EXACT_EXPRS = st.recursive(
    st.one_of(st.sampled_from(SYMS * 2), st.integers(-3, 3).map(sp.Integer), st.sampled_from(_CONSTANTS[:3])),
    lambda c: st.one_of(st.tuples(c, c).map(lambda t: t[0] + t[1]), st.tuples(c, c).map(lambda t: t[0] - t[1]),
                        st.tuples(c, c).map(lambda t: t[0] * t[1]), st.tuples(c, c).map(lambda t: t[0] / t[1]),
                        c.map(lambda a: a ** 2), c.map(lambda a: -a), c.map(sp.sqrt), c.map(sp.Abs),
                        c.map(lambda a: sp.Rational(1, 2) * a), c.map(lambda a: a ** -1)),
    max_leaves=8)
_FILTERED = [HealthCheck.too_slow, HealthCheck.filter_too_much]

_WIDTHS = st.one_of(st.sampled_from([0.0, 1e-9, 0.5, 2 * math.pi, 6.3, math.inf]), st.floats(0.0, 4.0))


@st.composite
def batches(draw, rows=(1, 6)):
    """A batch of boxes ``(B, 2)``: random corners and widths (zero, tiny, a turn, infinite)."""
    B = draw(st.integers(*rows))
    lo = np.array([[draw(st.one_of(st.floats(-4.0, 4.0), st.sampled_from([0.0, -math.pi, 1.0])))
                    for _ in SYMS] for _ in range(B)])
    w = np.array([[draw(_WIDTHS) for _ in SYMS] for _ in range(B)])
    return lo, lo + w


def _compare_forward(e, box):
    tape = Tape([e], SYMS)
    LO, HI = box
    B = LO.shape[0]
    L, H, ne = ref.forward(tape, LO, HI)
    cL, cH = tape.forward(LO, HI)
    ce = tape.forward_empty
    exact = _exact(tape)
    assert (ne is None) == (ce is None)
    # rows where numpy met an empty partial result: the later slots mean nothing there
    ok = np.ones(B, dtype=bool) if ne is None else ~_rows(ne, B, bool)
    for ins in tape.instructions:
        s = ins.out
        nl, nh = _rows(L[s], B)[ok], _rows(H[s], B)[ok]
        if exact:
            assert_same(cL[s][ok], nl, f"{e} slot {s}")
            assert_same(cH[s][ok], nh, f"{e} slot {s}")
        else:
            assert_encloses(cL[s][ok], cH[s][ok], nl, nh, f"{e} slot {s} ({ins})")
    if ne is not None:
        assert not (ce & ok).any()  # compiled empty ⇒ numpy empty
        if exact:
            assert (ce == ~ok).all()


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(e=EXPRS, box=batches())
def test_forward_contains_numpy(e, box):
    # a negative power of a literal 0 is sympy's zoo, and zoo·0 its nan: no model's
    # expression (the parser refuses a division by zero), and no tape compiles it
    assume(not e.has(sp.nan, sp.zoo, sp.oo, -sp.oo))
    _compare_forward(e, box)


@settings(max_examples=30, deadline=None, suppress_health_check=_FILTERED)
@given(e=EXACT_EXPRS, box=batches())
def test_forward_of_rational_expressions_is_bit_identical(e, box):
    assume(bool(e.free_symbols))
    _exact_tape([e])  # sympy may merge powers into x^4 or x^(1/4)
    _compare_forward(e, box)


def _contract_both(eqs, box, targets=None):
    c = HC4Contractor(eqs, SYMS, targets=targets)
    lo, hi = box
    nlo, nhi = ref.hc4(c.tape, c.targets, lo.copy(), hi.copy())
    clo, chi = c.contract(lo.copy(), hi.copy())
    return c, (nlo, nhi), (clo, chi)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(e=EXPRS, f=EXPRS, box=batches(), two=st.booleans(), inequality=st.booleans())
def test_hc4_contains_numpy(e, f, box, two, inequality):
    """Equations ``e = 0`` (and ``f = 0``), or the inequality ``e <= 0``."""
    eqs = [e, f] if two else [e]
    assume(any(g.free_symbols for g in eqs))
    targets = [(-math.inf, 0.0)] + [(0.0, 0.0)] * (len(eqs) - 1) if inequality else None
    c, (nlo, nhi), (clo, chi) = _contract_both(eqs, box, targets)
    if _exact(c.tape):
        assert_same(clo, nlo, str(eqs))
        assert_same(chi, nhi, str(eqs))
    else:
        assert_box_encloses(clo, chi, nlo, nhi, str(eqs))
    assert np.all(clo >= box[0]) and np.all(chi <= box[1])  # never grows a box


@settings(max_examples=25, deadline=None, suppress_health_check=_FILTERED)
@given(e=EXACT_EXPRS, f=EXACT_EXPRS, box=batches())
def test_hc4_on_rational_expressions_is_bit_identical(e, f, box):
    assume(bool(e.free_symbols) and bool(f.free_symbols))
    _exact_tape([e - 1, f])
    c, (nlo, nhi), (clo, chi) = _contract_both([e - 1, f], box)
    assert_same(clo, nlo, str(e))
    assert_same(chi, nhi, str(e))


_COORDS = st.one_of(st.floats(-3.0, 3.0), st.sampled_from([0.0, 1.0, -1.0, 0.5, math.pi / 2]))
#: total functions only (defined at every real point), so that ``p`` is in the domain
TOTAL_EXPRS = st.one_of(
    expressions(SYMS, _CONSTANTS, powers=(2, 5), rich=True, max_leaves=8),
    st.recursive(st.sampled_from(SYMS), lambda c: st.one_of(
        c.map(lambda a: sp.log(1 + a ** 2)), c.map(lambda a: (1 + a ** 2) ** sp.Rational(3, 2)),
        c.map(lambda a: sp.tan(sp.sin(a))), st.tuples(c, c).map(lambda t: t[0] * t[1] + 1)), max_leaves=5),
).filter(lambda e: bool(e.free_symbols))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(e=TOTAL_EXPRS, p=st.tuples(_COORDS, _COORDS), box=batches(rows=(1, 4)))
def test_compiled_hc4_keeps_a_planted_solution(e, p, box):
    """``f(x) - f(p) = 0`` (``f(p)`` exact) holds at ``p``: the compiled contractor keeps ``p``."""
    px, py = (sp.Rational(v) for v in p)
    value = e.subs({x: px, y: py})
    assume(value.is_real is not False and value.is_finite is not False)
    eq = e - value
    assume(bool(eq.free_symbols))
    P = np.array(p)
    lo, hi = box
    lo = np.vstack([np.minimum(lo, P), P])  # boxes stretched to hold p, and p itself
    hi = np.vstack([np.maximum(hi, P), P])
    c = HC4Contractor(eq, SYMS)
    nlo, nhi = c.contract(lo.copy(), hi.copy())
    assert np.all(nlo <= P) and np.all(P <= nhi), (eq, p, lo, hi, nlo, nhi)


# -- dispatch and data layout ----------------------------------------------------------------------

def test_constants_agree_with_the_reference():
    assert ref.constant_mismatches() == []


def test_the_thresholds_of_the_search_are_the_same_on_both_loops():
    from cuik.core import kernel_ops as ko
    from cuik.core.bisection import NARROW
    assert ko.TIGHT == ref.TIGHT and ko.INFLATIONS == len(ref.INFLATIONS) and ko.NARROW == NARROW


def test_the_engine_is_required(monkeypatch):
    """Without the engine (a source tree never installed) the first use raises one line
    saying to reinstall: there is no numpy fallback."""
    from cuik.core import kernel_ops as ko

    L, H = Tape([x * y], SYMS).forward(np.ones((2, 2)), np.ones((2, 2)))
    assert isinstance(L, np.ndarray) and L.shape == (3, 2)
    monkeypatch.setattr(ko, "_engine", None)
    monkeypatch.setattr(ko, "IMPORT_ERROR", "No module named 'cuik.core._engine'")
    with pytest.raises(ImportError, match="pip install") as err:
        Tape([x * y + 1], SYMS).forward(np.ones((2, 2)), np.ones((2, 2)))
    assert "\n" not in str(err.value)
    with pytest.raises(ImportError, match="pip install"):
        HC4Contractor(x - y, SYMS).contract(np.zeros((1, 2)), np.ones((1, 2)))
    with pytest.raises(ImportError, match="pip install"):
        kernel.make_plan(epsilon=1e-6)


def test_programs_pickle_without_the_engines_copy():
    """A tape's program travels (pickled, to a Dask worker) and is rebuilt there."""
    import pickle

    c = HC4Contractor([x ** 2 + y ** 2 - 1, x - y], SYMS)
    prog = kernel.Program.of(c.tape)
    fp = kernel.FusedProgram([prog], [prog.targets()], 2)
    assert prog.native is not None and fp.native is not None  # built
    lo, hi = np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]])
    ref = kernel.propagate(fp, lo.copy(), hi.copy())
    fp2 = pickle.loads(pickle.dumps(fp))
    assert fp2._native is None and pickle.loads(pickle.dumps(prog))._native is None
    got = kernel.propagate(fp2, lo.copy(), hi.copy())
    assert_same(got[0], ref[0])
    assert_same(got[1], ref[1])


def test_an_unsupported_instruction_is_an_error_at_compile_time():
    tape = Tape([x + y], SYMS)
    tape.instructions = [Instruction("atan", 2, (0,))]
    with pytest.raises(kernel.Unsupported):
        kernel.Program.of(tape)
    with pytest.raises(kernel.Unsupported, match="atan"):
        kernel.program(tape)
    tape.instructions = [Instruction("pow", 2, (0,), 2 ** 62)]
    with pytest.raises(kernel.Unsupported, match="exponent"):
        kernel.Program.of(tape)


def test_an_exponent_beyond_the_engine_is_written_as_squares():
    """``x^n`` with ``|n|`` beyond 62 bits: squares of smaller powers (no tape has an
    instruction the engine cannot run), sound at ``±1`` and contracting onto the root."""
    for n in (2 ** 63 + 1, 2 ** 64, -(2 ** 63 + 1)):
        tape = Tape([x ** n], SYMS)
        assert all(abs(int(ins.const)) <= kernel.MAX_EXPONENT for ins in tape.instructions if ins.op == "pow")
        L, H = tape.forward(np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([[-1.0, 0.0], [1.0, 0.0]]))
        want = (-1.0 if n % 2 else 1.0), 1.0
        o = tape.outputs[0]
        assert L[o, 0] <= want[0] <= H[o, 0] and L[o, 1] <= want[1] <= H[o, 1], n
    c = HC4Contractor(x ** (2 ** 63 + 1) - 1, SYMS)
    lo, hi = c.contract(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]]))
    assert lo[0, 0] <= 1.0 <= hi[0, 0]


def test_layouts_and_in_place_contraction():
    """Fortran-ordered, strided and integer inputs give the same result, written in place."""
    c = HC4Contractor(x ** 2 + y ** 2 - 1, [sp.Symbol("u"), x, y])  # column 0 unread
    lo = np.array([[7.0, -5.0, -5.0], [7.0, 2.0, 2.0], [7.0, 0.0, -0.5]])
    hi = np.array([[8.0, 5.0, 5.0], [8.0, 3.0, 3.0], [8.0, 0.5, 0.5]])
    want = ref.hc4(c.tape, c.targets, lo.copy(), hi.copy())
    for make in (np.asfortranarray, lambda a: np.repeat(a, 2, axis=0)[::2]):
        a, b = make(lo.copy()), make(hi.copy())
        ra, rb = c.contract(a, b)
        assert ra is a and rb is b
        assert_same(a, want[0])
        assert_same(b, want[1])
    assert np.all(want[0][1, 1:] > want[1][1, 1:]) and want[0][1, 0] == 7.0  # emptied: only the variables read
    empty = c.contract(np.zeros((0, 3)), np.zeros((0, 3)))
    assert empty[0].shape == (0, 3)


def test_inequality_targets():
    """x² + y² <= 1 and x = y: the compiled HC4 with targets, as the reference's."""
    c = HC4Contractor([x ** 2 + y ** 2 - 1, x - y], SYMS, targets=[(-math.inf, 0.0), (0.0, 0.0)])
    lo, hi = np.array([[-3.0, 0.5], [2.0, -3.0]]), np.array([[3.0, 3.0], [3.0, 3.0]])
    want = ref.hc4(c.tape, c.targets, lo.copy(), hi.copy())
    got = c.contract(lo.copy(), hi.copy())
    assert_same(got[0], want[0])
    assert_same(got[1], want[1])
    assert 0.4999 < got[0][0, 0] <= 0.5 and got[1][0, 0] < 0.8661 and np.all(got[0][1] > got[1][1])
    with pytest.raises(ValueError):
        kernel.Program.of(c.tape).targets([(0.0, 0.0)])


def test_newton_agrees_with_the_reference():
    """The compiled Hansen-Sengupta step and the numpy one: same contraction and certification."""
    k = HansenSengupta([x ** 2 + y ** 2 - 1, x - y], SYMS)
    lo, hi = np.array([[0.6, 0.6], [-1.0, -1.0]]), np.array([[0.8, 0.8], [1.0, 1.0]])
    want = ref.Newton(k).contract(lo.copy(), hi.copy())
    got = k.contract(lo.copy(), hi.copy())
    for a, b in zip(got[:3], want[:3]):
        assert_same(a, b)
    assert got[2][0]
