"""``cuik slam`` and ``cuik simulate``: the SLAM front end's commands.

:mod:`slam.frontend` registers them with the application layer, which adds the
common flags (``--json``, ``--epsilon``, ``--no-bisect``, ``--max-boxes``,
``--timeout``).
SLAM never bisects, so ``--epsilon``, ``--no-bisect``, ``--max-boxes`` and ``--shave``
are refused (:func:`refuse_solver_flags`, exit 2); ``--timeout`` bounds the whole
command, from the process start to the output (exit 3, the boxes of the steps done,
see :func:`run_slam`).

This is the command layer: the library (:mod:`slam.select`, :mod:`slam.plot`)
raises errors that name no flag, and the functions here put the flag on them.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from cuik.app.arguments import positive_int as _positive_int
from cuik.app.exit_codes import EXIT_LIMIT, EXIT_OK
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
    parser.add_argument("--hull", choices=("auto", "on", "off"), default="auto",
                        help="narrow the final boxes by bound tightening on the links' linear relaxation, "
                             "close to the feasible set's hull (auto, the default: maps of at most 24 frames)")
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
    parser.add_argument("--outliers", type=_outliers, default="reject", metavar="reject|minimal|q=K",
                        help="a measurement that proves the map inconsistent: reject it, the newest "
                             "(default), or drop the smallest set of closures, observations and odometry "
                             "hypotheses that leaves the map consistent, revising earlier decisions "
                             "(minimal); q=K: boxes that hold with up to K wrong loop closures "
                             "(the q-relaxed intersection, K+1 runs)")
    parser.add_argument("--ambiguity", choices=("hull", "first"), default=None,
                        help="with --outliers minimal, an odometry with two hypotheses that the data does "
                             "not tell apart: keep the hull of both (default: every box holds both "
                             "outcomes) or the hypothesis read first (first)")


def _positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _outliers(text: str) -> str:
    """argparse type of ``--outliers``: ``reject``, ``minimal`` or ``q=K`` (K >= 0)."""
    if text in ("reject", "minimal"):
        return text
    if text.startswith("q="):
        k = text[2:]
        if k.isdigit():
            return f"q={int(k)}"
    raise argparse.ArgumentTypeError(f"expected reject, minimal or q=K (K an integer >= 0), got {text!r}")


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
    return SlamSession(name=scenario.name, odometry_noise=scenario.odometry_noise,
                       **session_options(args, scenario))


def session_options(args, scenario) -> dict:
    """The keyword arguments of :class:`~slam.online.SlamSession` (and of
    :func:`slam.outliers.run_minimal`) that the flags ask for: arithmetic,
    landmarks and the observations left out (errors as :func:`session_from_args`)."""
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
    return {"reduction": not args.no_reduction, "landmarks": not args.no_landmarks, "use": use,
            "use_closure": use_closure}


def slam_parser() -> argparse.ArgumentParser:
    """A parser of the SLAM flags alone (for :mod:`slam.figures` and tests)."""
    p = argparse.ArgumentParser(prog="cuik slam", add_help=False)
    configure_slam_parser(p)
    return p


#: the names of :data:`slam.simulate.PRESETS`, here so that building the parser
#: (``cuik --help``) does not import the simulator (and sympy through it)
PRESET_NAMES = ("lobby", "eight", "city")


def configure_simulate_parser(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``cuik simulate`` (cheap: imports nothing of the simulator)."""
    parser.add_argument("preset", help=f"one of: {', '.join(PRESET_NAMES)}")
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


def read_input(path, *, sigma=None, steps=None, deadline=None):
    """The scenario of ``cuik slam PATH``: a TOML scenario or a pose graph, by content.

    A pose graph is read as a stream, its numbers only for the first ``steps``
    poses, and stopped at the :func:`time.perf_counter` time ``deadline``
    (:class:`~slam.datasets.ReadStopped`).

    Raises
    ------
    CuikInputError
        On ``--sigma`` with a TOML scenario (which gives its own bounds), and
        every fault of the file (:class:`~cuik.core.errors.ModelError`), a binary
        file among them.
    ReadStopped
        When the deadline came while a pose graph was read.
    """
    from .datasets import DEFAULT_SIGMA, is_pose_graph, not_another_format, not_binary, read_pose_graph
    from .scenario import read_scenario
    not_binary(path)
    if is_pose_graph(path):
        return read_pose_graph(path, sigma=DEFAULT_SIGMA if sigma is None else sigma, max_poses=steps,
                               deadline=deadline)
    not_another_format(path)
    if sigma is not None:
        raise CuikInputError("goes with a pose graph (g2o, TORO, GTSAM): a scenario gives its own bounds",
                             field="--sigma")
    return read_scenario(path)


#: the flags every solving command has that a SLAM run has no use for (it never bisects)
NOT_FOR_SLAM = {"epsilon": "--epsilon", "no_bisect": "--no-bisect", "max_boxes": "--max-boxes",
                "shave": "--shave"}


def refuse_solver_flags(args) -> None:
    """Refuse the bisection flags on ``cuik slam``, which never bisects.

    Raises
    ------
    CuikInputError
        Naming the first such flag given.

    Examples
    --------
    >>> import argparse
    >>> refuse_solver_flags(argparse.Namespace(epsilon=None, no_bisect=False))
    >>> try:
    ...     refuse_solver_flags(argparse.Namespace(epsilon=1e-3))
    ... except CuikInputError as exc:
    ...     print(exc.field)
    --epsilon
    """
    for dest, flag in NOT_FOR_SLAM.items():
        value = getattr(args, dest, None)
        if value is not None and value is not False:
            raise CuikInputError("does not apply to `cuik slam`: SLAM never bisects (it contracts the box step "
                                 "by step); the limit of a run is --timeout or --steps", field=flag)


def command_start() -> float:
    """The :func:`time.perf_counter` time at which this process started, so that
    ``--timeout`` counts the interpreter's start-up and the imports too (Linux:
    ``/proc/self/stat``); elsewhere, now."""
    now = time.perf_counter()
    try:
        import os
        with open("/proc/self/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        start = int(fields[19]) / os.sysconf("SC_CLK_TCK")          # since boot
        with open("/proc/uptime", encoding="ascii") as f:
            uptime = float(f.read().split()[0])
        age = uptime - start
    except (OSError, ValueError, IndexError, AttributeError):
        return now
    return now - age if 0.0 <= age < 60.0 else now


@dataclass
class Outcome:
    """What the run piece of ``cuik slam`` made, for the output pieces (:func:`write_output`,
    :func:`draw_plot`): the boxes and what they rest on, in one shape for every
    ``--outliers`` mode.

    ``source`` has the run's ``links``, ``rejected`` and ``rejected_keys`` (a
    :class:`~slam.online.SlamSession`, or the :class:`~slam.relaxed.Relaxed` of
    ``q=K``); ``poses`` and ``landmarks`` are :func:`slam.enclosure.report`'s lists;
    ``done`` the steps completed of ``todo``; ``stop`` None, ``"timeout"`` or
    ``"interrupted"``; ``head`` the table's first line without its seconds;
    ``stats`` the JSON's mode-specific ``stats`` (after the common ones); ``notes``
    the table's lines after the measurements; ``rests_on`` (``q=K``) pose name ->
    the closures its proof rests on.
    """

    mode: str
    source: object
    poses: list
    landmarks: list
    done: int
    todo: int
    stop: str | None
    cycles: int
    contractions: int
    head: str
    stats: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    assumes: str = ""
    rests_on: dict | None = None


def run_slam(args) -> int:
    """Run a scenario step by step and print (or ``--json``) every enclosure.

    Three pieces: the flags (:func:`check_flags`, before any work), the run
    (:func:`run_single` for ``--outliers reject|minimal``, :func:`run_q_relaxed` for
    ``q=K``: an :class:`Outcome`), and the output (:func:`write_output`: the JSON
    document of :func:`json_lines` or the table of :func:`table_lines`; then
    :func:`draw_plot`).

    ``--timeout T`` bounds the whole command: the steps stop at T (counted from
    the process start), the final enclosures are stopped at T too (the cheap
    tree-path boxes of :func:`slam.enclosure.tree_enclosures` are reported for
    what was not done), and the output follows. Ctrl-C at any moment after the
    scenario is read gives the same: exit 3, every box made so far, sound.
    """
    t0 = command_start()
    check_flags(args)
    from .datasets3d import is_3d_pose_graph
    if is_3d_pose_graph(args.model):   # SE(3) pose graphs: the 3-D path (slam/cli3d.py)
        from .cli3d import run_slam3d
        return run_slam3d(args, t0)
    check_planar_flags(args)
    timeout = getattr(args, "timeout", None)
    deadline = None if timeout is None else t0 + timeout
    from .datasets import ReadStopped
    try:
        scenario = read_input(args.model, sigma=getattr(args, "sigma", None), steps=args.steps, deadline=deadline)
    except ReadStopped as stopped:
        return _stopped_reading(args, stopped, t0)
    options = session_options(args, scenario)
    if args.steps and args.steps > len(scenario.steps):
        from cuik.app.report import plural
        what = plural(len(scenario.steps), "pose" if scenario.pose_ids else "step")
        print(f"cuik: note: --steps {args.steps}: {args.model} has only {what}; "
              f"running all of them", file=sys.stderr)
    from .relaxed_common import relaxed_q
    q = relaxed_q(getattr(args, "outliers", "reject"))
    outcome = (run_single(args, scenario, options, deadline) if q is None
               else run_q_relaxed(args, scenario, q, options, deadline))
    if outcome is None:       # Ctrl-C before the odometry's run of q=K ended: nothing sound is complete
        print("cuik: interrupted", file=sys.stderr)
        return EXIT_LIMIT
    status = write_output(args, scenario, outcome, time.perf_counter() - t0)
    if args.plot and not draw_plot(args, scenario, outcome, status, t0):
        return EXIT_LIMIT   # not drawn: the run, or the drawing, was stopped
    return status


def check_flags(args) -> None:
    """The flags of ``cuik slam`` checked before any work, for 2-D and 3-D files alike:
    the solver's flags refused, the ``--plot`` path writable.

    Raises
    ------
    CuikInputError
        On the flag at fault.
    """
    refuse_solver_flags(args)
    if args.plot:  # before the work, not after
        from cuik.app.plotting import check_image_path
        _on_flag("--plot", check_image_path, args.plot)


def check_planar_flags(args) -> None:
    """The flags of a 2-D run checked before its file is read: ``--ambiguity`` only with
    ``--outliers minimal``.

    Raises
    ------
    CuikInputError
        On ``--ambiguity`` otherwise.
    """
    if getattr(args, "ambiguity", None) is not None and getattr(args, "outliers", "reject") != "minimal":
        raise CuikInputError("--ambiguity goes with --outliers minimal", field="--ambiguity")


def _hull_flag(args) -> bool | None:
    return {"auto": None, "on": True, "off": False}[getattr(args, "hull", "auto")]


def run_single(args, scenario, options: dict, deadline) -> Outcome:
    """The run of ``--outliers reject`` (one online run) or ``minimal``
    (:func:`slam.outliers.run_minimal`), then the final boxes
    (:func:`slam.enclosure.report_within`), stopped at ``deadline`` or Ctrl-C with
    what is sound. ``options`` are :func:`session_options`'s."""
    from cuik.app.report import plural

    from .enclosure import report_within
    minimal = getattr(args, "outliers", "reject") == "minimal"
    todo = scenario.steps[: args.steps or len(scenario.steps)]
    stop = None
    if minimal:
        from .outliers import run_minimal
        session = run_minimal(scenario, len(todo), deadline=deadline,
                              ambiguity=getattr(args, "ambiguity", None) or "hull", **options)
        stop = session.resolution.stopped
    else:
        from .online import SlamSession
        session = SlamSession(name=scenario.name, odometry_noise=scenario.odometry_noise, **options)
        try:
            for st in todo:
                if deadline is not None and time.perf_counter() > deadline:
                    stop = "timeout"
                    break
                session.add_step(st, noise=scenario.odometry_noise)
        except KeyboardInterrupt:
            # Ctrl-C: every contraction done so far was sound, so the boxes of the
            # steps processed are still enclosures; report them rather than lose them
            stop = "interrupted"
    done = session.completed_steps   # a step cut short by Ctrl-C is not reported
    poses, lms, late = report_within(session, deadline=deadline, full=stop is None,
                                     tight=getattr(args, "tight", False), hull=_hull_flag(args), steps=done)
    stop = stop or late
    head = (f"scenario {scenario.name}: {plural(done, 'step')}, {plural(session.cycles, 'cycle')}, "
            f"{'reduced' if not args.no_reduction else 'plain'} arithmetic, "
            f"{'with' if not args.no_landmarks else 'without'} landmarks")
    stats, notes = {}, []
    if minimal:
        res = session.resolution
        undecided = len({k[1] for k in res.undecided})
        stats = {"runs": res.rounds, "conflicts": len(res.conflicts), "converged": res.converged,
                 "undecided": undecided}
        notes.append(f"outliers: minimal: {len(session.rejected)} measurements dropped, "
                     f"{len(res.conflicts)} conflicts proved, {res.rounds} runs"
                     + (f", {undecided} ambiguous odometries undecided "
                        f"(the hull of their hypotheses kept)" if res.undecided else "")
                     + ("" if res.converged or stop else " (not converged: the runs' limit)"))
    if stop is not None:
        why = "interrupted" if stop == "interrupted" else "stopped by --timeout"
        where = (f"after {done} of {plural(len(todo), 'step')}" if done < len(todo)
                 else "in the final enclosures (the tree-path boxes reported where they were not done)")
        notes.append(f"{why} {where}")
    from . import report as out
    return Outcome("minimal" if minimal else "reject", session, poses, lms, done, len(todo), stop,
                   session.cycles, session.prop.steps, head, stats, notes, out.assumption())


def run_q_relaxed(args, scenario, q: int, options: dict, deadline) -> Outcome | None:
    """The run of ``--outliers q=K`` (:func:`slam.relaxed.run_relaxed`): the boxes,
    each with the number of closures its proof rests on, and the weaker assumption
    stated; None on a Ctrl-C before the odometry's run ended (nothing sound is
    complete)."""
    from cuik.app.report import plural

    from . import report as out
    from .relaxed import run_relaxed
    try:
        r = run_relaxed(scenario, q, args.steps, deadline=deadline, hull=_hull_flag(args),
                        tight=getattr(args, "tight", False), **options)
    except KeyboardInterrupt:
        return None
    g = len(r.groups)
    head = (f"scenario {scenario.name}: {plural(r.completed_steps, 'step')}, --outliers q={q}: "
            f"{plural(g, 'group')} of closures ({r.refuted} refuted)")
    most = max(r.rests_on.values(), default=0)
    notes = [f"rests on: each pose's box on at most {plural(most, 'closure')} "
             f"(--json: rests_on per pose; 0: the odometry's own box)"]
    if r.assumption_refuted:
        notes.append(f"assumption refuted: more than {q} closures are wrong (more than {q} groups "
                     f"proved inconsistent); the boxes are those of the odometry and sightings alone")
    if r.stopped is not None:
        notes.append(f"{'interrupted' if r.stopped == 'interrupted' else 'stopped by --timeout'}: "
                     f"the groups not run count with the odometry's boxes")
    todo = min(args.steps or len(scenario.steps), len(scenario.steps))
    stats = {"groups": g, "refuted_groups": r.refuted, "assumption_refuted": r.assumption_refuted}
    return Outcome(f"q={q}", r, r.poses, r.landmarks, r.completed_steps, todo, r.stopped, r.cycles,
                   r.contractions, head, stats, notes, out.assumption(q), r.rests_on)


def write_output(args, scenario, outcome: Outcome, seconds: float) -> int:
    """Print the JSON document (``--json``, :func:`json_lines`) or the table
    (:func:`table_lines`) of ``outcome``, whole or not at all (Ctrl-C held back while
    it is written); the exit status: 0, or 3 when the run or the writing was stopped."""
    from .enclosure import sigint_held
    status = EXIT_OK if outcome.stop is None else EXIT_LIMIT
    lines = (json_lines if args.json else table_lines)(args, scenario, outcome, seconds)
    with sigint_held() as held:   # the whole document, or nothing: never half of it
        sys.stdout.write("\n".join(lines) + "\n")
        sys.stdout.flush()
    return EXIT_LIMIT if held.interrupted else status


def json_lines(args, scenario, outcome: Outcome, seconds: float) -> list[str]:
    """The ``--json`` document (:func:`slam.report.document`): ``stats`` has the common
    fields, then the mode's own (``outcome.stats``) and ``assumes``."""
    from . import report as out
    stats = {"cycles": outcome.cycles, "seconds": round(seconds, 6), "contractions": outcome.contractions,
             "reduction": not args.no_reduction, "landmarks": not args.no_landmarks,
             "complete": outcome.stop is None, "stopped": outcome.stop, "outliers": outcome.mode, **outcome.stats}
    return [out.document(scenario, outcome.source, outcome.poses, outcome.landmarks, done=outcome.done,
                         stats=stats, assumes=outcome.assumes, rests_on=outcome.rests_on)]


def table_lines(args, scenario, outcome: Outcome, seconds: float) -> list[str]:
    """The text table (:func:`slam.report.table`): the head line with the seconds, a row
    per box, the measurements and the assumption, then the mode's notes."""
    from . import report as out
    return out.table(scenario, outcome.source, outcome.poses, outcome.landmarks,
                     head=f"{outcome.head}, {seconds:.3f} s", assumes=outcome.assumes) + outcome.notes


def draw_plot(args, scenario, outcome: Outcome, status: int, t0: float) -> bool:
    """``--plot FILE``: the boxes of ``outcome`` (and the truth of the steps done, if
    known) drawn to ``FILE``, within the ``--timeout`` counted from ``t0``
    (:func:`cuik.app.deadline.draw_within`); not drawn after a stopped run (the limit
    bounds the whole command). False when not drawn (a one-line note says why)."""
    if status == EXIT_LIMIT:
        print(f"cuik: note: --plot {args.plot} not drawn: the run was stopped", file=sys.stderr)
        return False
    from cuik.app.deadline import draw_within

    from .plot import draw
    truth, done = scenario.truth, outcome.done
    if truth is not None:
        from .scenario import Truth
        seen = {n for n, _ in outcome.landmarks}
        truth = Truth(truth.poses[:done], {k: v for k, v in truth.landmarks.items() if k in seen})
    mode = f" (--outliers {outcome.mode})" if outcome.mode.startswith("q=") else ""
    title = f"{scenario.name}: {'1 step' if done == 1 else f'{done} steps'}{mode}"
    return draw_within(args.plot, lambda: _on_flag("--plot", draw, [(outcome.poses, outcome.landmarks)], args.plot,
                                                   truth=truth, title=title),
                       t0, getattr(args, "timeout", None))


def _stopped_reading(args, stopped, t0: float) -> int:
    """The output of a run whose ``--timeout`` came while its pose graph was read: no
    step done, no box (none was made), the stop named; exit 3."""
    from cuik.app.report import plural
    seconds = time.perf_counter() - t0
    name = Path(args.model).stem
    print(f"cuik: note: {args.model}: the timeout came while the pose graph was read "
          f"({plural(stopped.line, 'line')} read): nothing solved", file=sys.stderr)
    if args.json:
        doc = {"scenario": name, "steps": 0, "poses": [], "landmarks": [], "rejected": [],
               "stats": {"cycles": 0, "seconds": round(seconds, 6), "contractions": 0,
                         "reduction": not args.no_reduction, "landmarks": not args.no_landmarks,
                         "complete": False, "stopped": "timeout",
                         "outliers": getattr(args, "outliers", "reject")}}
        text = json.dumps(doc)
    else:
        text = (f"scenario {name}: 0 steps, {seconds:.3f} s\n"
                f"stopped by --timeout while the file was read ({plural(stopped.line, 'line')} read): "
                f"no step done")
    from .enclosure import sigint_held
    with sigint_held():
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
    if args.plot:
        print(f"cuik: note: --plot {args.plot} not drawn: the run was stopped", file=sys.stderr)
    return EXIT_LIMIT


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
