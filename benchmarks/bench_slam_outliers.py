"""Wrong loop closures and a wrong odometry hypothesis, planted: cuik's two outlier
modes beside GTSAM with a robust kernel.

Run ``python benchmarks/bench_slam_outliers.py [--poses N] [--counts 1 10 100]
[--seed S] [--data DIR] [--datasets city manhattan] [--kernel cauchy|huber]`` (defaults:
1,000 poses, 1, 10 and 100 false closures, seed 1, both datasets, Cauchy). GTSAM is
optional (``pip install gtsam``; City10000 is in its wheel's ``Data`` folder): without
it only the Manhattan data and cuik's columns are run.

Data (each with its truth):

``city``
    The first N poses of GTSAM's City10000 (``T1_city10000_04.txt``, ground truth
    ``ISAM2_GT_city10000.txt``; bounds ±3σ of GTSAM's noise model).
``manhattan``
    cuik's simulated drive through a grid of blocks with a closure at every
    revisit of a place (``slam.simulate.city(closures=True)``, landmarks off: a
    Manhattan-style pose graph; errors uniform inside the bounds, so the truth is
    feasible).

Cases: ``k`` false closures planted at random (:func:`slam.outliers.inject_false_closures`:
two poses at random, a measurement drawn uniformly in ±10 m and ±π that the truth
violates), and, on City10000, **the wrong hypothesis as odometry**: every ambiguous
edge of the cut (two hypotheses in the file, the second always wrong against the
ground truth) read with its wrong hypothesis first.

Columns, for each method:

* precision and recall of the rejections against the planted measurements
  (closures; in the odometry case, the wrong hypotheses). cuik ``reject`` drops the
  newest link of each contradiction and reads one hypothesis (so can never drop a
  wrong odometry); cuik ``minimal`` drops the smallest set (:mod:`slam.outliers`,
  weighing both hypotheses). GTSAM's "rejections" are the robust factors whose
  residual at its estimate fails the χ² test at 99.73 % (whitened squared
  residual above 14.16, three degrees of freedom; the robust kernel on every
  closure and hypothesis, the odometry Gaussian; σ = bound / 3 on City10000, whose
  bounds are ±3σ of its noise model, and bound / √3 on the simulated data, whose
  errors are uniform in the bounds).
* truth in every box: the poses whose box holds the ground truth (cuik); and the
  poses whose box holds GTSAM's estimate of the clean data (Levenberg-Marquardt on the
  measurements without the planted ones, a point of their bounded feasible set when
  it is within every bound, "LM within bounds").
* GTSAM: the RMS position error of its robust estimate against the truth (a point
  estimate has no box), and its CPU seconds.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import gtsam_reference as ref  # noqa: E402

from slam.datasets import read_pose_graph  # noqa: E402
from slam.enclosure import contains, report  # noqa: E402
from slam.online import SlamSession, link_key  # noqa: E402
from slam.outliers import inject_false_closures, rejected_keys, run_minimal, scores  # noqa: E402
from slam.simulate import city, compose, relative  # noqa: E402

#: a robust factor is rejected by GTSAM when its whitened squared residual exceeds the χ²
#: quantile of 3 degrees of freedom at 99.73 % (the probability of ±3σ: Mahalanobis gating)
CHI2_GATE = 14.156

#: GTSAM's σ on the simulated data is bound / √3, the deviation of its uniform errors
UNIFORM_K = math.sqrt(3.0)


def load(name: str, poses: int, data: Path | None, seed: int):
    """``(scenario, truth poses, session options, k)`` of a dataset: GTSAM's σ is bound / k
    (City10000's bounds are 3σ of its noise model; the simulator's errors are uniform
    in the bounds, of deviation bound / √3)."""
    if name == "manhattan":
        sc = city(seed, steps=poses, closures=True)
        for st in sc.steps:            # a pose graph: the closures only
            st.observations = []
        sc.truth.landmarks = {}
        return sc, sc.truth.poses, {}, UNIFORM_K
    if data is None:
        raise SystemExit("city needs GTSAM's Data folder: pip install gtsam, or --data DIR")
    sc = read_pose_graph(data / "T1_city10000_04.txt", max_poses=poses)
    return sc, ref.read_truth(data / "ISAM2_GT_city10000.txt", len(sc.steps)), {}, 3.0


def swap_hypotheses(sc):
    """A copy whose ambiguous odometry reads its second (wrong) hypothesis first; the keys
    of the wrong hypotheses, now first."""
    out = copy.deepcopy(sc)
    planted = set()
    for k, st in enumerate(out.steps, start=1):
        if st.hypotheses and st.odometry is not None:
            st.odometry, st.hypotheses = st.hypotheses[0], [st.odometry] + st.hypotheses[1:]
            planted.add(link_key("odometry", k, 0))
    return out, planted


# -- GTSAM with a robust kernel -------------------------------------------------------------

def _links(sc, hypotheses: bool):
    """``(a, b, z, bound, key, robust)`` of every pose-pose link (steps from 1)."""
    for k, st in enumerate(sc.steps, start=1):
        if st.odometry is not None:
            amb = hypotheses and bool(st.hypotheses)
            noise = st.odometry_noise or sc.odometry_noise
            yield k - 1, k, st.odometry, noise, link_key("odometry", k, 0), amb
            if amb:
                for h, z in enumerate(st.hypotheses, start=1):
                    yield k - 1, k, z, noise, link_key("odometry", k, h), True
        for i, c in enumerate(st.closures):
            a, b = (k, c.other) if c.outgoing else (c.other, k)
            yield a, b, c.pose, c.noise, link_key("closure", k, i), True


def gtsam_solve(gtsam, sc, *, kernel: str | None, hypotheses: bool = False, k: float = 3.0):
    """GTSAM's LM estimate (poses by step, CPU seconds, the keys of the robust factors whose
    residual exceeds the bound). ``kernel`` None: every factor Gaussian."""
    X = gtsam.symbol_shorthand.X
    graph, initial = gtsam.NonlinearFactorGraph(), gtsam.Values()
    graph.add(gtsam.PriorFactorPose2(X(1), gtsam.Pose2(0, 0, 0), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)))
    est = {1: (0.0, 0.0, 0.0)}
    initial.insert(X(1), gtsam.Pose2(0, 0, 0))
    robust = []
    for a, b, z, bound, key, is_robust in _links(sc, hypotheses):
        base = gtsam.noiseModel.Diagonal.Sigmas(np.array([max(x / k, 1e-9) for x in bound]))
        noise = base
        if kernel is not None and is_robust:
            m = gtsam.noiseModel.mEstimator
            est_kernel = m.Cauchy.Create(1.0) if kernel == "cauchy" else m.Huber.Create(1.345)
            noise = gtsam.noiseModel.Robust.Create(est_kernel, base)
            robust.append((a, b, z, bound, key))
        graph.add(gtsam.BetweenFactorPose2(X(a), X(b), gtsam.Pose2(*z), noise))
        later = max(a, b)
        if later not in est:       # the first link of a pose gives its initial guess
            est[later] = compose(est[a], z) if b == later else compose(est[b], relative(z, (0.0, 0.0, 0.0)))
            initial.insert(X(later), gtsam.Pose2(*est[later]))
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(200)
    t0 = time.process_time()
    result = gtsam.LevenbergMarquardtOptimizer(graph, initial, params).optimize()
    seconds = time.process_time() - t0
    poses = [[result.atPose2(X(j)).x(), result.atPose2(X(j)).y(), result.atPose2(X(j)).theta()]
             for j in range(1, len(sc.steps) + 1)]
    out = set()
    for a, b, z, bound, key in robust:
        r = relative(poses[a - 1], poses[b - 1])
        d = (r[0] - z[0], r[1] - z[1], math.remainder(r[2] - z[2], 2 * math.pi))
        if sum((e * k / bd) ** 2 for e, bd in zip(d, bound)) > CHI2_GATE:
            out.add(key)
    return poses, seconds, out


def rms(poses, truth) -> float:
    return float(np.sqrt(np.mean([(p[0] - t[0]) ** 2 + (p[1] - t[1]) ** 2 for p, t in zip(poses, truth)])))


# -- cuik ---------------------------------------------------------------------------------------

def cuik(sc, mode: str, options: dict):
    t0 = time.process_time()
    s = SlamSession.run(sc, **options) if mode == "reject" else run_minimal(sc, **options)
    online = time.process_time() - t0
    t1 = time.process_time()
    poses, _ = report(s)
    return s, poses, online, time.process_time() - t1


def inside(poses, points) -> int:
    return sum(contains(b, points[int(n) - 1], 1e-9) for n, b in poses)


def decidable(planted: set, conflicts) -> set:
    """The planted hypotheses in a conflict with something else than their twin
    hypothesis: those the measurements can tell wrong. (A hypothesis in no other
    conflict is as consistent with the data as its twin: no method can tell which.)"""
    def twins(c):
        return len(c) == 2 and all(k[0] == "odometry" for k in c) and len({k[1] for k in c}) == 1
    return {k for k in planted if any(k in c and not twins(c) for c in conflicts)}


def case(name, sc, truth, options, bad, planted, clean_lm, gtsam, kernel, hypotheses, k):
    rows = []
    closures_only = all(k[0] == "closure" for k in planted)
    for mode in ("reject", "minimal"):
        s, poses, online, final = cuik(bad, mode, options)
        rk = rejected_keys(s)
        scored = {k for k in rk if k[0] == "closure"} if closures_only else rk
        p, r = scores(scored, planted)
        extra = ""
        if mode == "minimal":
            res = s.resolution
            wrong_h = {k for k in rk if k[0] == "odometry" and k[2] >= 1} if closures_only else set()
            extra = f"{res.rounds} runs, {len(res.conflicts)} conflicts" + \
                (f", {len(wrong_h)} wrong hypotheses dropped" if wrong_h else "")
            if res.undecided:
                extra += f"; {len({k[1] for k in res.undecided})} ambiguous odometries undecided (hull kept)"
            if not closures_only:   # which wrong hypotheses the data contradicts at all
                seen = decidable(planted, res.conflicts)
                extra += f"; {len(seen)} contradicted by a closure, {len(seen & rk)} of them dropped"
        rows.append({"data": name, "method": f"cuik {mode}", "rejected": len(scored), "precision": p, "recall": r,
                     "truth": f"{inside(poses, truth)}/{len(poses)}",
                     "lm": "-" if clean_lm is None else f"{inside(poses, clean_lm)}/{len(poses)}",
                     "seconds": online + final, "note": extra})
        print(rows[-1], flush=True)
    if gtsam is not None:
        poses, seconds, out = gtsam_solve(gtsam, bad, kernel=kernel, hypotheses=hypotheses, k=k)
        scored = {k for k in out if k[0] == "closure"} if closures_only else out
        p, r = scores(scored, planted)
        rows.append({"data": name, "method": f"GTSAM LM, {kernel}", "rejected": len(scored), "precision": p,
                     "recall": r, "truth": f"RMS error {rms(poses, truth):.2f} m", "lm": "-", "seconds": seconds,
                     "note": ""})
        print(rows[-1], flush=True)
    return rows


def table(rows) -> str:
    lines = ["| data | method | rejected | precision | recall | truth in every box | clean LM in every box "
             "| CPU s | |", "|" + "---|" * 9]
    for r in rows:
        lines.append(f"| {r['data']} | {r['method']} | {r['rejected']} | {r['precision']:.2f} | {r['recall']:.2f} "
                     f"| {r['truth']} | {r['lm']} | {r['seconds']:.1f} | {r['note']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--counts", type=int, nargs="*", default=[1, 10, 100])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--data", type=Path, help="GTSAM's Data folder (default: the installed wheel's)")
    ap.add_argument("--datasets", nargs="*", default=["city", "manhattan"], choices=["city", "manhattan"])
    ap.add_argument("--kernel", choices=["cauchy", "huber"], default="cauchy")
    ap.add_argument("--no-odometry", action="store_true", help="skip City10000's wrong-hypothesis case")
    args = ap.parse_args(argv)
    gtsam = ref.gtsam_or_none()
    data = args.data or (Path(gtsam.__file__).parent / "Data" if gtsam is not None else None)
    if gtsam is None:
        print("gtsam is not installed (pip install gtsam): cuik's columns only")
    rows = []
    for name in args.datasets:
        if name == "city" and data is None:
            print("city: skipped (no GTSAM Data folder; --data DIR)")
            continue
        sc, truth, options, k = load(name, args.poses, data, args.seed)
        clean_lm = None
        if gtsam is not None:
            clean_lm, _, _ = gtsam_solve(gtsam, sc, kernel=None, k=k)
            within = ref.max_residual_ratio(sc, clean_lm, {})
            print(f"{name}: {len(sc.steps)} poses, {sum(len(st.closures) for st in sc.steps)} closures; "
                  f"LM on the clean data: largest residual / bound {within:.2f}", flush=True)
            if within > 1:
                clean_lm = None          # not a point of the feasible set: no containment to check
        for count in args.counts:
            bad, planted = inject_false_closures(sc, count, seed=args.seed, truth=truth)
            rows += case(f"{name}, {count} false", sc, truth, options, bad, planted, clean_lm, gtsam, args.kernel,
                         False, k)
        if name == "city" and not args.no_odometry:
            bad, planted = swap_hypotheses(sc)
            rows += case(f"{name}, wrong hypothesis as odometry ({len(planted)})", sc, truth, options, bad, planted,
                         clean_lm, gtsam, args.kernel, True, k)
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
