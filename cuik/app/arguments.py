"""Command-line arguments shared by every ``cuik`` subcommand, built in or registered.

A bad flag is a one-line :class:`~cuik.core.errors.CuikInputError` (exit 2), never
argparse's usage dump and exit.
"""

from __future__ import annotations

import argparse

from cuik.core.errors import CuikInputError

#: the most CID slices per variable a user may ask for
MAX_SHAVE = 64


class UsageError(CuikInputError):
    """A command line without a command: the message, and the usage line that lists the commands."""

    def __init__(self, message: str, usage: str):
        super().__init__(message)
        self.usage = usage


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but a bad flag is one line on stderr and exit 2.

    The message names the subcommand (``solve: unrecognized arguments: --x``), once:
    the command line prints it after ``cuik: ``. A missing command is a
    :class:`UsageError`, whose usage line lists the commands.
    """

    def error(self, message):
        where = self.prog.removeprefix("cuik").strip()
        if not where and self._subparsers is not None and "required" in message:
            commands = [a for a in self._subparsers._group_actions if isinstance(a, argparse._SubParsersAction)]
            names = ",".join(commands[0].choices) if commands else "COMMAND"
            raise UsageError("a command is required (cuik --help describes them)",
                             f"usage: {self.prog} [-h] [--version] {{{names}}} ...")
        raise CuikInputError(f"{where}: {message}" if where else message)

    def parse_args(self, args=None, namespace=None):
        # argparse reports a subcommand's unknown flags from the top parser, without the
        # subcommand's name: name it here (``solve: unrecognized arguments: --x``)
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(namespace, "command", None)
            message = f"unrecognized arguments: {' '.join(extras)}"
            raise CuikInputError(f"{command}: {message}" if command else message)
        return namespace


class VersionAction(argparse.Action):
    """``--version``: print ``cuik VERSION`` and exit (the version looked up only then)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"cuik {version()}")
        parser.exit()


def version() -> str:
    """cuik's version: the package's ``__version__``.

    ``pyproject.toml`` reads the distribution's version from that line too, so the two
    are one; asking :mod:`importlib.metadata` instead would take 50 ms of imports.

    Examples
    --------
    >>> version()[0].isdigit()
    True
    """
    import sys

    # the package is imported already (this module is in it); reading it from sys.modules
    # keeps the layers from importing the facade
    return sys.modules["cuik"].__version__


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0.

    Examples
    --------
    >>> positive_float("0.5")
    0.5
    """
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """argparse type: an integer > 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def shave_slices(text: str) -> int:
    """argparse type: CID slices per variable, from 0 (off) to :data:`MAX_SHAVE`."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not 0 <= v <= MAX_SHAVE:
        raise argparse.ArgumentTypeError(f"expected an integer from 0 to {MAX_SHAVE}, got {text!r}")
    return v


def add_solving_flags(p: argparse.ArgumentParser) -> None:
    """The flags every solving command takes (``docs/cli.md``)."""
    p.add_argument("--json", action="store_true", help="one JSON document on stdout, nothing else there")
    p.add_argument("--epsilon", type=positive_float, help="a box narrower than this in every variable is a solution")
    p.add_argument("--no-bisect", action="store_true", help="contract only: the answer is the pruned initial box")
    p.add_argument("--max-boxes", type=positive_int, help="stop after processing this many boxes")
    p.add_argument("--timeout", type=positive_float, help="stop after this many seconds")
    p.add_argument("--shave", type=shave_slices, metavar="K", help="CID shaving with K slices per variable (0: off)")


def add_relax_flag(p: argparse.ArgumentParser) -> None:
    """``--relax``: Cuik's linear relaxation of quadratic systems (``docs/cli.md``)."""
    p.add_argument("--relax", action="store_true",
                   help="linear relaxation of a quadratic system, 2n LPs a box (SolverOptions.relax)")


def add_lp_flag(p: argparse.ArgumentParser) -> None:
    """``--lp auto|on|off``: the X-Taylor LP relaxation of square systems (``docs/cli.md``)."""
    p.add_argument("--lp", choices=("auto", "on", "off"), default=None,
                   help="X-Taylor LP relaxation (square systems): auto (default: where it pays), "
                        "on (every box), off (SolverOptions.lp)")


def add_worker_flags(p: argparse.ArgumentParser) -> None:
    """``--workers N`` and ``--scheduler ADDRESS``: the solve on a Dask cluster (``docs/distributed.md``)."""
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="solve on a local Dask cluster of N worker processes (needs cuik[distributed])")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="solve on the workers of a running Dask scheduler (tcp://host:8786)")
