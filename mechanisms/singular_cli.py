"""``cuik singular MODEL``: the singular configurations of a mechanism, certified.

Two cases, by the model:

- **one degree of freedom** (a linkage without its input): the loop singularities
  (``rank J < m``), or with ``--inputs J`` the output singularities for the input
  joint ``J``, or with ``--outputs J`` the input singularities for the output joint
  ``J`` (:mod:`mechanisms.singular`): boxes holding every singular configuration of
  the kind (certified when exactly one), and the certified manifold boxes of the
  curve off the singular set, with the determinant's sign;
- **d ≥ 2 degrees of freedom** (the five-bar): the same with ``d`` joints,
  ``--inputs J1,J2``: the output singularities ``det J_{-inputs} = 0`` are then a
  ``(d - 1)``-manifold (a curve), covered by the solver's manifold boxes; the boxes of
  the configuration surface off it carry the minor's sign. ``--limits J=LO:HI,...``
  narrows the search (both solves start from that box); ``--plot`` draws the boxes
  in the plane of two joints (``--joints``, default the inputs);
- **a 3-RPR** (three RPR legs to one platform; :mod:`mechanisms.parallel`): the
  parallel singularities ``det A = 0`` in the platform's pose, over a grid of
  certified cells (``--resolution``), with the legs in ``--legs LO,HI`` (the model's
  ranges where it has them); the assembly modes (the model's, legs fixed) and, for
  each two of one sign, a certified singularity-free path or a proof that there is
  none. ``--plot`` draws the constant-orientation section at ``--orientation``
  (default: the first mode's) with the modes, and the determinant along a path;
- **a planar serial arm** with ``--workspace [LINK[:X,Y]]`` (an URDF model or an
  ``.urdf`` file; :mod:`mechanisms.workspace`): boxes holding the configurations
  where the point's positional Jacobian loses rank, on every face of the joint
  limits, and their images in the plane, which hold the workspace's boundary.

Exit status: 0 when the search was complete, 3 when a limit cut it short.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from cuik.core.errors import CuikInputError
from cuik.core.sigint import sigint_held

from .trace_cli import joint_columns

#: legs' range of a 3-RPR whose model holds its legs fixed
DEFAULT_LEGS = (1.0, 40.0)
#: pose cells per axis for a 3-RPR, and the sub-cells per axis of an undecided cell
DEFAULT_RESOLUTION = 48
REFINE = 3


def configure(parser: argparse.ArgumentParser) -> None:
    """The flags of ``cuik singular``."""
    from cuik.app.arguments import add_solving_flags, positive_int

    parser.add_argument("model", help="a one-dof mechanism, or a 3-RPR")
    add_solving_flags(parser)
    parser.add_argument("--inputs", metavar="J,...",
                        help="output singularities for these input joints (one per degree of freedom)")
    parser.add_argument("--outputs", metavar="J,...",
                        help="input singularities for these output joints (one per degree of freedom)")
    parser.add_argument("--limits", metavar="J=LO:HI,...",
                        help="joint limits narrower than the model's ranges (the search stays inside them)")
    parser.add_argument("--plot", metavar="FILE", help="draw the singular set and the boxes off it (.png or .svg)")
    parser.add_argument("--joints", metavar="A,B",
                        help="the two unknowns the plot shows (default the first two; d = 2: the inputs)")
    parser.add_argument("--legs", metavar="LO,HI",
                        help=f"a 3-RPR's leg range (default the model's, or {DEFAULT_LEGS[0]:g},{DEFAULT_LEGS[1]:g})")
    parser.add_argument("--resolution", type=positive_int, default=DEFAULT_RESOLUTION,
                        help=f"a 3-RPR's pose cells per axis (default {DEFAULT_RESOLUTION})")
    parser.add_argument("--animate", metavar="FILE",
                        help="a 3-RPR moving along its first singularity-free assembly-mode change (.gif, .html, .mp4)")
    parser.add_argument("--point", metavar="LINK:X,Y",
                        help="a 3-RPR's platform point whose constant-orientation workspace the section shows "
                             "(default the platform frame's origin)")
    parser.add_argument("--orientation", type=float, metavar="PHI",
                        help="the platform orientation of a 3-RPR's plotted section (default the first mode's)")
    parser.add_argument("--workspace", nargs="?", const="", metavar="LINK[:X,Y]",
                        help="a planar serial arm (an URDF model or .urdf file): boxes holding the boundary of the "
                             "workspace of the point X,Y of LINK (default the end link's origin), and the critical "
                             "configurations they are the images of; --resolution: image boxes per axis")
    parser.add_argument("--classify", action="store_true",
                        help="with --workspace: label each image box boundary (proved: the workspace's complement "
                             "within delta), interior (reached on both sides) or undecided")


def _column(name: str | None, names: list[str], flag: str) -> int | None:
    if name is None:
        return None
    if name not in names:
        raise CuikInputError(f"no unknown {name!r} (the unknowns are {', '.join(names)})", field=flag)
    return names.index(name)


def _legs(text: str | None):
    if text is None:
        return None
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise CuikInputError(f"expected LO,HI, got {text!r}", field="--legs") from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise CuikInputError(f"expected 0 < LO < HI, got {text!r}", field="--legs")
    return lo, hi


def run(args) -> int:
    """``cuik singular``: the exit status."""
    if getattr(args, "workspace", None) is not None:   # a planar arm's workspace boundary
        from .workspace import run as run_workspace

        return run_workspace(args)
    if getattr(args, "classify", False):
        raise CuikInputError("--classify labels the images of --workspace: give --workspace [LINK[:X,Y]]",
                             field="--classify")
    from cuik.app.loading import load_model
    from cuik.app.plotting import check_image_path

    if args.plot:
        try:
            check_image_path(args.plot)
        except CuikInputError as exc:
            raise CuikInputError(exc.message, file=exc.file, field="--plot") from None
    legs = _legs(args.legs)
    if args.animate:
        from .animate import check_animation_path

        check_animation_path(args.animate)
    model = load_model(args.model, solvable=True)
    store = model.store
    n, m = len(store.variables), len(store.primary_equations())
    from .parallel import PlanarParallel

    try:
        par = PlanarParallel.from_file(model.path) if model.kind == "linkage" else None
    except (CuikInputError, KeyError, TypeError, ValueError):
        par = None
    if par is not None:
        return _run_parallel(args, model, par, legs)
    if args.animate:
        raise CuikInputError("--animate draws a 3-RPR's assembly-mode change (for a one-dof mechanism: "
                             "cuik trace --animate, cuik plan --animate)", field="--animate")
    if n - m < 1:
        raise CuikInputError(f"cuik singular handles mechanisms with degrees of freedom and 3-RPRs: {m} equations "
                             f"in {n} unknowns leave {n - m}", file=args.model)
    return _run_curve(args, model)


# -- one degree of freedom ---------------------------------------------------------

def _run_curve(args, model) -> int:
    import time

    import numpy as np

    from cuik.app.cli import command_timeout, remaining, solver_options
    from cuik.app.deadline import draw_within
    from cuik.app.exit_codes import EXIT_LIMIT, exit_code
    from cuik.core.result import Status

    from .singular import singular

    store = model.store
    names = store.names
    dof = len(store.variables) - len(store.primary_equations())
    if args.inputs and args.outputs:
        raise CuikInputError("give --inputs or --outputs, not both", field="--outputs")
    kind, drive = "loop", None
    for flag, text, k in (("--inputs", args.inputs, "output"), ("--outputs", args.outputs, "input")):
        if text:
            cols = [_column(p.strip(), names, flag) for p in text.split(",") if p.strip()]
            if len(cols) != dof or len(set(cols)) != dof:
                raise CuikInputError(f"{flag}: a mechanism with {dof} degree{'s' if dof > 1 else ''} of freedom "
                                     f"takes {dof} different joint{'s' if dof > 1 else ''}, got {text!r}",
                                     field=flag)
            kind, drive = k, (cols[0] if dof == 1 else tuple(cols))
    initial = None
    if args.limits:
        from .plan_cli import parse_limits

        lo, hi = (np.array(a, dtype=float) for a in store.initial_box())
        for j, (a, b) in parse_limits(args.limits, store).items():
            lo[j], hi[j] = max(a, lo[j]), min(b, hi[j])
        initial = (lo, hi)
    opts = solver_options(args, model)
    deadline = None if opts.timeout is None else time.perf_counter() + remaining(opts.timeout, args)
    s = singular(store, kind, drive, opts, deadline=deadline, initial=initial)
    s.stats["limits"] = None if initial is None else [initial[0].tolist(), initial[1].tolist()]
    with sigint_held():
        if args.json:
            print(json.dumps(curve_json(model, s)))
        else:
            print(curve_table(model, s))
        sys.stdout.flush()
    if args.plot:   # after the output, within the --timeout too
        joints = (joint_columns(args.joints, names) if args.joints or kind == "loop" or dof != 2
                  else tuple(drive))

        def draw():
            if dof == 1:
                plot_curve(model, s, args.plot, joints)
            else:
                plot_surface(model, s, args.plot, joints, initial)

        if not draw_within(args.plot, draw, args.started, command_timeout(args, model)):
            return EXIT_LIMIT
        if not args.json:
            print(f"plot written to {args.plot}")
    return exit_code(Status.SOLVED if s.complete else Status.TIME_LIMIT)


def _wrapped(x, periodic):
    import numpy as np

    x = np.array(x, dtype=float)
    for j in periodic:
        x[j] = math.remainder(x[j], 2 * math.pi)
    return x


def curve_json(model, s) -> dict:
    """The ``cuik singular --json`` document of a one-dof mechanism."""
    from cuik.app.jsonio import box_to_lists

    return {"model": model.name, "kind": s.kind, "drive": s.drive, "variables": s.variables,
            "complete": s.complete, "status": s.status,
            "singular": [{"box": box_to_lists(p.lo, p.hi), "point": _wrapped(p.point, s.periodic).tolist(),
                          "certified": p.certified, "loop": p.loop, "sigma": p.sigma} for p in s.points],
            "regular": [{"box": box_to_lists(r.lo, r.hi), "sign": r.sign} for r in s.regular],
            "undecided": [box_to_lists(lo, hi) for lo, hi in s.undecided], "stats": s.stats}


def curve_table(model, s) -> str:
    """The singular boxes and counts, in lines of text."""
    from cuik.app.report import plural

    if s.stats.get("dof", 1) > 1:
        return surface_table(model, s)

    what = {"loop": "loop singularities (rank J < m)",
            "output": f"output singularities for the input {', '.join(s.drive)} (det J_-{''.join(s.drive)} = 0)",
            "input": f"input singularities for the output {', '.join(s.drive)} (det J_-{''.join(s.drive)} = 0)"}
    out = [f"model {model.name} ({model.kind}), {plural(len(s.variables), 'unknown')}: {what[s.kind]}"]
    for k, p in enumerate(s.points, 1):
        x = _wrapped(p.point, s.periodic)
        at = ", ".join(f"{nm} = {v:.9g}" for nm, v in zip(s.variables, x))
        width = float(max(p.hi - p.lo))
        flag = "certified: exactly one" if p.certified else "not certified"
        loop = "; a loop singularity (smallest singular value of J {:.2g})".format(p.sigma) if p.loop else ""
        out.append(f"singular {k}: {at} (box width {width:.2g}, {flag}{loop})")
    if not s.points:
        out.append("no singular configuration" + (" (proved: the singular system has no solution)"
                                                 if s.complete else ""))
    return "\n".join(out + _off_the_set(s, "the curve"))


def surface_table(model, s) -> str:
    """:func:`curve_table` for a mechanism of ``d ≥ 2`` degrees of freedom: counts and ranges."""
    import numpy as np

    from cuik.app.report import plural

    d = s.stats["dof"]
    drive = ",".join(s.drive)
    what = {"loop": "loop singularities (rank J < m)",
            "output": f"output singularities for the inputs {drive} (det J_-{drive} = 0)",
            "input": f"input singularities for the outputs {drive} (det J_-{drive} = 0)"}
    out = [f"model {model.name} ({model.kind}), {plural(len(s.variables), 'unknown')}, {d} degrees of freedom: "
           f"{what[s.kind]}"]
    if s.stats.get("limits"):
        lo, hi = s.stats["limits"]
        narrowed = [f"{nm} in [{a:.4g}, {b:.4g}]" for nm, a, b, v0 in zip(s.variables, lo, hi, model.store.variables)
                    if a > v0.lo or b < v0.hi]
        out.append("limits: " + ", ".join(narrowed))
    if s.points:
        cert = sum(p.certified for p in s.points)
        pts = np.array([_wrapped(p.point, s.periodic) for p in s.points])
        dim = "isolated configurations" if s.kind == "loop" else f"a {d - 1}-manifold"
        out.append(f"the singular set ({dim}): {plural(len(s.points), 'box', 'boxes')}, {cert} certified "
                   f"(one sheet each), in {plural(s.stats.get('singular_clusters', 0), 'cluster')}")
        out.append("  its points range over " + ", ".join(f"{nm} [{a:.4g}, {b:.4g}]" for nm, a, b in
                                                         zip(s.variables, pts.min(axis=0), pts.max(axis=0))))
    else:
        out.append("no singular configuration" + (" (proved: the singular system has no solution)"
                                                 if s.complete else ""))
    return "\n".join(out + _off_the_set(s, "the configurations"))


def _off_the_set(s, where: str) -> list[str]:
    """The closing lines of a table: the certified boxes of ``where`` off the singular
    set (by the sign of the minor, for input and output singularities), the undecided
    ones, the time; and, for an incomplete search, what it does not prove."""
    from cuik.app.report import plural

    signs = {1: 0, -1: 0, 0: 0}
    for r in s.regular:
        signs[r.sign] += 1
    sign_text = (f" (det > 0 on {signs[1]}, det < 0 on {signs[-1]})" if s.kind != "loop" else "")
    out = [f"{plural(len(s.regular), 'certified box', 'certified boxes')} of {where} off the singular set"
           f"{sign_text}, {len(s.undecided)} undecided; {s.stats['seconds']:.3g} s"]
    if not s.complete:
        out.append(f"incomplete search ({s.status}): a singular configuration may lie outside the boxes above")
    return out


def plot_surface(model, s, file, joints, limits=None) -> None:
    """A ``d ≥ 2`` singular set in the plane of two joints: the boxes off it by the minor's
    sign (one panel per sign: the two sides overlap in the plane), the undecided boxes, and
    the singular set's boxes and points."""
    import numpy as np
    from matplotlib.collections import PolyCollection

    from cuik.app.plotting import pyplot, save_figure

    plt = pyplot()
    i, j = joints
    signs = (1, -1) if s.kind != "loop" else (0,)
    fig, axes = plt.subplots(1, len(signs), figsize=(6.0 * len(signs), 5.6), squeeze=False)
    colour = {1: "C0", -1: "C1", 0: "C2"}
    if limits is not None:
        box = (limits[0][i], limits[1][i], limits[0][j], limits[1][j])
    else:
        box = (-math.pi, math.pi, -math.pi, math.pi)

    def rects(boxes):
        """The boxes' projections as polygons, for one collection (fast with many boxes)."""
        a = np.array([[b[0][i], b[0][j], b[1][i], b[1][j]] for b in boxes]).reshape(-1, 4)
        return np.stack([a[:, [0, 1]], a[:, [2, 1]], a[:, [2, 3]], a[:, [0, 3]]], axis=1)

    pts = np.array([_wrapped(p.point, s.periodic) for p in s.points]).reshape(-1, len(s.variables))
    undecided = rects(s.undecided)
    singular_boxes = rects([(p.lo, p.hi) for p in s.points])
    for ax, sign in zip(axes[0], signs):
        ax.add_collection(PolyCollection(rects([(r.lo, r.hi) for r in s.regular if r.sign == sign]),
                                         facecolors=colour[sign], edgecolors="none", alpha=0.25))
        ax.add_collection(PolyCollection(undecided, facecolors="none", edgecolors="0.45", linewidths=0.3))
        ax.add_collection(PolyCollection(singular_boxes, facecolors="none", edgecolors="crimson", linewidths=0.6))
        if len(pts):
            ax.plot(pts[:, i], pts[:, j], ".", ms=2.5, color="k")
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_xlabel(s.variables[i])
        ax.set_ylabel(s.variables[j])
        count = sum(r.sign == sign for r in s.regular)
        side = {1: "det > 0", -1: "det < 0", 0: "off the set"}[sign]
        ax.set_title(f"{count} certified boxes with {side} (shaded), grey: undecided", fontsize=8)
        ax.grid(True, lw=0.3)
    what = {"loop": "loop singularities", "output": f"output singularities for {','.join(s.drive)}",
            "input": f"input singularities for {','.join(s.drive)}"}[s.kind]
    fig.suptitle(f"{model.name}: {what}: {len(s.points)} boxes (red), their points (black)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, file)


def plot_curve(model, s, file, joints) -> None:
    """The certified boxes off the singular set (by sign), the undecided ones, and the singular boxes."""
    from cuik.app.plotting import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.2, 5.6))
    i, j = joints
    colour = {1: "C0", -1: "C1", 0: "C2"}
    for r in s.regular:
        ax.add_patch(plt.Rectangle((r.lo[i], r.lo[j]), r.hi[i] - r.lo[i], r.hi[j] - r.lo[j],
                                   fc=colour[r.sign], ec=colour[r.sign], alpha=0.45, lw=0.4))
    for lo, hi in s.undecided:
        ax.add_patch(plt.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], fc="none", ec="0.3", lw=0.6))
    for p in s.points:
        ax.plot(p.point[i], p.point[j], marker="X", ms=11, color="crimson", ls="none")
    ax.set_xlim(-math.pi, math.pi)
    ax.set_ylim(-math.pi, math.pi)
    ax.set_xlabel(s.variables[i])
    ax.set_ylabel(s.variables[j])
    legend = ("certified boxes off the set" if s.kind == "loop"
              else "certified boxes: blue det > 0, orange det < 0")
    ax.set_title(f"{model.name}: {s.kind} singularities ({len(s.points)}, X)\n{legend}; grey: undecided",
                 fontsize=9)
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    save_figure(fig, file)


# -- 3-RPR -------------------------------------------------------------------------

def assembly_modes(model, par, options=None):
    """The assembly modes of a 3-RPR model with its legs fixed: ``[(pose, cluster)]``."""
    import numpy as np

    from cuik.core.solver import Solver

    result = Solver(model.store, options).solve()
    out = []
    for c in result.solutions:
        x = 0.5 * (np.asarray(c.lo) + np.asarray(c.hi))
        out.append((par.pose(dict(zip(model.store.names, x))), c))
    return out, result


def analyse_parallel(model, par, legs=None, resolution=DEFAULT_RESOLUTION, options=None, deadline=None):
    """Grid, modes and the connection of every two modes of one sign: a dict."""
    import numpy as np

    from .parallel import classify, connect

    fixed = all(leg.lo == leg.hi for leg in par.legs)
    if legs is None and fixed:
        legs = DEFAULT_LEGS
    ranges = [(leg.lo, leg.hi) for leg in par.legs]
    modes, result = assembly_modes(model, par, options) if fixed else ([], None)   # at the fixed lengths
    if legs is not None:
        for leg in par.legs:
            leg.lo, leg.hi = legs
    if fixed:
        for leg, (rho, _) in zip(par.legs, ranges):
            if not leg.lo <= rho <= leg.hi:
                raise CuikInputError(f"the leg length {rho:g} of {leg.names[1]} is outside --legs "
                                     f"{leg.lo:g},{leg.hi:g}", field="--legs")
    grid = classify(par, (resolution,) * 3, refine=(REFINE,), deadline=deadline)
    links = []
    for a in range(len(modes)):
        for b in range(a + 1, len(modes)):
            if np.sign(par.det(modes[a][0])) == np.sign(par.det(modes[b][0])):
                links.append((a, b, connect(par, grid, modes[a][0], modes[b][0])))
    return {"grid": grid, "modes": modes, "links": links, "result": result, "fixed_lengths": ranges}


def _run_parallel(args, model, par, legs) -> int:
    from cuik.app.cli import command_timeout, solver_options
    from cuik.app.deadline import draw_within
    from cuik.app.exit_codes import EXIT_LIMIT, exit_code
    from cuik.core.result import Status

    if args.inputs or args.outputs:
        raise CuikInputError("a 3-RPR's inputs are its legs: --inputs/--outputs are for one-dof mechanisms",
                             field="--inputs" if args.inputs else "--outputs")
    import time

    from cuik.app.cli import remaining

    point = (0.0, 0.0)
    if args.point is not None:
        link, sep, xy = args.point.partition(":")
        try:
            point = tuple(float(v) for v in xy.split(","))
        except ValueError:
            point = ()
        if not sep or len(point) != 2 or not all(math.isfinite(v) for v in point):
            raise CuikInputError(f"expected LINK:X,Y, got {args.point!r}", field="--point")
        if link != par.platform:
            raise CuikInputError(f"the workspace is of a point of the platform {par.platform!r}, not {link!r}",
                                 field="--point")
    opts = solver_options(args, model)
    deadline = None if opts.timeout is None else time.perf_counter() + remaining(opts.timeout, args)
    info = analyse_parallel(model, par, legs, args.resolution, opts, deadline)
    info["point"] = point
    info["section"] = section(par, info, args.orientation, point)
    with sigint_held():
        if args.json:
            print(json.dumps(parallel_json(model, par, info)))
        else:
            print(parallel_table(model, par, info))
        sys.stdout.flush()
    limit = command_timeout(args, model)   # the drawings come after the output, within the --timeout too
    if args.plot:
        if not draw_within(args.plot, lambda: plot_parallel(model, par, info, args.plot, args.orientation,
                                                            info["point"]), args.started, limit):
            return EXIT_LIMIT
        if not args.json:
            print(f"plot written to {args.plot}")
    if args.animate:
        paths = [(a, b, cn) for a, b, cn in info["links"] if cn.path is not None]
        if paths:
            if not draw_within(args.animate, lambda: animate_change(par, *paths[0], args.animate, model.name),
                               args.started, limit):
                return EXIT_LIMIT
            if not args.json:
                print(f"animation written to {args.animate}")
        elif not args.json:
            print("no animation: no singularity-free path was found")
    result = info["result"]
    stopped = (result is not None and result.status.stopped) or not info["grid"].stats["finished"]
    return exit_code(Status.TIME_LIMIT if stopped else Status.SOLVED)


def section(par, info, orientation, point, shape=(240, 240)) -> dict:
    """The constant-orientation section at ``orientation`` (default the first mode's) of the
    platform point ``point``: its cells' verdicts (:func:`mechanisms.parallel.slice_boxes`)."""
    import numpy as np

    from .parallel import slice_boxes

    modes = info["modes"]
    phi = orientation if orientation is not None else (float(modes[0][0][2]) if modes else 0.0)
    bounds, sign, inside = slice_boxes(par, phi, shape, point=point)
    return {"phi": phi, "point": list(point), "bounds": bounds, "sign": sign, "inside": inside,
            "counts": {"inside": int(np.sum(inside > 0)), "boundary": int(np.sum(inside == 0)),
                       "outside": int(np.sum(inside < 0)),
                       "inside_positive": int(np.sum((inside > 0) & (sign > 0))),
                       "inside_negative": int(np.sum((inside > 0) & (sign < 0))),
                       "inside_singular": int(np.sum((inside > 0) & (sign == 0)))}}


def parallel_json(model, par, info) -> dict:
    """The ``cuik singular --json`` document of a 3-RPR."""
    grid = info["grid"]
    sec = info.get("section")
    return {"section": None if sec is None else {"phi": sec["phi"], "point": sec["point"],
                                                 "bounds": sec["bounds"].tolist(), "shape": list(sec["sign"].shape),
                                                 "cells": sec["counts"]},
            "model": model.name, "kind": "parallel", "legs": [[leg.lo, leg.hi] for leg in par.legs],
            "pose_bounds": grid.bounds.tolist(), "resolution": list(grid.shape), "cells": grid.stats,
            "modes": [{"pose": q.tolist(), "det": float(par.det(q)), "certified": bool(c.certified)}
                      for q, c in info["modes"]],
            "links": [{"modes": [a, b], "verdict": cn.verdict, "reason": cn.reason,
                       "path": None if cn.path is None else cn.path.tolist()} for a, b, cn in info["links"]]}


def parallel_table(model, par, info) -> str:
    """Modes, cells and the verdict for every two modes of one sign."""
    grid = info["grid"]
    st = grid.stats
    out = [f"model {model.name}: a 3-RPR, parallel singularities det A = 0 in the platform pose (x, y, phi); "
           f"legs in [{par.legs[0].lo:g}, {par.legs[0].hi:g}]",
           f"pose grid {'x'.join(map(str, grid.shape))}: {st['certified_positive']} cells certified det > 0, "
           f"{st['certified_negative']} det < 0, {st['outside']} outside the legs' ranges, "
           f"{st['undecided']} undecided (the singular surface and the workspace boundary); {st['seconds']:.3g} s"]
    for k, (q, c) in enumerate(info["modes"], 1):
        out.append(f"mode {k}: x = {q[0]:.6g}, y = {q[1]:.6g}, phi = {q[2]:.6g}, det A = {par.det(q):.4g}"
                   + (" (certified)" if c.certified else ""))
    joined = 0
    sec = info.get("section")
    if sec is not None:
        c = sec["counts"]
        out.append(f"section at phi = {sec['phi']:.6g}, workspace of the platform point ({sec['point'][0]:g}, "
                   f"{sec['point'][1]:g}): {c['inside']} cells inside ({c['inside_positive']} det > 0, "
                   f"{c['inside_negative']} det < 0, {c['inside_singular']} on the singularity curve), "
                   f"{c['boundary']} on the workspace boundary, {c['outside']} outside")
    if not st["finished"]:
        out.append("the grid was cut short (timeout or Ctrl-C): the cells not reached are undecided")
    for a, b, cn in info["links"]:
        joined += cn.verdict == "path"
        out.append(f"modes {a + 1} and {b + 1}: {cn.verdict}: {cn.reason}")
    if info["modes"]:
        verdict = ("cuspidal: two assembly modes are joined without crossing a singularity"
                   if joined else "no singularity-free assembly-mode change found")
        out.append(verdict)
    return "\n".join(out)


def plot_parallel(model, par, info, file, orientation=None, point=(0.0, 0.0)) -> None:
    """The section at ``orientation`` (certified cells by sign, undecided, modes), and the
    determinant and the leg lengths along the first certified path."""
    import numpy as np

    from cuik.app.plotting import pyplot, save_figure

    from .parallel import densify

    plt = pyplot()
    paths = [(a, b, cn) for a, b, cn in info["links"] if cn.path is not None]
    fig, axes = plt.subplots(1, 2 if paths else 1, figsize=(12 if paths else 6.5, 5.6), squeeze=False)
    ax = axes[0, 0]
    modes = info["modes"]
    sec = section(par, info, orientation, point)
    phi, bounds, sign, inside = sec["phi"], sec["bounds"], sec["sign"], sec["inside"]
    img = np.full(sign.shape, 0.0)
    img[(sign > 0) & (inside > 0)] = 1.0
    img[(sign < 0) & (inside > 0)] = -1.0
    img[inside < 0] = np.nan
    ax.imshow(img.T, origin="lower", extent=(*bounds[0], *bounds[1]), cmap="coolwarm", vmin=-1.6, vmax=1.6,
              interpolation="nearest")
    und = ((sign == 0) | (inside == 0)) & (inside >= 0)
    ys, xs = np.nonzero(und.T)
    step = (bounds[:, 1] - bounds[:, 0]) / np.array(sign.shape)
    ax.plot(bounds[0, 0] + (xs + 0.5) * step[0], bounds[1, 0] + (ys + 0.5) * step[1], ",", color="k")
    for k, (q, _) in enumerate(modes, 1):
        c, s = math.cos(q[2]), math.sin(q[2])
        positive = par.det(q) > 0
        q = (q[0] + c * point[0] - s * point[1], q[1] + s * point[0] + c * point[1], q[2])   # the point's position
        ax.plot(q[0], q[1], "o", ms=7, mfc="white" if positive else "k", mec="k")
        ax.annotate(f"{k} (phi {q[2]:.2f})", (q[0], q[1]), fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"{model.name}: section at phi = {phi:.4g}, point ({point[0]:g}, {point[1]:g})"
                 "\nred det A > 0, blue det A < 0 (certified cells), "
                 "black: undecided (singular curve, workspace boundary)", fontsize=8)
    if paths:
        a, b, cn = paths[0]
        pts = densify(cn.path, 0.02)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        bx = axes[0, 1]
        bx.plot(s, par.det(pts), color="C3", label="det A")
        bx.axhline(0.0, color="k", lw=0.6)
        bx.set_xlabel("arc length in (x, y, phi)")
        bx.set_ylabel("det A")
        cx = bx.twinx()
        for i in range(3):
            cx.plot(s, par.lengths(pts)[:, i], lw=0.9, ls="--", color=f"C{i}", label=f"rho{i + 1}")
        cx.set_ylabel("leg lengths")
        bx.set_title(f"modes {a + 1} -> {b + 1} without crossing det A = 0 ({len(cn.path) - 2} certified cells)",
                     fontsize=9)
        bx.legend(loc="upper left", fontsize=7)
        cx.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    save_figure(fig, file)


def animate_change(par, a: int, b: int, connection, file, name: str = "3-RPR"):
    """The 3-RPR moving from mode ``a`` to mode ``b`` along ``connection.path`` (densified at
    0.02 in the pose: every pose drawn is in a certified cell). Returns the poses drawn."""
    import numpy as np

    from .animate import MAX_FRAMES, frames, write_frames
    from .parallel import densify

    poses = densify(connection.path, 0.02)
    poses = poses[frames(poses, MAX_FRAMES)]
    write_frames([par.drawn(q) for q in poses], file,
                 title=f"{name}: mode {a + 1} to mode {b + 1}, det A {'>' if connection.sign > 0 else '<'} 0")
    return np.asarray(poses)
