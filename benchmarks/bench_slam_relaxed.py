"""--outliers q=K against reject, minimal and GTSAM with a Cauchy kernel, on City10000's
first poses with false closures planted (issue 20, items 3 and 4).

Run ``python benchmarks/bench_slam_relaxed.py [--poses 1000] [--counts 1 3 10]
[--kinds gross uniform] [--seed 1] [--threshold 0.2]``. GTSAM is needed for the data
(City10000 is in its wheel's ``Data`` folder; ``--data DIR`` otherwise) and is the
optional peer.

Planted closures (:func:`slam.outliers.inject_false_closures`): ``gross``, two poses at
least 50 steps and 20 m apart measured near the identity (a place taken for another);
``uniform``, two poses at random measured anywhere in ±10 m, ±π; each violates the
truth, with the true closures' bounds.

Columns: the poses whose box holds the ground truth; the median and largest box width
(the larger of x and y); CPU seconds (online and final boxes; q=K: every group's run);
for q=K, the median number of closures a box's proof rests on; the **margin detector**
(:mod:`slam.margin`) on the ``reject`` run: the accepted closures of margin below the
threshold, with the rejected ones, as a detector of the planted closures (precision,
recall); GTSAM: the RMS position error of its robust estimate (no box).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import gtsam_reference as ref  # noqa: E402
from bench_slam_outliers import gtsam_solve, inside, rms  # noqa: E402

from slam.datasets import read_pose_graph  # noqa: E402
from slam.enclosure import report  # noqa: E402
from slam.margin import margins  # noqa: E402
from slam.online import SlamSession  # noqa: E402
from slam.outliers import inject_false_closures, rejected_keys, run_minimal, scores  # noqa: E402
from slam.relaxed import run_relaxed  # noqa: E402


def widths(poses):
    w = [max(b[1][0] - b[0][0], b[1][1] - b[0][1]) for _, b in poses]
    return float(np.median(w)), float(max(w))


def row(name, method, poses, truth, seconds, note=""):
    med, big = widths(poses)
    r = {"data": name, "method": method, "truth": f"{inside(poses, truth)}/{len(poses)}",
         "width": f"{med:.0f} / {big:.0f}", "seconds": seconds, "note": note}
    print(r, flush=True)
    return r


def case(name, bad, planted, truth, gtsam, threshold, q):
    rows = []
    t0 = time.process_time()
    s = SlamSession.run(bad)
    poses, _ = report(s)
    sec = time.process_time() - t0
    rej = {k for k in rejected_keys(s) if k[0] == "closure"}
    flagged = rej | {k for k, m in margins(s).items() if m < threshold}
    p, r = scores(flagged, planted)
    pr, rr = scores(rej, planted)
    ms = margins(s)
    acc_false = sorted(round(ms[k], 2) for k in planted if k in ms)
    rows.append(row(name, "cuik reject", poses, truth, sec,
                    f"rejected {len(rej)} (precision {pr:.2f}, recall {rr:.2f}); margin < {threshold} "
                    f"with the rejected: precision {p:.2f}, recall {r:.2f}; margins of the false ones "
                    f"accepted: {acc_false}"))
    t0 = time.process_time()
    s = run_minimal(bad)
    poses, _ = report(s)
    sec = time.process_time() - t0
    rej = {k for k in rejected_keys(s) if k[0] == "closure"}
    pm, rm = scores(rej, planted)
    rows.append(row(name, "cuik minimal", poses, truth, sec,
                    f"rejected {len(rej)} (precision {pm:.2f}, recall {rm:.2f})"))
    t0 = time.process_time()
    rel = run_relaxed(bad, q)
    sec = time.process_time() - t0
    rest = int(np.median(list(rel.rests_on.values())))
    rows.append(row(name, f"cuik q={q}", rel.poses, truth, sec,
                    f"{len(rel.groups)} groups, {rel.refuted} refuted; a box rests on {rest} closures (median)"
                    + ("; assumption refuted" if rel.assumption_refuted else "")))
    if gtsam is not None:
        est, sec, out = gtsam_solve(gtsam, bad, kernel="cauchy", k=3.0)
        sc_p, sc_r = scores({k for k in out if k[0] == "closure"}, planted)
        r = {"data": name, "method": "GTSAM LM, Cauchy", "truth": f"RMS error {rms(est, truth):.2f} m",
             "width": "-", "seconds": sec, "note": f"χ² gate: precision {sc_p:.2f}, recall {sc_r:.2f}"}
        print(r, flush=True)
        rows.append(r)
    return rows


def table(rows) -> str:
    lines = ["| data | method | truth in every box | width median / largest m | CPU s | |", "|" + "---|" * 6]
    lines += [f"| {r['data']} | {r['method']} | {r['truth']} | {r['width']} | {r['seconds']:.1f} | {r['note']} |"
              for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--counts", type=int, nargs="*", default=[1, 3, 10])
    ap.add_argument("--kinds", nargs="*", default=["gross", "uniform"], choices=["gross", "uniform"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threshold", type=float, default=0.2)
    ap.add_argument("--data", type=Path, help="GTSAM's Data folder (default: the installed wheel's)")
    args = ap.parse_args(argv)
    gtsam = ref.gtsam_or_none()
    data = args.data or (Path(gtsam.__file__).parent / "Data" if gtsam is not None else None)
    if data is None:
        raise SystemExit("City10000 needs GTSAM's Data folder: pip install gtsam, or --data DIR")
    sc = read_pose_graph(data / "T1_city10000_04.txt", max_poses=args.poses)
    truth = ref.read_truth(data / "ISAM2_GT_city10000.txt", len(sc.steps))
    rows = []
    t0 = time.process_time()
    s = SlamSession.run(sc)
    poses, _ = report(s)
    rows.append(row(f"city {args.poses}, clean", "cuik reject", poses, truth, time.process_time() - t0))
    for kind in args.kinds:
        for count in args.counts:
            bad, planted = inject_false_closures(sc, count, seed=args.seed, truth=truth, kind=kind)
            rows += case(f"city {args.poses}, {count} {kind}", bad, planted, truth, gtsam, args.threshold, count)
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
