"""Command-line arguments shared by every ``cuik`` subcommand, built in or registered.

A bad flag is a one-line :class:`~cuik.core.errors.CuikInputError` (exit 2), never
argparse's usage dump and exit.
"""

from __future__ import annotations

import argparse

from cuik.core.errors import CuikInputError

#: the most CID slices per variable a user may ask for
MAX_SHAVE = 64


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but a bad flag is one line on stderr and exit 2."""

    def error(self, message):
        raise CuikInputError(f"{self.prog}: {message}")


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
