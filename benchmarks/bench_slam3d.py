"""cuik slam on GTSAM's 3-D pose graphs (issue 21), beside GTSAM.

    python benchmarks/bench_slam3d.py [NAME ...] [--steps N] [--marginals K]

NAME is a file of GTSAM's ``Data`` folder (default: sphere2500.txt,
sphere_smallnoise.graph, pose3example.txt, Klaus3.g2o) or a path. GTSAM is
optional (``pip install gtsam``): its data folder, its Levenberg-Marquardt
estimate (every link a Gaussian of σ = bound / 3 in cuik's reading, so the
estimate of the bounded problem's centre) and its marginals (every K-th pose).

Columns: poses; cuik's online seconds and final enclosures' seconds (wall, this
process, the file already read); per-step median and largest; position width
(the largest of a box's x, y, z widths) median / largest, against GTSAM's ±3σ
position extent (the largest of its marginal's x, y, z in the frame of pose 1);
rotation width (the ball's diameter 2r) median / largest against GTSAM's ±3σ
rotation extent; GTSAM within bounds (the largest residual over its bound, in
each format's own error); GTSAM's estimate and the ground truth in every box.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cuik.kinematics import se3  # noqa: E402
from slam.datasets3d import chain_poses, link_bounds, parse_3d, residual_ratios  # noqa: E402
from slam.online3d import Session3D, enclosures, pose_frame  # noqa: E402

DEFAULT = ["sphere2500.txt", "sphere_smallnoise.graph", "pose3example.txt", "Klaus3.g2o"]
TRUTH = {"sphere2500.txt": "sphere2500_groundtruth.txt"}


def data_dir() -> Path | None:
    try:
        import gtsam
    except ImportError:
        return None
    return Path(gtsam.__file__).parent / "Data"


def gtsam_estimate(g, ids, sigma, marginal_every):
    """GTSAM's LM estimate (poses in the frame of the first) and ±3σ extents of every
    ``marginal_every``-th pose: {id: (position extent, rotation extent)}."""
    import gtsam
    graph = gtsam.NonlinearFactorGraph()
    keep = set(ids)
    for e in g.edges:
        if e.a in keep and e.b in keep:
            lo, hi = link_bounds(e, sigma)
            s = np.r_[hi[3:], hi[:3]] / sigma
            graph.add(gtsam.BetweenFactorPose3(e.a, e.b, gtsam.Pose3(gtsam.Rot3.Quaternion(*e.q), np.array(e.t)),
                                               gtsam.noiseModel.Diagonal.Sigmas(s)))
    graph.add(gtsam.PriorFactorPose3(ids[0], gtsam.Pose3(), gtsam.noiseModel.Isotropic.Sigma(6, 1e-9)))
    init = gtsam.Values()
    if all(i in g.vertices for i in ids):     # the file's initial guess, moved to pose 1's frame
        q0, t0 = (np.array(v) for v in g.vertices[ids[0]])
        R0 = se3.quat_to_matrix(q0)
        odo = {i: (se3.quat_mul(se3.quat_conj(q0), np.array(g.vertices[i][0])),
                   R0.T @ (np.array(g.vertices[i][1]) - t0)) for i in ids}
    else:
        odo = chain_poses(type(g)(g.name, ids, [e for e in g.edges if e.a in keep and e.b in keep]))
    for i in ids:
        q, t = odo[i]
        init.insert(i, gtsam.Pose3(gtsam.Rot3.Quaternion(*q), t))
    t0 = time.perf_counter()
    res = gtsam.LevenbergMarquardtOptimizer(graph, init).optimize()
    lm_s = time.perf_counter() - t0
    est = {}
    for i in ids:
        P = res.atPose3(i)
        q = P.rotation().toQuaternion()
        est[i] = (np.array([q.w(), q.x(), q.y(), q.z()]), P.translation())
    ext = {}
    if marginal_every:
        marg = gtsam.Marginals(graph, res)
        for i in ids[1::marginal_every]:
            C = marg.marginalCovariance(i)       # (rotation, translation), body frame
            R = res.atPose3(i).rotation().matrix()
            Ct = R @ C[3:, 3:] @ R.T
            ext[i] = (6 * float(np.sqrt(np.diag(Ct).max())), 6 * float(np.sqrt(np.diag(C[:3, :3]).max())))
    return est, ext, lm_s


def row(path: Path, steps, marginal_every, truth_path=None):
    g = parse_3d(path)
    s = Session3D(g.name)
    from slam.online3d import steps_of
    todo = steps_of(g, steps)
    ids = g.ids[: len(todo)]
    t0 = time.perf_counter()
    for st in todo:
        s.add_step(st, g.ids)
    t1 = time.perf_counter()
    boxes = enclosures(s)
    t2 = time.perf_counter()
    pb = [boxes[pose_frame(k)] for k in range(1, len(ids) + 1)]
    pw = np.array([float((b[3] - b[2]).max()) for b in pb[1:]]) if len(pb) > 1 else np.zeros(1)
    rw = np.array([2 * float(b[1][0]) for b in pb[1:]]) if len(pb) > 1 else np.zeros(1)
    per = np.array(s.step_seconds)
    out = {"data": path.name, "poses": len(ids), "edges": sum(1 for e in g.edges if e.a in ids and e.b in ids),
           "cycles": s.cycles, "rejected": len(s.rejected), "online": t1 - t0, "final": t2 - t1,
           "step_med": float(np.median(per)), "step_max": float(per.max()),
           "pos_med": float(np.median(pw)), "pos_max": float(pw.max()),
           "rot_med": float(np.median(rw)), "rot_max": float(rw.max())}
    if truth_path is not None and truth_path.exists():
        tr = chain_poses(parse_3d(truth_path))
        q0, t0_ = tr[ids[0]]
        R0 = se3.quat_to_matrix(q0)
        inside = sum(bool(se3.contains_pose(b, se3.quat_mul(se3.quat_conj(q0), tr[i][0]), R0.T @ (tr[i][1] - t0_))[0])
                     for b, i in zip(pb, ids))
        worst = max(residual_ratios(e, *tr[e.a], *tr[e.b], s.sigma).max() for e in g.edges
                    if e.a in tr and e.b in tr and e.a in set(ids) and e.b in set(ids))
        out["truth"] = f"{inside}/{len(ids)} (within bounds {worst:.2f})"
    try:
        est, ext, lm_s = gtsam_estimate(g, ids, s.sigma, marginal_every)
    except ImportError:
        return out
    idset = set(ids)
    worst = max(residual_ratios(e, *est[e.a], *est[e.b], s.sigma).max() for e in g.edges
                if e.a in idset and e.b in idset)
    inside = sum(bool(se3.contains_pose(b, *est[i])[0]) for b, i in zip(pb, ids))
    out.update({"gtsam_s": lm_s, "within": worst, "gtsam_in": f"{inside}/{len(ids)}"})
    if ext:
        out["g_pos"] = float(np.median([v[0] for v in ext.values()]))
        out["g_rot"] = float(np.median([v[1] for v in ext.values()]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=DEFAULT)
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--marginals", type=int, default=25, help="GTSAM marginals of every K-th pose (0: none)")
    a = ap.parse_args(argv)
    d = data_dir()
    print("| data | poses / edges (cycles, rejected) | cuik online s | final s | per step median / largest | "
          "position width median / largest (GTSAM ±3σ median) | rotation width median / largest rad "
          "(GTSAM ±3σ median) | GTSAM LM s | GTSAM within bounds | GTSAM in every box | truth in every box |")
    print("|" + " --- |" * 11)
    for name in a.names:
        p = Path(name)
        if not p.exists() and d is not None:
            p = d / name
        truth = (p.parent / TRUTH[p.name]) if p.name in TRUTH else None
        r = row(p, a.steps, a.marginals, truth)
        gp = f" ({r['g_pos']:.3g})" if "g_pos" in r else ""
        gr = f" ({r['g_rot']:.3g})" if "g_rot" in r else ""
        print(f"| {r['data']} | {r['poses']:,} / {r['edges']:,} ({r['cycles']}, {r['rejected']}) | "
              f"{r['online']:.2f} | {r['final']:.2f} | {1e3 * r['step_med']:.2f} ms / {1e3 * r['step_max']:.0f} ms | "
              f"{r['pos_med']:.3g} / {r['pos_max']:.3g} m{gp} | {r['rot_med']:.3g} / {r['rot_max']:.3g}{gr} | "
              f"{r.get('gtsam_s', float('nan')):.3f} | {r.get('within', float('nan')):.2f} | "
              f"{r.get('gtsam_in', '-')} | "
              f"{r.get('truth', '-')} |", flush=True)


if __name__ == "__main__":
    main()
