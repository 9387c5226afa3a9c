"""``cuik slam`` on a 3-D pose graph (g2o SE(3), TORO 3-D): the command's 3-D path.

:func:`run_slam3d` is called by :func:`slam.cli.run_slam` for a file whose first
line is a 3-D line (:func:`slam.datasets3d.is_3d_pose_graph`). It has the 2-D
front end's options ``--steps``, ``--timeout``, ``--outliers reject|minimal|q=K``,
``--sigma``, ``--json``, ``--plot`` (three projections: x-y, x-z, y-z) and
``--no-landmarks``; the flags that have no 3-D meaning yet are refused with
exit 2, naming the flag.

What it prints is said as the planar command says it (:mod:`slam.report`'s
public functions): the accepted and rejected closures and sightings by the file's
ids and lines (``accepted``/``rejected`` in ``--json``, one line each in the
table), and the assumption the boxes rest on (``stats.assumes``, the table's
``assumes:`` line).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from cuik.app.exit_codes import EXIT_LIMIT, EXIT_OK
from cuik.core.errors import CuikInputError

from . import report as out
from .relaxed_common import relaxed_q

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
                             "--outliers reject|minimal|q=K, --sigma, --json, --plot, --no-landmarks)", field=flag)


def _ident(v) -> str:
    """A file id as the measurement entries name it (a string, as in 2-D)."""
    return str(v)


def entry(todo, key: tuple, rec=None, reason: str | None = None) -> dict:
    """A measurement as the output names it (:func:`slam.report.measurement_entry`):
    a closure by the file's ids of its two poses (in the file's direction) and its line,
    a sighting by its pose and point; ``step`` is cuik's step (the pose's rank)."""
    what, k, i = key
    st = todo[k - 1]
    if what == "closure":
        e = st.closures[i][0] if rec is None else rec.measurement
        return out.measurement_entry("closure", {"from": _ident(e.a), "to": _ident(e.b)}, e.line, k, reason)
    o = st.sightings[i] if rec is None else rec.measurement
    return out.measurement_entry("sighting", {"pose": _ident(o.pose), "landmark": _ident(o.landmark)}, o.line, k,
                                 reason)


def measurements(todo, links, rejected: list[dict], rejected_keys: list) -> tuple[list[dict], list[dict]]:
    """The closures and sightings accepted (the links of the map that carry a key, in
    the run's order) and those rejected (with their reason), as :func:`entry` names
    them."""
    acc = [entry(todo, rec.key, rec) for rec in links if rec.key is not None]
    rej = [entry(todo, key, reason=r["reason"]) for r, key in zip(rejected, rejected_keys) if key is not None]
    return acc, rej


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


def _stop_line(stop, done, total) -> str:
    why = "interrupted" if stop == "interrupted" else "stopped by --timeout"
    where = (f"after {done} of {total} poses" if done < total
             else "in the final enclosures (the tree products reported)")
    return f"{why} {where}"


def _write(lines) -> bool:
    """The whole document, or nothing (a Ctrl-C held meanwhile); True when one came."""
    from cuik.core.sigint import sigint_held
    with sigint_held() as held:
        sys.stdout.write("\n".join(lines) + "\n")
        sys.stdout.flush()
    return held.interrupted


def run_slam3d(args, t0: float) -> int:
    """Run a 3-D pose graph online and print (or ``--json``) every enclosure.

    ``--outliers``: ``reject`` (the default: the newest measurement of a
    contradiction is rejected), ``minimal`` (the fewest measurements dropped,
    :func:`slam.outliers3d.run_minimal`) or ``q=K`` (boxes that hold with up to K
    wrong closures, :func:`slam.relaxed3d.run_relaxed`). Every output lists the
    closures and sightings accepted and rejected, by the file's ids and lines, and
    states the assumption of :func:`slam.report.assumption`.

    ``--timeout`` bounds the whole command as in 2-D: the steps stop at T (counted
    from the process start ``t0``), the sweeps of the final enclosures too (the tree
    products are always made), and the output follows; Ctrl-C gives the same.
    """
    from cuik.core.sigint import sigint_held

    from .datasets3d import DEFAULT_SIGMA, note, parse_3d
    from .online3d import Session3D, enclosures, steps_of, tree_enclosures
    refuse_2d_flags(args)
    sigma = getattr(args, "sigma", None)
    sigma = DEFAULT_SIGMA if sigma is None else sigma
    mode = getattr(args, "outliers", "reject")
    landmarks = not getattr(args, "no_landmarks", False)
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
    q = relaxed_q(mode)
    if q is not None:
        return _run_relaxed3d(args, graph, todo, q, sigma, landmarks, t0, deadline)
    if mode == "minimal":
        from .outliers3d import run_minimal
        try:
            session = run_minimal(graph, args.steps, sigma=sigma, landmarks=landmarks, deadline=deadline)
        except KeyboardInterrupt:      # inside a probe or the hitting set: nothing whole to report
            print("cuik: interrupted", file=sys.stderr)
            return EXIT_LIMIT
        stop = session.resolution.stopped
    else:
        session = Session3D(graph.name, sigma=sigma, landmarks=landmarks, deadline=deadline)
        stop = session.run_steps(todo, graph.ids, deadline)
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
    poses, lboxes = _boxes(graph, todo, boxes, done)
    acc, rej = measurements(todo, session.links[: session.n], session.rejected, session.rejected_keys)
    assumes = out.assumption()
    per = np.array(session.step_seconds) if session.step_seconds else np.zeros(1)
    if args.json:
        stats = {"cycles": session.cycles, "seconds": round(seconds, 6),
                 "online_seconds": round(t_online - t0, 6),
                 "step_median_seconds": float(np.median(per)), "step_max_seconds": float(per.max()),
                 "contractions": session.contractions, "sigma": session.sigma,
                 "landmarks": session.landmarks, "complete": status == EXIT_OK,
                 "stopped": stop, "outliers": mode}
        if mode == "minimal":
            res = session.resolution
            stats.update({"runs": res.rounds, "conflicts": len(res.conflicts), "converged": res.converged})
        lines = [_document(graph, done, poses, lboxes, acc, rej, {**stats, "assumes": assumes})]
    else:
        lines = _table(graph, poses, lboxes,
                       f"pose graph {graph.name} (3-D): {done} poses, {session.cycles} cycles, "
                       f"bounds ±{session.sigma:g}σ, {seconds:.3f} s")
        lines += out.measurement_lines(acc, rej, assumes)
        if mode == "minimal":
            res = session.resolution
            lines.append(f"outliers: minimal: {len(session.rejected)} measurements dropped, "
                         f"{len(res.conflicts)} conflicts proved, {res.rounds} runs"
                         + ("" if res.converged or stop else " (not converged: the runs' limit)"))
        if stop is not None:
            lines.append(_stop_line(stop, done, len(todo)))
    if _write(lines):
        status = EXIT_LIMIT
    return _plot(args, status, poses, lboxes, graph, done, t0)


def _boxes(graph, todo, boxes, done):
    """The reported poses ``(name, box, file id)`` of the steps done, and the points'
    boxes ``(name, box)`` of the points they saw."""
    from .online3d import landmark_frame, pose_frame
    ids = graph.ids
    poses = [(pose_frame(k), boxes[pose_frame(k)], ids[k - 1]) for k in range(1, done + 1)
             if pose_frame(k) in boxes]
    lms = sorted({s.landmark for st in todo[:done] for s in st.sightings if landmark_frame(s.landmark) in boxes})
    return poses, [(str(j), boxes[landmark_frame(j)]) for j in lms]


def _document(graph, done, poses, lboxes, acc, rej, stats, rests_on=None) -> str:
    extra = (lambda n: {"rests_on": rests_on.get(n, 0)}) if rests_on is not None else (lambda n: {})
    doc = {"scenario": graph.name, "dimension": 3, "steps": done,
           "poses": [{**pose_entry(n, b, i), **extra(n)} for n, b, i in poses],
           "landmarks": [pose_entry(n, b) for n, b in lboxes],
           "accepted": acc, "rejected": rej, "stats": stats}
    return json.dumps(doc)


def _table(graph, poses, lboxes, head) -> list[str]:
    lines = [head, f"{'frame':>10} {'x':>10} {'y':>10} {'z':>10}   {'half-widths':<33} rotation radius (rad)"]
    lines += [_row(i, b) for _, b, i in poses]
    lines += [_row(n, b) for n, b in lboxes]
    return lines


def _plot(args, status, poses, lboxes, graph, done, t0: float) -> int:
    """``--plot FILE``: the boxes drawn within the ``--timeout`` counted from ``t0``
    (:func:`cuik.app.deadline.draw_within`); not drawn after a stopped run. The exit
    status: ``status``, or the limit's when the drawing was stopped."""
    if args.plot:
        if status == EXIT_LIMIT:
            print(f"cuik: note: --plot {args.plot} not drawn: the run was stopped", file=sys.stderr)
            return status
        from cuik.app.deadline import draw_within

        if not draw_within(args.plot, lambda: draw3d([b for _, b, _ in poses], [b for _, b in lboxes], args.plot,
                                                     title=f"{graph.name}: {done} poses"),
                           t0, getattr(args, "timeout", None)):
            return EXIT_LIMIT
    return status


def _run_relaxed3d(args, graph, todo, q: int, sigma: float, landmarks: bool, t0: float, deadline) -> int:
    """``--outliers q=K``: the boxes, each with the number of closures its proof rests on,
    and the weaker assumption stated."""
    from .relaxed3d import run_relaxed
    try:
        r = run_relaxed(graph, q, args.steps, sigma=sigma, landmarks=landmarks, deadline=deadline)
    except KeyboardInterrupt:          # before the run without closures ended: nothing whole
        print("cuik: interrupted", file=sys.stderr)
        return EXIT_LIMIT
    status = EXIT_OK if r.stopped is None else EXIT_LIMIT
    seconds = time.perf_counter() - t0
    done = r.completed_steps
    poses, lboxes = _boxes(graph, todo, r.boxes, done)
    acc, rej = measurements(todo, r.links, r.rejected, r.rejected_keys)
    assumes = out.assumption(q)
    g = len(r.groups)
    if args.json:
        stats = {"cycles": r.cycles, "seconds": round(seconds, 6), "contractions": r.contractions,
                 "sigma": sigma, "landmarks": landmarks, "complete": status == EXIT_OK, "stopped": r.stopped,
                 "outliers": f"q={q}", "groups": g, "refuted_groups": r.refuted,
                 "assumption_refuted": r.assumption_refuted, "assumes": assumes}
        lines = [_document(graph, done, poses, lboxes, acc, rej, stats, rests_on=r.rests_on)]
    else:
        lines = _table(graph, poses, lboxes,
                       f"pose graph {graph.name} (3-D): {done} poses, --outliers q={q}: {g} group"
                       f"{'s' * (g != 1)} of closures ({r.refuted} refuted), bounds ±{sigma:g}σ, {seconds:.3f} s")
        lines += out.measurement_lines(acc, rej, assumes)
        most = max(r.rests_on.values(), default=0)
        lines.append(f"rests on: each pose's box on at most {most} closure{'s' * (most != 1)} "
                     f"(--json: rests_on per pose; 0: the box without closures)")
        if r.assumption_refuted:
            lines.append(f"assumption refuted: more than {q} closures are wrong, or the odometry and "
                         f"sightings contradict each other; the boxes are those of the odometry and "
                         f"sightings alone")
        if r.stopped is not None:
            lines.append(f"{'interrupted' if r.stopped == 'interrupted' else 'stopped by --timeout'}: "
                         f"the groups not run count with the boxes without closures")
    if _write(lines):
        status = EXIT_LIMIT
    return _plot(args, status, poses, lboxes, graph, done, t0)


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
