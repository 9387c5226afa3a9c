"""The equations ``expr = 0`` of a loop ``L1 · L2 · … · Ln = I``.

A loop is cut into two halves written ``A = B⁻¹`` so that each variable occurs few
times; planar loops give ``x, y, sin φ`` (primary: the square part interval
Newton sees) and ``cos φ = 1`` (pruning); spatial loops the translation and the
rotation entries ``R21, R02, R10`` (primary) and the others (pruning).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from .links import Elementary, Link, chain_matrix, inverse, is_planar, planar_closure


def _half_cost(chain: Sequence[Elementary], planar: bool) -> tuple[int, int]:
    """(variables in the translation part, occurrences of variables there) of a forward chain.

    A variable rotation occurs once in every later translation run (a run of
    constant translations counts once in a planar chain, where it is folded).
    """
    rotations: list[str] = []
    seen: set[str] = set()
    occurrences = 0
    pending = False
    for e in chain:
        if e.kind[0] == "T":
            if e.is_variable:
                occurrences += 1 + len(rotations)
                seen.add(e.value)
                seen.update(rotations)
            elif planar:
                pending = True
            else:
                occurrences += len(rotations)
                seen.update(rotations)
        else:
            if pending:
                occurrences += len(rotations)
                seen.update(rotations)
                pending = False
            if e.is_variable:
                rotations.append(e.value)
    if pending:
        occurrences += len(rotations)
        seen.update(rotations)
    return len(seen), occurrences


def split_loop(chain: Sequence[Elementary]) -> tuple[Link, Link]:
    """Split the loop ``chain = I`` into ``A · B = I``, to be written ``A = B⁻¹``.

    The loop is read from any start (a cyclic shift of a loop is the same loop,
    in another frame) and cut in two; the cut chosen minimises, over the
    translation part of ``A`` and of ``B⁻¹``, first the number of variables that
    occur, then the number of their occurrences, then the larger number of
    variables in one half. Each side of ``A = B⁻¹`` then holds about half of the
    variables, which is what makes HC4 tight (and, for a 6R arm with a spherical
    wrist, isolates the wrist centre equations).

    Notes
    -----
    Cost ``O(n³)`` for ``n`` elementary transforms (a cheap count on each of the
    ``O(n²)`` candidates; only cuts next to a variable are tried).
    """
    chain = tuple(chain)
    n = len(chain)
    planar = is_planar(chain)
    variables = [k for k, e in enumerate(chain) if e.is_variable]
    if n < 2 or len(variables) < 2:
        return chain, ()
    cuts = sorted({k for v in variables for k in (v, (v + 1) % n)})
    best = None
    for s in cuts:
        rotated = chain[s:] + chain[:s]
        for m in range(1, n):
            if (s + m) % n not in cuts:
                continue
            a, b = rotated[:m], rotated[m:]
            va, oa = _half_cost(a, planar)
            vb, ob = _half_cost(inverse(b), planar)
            ka = sum(e.is_variable for e in a)
            kb = sum(e.is_variable for e in b)
            cost = (va + vb, oa + ob, max(ka, kb), s, m)
            if best is None or cost < best[0]:
                best = (cost, a, b)
    return best[1], best[2]


def _is_identity_zero(expr: sp.Expr) -> bool:
    """True when ``expr`` is (numerically) identically zero: an equation ``0 = 0``."""
    if expr == 0:
        return True
    free = sorted(expr.free_symbols, key=str)
    if not free:
        return abs(float(expr)) < 1e-12
    f = sp.lambdify(free, expr, "math")
    rng = np.random.default_rng(12345)
    for _ in range(4):
        try:
            if abs(f(*rng.uniform(-3.0, 3.0, len(free)))) > 1e-12:
                return False
        except (ValueError, ZeroDivisionError, OverflowError):
            return False
    return True


def loop_equations(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol], split: bool = True):
    """The equations ``expr = 0`` of the loop ``chain = I``.

    Returns a list of ``(label, expr, primary)``. With ``split`` (the default)
    the loop is first cut by :func:`split_loop` into ``A · B = I`` and written
    ``A = B⁻¹``, each side with about half of the variables.

    Planar loops give ``x_A - x_{B⁻¹} = 0``, ``y_A - y_{B⁻¹} = 0``, ``sin φ = 0``
    (primary: the square part that interval Newton uses) and ``cos φ - 1 = 0``
    (which keeps φ ≡ 0 mod 2π, not π), φ the sum of all the loop's angles.

    Spatial loops give the translation ``t_A - t_{B⁻¹}`` and, with
    ``N = R_{B⁻¹}ᵀ R_A`` (the rotation of the whole loop, ``= I``), the entries
    ``N21, N02, N10`` (primary: near the identity they are the rotation vector, so
    the square system is regular wherever the mechanism is); the nine rotation
    entries ``R_A - R_{B⁻¹}`` prune only. Without ``split``, ``A`` is the whole
    loop and ``B⁻¹ = I``. Equations that reduce to identities are dropped.
    """
    chain = tuple(chain)
    a, b = split_loop(chain) if split else (chain, ())
    if is_planar(chain):
        phi_a, xa, ya = planar_closure(a, symbols)
        phi_b, xb, yb = planar_closure(inverse(b), symbols)
        phi = phi_a - phi_b
        candidates = [("x", xa - xb, True), ("y", ya - yb, True),
                      ("sin", sp.sin(phi), True), ("cos", sp.cos(phi) - 1, False)]
    else:
        ma = chain_matrix(a, symbols)
        mb = chain_matrix(inverse(b), symbols)
        if not b:
            n = ma
            candidates = [("tx", ma[0, 3], True), ("ty", ma[1, 3], True), ("tz", ma[2, 3], True)]
        else:
            n = mb[:3, :3].T * ma[:3, :3]
            candidates = [(f"t{'xyz'[i]}", ma[i, 3] - mb[i, 3], True) for i in range(3)]
        candidates += [("r21", n[2, 1], True), ("r02", n[0, 2], True), ("r10", n[1, 0], True)]
        if not b:
            candidates += [("r00", ma[0, 0] - 1, False), ("r11", ma[1, 1] - 1, False),
                           ("r22", ma[2, 2] - 1, False)]
        else:
            candidates += [(f"R{i}{j}", ma[i, j] - mb[i, j], False) for i in range(3) for j in range(3)]
    out = []
    for label, expr, primary in candidates:
        if _is_identity_zero(expr):
            continue  # an identity
        out.append((label, expr, primary))
    return out
