"""cuik on GTSAM's datasets, read directly, beside GTSAM on the same measurements.

Run ``python benchmarks/bench_slam_datasets.py [NAME ...] [--data DIR]`` (names:
``city1k``, ``city3k``, ``w100``, ``victoria1k``, ``city10k``, ``victoria``;
default all). ``DIR`` is GTSAM's
``Data`` folder (default: the installed wheel's). GTSAM is optional
(``pip install gtsam``): without it the datasets cannot be found unless
``--data`` is given, and only cuik's figures are printed.

For each dataset: poses and edges, cuik's online CPU seconds and the final
enclosures' (all poses and landmarks), the per-step median and largest (wall
clock), the median and largest pose-box width (the larger of x and y) against
GTSAM's ±3σ marginal extent, the median θ width (at most 2π: a wider box says nothing) against GTSAM's, and
containment: GTSAM's batch LM estimate (and City10000's ground truth) in every
cuik box. GTSAM solves the same measurements, each a Gaussian with
σ = bound / 3 (:mod:`gtsam_reference`); an estimate within every bound must lie
in every cuik box.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import gtsam_reference as ref  # noqa: E402

from slam.datasets import read_pose_graph  # noqa: E402
from slam.enclosure import contains, report  # noqa: E402
from slam.online import SlamSession  # noqa: E402

#: name -> (file in GTSAM's Data folder, poses read, ground-truth file or None)
DATASETS = {
    "city1k": ("T1_city10000_04.txt", 1000, "ISAM2_GT_city10000.txt"),
    "city3k": ("T1_city10000_04.txt", 3000, "ISAM2_GT_city10000.txt"),
    "w100": ("w100.graph", None, None),
    "victoria1k": ("victoria_park.txt", 1000, None),
    "city10k": ("T1_city10000_04.txt", 10000, "ISAM2_GT_city10000.txt"),
    "victoria": ("victoria_park.txt", None, None),
}


def gtsam_data() -> Path | None:
    gtsam = ref.gtsam_or_none()
    return None if gtsam is None else Path(gtsam.__file__).parent / "Data"


def _width(box):
    lo, hi = box
    return max(hi[0] - lo[0], hi[1] - lo[1])


def run(name: str, data: Path, marginals: bool = True) -> dict:
    file, steps, truth_file = DATASETS[name]
    sc = read_pose_graph(data / file, max_poses=steps)
    edges = sum((st.odometry is not None) + len(st.closures) for st in sc.steps)
    closures = edges - (len(sc.steps) - 1)        # the edges that close a loop
    t0 = time.process_time()
    s = SlamSession.run(sc)
    online = time.process_time() - t0
    t1 = time.process_time()
    poses, lms = report(s)
    final = time.process_time() - t1
    out_deciles = deciles(sc, s.step_seconds)
    widths = [_width(b) for _, b in poses[1:]]
    thetas = [min(b[1][2] - b[0][2], 2 * math.pi) for _, b in poses[1:]]   # wider than a turn: nothing known
    out = {"name": name, "poses": len(sc.steps), "edges": edges, "closures": closures,
           "sightings": sum(len(st.observations) for st in sc.steps), "cycles": s.cycles,
           "rejected": len(s.rejected), "online_s": online, "final_s": final,
           "step_median_ms": 1e3 * statistics.median(s.step_seconds), "step_max_ms": 1e3 * max(s.step_seconds),
           "width_median": statistics.median(widths), "width_max": max(widths),
           "theta_median": statistics.median(thetas), "deciles": out_deciles}
    if ref.gtsam_or_none() is not None:
        g = ref.solve(sc, 3.0, marginals=marginals, isam2=marginals)
        out.update({"gtsam_lm_s": g["seconds"], "feasible": g["max_residual_ratio"]})
        if marginals:
            mw = g["marginal_widths"][1:]
            out.update({"isam2_s": g["isam2_seconds"],
                        "gtsam_width_median": statistics.median(mw), "gtsam_width_max": max(mw),
                        "gtsam_theta_median": statistics.median(g["marginal_theta_widths"][1:])})
        inside = sum(contains(b, g["poses"][int(n) - 1], 1e-12 if n == "1" else 0.0) for n, b in poses)
        inside += sum(contains(b, g["landmarks"][n]) for n, b in lms)
        out["lm_inside"] = f"{inside}/{len(poses) + len(lms)}"
        if truth_file:
            truth = ref.read_truth(data / truth_file, len(sc.steps))
            ok = sum(contains(b, truth[int(n) - 1], 1e-12 if n == "1" else 0.0) for n, b in poses)
            out["truth_inside"] = f"{ok}/{len(poses)}"
    return out


def deciles(sc, step_seconds) -> list[dict]:
    """The online cost through the run, in tenths of its steps: the median of the
    steps without a loop closure and with exactly one, and the time of the steps that close loops, per closure.
    (On City10000 the median of all steps grows because the later steps close more
    loops, not because a closure costs more in a bigger map.)"""
    n = len(step_seconds)
    rows = []
    for a in range(0, n, max(n // 10, 1)):
        b = min(n, a + max(n // 10, 1))
        sec = step_seconds[a:b]
        closes = [len(st.closures) + len(st.observations) for st in sc.steps[a:b]]
        none = [t for t, k in zip(sec, closes) if k == 0]
        one = [t for t, k in zip(sec, closes) if k == 1]
        rows.append({"steps": f"{a + 1}-{b}", "closures": sum(closes),
                     "none_ms": 1e3 * statistics.median(none) if none else math.nan,
                     "one_ms": 1e3 * statistics.median(one) if one else math.nan,
                     "per_closure_ms": (1e3 * sum(t for t, k in zip(sec, closes) if k) / sum(closes)
                                        if sum(closes) else math.nan)})
    return rows


def decile_table(r: dict) -> str:
    lines = [f"{r['name']}: online cost through the run",
             "| steps | closures and sightings | median step ms, none / one | ms per closure |", "|---|---|---|---|"]
    for d in r["deciles"]:
        lines.append(f"| {d['steps']} | {d['closures']} | {d['none_ms']:.3f} / {d['one_ms']:.2f} | "
                     f"{d['per_closure_ms']:.2f} |")
    return "\n".join(lines)


def table(rows: list[dict]) -> str:
    head = ("| data | poses / edges (closures, sightings) | cuik online s | cuik final s | per step median / "
            "largest ms | pose width median / largest m (GTSAM ±3σ) | θ width median rad (GTSAM) | "
            "GTSAM LM s / iSAM2 s | LM within bounds (max residual/bound) | LM in every box | truth in every box |")
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        g = "gtsam_width_median" in r
        lines.append(
            f"| {r['name']} | {r['poses']} / {r['edges']} ({r['closures']}, {r['sightings']}) | {r['online_s']:.1f} | "
            f"{r['final_s']:.1f} | {r['step_median_ms']:.2f} / {r['step_max_ms']:.0f} | "
            f"{r['width_median']:.1f} / {r['width_max']:.1f}"
            + (f" ({r['gtsam_width_median']:.1f} / {r['gtsam_width_max']:.1f})" if g else "") + " | "
            f"{r['theta_median']:.2f}" + (f" ({r['gtsam_theta_median']:.2f})" if g else "") + " | "
            + (f"{r['gtsam_lm_s']:.3f} / {r['isam2_s']:.2f} | " if g else
               (f"{r['gtsam_lm_s']:.3f} / - | " if "gtsam_lm_s" in r else "- | "))
            + (f"{r['feasible']:.2f} | {r['lm_inside']} | {r.get('truth_inside', '-')} |" if "lm_inside" in r
               else "- | - | - |"))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help=f"datasets (default all): {', '.join(DATASETS)}")
    ap.add_argument("--data", type=Path, help="GTSAM's Data folder (default: the installed wheel's)")
    ap.add_argument("--no-marginals", action="store_true",
                    help="GTSAM's LM estimate only, without its marginals and iSAM2 (they take most of an hour "
                         "on City10000's 10,000 poses)")
    args = ap.parse_args(argv)
    for n in args.names:
        if n not in DATASETS:
            ap.error(f"unknown dataset {n!r}; datasets: {', '.join(DATASETS)}")
    data = args.data or gtsam_data()
    if ref.gtsam_or_none() is None:
        print("gtsam is not installed (pip install gtsam): only cuik's figures"
              + ("" if args.data else "; give --data DIR with the datasets"))
        if data is None:
            return 1
    rows = []
    for name in args.names or list(DATASETS):
        r = run(name, data, marginals=not args.no_marginals)
        rows.append(r)
        print({k: v for k, v in r.items() if k != "deciles"}, flush=True)
    print(table(rows))
    for r in rows:
        print()
        print(decile_table(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
