"""Engine benchmark: boxes processed and seconds on systems with published solution counts.

Runs cuik's branch-and-prune on the shipped `equations` models (the 3-RPR direct
kinematics, cyclohexane, Kin1) and, when the optional `codac` package (IBEX's
Python wrapper: `pip install codac==1.5.7`) is installed, the same systems with
IBEX's HC4 + Newton (CtcFwdBwd, CtcNewton, CtcFixPoint) in a depth-first
branch-and-prune written here, so that both are measured in one run.

    python benchmarks/bench_engine.py            # all systems
    python benchmarks/bench_engine.py 3rpr       # the ones whose name contains "3rpr"
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cuik.app.loading import load_model  # noqa: E402
from cuik.core.solver import solve  # noqa: E402

SYSTEMS = [  # (model file, published count, epsilon)
    ("models/equations/3rpr.toml", 6, 1e-8),
    ("models/equations/cyclohexane.toml", 16, 1e-8),
    ("models/equations/kin1.toml", 16, 1e-8),
]


def run_cuik(path, eps, shave):
    model = load_model(ROOT / path)
    t = time.perf_counter()
    r = solve(model.store, epsilon=eps, shave_slices=shave)
    return len(r.solutions), sum(c.certified for c in r.solutions), r.stats["boxes_processed"], \
        time.perf_counter() - t


def run_codac(path, eps):
    """IBEX HC4 + Newton to a fixpoint, depth-first, largest-first bisection (ratio 0.45)."""
    import codac
    model = load_model(ROOT / path)
    store = model.store
    names = store.names
    body = "; ".join(str(e.expr).replace("**", "^") for e in store.equations)
    f = codac.Function(*names, f"({body})")
    ctc = codac.CtcFixPoint(codac.CtcCompo([codac.CtcFwdBwd(f), codac.CtcNewton(f)]), 0.1)
    lo, hi = store.initial_box()
    t = time.perf_counter()
    stack = [codac.IntervalVector([[a, b] for a, b in zip(lo, hi)])]
    boxes = 0
    sols = []
    while stack:
        b = stack.pop()
        boxes += 1
        ctc.contract(b)
        if b.is_empty():
            continue
        if b.max_diam() <= eps:
            sols.append(b)
            continue
        left, right = b.bisect(b.extr_diam_index(False), 0.45)
        stack += [right, left]
    seconds = time.perf_counter() - t
    # count clusters of touching boxes
    groups = []
    for s in sols:
        for g in groups:
            if any(s.intersects(o) for o in g):
                g.append(s)
                break
        else:
            groups.append([s])
    return len(groups), boxes, seconds


def main(argv):
    pick = argv[1:] or [""]
    try:
        import codac  # noqa: F401
        have_codac = True
    except ImportError:
        have_codac = False
        print("(codac not installed: `pip install codac==1.5.7` adds the IBEX columns)")
    print(f"{'system':14} {'known':>5} | {'solver':22} {'clusters':>8} {'certified':>9} "
          f"{'boxes':>7} {'seconds':>8}")
    for path, known, eps in SYSTEMS:
        name = Path(path).stem
        if not any(p in name for p in pick):
            continue
        for shave in (0, 3):
            n, cert, boxes, sec = run_cuik(path, eps, shave)
            label = "cuik HC4+Newton" + (f"+CID{shave}" if shave else "")
            print(f"{name:14} {known:>5} | {label:22} {n:>8} {cert:>9} {boxes:>7} {sec:>8.3f}", flush=True)
        if have_codac:
            n, boxes, sec = run_codac(path, eps)
            print(f"{name:14} {known:>5} | {'ibex HC4+Newton (DFS)':22} {n:>8} {'-':>9} {boxes:>7} {sec:>8.3f}",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv)
