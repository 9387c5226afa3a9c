"""Branch-and-prune on a Dask cluster: boxes handed out as tasks, the unfinished ones handed back.

The driver (the process that calls :meth:`DistributedSolver.solve`) bisects the
initial box breadth-first until there are enough pieces to keep every worker busy
(it compiles the store meanwhile, in a thread: it needs it only at the end). Each
task then runs the serial loop (:func:`cuik.core.solver.branch`) on a few boxes of
the pool with a budget (seconds or boxes) and returns its raw solution boxes and
the boxes it did not finish;
those go back into the pool, so a region much harder than the others is split
again and shared out while it is worked on (balance by re-splitting, not by a
static partition). The store travels with every task as a few kilobytes of pickle;
each worker thread compiles it once (keyed by its hash) and keeps it.

At the end the driver polishes, clusters and certifies the union of the solution
boxes exactly as the serial run does (:func:`cuik.core.solver.finish`). A timeout,
a box budget and Ctrl-C keep their meaning: the tasks still running are cancelled
and their boxes reported unfinished with the pool. A task whose worker died is
submitted again with the same boxes: nothing is lost. The user's guide is
``docs/distributed.md``.

Dask is imported inside functions only: the serial path never loads it. It is an
optional dependency, ``pip install 'cuik[distributed]'``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import pickle
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .bisection import bisect
from .errors import CuikError, CuikInputError
from .result import SolveResult, Status
from .solver import FINISH_GRACE, FINISH_GRACE_RATIO, REPORT_RESERVE_CAP, Solver, SolverOptions, branch, finish
from .store import ConstraintStore

#: how to get the optional dependency, in the message when it is missing
INSTALL_HINT = "pip install 'cuik[distributed]'"
#: a task that keeps losing its worker is given up after this many submissions
MAX_ATTEMPTS = 4
#: with a timeout, the driver stops taking the tasks' boxes in this long before it (the
#: polish, the clusters and closing a local cluster come after, within the command's
#: limit), plus the report's time for the boxes it holds (``SolverOptions.report``, as
#: the serial run reserves it), and the tasks end COLLECT_GRACE before that, to hand
#: their boxes back in time
FINISH_RESERVE = 0.5
COLLECT_GRACE = 0.5
#: while the pool has fewer boxes than there are workers, a task's time budget is
#: cut to this share of ``task_seconds`` (not below MIN_TASK_SECONDS), so that the
#: boxes of the busy tasks come back sooner to be shared
STARVED = 0.25
MIN_TASK_SECONDS = 0.05
#: seconds to reach a scheduler given by its address, at most
CONNECT_TIMEOUT = 10.0
#: compiled solvers kept per worker thread (one per store seen recently)
CACHE_SIZE = 8


def require_distributed():
    """The ``distributed`` module, or a one-line :class:`CuikInputError` saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise CuikInputError(f"running on workers needs dask's distributed scheduler: {INSTALL_HINT}") from None
    return distributed


def check_address(address: str) -> str:
    """A scheduler's address as Dask reads it (``tcp://host:port``, ``host:port``, ``tls://…``),
    or a one-line :class:`CuikInputError` saying what is wrong with it.

    Examples
    --------
    >>> check_address("tcp://10.0.0.5:8786")  # doctest: +SKIP
    'tcp://10.0.0.5:8786'
    """
    require_distributed()
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address, parse_host_port

    text = address.strip()
    try:
        scheme, location = parse_address(text)
        if scheme not in registry.backends:
            raise ValueError(f"unknown scheme {scheme!r} (known: {', '.join(sorted(registry.backends))})")
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise CuikInputError(f"not a scheduler address, {text!r}: {exc} (expected tcp://host:8786)") from None
    return text


@dataclass(frozen=True)
class DistributedOptions:
    """How the work is split among the workers.

    Attributes
    ----------
    pieces_per_worker : float
        The driver bisects the initial box breadth-first until it has this many
        boxes per worker, rounded up (below ``1/workers``, the initial box itself
        is the first task).
    max_pieces : int
        ... but not more than this many: on many workers the tasks' re-splitting
        fans the work out faster than the driver alone would.
    task_seconds : float, optional
        A task stops after this long and hands back the boxes it did not finish.
    task_boxes : int, optional
        A task stops after processing this many boxes (with ``task_seconds``,
        whichever comes first; one of the two must be set).
    reserve : float
        The share of the pool kept back when tasks are handed out, for the
        workers that finish first (0: every box goes out at once).
    """

    pieces_per_worker: float = 4
    max_pieces: int = 64
    task_seconds: float | None = 1.0
    task_boxes: int | None = None
    reserve: float = 0.5

    def __post_init__(self):
        if self.max_pieces < 1:
            raise ValueError(f"max_pieces must be at least 1, got {self.max_pieces}")
        if not self.pieces_per_worker > 0:
            raise ValueError(f"pieces_per_worker must be positive, got {self.pieces_per_worker}")
        if self.task_seconds is None and self.task_boxes is None:
            raise ValueError("a task needs a budget: task_seconds or task_boxes")
        if self.task_seconds is not None and not self.task_seconds > 0:
            raise ValueError(f"task_seconds must be positive, got {self.task_seconds}")
        if self.task_boxes is not None and self.task_boxes < 1:
            raise ValueError(f"task_boxes must be at least 1, got {self.task_boxes}")
        if not 0 <= self.reserve < 1:
            raise ValueError(f"reserve must be in [0, 1), got {self.reserve}")


# -- the worker's side ----------------------------------------------------------

_local = threading.local()


def _cached_solver(key: str, blob: bytes, options: SolverOptions) -> tuple[Solver, bool]:
    """The compiled solver of the store pickled in ``blob``, built once per worker thread
    (and compiled for ``options``: the contractors they ask for).

    Returns the solver and whether it was built by this call.
    """
    cache = getattr(_local, "solvers", None)
    if cache is None:
        cache = _local.solvers = {}
    if key in cache:
        cache[key] = cache.pop(key)  # most recently used last
        return cache[key], False
    while len(cache) >= CACHE_SIZE:
        cache.pop(next(iter(cache)))
    solver = Solver(pickle.loads(blob), options)
    # compile now (tapes, Newton, the kernel on its first call): a task's budget is for boxes
    lo, hi = solver.store.initial_box()
    branch(solver.with_options(max_boxes=1, timeout=None), (lo[None], hi[None]), initial=(lo, hi))
    cache[key] = solver
    return solver, True


def warm_up(key: str, blob: bytes, options: SolverOptions) -> bool:
    """A task of its own: compile the store on this worker before its boxes come; True if it did."""
    return _cached_solver(key, blob, options)[1]


def run_task(key: str, blob: bytes, options: SolverOptions, lo, hi, initial) -> dict:
    """One task: the serial branch-and-prune on the boxes ``lo``, ``hi`` within the
    budget of ``options`` (its ``max_boxes`` and ``timeout``).

    Returns the raw solution boxes with their certification flags, the boxes not
    processed, the counters, and when and where it ran.
    """
    start = time.time()
    t, cpu = time.perf_counter(), time.thread_time()
    solver, compiled = _cached_solver(key, blob, options)
    part = branch(solver.with_options(**_fields(options)), (lo, hi), initial=initial)
    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        worker = None
    return {"sol_lo": part.sol_lo, "sol_hi": part.sol_hi, "sol_cert": part.sol_cert,
            "pending_lo": part.pending_lo, "pending_hi": part.pending_hi, "stats": part.stats,
            "manifold": part.manifold,
            "stopped": None if part.stopped is None else part.stopped.value,
            "worker": worker, "start": start, "seconds": time.perf_counter() - t, "cpu": time.thread_time() - cpu,
            "compiled": compiled}


def _fields(options: SolverOptions, **changes) -> dict:
    return {**{f.name: getattr(options, f.name) for f in dataclasses.fields(options)}, **changes}


# -- the driver's side ----------------------------------------------------------

@dataclass
class _Task:
    """A task in flight: its boxes (given back if it is lost) and its budget."""

    id: int
    lo: np.ndarray
    hi: np.ndarray
    max_boxes: int | None
    parents: list[int]
    submitted: float
    attempts: int = 1


class _Pool:
    """The boxes waiting for a task, in chunks, oldest (widest) first; each chunk
    remembers the task that handed it back (for the task log)."""

    def __init__(self, n: int):
        self.n = n
        self.chunks: deque = deque()
        self.count = 0

    def put(self, lo, hi, origin: int | None) -> None:
        if len(lo):
            self.chunks.append((np.asarray(lo, dtype=float).reshape(-1, self.n),
                                np.asarray(hi, dtype=float).reshape(-1, self.n), origin))
            self.count += len(lo)

    def take(self, k: int):
        """Up to ``k`` boxes, and the tasks they came from."""
        los, his, origins, got = [], [], set(), 0
        while self.chunks and got < k:
            lo, hi, origin = self.chunks.popleft()
            if len(lo) > k - got:
                self.chunks.appendleft((lo[k - got:], hi[k - got:], origin))
                lo, hi = lo[:k - got], hi[:k - got]
            los.append(lo)
            his.append(hi)
            got += len(lo)
            if origin is not None:
                origins.add(origin)
        self.count -= got
        return np.concatenate(los), np.concatenate(his), sorted(origins)

    def boxes(self):
        for lo, hi, _ in self.chunks:
            yield lo, hi


class DistributedSolver:
    """:class:`~cuik.core.solver.Solver` on a Dask cluster: the same results, on more cores.

    Parameters
    ----------
    store : ConstraintStore
    options : SolverOptions, optional
        As for :class:`~cuik.core.solver.Solver`; ``max_boxes`` and ``timeout``
        bound the whole distributed solve.
    client : distributed.Client, optional
        An open client to run the tasks on (left open).
    workers : int, optional
        Without ``client``: start a local cluster of this many worker processes
        (one thread each) for every solve, and close it after.
    scheduler : str, optional
        Without ``client``: the address of a running scheduler (``tcp://host:8786``)
        to connect to for every solve.
    distributed : DistributedOptions, optional
        How the work is split.
    on_task : callable, optional
        Called in the driver with each :attr:`task_log` entry as its task ends
        (to watch a long solve).
    **changes
        Options set on top of ``options``.

    Attributes
    ----------
    task_log : list of dict
        After a solve, one entry per task: ``id``, ``after`` (the tasks whose
        unfinished boxes it was given), ``worker``, ``submitted``, ``received``
        (driver clock, seconds from the solve's start), ``start`` (worker clock,
        likewise), ``seconds`` (its run on the worker), ``cpu`` (the processor time
        of that run: below ``seconds`` when the worker shares its core), ``boxes_in``,
        ``boxes_processed``, ``boxes_out``, ``solution_boxes``, ``compiled`` (it
        compiled the store), ``lost`` (its worker died; its boxes went back).
    timeline : dict
        After a solve: ``split`` (seconds the driver spent bisecting),
        ``connect`` (starting or reaching the cluster), ``tasks`` (from the first
        submission to the last result), ``finish`` (polish and clusters), ``total``;
        and ``split_boxes``, the pieces the split made.

    Examples
    --------
    ``DistributedSolver(store, workers=2).solve()`` starts two worker processes,
    solves, and stops them; with an open ``client`` the cluster is reused::

        from distributed import Client, LocalCluster
        with LocalCluster(n_workers=4, threads_per_worker=1) as cluster, Client(cluster) as client:
            result = DistributedSolver(store, client=client).solve()
    """

    def __init__(self, store: ConstraintStore, options: SolverOptions | None = None, *, client=None,
                 workers: int | None = None, scheduler: str | None = None,
                 distributed: DistributedOptions | None = None,
                 on_task: Callable[[dict], None] | None = None, **changes):
        if sum(x is not None for x in (client, workers, scheduler)) != 1:
            raise ValueError("give one of client, workers, scheduler")
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        if scheduler is not None:
            scheduler = check_address(scheduler)
        self.solver = Solver(store, options, **changes)
        self.store = store
        self.client = client
        self.workers = workers
        self.scheduler = scheduler
        self.split = distributed or DistributedOptions()
        self.on_task = on_task
        self.task_log: list[dict] = []
        self.timeline: dict = {}

    @property
    def options(self) -> SolverOptions:
        return self.solver.options

    def with_options(self, **changes) -> "DistributedSolver":
        """The same cluster and split, some solver options changed (compiled contractors shared)."""
        other = DistributedSolver.__new__(DistributedSolver)
        other.__dict__.update(self.__dict__)
        other.solver = self.solver.with_options(**changes)
        other.task_log, other.timeline = [], {}
        return other

    def solve(self, *, initial: tuple[np.ndarray, np.ndarray] | None = None,
              progress: Callable[[dict], None] | None = None) -> SolveResult:
        """Branch-and-prune from the store's domains (or ``initial``) on the cluster.

        The result is that of :meth:`Solver.solve <cuik.core.solver.Solver.solve>`,
        its ``stats`` with ``workers``, ``tasks`` (tasks run), ``resubmitted`` (tasks
        submitted again after their worker died) and ``task_seconds`` (their time on
        the workers, summed).
        """
        require_distributed()
        return _Drive(self, initial, progress).run()


class _Drive:
    """One distributed solve: the driver's state.

    Boxes are in exactly one of three places: the pool, a running task (its input,
    kept until its result is in), or the solution boxes; a box that an interrupt
    catches between two places may be in two, never in none.
    """

    def __init__(self, owner: DistributedSolver, initial, progress):
        self.t0 = time.perf_counter()
        self.t0_wall = time.time()
        self.owner = owner
        self.solver = owner.solver
        self.opts = opts = owner.solver.options
        self.split = owner.split
        self.progress = progress
        store = owner.store
        self.n = len(store.variables)
        lo0, hi0 = initial if initial is not None else store.initial_box()
        self.initial = (np.asarray(lo0, dtype=float), np.asarray(hi0, dtype=float))
        self.deadline = None if opts.timeout is None else self.t0 + opts.timeout
        self.pool = _Pool(self.n)
        self.pool.put(self.initial[0][None], self.initial[1][None], None)
        self.sol_lo, self.sol_hi, self.sol_cert = [], [], []
        self.manifold: list = []       # boxes proved crossed by a solution manifold (m < n)
        self.stats = {"boxes_processed": 0, "bisections": 0, "empty_boxes": 0}
        self.running: dict = {}        # future -> _Task
        self.allocated = 0             # the box budget of the running tasks
        self.next_id = 0
        self.tasks = 0                 # tasks whose result came in
        self.resubmitted = 0           # tasks given out again after their worker died
        self.task_seconds = 0.0
        self.log: list[dict] = []
        self.timeline = {"split": 0.0, "split_boxes": 0, "connect": 0.0, "tasks": 0.0, "finish": 0.0}
        self.last_report = self.t0
        self.client = None
        self.workers_seen = 0
        self.wake = threading.Event()  # set by every task that ends
        self.to_close: list = []       # the client and cluster this solve opened

    # -- budget --------------------------------------------------------------------
    def _now(self) -> float:
        return time.perf_counter() - self.t0

    def _left_boxes(self) -> float:
        if self.opts.max_boxes is None:
            return math.inf
        return self.opts.max_boxes - self.stats["boxes_processed"] - self.allocated

    def _time_left(self) -> float:
        return math.inf if self.opts.timeout is None else self.opts.timeout - self._now()

    def _tasks_left(self) -> float:
        """Time left for the tasks: they end :data:`COLLECT_GRACE` before the driver
        stops taking their boxes in, :data:`FINISH_RESERVE` and the report's reserve
        (:meth:`_report_reserve`) before the solve's deadline."""
        return self._time_left() - COLLECT_GRACE - FINISH_RESERVE - self._report_reserve()

    def _report_reserve(self) -> float:
        """The report's time for the boxes held now (``SolverOptions.report``: the
        solution boxes, the pool's and those out in tasks, counted as handed out), at
        most :data:`~cuik.core.solver.REPORT_RESERVE_CAP` of the timeout, as in the
        serial run. Without it, ``cuik solve BroydenTri-1000.bch --workers 2 --json
        --timeout 10`` ended after 23 s, writing 6,522 unfinished boxes of 1,000 unknowns."""
        if self.opts.timeout is None:
            return 0.0
        solutions = sum(len(s) for s in self.sol_lo)
        held = self.pool.count + sum(len(t.lo) for t in self.running.values())
        cost = self.opts.report.seconds(self.n, solutions=solutions, unfinished=held)
        return min(REPORT_RESERVE_CAP * self.opts.timeout, cost)

    def _merge(self, sol_lo, sol_hi, sol_cert, stats, manifold=()) -> None:
        self.manifold.extend(manifold)
        if len(sol_lo):
            self.sol_lo.append(np.asarray(sol_lo, dtype=float).reshape(-1, self.n))
            self.sol_hi.append(np.asarray(sol_hi, dtype=float).reshape(-1, self.n))
            self.sol_cert.append(np.asarray(sol_cert, dtype=bool).reshape(-1))
        for k in ("boxes_processed", "bisections", "empty_boxes"):
            self.stats[k] += int(stats.get(k, 0))

    # -- the run -------------------------------------------------------------------
    def run(self) -> SolveResult:
        if not self.opts.bisect:  # prune only: one box, nothing to share out
            result = self.solver.solve(initial=self.initial, progress=self.progress)
            result.stats.update(workers=0, tasks=0, resubmitted=0, task_seconds=0.0)
            return result
        try:
            try:
                stopped = self._work()
            except KeyboardInterrupt:
                stopped = Status.INTERRUPTED
                self.stats["interrupted"] = True
            self._cancel()
            return self._finish(stopped)
        finally:
            self._shutdown()

    def _work(self) -> Status | None:
        """Start, split, share out; returns why the run stopped early, or None.

        The driver compiles the store in a thread of its own (it needs it only for
        the final polish and clusters) while a local cluster starts, the initial box
        is split and the tasks run; the workers compile it as soon as they are up.
        """
        self.compiling = _Compiling(self.solver, self.initial)
        if self.owner.workers is not None and self.owner.client is None:
            starting = _Starting(self.owner.workers)
            self._split(self._pieces(self.owner.workers))
            t = self._now()
            self.client, cluster = starting.result()  # re-raises what the start raised
            self.to_close = [self.client, cluster]
            self.timeline["connect"] += self._now() - t
            self._started()
        else:
            self._connect()
            self._split(self._pieces(self._slots()))
        return self._share_out()

    def _connect(self) -> None:
        """The client: the one given, or one on the scheduler's address."""
        t = self._now()
        distributed = require_distributed()
        owner = self.owner
        if owner.client is not None:
            self.client = owner.client
        else:
            try:
                wait = max(1.0, min(CONNECT_TIMEOUT, self._time_left()))
                self.client = distributed.Client(owner.scheduler, timeout=wait, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise CuikInputError(f"cannot reach the Dask scheduler at {owner.scheduler}: {exc}") from None
            self.to_close.append(self.client)
        self.timeline["connect"] += self._now() - t
        self._started()

    def _started(self) -> None:
        """The store for the tasks; every worker reads and compiles it before its first boxes come."""
        self.key, self.blob = _pickled(self.owner.store)
        self.warm = [self.client.submit(warm_up, self.key, self.blob, self.opts, workers=[w], allow_other_workers=True,
                                        pure=False, key=f"cuik-warm-{self.key[:12]}-{i}-{time.time_ns()}")
                     for i, w in enumerate(self.client.nthreads())]

    def _slots(self) -> int:
        """How many tasks run at once: the workers' threads."""
        nthreads = self.client.nthreads()
        self.workers_seen = max(self.workers_seen, len(nthreads))
        return max(1, sum(nthreads.values()))

    def _pieces(self, workers: int) -> int:
        return min(math.ceil(workers * self.split.pieces_per_worker), self.split.max_pieces)

    def _split(self, target: int) -> None:
        """Bisect the initial box breadth-first until the pool holds ``target`` boxes.

        The pieces are not contracted here (the workers do it, in parallel): each
        level splits every box along its relatively widest constrained variable, as
        the serial loop does where contraction has learned little, at the same cut.
        """
        t = self._now()
        try:
            constrained = _constrained(self.owner.store)
            free = [j for j in range(self.n) if j not in constrained]
            if not constrained or self.pool.count >= target:
                return
            lo, hi, _ = self.pool.take(self.pool.count)
            w0 = self.initial[1] - self.initial[0]
            # a box narrower than this in every constrained variable is left whole
            floor = 1e3 * self.opts.epsilon
            while len(lo) < target:
                wide = np.any((hi - lo)[:, constrained] > floor, axis=1)
                if not wide.any():
                    break
                parts = bisect(lo[wide], hi[wide], floor, free, w0)
                lo, hi = np.concatenate([lo[~wide], parts[0]]), np.concatenate([hi[~wide], parts[1]])
            self.pool.put(lo, hi, None)
            self.timeline["split_boxes"] = len(lo)
        finally:
            self.timeline["split"] += self._now() - t

    def _share_out(self) -> Status | None:
        """The tasks' loop: submit, collect, re-split, until the pool is empty or a limit."""
        t = self._now()
        try:
            while self.pool.count or self.running:
                if self._tasks_left() <= 0:
                    self._collect_late()
                    return Status.TIME_LIMIT
                self._submit(self._slots())
                if not self.running:  # the box budget is spent
                    return Status.BOX_LIMIT
                self.wake.wait(min(1.0, max(0.01, self._tasks_left())))
                self.wake.clear()
                for future in [f for f in self.running if f.done()]:
                    self._collect(future)
                self._report()
            return None
        finally:
            self.timeline["tasks"] += self._now() - t

    def _submit(self, threads: int) -> None:
        """Hand boxes of the pool to new tasks, one per worker thread; while the pool
        holds enough, one more per thread waits on the scheduler, so that a worker
        starts its next task without waiting for the driver's round trip."""
        split = self.split
        slots = threads * (2 if self.pool.count >= 2 * threads else 1)
        while self.pool.count and len(self.running) < slots:
            left = self._left_boxes()
            if left <= 0:
                return
            budget = split.task_boxes
            if left < math.inf:  # the global budget, shared among the tasks
                share = max(1, math.ceil(left / slots))
                budget = int(min(budget or share, share, left))
            # too few boxes to feed every worker: the tasks come back soon with theirs
            timeout = self._task_timeout(starved=self.pool.count < threads)
            free = slots - len(self.running)
            # a share of the pool, the rest kept for the tasks that end first
            k = math.ceil(self.pool.count * (1 - split.reserve) / free) if free > 1 or self.running else self.pool.count
            lo, hi, parents = self.pool.take(max(1, k))
            task = _Task(self.next_id, lo, hi, budget, parents, self._now())
            self.next_id += 1
            try:
                self._launch(task, timeout)
            except BaseException:
                self.pool.put(lo, hi, None)
                raise

    def _task_timeout(self, starved: bool) -> float | None:
        """A task's time budget: ``task_seconds`` (cut to :data:`STARVED` of it while the
        pool is short), never past the solve's deadline."""
        timeout = self.split.task_seconds
        if timeout is not None and starved:
            timeout = max(MIN_TASK_SECONDS, timeout * STARVED)
        if self.opts.timeout is not None:
            timeout = _positive(min(timeout or math.inf, self._tasks_left()))
        return timeout

    def _launch(self, task: _Task, timeout) -> None:
        options = dataclasses.replace(self.opts, max_boxes=task.max_boxes, timeout=timeout)
        future = self.client.submit(run_task, self.key, self.blob, options, task.lo, task.hi, self.initial,
                                    pure=False,
                                    key=f"cuik-task-{self.key[:12]}-{task.id}-{task.attempts}-{time.time_ns()}")
        self.running[future] = task
        self.allocated += task.max_boxes or 0
        future.add_done_callback(lambda _: self.wake.set())

    def _collect(self, future) -> None:
        """Take a finished task's result in (or give its boxes back, if its worker died)."""
        task = self.running[future]
        try:
            res = future.result()
        except Exception as exc:
            if not _lost(exc):
                raise
            self._lost(future, task, exc)
            return
        self.pool.put(res["pending_lo"], res["pending_hi"], task.id)
        self._merge(res["sol_lo"], res["sol_hi"], res["sol_cert"], res["stats"], res["manifold"])
        del self.running[future]
        self.allocated -= task.max_boxes or 0
        self.tasks += 1
        self.task_seconds += res["seconds"]
        self.log.append({"id": task.id, "after": task.parents, "worker": res["worker"],
                         "submitted": round(task.submitted, 6), "received": round(self._now(), 6),
                         "start": round(res["start"] - self.t0_wall, 6), "seconds": round(res["seconds"], 6),
                         "cpu": round(res.get("cpu", 0.0), 6),
                         "boxes_in": len(task.lo), "boxes_processed": int(res["stats"].get("boxes_processed", 0)),
                         "boxes_out": len(res["pending_lo"]), "solution_boxes": len(res["sol_lo"]),
                         "compiled": res["compiled"], "lost": False})
        if self.owner.on_task is not None:
            self.owner.on_task(self.log[-1])

    def _lost(self, future, task: _Task, exc) -> None:
        """A task whose worker died: the same boxes go out again at once, as a new
        attempt of the same task (given up after :data:`MAX_ATTEMPTS`: boxes that
        kill every worker they reach are a bug to report, not to retry for ever)."""
        if task.attempts >= MAX_ATTEMPTS:
            raise CuikError(f"a task lost its worker {task.attempts} times ({type(exc).__name__}: {exc})")
        self.log.append({"id": task.id, "after": task.parents, "worker": None, "submitted": round(task.submitted, 6),
                         "received": round(self._now(), 6), "start": None, "seconds": 0.0, "cpu": 0.0,
                         "boxes_in": len(task.lo), "boxes_processed": 0, "boxes_out": len(task.lo),
                         "solution_boxes": 0, "compiled": False, "lost": True})
        del self.running[future]
        self.allocated -= task.max_boxes or 0
        self.resubmitted += 1
        again = dataclasses.replace(task, attempts=task.attempts + 1, submitted=self._now())
        try:
            self._launch(again, self._task_timeout(starved=False))
        except BaseException:
            self.pool.put(task.lo, task.hi, task.id)  # not lost: reported, or handed out later
            raise
        if self.owner.on_task is not None:
            self.owner.on_task(self.log[-1])

    def _collect_late(self) -> None:
        """At the tasks' deadline (:data:`COLLECT_GRACE` before the solve's): the running
        tasks end by their own timeouts; what they hand back until the solve's deadline
        is taken in (the others are cancelled)."""
        end = max(self._now(), self.opts.timeout - FINISH_RESERVE - self._report_reserve()) + 0.05
        while self.running and self._now() < end:
            self.wake.wait(max(0.01, end - self._now()))
            self.wake.clear()
            for future in [f for f in self.running if f.done()]:
                self._collect(future)

    def _cancel(self) -> None:
        """Cancel the tasks still running: their boxes are reported unfinished."""
        futures = list(self.running) + list(getattr(self, "warm", ()))
        self.busy = any(not f.done() for f in futures)  # (a cancelled future is done)
        if futures and self.client is not None:
            try:
                self.client.cancel(futures)
            except Exception:  # noqa: BLE001 - a cluster already gone has nothing to cancel
                pass

    def _report(self) -> None:
        now = self._now()
        if self.progress is None or now - self.last_report < 1.0:
            return
        self.last_report = now
        pending = self.pool.count + sum(len(t.lo) for t in self.running.values())
        self.progress({**self.stats, "pending": pending, "solution_boxes": sum(len(s) for s in self.sol_lo),
                       "seconds": now, "tasks": self.tasks})

    def _finish(self, stopped: Status | None) -> SolveResult:
        """Polish, cluster and certify the union as the serial run does."""
        t = self._now()
        compiling = getattr(self, "compiling", None)
        if compiling is not None:
            compiling.wait()  # the contractors it built are the solver's own: none is built twice
        if self.client is not None:
            try:
                self._slots()
            except Exception:  # noqa: BLE001 - the cluster is going away: keep the count seen
                pass
        pend_lo = [lo for lo, _ in self.pool.boxes()] + [task.lo for task in self.running.values()]
        pend_hi = [hi for _, hi in self.pool.boxes()] + [task.hi for task in self.running.values()]
        empty = np.zeros((0, self.n))
        cat = lambda parts, blank: np.concatenate(parts) if parts else blank
        stats = {**self.stats, "workers": self.workers_seen or (self.owner.workers or 0), "tasks": self.tasks,
                 "resubmitted": self.resubmitted, "task_seconds": round(self.task_seconds, 6)}
        # with a timeout, the polish and the certification are tried until the timeout
        # (not past it, as in the serial run: closing the cluster comes after them)
        timeout = self.opts.timeout
        early = 0.0 if timeout is None else max(FINISH_GRACE, FINISH_GRACE_RATIO * timeout)
        try:
            result = finish(self.solver, cat(self.sol_lo, empty), cat(self.sol_hi, empty),
                            cat(self.sol_cert, np.zeros(0, dtype=bool)),
                            pending=(cat(pend_lo, empty), cat(pend_hi, empty)) if stopped is not None else None,
                            stopped=stopped, stats=stats, initial=self.initial, t0=self.t0 - early,
                            manifold=self.manifold)
            result.stats["seconds"] = round(self._now(), 6)
            return result
        finally:
            self.timeline["finish"] = self._now() - t
            self.timeline["total"] = self._now()
            self.owner.task_log = self.log
            self.owner.timeline = {k: v if isinstance(v, int) else round(v, 6) for k, v in self.timeline.items()}

    def _shutdown(self) -> None:
        """Close the client and the cluster this solve opened (not a client it was given).

        The workers of a local cluster that still run a task (cancelled: a thread
        cannot be stopped) are killed first, so that closing does not wait for them.
        """
        busy = getattr(self, "busy", True)
        for thing in self.to_close:
            try:
                if busy and hasattr(thing, "workers") and hasattr(thing, "scheduler_address"):
                    _kill_workers(thing)
                thing.close()
            except Exception:  # noqa: BLE001 - closing a cluster that already went is not an error
                pass
        self.to_close = []


def _positive(seconds: float) -> float:
    """A task's timeout: what is left, at least a moment (0 would stop it before its first box)."""
    return max(seconds, 1e-3)


def _pickled(store: ConstraintStore) -> tuple[str, bytes]:
    """The store as pickle bytes, and their hash (the key of the workers' caches)."""
    blob = pickle.dumps(store, protocol=pickle.HIGHEST_PROTOCOL)
    return hashlib.sha256(blob).hexdigest(), blob


#: run by every worker process of a local cluster as it starts: a Ctrl-C on the
#: terminal reaches the whole process group, and only the driver acts on it; the
#: engine's modules are imported while the cluster starts, not at the first task
WORKER_PRELOAD = """
import signal, threading
if threading.current_thread() is threading.main_thread():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
import cuik.core.distributed
"""


def _local_cluster(distributed, workers: int):
    """A local cluster of ``workers`` processes of one thread, quiet, on the loopback
    interface (its HTTP status page too, on a free port)."""
    import logging

    return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                    dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
                                    preload=[WORKER_PRELOAD])


class _Compiling:
    """The driver's solver compiled in a thread (tapes, Newton, the kernel's first call)."""

    def __init__(self, solver: Solver, initial):
        self.thread = threading.Thread(target=self._compile, args=(solver, initial), name="cuik-compile",
                                       daemon=True)
        self.thread.start()

    @staticmethod
    def _compile(solver: Solver, initial) -> None:
        try:
            lo, hi = initial
            branch(solver.with_options(max_boxes=1, timeout=None), (lo[None], hi[None]), initial=initial)
        except Exception:  # noqa: BLE001 - the finish compiles again, and raises there if it must
            pass

    def wait(self) -> None:
        try:
            self.thread.join()
        except KeyboardInterrupt:  # a compile cannot be stopped: wait for it, then go on interrupted
            self.thread.join()
            raise


def _constrained(store: ConstraintStore) -> list[int]:
    """The variables that some equation or contractor reads (the others are never split)."""
    index = {s: j for j, s in enumerate(store.symbols)}
    read = {index[s] for e in store.equations for s in e.expr.free_symbols if s in index}
    for c in store.contractors:
        read.update(int(j) for j in np.asarray(c.variables).tolist())
    return sorted(read)


class _Starting:
    """A local cluster and its client, started in a thread (the driver works meanwhile)."""

    def __init__(self, workers: int):
        self.distributed = require_distributed()
        self.value = self.error = None
        self.thread = threading.Thread(target=self._start, args=(workers,), name="cuik-cluster-start", daemon=True)
        self.thread.start()

    def _start(self, workers: int) -> None:
        try:
            cluster = _local_cluster(self.distributed, workers)
            try:
                self.value = (self.distributed.Client(cluster, set_as_default=False), cluster)
            except BaseException:
                cluster.close()
                raise
        except BaseException as exc:  # noqa: BLE001 - handed to the driver's thread
            self.error = exc

    def result(self):
        """``(client, cluster)`` once started (an interrupt while waiting lets the start end, then closes it)."""
        try:
            self.thread.join()
        except BaseException:  # Ctrl-C, or the command's alarm
            self.thread.join()
            if self.value is not None:
                self.value[0].close()
                _kill_workers(self.value[1])
                self.value[1].close()
            raise
        if self.error is not None:
            raise self.error
        return self.value


def _kill_workers(cluster) -> None:
    """SIGKILL to the worker processes of a local cluster this solve started (by their ids)."""
    import os
    import signal

    for nanny in list(getattr(cluster, "workers", {}).values()):
        nanny.auto_restart = False  # the cluster is closing: no new worker in its place
        pid = getattr(nanny, "pid", None)
        if pid:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


def _lost(exc: BaseException) -> bool:
    """True for the errors that mean "the worker went away", not "the task failed"."""
    import asyncio
    import concurrent.futures

    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError

    return isinstance(exc, (KilledWorker, CommClosedError, concurrent.futures.CancelledError, asyncio.CancelledError))
