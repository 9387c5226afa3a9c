"""``cuik slam`` on a 3-D pose graph (g2o SE(3), TORO 3-D): the command's 3-D path.

:func:`run_slam3d` is called by :func:`slam.cli.run_slam` for a file whose first
line is a 3-D line (:func:`slam.datasets3d.is_3d_pose_graph`). It has the 2-D
front end's options ``--steps``, ``--timeout``, ``--outliers reject``,
``--sigma``, ``--json``, ``--plot`` (three projections: x-y, x-z, y-z) and
``--no-landmarks``; the flags that have no 3-D meaning yet are refused with
exit 2, naming the flag.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from cuik.app.exit_codes import EXIT_LIMIT, EXIT_OK
from cuik.core.errors import CuikInputError

#: flags of ``cuik slam`` that a 3-D run does not have (yet): dest -> (flag, default)
NOT_IN_3D = {"no_reduction": ("--no-reduction", False), "tight": ("--tight", False),
             "hull": ("--hull", "auto"), "drop": ("--drop", []), "only": ("--only", None),
             "no_closure": ("--no-closure", False), "closure_gap": ("--closure-gap", None),
             "ambiguity": ("--ambiguity", None)}


def refuse_2d_flags(args) -> None:
    """Refuse the flags that a 3-D pose graph does not take (exit 2, naming the flag)."""
    for dest, (flag, default) in NOT_IN_3D.items():
        v = getattr(args, dest, default)
        if v in (default, None, False) or v == [] or (dest == "hull" and v == "off"):
            continue
        raise CuikInputError("does not apply to a 3-D pose graph yet (3-D runs take --steps, --timeout, "
                             "--outliers reject, --sigma, --json, --plot, --no-landmarks)", field=flag)
    if getattr(args, "outliers", "reject") != "reject":
        raise CuikInputError("--outliers minimal is not implemented for 3-D pose graphs yet; "
                             "--outliers reject is", field="--outliers")


def pose_entry(name, box, ident=None) -> dict:
    """The JSON of an interval pose: x, y, z intervals and the rotation ball."""
    q, r, lo, hi = box
    out = {"name": name}
    if ident is not None:
        out["id"] = ident
    for c, axis in enumerate("xyz"):
        out[axis] = [float(lo[0, c]), float(hi[0, c])]
    out["rotation"] = {"quaternion": [float(v) for v in q[0]], "radius": float(r[0])}
    return out


def _row(name, box) -> str:
    q, r, lo, hi = box
    c = 0.5 * (lo[0] + hi[0])
    h = 0.5 * (hi[0] - lo[0])
    return (f"{name:>10} {c[0]:10.4f} {c[1]:10.4f} {c[2]:10.4f}   ±{h[0]:<9.4f} ±{h[1]:<9.4f} ±{h[2]:<9.4f} "
            f"{float(r[0]):8.5f}")


def run_slam3d(args, t0: float) -> int:
    """Run a 3-D pose graph online and print (or ``--json``) every enclosure.

    ``--timeout`` bounds the whole command as in 2-D: the steps stop at T (counted
    from the process start ``t0``), the sweeps of the final enclosures too (the tree
    products are always made), and the output follows; Ctrl-C gives the same.
    """
    from cuik.core.sigint import sigint_held

    from .datasets3d import DEFAULT_SIGMA, note, parse_3d
    from .online3d import Session3D, enclosures, landmark_frame, pose_frame, steps_of, tree_enclosures
    refuse_2d_flags(args)
    sigma = getattr(args, "sigma", None)
    graph = parse_3d(args.model)
    note(graph)
    try:
        todo = steps_of(graph, args.steps)
    except ValueError as exc:
        raise CuikInputError(str(exc), file=str(args.model)) from None
    if args.steps and args.steps > len(graph.ids):
        print(f"cuik: note: --steps {args.steps}: {args.model} has only {len(graph.ids)} poses; "
              f"running all of them", file=sys.stderr)
    timeout = getattr(args, "timeout", None)
    deadline = None if timeout is None else t0 + timeout
    session = Session3D(graph.name, sigma=DEFAULT_SIGMA if sigma is None else sigma,
                        landmarks=not getattr(args, "no_landmarks", False), deadline=deadline)
    stop = None
    try:
        for st in todo:
            if deadline is not None and time.perf_counter() > deadline:
                stop = "timeout"
                break
            session.add_step(st, graph.ids)
    except KeyboardInterrupt:
        stop = "interrupted"
    done = session.completed_steps
    t_online = time.perf_counter()
    late = None
    try:
        with sigint_held():
            boxes = tree_enclosures(session)
        if stop is None:
            if deadline is not None and time.perf_counter() > deadline:
                late = "timeout"
            else:
                boxes = enclosures(session, deadline=deadline)
                if deadline is not None and time.perf_counter() > deadline:
                    late = "timeout"
    except KeyboardInterrupt:
        late = "interrupted"
    stop = stop or late
    status = EXIT_OK if stop is None else EXIT_LIMIT
    seconds = time.perf_counter() - t0
    ids = graph.ids
    poses = [(pose_frame(k), boxes[pose_frame(k)], ids[k - 1]) for k in range(1, done + 1) if pose_frame(k) in boxes]
    lms = sorted({s.landmark for st in todo[:done] for s in st.sightings if landmark_frame(s.landmark) in boxes})
    lboxes = [(str(j), boxes[landmark_frame(j)]) for j in lms]
    rejected = [{**r, "closure": ids[r["closure"] - 1] if "closure" in r else None} if "closure" in r else r
                for r in session.rejected]
    per = np.array(session.step_seconds) if session.step_seconds else np.zeros(1)
    if args.json:
        doc = {"scenario": graph.name, "dimension": 3, "steps": done,
               "poses": [pose_entry(n, b, i) for n, b, i in poses],
               "landmarks": [pose_entry(n, b) for n, b in lboxes],
               "rejected": rejected,
               "stats": {"cycles": session.cycles, "seconds": round(seconds, 6),
                         "online_seconds": round(t_online - t0, 6),
                         "step_median_seconds": float(np.median(per)), "step_max_seconds": float(per.max()),
                         "contractions": session.contractions, "sigma": session.sigma,
                         "landmarks": session.landmarks, "complete": status == EXIT_OK,
                         "stopped": stop, "outliers": "reject"}}
        lines = [json.dumps(doc)]
    else:
        lines = [f"pose graph {graph.name} (3-D): {done} poses, {session.cycles} cycles, bounds ±{session.sigma:g}σ, "
                 f"{seconds:.3f} s",
                 f"{'frame':>10} {'x':>10} {'y':>10} {'z':>10}   {'half-widths':<33} rotation radius (rad)"]
        lines += [_row(i, b) for _, b, i in poses]
        lines += [_row(n, b) for n, b in lboxes]
        for r in rejected:
            what = f"closure to pose {r['closure']}" if r.get("closure") is not None else f"point {r['landmark']}"
            lines.append(f"rejected: step {r['step']} (line {r['line']}), {what}: {r['reason']}")
        if stop is not None:
            why = "interrupted" if stop == "interrupted" else "stopped by --timeout"
            where = (f"after {done} of {len(todo)} poses" if done < len(todo)
                     else "in the final enclosures (the tree products reported)")
            lines.append(f"{why} {where}")
    with sigint_held() as held:
        sys.stdout.write("\n".join(lines) + "\n")
        sys.stdout.flush()
    if held.interrupted:
        status = EXIT_LIMIT
    if args.plot:
        if status == EXIT_LIMIT:
            print(f"cuik: note: --plot {args.plot} not drawn: the run was stopped", file=sys.stderr)
            return status
        draw3d([b for _, b, _ in poses], [b for _, b in lboxes], args.plot,
               title=f"{graph.name}: {done} poses")
    return status


def draw3d(poses, landmarks, file, title: str = "") -> None:
    """Three projections (x-y, x-z, y-z) of the position boxes (poses red, points blue)."""
    from matplotlib.patches import Rectangle

    from cuik.app.plotting import pyplot, save_figure
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2))):
        for boxes, colour in ((poses, "tab:red"), (landmarks, "tab:blue")):
            for _, _, lo, hi in boxes:
                if np.all(np.isfinite(lo[0])) and np.all(np.isfinite(hi[0])):
                    ax.add_patch(Rectangle((lo[0, i], lo[0, j]), hi[0, i] - lo[0, i], hi[0, j] - lo[0, j],
                                           fill=False, edgecolor=colour, linewidth=0.5))
            c = [0.5 * (b[2][0] + b[3][0]) for b in boxes]
            if c:
                c = np.array(c)
                ax.plot(c[:, i], c[:, j], ".", color=colour, markersize=2)
        ax.set_xlabel("xyz"[i])
        ax.set_ylabel("xyz"[j])
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
    fig.suptitle(title)
    save_figure(fig, file)
