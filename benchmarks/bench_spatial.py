"""The spatial parallel robots of ``models/spatial/`` (issue 22, item 1): solve times and counts.

Each model is solved by ``python -m cuik solve MODEL --json`` in a process of its own
(its ``[solve]`` options: the ``spatial`` kind turns Cuik's linear relaxation on), and
the table gives the status, the boxes processed, the solve's seconds (wall, as cuik
reports them), the process's CPU seconds (user + system: on a machine shared with other
jobs the wall time says more about the others), the solutions found, how many are
certified, and the published count.

    python benchmarks/bench_spatial.py                  # the three models
    python benchmarks/bench_spatial.py stewart          # only those whose file name contains "stewart"
    python benchmarks/bench_spatial.py --with-bch       # and IBEX's Dietmaier.bch --relax, the peer (minutes)
    python benchmarks/bench_spatial.py --workers 2      # each solve on a local Dask cluster of 2 processes

The peer is the same platform as IBEX writes it: the distances of four platform points,
which the platform's mirror image keeps too, so it has 54 solutions (40 assembly modes
and 14 of the mirrored platform); the model's cross product ``n`` leaves the 40.
"""

from __future__ import annotations

import argparse
import json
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


def run(path: str, timeout: float, extra: list[str]) -> dict:
    """One ``cuik solve`` in its own process: its JSON figures and CPU seconds, or why none."""
    cmd = [sys.executable, "-m", "cuik", "solve", path, "--json", "--timeout", str(timeout), *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout + 120, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall": time.perf_counter() - t}
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        doc = json.loads(out.stdout)
    except json.JSONDecodeError:
        return {"status": f"exit {out.returncode}: {out.stderr.strip()[-200:]}", "wall": time.perf_counter() - t}
    stats = doc["stats"]
    return {"status": doc["status"], "boxes": stats["boxes_processed"], "seconds": stats["seconds"], "cpu": cpu,
            "solutions": len(doc["solutions"]), "certified": sum(bool(s["certified"]) for s in doc["solutions"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pick", nargs="*", help="run only the models whose file name contains one of these")
    ap.add_argument("--timeout", type=float, default=600.0, help="cuik's timeout per run, seconds (default 600)")
    ap.add_argument("--with-bch", action="store_true", help="also IBEX's Dietmaier.bch with --relax (minutes)")
    ap.add_argument("--workers", type=int, help="solve on a local Dask cluster of this many worker processes")
    args = ap.parse_args()
    extra = ["--workers", str(args.workers)] if args.workers else []
    cases = [m for m in MODELS if not args.pick or any(p.lower() in m[0].lower() for p in args.pick)]
    if args.with_bch:
        cases.append(PEER)
    header = (f"{'model':40s} {'status':10s} {'boxes':>7s} {'seconds':>8s} {'cpu s':>7s} {'found':>6s} "
              f"{'cert':>5s} {'known':>5s}  source of the count")
    print(header)
    print("-" * len(header))
    for path, known, source in cases:
        r = run(path, args.timeout, extra + (["--relax"] if path.endswith(".bch") else []))
        if "boxes" not in r:
            print(f"{path:40s} {r['status']}", flush=True)
            continue
        print(f"{path:40s} {r['status']:10s} {r['boxes']:7d} {r['seconds']:8.2f} {r['cpu']:7.1f} "
              f"{r['solutions']:6d} {r['certified']:5d} {known:5d}  {source}", flush=True)


if __name__ == "__main__":
    main()
