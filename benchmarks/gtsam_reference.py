"""GTSAM on the same problem as cuik: a scenario's links as Gaussian factors.

Every link of a :class:`slam.scenario.Scenario` read from a pose graph has
bounds ``±k·σ`` per component (:mod:`slam.datasets`); here each becomes a
factor with those σ (the bound divided by ``k``), so GTSAM's Levenberg-Marquardt
estimate is the least-squares solution of exactly the measurements that cuik
bounds. An estimate whose every residual lies within ``k·σ`` is a point of the
bounded-error feasible set, so it must lie in every cuik box.

GTSAM is optional (``pip install gtsam``); this module imports it on use.

Run ``python benchmarks/gtsam_reference.py FILE [--steps N] [--sigma K] [--truth GT] --out JSON``
to write the reference estimate of a file (how ``models/slam/city10000-100.gtsam.json``
was made); ``bench_slam_datasets.py`` uses the functions below.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from slam.datasets import DEFAULT_SIGMA, read_pose_graph  # noqa: E402
from slam.scenario import Scenario  # noqa: E402
from slam.simulate import compose, relative  # noqa: E402

#: σ of the prior that pins pose 1 at the origin (cuik's reference frame)
PRIOR_SIGMA = 1e-6


def gtsam_or_none():
    """The gtsam module, or None when it is not installed."""
    try:
        import gtsam
    except ImportError:
        return None
    return gtsam


def _sigmas(bounds, k):
    return np.array([max(b / k, 1e-9) for b in bounds])


def _point_factor(gtsam, noise, pose_key, point_key, measured):
    """``R(θ)ᵀ (l - t) = z``: a point seen at ``measured`` in the frame of the pose."""
    z = np.asarray(measured, dtype=float)

    def error(this, values, jacobians):
        pose = values.atPose2(this.keys()[0])
        point = values.atPoint2(this.keys()[1])
        c, s = math.cos(pose.theta()), math.sin(pose.theta())
        dx, dy = point[0] - pose.x(), point[1] - pose.y()
        local = np.array([c * dx + s * dy, -s * dx + c * dy])
        if jacobians is not None:
            # d(local)/d(pose) in the pose's tangent (x, y along its own axes, θ)
            jacobians[0] = np.array([[-1.0, 0.0, local[1]], [0.0, -1.0, -local[0]]])
            jacobians[1] = np.array([[c, s], [-s, c]])
        return local - z

    return gtsam.CustomFactor(noise, [pose_key, point_key], error)


def build_graph(gtsam, sc: Scenario, k: float):
    """The factor graph and initial values of ``sc`` (bounds ``±k·σ``).

    Returns
    -------
    graph, initial, keys
        ``keys`` maps ``("pose", step)`` and ``("landmark", name)`` to GTSAM keys.
    """
    X = gtsam.symbol_shorthand.X
    L = gtsam.symbol_shorthand.L
    graph = gtsam.NonlinearFactorGraph()
    initial = gtsam.Values()
    names: dict[str, int] = {}
    graph.add(gtsam.PriorFactorPose2(X(1), gtsam.Pose2(0, 0, 0), gtsam.noiseModel.Isotropic.Sigma(3, PRIOR_SIGMA)))
    est = {1: (0.0, 0.0, 0.0)}
    initial.insert(X(1), gtsam.Pose2(0, 0, 0))
    lm_est: dict[str, tuple] = {}
    for k_step, st in enumerate(sc.steps, start=1):
        links = []
        if st.odometry is not None:
            links.append((k_step - 1, k_step, st.odometry, st.odometry_noise or sc.odometry_noise))
        for c in st.closures:
            links.append((k_step, c.other, c.pose, c.noise) if c.outgoing else (c.other, k_step, c.pose, c.noise))
        for a, b, z, bound in links:
            noise = gtsam.noiseModel.Diagonal.Sigmas(_sigmas(bound, k))
            graph.add(gtsam.BetweenFactorPose2(X(a), X(b), gtsam.Pose2(*z), noise))
            if k_step not in est:
                if a == k_step:       # this pose -> other: this = other · z⁻¹
                    est[k_step] = compose(est[b], relative(z, (0.0, 0.0, 0.0)))
                else:
                    est[k_step] = compose(est[a], z)
                initial.insert(X(k_step), gtsam.Pose2(*est[k_step]))
        for o in st.observations:
            key = names.setdefault(o.landmark, len(names))
            noise = gtsam.noiseModel.Diagonal.Sigmas(_sigmas(o.noise, k))
            p = est[k_step]
            if o.kind == "bearing_range":
                graph.add(gtsam.BearingRangeFactor2D(X(k_step), L(key), gtsam.Rot2(o.pose[0]), o.pose[1], noise))
                local = (o.pose[1] * math.cos(o.pose[0]), o.pose[1] * math.sin(o.pose[0]), 0.0)
            elif o.kind == "point":
                graph.add(_point_factor(gtsam, noise, X(k_step), L(key), o.pose))
                local = (o.pose[0], o.pose[1], 0.0)
            else:
                raise ValueError("pose landmarks are not modelled here")
            if o.landmark not in lm_est:
                lm_est[o.landmark] = compose(p, local)
                initial.insert(L(key), np.array(lm_est[o.landmark][:2]))
    keys = {("pose", j): X(j) for j in est}
    keys.update({("landmark", n): L(i) for n, i in names.items()})
    return graph, initial, keys


def _wrap(a):
    return math.remainder(a, 2 * math.pi)


def max_residual_ratio(sc: Scenario, poses, landmarks) -> float:
    """The largest ``|residual| / bound`` over every component of every link at an
    estimate (poses by step, landmarks by name): at most 1 when the estimate is
    feasible for the bounded-error problem."""
    worst = 0.0

    def check(res, bound):
        nonlocal worst
        for r, b in zip(res, bound):
            worst = max(worst, abs(r) / b if b > 0 else (0.0 if r == 0 else math.inf))

    for k, st in enumerate(sc.steps, start=1):
        links = []
        if st.odometry is not None:
            links.append((k - 1, k, st.odometry, st.odometry_noise or sc.odometry_noise))
        for c in st.closures:
            links.append((k, c.other, c.pose, c.noise) if c.outgoing else (c.other, k, c.pose, c.noise))
        for a, b, z, bound in links:
            r = relative(poses[a - 1], poses[b - 1])
            check((r[0] - z[0], r[1] - z[1], _wrap(r[2] - z[2])), bound)
        for o in st.observations:
            lx, ly = landmarks[o.landmark][:2]
            r = relative(poses[k - 1], (lx, ly, 0.0))
            if o.kind == "point":
                check((r[0] - o.pose[0], r[1] - o.pose[1]), o.noise)
            else:
                check((_wrap(math.atan2(r[1], r[0]) - o.pose[0]), math.hypot(r[0], r[1]) - o.pose[1]), o.noise)
    return worst


def solve(sc: Scenario, k: float = DEFAULT_SIGMA, *, marginals: bool = False, isam2: bool = False) -> dict:
    """GTSAM's batch LM estimate of ``sc`` (and, if asked, the 3σ marginal boxes and
    the time of an incremental iSAM2 run).

    Returns
    -------
    dict
        ``poses`` (by step, ``[x, y, θ]``), ``landmarks`` (by name, ``[x, y]``),
        ``seconds`` (LM), ``max_residual_ratio`` (≤ 1: feasible), with
        ``marginal_widths`` (per pose: the larger of the x and y widths of its
        ±3σ marginal) and ``isam2_seconds`` when asked.
    """
    gtsam = gtsam_or_none()
    if gtsam is None:
        raise ImportError("gtsam is not installed: pip install gtsam")
    graph, initial, keys = build_graph(gtsam, sc, k)
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(200)
    params.setRelativeErrorTol(1e-12)
    params.setAbsoluteErrorTol(1e-12)
    t0 = time.process_time()
    result = gtsam.LevenbergMarquardtOptimizer(graph, initial, params).optimize()
    seconds = time.process_time() - t0
    n = len(sc.steps)
    poses = []
    for j in range(1, n + 1):
        p = result.atPose2(keys[("pose", j)])
        poses.append([p.x(), p.y(), p.theta()])
    lms = {name: [float(v) for v in result.atPoint2(key)] for (what, name), key in keys.items()
           if what == "landmark"}
    out = {"poses": poses, "landmarks": lms, "seconds": seconds,
           "max_residual_ratio": max_residual_ratio(sc, poses, lms)}
    if marginals:
        m = gtsam.Marginals(graph, result)
        widths = []
        for j in range(1, n + 1):
            cov = m.marginalCovariance(keys[("pose", j)])      # in the pose's own frame
            th = poses[j - 1][2]
            R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            c = R @ cov[:2, :2] @ R.T
            widths.append(float(2 * 3 * math.sqrt(max(c[0, 0], c[1, 1]))))
        out["marginal_widths"] = widths
        out["marginal_theta_widths"] = [float(2 * 3 * math.sqrt(m.marginalCovariance(keys[("pose", j)])[2, 2]))
                                        for j in range(1, n + 1)]
    if isam2:
        out["isam2_seconds"] = _isam2_seconds(gtsam, graph, initial, keys, n)
    return out


def _isam2_seconds(gtsam, graph, initial, keys, n) -> float:
    """CPU seconds of iSAM2 fed pose by pose (the factors whose keys are all known)."""
    isam = gtsam.ISAM2(gtsam.ISAM2Params())
    order = {keys[("pose", j)]: j for j in range(1, n + 1)}
    pending = list(range(graph.size()))
    t0 = time.process_time()
    known: set = set()
    for j in range(1, n + 1):
        known.add(keys[("pose", j)])
        new_f, new_v = gtsam.NonlinearFactorGraph(), gtsam.Values()
        new_v.insert(keys[("pose", j)], initial.atPose2(keys[("pose", j)]))
        rest = []
        for i in pending:
            f = graph.at(i)
            fk = list(f.keys())
            lm = [x for x in fk if x not in order]
            if all(x in known for x in fk if x in order):
                for x in lm:
                    if x not in known:
                        known.add(x)
                        new_v.insert(x, initial.atPoint2(x))
                new_f.add(f)
            else:
                rest.append(i)
        pending = rest
        isam.update(new_f, new_v)
    isam.calculateEstimate()
    return time.process_time() - t0


def read_truth(path: str | Path, n: int) -> list[list[float]]:
    """The first ``n`` poses of a ground-truth file of lines ``x y θ`` (``ISAM2_GT_city10000.txt``)."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if len(out) == n:
                break
            if line.strip():
                out.append([float(v) for v in line.split()[:3]])
    return out


def to_json(doc: dict) -> str:
    """The document with one line per key, and one line per pose of a list of poses."""
    lines = []
    for key, value in doc.items():
        if isinstance(value, list) and value and isinstance(value[0], list):
            rows = ",\n".join("  " + json.dumps(v) for v in value)
            lines.append(f" {json.dumps(key)}: [\n{rows}\n ]")
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--sigma", type=float, default=DEFAULT_SIGMA)
    ap.add_argument("--truth", help="a ground-truth file of lines x y theta")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if gtsam_or_none() is None:
        print("gtsam is not installed: pip install gtsam")
        return 1
    sc = read_pose_graph(args.file, sigma=args.sigma, max_poses=args.steps)
    r = solve(sc, args.sigma)
    doc = {"source": Path(args.file).name, "poses_read": len(sc.steps), "sigma": args.sigma,
           "method": "GTSAM batch Levenberg-Marquardt, every link a Gaussian factor with sigma = bound / k, "
                     f"pose 1 fixed at the origin (prior sigma {PRIOR_SIGMA})",
           "max_residual_ratio": r["max_residual_ratio"], "poses": r["poses"], "landmarks": r["landmarks"]}
    if args.truth:
        doc["truth_source"] = Path(args.truth).name
        doc["truth"] = read_truth(args.truth, len(sc.steps))
        doc["truth_max_residual_ratio"] = max_residual_ratio(sc, doc["truth"], {})
    Path(args.out).write_text(to_json(doc), encoding="utf-8")
    print(f"{args.out}: {len(sc.steps)} poses, largest residual / bound {r['max_residual_ratio']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
