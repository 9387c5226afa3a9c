"""A warning before a solve that would not end: a solution set of positive dimension.

With ``m`` independent equations in ``n`` unknowns the solutions form a set of
dimension ``d = n - m`` (a curve, a surface), and bisection covers it with boxes
narrower than epsilon: about ``(w / ε)^d`` of them for unknowns of width ``w``
(:func:`box_estimate`), every one kept in memory. At the default epsilon that is
millions or billions of boxes, a run that seems to hang. An equation that holds
everywhere (``sin(x)^2 + cos(x)^2 = 1``) counts for nothing: :func:`identities`
finds the equations that are zero at every point tried. Inequalities cut a region of
the box and lower no dimension; an unknown without finite bounds makes a set of
positive dimension that no cover ends. A front end may add its own warning
(``Model.advice``, gathered by :func:`model_warnings`).

:func:`size_warning` says so in one line, for ``cuik solve`` and ``cuik compare``
to print on stderr when no limit (``--timeout``, ``--max-boxes``) is set.
"""

from __future__ import annotations

import math

import numpy as np

#: a run whose estimate is below this many boxes gets no warning (a second or so)
WARN_BOXES = 1e6

#: random points at which an equation is evaluated to tell an identity
IDENTITY_POINTS = 4

#: equations larger than this (tree nodes) are not tried as identities (the test compiles a tape)
IDENTITY_MAX_NODES = 2000


def box_estimate(widths, epsilon: float, dimension: int) -> float:
    """About how many boxes narrower than ``epsilon`` cover a ``dimension``-dimensional
    solution set in a box of the given ``widths``: ``Π (w_i / ε)^(d / n)``, the
    ``d``-th power of the geometric mean of ``w_i / ε`` (each at least 1).

    Examples
    --------
    >>> round(box_estimate([4.0, 4.0], 1e-3, 1))   # a curve across [-2, 2]^2
    4000
    """
    ratios = [max(w / epsilon, 1.0) for w in widths if w > 0 and math.isfinite(w)]
    if not ratios or dimension <= 0:
        return 1.0
    log_mean = sum(math.log(r) for r in ratios) / len(ratios)
    return math.exp(min(dimension * log_mean, 700.0))


def identities(store, points: int = IDENTITY_POINTS, seed: int = 0) -> list:
    """The primary equations of ``store`` whose interval value contains 0 at each of
    ``points`` random points of the initial box: identities, most likely (a true
    equation vanishes on a set of measure zero)."""
    from cuik.core.tape import Tape, tree_size

    lo0, hi0 = store.initial_box()
    if not len(lo0):
        return []
    lo = np.clip(lo0, -1e6, 1e6)
    hi = np.maximum(np.clip(hi0, -1e6, 1e6), lo)
    x = lo + (hi - lo) * _scattered(points, len(lo), seed)
    found = []
    for e in store.primary_equations():
        if not e.expr.free_symbols or tree_size([e.expr], IDENTITY_MAX_NODES) > IDENTITY_MAX_NODES:
            continue
        tape = Tape([e.expr], store.symbols)
        with np.errstate(all="ignore"):
            L, H = tape.forward(x, x.copy())
        out = tape.outputs[0]
        vl, vh = np.broadcast_to(L[out], (points,)), np.broadcast_to(H[out], (points,))
        if np.all(vl <= 0) and np.all(vh >= 0):
            found.append(e)
    return found


def _scattered(points: int, dims: int, seed: int = 0) -> np.ndarray:
    """``points`` points of the unit cube ``[0, 1)^dims``, spread and not on any lattice a
    model would have (a Kronecker sequence: ``frac((k + 1 + seed) · √p_j)`` for the j-th
    prime ``p_j``); numpy's random module costs 0.05 s to import, more than the test.

    Examples
    --------
    >>> x = _scattered(4, 3); x.shape, bool(((x > 0) & (x < 1)).all()), len(set(x[:, 0]))
    ((4, 3), True, 4)
    """
    primes, k = [], 2
    while len(primes) < dims:
        if all(k % p for p in primes):
            primes.append(k)
        k += 1
    steps = np.sqrt(np.array(primes, dtype=float))
    return np.modf(np.outer(np.arange(1, points + 1) + seed, steps))[0]


def size_warning(store, options) -> str | None:
    """One line (without the ``cuik: warning:`` prefix) when a solve of ``store`` with
    ``options`` would cover a solution set of positive dimension with very many boxes
    (at least :data:`WARN_BOXES`) and no limit would stop it; else None.

    A regular system with fewer equations than unknowns is left alone when the solver
    certifies manifold boxes (``options.manifold``, :mod:`cuik.core.manifold`): those
    need no epsilon cover. An identity needs one whatever the option.
    """
    from .report import plural

    if not options.bisect or options.timeout is not None or options.max_boxes is not None:
        return None
    read = set()
    for e in store.equations:
        read |= {s.name for s in e.expr.free_symbols}
    for c in store.contractors:
        read |= {store.names[j] for j in np.asarray(getattr(c, "variables", ()), dtype=int).tolist()}
    # an inequality cuts a region, it does not lower the dimension: only equations count
    primary = [e for e in store.primary_equations() if e.expr.free_symbols and not e.is_inequality]
    inequalities = [e for e in store.equations if e.is_inequality]
    n = len(read)
    if n == 0 or len(primary) > n:
        return None
    same = identities(store) if primary else []
    d = n - (len(primary) - len(same))
    unbounded = [v.name for v in store.variables if v.name in read and not math.isfinite(v.hi - v.lo)]
    if d <= 0:
        return None
    if unbounded:  # an unbounded set of positive dimension: no cover of it ends, certified boxes or not
        names = ", ".join(unbounded[:3]) + (", ..." if len(unbounded) > 3 else "")
        return (f"{plural(n, 'unknown')}, {plural(len(primary), 'equation')}: the solutions form "
                f"{_shape(d, n, inequalities)} that may reach infinity ({names} unbounded), which bisection "
                f"never covers: the run will not end; give {names} finite ranges, or pass --timeout or --max-boxes")
    if getattr(options, "manifold", False) and not same and primary:
        return None
    # inequalities alone: a box inside them is final at any width, so the cost is the
    # cover of the region's boundary, of one dimension less
    cost = n - 1 if inequalities and not primary else d
    if cost <= 0:
        return None
    estimate = box_estimate([v.hi - v.lo for v in store.variables if v.name in read], options.epsilon, cost)
    if estimate < WARN_BOXES:
        return None
    shape = "the solutions " + ("fill the box" if d == n and not inequalities else "form " + _shape(d, n, inequalities))
    if cost < d:
        shape += " whose boundary bisection covers with boxes narrower than epsilon"
    what = f"{plural(n, 'unknown')}, {plural(len(primary), 'equation')}"
    if inequalities:
        what += f", {plural(len(inequalities), 'inequality')}"
    if same:
        names = ", ".join(e.name for e in same[:3]) + (", ..." if len(same) > 3 else "")
        what += f" ({names} {'holds' if len(same) == 1 else 'hold'} at every point tried: an identity?)"
    size = f"{estimate:.0e}".replace("e+0", "e").replace("e+", "e")
    return (f"{what}: {shape}; at epsilon {options.epsilon:g} this may take about "
            f"{size} boxes, all kept in memory; pass --timeout or --max-boxes, or a larger --epsilon")


def _shape(d: int, n: int, inequalities) -> str:
    """``a curve``, ``a surface``, ``a region`` (full dimension, cut by inequalities)...

    Examples
    --------
    >>> _shape(1, 2, []), _shape(2, 2, ["g"]), _shape(3, 5, [])
    ('a curve', 'a region', 'a set of dimension 3')
    """
    if d == n:
        return "a region" if inequalities else "the whole box"
    return {1: "a curve", 2: "a surface"}.get(d, f"a set of dimension {d}")


def model_warnings(model, options) -> list[str]:
    """Every warning for a solve of ``model`` with ``options``: :func:`size_warning`, and
    the front end's own (``model.advice(options)``, e.g. an epsilon below a pose
    target's tolerance), each one line without the ``cuik: warning:`` prefix."""
    out = [size_warning(model.store, options)]
    advice = getattr(model, "advice", None)
    if advice is not None:
        out.append(advice(options))
    return [w for w in out if w]
