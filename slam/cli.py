"""``cuik slam`` and ``cuik simulate``: the SLAM front end's commands.

:mod:`slam.frontend` registers them with the application layer, which adds the
common flags (``--json``, ``--epsilon``, ``--no-bisect``, ``--max-boxes``,
``--timeout``).
SLAM never bisects, so ``--epsilon``, ``--no-bisect`` and ``--max-boxes`` change
nothing; ``--timeout`` stops between steps (exit 3, the boxes of the steps done).

This is the command layer: the library (:mod:`slam.select`, :mod:`slam.plot`)
raises errors that name no flag, and the functions here put the flag on them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from cuik.app.arguments import positive_int as _positive_int
from cuik.app.exit_codes import EXIT_LIMIT, EXIT_OK
from cuik.app.plotting import check_image_path
from cuik.core.errors import CuikInputError

#: the flag of every keyword argument of :func:`slam.select.left_out`
SELECTION_FLAGS = {"drop": "--drop", "only": "--only", "closure_gap": "--closure-gap"}


def configure_slam_parser(parser: argparse.ArgumentParser) -> None:
    """The flags of ``cuik slam`` that only SLAM has."""
    parser.add_argument("--no-landmarks", action="store_true", help="odometry only")
    parser.add_argument("--no-reduction", action="store_true",
                        help="plain interval arithmetic, without the paper's overestimation reductions")
    parser.add_argument("--tight", action="store_true",
                        help="narrow the final boxes by CID on the frames' poses (slow: small maps only)")
    parser.add_argument("--steps", type=_positive_int, metavar="K",
                        help="the first K steps only (of a pose graph: its first K poses)")
    parser.add_argument("--sigma", type=_positive_float, metavar="K", default=None,
                        help="a pose graph's bounds: ±K standard deviations per component (default 3); "
                             "the boxes hold every configuration whose errors lie inside them")
    parser.add_argument("--plot", metavar="FILE", help="draw the boxes (.png or .svg)")
    parser.add_argument("--drop", action="append", default=[], type=_drop, metavar="STEP:LANDMARK",
                        help="leave out the observation of LANDMARK at step STEP (repeatable)")
    parser.add_argument("--only", action="append", metavar="LANDMARK",
                        help="keep the observations of this landmark only (repeatable)")
    parser.add_argument("--no-closure", action="store_true",
                        help="leave out the re-observations of a landmark last seen more than "
                             "--closure-gap steps earlier (they close loops of the path)")
    parser.add_argument("--closure-gap", type=_positive_int, metavar="K", default=None,
                        help="steps between two observations of a landmark that still make a local "
                             "cycle (default 2; with --no-closure)")


def _positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _drop(text: str) -> tuple[int, str]:
    from .select import parse_drop
    try:
        return parse_drop(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _on_flag(flag: str, function, *args, **kwargs):
    """Call ``function``; an input error it raises without a field is put on ``flag``."""
    try:
        return function(*args, **kwargs)
    except CuikInputError as exc:
        raise CuikInputError(exc.message, file=exc.file, field=exc.field or flag) from None


def session_from_args(args, scenario):
    """The :class:`~slam.online.SlamSession` that the flags of ``cuik slam`` ask for
    (before any step): arithmetic, landmarks and the observations left out.

    Raises
    ------
    CuikInputError
        On the flag at fault, for a selection of observations that does not fit
        the scenario (:class:`~slam.select.SelectionError`).
    """
    from .online import SlamSession
    from .select import DEFAULT_CLOSURE_GAP, SelectionError, closure_filter, observation_filter
    gap = getattr(args, "closure_gap", None)
    if gap is not None and not getattr(args, "no_closure", False):
        raise CuikInputError("--closure-gap goes with --no-closure", field="--closure-gap")
    try:
        gap = DEFAULT_CLOSURE_GAP if gap is None else gap
        no_closure = getattr(args, "no_closure", False)
        use = observation_filter(scenario, drop=getattr(args, "drop", None) or (),
                                 only=getattr(args, "only", None), no_closure=no_closure, closure_gap=gap)
        use_closure = closure_filter(scenario, no_closure=no_closure, closure_gap=gap)
    except SelectionError as exc:
        raise CuikInputError(str(exc), field=SELECTION_FLAGS[exc.argument]) from None
    return SlamSession(name=scenario.name, reduction=not args.no_reduction,
                       landmarks=not args.no_landmarks, odometry_noise=scenario.odometry_noise, use=use,
                       use_closure=use_closure)


def slam_parser() -> argparse.ArgumentParser:
    """A parser of the SLAM flags alone (for :mod:`slam.figures` and tests)."""
    p = argparse.ArgumentParser(prog="cuik slam", add_help=False)
    configure_slam_parser(p)
    return p


def configure_simulate_parser(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``cuik simulate``."""
    from .simulate import PRESETS
    parser.add_argument("preset", help=f"one of: {', '.join(PRESETS)}")
    parser.add_argument("--seed", type=_seed, default=1, help="seed of the measurement errors (default 1)")
    parser.add_argument("--out", metavar="FILE", help="write the scenario here (default: stdout)")
    parser.add_argument("--sensor", choices=("pose", "point", "bearing_range"), default="pose",
                        help="what a landmark observation measures: its frame (default), its position, "
                             "or its bearing and range")
    parser.add_argument("--closures", action="store_true",
                        help="eight only: pose-to-pose loop closures on the second lap")


def _seed(text: str) -> int:
    """argparse type: a seed of the random measurement errors, an integer >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def _interval(lo, hi, i):
    return [float(lo[i]), float(hi[i])]


def _entry(name, box, ident=None):
    lo, hi = box
    out = {"name": name}
    if ident is not None:
        out["id"] = ident
    out.update({"x": _interval(lo, hi, 0), "y": _interval(lo, hi, 1), "theta": _interval(lo, hi, 2)})
    return out


def read_input(path, *, sigma=None, steps=None):
    """The scenario of ``cuik slam PATH``: a TOML scenario or a pose graph, by content.

    Raises
    ------
    CuikInputError
        On ``--sigma`` with a TOML scenario (which gives its own bounds), and
        every fault of the file (:class:`~cuik.core.errors.ModelError`).
    """
    from .datasets import DEFAULT_SIGMA, is_pose_graph, read_pose_graph
    from .scenario import read_scenario
    if is_pose_graph(path):
        return read_pose_graph(path, sigma=DEFAULT_SIGMA if sigma is None else sigma, max_poses=steps)
    if sigma is not None:
        raise CuikInputError("goes with a pose graph (g2o, TORO, GTSAM): a scenario gives its own bounds",
                             field="--sigma")
    return read_scenario(path)


def _row(name, box, truth):
    from .enclosure import contains
    lo, hi = box
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    h = [(b - a) / 2 for a, b in zip(lo, hi)]
    inside = "-" if truth is None else ("yes" if contains(box, truth) else "NO")
    return (f"{name:>12} {c[0]:10.4f} {c[1]:10.4f} {c[2]:9.4f}   ±{h[0]:<9.4f} ±{h[1]:<9.4f} "
            f"±{h[2]:<8.5f} {inside}")


def run_slam(args) -> int:
    """Run a scenario step by step and print (or ``--json``) every enclosure."""
    from .enclosure import report
    if args.plot:  # before the work, not after
        _on_flag("--plot", check_image_path, args.plot)
    scenario = read_input(args.model, sigma=getattr(args, "sigma", None), steps=args.steps)
    t0 = time.perf_counter()
    session = session_from_args(args, scenario)
    todo = scenario.steps[: args.steps or len(scenario.steps)]
    status = EXIT_OK
    timeout = getattr(args, "timeout", None)
    interrupted = False
    try:
        for st in todo:
            if timeout is not None and time.perf_counter() - t0 > timeout:
                status = EXIT_LIMIT
                break
            session.add_step(st, noise=scenario.odometry_noise)
    except KeyboardInterrupt:
        # Ctrl-C: every contraction done so far was sound, so the boxes of the
        # steps processed are still enclosures; report them rather than lose them
        status, interrupted = EXIT_LIMIT, True
    poses, lms = report(session, tight=getattr(args, "tight", False))
    seconds = time.perf_counter() - t0
    truth = scenario.truth
    ids = scenario.pose_ids
    if args.json:
        doc = {"scenario": scenario.name, "steps": session.steps,
               "poses": [_entry(n, b, ids[int(n) - 1] if ids else None) for n, b in poses],
               "landmarks": [_entry(n, b) for n, b in lms],
               "rejected": session.rejected,
               "stats": {"cycles": session.cycles, "seconds": round(seconds, 6),
                         "contractions": session.prop.steps, "reduction": not args.no_reduction,
                         "landmarks": not args.no_landmarks, "complete": status == EXIT_OK}}
        print(json.dumps(doc))
    else:
        print(f"scenario {scenario.name}: {session.steps} steps, {session.cycles} cycles, "
              f"{'reduced' if not args.no_reduction else 'plain'} arithmetic, "
              f"{'with' if not args.no_landmarks else 'without'} landmarks, {seconds:.3f} s")
        head = f"{'frame':>12} {'x':>10} {'y':>10} {'theta':>9}   {'half-widths':<31} truth inside"
        print(head)
        for n, b in poses:
            print(_row(ids[int(n) - 1] if ids else n, b, truth.poses[int(n) - 1] if truth else None))
        for n, b in lms:
            print(_row(n, b, truth.landmarks.get(n) if truth else None))
        for r in session.rejected:
            what = f"closure to pose {r['closure']}" if r.get("closure") else f"landmark {r['landmark']}"
            print(f"rejected: step {r['step']}, {what}: {r['reason']}")
        if status == EXIT_LIMIT:
            why = "interrupted" if interrupted else "stopped by --timeout"
            print(f"{why} after {session.steps} of {len(todo)} steps")
    if args.plot:
        from .plot import draw
        sub = truth
        if truth is not None:
            from .scenario import Truth
            seen = {n for n, _ in lms}
            sub = Truth(truth.poses[: session.steps], {k: v for k, v in truth.landmarks.items() if k in seen})
        _on_flag("--plot", draw, [(poses, lms)], args.plot, truth=sub,
                 title=f"{scenario.name}: {session.steps} steps")
    return status


def run_simulate(args) -> int:
    """Write the scenario of a preset with ground truth."""
    from .scenario import to_toml
    from .simulate import simulate
    options = {"sensor": args.sensor} if getattr(args, "sensor", "pose") != "pose" else {}
    if getattr(args, "closures", False):
        if args.preset != "eight":
            raise CuikInputError("pose-to-pose closures are simulated on the eight preset only", field="--closures")
        options["closures"] = True
    text = to_toml(simulate(args.preset, args.seed, **options))
    if args.out:
        try:
            Path(args.out).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise CuikInputError(f"cannot write: {exc.strerror or exc}", file=args.out, field="--out") from None
    else:
        sys.stdout.write(text)
    return EXIT_OK
