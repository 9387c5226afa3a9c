"""The spatial parallel robots of ``models/spatial/`` (issue 22, item 1): solve times and counts.

Each model is solved by ``python -m cuik solve MODEL --json`` in a process of its own
(its ``[solve]`` options: the ``spatial`` kind turns Cuik's linear relaxation on), and
the table gives the status, the boxes processed, the wall seconds of the process
(start-up, and a local cluster's start and stop, included) and of the solve (as cuik
reports them), the CPU seconds (user + system of the process and of every process it
started: Dask's workers too), the solutions found, how many are certified, the
published count, and the machine's load average (1 minute) before and after the run:
on a machine shared with other jobs the wall time says more about the others than the
CPU time does.

    python benchmarks/bench_spatial.py                  # the models, each in one process
    python benchmarks/bench_spatial.py stewart          # only those whose file name contains "stewart"
    python benchmarks/bench_spatial.py --workers 2      # each model also with cuik solve --workers 2
    python benchmarks/bench_spatial.py stewart --workers 2 --split
                                                        # and on 2 workers with the split the driver lacks
    python benchmarks/bench_spatial.py --with-bch       # and IBEX's Dietmaier.bch --relax, the peer (minutes)

``--split`` runs :class:`cuik.core.distributed.DistributedSolver` from Python with
``DistributedOptions(pieces_per_worker=0.5, task_seconds=None, task_boxes=TASK_BOXES)``:
the initial box is the first task (contracted before it is split, as in the serial
run), and tasks end after a number of boxes instead of a time, so that no task's
deadline stops the linear relaxation in the middle of a box (a box it did not finish
is bisected all the same). ``cuik solve --workers`` has neither setting; on Dietmaier's
platform it measured about the same (``docs/mechanisms.md`` gives the figures of both).

The peer is the same platform as IBEX writes it: the distances of four platform points,
which the platform's mirror image keeps too, so it has 54 solutions (40 assembly modes
and 14 of the mirrored platform); the model's orientation equations leave the 40.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (file, published count, where the count comes from)
MODELS = [
    ("models/spatial/delta.toml", 2, "three spheres meet in two points"),
    ("models/spatial/3rps.toml", 12, "12 real of at most 16 (Kim & Park 2001), by resultants"),
    ("models/spatial/3rps-16.toml", 16, "16 real of at most 16 (the degree), by resultants"),
    ("models/spatial/stewart-dietmaier.toml", 40, "Dietmaier 1998"),
]
PEER = ("benchmarks/ibex/Dietmaier.bch", 54, "40 modes + 14 mirrored (IBEX's equations)")


#: boxes a task processes before it hands back the rest (``--split``)
TASK_BOXES = 40


def run(path: str, timeout: float, extra: list[str], api_workers: int | None = None) -> dict:
    """One solve in its own process (``cuik solve``, or with ``api_workers`` this script's
    ``--api-run``): its JSON figures, wall and CPU seconds and the load around it, or why none."""
    if api_workers is None:
        cmd = [sys.executable, "-m", "cuik", "solve", path, "--json", "--timeout", str(timeout), *extra]
    else:
        cmd = [sys.executable, str(Path(__file__).resolve()), "--api-run", path, "--workers", str(api_workers),
               "--timeout", str(timeout)]
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout + 120, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall": time.perf_counter() - t}
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        doc = json.loads(out.stdout)
    except json.JSONDecodeError:
        return {"status": f"exit {out.returncode}: {out.stderr.strip()[-200:]}", "wall": wall}
    stats = doc["stats"]
    return {"status": doc["status"], "boxes": stats["boxes_processed"], "seconds": stats["seconds"], "cpu": cpu,
            "wall": wall, "load": (load, os.getloadavg()[0]), "solutions": len(doc["solutions"]),
            "certified": sum(bool(s["certified"]) for s in doc["solutions"])}


def api_run(path: str, workers: int, timeout: float) -> None:
    """``--api-run``: the model on a local cluster of ``workers`` processes, the split tuned
    (module docstring); prints the figures as ``cuik solve --json`` names them."""
    sys.path.insert(0, str(ROOT))  # this checkout's cuik, as ``python -m cuik`` run in ROOT imports it
    from cuik.app.loading import load_model
    from cuik.core.distributed import DistributedOptions, DistributedSolver
    from cuik.core.solver import SolverOptions

    model = load_model(ROOT / path)
    options = SolverOptions(**{**model.solve_options, "timeout": timeout})
    split = DistributedOptions(pieces_per_worker=0.5, task_seconds=None, task_boxes=TASK_BOXES)
    result = DistributedSolver(model.store, options, workers=workers, distributed=split).solve()
    print(json.dumps({"status": result.status.value, "stats": result.stats,
                      "solutions": [{"certified": bool(c.certified)} for c in result.solutions]}))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pick", nargs="*", help="run only the models whose file name contains one of these")
    ap.add_argument("--timeout", type=float, default=600.0, help="cuik's timeout per run, seconds (default 600)")
    ap.add_argument("--with-bch", action="store_true", help="also IBEX's Dietmaier.bch with --relax (minutes)")
    ap.add_argument("--workers", type=int, help="also solve each model on a local Dask cluster of this many "
                                                "worker processes (cuik solve --workers N)")
    ap.add_argument("--split", action="store_true", help="with --workers: also the Python API's distributed "
                                                         "solve with the split tuned (module docstring)")
    ap.add_argument("--api-run", metavar="MODEL", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.api_run:
        api_run(args.api_run, args.workers or 2, args.timeout)
        return
    cases = [m for m in MODELS if not args.pick or any(p.lower() in m[0].lower() for p in args.pick)]
    if args.with_bch:
        cases.append(PEER)
    runs = [("serial", [], None)]
    if args.workers:
        runs.append((f"--workers {args.workers}", ["--workers", str(args.workers)], None))
        if args.split:
            runs.append((f"{args.workers} w, split", [], args.workers))
    header = (f"{'model':38s} {'run':15s} {'status':8s} {'boxes':>6s} {'wall s':>7s} {'cuik s':>7s} {'cpu s':>7s} "
              f"{'found':>5s} {'cert':>4s} {'known':>5s} {'load':>9s}  source of the count")
    print(header)
    print("-" * len(header))
    for path, known, source in cases:
        for label, extra, api in runs:
            r = run(path, args.timeout, extra + (["--relax"] if path.endswith(".bch") else []), api)
            if "boxes" not in r:
                print(f"{path:38s} {label:15s} {r['status']}", flush=True)
                continue
            load = f"{r['load'][0]:.1f}-{r['load'][1]:.1f}"
            print(f"{path:38s} {label:15s} {r['status']:8s} {r['boxes']:6d} {r['wall']:7.1f} {r['seconds']:7.1f} "
                  f"{r['cpu']:7.1f} {r['solutions']:5d} {r['certified']:4d} {known:5d} {load:>9s}  {source}",
                  flush=True)


if __name__ == "__main__":
    main()
