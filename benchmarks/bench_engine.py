"""Engine benchmark: each contractor's worth, beside IBEX, on systems with known solution counts.

Runs cuik's branch-and-prune on the shipped `equations` models (the 3-RPR direct
kinematics, cyclohexane, Kin1) and, when the Minibex reader can read them, the
IBEX systems of ``benchmarks/ibex/`` (Neveu1, Dietmaier), each with the
strategies below, switched on one after the other, so that the table shows what
each part buys. When the optional ``codac`` package (IBEX's Python wrapper:
``pip install codac==1.5.7``) is installed, the same systems run with IBEX's HC4 +
Newton (CtcFwdBwd, CtcNewton, CtcFixPoint) in a depth-first branch-and-prune
written here, in the same run; ibexsolve's own figures, measured on these machines
(``benchmarks/ibex-suite/ibexsolve-reference.json``), are printed beside.

    python benchmarks/bench_engine.py                 # all systems, all strategies
    python benchmarks/bench_engine.py kin1 cyclo      # the systems whose name contains one of these
    python benchmarks/bench_engine.py --timeout 60    # per run (default 120 s)

The default row is cuik's default strategy: 3BCID with 32 slices in up to 4 rounds,
or 10 slices in up to 2 rounds for systems of at most 4 unknowns (the 3-RPR,
cyclohexane). Per-box cost: seconds / boxes, printed in microseconds. Each row is the fastest of
``--repeat`` runs (default 3), on both sides; cuik's model is compiled before its
timings, as IBEX's function is built before its own.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from cuik import Solver
from cuik.app.loading import load_model

ROOT = Path(__file__).resolve().parents[1]
IBEX = ROOT / "benchmarks"

SYSTEMS = [  # (model file, known count, ibexsolve reference key or figures)
    (ROOT / "models/equations/3rpr.toml", 6, None),
    (ROOT / "models/equations/cyclohexane.toml", 16, "others/cyclohexan3D.bch"),
    (ROOT / "models/equations/kin1.toml", 16, {"cells": 49, "cpu_s": 0.1}),  # measured in the engine-speed issue
    (IBEX / "ibex/Neveu1.bch", 128, "polynom/Neveu1.bch"),
    # 40 published assembly modes; the .bch equations (pairwise distances of the
    # platform's points) also hold for the 14 mirrored platforms: 54 (docs/engine.md)
    (IBEX / "ibex/Dietmaier.bch", 54, "polynom/Dietmaier.bch"),
]

#: name -> SolverOptions changes; each line adds one part
STRATEGIES = {
    "HC4+Newton": dict(shave_slices=0),
    "+3BCID 10x2": dict(shave_slices=10, shave_method="3bcid", shave_rounds=2),
    "+ACID 10": dict(shave_slices=10, shave_method="acid"),
    "+CID 16x2": dict(shave_slices=16, shave_method="cid"),
    "default (3BCID 32x4|10x2)": dict(),
    "default +X-Taylor LP": dict(lp=True),
    "default +relax (quadratic)": dict(relax=True),
}


def run_cuik(base, options, timeout, repeat):
    """The best of ``repeat`` solves (the store compiled once before, outside the timing,
    as the IBEX function is built outside its timing)."""
    best = None
    for _ in range(repeat):
        solver = base.with_options(timeout=timeout, **options)
        t = time.perf_counter()
        r = solver.solve()
        seconds = time.perf_counter() - t
        best = seconds if best is None else min(best, seconds)
        if r.status.value != "solved":
            break
    return (len(r.solutions), sum(c.certified for c in r.solutions), r.stats["boxes_processed"], best,
            r.status.value)


def run_codac(path, eps, timeout, repeat=1):
    """The best of ``repeat`` runs of :func:`run_codac_once`."""
    best = None
    for _ in range(repeat):
        out = run_codac_once(path, eps, timeout)
        if best is None or out[2] < best[2]:
            best = out
        if out[3] != "solved":
            break
    return best


def run_codac_once(path, eps, timeout):
    """IBEX HC4 + Newton to a fixpoint, depth-first, largest-first bisection (ratio 0.45).

    Runs in a process of its own (see :func:`in_own_process`): importing codac
    (gaol) changes the floating-point rounding mode of the process, which would
    falsify every cuik figure measured after it."""
    import codac
    store = load_model(path).store
    import re
    body = "; ".join(str(e.expr).replace("**", "^") for e in store.equations)
    if len(store.names) < 20:
        f = codac.Function(*store.names, f"({body})")
    else:  # codac takes at most 20 arguments: one vector argument instead
        index = {name: k for k, name in enumerate(store.names)}
        body = re.sub(r"\b[A-Za-z_][A-Za-z_0-9]*\b", lambda m: f"v[{index[m.group()]}]" if m.group() in index
                      else m.group(), body)
        f = codac.Function(f"v[{len(store.names)}]", f"({body})")
    ctc = codac.CtcFixPoint(codac.CtcCompo([codac.CtcFwdBwd(f), codac.CtcNewton(f)]), 0.1)
    lo, hi = store.initial_box()
    t = time.perf_counter()
    stack = [codac.IntervalVector([[a, b] for a, b in zip(lo, hi)])]
    boxes, sols = 0, []
    while stack:
        if time.perf_counter() - t > timeout:
            return None, boxes, time.perf_counter() - t, "time_limit"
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
    groups = []  # clusters of touching boxes
    for s in sols:
        for g in groups:
            if any(s.intersects(o) for o in g):
                g.append(s)
                break
        else:
            groups.append([s])
    return len(groups), boxes, seconds, "solved"


def in_own_process(function, *args):
    """``function(*args)`` in a fresh (spawned) process, so that its imports stay there."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        return pool.submit(function, *args).result()


def reference(key):
    if isinstance(key, dict) or key is None:
        return key
    path = IBEX / "ibex-suite" / "ibexsolve-reference.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["files"].get(key)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pick", nargs="*", help="run only the systems whose name contains one of these")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per run (default 120)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per row, the fastest kept (default 3)")
    args = ap.parse_args()
    import importlib.util

    have_codac = importlib.util.find_spec("codac") is not None  # never imported here: see run_codac
    if not have_codac:
        print("(codac not installed: `pip install codac==1.5.7` adds the IBEX HC4+Newton rows)")
    print(f"{'system':12} {'known':>5} | {'solver':26} {'clusters':>8} {'cert':>5} {'boxes':>7} "
          f"{'seconds':>8} {'us/box':>7}  status")
    for path, known, ref in SYSTEMS:
        name = path.stem.lower()
        if args.pick and not any(p.lower() in name for p in args.pick):
            continue
        if not path.exists():
            print(f"{name:12} {known:>5} | (missing: {path.relative_to(ROOT.parent)})")
            continue
        try:
            model = load_model(path)
        except Exception as exc:  # a .bch file before the Minibex reader: say so, go on
            print(f"{name:12} {known:>5} | cannot read: {exc}")
            continue
        base = Solver(model.store)
        # builds the tapes and the engine's programs outside the timings
        base.with_options(shave_slices=0, max_boxes=1).solve()
        for label, options in STRATEGIES.items():
            n, cert, boxes, sec, status = run_cuik(base, options, args.timeout, args.repeat)
            print(f"{name:12} {known:>5} | {'cuik ' + label:26} {n:>8} {cert:>5} {boxes:>7} {sec:>8.4f} "
                  f"{1e6 * sec / max(boxes, 1):>7.0f}  {status}", flush=True)
        if have_codac:
            n, boxes, sec, status = in_own_process(run_codac, path, 1e-8, args.timeout, args.repeat)
            print(f"{name:12} {known:>5} | {'ibex HC4+Newton (DFS)':26} {n if n is not None else '-':>8} "
                  f"{'-':>5} {boxes:>7} {sec:>8.4f} {1e6 * sec / max(boxes, 1):>7.0f}  {status}", flush=True)
        r = reference(ref)
        if r:
            cells = r.get("cells")
            cpu = r.get("cpu_s")
            print(f"{name:12} {known:>5} | {'ibexsolve (reference)':26} {r.get('solutions', '-')!s:>8} {'-':>5} "
                  f"{cells if cells is not None else '-':>7} {cpu if cpu is not None else float('nan'):>8.3f} "
                  f"{'':>7}  {r.get('status', 'solved')}")


if __name__ == "__main__":
    main()
