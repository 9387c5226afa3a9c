"""The kinematic layer: products, splits and loop equations against numeric forward kinematics."""

import math

import numpy as np
import sympy as sp

from cuik.core.store import ConstraintStore
from cuik.kinematics import (
    Elementary,
    KinematicGraph,
    add_loops,
    chain_matrix,
    chain_transform,
    is_planar,
    link,
    loop_equations,
    planar_closure,
    split_loop,
)

KINDS = ["Tx", "Ty", "Tz", "Rx", "Ry", "Rz"]


def random_chain(rng, kinds=KINDS, n=8):
    chain = []
    for k in range(n):
        kind = kinds[rng.integers(len(kinds))]
        if rng.random() < 0.5:
            chain.append(Elementary(kind, f"v{k}", int(rng.choice([1, -1]))))
        else:
            chain.append(Elementary(kind, float(rng.choice([math.pi / 2, rng.normal()])), 1))
    return chain


def evaluate(expr, symbols, values):
    return float(expr.subs({symbols[k]: v for k, v in values.items()}))


def test_chain_matrix_matches_numeric_product():
    rng = np.random.default_rng(0)
    for _ in range(60):
        chain = random_chain(rng)
        names = [e.value for e in chain if e.is_variable]
        syms = {n: sp.Symbol(n) for n in names}
        vals = {n: rng.normal() for n in names}
        m = chain_matrix(chain, syms).subs({syms[k]: v for k, v in vals.items()})
        assert np.allclose(np.array(m, dtype=float), chain_transform(chain, vals), atol=1e-12)


def test_planar_closure_matches_numeric_product():
    rng = np.random.default_rng(1)
    for _ in range(60):
        chain = random_chain(rng, ["Tx", "Ty", "Rz"])
        names = [e.value for e in chain if e.is_variable]
        syms = {n: sp.Symbol(n) for n in names}
        vals = {n: rng.normal() for n in names}
        phi, x, y = planar_closure(chain, syms)
        m = chain_transform(chain, vals)
        p = evaluate(phi, syms, vals) if phi.free_symbols else float(phi)
        assert math.isclose(math.cos(p), m[0, 0], abs_tol=1e-12) and math.isclose(math.sin(p), m[1, 0], abs_tol=1e-12)
        assert math.isclose(evaluate(sp.sympify(x), syms, vals), m[0, 3], abs_tol=1e-12)
        assert math.isclose(evaluate(sp.sympify(y), syms, vals), m[1, 3], abs_tol=1e-12)


def test_loop_equations_vanish_on_closed_loops_and_not_elsewhere():
    rng = np.random.default_rng(2)
    for planar in (True, False):
        for _ in range(15):
            chain = random_chain(rng, ["Tx", "Ty", "Rz"] if planar else KINDS, 7)
            names = sorted({e.value for e in chain if e.is_variable})
            if not names:
                continue
            syms = {n: sp.Symbol(n) for n in names}
            vals = {n: rng.normal() for n in names}
            # a loop that closes at vals: the chain, then its numeric inverse as constants
            m = np.linalg.inv(chain_transform(chain, vals))
            closing = constant_chain(m, planar)
            loop = tuple(chain) + closing
            assert np.allclose(chain_transform(loop, vals), np.eye(4), atol=1e-12)
            for split in (True, False):
                eqs = loop_equations(loop, syms, split=split)
                assert is_planar(loop) == planar
                assert all(abs(evaluate(e, syms, vals)) < 1e-9 for _, e, _ in eqs)
                off = {k: v + 0.3 for k, v in vals.items()}
                if not np.allclose(chain_transform(loop, off), np.eye(4), atol=1e-6):
                    assert max(abs(evaluate(e, syms, off)) for _, e, _ in eqs) > 1e-6
                primaries = [e for e in eqs if e[2]]
                assert len(primaries) <= (3 if planar else 6)


def constant_chain(m, planar):
    """Elementary constants whose product is the 4×4 transform ``m``."""
    r = m[:3, :3]
    if planar:
        return link(("Tx", m[0, 3]), ("Ty", m[1, 3]), ("Rz", math.atan2(r[1, 0], r[0, 0])))
    pitch = math.asin(-r[2, 0])
    yaw = math.atan2(r[1, 0], r[0, 0])
    roll = math.atan2(r[2, 1], r[2, 2])
    return link(("Tx", m[0, 3]), ("Ty", m[1, 3]), ("Tz", m[2, 3]), ("Rz", yaw), ("Ry", pitch), ("Rx", roll))


def test_split_is_a_cyclic_cut():
    chain = link(("Rz", "a"), ("Tx", 1.0), ("Rz", "b"), ("Tx", 2.0), ("Rz", "c"), ("Tx", 3.0), ("Rz", "d"))
    a, b = split_loop(chain)
    assert a and b
    doubled = chain + chain
    joined = a + b
    assert any(doubled[s:s + len(chain)] == joined for s in range(len(chain)))


def test_four_bar_graph_and_store():
    g = KinematicGraph("ground")
    g.add_link("ground", "crank", link(("Rz", 0.7)))
    g.add_link("crank", "coupler", link(("Tx", 1.5), ("Rz", "A")))
    g.add_link("coupler", "rocker", link(("Tx", 3.5), ("Rz", "B")))
    g.add_link("rocker", "ground", link(("Tx", 3.0), ("Rz", "O4"), ("Tx", -4.0)))
    g.rebuild_tree()
    assert len(g.cycles) == 1
    store = ConstraintStore()
    for n in "A", "B", "O4":
        store.add_variable(n, -math.pi, math.pi)
    add_loops(store, g)
    assert [e.primary for e in store.equations] == [True, True, True, False]
    assert store.is_square()
    # each variable occurs at most once in each translation equation (compact form)
    for eq in store.equations[:2]:
        for s in store.symbols:
            assert sum(1 for node in sp.preorder_traversal(eq.expr) if node == s) <= 1
