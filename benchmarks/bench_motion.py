"""Timings of issue 22's commands: ``cuik singular``, ``cuik plan`` and ``--animate``.

Run from the repository's root::

    python benchmarks/bench_motion.py            # the table
    python benchmarks/bench_motion.py --figures  # also the pictures of docs/mechanisms.md
    python benchmarks/bench_motion.py --five-bar # only the five-bar's rows (two dof; with --figures:
                                                 # its whole singular set, about 10 CPU minutes)

Each row is one call of the library function the command runs (wall seconds, the
process's CPU seconds beside them: on a shared machine the two differ), with what it
found. The pictures are written to ``docs/img/``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cuik import SolverOptions, solve  # noqa: E402
from cuik.app.loading import load_model  # noqa: E402

LINKAGES = ROOT / "models" / "linkages"


def timed(fn, *args, **kwargs):
    """Call ``fn(*args, **kwargs)``: ``(its result, wall seconds, CPU seconds of the
    process)`` (``bench_workspace.py`` times with it too)."""
    t, c = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t, time.process_time() - c


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figures", action="store_true", help="also write the pictures of docs/mechanisms.md")
    parser.add_argument("--five-bar", action="store_true", help="only the five-bar's rows (two degrees of freedom)")
    args = parser.parse_args(argv)
    rows = five_bar_rows(args.figures)
    if not args.five_bar:
        rows = one_dof_rows(args) + rows
    width = max(len(r[0]) for r in rows)
    print(f"{'case':<{width}}  {'wall s':>7}  {'cpu s':>6}  found")
    for case, found, wall, cpu in rows:
        print(f"{case:<{width}}  {wall:7.2f}  {cpu:6.2f}  {found}")
    return 0


def five_bar_rows(figures: bool) -> list:
    """The five-bar (two dof, :mod:`mechanisms.surface`): each row solves from the box of the
    inputs' limits, the other joints free."""
    from cuik import Solver
    from mechanisms.singular import singular
    from mechanisms.singular_cli import plot_surface
    from mechanisms.surface import plan_surface
    from tests.helpers import five_bar as fb

    model = load_model(LINKAGES / "five-bar.toml")
    store = model.store
    rows = []

    def box(a, b):
        lo, hi = (np.array(v, dtype=float) for v in store.initial_box())
        lo[[0, 4]], hi[[0, 4]] = a, b
        return lo, hi

    for a, b in ((1.2, 1.6), (2.0, 2.2)):
        s, wall, cpu = timed(singular, store, "output", (0, 4), SolverOptions(), initial=box(a, b))
        signs = [r.sign for r in s.regular]
        rows.append((f"singular, five-bar, inputs O1,O5 in [{a}, {b}]^2",
                     f"{len(s.points)} singular boxes ({sum(p.certified for p in s.points)} certified), "
                     f"{signs.count(1)} + {signs.count(-1)} boxes off the set, {len(s.undecided)} undecided"
                     + (" (none, proved)" if s.status == "infeasible" else ""), wall, cpu))
    for (a, b), start, goal, avoid in (((1.2, 1.6), (1.3, 1.35, 1), (1.5, 1.45, 1), False),
                                        ((1.2, 1.6), (1.3, 1.35, 1), (1.5, 1.45, -1), False),
                                        ((2.0, 2.2), (2.03, 2.03, 1), (2.05, 2.08, -1), False),
                                        ((2.0, 2.2), (2.03, 2.03, 1), (2.05, 2.08, -1), True),
                                        ((2.0, 2.2), (2.02, 2.04, 1), (2.08, 2.03, 1), True)):
        def run(a=a, b=b, start=start, goal=goal, avoid=avoid):
            limits = box(a, b)
            result = Solver(store).solve(initial=limits)
            return plan_surface(store, result, fb.configuration(*start), fb.configuration(*goal), limits=limits,
                                avoid_singular=avoid, inputs=(0, 4) if avoid else ())

        p, wall, cpu = timed(run)
        mode = {1: "+", -1: "-"}
        rows.append((f"plan, five-bar, [{a}, {b}]^2, mode {mode[start[2]]} to {mode[goal[2]]}"
                     + (", no output singularity" if avoid else ""),
                     p.verdict + (f", {len(p.points)} configurations over {p.stats['boxes_on_path']} boxes "
                                  f"({p.stats['nodes']} nodes, {p.stats['edges']} joins)"
                                  if p.verdict == "path" else ""), wall, cpu))
    if figures:
        s, wall, cpu = timed(singular, store, "output", (0, 4), SolverOptions())
        signs = [r.sign for r in s.regular]
        rows.append(("singular, five-bar, inputs O1,O5, the whole torus",
                     f"{len(s.points)} singular boxes ({sum(p.certified for p in s.points)} certified) in "
                     f"{s.stats['singular_clusters']} clusters, cover {s.stats['cover_boxes']} boxes, "
                     f"{signs.count(1)} + {signs.count(-1)} off the set, {len(s.undecided)} undecided", wall, cpu))
        plot_surface(model, s, ROOT / "docs/img/five-bar-singular.png", (0, 4))
    return rows


def one_dof_rows(args) -> list:
    """The one-dof mechanisms and the 3-RPR."""
    from mechanisms.animate import animate
    from mechanisms.parallel import PlanarParallel
    from mechanisms.plan import plan
    from mechanisms.plan_cli import configuration, parse_values
    from mechanisms.singular import singular
    from mechanisms.singular_cli import analyse_parallel, plot_curve, plot_parallel
    from mechanisms.trace import trace

    rows = []
    cp = load_model(LINKAGES / "four-bar-change-point.toml")
    opts = SolverOptions(**cp.solve_options)
    for kind, drive in (("loop", None), ("output", 0)):
        s, wall, cpu = timed(singular, cp.store, kind, drive, opts)
        rows.append((f"singular, change-point four-bar, {kind}" + (" (input O2)" if drive == 0 else ""),
                     f"{len(s.points)} singular boxes ({sum(p.certified for p in s.points)} certified), "
                     f"{len(s.regular)} boxes off the set, {len(s.undecided)} undecided", wall, cpu))
        if args.figures and kind == "output":
            plot_curve(cp, s, ROOT / "docs/img/four-bar-change-point-singular.png", (0, 3))
    rpr = load_model(LINKAGES / "3rpr.toml")
    for res in (32, 48, 64):
        par = PlanarParallel.from_file(LINKAGES / "3rpr.toml")
        info, wall, cpu = timed(analyse_parallel, rpr, par, (1.0, 40.0), res)
        verdicts = [cn.verdict for _, _, cn in info["links"]]
        rows.append((f"singular, 3-RPR, pose grid {res}^3 (legs 1-40)",
                     f"{verdicts.count('path')} of {len(verdicts)} same-sign mode pairs joined, "
                     f"{verdicts.count('separated')} separated", wall, cpu))
        if args.figures and res == 48:
            plot_parallel(rpr, par, info, ROOT / "docs/img/3rpr-singular.png")
    for name in ("four-bar-curve", "four-bar-double-crank", "four-bar-double-rocker", "four-bar-triple-rocker",
                 "four-bar-change-point"):
        model = load_model(LINKAGES / f"{name}.toml")
        store = model.store
        o = SolverOptions(**model.solve_options)

        def run(store, model, o):
            a = configuration(store, parse_values("O2=0.5,B=1", store.names, "--from"), "--from", o)
            b = configuration(store, parse_values("O2=0.5,B=-1", store.names, "--to"), "--to", o)
            result = solve(store, **model.solve_options)
            curve = trace(store, result)
            return plan(store, result, curve, a, b)

        p, wall, cpu = timed(run, store, model, o)
        rows.append((f"plan, {name}, the two modes at O2 = 0.5", f"{p.verdict}" + (
            f", {len(p.points)} configurations" if p.verdict == "path" else ""), wall, cpu))
    model = load_model(LINKAGES / "four-bar-curve.toml")
    store = model.store
    result = solve(store, **model.solve_options)
    curve = trace(store, result)
    branch = curve.branches[0].points
    out = (ROOT / "docs/img/four-bar-curve-branch.gif" if args.figures
           else Path(tempfile.gettempdir()) / "bench-motion.gif")
    anim, wall, cpu = timed(animate, model.extra["mechanism"], branch, out, title="four-bar-curve: branch 1",
                            trail=("coupler", np.array([1.75, 1.0, 0.0])))
    rows.append(("animate, four-bar-curve branch 1 (.gif)", f"{len(anim.configurations)} frames", wall, cpu))
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
