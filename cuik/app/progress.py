"""A progress line on a terminal while a solve runs."""

from __future__ import annotations

import sys
from typing import Callable, TextIO


def progress_printer(stream: TextIO = sys.stderr) -> Callable[[dict], None]:
    """A ``progress`` callback for :meth:`cuik.core.solver.Solver.solve` that
    rewrites one status line on ``stream``."""

    def report(s):
        stream.write(f"\r  {s['boxes_processed']} boxes, {s['pending']} pending, "
                     f"{s['solution_boxes']} solution boxes, {s['seconds']:.1f} s ")
        stream.flush()

    return report


def clear_line(stream: TextIO = sys.stderr) -> None:
    """Erase the progress line."""
    stream.write("\r\033[K")
