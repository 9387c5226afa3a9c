"""``cuik trace MODEL``: the curve of configurations of a one-dof mechanism (or of any
model with one equation fewer than its unknowns), its branches, singular and
turning points, as a table or JSON, and drawn with ``--plot``.

The command solves the model with certified manifold boxes (:mod:`cuik.core.manifold`),
then follows the curve from them (:func:`mechanisms.trace.trace`). A ``--step`` the
trace cannot certify is refused (one line, exit 2): below 1e-7, the smallest step the
trace tries, at once; too small for the curve to be traced in
:data:`mechanisms.trace.MAX_STEPS` steps, after the solve (the curve's length is
estimated from its manifold boxes). A trace that is not finished (a timeout, the step
budget, or a branch end where no step could be certified and the Jacobian is not
singular) exits with status 3, and says what is missing. ``--plot FILE``
draws the branches in the plane of two unknowns (``--joints A,B``, default the first
two) and, with ``--point LINK:X,Y``, the curve that the point ``(X, Y)`` of the body
``LINK`` (in its own frame) draws in the ground frame: the coupler curve (of a spatial
linkage, ``LINK:X,Y,Z``, the curve in 3-D). ``--animate FILE`` writes the mechanism
moving along branch ``--branch K`` (:mod:`mechanisms.animate`; a planar mechanism or a
spatial linkage), with the ``--point``'s curve drawn when given.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys

from cuik.core.errors import CuikInputError
from cuik.core.sigint import sigint_held

#: the largest step along the curve when ``--step`` is not given (:data:`mechanisms.trace.MAX_STEP`)
DEFAULT_STEP = 0.05
#: the smallest ``--step`` accepted (:data:`mechanisms.trace.MIN_STEP`: the parser holds it without importing)
SMALLEST_STEP = 1e-7

# numpy, sympy and the tracer are imported by the functions that use them: building the
# parser (``cuik --help``) imports none of them


def configure(parser: argparse.ArgumentParser) -> None:
    """The flags of ``cuik trace``: the solving flags, and the trace's own."""
    from cuik.app.arguments import add_solving_flags, positive_float

    parser.add_argument("model", help="a model with one degree of freedom (a linkage without its input, "
                                      "or an equations model with one equation fewer than its unknowns)")
    add_solving_flags(parser)
    parser.add_argument("--plot", metavar="FILE", help="draw the branches (.png or .svg)")
    parser.add_argument("--joints", metavar="A,B", help="the two unknowns the plot shows (default: the first two)")
    parser.add_argument("--point", metavar="LINK:X,Y",
                        help="also the curve of the point (X, Y) of the body LINK, in the ground frame "
                             "(LINK:X,Y,Z in a spatial mechanism)")
    parser.add_argument("--animate", metavar="FILE",
                        help="the mechanism moving along a branch (.gif, .html or .mp4; mechanisms/animate.py)")
    parser.add_argument("--branch", type=int, default=1, metavar="K", help="the branch --animate draws (default 1)")
    parser.add_argument("--step", type=positive_float, default=DEFAULT_STEP,
                        help=f"the largest step along the curve (default {DEFAULT_STEP}; at least "
                             f"{SMALLEST_STEP:g}, and large enough to trace the curve in a bounded number "
                             "of steps: a smaller one is refused)")


def parse_point(text: str, mech):
    """``LINK:X,Y`` (or ``LINK:X,Y,Z``) as ``(link, point)``; the link must be a body of ``mech``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> mech = SimpleNamespace(graph=SimpleNamespace(depth={"ground": 0, "coupler": 2}))
    >>> parse_point("coupler:1.5,0.5", mech)
    ('coupler', array([1.5, 0.5, 0. ]))
    """
    import numpy as np

    link, sep, coords = text.partition(":")
    try:
        values = [float(v) for v in coords.split(",")] if sep else []
    except ValueError:
        values = []
    if not link or len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise CuikInputError(f"expected LINK:X,Y, got {text!r}", field="--point")
    bodies = sorted(mech.graph.depth)
    if link not in mech.graph.depth:
        raise CuikInputError(f"no body {link!r} (the bodies are {', '.join(bodies)})", field="--point")
    return link, np.array(values + [0.0] * (3 - len(values)))


def joint_columns(text: str | None, names: list[str]) -> tuple[int, int]:
    """The columns of the two unknowns ``--joints A,B`` names (default the first two)."""
    if text is None:
        return 0, 1
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or any(p not in names for p in parts) or parts[0] == parts[1]:
        raise CuikInputError(f"expected two different unknowns A,B among {', '.join(names)}, got {text!r}",
                             field="--joints")
    return names.index(parts[0]), names.index(parts[1])


def coupler_curves(mech, curve, link: str, point) -> list:
    """The point ``point`` of body ``link`` in the ground frame along each branch, ``(K, 2)`` arrays
    (``(K, 3)`` for a spatial mechanism: its curve is not in a plane)."""
    import numpy as np

    p = np.append(point, 1.0)
    dim = 2 if mech.planar else 3
    return [np.array([(mech.frames(x)[link] @ p)[:dim] for x in b.points]).reshape(-1, dim)
            for b in curve.branches]


def trace_to_json(model, result, curve, coupler=None) -> dict:
    """The ``cuik trace --json`` document (``docs/cli.md``)."""
    from cuik.app.jsonio import box_to_lists, status_field

    from .trace import wrap

    lo0, _ = model.store.initial_box()
    names = curve.variables
    doc = {
        "model": model.name,
        "status": status_field(result.status),
        "variables": list(names),
        "branches": [{"points": wrap(b.points, lo0, curve.periodic).tolist(), "closed": b.closed,
                      "ends": list(b.ends), "singular": list(b.end_singular)} for b in curve.branches],
        "singular": [{"point": wrap(s.point, lo0, curve.periodic).tolist(), "box": box_to_lists(s.lo, s.hi),
                      "sigma": s.sigma, "branches": sorted(set(s.branches))} for s in curve.singular],
        "turning": [{"point": wrap(t.point, lo0, curve.periodic).tolist(), "variable": names[t.variable],
                     "branch": t.branch} for t in curve.turning],
        "unresolved": [{"box": box_to_lists(u.lo, u.hi), "sigma": None if math.isnan(u.sigma) else u.sigma}
                       for u in curve.unresolved],
        "finished": curve.finished,
        "solve": dict(result.stats),
        "stats": dict(curve.stats),
    }
    if coupler is not None:
        link, point, curves = coupler
        dim = curves[0].shape[1] if curves else 2   # a spatial mechanism's point and curve in 3-D
        doc["coupler"] = {"link": link, "point": point[:dim].tolist(), "branches": [c.tolist() for c in curves]}
    return doc


def trace_table(model, result, curve) -> str:
    """The branches, singular points and turning points, in lines of text."""
    from cuik.app.report import plural

    from .trace import wrap

    names = curve.variables
    lo0, _ = model.store.initial_box()

    def at(x):
        x = wrap(x, lo0, curve.periodic)
        return ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, x))

    out = [f"model {model.name} ({model.kind}), {plural(len(names), 'unknown')}, "
           f"{plural(len(model.store.primary_equations()), 'equation')}: a curve; "
           f"{plural(len(result.manifold), 'certified manifold box')}, {len(result.unknown)} unknown, "
           f"{len(result.boundary)} boundary"]
    for k, b in enumerate(curve.branches, 1):
        how = "closed loop" if b.closed else "from " + _end(b, 0) + " to " + _end(b, 1)
        out.append(f"branch {k}: {how}, {len(b.points)} points")
    if not curve.branches:
        out.append("no branch")
    if curve.singular:
        for k, s in enumerate(curve.singular, 1):
            on = ", ".join(str(i + 1) for i in sorted(set(s.branches))) or "none"
            out.append(f"singular point {k}: {at(s.point)} (smallest singular value {s.sigma:.2g}; branches {on})")
    else:
        out.append("no singular point")
    for k, u in enumerate(curve.unresolved, 1):
        sigma = ("no point of the curve found near its centre" if math.isnan(u.sigma)
                 else f"smallest singular value {u.sigma:.2g} near its centre")
        out.append(f"unresolved region {k}: {at(0.5 * (u.lo + u.hi))}, boxes the solve could not certify, "
                   f"with no sign of a singular point ({sigma})")
    for name in names:
        pts = [t for t in curve.turning if names[t.variable] == name]
        if pts:
            out.append(f"turning points of {name} ({len(pts)}): "
                       + "; ".join(f"branch {t.branch + 1} at {at(t.point)}" for t in pts))
    s = curve.stats
    out.append(f"{plural(s['branches'], 'branch')}, {plural(s['singular_points'], 'singular point')}, "
               f"{plural(s['turning_points'], 'turning point')}; {plural(s['steps'], 'certified step')}, "
               f"solve {result.stats['seconds']:.3g} s, trace {s['seconds']:.3g} s")
    if not curve.finished:
        missing = []
        if s["stalled_ends"]:
            missing.append(f"{plural(s['stalled_ends'], 'branch end')} where no step could be certified "
                           "(the Jacobian is not singular there)")
        limits = sum(e == "limit" for b in curve.branches for e in b.ends)
        if limits:
            missing.append(f"{plural(limits, 'branch end')} at the timeout or the step budget")
        if s["untraced_boxes"]:
            missing.append(f"{plural(s['untraced_boxes'], 'certified manifold box', 'certified manifold boxes')} "
                           "no branch went through")
        out.append("unfinished trace: " + "; ".join(missing))
    return "\n".join(out)


def _end(b, side: int) -> str:
    how = b.ends[side]
    if how == "singular":
        return f"singular point {b.end_singular[side] + 1}"
    return {"stalled": "an uncertified point (stalled)", "limit": "a limit"}.get(how, how)


def plot_trace(model, curve, file, joints: tuple[int, int], coupler=None) -> None:
    """The branches in the plane of two unknowns, and the coupler curve where given."""
    import numpy as np

    from cuik.app.plotting import pyplot, save_figure

    from .trace import wrap

    plt = pyplot()
    panels = 2 if coupler is not None else 1
    fig = plt.figure(figsize=(6 * panels, 5.5))
    ax = fig.add_subplot(1, panels, 1)
    i, j = joints
    names = curve.variables
    lo0, hi0 = model.store.initial_box()
    for k, b in enumerate(curve.branches):
        pts = wrap(b.points, lo0, curve.periodic)
        pieces = _pieces(pts[:, [i, j]], [c for c in (0, 1) if (i, j)[c] in curve.periodic])
        for q, seg in enumerate(pieces):
            ax.plot(seg[:, 0], seg[:, 1], color=f"C{k % 10}", lw=1.6, label=None if q else f"branch {k + 1}")
    for t in curve.turning:
        if t.variable in (i, j):
            p = wrap(t.point, lo0, curve.periodic)
            ax.plot(p[i], p[j], marker="o", ms=5, mfc="white", color=f"C{t.branch % 10}")
    for s in curve.singular:
        p = wrap(s.point, lo0, curve.periodic)
        ax.plot(p[i], p[j], marker="X", ms=11, color="crimson", ls="none")
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
    if all(c in curve.periodic for c in (i, j)):
        ax.set_xlim(lo0[i], lo0[i] + 2 * math.pi)
        ax.set_ylim(lo0[j], lo0[j] + 2 * math.pi)
    ax.set_title(f"{model.name}: {len(curve.branches)} branch(es), {len(curve.singular)} singular point(s)\n"
                 "(o: turning points of the plotted unknowns, X: singular points)", fontsize=9)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8, loc="best")
    if coupler is not None:
        link, point, curves = coupler
        mech = model.extra["mechanism"]
        dim = 2 if mech.planar else 3
        cx = fig.add_subplot(1, panels, 2, **({} if dim == 2 else {"projection": "3d"}))
        for k, c in enumerate(curves):
            cx.plot(*(c[:, d] for d in range(dim)), color=f"C{k % 10}", lw=1.6, label=f"branch {k + 1}")
        for s in curve.singular:
            q = (mech.frames(s.point)[link] @ np.append(point, 1.0))[:dim]
            cx.plot(*([v] for v in q), marker="X", ms=11, color="crimson", ls="none")
        if dim == 2:
            cx.set_aspect("equal", adjustable="datalim")
            cx.grid(True, lw=0.3)
        else:
            every = np.vstack([c for c in curves if len(c)] or [np.zeros((1, 3))])
            lo, hi = every.min(axis=0), every.max(axis=0)
            half, mid = 0.54 * float(max(hi - lo)) + 1e-9, 0.5 * (lo + hi)
            cx.set_xlim(mid[0] - half, mid[0] + half)
            cx.set_ylim(mid[1] - half, mid[1] + half)
            cx.set_zlim(mid[2] - half, mid[2] + half)
            cx.set_box_aspect((1, 1, 1))
            cx.tick_params(labelsize=6)
            cx.set_xlabel("x", fontsize=8)
            cx.set_ylabel("y", fontsize=8)
            cx.set_zlabel("z", fontsize=8)
        where = ", ".join(f"{v:g}" for v in point[:dim])
        cx.set_title(f"the curve of the point ({where}) of {link}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, file)


def _pieces(xy, periodic_axes) -> list:
    """The polyline cut where a wrapped angle jumps (more than π between two points)."""
    import numpy as np

    if len(xy) < 2:
        return [xy]
    jump = np.zeros(len(xy) - 1, dtype=bool)
    for c in periodic_axes:
        jump |= np.abs(np.diff(xy[:, c])) > math.pi
    cuts = np.nonzero(jump)[0] + 1
    return np.split(xy, cuts)


def run(args) -> int:
    """``cuik trace``: solve, trace, print (or JSON), draw; the exit status."""
    from cuik.app.cli import command_timeout, remaining, solver_options
    from cuik.app.deadline import draw_within
    from cuik.app.exit_codes import EXIT_LIMIT, exit_code
    from cuik.app.loading import load_model
    from cuik.app.plotting import check_image_path
    from cuik.core.result import Status
    from cuik.core.solver import Solver

    from .trace import MIN_STEP, StepError, check_step, trace

    if not args.step >= MIN_STEP:  # before the solve: no curve can be traced with it
        raise CuikInputError(f"{args.step:g} is below {MIN_STEP:g}, the smallest step the trace tries "
                             f"(a failed step is halved down to it, no further); the default is {DEFAULT_STEP:g}",
                             field="--step")
    model = load_model(args.model, solvable=True)
    store = model.store
    n, m = len(store.variables), len(store.primary_equations())
    if n - m != 1:
        raise CuikInputError(f"cuik trace follows a curve: {m} equations in {n} unknowns leave "
                             f"{n - m} degrees of freedom, not 1", file=args.model)
    if args.plot:
        try:
            check_image_path(args.plot)
        except CuikInputError as exc:
            raise CuikInputError(exc.message, file=exc.file, field="--plot") from None
    joints = joint_columns(args.joints, store.names)
    mech = model.extra.get("mechanism")
    if args.animate:
        from .animate import check_animation_path, drawable

        check_animation_path(args.animate)
        if not drawable(mech):
            raise CuikInputError("--animate draws planar mechanisms and spatial linkages (a linkage model)",
                                 file=args.model, field="--animate")
        if args.branch < 1:
            raise CuikInputError(f"expected a branch number from 1, got {args.branch}", field="--branch")
    point = None
    if args.point is not None:
        if mech is None:
            raise CuikInputError("--point needs a mechanism (a linkage or urdf model)", file=args.model,
                                 field="--point")
        point = parse_point(args.point, mech)
    opts = solver_options(args, model)
    opts = dataclasses.replace(opts, manifold=True)  # the trace starts from the manifold boxes
    result = Solver(store, opts).solve()
    try:  # a step too small for this curve's length (known once the manifold boxes are)
        check_step(store, result, args.step)
    except StepError as exc:
        raise CuikInputError(str(exc), file=args.model, field="--step") from None
    timeout = None if opts.timeout is None else max(remaining(command_timeout(args, model), args), 0.5)
    curve = trace(store, result, max_step=args.step, timeout=timeout)
    coupler = None
    if point is not None:
        coupler = (point[0], point[1], coupler_curves(mech, curve, *point))
    with sigint_held():   # the whole document, or nothing: a Ctrl-C now waits for it to be written
        if args.json:
            print(json.dumps(trace_to_json(model, result, curve, coupler)))
        else:
            print(trace_table(model, result, curve))
        sys.stdout.flush()
    # the picture and the animation come after the output, within the --timeout too
    limit = command_timeout(args, model)
    if args.plot:
        if not draw_within(args.plot, lambda: plot_trace(model, curve, args.plot, joints, coupler),
                           args.started, limit):
            return EXIT_LIMIT
        if not args.json:
            print(f"plot written to {args.plot}")
    if args.animate:
        if args.branch > len(curve.branches):
            raise CuikInputError(f"the trace has {len(curve.branches)} branch(es), not {args.branch}",
                                 field="--branch")
        from .animate import animate

        points = curve.branches[args.branch - 1].points
        title = f"{model.name}: branch {args.branch}"
        if not draw_within(args.animate, lambda: animate(mech, points, args.animate, title=title, trail=point),
                           args.started, limit):
            return EXIT_LIMIT
        if not args.json:
            print(f"animation written to {args.animate}")
    if result.status is Status.SOLVED and not curve.finished:  # unfinished: the exit status of a limit
        return exit_code(Status.TIME_LIMIT)
    return exit_code(result.status)
