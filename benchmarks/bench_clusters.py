"""Clustering and limits: the unit circle at a fine epsilon, and an ellipse under --timeout.

    python benchmarks/bench_clusters.py

Prints, for the unit circle ``x² + y² = 1`` on [-2, 2]² at ε = 0.0005 and 0.001, the
solution boxes, the clusters, the time of the whole solve and of the grouping alone
(sort-and-sweep, :func:`cuik.core.clusters.group_boxes`); then the whole command
``cuik solve ellipse --timeout 3`` (default epsilon, held to epsilon with ``[solve]
manifold = false``: a curve covered by millions of boxes, so the limit must stop it),
wall time included start-up and output.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cuik import ConstraintStore, Solver
from cuik.core.clusters import group_boxes


def circle(epsilon: float) -> None:
    store = ConstraintStore()
    store.add_variable("x", -2, 2)
    store.add_variable("y", -2, 2)
    store.add_equation("x^2 + y^2 = 1")
    t0 = time.perf_counter()
    result = Solver(store, epsilon=epsilon, manifold=False).solve()   # ε-boxes, not certified manifold boxes
    solve_s = time.perf_counter() - t0
    boxes = [m for c in result.solutions for m in c.members]
    t0 = time.perf_counter()
    groups = group_boxes([b[0] for b in boxes], [b[1] for b in boxes])
    group_s = time.perf_counter() - t0
    print(f"circle eps={epsilon:<7g} {len(boxes):>7} solution boxes  {len(groups)} cluster(s)  "
          f"solve {solve_s:.2f} s  grouping {group_s:.3f} s")


ELLIPSE = '''kind = "equations"
name = "ellipse"
equations = ["x^2 + 4*y^2 = 1"]
[variables]
x = [-2, 2]
y = [-2, 2]
[solve]
manifold = false
'''


def ellipse_timeout(timeout: float = 3.0) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ellipse.toml"
        path.write_text(ELLIPSE)
        t0 = time.perf_counter()
        run = subprocess.run([sys.executable, "-m", "cuik", "solve", str(path), "--timeout", str(timeout), "--json"],
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
    print(f"ellipse --timeout {timeout:g}: exit {run.returncode}, whole command {wall:.2f} s "
          f"(bound {timeout + max(2.0, 0.1 * timeout):g} s), stdout {len(run.stdout) // 1024} KiB")


if __name__ == "__main__":
    for eps in (0.001, 0.0005):
        circle(eps)
    ellipse_timeout()
