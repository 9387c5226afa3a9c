"""Branch-and-prune on a Dask cluster: wall time with 1 and 2 workers, and a projection.

    python benchmarks/bench_distributed.py                    # Eco10 of IBEX's suite
    python benchmarks/bench_distributed.py FILE --workers 1,2,4 --json out.json
    python benchmarks/bench_distributed.py --repeat 3       # interleaved rounds, the fastest of each

First a short throw-away run warms the disk cache (files, imports). Then each
configuration runs in a process of its own, one after the other: the serial solve
(``Solver(store).solve()``), then for each worker count a local cluster of that many
processes (one thread each) is started (its start-up timed apart) and the solve
runs on it (``DistributedSolver(store, client=client).solve()``). The solve times
include compiling the store (every worker's, in parallel), as the serial one
includes its own. The clusters of every run are checked against the serial run's
(same count, each serial cluster's point in exactly one distributed cluster).

From the task log of the largest run the benchmark prints the tasks (count,
durations), the time the workers waited (idle: the tasks' phase times the workers,
less the time they ran tasks), the gap between two tasks on a worker, the tasks'
processor time against their wall time (below it, the workers waited for a core:
the machine's other load, the driver), and a projection of the solve time on 2, 16
and 64 workers, twice: with the tasks' time as measured, and with a core for each
worker (their processor time). The model is :func:`project`'s docstring. On a
shared machine the wall times are noisy: run it on an idle one for numbers to quote.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this repository's cuik, in the parent and in the children
#: a system that takes at least 20 s serially on the project's 2-core machines
DEFAULT = ROOT / "benchmarks" / "ibex-suite" / "polynom" / "Eco10.bch"


def child(path: str, workers: int) -> dict:
    """One configuration, in this process: ``workers`` 0 is the serial solve."""
    from cuik.app.loading import load_model

    store = load_model(path, solvable=True).store
    out = {"workers": workers}
    if workers == 0:
        from cuik.core.solver import Solver

        t, cpu = time.perf_counter(), time.process_time()
        result = Solver(store).solve()
        out["seconds"], out["cpu"] = time.perf_counter() - t, time.process_time() - cpu
    else:
        import logging

        import distributed

        from cuik.core.distributed import DistributedSolver

        t = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
        client = distributed.Client(cluster, set_as_default=False)
        out["cluster_start"] = time.perf_counter() - t
        solver = DistributedSolver(store, client=client)
        t = time.perf_counter()
        result = solver.solve()
        out["seconds"] = time.perf_counter() - t
        out["timeline"], out["task_log"] = solver.timeline, solver.task_log
        client.close()
        cluster.close()
    out["status"] = result.status.value
    out["stats"] = result.stats
    out["clusters"] = [[c.lo.tolist(), c.hi.tolist(), c.certified] for c in result.solutions]
    out["periodic"] = [j for j, v in enumerate(store.variables) if v.periodic]
    return out


def run_child(path: str, workers: int, limit: float) -> dict:
    cmd = [sys.executable, __file__, path, "--child", str(workers)]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=limit)
    if p.returncode != 0:
        raise SystemExit(f"the run with {workers} workers failed:\n{p.stderr[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def same_clusters(serial: dict, other: dict) -> bool:
    """Same count, and each serial cluster's centre in exactly one cluster of the other run."""
    import numpy as np

    from cuik.core.result import Cluster

    if len(serial["clusters"]) != len(other["clusters"]):
        return False
    theirs = [Cluster(np.array(lo), np.array(hi), 1, c) for lo, hi, c in other["clusters"]]
    for lo, hi, _ in serial["clusters"]:
        point = 0.5 * (np.array(lo) + np.array(hi))
        if sum(c.contains(point, tuple(serial["periodic"])) for c in theirs) != 1:
            return False
    return True


def analyse(run: dict) -> dict:
    """What the task log of one run says: tasks, durations, idle time, overhead, cost of a box."""
    log = [e for e in run["task_log"] if not e["lost"]]
    timeline = run["timeline"]
    durations = [e["seconds"] for e in log]
    busy = sum(durations)
    cpu = sum(e.get("cpu", 0.0) for e in log)
    boxes = sum(e["boxes_processed"] for e in log)
    per_box = busy / max(boxes, 1)
    phase = timeline["tasks"]
    # the dispatch overhead of a task: the gap on its worker between the end of the task
    # before it and its start (the driver's round trip, hidden when a task waits queued)
    overhead = []
    for worker in {e["worker"] for e in log}:
        runs = sorted((e for e in log if e["worker"] == worker), key=lambda e: e["start"])
        overhead += [max(0.0, b["start"] - a["start"] - a["seconds"]) for a, b in zip(runs, runs[1:])]
    first = min((e["start"] for e in log), default=timeline["split"])
    return {
        "tasks": len(log), "busy": busy, "cpu": cpu, "boxes": boxes, "per_box": per_box, "phase": phase,
        "idle": max(0.0, run["workers"] * phase - busy),
        "durations": (min(durations), statistics.median(durations), max(durations)) if durations else (0, 0, 0),
        "overhead": statistics.median(overhead) if overhead else 0.0,
        "returned": statistics.median(e["boxes_out"] for e in log) if log else 0,
        "split": timeline["split"], "split_boxes": timeline.get("split_boxes", 0),
        "start": max(0.0, first - timeline["split"]), "finish": timeline["finish"],
    }


#: the defaults of cuik.core.distributed (DistributedOptions, STARVED), as the projection assumes them
PIECES_PER_WORKER, MAX_PIECES, TASK_SECONDS, STARVED = 4, 64, 1.0, 0.25


def project(a: dict, measured_workers: int, workers: int, work: str = "busy") -> tuple[float, dict]:
    """The solve time on ``workers`` workers from the task log of a run on ``measured_workers``.

    ``T(P) = split(P) + start + ramp(P) + (work + tasks·overhead) / P + tail + finish``:

    - ``split(P)``: the driver's bisection of the initial box (not contracted), in
      proportion to its pieces, ``min(4P, 64)``; the driver compiles the store in a
      thread meanwhile, off this path;
    - ``start``: from the split's end to the first task (the workers compile, in parallel;
      with ``cpu``, scaled by the share of a core the tasks had);
    - ``ramp(P)``: beyond 64 pieces, rounds of starved tasks (a quarter of ``task_seconds``
      each) until the boxes they hand back (the median a task returns) feed every worker;
    - the measured work (``work``: ``busy``, the tasks' wall time, or ``cpu``, their
      processor time: a core of its own for each worker) and the per-task dispatch
      overhead (the median gap between two tasks on a worker), shared evenly (at least
      ``work / task_seconds`` tasks, at least one per worker);
    - ``tail``: half of a starved task, the last to end; ``finish``: the driver's polish
      and clusters, as measured.
    """
    pieces = lambda p: min(math.ceil(PIECES_PER_WORKER * p), MAX_PIECES)
    split = a["split"] * pieces(workers) / max(pieces(measured_workers), 1)
    rounds, reach = 0, pieces(workers)
    while reach < workers and a["returned"] > 1:
        reach *= a["returned"]
        rounds += 1
    ramp = rounds * TASK_SECONDS * STARVED
    tasks = max(a["tasks"], a[work] / TASK_SECONDS, workers)
    share = (a[work] + tasks * a["overhead"]) / workers
    tail = 0.5 * TASK_SECONDS * STARVED
    # the workers' compile before the first task, at the share of a core they had
    start = a["start"] * (a["cpu"] / a["busy"] if work == "cpu" and a["busy"] else 1.0)
    parts = {"split": split, "start": start, "ramp": ramp, "work": share,
             "tail": tail, "finish": a["finish"]}
    return sum(parts.values()), parts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", nargs="?", default=str(DEFAULT), help="a model or Minibex file (default: Eco10)")
    ap.add_argument("--workers", default="1,2", help="the worker counts to run, comma-separated")
    ap.add_argument("--limit", type=float, default=1200.0, help="seconds allowed for each run")
    ap.add_argument("--json", help="write every run (task logs included) to this file")
    ap.add_argument("--cold", action="store_true", help="no warm-up run first (a cold disk cache)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="rounds of every configuration, interleaved (serial, 1, 2, serial, ...); the fastest run "
                         "of each is kept (this machine's speed drifts by 10-15 %% between runs)")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(child(args.model, args.child)))
        return
    if not Path(args.model).exists():
        raise SystemExit(f"{args.model}: no such file (IBEX's suite is shipped in benchmarks/ibex-suite)")
    counts = [int(w) for w in args.workers.split(",")]
    print(f"{Path(args.model).name}: serial, then {', '.join(map(str, counts))} worker(s), one process each")
    if not args.cold:  # the first run after a while reads every file from disk: not a cost of the runs compared
        subprocess.run([sys.executable, "-m", "cuik", "solve", args.model, "--timeout", "15", "--json"], cwd=ROOT,
                       capture_output=True, timeout=args.limit)
    best: dict[int, dict] = {}
    for _ in range(max(1, args.repeat)):
        for w in [0] + counts:  # interleaved: a drift of the machine's speed hits every configuration
            run = run_child(args.model, w, args.limit)
            if w not in best or run["seconds"] < best[w]["seconds"]:
                best[w] = run
    runs = [best[0]] + [best[w] for w in counts]
    serial = runs[0]
    rounds = f", the fastest of {args.repeat} interleaved rounds" if args.repeat > 1 else ""
    print(f"  serial     {serial['seconds']:7.2f} s  {len(serial['clusters'])} clusters "
          f"({sum(c for *_, c in serial['clusters'])} certified), {serial['stats']['boxes_processed']} boxes{rounds}")
    for run in runs[1:]:
        w = run["workers"]
        same = "same clusters" if same_clusters(serial, run) else "CLUSTERS DIFFER"
        print(f"  {w:2d} worker{'s' if w > 1 else ' '} {run['seconds']:7.2f} s  speed-up"
              f" {serial['seconds'] / run['seconds']:.2f}x over serial  {run['stats']['tasks']} tasks  {same}"
              f"  (cluster start {run['cluster_start']:.1f} s, not counted)")
    by = {r["workers"]: r for r in runs}
    if 1 in by and 2 in by:
        print(f"  2 workers over 1 worker: {by[1]['seconds'] / by[2]['seconds']:.2f}x (aim: 1.7x)")
    last = runs[-1]
    a = analyse(last)
    lo, med, hi = a["durations"]
    print(f"task log of the run with {last['workers']} workers: {a['tasks']} tasks of {lo:.3f} / {med:.3f} / {hi:.3f} s"
          f" (min / median / max), {a['busy']:.2f} s of work ({1000 * a['per_box']:.2f} ms a box); tasks' phase"
          f" {a['phase']:.2f} s, the workers idle {a['idle']:.2f} s of it"
          f" ({100 * a['idle'] / max(last['workers'] * a['phase'], 1e-9):.0f} %);"
          f" {1000 * a['overhead']:.1f} ms between two tasks on a worker (median);"
          f" driver: split {a['split']:.2f} s ({a['split_boxes']} pieces),"
          f" finish {a['finish']:.2f} s; {a['start']:.2f} s from the split to the first task (the workers compile)")
    print(f"processor time: serial {serial['cpu']:.2f} s of its {serial['seconds']:.2f} s; the tasks"
          f" {a['cpu']:.2f} s of their {a['busy']:.2f} s ({100 * a['cpu'] / max(a['busy'], 1e-9):.0f} %: the rest"
          f" they waited for a core), {a['cpu'] / max(serial['cpu'], 1e-9):.2f}x the serial run's work")
    for work, what in (("busy", "the tasks' time as measured here"), ("cpu", "a core of its own for each worker")):
        print(f"  projection from the task log, with {what}:")
        for w in (2, 16, 64):
            t, parts = project(a, last["workers"], w, work)
            detail = ", ".join(f"{k} {v:.2f}" for k, v in parts.items())
            base = serial["seconds"] if work == "busy" else serial["cpu"]  # like for like
            print(f"    {w:2d} workers: {t:6.2f} s, {base / t:4.1f}x over the serial run's {base:.2f} s ({detail})")
    print("  (the model is project()'s docstring; with a core for each worker it is compared with the serial run's"
          " processor time; it assumes the scheduler and the network no slower than on this machine)")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
