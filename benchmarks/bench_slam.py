"""SLAM speed: seconds for the lobby, and time per step on a long simulated drive.

Run ``python benchmarks/bench_slam.py [STEPS]`` (default 1000). Per step is the
online work of one time slice (new links, new cycles, propagation); the
enclosures of every pose and landmark at the end are timed apart. The time per
step must stay flat as the map grows: compare the first and the last hundred.
"""

from __future__ import annotations

import statistics
import sys
import time

from slam.enclosure import report
from slam.online import SlamSession
from slam.simulate import city, lobby


def bench_lobby(repeat: int = 5) -> float:
    sc = lobby(1)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        report(SlamSession.run(sc))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_long(steps: int = 1000, seed: int = 1) -> dict:
    sc = city(seed, steps=steps)
    t0 = time.perf_counter()
    s = SlamSession.run(sc)
    online = time.perf_counter() - t0
    t1 = time.perf_counter()
    report(s)
    final = time.perf_counter() - t1
    per = s.step_seconds
    k = max(1, min(100, len(per) // 5))
    return {"steps": len(per), "cycles": s.cycles, "landmarks": len(sc.landmarks),
            "online_s": online, "enclosures_s": final,
            "median_ms": 1e3 * statistics.median(per), "max_ms": 1e3 * max(per),
            "first_median_ms": 1e3 * statistics.median(per[:k]),
            "last_median_ms": 1e3 * statistics.median(per[-k:]),
            "rejected": len(s.rejected)}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    steps = int(argv[0]) if argv else 1000
    print(f"lobby (8 steps, landmarks and closed loop, all enclosures): {bench_lobby():.3f} s")
    r = bench_long(steps)
    print(f"city, {r['steps']} steps, {r['cycles']} cycles, {r['landmarks']} landmarks: "
          f"online {r['online_s']:.2f} s, final enclosures {r['enclosures_s']:.2f} s")
    print(f"  per step: median {r['median_ms']:.2f} ms, largest {r['max_ms']:.2f} ms; "
          f"median of the first 100 {r['first_median_ms']:.2f} ms, of the last 100 {r['last_median_ms']:.2f} ms")
    print(f"  rejected observations: {r['rejected']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
