"""Speed of the mechanism front ends: boxes processed and seconds.

- the 3-RPR parallel manipulator in joint form (6 assembly modes) to epsilon 1e-6;
- the PUMA 560's inverse kinematics (8 solutions) to epsilon 1e-8.

Run: ``python benchmarks/bench_mechanisms.py``
"""

from __future__ import annotations

import time
from pathlib import Path

from cuik import solve
from cuik.app.loading import load_model

MODELS = Path(__file__).resolve().parents[1] / "models"

CASES = [
    ("3-RPR joint form", "linkages/3rpr.toml", {"epsilon": 1e-6}, 6),
    ("PUMA 560 IK", "robots/puma560-ik.toml", {"epsilon": 1e-8}, 8),
]


def main() -> None:
    print(f"{'case':<18} {'expect':>6} {'found':>5} {'certified':>9} {'boxes':>7} {'bisect':>7} "
          f"{'compile s':>9} {'solve s':>8}")
    for label, rel, opts, expect in CASES:
        t0 = time.perf_counter()
        model = load_model(MODELS / rel)
        t1 = time.perf_counter()
        result = solve(model.store, **opts)
        t2 = time.perf_counter()
        s = result.stats
        cert = sum(c.certified for c in result.solutions)
        print(f"{label:<18} {expect:>6} {len(result.solutions):>5} {cert:>9} {s['boxes_processed']:>7} "
              f"{s['bisections']:>7} {t1 - t0:>9.2f} {t2 - t1:>8.2f}")


if __name__ == "__main__":
    main()
