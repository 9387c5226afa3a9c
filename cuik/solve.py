"""Branch-and-prune: contraction to a fixpoint, optional bisection, certified clusters.

The loop works on batches of boxes (numpy arrays ``(B, n)``): each batch is
contracted by the propagator (HC4 on every equation and the store's own
contractors, with a budget), by CID shaving, and, for square systems, by
interval Newton steps (Hansen-Sengupta by default); boxes proved empty are
dropped, boxes narrower than ``epsilon`` are solutions, the others are bisected.
No step removes a true solution: every zero inside the initial box ends in a
solution box or, when a limit stops the run, in an unfinished box.

At the end, small uncertified clusters are polished (stronger contraction that
often proves them empty); solution boxes that touch or overlap form one cluster
(modulo 2π for whole-turn angles); a cluster whose ε-inflated hull passes the
Newton test holds exactly one solution and is certified.
"""

from __future__ import annotations

import enum
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import interval as I
from .contract import HansenSengupta, Krawczyk
from .propagate import Propagator
from .store import ConstraintStore, box_to_lists

#: boxes contracted together in one batch
BATCH = 256
#: Krawczyk steps on a box that is already certified, to converge it below epsilon
NEWTON_STEPS = 8
#: a bisection splits a variable at this fraction of its width (not 1/2, so that
#: symmetric problems do not put their roots on the cut)
SPLIT = 0.4551


#: contractor calls per propagation run, per contractor (then bisection takes over)
PROPAGATION_BUDGET = 3
#: CID slices per variable when the caller does not say (0 turns shaving off) ...
DEFAULT_SHAVE = 3
#: ... for systems with at most this many unknowns (shaving costs n·slices propagations)
SHAVE_MAX_VARIABLES = 12

#: the final polish of uncertified solution boxes shaves with this many times the slices
POLISH_SLICES_FACTOR = 2
#: ... in rounds of propagation and shaving, at most this many ...
POLISH_ROUNDS = 4
#: ... on the members of the clusters of at most this many boxes
POLISH_CLUSTER = 3

#: a box is "wide" while some variable spans more than this fraction of its initial
#: range (contraction has learned little about it): it is then split along its
#: relatively widest variable, not by smear
WIDE = 0.75

#: the interval Newton operators, by name
NEWTON = {"gauss-seidel": HansenSengupta, "krawczyk": Krawczyk}


class Status(enum.Enum):
    """How a run ended."""

    SOLVED = "solved"            #: every box processed; at least one solution box
    INFEASIBLE = "infeasible"    #: every box was discarded: proved, no solution in the initial box
    LIMIT = "limit"              #: stopped by --max-boxes or --timeout; unfinished boxes remain

    @property
    def exit_code(self) -> int:
        return {Status.SOLVED: 0, Status.INFEASIBLE: 1, Status.LIMIT: 3}[self]


@dataclass
class Cluster:
    """Solution boxes that touch or overlap: their hull and how many they are."""

    lo: np.ndarray
    hi: np.ndarray
    boxes: int
    certified: bool
    members: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list, repr=False)

    def contains(self, point, periodic: tuple[int, ...] = ()) -> bool:
        """True when ``point`` lies in the hull (the ``periodic`` components modulo 2π)."""
        point = np.asarray(point, dtype=float).copy()
        for j in periodic:  # bring the angle to the turn that starts at lo
            point[j] = self.lo[j] + np.mod(point[j] - self.lo[j], 2 * np.pi)
        return bool(np.all(self.lo <= point) and np.all(point <= self.hi))

    def to_json(self) -> dict:
        return {"box": box_to_lists(self.lo, self.hi), "boxes": self.boxes, "certified": self.certified}


@dataclass
class SolveResult:
    """The outcome of :func:`solve`."""

    status: Status
    variables: list[str]
    solutions: list[Cluster]
    unfinished: list[tuple[np.ndarray, np.ndarray]]
    stats: dict
    bisect: bool
    epsilon: float

    def to_json(self, model_name: str) -> dict:
        """The ``cuik solve --json`` document of the CLI contract."""
        return {
            "model": model_name,
            "bisect": self.bisect,
            "epsilon": self.epsilon,
            "status": self.status.value,
            "variables": list(self.variables),
            "solutions": [c.to_json() for c in self.solutions],
            "unfinished": [box_to_lists(lo, hi) for lo, hi in self.unfinished],
            "stats": dict(self.stats),
        }


def _bisection_scores(lo, hi, jac, w0=None):
    """Which variable to split.

    While some variable is wider than :data:`WIDE` of its initial range ``w0``,
    the relatively widest one: there the interval Jacobian overestimates so much
    that it says little. Then *smear-sum-relative* where the Jacobian is finite,
    ``score_j = Σ_i |J_ij| w_j / Σ_k |J_ik| w_k`` with ``|J_ij|`` the magnitude of
    the interval derivative and ``w`` the widths (Kearfott's smear heuristic);
    else the widest variable.
    """
    w = hi - lo
    scores = np.where(np.isfinite(w), w, 1e300)
    if jac is not None:
        jl, jh = jac
        mag = np.maximum(np.abs(jl), np.abs(jh))
        with np.errstate(all="ignore"):
            smear = mag * w[:, None, :]
            rel = smear / smear.sum(axis=2, keepdims=True)
            s = np.nansum(rel, axis=1)
        good = np.isfinite(s).all(axis=1) & (s.sum(axis=1) > 0) & np.isfinite(w).all(axis=1)
        # never split a variable already below the resolution when others are not
        s = np.where(w > 0, s, -1.0)
        scores = np.where(good[:, None], s, scores)
    if w0 is not None:
        with np.errstate(all="ignore"):
            relw = w / np.where(np.isfinite(w0) & (w0 > 0), w0, 1.0)
        wide = np.max(np.where(np.isfinite(relw), relw, 0.0), axis=1) > WIDE
        scores = np.where(wide[:, None], np.where(np.isfinite(relw), relw, 1e300), scores)
    return scores


def _pop_batch(stack_lo, stack_hi, take):
    """Take up to ``take`` of the newest boxes off the stack (depth-first order)."""
    parts_lo, parts_hi, got = [], [], 0
    while stack_lo and got < take:
        blo, bhi = stack_lo.pop(), stack_hi.pop()
        need = take - got
        if len(blo) > need:
            stack_lo.append(blo[:-need])
            stack_hi.append(bhi[:-need])
            blo, bhi = blo[-need:], bhi[-need:]
        parts_lo.append(blo)
        parts_hi.append(bhi)
        got += len(blo)
    return np.concatenate(parts_lo), np.concatenate(parts_hi)


def _bisect(lo, hi, jac, epsilon, free=(), w0=None):
    """Split every box in two along its best variable (:func:`_bisection_scores`),
    at :data:`SPLIT` of its width; both halves share the cut, so no point is lost.
    Returns the ``2B`` children (right halves first)."""
    scores = _bisection_scores(lo, hi, jac, w0)
    # a variable at resolution is never split while another is wider than epsilon
    scores = np.where((hi - lo) > epsilon, scores, -np.inf)
    scores[:, list(free)] = -np.inf
    var = np.argmax(scores, axis=1)
    rows = np.arange(len(lo))
    a, b = lo[rows, var], hi[rows, var]
    with np.errstate(invalid="ignore", over="ignore"):
        cut = a + SPLIT * (b - a)
    cut = np.clip(np.where(np.isfinite(cut), cut, I.midpoint(a, b)), a, b)
    left_hi = hi.copy()
    left_hi[rows, var] = cut
    right_lo = lo.copy()
    right_lo[rows, var] = cut
    return np.concatenate([right_lo, lo]), np.concatenate([hi, left_hi])


def _clusters(boxes_lo, boxes_hi, periodic=()):
    """Group boxes that touch or overlap (union-find on pairwise intersection).

    ``periodic`` lists ``(j, lo, hi)`` for angles whose domain ``[lo, hi]`` is one
    whole turn: there a box touching ``lo`` also touches a box touching ``hi``.
    """
    S = len(boxes_lo)
    parent = list(range(S))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    if S:
        L = np.array(boxes_lo)
        H = np.array(boxes_hi)
        for i in range(S):
            meet = (L[i] <= H[i + 1:]) & (L[i + 1:] <= H[i])
            for j, dlo, dhi in periodic:
                wrap = ((L[i, j] <= dlo) & (H[i + 1:, j] >= dhi)) | ((L[i + 1:, j] <= dlo) & (H[i, j] >= dhi))
                meet[:, j] |= wrap
            for k in np.nonzero(np.all(meet, axis=1))[0] + i + 1:
                ra, rb = find(i), find(int(k))
                if ra != rb:
                    parent[rb] = ra
    groups: dict[int, list[int]] = {}
    for i in range(S):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def _periodic_hull(intervals, dlo, dhi):
    """The shortest arc ``[a, b]`` (``b`` may pass ``dhi``) holding every interval,
    on the circle ``[dlo, dhi)`` of period ``dhi - dlo``: the complement of the
    largest gap between the merged intervals."""
    period = dhi - dlo
    segs = []
    for a, b in sorted(intervals):
        if segs and a <= segs[-1][1]:
            segs[-1][1] = max(segs[-1][1], b)
        else:
            segs.append([a, b])
    best, arc = segs[0][0] + period - segs[-1][1], (segs[0][0], segs[-1][1])  # the wrap gap
    for (a0, b0), (a1, b1) in zip(segs, segs[1:]):
        if a1 - b0 > best:
            best, arc = a1 - b0, (a1, float(I.up(b0 + I.TWO_PI[1] * period / (2 * np.pi))))
    if best <= 0:
        return dlo, dhi
    return arc


def solve(store: ConstraintStore, *, epsilon: float = 1e-8, bisect: bool = True,
          max_boxes: int | None = None, timeout: float | None = None,
          batch: int = BATCH, progress: Callable[[dict], None] | None = None,
          initial: tuple[np.ndarray, np.ndarray] | None = None,
          shave_slices: int | None = None, newton_method: str = "gauss-seidel",
          grouped: bool | None = None) -> SolveResult:
    """Branch-and-prune on the store.

    Parameters
    ----------
    store : ConstraintStore
        Variables, equations and contractors.
    epsilon : float
        A box narrower than this in every variable is a solution box.
    bisect : bool
        Without bisection the answer is the pruned initial box (at most one solution).
    max_boxes, timeout : optional
        Limits: when one is reached, the boxes not yet processed are reported as
        unfinished (never dropped) and the status is :attr:`Status.LIMIT`.
    batch : int
        Boxes contracted together.
    progress : callable, optional
        Called about once a second with the statistics so far.
    initial : pair of arrays, optional
        A start box other than the store's domains.
    shave_slices : int, optional
        CID shaving with this many slices per variable after each propagation
        (0: off; default :data:`DEFAULT_SHAVE` for small systems).
    newton_method : {"gauss-seidel", "krawczyk"}
        The interval Newton operator used on square systems.
    grouped : bool, optional
        One HC4 contractor over all equations (their common DAG: shared
        subexpressions evaluated once) instead of one per equation. Default: for
        systems of at most :data:`SHAVE_MAX_VARIABLES` unknowns, where every
        equation shares variables with the others and the agenda saves little.

    Returns
    -------
    SolveResult
    """
    with I.quiet():  # numpy's warnings off once for the run, not at every operation
        return _solve(store, epsilon, bisect, max_boxes, timeout, batch, progress, initial,
                      shave_slices, newton_method, grouped)


def _solve(store, epsilon, bisect, max_boxes, timeout, batch, progress, initial,
           shave_slices, newton_method, grouped) -> SolveResult:
    t0 = time.perf_counter()
    names = store.names
    n = len(names)
    if grouped is None:
        grouped = n <= SHAVE_MAX_VARIABLES
    prop = store.compiled(("propagator", grouped), lambda: Propagator.from_store(store, grouped=grouped))
    # a slowly converging fixpoint costs more than a bisection: cap each run
    prop.max_steps = PROPAGATION_BUDGET * max(len(prop.contractors), 1)
    if shave_slices is None:
        shave_slices = DEFAULT_SHAVE if n <= SHAVE_MAX_VARIABLES else 0
    newton = None
    if store.is_square():
        newton = store.compiled(("newton", newton_method), lambda: NEWTON[newton_method](
            [e.expr for e in store.primary_equations()], store.symbols))
    read = set()
    for c in prop.contractors:
        read.update(np.asarray(c.variables).tolist())
    constrained = np.array(sorted(read), dtype=int)
    free = [j for j in range(n) if j not in read]
    lo0, hi0 = initial if initial is not None else store.initial_box()
    w0 = np.asarray(hi0, dtype=float) - np.asarray(lo0, dtype=float)
    stack_lo = [np.asarray(lo0, dtype=float)[None]]
    stack_hi = [np.asarray(hi0, dtype=float)[None]]
    pending = 1
    sol_lo, sol_hi, sol_cert = [], [], []
    stats = {"boxes_processed": 0, "bisections": 0, "empty_boxes": 0, "solution_boxes": 0,
             "certified_boxes": 0, "seconds": 0.0}
    last_report = t0
    stopped = False

    while pending:
        if (max_boxes is not None and stats["boxes_processed"] >= max_boxes) or \
                (timeout is not None and time.perf_counter() - t0 >= timeout):
            stopped = True
            break
        # take the newest boxes (depth-first keeps the stack small)
        take = batch if max_boxes is None else max(1, min(batch, max_boxes - stats["boxes_processed"]))
        batch_lo, batch_hi = _pop_batch(stack_lo, stack_hi, take)
        got = len(batch_lo)
        pending -= got
        lo, hi = batch_lo.copy(), batch_hi.copy()
        stats["boxes_processed"] += got

        try:
            lo, hi, certified, jac = _contract(prop, newton, lo, hi, epsilon, shave_slices)
        except KeyboardInterrupt:
            # Ctrl-C: the batch in hand goes back, unprocessed; what is done is kept
            stack_lo.append(batch_lo)
            stack_hi.append(batch_hi)
            stats["boxes_processed"] -= got
            stats["interrupted"] = True
            stopped = True
            break
        alive = ~np.any(lo > hi, axis=1) & ~np.any(np.isnan(lo) | np.isnan(hi), axis=1)
        stats["empty_boxes"] += int((~alive).sum())
        lo, hi, certified = lo[alive], hi[alive], certified[alive]
        if jac is not None:
            jac = (jac[0][alive], jac[1][alive])
        if not len(lo):
            continue
        w = hi - lo
        # an unknown that no constraint reads is free: its whole range is solution,
        # so it is never bisected and never held to epsilon
        small = np.all(w[:, constrained] <= epsilon, axis=1)
        done = small | (not bisect)
        if done.any():
            sol_lo.extend(lo[done])
            sol_hi.extend(hi[done])
            sol_cert.extend(certified[done])
        rest = ~done
        if rest.any():
            rlo, rhi = lo[rest], hi[rest]
            children_lo, children_hi = _bisect(rlo, rhi, None if jac is None else (jac[0][rest], jac[1][rest]),
                                               epsilon, free, w0)
            stack_lo.append(children_lo)
            stack_hi.append(children_hi)
            pending += 2 * len(rlo)
            stats["bisections"] += len(rlo)
        now = time.perf_counter()
        if progress is not None and now - last_report >= 1.0:
            last_report = now
            progress({**stats, "pending": pending, "solution_boxes": len(sol_lo), "seconds": now - t0})

    unfinished = []
    if stopped:
        for blo, bhi in zip(stack_lo, stack_hi):
            unfinished.extend(zip(blo, bhi))
    periodic = [(j, v.lo, v.hi) for j, v in enumerate(store.variables)
                if v.periodic and abs((v.hi - v.lo) - 2 * np.pi) <= 1e-12 * (1 + abs(v.hi))]
    if sol_lo and bisect:
        small = {i for g in _clusters(sol_lo, sol_hi, periodic) if len(g) <= POLISH_CLUSTER for i in g}
        sol_lo, sol_hi, sol_cert, dropped = _polish(prop, sol_lo, sol_hi, sol_cert,
                                                    max(shave_slices, 1) * POLISH_SLICES_FACTOR, small)
        stats["empty_boxes"] += dropped
    clusters = _make_clusters(sol_lo, sol_hi, sol_cert, newton, periodic)
    stats["solution_boxes"] = len(sol_lo)
    stats["certified_boxes"] = int(np.sum(sol_cert)) if sol_cert else 0
    stats["seconds"] = round(time.perf_counter() - t0, 6)
    if stopped and unfinished:
        status = Status.LIMIT
    elif clusters:
        status = Status.SOLVED
    else:
        status = Status.INFEASIBLE
    return SolveResult(status, names, clusters, unfinished, stats, bisect, epsilon)


def shave(prop: Propagator, lo, hi, slices: int = 3):
    """Constructive-interval-disjunction (CID) contraction of a batch of boxes.

    For every variable ``j``, the box is cut into ``slices`` slices along ``j``,
    each slice is propagated, and the hull of what remains replaces the box;
    the results for all ``j`` are intersected::

        X ← ∩_j hull_k propagate(X with x_j ∈ slice_k)

    Every solution lies in some slice and survives its propagation, so it stays
    in the hull (Trombettoni & Chabert 2007, "Constructive interval disjunction").
    All ``B · n · slices`` slice boxes are propagated together, as one batch.
    """
    B, n = lo.shape
    w = hi - lo
    cols = [j for j in range(n) if np.any(np.isfinite(w[:, j]) & (w[:, j] > 0))]
    if not cols:
        return lo, hi
    k = len(cols)
    # (B, k, slices, n) slice boxes
    slo = np.repeat(np.repeat(lo[:, None, None, :], k, axis=1), slices, axis=2)
    shi = np.repeat(np.repeat(hi[:, None, None, :], k, axis=1), slices, axis=2)
    frac = np.arange(slices + 1) / slices
    for a, j in enumerate(cols):
        cuts = lo[:, j, None] + frac[None, :] * w[:, j, None]  # (B, slices+1)
        cuts[:, 0], cuts[:, -1] = lo[:, j], hi[:, j]
        slo[:, a, :, j] = cuts[:, :-1]
        shi[:, a, :, j] = cuts[:, 1:]
    flo, fhi = prop.run(slo.reshape(-1, n), shi.reshape(-1, n))
    flo, fhi = flo.reshape(B, k, slices, n), fhi.reshape(B, k, slices, n)
    dead = np.any(flo > fhi, axis=3, keepdims=True)
    hlo = np.where(dead, np.inf, flo).min(axis=2)    # hull over the slices: (B, k, n)
    hhi = np.where(dead, -np.inf, fhi).max(axis=2)
    nlo = np.maximum(lo, hlo.max(axis=1))            # intersection over the variables
    nhi = np.minimum(hi, hhi.min(axis=1))
    return nlo, nhi


def _contract(prop: Propagator, newton: Krawczyk | None, lo, hi, epsilon, slices=0):
    """Propagate to a fixpoint (and shave), then Krawczyk; iterate while Krawczyk helps."""
    B = lo.shape[0]
    lo, hi = prop.run(lo, hi)
    if slices:
        alive = ~np.any(lo > hi, axis=1)
        if alive.any():
            lo[alive], hi[alive] = shave(prop, lo[alive], hi[alive], slices)
    certified = np.zeros(B, dtype=bool)
    jac = None
    if newton is None:
        return lo, hi, certified, jac
    for step in range(NEWTON_STEPS):
        alive = ~np.any(lo > hi, axis=1)
        if not alive.any():
            break
        idx = np.nonzero(alive)[0]
        w_before = hi[idx] - lo[idx]
        nlo, nhi, cert, j = newton.contract(lo[idx], hi[idx])
        if jac is None:
            jac = (np.zeros((B, newton.n, newton.n)), np.zeros((B, newton.n, newton.n)))
        jac[0][idx], jac[1][idx] = j
        lo[idx], hi[idx] = nlo, nhi
        certified[idx] |= cert
        w_after = nhi - nlo
        # keep iterating where Newton still contracts a lot: on a certified box
        # it converges quadratically, down to the rounding level (tight boxes
        # whose midpoints close the loops to machine precision)
        gain = np.any(w_after < 0.5 * w_before, axis=1)
        active = gain & (cert | ~np.all(w_after <= epsilon, axis=1))
        if not active.any():
            break
        if step == 0:
            # re-run the propagator on boxes Krawczyk narrowed
            lo, hi = prop.run(lo, hi)
    return lo, hi, certified, jac


def _polish(prop: Propagator, sol_lo, sol_hi, sol_cert, slices, candidates):
    """Try harder to discard the uncertified solution boxes, once, at the end.

    Boxes narrower than epsilon that no proof certifies may hold no solution at
    all (interval overestimation kept them). Propagation without a budget and
    finer shaving, repeated, often prove them empty: such boxes are dropped, the
    others narrowed. Contraction keeps every solution, so nothing is lost, and
    the boxes of a curve keep touching (each keeps the points where the curve
    crosses into its neighbour).

    ``candidates`` are the indices of the boxes to try (the members of small
    clusters: the long clusters covering a curve are left as they are).
    Returns the new solution lists and how many boxes were proved empty.
    """
    todo = [i for i, c in enumerate(sol_cert) if not c and i in candidates]
    if not todo:
        return sol_lo, sol_hi, sol_cert, 0
    lo = np.array([sol_lo[i] for i in todo])
    hi = np.array([sol_hi[i] for i in todo])
    budget = prop.max_steps
    prop.max_steps = 4 * budget if budget else None
    try:
        for _ in range(POLISH_ROUNDS):
            before = hi - lo
            lo, hi = prop.run(lo, hi)
            alive = ~np.any(lo > hi, axis=1)
            if alive.any():
                lo[alive], hi[alive] = shave(prop, lo[alive], hi[alive], slices)
            with np.errstate(invalid="ignore"):
                still = np.nan_to_num((hi - lo) - 0.9 * before, nan=0.0) >= 0
            if np.all(still):
                break  # no box moved by more than 10 %: done
    finally:
        prop.max_steps = budget
    alive = ~np.any(~(lo <= hi), axis=1)
    tried = set(todo)
    keep = [i for i in range(len(sol_lo)) if i not in tried]   # every box not tried stays
    new_lo = [sol_lo[i] for i in keep] + [lo[k] for k in range(len(todo)) if alive[k]]
    new_hi = [sol_hi[i] for i in keep] + [hi[k] for k in range(len(todo)) if alive[k]]
    new_cert = [sol_cert[i] for i in keep] + [False] * int(alive.sum())
    return new_lo, new_hi, new_cert, int((~alive).sum())


def _certify_hull(newton: Krawczyk, lo, hi):
    """Try to prove that the box ``[lo, hi]`` (a cluster's hull) holds exactly one zero.

    Contraction often leaves a box so thin that rounding makes ``K(X) ⊂ int X``
    impossible, so the test runs on an inflated box ``X' ⊇ X``
    (``X' = m + (1 + δ)(X - m) ± η``, ε-inflation after Rump). If ``K(X') ⊂ int X'``,
    ``X'`` holds exactly one zero, which lies in ``X' ∩ K(X')``: that box replaces
    the hull. Every zero of ``X`` is in ``X'``, hence in the new box: nothing is lost.
    """
    m = I.midpoint(lo, hi)
    for delta, eta in ((0.0, 0.0), (0.1, 1e-12), (1.0, 1e-10), (10.0, 1e-8)):
        r = 0.5 * (hi - lo) * (1 + delta) + eta * (1.0 + np.abs(m))
        xlo, xhi = I.down(np.minimum(lo, m - r)), I.up(np.maximum(hi, m + r))
        klo, khi, cert, _ = newton.contract(xlo[None].copy(), xhi[None].copy())
        if cert[0]:
            return klo[0], khi[0], True
    return lo, hi, False


def _make_clusters(sol_lo, sol_hi, sol_cert, newton, periodic=()):
    groups = _clusters(sol_lo, sol_hi, periodic)
    clusters = []
    for g in groups:
        glo = np.min([sol_lo[i] for i in g], axis=0)
        ghi = np.max([sol_hi[i] for i in g], axis=0)
        for j, dlo, dhi in periodic:
            if len(g) > 1:
                glo[j], ghi[j] = _periodic_hull([(sol_lo[i][j], sol_hi[i][j]) for i in g], dlo, dhi)
        certified = False
        if newton is not None:
            if len(g) == 1 and sol_cert[g[0]]:
                certified = True
            else:
                glo, ghi, certified = _certify_hull(newton, glo, ghi)
        clusters.append(Cluster(glo, ghi, len(g), certified,
                                [(sol_lo[i], sol_hi[i]) for i in g]))
    clusters.sort(key=lambda c: tuple(c.lo))
    return clusters


def progress_printer(stream=sys.stderr):
    """A ``progress`` callback that rewrites one status line on a terminal."""

    def report(s):
        stream.write(f"\r  {s['boxes_processed']} boxes, {s['pending']} pending, "
                     f"{s['solution_boxes']} solution boxes, {s['seconds']:.1f} s ")
        stream.flush()

    return report
