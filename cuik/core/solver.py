"""Branch-and-prune: contraction to a fixpoint, optional bisection, certified clusters.

The loop works on batches of boxes (numpy arrays ``(B, n)``): each batch is
contracted by the propagator (HC4 on every equation and the store's own
contractors, with a budget), by CID shaving, and, for square systems, by
interval Newton steps (Hansen-Sengupta by default); boxes proved empty are
dropped, boxes narrower than ``epsilon`` are solutions, the others are bisected.
No step removes a true solution: every zero inside the initial box ends in a
solution box or, when a limit stops the run, in an unfinished box.

At the end, small uncertified clusters are polished (:mod:`cuik.core.polish`);
solution boxes that touch or overlap form one cluster (modulo 2π for whole-turn
angles); a cluster whose ε-inflated hull passes the Newton test holds exactly
one solution and is certified (:mod:`cuik.core.clusters`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import interval as iv
from . import kernel
from .bisection import SPLIT, WIDE, WIDE_UNSHAVED
from .clusters import group_boxes, make_clusters, ungrouped
from .errors import Deadline, caused_by_interrupt
from .inequality import InequalityCheck
from .manifold import ManifoldCover, ParametricKrawczyk
from .newton import MAX_CONDITION, NEWTON, Krawczyk, Linearization
from .polish import polish
from .propagate import Propagator
from .result import SolveResult, Status
from .sigint import alarm_held, sigint_held
from .store import ConstraintStore
from .xtaylor import XTaylor

#: the shaving contractors (``SolverOptions.shave_method``)
SHAVE_METHODS = ("cid", "3bcid", "acid")
#: with a timeout, the loop stops early enough to report its boxes: this long a bound
#: in JSON (``cuik solve --json``: measured 1.3 to 1.8 µs a number, float repr and the
#: encoder, on 3,000 to 10,000 boxes of 100 to 1,000 unknowns, a 2-core machine at load 1 to 3)
REPORT_SECONDS_PER_NUMBER = 1.5e-6
#: ... and to group and cluster them first: this long a box (the grid grouping of
#: 2·10^5 boxes on a sphere and their clusters: about 2 s on a 2-core machine)
FINISH_SECONDS_PER_BOX = 1e-5
#: the text report (``cuik solve`` without ``--json``) writes every unknown of a solution
#: cluster as ``mid ± rad`` in exact decimals (:func:`cuik.app.report.interval_text`):
#: measured 33 to 34 µs a cell (50 to 300 clusters of 100 to 1,000 unknowns, a 2-core
#: machine at load 3), taken as 40 µs; of the unfinished boxes it writes only their count
#: (measured under 0.1 µs a box: nothing but the grouping's FINISH_SECONDS_PER_BOX)
TEXT_SECONDS_PER_CELL = 4e-5


@dataclass(frozen=True)
class ReportCost:
    """What the report of a solve costs, by box: with a timeout, the loop stops this
    long before it (:attr:`SolverOptions.report`; REPORT_RESERVE_CAP of the timeout at most).

    The cost is counted on the boxes the run holds when the loop checks its limits:
    the solution boxes found (each one taken as a cluster of its own, as the report
    writes them when there was no time to group them) and the unfinished ones.

    Attributes
    ----------
    solution_per_unknown : float
        Seconds per unknown of a solution box (JSON: its hull's two numbers; text:
        one ``mid ± rad`` cell, :data:`TEXT_SECONDS_PER_CELL`).
    unfinished_per_unknown : float
        Seconds per unknown of an unfinished box (JSON: two numbers; text: 0, the
        report counts them).
    per_box : float
        Seconds per box, found or left, whatever the format: grouping and clustering
        the solution boxes, the result's lists (:data:`FINISH_SECONDS_PER_BOX`).

    Examples
    --------
    >>> round(JSON_REPORT.seconds(1000, solutions=0, unfinished=3000), 3)
    9.03
    >>> round(TEXT_REPORT.seconds(1000, solutions=0, unfinished=3000), 3)
    0.03
    """

    solution_per_unknown: float
    unfinished_per_unknown: float
    per_box: float = FINISH_SECONDS_PER_BOX

    def __post_init__(self):
        for name in ("solution_per_unknown", "unfinished_per_unknown", "per_box"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0 <= value < float("inf")):
                raise ValueError(f"ReportCost.{name} must be a finite number >= 0, got {value!r}")

    def seconds(self, n: int, solutions: int, unfinished: int) -> float:
        """The report's seconds for ``solutions`` solution boxes and ``unfinished`` boxes of ``n`` unknowns."""
        return ((self.solution_per_unknown * n + self.per_box) * solutions
                + (self.unfinished_per_unknown * n + self.per_box) * unfinished)


#: ``cuik solve --json`` (and the Python API's default, the reserve it always had): every
#: box, found or left, written as 2n numbers of :data:`REPORT_SECONDS_PER_NUMBER`
JSON_REPORT = ReportCost(2 * REPORT_SECONDS_PER_NUMBER, 2 * REPORT_SECONDS_PER_NUMBER)
#: ``cuik solve`` as text: each solution box a row of n cells, the unfinished boxes counted
TEXT_REPORT = ReportCost(TEXT_SECONDS_PER_CELL, 0.0)
#: boxes contracted together in one batch
BATCH = 256
#: the compiled loop returns to Python about this often (limits, progress, Ctrl-C)
SEARCH_CALL_SECONDS = 0.02
#: boxes in the first call (the next ones are sized by the time a box took)
SEARCH_FIRST_CALL = 8
#: interval Newton works on dense n×n matrices (n³ operations a step): above this many
#: unknowns it is off (HC4, shaving and bisection only; the clusters are not certified)
NEWTON_MAX_UNKNOWNS = 300
#: interval Newton steps on a box, at most, while they still narrow it
NEWTON_STEPS = 8
#: contractor calls per propagation run, per contractor (then bisection takes over)
PROPAGATION_BUDGET = 10
#: systems of at most this many unknowns get one HC4 contractor over all their
#: equations by default (``SolverOptions.grouped``)
SHAVE_MAX_VARIABLES = 12
#: the compiled loop shaves systems of up to BCID_MAX_VARIABLES unknowns by 3BCID with
#: BCID_SLICES slices, in up to BCID_ROUNDS rounds (2 or 3 propagations a variable where
#: the box is tight, so fine slices are cheap; measured in benchmarks/bench_engine.py)
BCID_SLICES = 32
BCID_ROUNDS = 4
BCID_MAX_VARIABLES = 100
#: ... but systems of at most BCID_SMALL_SYSTEM unknowns with BCID_SMALL_SLICES slices in
#: BCID_SMALL_ROUNDS rounds (IBEX's 3BCID default, 10 slices): there a bisection costs
#: less than the finer shaving saves (measured, 3-RPR: the same 11 boxes in 2.4 ms
#: instead of 8.4 ms; cyclohexane: 55 boxes in 10 ms instead of 39 in 30 ms)
BCID_SMALL_SYSTEM = 4
BCID_SMALL_SLICES = 10
BCID_SMALL_ROUNDS = 2
#: shaving is repeated, at most this many rounds, while a round narrows some box by
#: more than SHAVE_GAIN of a width (3BCID's fixpoint, cut short)
SHAVE_ROUNDS = 2
SHAVE_GAIN = 0.1
#: the final polish shaves with this many times the slices ...
POLISH_SLICES_FACTOR = 2
#: ... and this many times the propagation budget ...
POLISH_BUDGET_FACTOR = 4
#: ... on the members of the clusters of at most this many boxes
POLISH_CLUSTER = 3
#: with a timeout T, the grouping, the polish and the certification are tried until
#: T + max(FINISH_GRACE, FINISH_GRACE_RATIO · T) seconds (then skipped: sound, less tight):
#: half of the command's promise, T + max(1 s, 5 %), the other half for the output
FINISH_GRACE = 0.5
FINISH_GRACE_RATIO = 0.025
#: the report's reserve (:class:`ReportCost`) is at most this fraction of the timeout:
#: the loop keeps a tenth of it whatever it holds. Not a half: a 1,000-unknown file's
#: 2,600 to 4,000 unfinished boxes at T/2 are 5 to 8 million JSON numbers, which took
#: the command to 13.9 and 14.4 s with --timeout 10 (BroydenTri-1000, ExtendedFreud-1000);
#: and 350,000 to 530,000 solution boxes of a sphere at T/2 left their grouping no time
#: (each box then a cluster of its own in the report: 41 to 56 s). A longer limit still
#: never stops the loop sooner: T - min(c·T, r) grows with T for any c < 1
REPORT_RESERVE_CAP = 0.9


@dataclass(frozen=True)
class SolverOptions:
    """How :class:`Solver` works.

    Attributes
    ----------
    epsilon : float
        A box narrower than this in every constrained variable is a solution box.
    bisect : bool
        Without bisection the answer is the pruned initial box (at most one solution).
    max_boxes : int, optional
        Stop after processing this many boxes (:attr:`Status.BOX_LIMIT`).
    timeout : float, optional
        Stop after this many seconds (:attr:`Status.TIME_LIMIT`). Either way the
        boxes not yet processed are reported as unfinished, never dropped.
    batch : int
        Boxes contracted together.
    shave_slices : int, optional
        CID shaving with this many slices per variable after each propagation
        (0: off). Default: :data:`BCID_SLICES` (3BCID) for systems of at most
        :data:`BCID_MAX_VARIABLES` unknowns (:data:`BCID_SMALL_SLICES` for at most
        :data:`BCID_SMALL_SYSTEM`); else off (:func:`search_plan`).
    shave_method : {"cid", "3bcid", "acid"}, optional
        How the slices are used:
        ``cid`` propagates every slice and keeps their hull; ``3bcid`` propagates the
        slices from each end until one survives, and the middle ones as one block;
        ``acid`` is 3BCID on the variables of largest smear impact, as many as it
        learns pay (:func:`cuik.core.kernel_ops._acid_box`). Default: ``3bcid``.
    newton_method : {"gauss-seidel", "krawczyk"}
        The interval Newton operator used on square systems.
    grouped : bool, optional
        One HC4 contractor over all equations (their common DAG: shared
        subexpressions evaluated once) instead of one per equation. Default: for
        systems of at most :data:`SHAVE_MAX_VARIABLES` unknowns, where every
        equation shares variables with the others and the agenda saves little.
    lp : bool, optional
        The X-Taylor linear relaxation (:mod:`cuik.core.xtaylor`: up to 2n LPs a box,
        with safe bounds, in rounds with a propagation while they narrow the box)
        after interval Newton, on the boxes Newton did not certify (square systems).
        True: on every such box; False: never. Default: where it pays
        (:func:`lp_plan`): tried once the search has taken :data:`LP_START_SECONDS`,
        kept while it empties or halves :data:`LP_MIN_YIELD` of the boxes it runs on.
    relax : bool
        Cuik's linear relaxation of a quadratic system
        (:mod:`cuik.core.quadratic_relaxation`): every equation linear in its
        monomials, each square bounded by its secant and tangents, each product by
        McCormick's inequalities on the box, then 2n LPs per box with safe bounds;
        after interval Newton, on the boxes it did not certify. Only where every
        constraint is a polynomial of degree at most 2 (elsewhere off); runs in the
        search's Python stage, as ``lp`` does.
    shave_rounds : int, optional
        Shaving rounds per box, at most, while a round still narrows a box by more
        than :data:`SHAVE_GAIN` of a width (3BCID's fixpoint, cut short). Default:
        :data:`BCID_ROUNDS` for 3BCID and ACID (:data:`BCID_SMALL_ROUNDS` for systems of
        at most :data:`BCID_SMALL_SYSTEM` unknowns), :data:`SHAVE_ROUNDS` for CID.
    propagation_budget : int
        Contractor calls per propagation run, per contractor.
    manifold : bool
        With fewer primary equations than unknowns, a box that the parametric
        Krawczyk test proves to be crossed by the solution manifold is final,
        whatever its width (:mod:`cuik.core.manifold`); epsilon then bounds only
        the boxes it cannot prove. False: every box is held to epsilon.
    report : ReportCost
        With a timeout, what writing the result will cost per box: the loop stops
        that long before the timeout (REPORT_RESERVE_CAP of it at most), so that the report ends
        within it. Default :data:`JSON_REPORT` (every box as JSON numbers);
        ``cuik solve`` sets :data:`TEXT_REPORT` for its text output, whose
        unfinished boxes cost only their count.
    """

    epsilon: float = 1e-8
    bisect: bool = True
    max_boxes: int | None = None
    timeout: float | None = None
    batch: int = BATCH
    shave_slices: int | None = None
    newton_method: str = "gauss-seidel"
    grouped: bool | None = None
    lp: bool | None = None
    relax: bool = False
    shave_rounds: int | None = None
    propagation_budget: int = PROPAGATION_BUDGET
    shave_method: str | None = None
    manifold: bool = True
    report: ReportCost = JSON_REPORT

    def __post_init__(self):
        if not self.epsilon > 0:
            raise ValueError(f"epsilon must be positive, got {self.epsilon}")
        if self.newton_method not in NEWTON:
            raise ValueError(f"newton_method must be one of {', '.join(NEWTON)}, got {self.newton_method!r}")
        if self.shave_method is not None and self.shave_method not in SHAVE_METHODS:
            raise ValueError(f"shave_method must be one of {', '.join(SHAVE_METHODS)}, got {self.shave_method!r}")
        if self.batch < 1:
            raise ValueError(f"batch must be at least 1, got {self.batch}")
        if not isinstance(self.report, ReportCost):
            raise ValueError(f"report must be a ReportCost, got {self.report!r}")


class Solver:
    """Branch-and-prune on a constraint store.

    The solver compiles the store's equations (HC4 tapes, the interval Newton
    operator) on its first solve and keeps them: solving again, or with other
    options through :meth:`with_options`, compiles nothing. A store that gained
    variables, equations or contractors since is compiled again.

    Parameters
    ----------
    store : ConstraintStore
    options : SolverOptions, optional
    **changes
        Options to set on top of ``options`` (``Solver(store, epsilon=1e-6)``).

    Examples
    --------
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", -2, 2)
    >>> store.add_equation(x**2 - 2)
    >>> result = Solver(store, epsilon=1e-10).solve()
    >>> [round(float(c.lo[0]), 9) for c in result.solutions], result.status.value
    ([-1.414213562, 1.414213562], 'solved')
    """

    def __init__(self, store: ConstraintStore, options: SolverOptions | None = None, **changes):
        options = options or SolverOptions()
        self.store = store
        self.options = dataclasses.replace(options, **changes) if changes else options
        self._compiled: dict = {}   # shared by the solvers of with_options

    def with_options(self, **changes) -> "Solver":
        """A solver on the same store with some options changed, sharing the compiled contractors."""
        other = Solver(self.store, dataclasses.replace(self.options, **changes))
        other._compiled = self._compiled
        return other

    # -- compiled contractors ------------------------------------------------------
    def _compile(self, what, build):
        store = self.store
        key = (what, len(store.variables), len(store.equations), len(store.contractors))
        if key not in self._compiled:
            self._compiled[key] = build()
        return self._compiled[key]

    def propagator(self, grouped: bool) -> Propagator:
        """The HC4 contractors of the equations and the store's own, in one propagator."""
        return self._compile(("propagator", grouped), lambda: Propagator.from_store(self.store, grouped=grouped))

    def newton(self) -> Krawczyk | None:
        """The interval Newton operator of the primary equations (square systems of at
        most :data:`NEWTON_MAX_UNKNOWNS` unknowns only)."""
        if not self.store.is_square() or len(self.store.variables) > NEWTON_MAX_UNKNOWNS:
            return None
        method = self.options.newton_method
        return self._compile(("newton", method), lambda: NEWTON[method](
            [e.expr for e in self.store.primary_equations()], self.store.symbols))

    def linearization(self) -> Linearization | None:
        """``F`` and ``J`` of the primary equations where there are more of them than
        unknowns (at most :data:`NEWTON_MAX_UNKNOWNS`), for the X-Taylor LP: such a
        system has no interval Newton, but its polytope (four rows an equation) can
        still prove a box empty, as a linear subsystem with no solution does, which
        propagation and shaving alone may never see (IBEX's ``Prolog``: 283 boxes
        without it, 1 with it). None otherwise (a square system has Newton's tapes;
        an underdetermined one's boxes hold pieces of a manifold, which no LP narrows
        across its whole width).

        Examples
        --------
        >>> from cuik import ConstraintStore
        >>> store = ConstraintStore()
        >>> x, y = store.add_variable("x", 0, 10), store.add_variable("y", 0, 10)
        >>> for e in ("x + y = 1", "x - y = 0", "x + 2*y = 2"): store.add_equation(e)
        >>> lin = Solver(store).linearization()
        >>> lin.m, lin.n
        (3, 2)
        """
        equations = self.store.primary_equations()
        n = len(self.store.variables)
        if not len(equations) > n > 0 or n > NEWTON_MAX_UNKNOWNS:
            return None
        return self._compile(("linearization",), lambda: Linearization([e.expr for e in equations],
                                                                       self.store.symbols))

    def manifold_test(self) -> ParametricKrawczyk | None:
        """The parametric Krawczyk test of the primary equations (fewer than the unknowns only)."""
        return self._compile(("manifold",), lambda: ParametricKrawczyk.from_store(self.store))

    def relaxation(self):
        """The linear relaxation of the constraints (None unless all are quadratic)."""
        from .quadratic_relaxation import QuadraticRelaxation  # sympy: only where it is asked for

        return self._compile(("relaxation",), lambda: QuadraticRelaxation.from_store(self.store))

    def inequalities(self) -> InequalityCheck | None:
        """The proof of the store's inequalities on a box (None without inequalities)."""
        return self._compile(("inequalities",), lambda: InequalityCheck.from_store(self.store))

    # -- solving -------------------------------------------------------------------
    def solve(self, *, initial: tuple[np.ndarray, np.ndarray] | None = None,
              progress: Callable[[dict], None] | None = None) -> SolveResult:
        """Branch-and-prune from the store's domains (or ``initial``).

        Parameters
        ----------
        initial : pair of arrays, optional
            A start box other than the store's domains.
        progress : callable, optional
            Called about once a second with the statistics so far (and ``pending``).

        Returns
        -------
        SolveResult
        """
        with iv.quiet():  # numpy's warnings off once for the run, not at every operation
            return _Run(self, initial, progress).run()


def solve(store: ConstraintStore, *, initial=None, progress=None, **options) -> SolveResult:
    """``Solver(store, SolverOptions(**options)).solve(initial=..., progress=...)``, in one call."""
    return Solver(store, SolverOptions(**options)).solve(initial=initial, progress=progress)


#: a variable's width is at resolution below this many ulps of its values: a box that
#: thin cannot be split in two distinct halves, whatever epsilon asks
RESOLUTION_ULPS = 4


def _resolution(lo, hi, epsilon):
    """The width under which a variable is not split: ``max(ε, RESOLUTION_ULPS·ulp(|x|))``.

    Examples
    --------
    >>> bool(_resolution(np.array([1e8]), np.array([1e8 + 1]), 1e-12)[0] == 4 * np.spacing(1e8 + 1))
    True
    """
    with np.errstate(invalid="ignore", over="ignore"):
        ulp = np.spacing(np.maximum(np.abs(lo), np.abs(hi)))
    return np.maximum(epsilon, RESOLUTION_ULPS * np.nan_to_num(ulp, nan=0.0, posinf=0.0))


class _BoxStack:
    """The boxes waiting to be processed, newest first (depth-first keeps it small)."""

    def __init__(self, lo, hi):
        self.lo, self.hi = [lo], [hi]
        self.count = len(lo)

    def push(self, lo, hi):
        if len(lo):
            self.lo.append(lo)
            self.hi.append(hi)
            self.count += len(lo)

    def pop(self, take: int):
        """Up to ``take`` of the newest boxes."""
        parts_lo, parts_hi, got = [], [], 0
        while self.lo and got < take:
            blo, bhi = self.lo.pop(), self.hi.pop()
            need = take - got
            if len(blo) > need:
                self.lo.append(blo[:-need])
                self.hi.append(bhi[:-need])
                blo, bhi = blo[-need:], bhi[-need:]
            parts_lo.append(blo)
            parts_hi.append(bhi)
            got += len(blo)
        self.count -= got
        return np.concatenate(parts_lo), np.concatenate(parts_hi)

    def boxes(self) -> list:
        return [b for blo, bhi in zip(self.lo, self.hi) for b in zip(blo, bhi)]


def search_plan(options: SolverOptions, n: int, *, newton: bool, gauss_seidel: bool, ratio: float, budget: int):
    """The strategy of a solve, resolved once into the engine's plan (named fields).

    Parameters
    ----------
    options : SolverOptions
    n : int
        The unknowns.
    newton : bool
        Whether interval Newton runs (a square system with its programs).
    gauss_seidel : bool
        Hansen-Sengupta (else Krawczyk).
    ratio : float
        The propagation's re-queue ratio.
    budget : int
        Contractor calls per propagation.

    Returns
    -------
    cuik.core._engine.Plan
        Every choice of the search by name: the shaving (3BCID with
        :data:`BCID_SMALL_SLICES` slices in :data:`BCID_SMALL_ROUNDS` rounds up to
        :data:`BCID_SMALL_SYSTEM` unknowns, :data:`BCID_SLICES` and
        :data:`BCID_ROUNDS` up to :data:`BCID_MAX_VARIABLES`, none above, unless
        ``options`` say), Newton, the bisection rule. ``max_boxes`` and ``stage`` are
        set per call.

    Examples
    --------
    >>> plan = search_plan(SolverOptions(), 3, newton=True, gauss_seidel=True, ratio=0.1, budget=10)
    >>> plan.slices, plan.shave_rounds, plan.shave_method, plan.has_newton
    (10, 2, 1, True)
    """
    method = options.shave_method or "3bcid"
    small = n <= BCID_SMALL_SYSTEM
    slices = options.shave_slices
    if slices is None:
        slices = BCID_SMALL_SLICES if small else BCID_SLICES if n <= BCID_MAX_VARIABLES else 0
    rounds = options.shave_rounds
    if rounds is None:
        rounds = SHAVE_ROUNDS if method == "cid" else BCID_SMALL_ROUNDS if small else BCID_ROUNDS
    return kernel.make_plan(
        budget=int(budget), slices=int(slices), shave_rounds=int(rounds) if slices else 0,
        newton_steps=NEWTON_STEPS, has_newton=bool(newton), gauss_seidel=bool(gauss_seidel),
        bisect=bool(options.bisect), max_boxes=0, shave_method=SHAVE_METHODS.index(method),
        ratio=float(ratio), shave_gain=SHAVE_GAIN, epsilon=float(options.epsilon), max_cond=MAX_CONDITION,
        split=SPLIT, wide=WIDE if slices else WIDE_UNSHAVED, resolution_ulps=float(RESOLUTION_ULPS), stage=False)


#: the X-Taylor LP and a propagation are run again on a box, at most LP_ROUNDS times
#: in all, while a round narrows some width by more than LP_ROUND_GAIN of it
LP_ROUNDS = 4
LP_ROUND_GAIN = 0.2
#: by default (SolverOptions.lp None) the LP is first tried when the search has taken
#: LP_START_SECONDS of CPU time (a search that ends sooner never pays for it) ...
LP_START_SECONDS = 0.5
#: ... but at once on an overdetermined system (no Newton: :meth:`Solver.linearization`),
#: where the polytope is what combines the equations, as a linear subsystem with no
#: solution needs (Prolog: proved infeasible on its first box in 0.13 s, 91 boxes and
#: 1.3 s with the LP first tried at 0.5 s, 283 boxes and 4.2 s without it)
LP_START_SECONDS_OVERDETERMINED = 0.0
#: ... on LP_WINDOW boxes; it stays on, LP_WINDOW boxes at a time, while it empties or
#: narrows by a bisection's worth at least (its widths' product halved) LP_MIN_YIELD of
#: them; else it is off until the search's time has grown LP_BACKOFF times, then tried again
LP_WINDOW = 10
LP_MIN_YIELD = 0.9
LP_BACKOFF = 4.0


@dataclass(frozen=True)
class LPPlan:
    """When the X-Taylor LP runs in a solve (:func:`lp_plan`), by name.

    Attributes
    ----------
    mode : {"off", "every box", "adaptive"}
        Never; on every box Newton did not certify (``SolverOptions(lp=True)``);
        where it pays (the default), by the fields below.
    start_seconds : float
        CPU seconds of the search before the LP is first tried.
    window : int
        Boxes the LP runs on between two verdicts.
    min_yield : float
        It stays on while this fraction of a window's boxes is emptied, or narrowed
        by at least a bisection's worth (the product of the widths halved).
    backoff : float
        Off, it is tried again when the search's CPU time has grown this many times.
    rounds : int
        LP rounds on a box, each followed by a propagation, at most ...
    round_gain : float
        ... while a round narrows some width by more than this fraction.
    """

    mode: str
    start_seconds: float
    window: int
    min_yield: float
    backoff: float
    rounds: int
    round_gain: float


def lp_plan(options: SolverOptions, *, newton: bool, linearized: bool = False) -> LPPlan:
    """The X-Taylor LP's rule for a solve, resolved once (:class:`LPPlan`).

    Off without the equations' ``F`` and ``J`` tapes: interval Newton's (``newton``: a
    square system the engine runs) or an overdetermined system's (``linearized``,
    :meth:`Solver.linearization`); else ``options.lp``: True on every box, False never,
    None (the default) adaptive.

    Examples
    --------
    >>> lp_plan(SolverOptions(), newton=True).mode, lp_plan(SolverOptions(lp=True), newton=False).mode
    ('adaptive', 'off')
    >>> over = lp_plan(SolverOptions(), newton=False, linearized=True)   # an overdetermined system
    >>> over.mode, over.start_seconds
    ('adaptive', 0.0)
    """
    mode = "off" if not (newton or linearized) or options.lp is False else "every box" if options.lp else "adaptive"
    start = LP_START_SECONDS if newton else LP_START_SECONDS_OVERDETERMINED
    return LPPlan(mode, start_seconds=start, window=LP_WINDOW, min_yield=LP_MIN_YIELD,
                  backoff=LP_BACKOFF, rounds=LP_ROUNDS, round_gain=LP_ROUND_GAIN)


class _LPSwitch:
    """The LP's state in one run, following its :class:`LPPlan`: whether it runs now,
    and the verdict on each window of boxes it ran on."""

    def __init__(self, plan: LPPlan):
        self.plan = plan
        self.on = plan.mode == "every box"
        self.next_try = plan.start_seconds
        self.seen = self.paid = 0

    def wants(self, spent: float) -> bool:
        """Whether the LP runs on the next boxes, the search having taken ``spent`` CPU seconds."""
        if self.plan.mode == "adaptive" and not self.on and spent >= self.next_try:
            self.on, self.seen, self.paid = True, 0, 0
        return self.on

    def room(self) -> int:
        """Boxes left in the current window (any number on every box)."""
        return self.plan.window - self.seen if self.plan.mode == "adaptive" else 1 << 62

    def record(self, boxes: int, paid: int, spent: float) -> None:
        """The LP ran on ``boxes`` boxes and paid on ``paid`` of them."""
        if self.plan.mode != "adaptive":
            return
        self.seen += boxes
        self.paid += paid
        if self.seen >= self.plan.window:
            if self.paid < self.plan.min_yield * self.seen:
                self.on, self.next_try = False, max(spent, self.plan.start_seconds) * self.plan.backoff
            self.seen = self.paid = 0

#: staged boxes hold their Jacobian (n² numbers twice): at most this many numbers a stage
STAGE_NUMBERS = 1 << 21


class _Run:
    """One solve: the state of the loop, kept apart from the solver that can run again."""

    def __init__(self, solver: Solver, initial, progress):
        self.t0 = time.perf_counter()
        self.store = store = solver.store
        self.options = opts = solver.options
        n = len(store.variables)
        grouped = opts.grouped if opts.grouped is not None else n <= SHAVE_MAX_VARIABLES
        self.prop = solver.propagator(grouped)
        # a slowly converging fixpoint costs more than a bisection: cap each run
        self.budget = opts.propagation_budget * max(len(self.prop.contractors), 1)
        self.newton = solver.newton()
        self.newton_programs = None if self.newton is None else self.newton.programs()
        self.plan = search_plan(opts, n, newton=self.newton is not None,
                                gauss_seidel=self.newton is not None and self.newton.GAUSS_SEIDEL,
                                ratio=self.prop.ratio, budget=self.budget)
        self.slices = self.plan.slices
        # an overdetermined system has no Newton, but its polytope still prunes
        linearization = self.newton if self.newton is not None else solver.linearization()
        self.lp_plan = lp_plan(opts, newton=self.newton is not None, linearized=linearization is not None)
        self.lp = _LPSwitch(self.lp_plan)
        self.xtaylor = XTaylor(linearization) if self.lp_plan.mode != "off" else None
        self.relax = solver.relaxation() if opts.relax else None
        read = set()
        for c in self.prop.contractors:
            read.update(np.asarray(c.variables).tolist())
        self.constrained = np.array(sorted(read), dtype=int)
        # inequalities: a box where they are proved needs only the other constraints' variables at epsilon
        self.ineq = solver.inequalities()
        self.eq_constrained = np.array(sorted({v for c in self.prop.contractors if not _inequality_only(c)
                                               for v in np.asarray(c.variables).tolist()}), dtype=int)
        # an unknown that no constraint reads is free: its whole range is solution,
        # so it is never bisected and never held to epsilon
        self.free = [j for j in range(n) if j not in read]
        lo0, hi0 = initial if initial is not None else store.initial_box()
        lo0, hi0 = np.asarray(lo0, dtype=float), np.asarray(hi0, dtype=float)
        self.w0 = hi0 - lo0
        self.stack = _BoxStack(lo0[None], hi0[None])
        # fewer equations than unknowns: boxes crossed by the manifold are final (cuik.core.manifold)
        test = solver.manifold_test() if opts.manifold else None
        self.cover = None if test is None else ManifoldCover.for_run(test, store, lo0, hi0, self.ineq)
        self.progress = progress
        self.sol_lo, self.sol_hi, self.sol_cert = [], [], []
        self.stats = {"boxes_processed": 0, "bisections": 0, "empty_boxes": 0, "solution_boxes": 0,
                      "certified_boxes": 0, "seconds": 0.0}

    def run(self) -> SolveResult:
        try:
            stopped = self._branch_and_prune()
        except KeyboardInterrupt:  # one that came between the loop's own handlers: the stack holds the rest
            stopped, self.stats["interrupted"] = Status.INTERRUPTED, True
        except Deadline:  # the command's alarm (cuik.app.deadline): what was found is kept all the same
            stopped = Status.TIME_LIMIT
        try:
            return self._finish(stopped)
        except KeyboardInterrupt:
            # one that came before _finish's own holds (found by the slow SIGINT tests:
            # every box lost): the end again, held, as interrupted
            self.stats["interrupted"] = True
            with sigint_held():
                return self._finish(Status.INTERRUPTED)

    def _limit_reached(self) -> Status | None:
        opts = self.options
        if getattr(self, "alarm_rang", False):   # the command's alarm, held while committing
            return Status.TIME_LIMIT
        if opts.max_boxes is not None and self.stats["boxes_processed"] >= opts.max_boxes:
            return Status.BOX_LIMIT
        # every box found or left is reported, which takes time too (JSON: about 1.5 µs
        # a number; text: a cell of each solution box, the unfinished ones only counted,
        # SolverOptions.report): the loop leaves that time, up to REPORT_RESERVE_CAP of the timeout
        deadline = self._search_deadline()
        if deadline is not None and time.perf_counter() >= deadline:
            return Status.TIME_LIMIT
        return None

    def _search_deadline(self) -> float | None:
        """When the loop must stop (:meth:`_limit_reached`'s time, its reserve for the
        report taken as :data:`REPORT_RESERVE_CAP` of the timeout at most); None without
        a timeout."""
        timeout = self.options.timeout
        if timeout is None:
            return None
        return self.t0 + timeout - self._report_reserve(timeout)

    def _report_reserve(self, timeout: float) -> float:
        """The seconds left at the end for the report of the boxes held now, in the
        format the options say (:attr:`SolverOptions.report`), :data:`REPORT_RESERVE_CAP`
        of the timeout at most: the loop always has the rest, and a longer limit never
        stops it sooner."""
        cost = self.options.report.seconds(len(self.w0), solutions=len(self.sol_lo), unfinished=self.stack.count)
        return min(REPORT_RESERVE_CAP * timeout, cost)

    def _branch_and_prune(self) -> Status | None:
        """The loop, compiled: :func:`cuik.core.kernel.search` on the stack, in calls of
        about :data:`SEARCH_CALL_SECONDS` each, the limits and progress checked between.

        The contractors that live in Python (the LP relaxations, a store's own
        contractors, the manifold test, the inequalities' proof) plug in at batch
        granularity: the engine stages the boxes it contracted, :meth:`_stage` runs
        them, and :func:`cuik.core.kernel.branch` places the boxes, as the search would.
        Returns why the loop stopped early, or None when every box was processed.
        """
        opts, stats, newton, plan = self.options, self.stats, self.newton, self.plan
        n = len(self.w0)
        fp, self.python_contractors = kernel.search_program(self.prop.contractors, n)
        programs = self.newton_programs or (kernel.Program([], n, []),) * 2
        staging = bool(self.python_contractors or self.relax is not None
                       or self.ineq is not None or self.cover is not None)
        self.c0 = time.process_time()   # the LP's rule counts the search's CPU time
        stage_cap = max(1, min(opts.batch, STAGE_NUMBERS // max(2 * n * n if newton is not None else n, 1)))
        lo, hi = self.stack.pop(self.stack.count)
        count, chunk, last_report = len(lo), SEARCH_FIRST_CALL, self.t0
        acid = np.array([len(self.constrained), 0.0, 0.0, 0.0])  # ACID learns from shaving every column
        none = np.zeros(0, dtype=np.int64)
        rows, cols = (newton.rows, newton.cols) if newton is not None else (none, none)
        self.stack = _BoxStack(lo, hi)
        while count:
            stopped = self._limit_reached()
            if stopped is not None:
                return stopped
            left = None if opts.max_boxes is None else opts.max_boxes - stats["boxes_processed"]
            plan.max_boxes = chunk if left is None else max(1, min(chunk, left))
            # the engine hands its boxes to Python only where a contractor there wants them
            plan.stage = staging or (self.xtaylor is not None and self.lp.wants(time.process_time() - self.c0))
            t = time.perf_counter()
            try:
                lo, hi, count, slo, shi, scert, nsol, s, staged = kernel.search(
                    fp, programs, rows, cols, self.constrained, self.free, self.w0,
                    plan, lo, hi, count, acid, stage_cap=stage_cap)
                bisections, found = int(s[1]), None
                if plan.stage and len(staged[0]):
                    staged, empty, crossed, settled, found = self._stage(staged)
                    stats["empty_boxes"] += int(empty.sum())
                    # a box proved crossed by the manifold is final, and kept by the cover
                    count, blo, bhi, bcert, more = kernel.branch(
                        plan, staged, empty | crossed, np.zeros_like(empty), settled, self.constrained,
                        self.eq_constrained, self.free, self.w0, lo, hi, count)
                    bisections += more
                else:
                    blo = bhi = bcert = ()
                with self._committing():   # the lists, the cover and the stack change together
                    self.sol_lo.extend(slo[:nsol])
                    self.sol_lo.extend(blo)
                    self.sol_hi.extend(shi[:nsol])
                    self.sol_hi.extend(bhi)
                    self.sol_cert.extend(scert[:nsol].tolist())
                    self.sol_cert.extend(np.asarray(bcert, dtype=bool).tolist())
                    if found:
                        self.cover.add(found)
                    self.stack = _BoxStack(lo[:count], hi[:count])
            except (KeyboardInterrupt, Deadline, SystemError) as exc:
                # a SIGINT that arrives while compiled code runs can surface as a
                # SystemError ("returned a result with an exception set") around it
                if isinstance(exc, Deadline) or isinstance(getattr(exc, "__cause__", None), Deadline):
                    return Status.TIME_LIMIT   # the call does not change its input stack
                if not isinstance(exc, KeyboardInterrupt) and not caused_by_interrupt(exc):
                    raise
                # the call does not change its input stack: what it did not return is redone
                stats["interrupted"] = True
                return Status.INTERRUPTED
            stats["boxes_processed"] += int(s[0])
            stats["bisections"] += bisections
            stats["empty_boxes"] += int(s[2])
            self.prop.steps += int(s[3])
            now = time.perf_counter()
            # calls short enough for the limits and Ctrl-C, long enough that the call costs nothing
            if s[0] >= plan.max_boxes:
                chunk = int(min(max(chunk * SEARCH_CALL_SECONDS / max(now - t, 1e-6), 1), 4 * chunk, 1 << 20))
            if self.progress is not None and now - last_report >= 1.0:
                last_report = now
                self.progress({**stats, "pending": count, "solution_boxes": len(self.sol_lo),
                               "seconds": now - self.t0})
        return None

    @contextlib.contextmanager
    def _committing(self):
        """Hold Ctrl-C and the command's alarm while the run's state changes, so that it
        changes whole; what came meanwhile ends the loop at its next check."""
        with sigint_held() as interrupt, alarm_held() as alarm:
            yield
        if interrupt.interrupted:
            raise KeyboardInterrupt
        if alarm.expired:
            self.alarm_rang = True

    def _stage(self, staged):
        """The contractors and tests that live in Python, on the boxes the engine staged.

        A store's own contractors (with the propagation's fixpoint over every
        contractor), then the LP relaxations on the boxes Newton did not certify and
        that are not at epsilon (each followed by a propagation), then the manifold
        test (a box proved crossed by the manifold is final) and the inequalities'
        proof (a box where they hold needs only the equations' variables at epsilon).

        Returns
        -------
        staged, empty, crossed, settled, found
            The staged boxes contracted, which are empty, which are proved crossed by
            the manifold, which settled, and the manifold boxes found (for the cover).
        """
        lo, hi, cert, jac, jl, jh = staged
        lo, hi = lo.copy(), hi.copy()
        eps, budget, prop = self.options.epsilon, self.budget, self.prop
        if self.python_contractors:
            lo, hi = prop.run(lo, hi, agenda=self.python_contractors, max_steps=budget)
        if self.xtaylor is not None:
            self._xtaylor_stage(lo, hi, cert)
        if self.relax is not None:
            todo = np.nonzero(~cert & ~np.any(lo > hi, axis=1) & ~np.all(hi - lo <= eps, axis=1))[0]
            if len(todo):
                lo[todo], hi[todo] = self.relax.contract(lo[todo], hi[todo], deadline=self._search_deadline())
                lo[todo], hi[todo] = prop.run(lo[todo], hi[todo], max_steps=budget)
        empty = np.any(lo > hi, axis=1) | np.any(np.isnan(lo) | np.isnan(hi), axis=1)
        crossed = np.zeros(len(lo), dtype=bool)
        settled = np.zeros(len(lo), dtype=bool)
        found = None
        alive = np.nonzero(~empty)[0]
        if self.cover is not None and len(alive):
            crossed[alive], found = self.cover.certify(lo[alive], hi[alive], deadline=self._search_deadline())
        if self.ineq is not None and len(alive):
            settled[alive] = self.ineq.settled(lo[alive], hi[alive], eps)
        return (lo, hi, cert & ~empty, jac, jl, jh), empty, crossed, settled, found

    def _xtaylor_stage(self, lo, hi, cert):
        """The X-Taylor LP on the staged boxes Newton did not certify and that are not at
        epsilon (in place), while its rule wants it (:class:`LPPlan`): in rounds, each
        followed by a propagation, while a round narrows the box; each window's boxes
        are counted for the rule's verdict (emptied, or narrowed by a bisection's worth)."""
        eps, budget, prop, rule, stats = self.options.epsilon, self.budget, self.prop, self.lp_plan, self.stats
        todo = np.nonzero(~cert & ~np.any(lo > hi, axis=1) & ~np.all(hi - lo <= eps, axis=1))[0]
        while len(todo) and self.lp.wants(time.process_time() - self.c0):
            take, todo = todo[:self.lp.room()], todo[self.lp.room():]
            first = hi[take] - lo[take]
            active = take
            for _ in range(rule.rounds):
                before = hi[active] - lo[active]
                lo[active], hi[active] = self.xtaylor.contract(lo[active], hi[active],
                                                               deadline=self._search_deadline())
                lo[active], hi[active] = prop.run(lo[active], hi[active], max_steps=budget)
                after = hi[active] - lo[active]
                active = active[~np.any(after < 0, axis=1) & ~np.all(after <= eps, axis=1)
                                & np.any(after < (1 - rule.round_gain) * before, axis=1)]
                if not len(active):
                    break
            last = hi[take] - lo[take]
            emptied = np.any(last < 0, axis=1)
            with np.errstate(all="ignore"):   # log2 of the widths' ratio, summed: bits gained
                bits = np.where(first > 0, np.log2(first / np.maximum(last, 1e-300)), 0.0)
            paid = emptied | (np.sum(np.where(np.isfinite(bits), bits, 0.0), axis=1) >= 1.0)
            stats["lp_boxes"] = stats.get("lp_boxes", 0) + len(take)
            stats["lp_emptied"] = stats.get("lp_emptied", 0) + int(emptied.sum())
            self.lp.record(len(take), int(paid.sum()), time.process_time() - self.c0)

    def _periodic(self):
        """``(column, lo, hi)`` of every variable whose domain is one whole turn."""
        return [(j, v.lo, v.hi) for j, v in enumerate(self.store.variables)
                if v.periodic and abs((v.hi - v.lo) - 2 * np.pi) <= 1e-12 * (1 + abs(v.hi))]

    def _finish_deadline(self) -> float | None:
        """When the polish and the certification of clusters stop being tried:
        a timeout bounds the whole solve, these included, up to a small grace."""
        timeout = self.options.timeout
        if timeout is None:
            return None
        return self.t0 + timeout + max(FINISH_GRACE, FINISH_GRACE_RATIO * timeout)

    def _polished(self, groups, deadline):
        """The solution boxes with the members of small uncertified clusters polished
        (:mod:`cuik.core.polish`), and their groups: a polished box only shrinks, so
        it never meets a box of another group; only the polished ones are regrouped."""
        sol_lo, sol_hi, sol_cert = self.sol_lo, self.sol_hi, self.sol_cert
        todo = [i for g in groups if len(g) <= POLISH_CLUSTER for i in g if not sol_cert[i]]
        if not todo:
            return sol_lo, sol_hi, sol_cert, groups
        lo, hi, alive = polish(self.prop, np.array([sol_lo[i] for i in todo]), np.array([sol_hi[i] for i in todo]),
                               slices=max(self.slices, 1) * POLISH_SLICES_FACTOR,
                               max_steps=POLISH_BUDGET_FACTOR * self.budget, deadline=deadline)
        self.stats["empty_boxes"] += int((~alive).sum())
        tried = set(todo)
        keep = [i for i in range(len(sol_lo)) if i not in tried]
        new_index = {old: k for k, old in enumerate(keep)}
        new_lo = [sol_lo[i] for i in keep] + [lo[k] for k in range(len(todo)) if alive[k]]
        new_hi = [sol_hi[i] for i in keep] + [hi[k] for k in range(len(todo)) if alive[k]]
        new_cert = [sol_cert[i] for i in keep] + [False] * int(alive.sum())
        kept_groups = [[new_index[i] for i in g] for g in groups if all(i in new_index for i in g)]
        partial = [[new_index[i] for i in g if i in new_index] for g in groups
                   if not all(i in new_index for i in g) and any(i in new_index for i in g)]
        # the polished boxes, with the certified members of their small groups
        redo = sorted({i for g in partial for i in g}) + list(range(len(keep), len(new_lo)))
        sub = group_boxes([new_lo[i] for i in redo], [new_hi[i] for i in redo], self._periodic())
        return new_lo, new_hi, new_cert, kept_groups + [[redo[k] for k in g] for g in sub]

    def _finish(self, stopped: Status | None) -> SolveResult:
        """Group, polish, cluster and certify the solution boxes; the result.

        Ctrl-C here skips what is left (the polish, the certification): every box
        found is kept, grouped in clusters, and the run ends as interrupted. The
        timeout bounds this stage too (:meth:`_finish_deadline`): the polish and the
        certification are skipped past it, and boxes that there was no time to group
        are reported each as a cluster of its own (``stats["grouped"]`` False), the
        run ending as stopped by the timeout. The command's alarm is held meanwhile
        (:class:`~cuik.core.sigint.alarm_held`): it would only throw away boxes found.
        """
        with alarm_held():   # a ring that comes now is taken: every stage here is bounded by the deadline
            return self._assemble(stopped)

    def _assemble(self, stopped: Status | None) -> SolveResult:
        """:meth:`_finish`'s work, the alarm held."""
        stats = self.stats
        deadline = self._finish_deadline()
        periodic = self._periodic()
        sol_lo, sol_hi, sol_cert = self.sol_lo, self.sol_hi, self.sol_cert
        newton = self.newton
        # what cannot be skipped runs with Ctrl-C held (cuik.core.sigint): the groups
        # (a second or so for 10^5 boxes; cut short by the deadline), and the clusters
        # made again without new certification when a Ctrl-C cut the first making short
        with sigint_held() as held:
            groups = group_boxes(sol_lo, sol_hi, periodic, deadline=deadline)
            if groups is None:  # no time left to group: every box said as it is
                groups, stats["grouped"] = ungrouped(len(sol_lo)), False
                stopped = stopped or Status.TIME_LIMIT
        if held.interrupted:
            stopped, stats["interrupted"] = Status.INTERRUPTED, True
        try:
            if sol_lo and self.options.bisect and not held.interrupted and stopped is not Status.INTERRUPTED \
                    and stats.get("grouped", True) and \
                    (deadline is None or time.perf_counter() < deadline):
                sol_lo, sol_hi, sol_cert, groups = self._polished(groups, deadline)
            clusters = make_clusters(sol_lo, sol_hi, sol_cert, newton, periodic, groups=groups,
                                     deadline=-np.inf if stopped is Status.INTERRUPTED else deadline,
                                     inequalities=self.ineq)
        except KeyboardInterrupt:
            stopped, stats["interrupted"] = Status.INTERRUPTED, True
            # no new certification: the boxes certified one by one keep their flag
            with sigint_held():
                clusters = make_clusters(sol_lo, sol_hi, sol_cert, newton, periodic, groups=groups,
                                         deadline=-np.inf, inequalities=self.ineq)
        with sigint_held() as held:   # the result is put together whole (cuik.core.sigint)
            extra = {}
            if self.cover is not None:  # -- manifold hook: the certified boxes join the clusters
                clusters, extra = self.cover.finish(sol_lo, sol_hi, periodic, stats, deadline=deadline)
                if stats.get("grouped", True) is False:
                    stopped = stopped or Status.TIME_LIMIT
            unfinished = self.stack.boxes() if stopped is not None else []
            stats["solution_boxes"] = len(sol_lo)
            stats["certified_boxes"] = int(np.sum(sol_cert)) if sol_cert else 0
        if held.interrupted:
            stopped, stats["interrupted"] = Status.INTERRUPTED, True
            with sigint_held():
                unfinished = self.stack.boxes()
        stats["seconds"] = round(time.perf_counter() - self.t0, 6)
        cut = stats.get("grouped", True) is False
        if stopped is not None and (unfinished or cut or stopped is Status.INTERRUPTED):
            status = stopped
        elif clusters:
            status = Status.SOLVED
        else:
            status = Status.INFEASIBLE
        return SolveResult(status, self.store.names, clusters, unfinished, stats,
                           self.options.bisect, self.options.epsilon, **extra)


def _inequality_only(contractor) -> bool:
    """True for an HC4 contractor whose every root is an inequality (its target is not [0, 0])."""
    targets = getattr(contractor, "targets", None)
    return bool(targets) and all(t != (0.0, 0.0) for t in targets)


# -- hooks for drivers that split one solve into pieces (cuik.core.distributed) ----

@dataclass
class Partial:
    """Branch-and-prune on some boxes, stopped before the polish and the clusters.

    Attributes
    ----------
    sol_lo, sol_hi : ndarray, shape (S, n)
        The solution boxes found, raw (not polished, not grouped).
    sol_cert : ndarray of bool, shape (S,)
        Which of them interval Newton certified one by one.
    pending_lo, pending_hi : ndarray, shape (P, n)
        The boxes not processed when a limit stopped the run (none otherwise).
    stats : dict
        ``boxes_processed``, ``bisections``, ``empty_boxes`` (and ``interrupted``).
    stopped : Status or None
        Why the run stopped early, or None when every box was processed.
    manifold : list
        With fewer equations than unknowns, the boxes proved crossed by the
        solution manifold (:class:`~cuik.core.manifold.ManifoldBox`), final too.
    """

    sol_lo: np.ndarray
    sol_hi: np.ndarray
    sol_cert: np.ndarray
    pending_lo: np.ndarray
    pending_hi: np.ndarray
    stats: dict
    stopped: Status | None
    manifold: list = dataclasses.field(default_factory=list)


def _boxes(lo, hi, n):
    """Two float arrays of shape ``(B, n)``."""
    return np.asarray(lo, dtype=float).reshape(-1, n), np.asarray(hi, dtype=float).reshape(-1, n)


def branch(solver: Solver, boxes, *, initial=None, progress=None) -> Partial:
    """Branch-and-prune on ``boxes`` (a pair of ``(B, n)`` arrays), without the end.

    The same loop as :meth:`Solver.solve`, its options and limits included, started
    on several boxes at once; ``initial`` (default: the store's domains) is the box
    of the whole solve, the one bisection measures widths against. The solution
    boxes come back raw, for :func:`finish` to polish and cluster with those of the
    other pieces.

    Examples
    --------
    >>> store = ConstraintStore()
    >>> x = store.add_variable("x", -2, 2)
    >>> store.add_equation(x**2 - 2)
    >>> left = branch(Solver(store), (np.array([[-2.0]]), np.array([[0.0]])))
    >>> len(left.sol_lo), float(left.sol_lo[0, 0]) < 0, left.stopped
    (1, True, None)
    """
    with iv.quiet():
        run = _Run(solver, initial, progress)
        run.stack = _BoxStack(*_boxes(*boxes, len(solver.store.variables)))
        stopped = run._branch_and_prune()
    n = len(solver.store.variables)
    pending = run.stack.boxes() if stopped is not None else []
    return Partial(*_boxes(run.sol_lo, run.sol_hi, n), np.array(run.sol_cert, dtype=bool),
                   *_boxes([b[0] for b in pending], [b[1] for b in pending], n),
                   {k: v for k, v in run.stats.items() if k not in ("solution_boxes", "certified_boxes", "seconds")},
                   stopped, list(getattr(getattr(run, "cover", None), "boxes", [])))


def finish(solver: Solver, sol_lo, sol_hi, sol_cert, *, pending=None, stopped: Status | None = None,
           stats: dict | None = None, initial=None, t0: float | None = None, manifold=()) -> SolveResult:
    """The end of :meth:`Solver.solve` on solution boxes found elsewhere: polish, clusters, certification.

    Parameters
    ----------
    solver : Solver
        Its options say what the serial run would do (the timeout bounds the polish
        and the certification, counted from ``t0``).
    sol_lo, sol_hi, sol_cert
        The raw solution boxes of every piece (:attr:`Partial.sol_lo` and friends, joined).
    pending : pair of arrays, optional
        The boxes left unprocessed, reported as unfinished when ``stopped`` is set.
    stopped : Status, optional
        Why the run stopped early.
    stats : dict, optional
        Counters of the run (``boxes_processed``, ...), kept in the result's stats.
    initial : pair of arrays, optional
        The box of the whole solve (default: the store's domains).
    t0 : float, optional
        When the run started (``time.perf_counter()``); default: now.
    manifold : list, optional
        The manifold boxes of every piece (:attr:`Partial.manifold`, joined).
    """
    n = len(solver.store.variables)
    with iv.quiet():
        run = _Run(solver, initial, None)
        if t0 is not None:
            run.t0 = t0
        lo, hi = _boxes(sol_lo, sol_hi, n)
        run.sol_lo, run.sol_hi = list(lo), list(hi)
        run.sol_cert = [bool(c) for c in np.asarray(sol_cert, dtype=bool).reshape(-1)]
        run.stack = _BoxStack(*(_boxes(*pending, n) if pending is not None else _boxes([], [], n)))
        run.stats.update(stats or {})
        if manifold and getattr(run, "cover", None) is not None:
            run.cover.add(list(manifold))
        return run._finish(stopped)
