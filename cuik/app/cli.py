"""The ``cuik`` command: ``solve``, ``compare``, ``equations``, and the front ends' commands.

The built-in commands work on any registered model kind; front ends add their
own commands (``slam``, ``simulate``) through the :mod:`~cuik.app.registry`.
Exit status: see :mod:`cuik.app.exit_codes`.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Sequence  # not typing's: 5 ms more of cuik --help

from cuik.core.errors import CuikInputError, caused_by_interrupt

from .arguments import (
    ArgumentParser,
    UsageError,
    VersionAction,
    add_lp_flag,
    add_relax_flag,
    add_solving_flags,
    add_worker_flags,
)
from .exit_codes import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_LIMIT, EXIT_OK, exit_code


def build_parser(command: str | None = None, frontends: bool = True) -> ArgumentParser:
    """The parser of every command, the registered ones included.

    Parameters
    ----------
    command : str, optional
        The command the line runs (:func:`command_of`): of the registered commands,
        only its arguments are added, the others are listed by name and one-line
        summary, so that a front end's modules are imported only when its command
        is parsed. ``""`` adds none (a line without a command: ``cuik --help``);
        None adds every command's arguments.
    frontends : bool
        False leaves the registered commands out (the front ends are not even
        looked up): for a line that runs a built-in command, or asks only the version.
    """
    parser = ArgumentParser(prog="cuik", description="Interval branch-and-prune for kinematic loop equations.")
    parser.add_argument("--version", action=VersionAction, help="print the version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=ArgumentParser, metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("solve", help="branch-and-prune on an equations, linkage or urdf model")
    p.add_argument("model", help="the model file (TOML, or Minibex .bch)")
    add_solving_flags(p)
    add_relax_flag(p)
    add_lp_flag(p)
    p.add_argument("--plot", metavar="FILE", help="draw the solutions (.png or .svg), where the model kind can")
    add_worker_flags(p)

    p = sub.add_parser("compare", help="the model without and with bisection, side by side")
    p.add_argument("model", help="the model file (TOML, or Minibex .bch)")
    add_solving_flags(p)
    add_relax_flag(p)
    add_lp_flag(p)

    p = sub.add_parser("equations", help="print the loop equations a model compiles to, and its unknowns")
    p.add_argument("model", help="the model file (TOML, or Minibex .bch)")
    p.add_argument("--json", action="store_true", help="as one JSON document")

    if frontends:
        from .registry import registry

        for registered in registry().commands.values():
            p = sub.add_parser(registered.name, help=registered.help)
            if command is None or command == registered.name:
                registered.configure(p)
    return parser


def command_of(argv: Sequence[str]) -> str | None:
    """The command a ``cuik`` line names: its first word that is not a flag (None: none).

    The top-level parser has no flag that takes a value, so that word is the command.

    Examples
    --------
    >>> command_of(["--version"]), command_of(["solve", "-h"]), command_of(["-h", "slam", "x.toml"])
    (None, 'solve', 'slam')
    """
    for word in argv:
        if word == "--":
            break
        if not word.startswith("-"):
            return word
    return None


def asks_version_first(argv: Sequence[str]) -> bool:
    """Whether ``--version`` (or an abbreviation argparse takes) comes before ``-h``/``--help``
    and any command in ``argv``: then argparse prints the version and exits at it, and the
    parser needs no registered command.

    Examples
    --------
    >>> asks_version_first(["--version"]), asks_version_first(["--vers"]), asks_version_first(["-h", "--version"])
    (True, True, False)
    """
    for word in argv:
        if word == "-h" or not word.startswith("--") or word == "--":
            return False
        if len(word) > 2 and "--help".startswith(word):
            return False
        if len(word) > 2 and "--version".startswith(word):
            return True
    return False


def solver_options(args, model):
    """The model's ``[solve]`` table, overridden by the flags given.

    A timeout bounds the whole command: what reading and compiling the model took
    is taken off it (``args.started`` is when the command started), and the solver
    leaves time at the end for the report the command will write, text or ``--json``
    (``SolverOptions.report``: the text counts the unfinished boxes, JSON writes them).
    """
    from cuik.core.solver import JSON_REPORT, TEXT_REPORT, SolverOptions

    opts = dict(model.solve_options)
    opts["report"] = JSON_REPORT if getattr(args, "json", False) else TEXT_REPORT
    if args.epsilon is not None:
        opts["epsilon"] = args.epsilon
    if args.no_bisect:
        opts["bisect"] = False
    if args.max_boxes is not None:
        opts["max_boxes"] = args.max_boxes
    if args.timeout is not None:
        opts["timeout"] = args.timeout
    if getattr(args, "shave", None) is not None:
        opts["shave_slices"] = args.shave
    if getattr(args, "relax", False):
        opts["relax"] = True
    if getattr(args, "lp", None) is not None:
        opts["lp"] = {"auto": None, "on": True, "off": False}[args.lp]
    if opts.get("timeout") is not None:
        opts["timeout"] = remaining(opts["timeout"], args)
    return SolverOptions(**opts)


def remaining(timeout: float, args) -> float:
    """What is left of ``timeout`` seconds since the command started (at least 0)."""
    return max(0.0, timeout - (time.perf_counter() - getattr(args, "started", time.perf_counter())))


def _run(solver):
    """Solve, with a progress line on stderr where stderr is a terminal."""
    from .progress import clear_line, progress_printer

    if not sys.stderr.isatty():
        return solver.solve()
    result = solver.solve(progress=progress_printer(sys.stderr))
    clear_line(sys.stderr)
    return result


def cmd_solve(args) -> int:
    from cuik.core.sigint import sigint_held
    from cuik.core.solver import Solver

    from .deadline import draw_within
    from .fixed import with_fixed
    from .jsonio import result_to_json
    from .plotting import check_image_path
    from .report import solve_table
    from .workers import distributed_solver, wants_workers

    model, read = _load_within(args)
    if args.plot:  # before the work, not after
        if model.plot is None and read:
            raise CuikInputError(f"a model of kind {model.kind!r} cannot be drawn", file=args.model, field="--plot")
        _as_flag(check_image_path, args.plot)
    solver = Solver(model.store, solver_options(args, model))
    if wants_workers(args):  # on a Dask cluster (docs/distributed.md); Dask is not imported otherwise
        solver = distributed_solver(solver, args)
    result = _solve_within(args, model, solver, read)
    with sigint_held():   # the whole document, or nothing: a Ctrl-C now waits for it to be written
        if args.json:
            print(json.dumps(result_to_json(with_fixed(result, model.fixed), model.name)))
        else:
            print(solve_table(model, result))
        sys.stdout.flush()
    if args.plot and model.plot is not None:   # within the --timeout too (deadline.draw_within)
        if not draw_within(args.plot, lambda: _as_flag(model.plot, result, args.plot), args.started,
                           command_timeout(args, model)):
            return EXIT_LIMIT   # the limit stopped what was asked
        if not args.json:
            print(f"plot written to {args.plot}")
    return exit_code(result.status)


def command_timeout(args, model) -> float | None:
    """The command's timeout: the flag's, else the model's ``[solve]`` one (None: none)."""
    return args.timeout if args.timeout is not None else model.solve_options.get("timeout")


def _load_within(args):
    """``(model, read)``: the model, read under the ``--timeout`` flag (:mod:`~cuik.app.deadline`).

    When the time is up before the model is read, ``read`` is false and ``model`` is
    what the file declares (:func:`~cuik.app.loading.declared_model`): its unknowns,
    for the report of a run that solved nothing.
    """
    from .deadline import Deadline, alarm
    from .loading import declared_model, load_model

    at = None if args.timeout is None else args.started + args.timeout
    try:
        with alarm(at):
            return load_model(args.model, solvable=True), True
    except Deadline:
        print(f"cuik: note: {args.model}: the timeout came while the model was read: nothing solved",
              file=sys.stderr)
        return declared_model(args.model), False


def _solve_within(args, model, solver, read: bool = True):
    """Run ``solver`` (after a one-line warning when it would not end, see
    :mod:`~cuik.app.advice`), stopped by an alarm a little after the timeout if
    compiling the model or a stage without a clock outlasts it: then the result
    says so (the limit status, the initial box unfinished)."""
    from .advice import model_warnings
    from .deadline import Deadline, alarm, hard_limit, stopped_result

    timeout = command_timeout(args, model)
    if not read or (timeout is not None and remaining(timeout, args) <= 0):
        return stopped_result(model.store, solver.options, time.perf_counter() - args.started)
    try:
        with alarm(None if timeout is None else args.started + hard_limit(timeout)):
            for warning in model_warnings(model, solver.options):
                print(f"cuik: warning: {warning}", file=sys.stderr)
            return _run(solver)
    except Deadline:
        return stopped_result(model.store, solver.options, time.perf_counter() - args.started)


def _as_flag(function, *args):
    """Call ``function``; an input error it raises is put on the ``--plot`` flag."""
    try:
        return function(*args)
    except CuikInputError as exc:
        raise CuikInputError(exc.message, file=exc.file, field=exc.field or "--plot") from None


def cmd_compare(args) -> int:
    from cuik.core.result import Status
    from cuik.core.sigint import sigint_held
    from cuik.core.solver import Solver

    from .deadline import stopped_result
    from .fixed import with_fixed
    from .jsonio import result_to_json
    from .report import compare_table

    model, read = _load_within(args)
    solver = Solver(model.store, solver_options(args, model))
    total = command_timeout(args, model)
    runs = []
    for bisect in (False, True):  # compiled once; one timeout over both runs
        timeout = None if total is None else remaining(total, args)
        if runs and runs[0].status is Status.INTERRUPTED:   # Ctrl-C ends the command, not a run
            runs.append(stopped_result(model.store, solver.with_options(bisect=bisect).options,
                                       time.perf_counter() - args.started, Status.INTERRUPTED))
            continue
        runs.append(_solve_within(args, model, solver.with_options(bisect=bisect, timeout=timeout), read))
    with sigint_held():   # the whole document, or nothing: a Ctrl-C now waits for it to be written
        if args.json:
            print(json.dumps({"model": model.name,
                              "runs": [result_to_json(with_fixed(r, model.fixed), model.name) for r in runs]}))
        else:
            print(compare_table(model, runs))
        sys.stdout.flush()
    return exit_code(runs[1].status)


def cmd_equations(args) -> int:
    from .loading import load_model
    from .report import equations_listing, expr_text

    model = load_model(args.model)
    store = model.store
    if args.json:
        unknowns = [{"name": v.name, "range": [v.lo, v.hi]} for v in store.variables]
        for position, name, value in sorted(model.fixed):  # constants, in their declared places
            unknowns.insert(position, {"name": name, "range": [value, value], "fixed": True})
        print(json.dumps({
            "model": model.name,
            "unknowns": unknowns,
            "equations": [{"name": e.name, "expr": expr_text(e.expr), "relation": e.relation, "primary": e.primary,
                           "source": e.source} for e in store.equations],
        }))
    else:
        print(equations_listing(model))
    return EXIT_OK


BUILT_IN = {"solve": cmd_solve, "compare": cmd_compare, "equations": cmd_equations}


def main(argv: Sequence[str] | None = None, started: float | None = None) -> int:
    """Entry point of the console script; returns the exit status.

    ``started`` is when the command's clock started (``time.perf_counter()``): the
    console script passes the moment :mod:`cuik.__main__` began, before the imports,
    so that ``--timeout`` bounds them too; default now."""
    args = None
    try:
        started = time.perf_counter() if started is None else started
        words = sys.argv[1:] if argv is None else list(argv)
        command = command_of(words) or ""
        # the front ends are looked up only where the line may run or list one of their commands
        asks_version = not command and asks_version_first(words)
        frontends = command not in BUILT_IN and not asks_version
        args = build_parser(command, frontends).parse_args(words)
        args.started = started
        if args.command in BUILT_IN:
            return BUILT_IN[args.command](args)
        from .registry import registry

        return registry().commands[args.command].run(args)
    except UsageError as exc:  # bare "cuik": the usage line on stdout (as git has it), one line on stderr
        print(exc.usage)
        print(f"cuik: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except CuikInputError as exc:
        print(f"cuik: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RecursionError:  # the last resort: the parser bounds the nesting of expressions itself
        where = getattr(args, "model", None)
        print(f"cuik: {where + ': ' if where else ''}nested too deeply to be read (Python's recursion limit)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # outside a solve (a solve reports its unfinished boxes itself)
        print("cuik: interrupted", file=sys.stderr)
        return EXIT_LIMIT
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # a bug, not bad input: say so in one line
        if caused_by_interrupt(exc):  # a Ctrl-C that Python wrapped (see caused_by_interrupt)
            print("cuik: interrupted", file=sys.stderr)
            return EXIT_LIMIT
        if os.environ.get("CUIK_DEBUG"):
            raise
        print(f"cuik: internal error: {type(exc).__name__}: {exc} (set CUIK_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return EXIT_INTERNAL
