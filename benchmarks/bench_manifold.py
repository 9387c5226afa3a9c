"""Curves and surfaces at the default settings: certified manifold boxes (issue 13).

    python benchmarks/bench_manifold.py            # the figures of the table in docs/engine.md
    python benchmarks/bench_manifold.py --figures  # also the pictures of docs/img (the five-bar takes minutes)

For each set it prints the boxes processed, the certified manifold boxes, the boxes
left at epsilon (boundary, unknown) and the seconds of the solve, measured after a
first small solve has built the store's programs (that is not counted).
With ``--figures`` it draws ``docs/img/torus-cover.png`` (the centres of the torus's
certified boxes), ``docs/img/five-bar-surface.png`` (the configuration surface of a
five-bar, two degrees of freedom) and the traces of the Grashof four-bars
(``docs/img/four-bar-*-trace.png``, through ``cuik trace``).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cuik import ConstraintStore, Solver
from cuik.app.loading import load_model

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"

SETS = [
    ("circle", ["x^2 + y^2 = 1"], {"x": (-2, 2), "y": (-2, 2)}),
    ("ellipse", ["x^2 + 4*y^2 = 1"], {"x": (-2, 2), "y": (-2, 2)}),
    ("sphere", ["x^2 + y^2 + z^2 = 1"], {"x": (-2, 2), "y": (-2, 2), "z": (-2, 2)}),
    ("torus", ["(sqrt(x^2 + y^2) - 2)^2 + z^2 = 1"], {"x": (-4, 4), "y": (-4, 4), "z": (-2, 2)}),
]
LINKAGES = ["four-bar-curve", "four-bar-double-crank", "four-bar-double-rocker", "four-bar-triple-rocker",
            "four-bar-change-point"]


def store_of(equations, variables) -> ConstraintStore:
    store = ConstraintStore()
    for name, (lo, hi) in variables.items():
        store.add_variable(name, lo, hi)
    for e in equations:
        store.add_equation(e)
    return store


def row(name, result, seconds) -> None:
    s = result.stats
    print(f"{name:<24} {s['boxes_processed']:>7} boxes  {len(result.manifold):>6} manifold  "
          f"{len(result.boundary):>4} boundary  {len(result.unknown):>5} unknown  {seconds:6.2f} s")


def measure() -> dict:
    Solver(store_of(*SETS[0][1:]), max_boxes=4).solve()   # a first solve, not counted
    results = {}
    for name, eqs, variables in SETS:
        store = store_of(eqs, variables)
        t0 = time.perf_counter()
        results[name] = Solver(store).solve()
        row(name, results[name], time.perf_counter() - t0)
    for name in LINKAGES:
        model = load_model(ROOT / "models" / "linkages" / f"{name}.toml")
        t0 = time.perf_counter()
        result = Solver(model.store, **model.solve_options).solve()
        eps = model.solve_options.get("epsilon", 1e-8)
        row(f"{name} (eps {eps:g})", result, time.perf_counter() - t0)
    return results


def torus_figure(result) -> None:
    from cuik.app.plotting import pyplot, save_figure

    plt = pyplot()
    c = np.array([0.5 * (b.lo + b.hi) for b in result.manifold])
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(c[:, 0], c[:, 1], c[:, 2], s=2, c=c[:, 2], cmap="viridis")
    ax.set_box_aspect((8, 8, 3))
    ax.set_title(f"(√(x²+y²) - 2)² + z² = 1: the centres of its {len(c)} certified boxes", fontsize=9)
    save_figure(fig, IMG / "torus-cover.png")


def five_bar_figure() -> None:
    from cuik.app.plotting import pyplot, save_figure

    model = load_model(ROOT / "models" / "linkages" / "five-bar.toml")
    t0 = time.perf_counter()
    result = Solver(model.store).solve()
    row("five-bar (2 dof)", result, time.perf_counter() - t0)
    names = model.store.names
    i, j, k = names.index("O1"), names.index("O5"), names.index("A")
    plt = pyplot()
    fig = plt.figure(figsize=(12, 5.2))
    ax = fig.add_subplot(1, 2, 1)
    for b in result.manifold:
        ax.add_patch(plt.Rectangle((b.lo[i], b.lo[j]), b.hi[i] - b.lo[i], b.hi[j] - b.lo[j],
                                   fc="C0", ec="none", alpha=0.25))
    ax.set_xlim(-np.pi, np.pi)
    ax.set_ylim(-np.pi, np.pi)
    ax.set_xlabel("O1")
    ax.set_ylabel("O5")
    ax.set_title("the certified boxes on the plane of the ground joints:\nthe inputs at which the five-bar assembles",
                 fontsize=9)
    c = np.array([0.5 * (b.lo + b.hi) for b in result.manifold])
    c = (c + np.pi) % (2 * np.pi) - np.pi
    bx = fig.add_subplot(1, 2, 2, projection="3d")
    bx.scatter(c[:, i], c[:, j], c[:, k], s=0.3, c=c[:, names.index("C")], cmap="twilight")
    bx.set_xlabel("O1")
    bx.set_ylabel("O5")
    bx.set_zlabel("A")
    bx.set_title(f"the configuration surface: centres of its {len(result.manifold)} certified boxes\n"
                 "on (O1, O5, A), coloured by C", fontsize=9)
    fig.tight_layout()
    save_figure(fig, IMG / "five-bar-surface.png")


def trace_figures() -> None:
    for name, joints, point in [("four-bar-curve", "O2,O4", "coupler:1.75,1.0"),
                                ("four-bar-change-point", "O2,O4", "coupler:0.75,0.5"),
                                ("four-bar-triple-rocker", "O2,O4", "coupler:1.5,0.8")]:
        out = IMG / f"{name}-trace.png"
        subprocess.run([sys.executable, "-m", "cuik", "trace", str(ROOT / "models" / "linkages" / f"{name}.toml"),
                        "--plot", str(out), "--joints", joints, "--point", point], check=True, cwd=ROOT)


if __name__ == "__main__":
    results = measure()
    if "--figures" in sys.argv[1:]:
        torus_figure(results["torus"])
        trace_figures()
        five_bar_figure()
