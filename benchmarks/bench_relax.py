"""Cuik's linear relaxation (``cuik solve --relax``) against the default strategy, on IBEX systems.

Each system of IBEX's benchmark set (``benchmarks/ibex/`` of the
repository, or ``--ibex DIR``) is solved by ``python -m cuik solve FILE --json
--timeout T``, without and with ``--relax``, each in a process of its own (a hard
limit of T + 120 s on top of cuik's own timeout); the table gives the status, the
boxes processed, the solve's seconds, the cost per box, the solutions found and how
many are certified, beside the known count.

    python benchmarks/bench_relax.py                      # Dietmaier, Kin1, cyclohexane, 60 s each
    python benchmarks/bench_relax.py dietmaier --timeout 300
    python benchmarks/bench_relax.py --ibex PATH/TO/ibex  # another copy of the .bch files

The relaxation applies to systems whose every equation is a polynomial of degree at
most 2 (Dietmaier); on the others (Kin1 is trigonometric, cyclohexane of degree 4)
``--relax`` changes nothing, which the table shows too.

Dietmaier's equations fix the six pairwise distances of the platform's four points,
which a mirror image of the platform keeps too: the system has more real solutions
than the platform's 40 assembly modes. For Dietmaier the table's last line splits
the solutions found by the orientation of the tetrahedron of the four points (the
sign of ``det(B2 - B1, B3 - B1, B4 - B1)``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IBEX = ROOT / "benchmarks" / "ibex"

SYSTEMS = [("Dietmaier.bch", 40), ("Kin1.bch", 16), ("cyclohexan3D.bch", 16)]  # (file, known real solutions)


def run(path: Path, timeout: float, relax: bool) -> dict:
    """One ``cuik solve`` in its own process: its JSON figures, or the reason it gave none."""
    cmd = [sys.executable, "-m", "cuik", "solve", str(path), "--json", "--timeout", str(timeout)]
    if relax:
        cmd.append("--relax")
    t = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout + 120, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall": time.perf_counter() - t}
    wall = time.perf_counter() - t
    try:
        doc = json.loads(out.stdout)
    except json.JSONDecodeError:
        return {"status": f"exit {out.returncode}: {out.stderr.strip()[-200:]}", "wall": wall}
    stats = doc["stats"]
    mids = [[0.5 * (a + b) for a, b in s["box"]] for s in doc["solutions"]]
    return {"mids": mids,"status": doc["status"], "boxes": stats["boxes_processed"], "seconds": stats["seconds"],
            "solutions": len(doc["solutions"]), "certified": sum(bool(s["certified"]) for s in doc["solutions"]),
            "unfinished": len(doc.get("unfinished", [])), "wall": wall}


def orientations(points) -> tuple[int, int]:
    """How many of Dietmaier's solutions (12 coordinates: four points) have
    ``det(B2 - B1, B3 - B1, B4 - B1)`` negative, how many not (measured: 40 and 14)."""
    def det(p):
        b = [p[3 * k:3 * k + 3] for k in range(4)]
        u, v, w = ([b[k][i] - b[0][i] for i in range(3)] for k in (1, 2, 3))
        return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
                + u[2] * (v[0] * w[1] - v[1] * w[0]))
    signs = [det(p) < 0 for p in points]
    return sum(signs), len(signs) - sum(signs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pick", nargs="*", help="run only the systems whose file name contains one of these")
    ap.add_argument("--timeout", type=float, default=60.0, help="cuik's timeout per run, seconds (default 60)")
    ap.add_argument("--ibex", type=Path, default=IBEX, help="the folder of the IBEX .bch files")
    ap.add_argument("--only", choices=["default", "relax"], help="run only one of the two strategies")
    args = ap.parse_args()
    header = f"{'system':16s} {'strategy':8s} {'status':10s} {'boxes':>8s} {'seconds':>8s} {'ms/box':>8s} " \
             f"{'found':>6s} {'cert':>5s} {'known':>5s} {'unfin':>6s}"
    print(header)
    print("-" * len(header))
    for name, known in SYSTEMS:
        if args.pick and not any(p.lower() in name.lower() for p in args.pick):
            continue
        path = args.ibex / name
        if not path.exists():
            print(f"{name:16s} (missing: {path})")
            continue
        for relax in (False, True):
            if args.only and (args.only == "relax") != relax:
                continue
            r = run(path, args.timeout, relax)
            label = "relax" if relax else "default"
            if "boxes" not in r:
                print(f"{name:16s} {label:8s} {r['status']}")
                continue
            per_box = 1e3 * r["seconds"] / max(r["boxes"], 1)
            print(f"{name:16s} {label:8s} {r['status']:10s} {r['boxes']:8d} {r['seconds']:8.2f} {per_box:8.2f} "
                  f"{r['solutions']:6d} {r['certified']:5d} {known:5d} {r['unfinished']:6d}", flush=True)
            if name.startswith("Dietmaier") and r["mids"]:
                plus, minus = orientations(r["mids"])
                print(f"{'':16s} {label:8s} orientation of the four points: {plus} one way, {minus} mirrored")


if __name__ == "__main__":
    main()
