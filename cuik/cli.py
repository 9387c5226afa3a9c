"""The ``cuik`` command: solve, compare, equations, slam, simulate.

Exit status: 0 done; 1 the model has no solution (proved); 2 bad input or bad
flags (one line on stderr, no traceback); 3 stopped by a limit with unfinished
boxes; 4 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Sequence

from .errors import CuikInputError

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_LIMIT, EXIT_INTERNAL = 0, 1, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    """argparse, but a bad flag is one line on stderr and exit 2."""

    def error(self, message):
        raise CuikInputError(f"{self.prog}: {message}")


def positive_float(text):
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def positive_int(text):
    """argparse type: an integer > 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


#: the most CID slices per variable a user may ask for
MAX_SHAVE = 64


def _slices(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v <= MAX_SHAVE:
        raise argparse.ArgumentTypeError(f"expected an integer from 0 to {MAX_SHAVE}, got {text!r}")
    return v


def _solving_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="one JSON document on stdout, nothing else there")
    p.add_argument("--epsilon", type=positive_float, help="a box narrower than this in every variable is a solution")
    p.add_argument("--no-bisect", action="store_true", help="contract only: the answer is the pruned initial box")
    p.add_argument("--max-boxes", type=positive_int, help="stop after processing this many boxes")
    p.add_argument("--timeout", type=positive_float, help="stop after this many seconds")
    p.add_argument("--shave", type=_slices, metavar="K", help="CID shaving with K slices per variable (0: off)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cuik", description="Interval branch-and-prune for kinematic loop equations.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("solve", help="branch-and-prune on an equations, linkage or urdf model")
    p.add_argument("model", help="the model file (TOML)")
    _solving_flags(p)
    p.add_argument("--plot", metavar="FILE", help="draw the solutions (.png or .svg), where the model kind can")

    p = sub.add_parser("compare", help="the model without and with bisection, side by side")
    p.add_argument("model", help="the model file (TOML)")
    _solving_flags(p)

    p = sub.add_parser("equations", help="print the loop equations a model compiles to, and its unknowns")
    p.add_argument("model", help="the model file (TOML)")
    p.add_argument("--json", action="store_true", help="as one JSON document")

    from slam import cli as slam_cli  # the SLAM front end owns its flags
    p = sub.add_parser("slam", help="run a slam scenario online, without bisection")
    p.add_argument("model", metavar="SCENARIO", help="the scenario file (TOML)")
    _solving_flags(p)
    slam_cli.configure_slam_parser(p)

    p = sub.add_parser("simulate", help="write a slam scenario with ground truth")
    slam_cli.configure_simulate_parser(p)
    return parser


def _solve_args(args, model) -> dict:
    opts = dict(model.solve_options)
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
    return opts


def _progress(args):
    """A progress line on stderr, only where stderr is a terminal."""
    if not sys.stderr.isatty():
        return None
    from .solve import progress_printer
    return progress_printer(sys.stderr)


def _run_solve(store, opts, args):
    from .solve import solve
    progress = _progress(args)
    result = solve(store, progress=progress, **opts)
    if progress is not None:
        sys.stderr.write("\r\033[K")
    return result


def cmd_solve(args) -> int:
    from .models import SOLVABLE, load_model
    from .report import solve_table
    model = load_model(args.model, kinds=SOLVABLE)
    if args.plot and model.plot is None:
        raise CuikInputError(f"--plot: a model of kind {model.kind!r} cannot be drawn", file=args.model)
    if args.plot and not args.plot.lower().endswith((".png", ".svg")):
        raise CuikInputError("--plot: the file must end in .png or .svg")
    if args.plot and not Path(args.plot).resolve().parent.is_dir():  # before the work, not after
        raise CuikInputError(f"--plot: no such directory for {args.plot}")
    opts = _solve_args(args, model)
    result = _run_solve(model.store, opts, args)
    if args.json:
        print(json.dumps(result.to_json(model.name)))
    else:
        print(solve_table(model, result))
    if args.plot:
        model.plot(result, args.plot)
        if not args.json:
            print(f"plot written to {args.plot}")
    return result.status.exit_code


def cmd_compare(args) -> int:
    from .models import SOLVABLE, load_model
    from .report import compare_table
    model = load_model(args.model, kinds=SOLVABLE)
    opts = _solve_args(args, model)
    runs = []
    for bisect in (False, True):
        runs.append(_run_solve(model.store, {**opts, "bisect": bisect}, args))
    if args.json:
        print(json.dumps({"model": model.name, "runs": [r.to_json(model.name) for r in runs]}))
    else:
        print(compare_table(model, runs))
    return runs[1].status.exit_code


def cmd_equations(args) -> int:
    from .models import load_model
    from .report import equations_listing
    model = load_model(args.model)
    store = model.store
    if args.json:
        print(json.dumps({
            "model": model.name,
            "unknowns": [{"name": v.name, "range": [v.lo, v.hi]} for v in store.variables],
            "equations": [{"name": e.name, "expr": str(e.expr), "primary": e.primary, "source": e.source}
                          for e in store.equations],
        }))
    else:
        print(equations_listing(model))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        if args.command == "solve":
            return cmd_solve(args)
        if args.command == "compare":
            return cmd_compare(args)
        if args.command == "equations":
            return cmd_equations(args)
        from slam import cli as slam_cli
        if args.command == "slam":
            return slam_cli.run_slam(args)
        return slam_cli.run_simulate(args)
    except CuikInputError as exc:
        print(f"cuik: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # outside a solve (a solve reports its unfinished boxes itself)
        print("cuik: interrupted", file=sys.stderr)
        return EXIT_LIMIT
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # a bug, not bad input: say so in one line
        if os.environ.get("CUIK_DEBUG"):
            raise
        print(f"cuik: internal error: {type(exc).__name__}: {exc} (set CUIK_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return EXIT_INTERNAL
