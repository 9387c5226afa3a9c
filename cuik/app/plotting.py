"""Plotting: the one place that imports matplotlib, checks a picture's path and saves it.

:func:`pyplot` gives matplotlib's ``pyplot`` on the file-only Agg backend (a
one-line :class:`~cuik.core.errors.CuikInputError` with the install command if
matplotlib is missing); :func:`check_image_path` refuses a path that cannot take
a picture before any work is done; :func:`save_figure` writes and closes a figure.
The front ends draw through these.

:func:`plot_boxes` draws the solution boxes of any model: every solution box is
projected on planes of two unknowns: the first two for systems of up to two
unknowns, and every pair of the first four otherwise (one panel per pair).
Certified clusters are drawn in blue, the others in orange, the unfinished boxes
grey; the initial box frames each panel.
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np

from cuik.core.errors import CuikInputError

#: the picture formats a plot is written in
IMAGE_SUFFIXES = (".png", ".svg")


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (files only, no screen needed)."""
    try:
        import matplotlib
    except ImportError:
        raise CuikInputError("drawing needs matplotlib: pip install matplotlib") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def check_image_path(file: str | Path) -> None:
    """Refuse a picture path that is not ``.png``/``.svg`` or whose directory does not exist.

    Examples
    --------
    >>> check_image_path("curve.txt")
    Traceback (most recent call last):
    ...
    cuik.core.errors.CuikInputError: curve.txt: a picture is a .png or .svg file
    """
    if Path(file).suffix.lower() not in IMAGE_SUFFIXES:
        raise CuikInputError("a picture is a .png or .svg file", file=str(file))
    if not Path(file).resolve().parent.is_dir():
        raise CuikInputError("no such directory", file=str(file))


def save_figure(fig, file: str | Path) -> None:
    """Write ``fig`` to ``file`` and close it; a failed write is a one-line input error."""
    plt = pyplot()
    try:
        fig.savefig(file)
    except OSError as exc:  # no permission, a full disk: bad output path, not a bug
        raise CuikInputError(f"cannot write the picture: {exc.strerror or exc}", file=str(file)) from None
    finally:
        plt.close(fig)


def plot_boxes(store, result, file: str | Path, title: str = "") -> None:
    """Draw the solution (and unfinished) boxes of ``result`` into ``file`` (.png or .svg).

    Parameters
    ----------
    store : ConstraintStore
        For the variable names and the initial box.
    result : SolveResult
        What :meth:`cuik.core.solver.Solver.solve` returned.
    """
    plt = pyplot()
    names = store.names
    pairs = [(0, 1)] if len(names) == 2 else list(combinations(range(min(len(names), 4)), 2))
    if len(names) == 1:
        pairs = [(0, 0)]
    lo0, hi0 = store.initial_box()
    cols = min(len(pairs), 3)
    rows = int(np.ceil(len(pairs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(max(4.2 * cols, 6.5), 4.0 * rows + 0.4), squeeze=False)
    for ax, (i, j) in zip(axes.ravel(), pairs):
        def rect(lo, hi, ax=ax, i=i, j=j, **kw):
            y0, y1 = (lo[j], hi[j]) if i != j else (0.0, 1.0)
            ax.add_patch(plt.Rectangle((lo[i], y0), max(hi[i] - lo[i], 0.0), max(y1 - y0, 0.0), **kw))

        for a, b in result.unfinished:
            rect(a, b, fc="0.85", ec="0.6", lw=0.5)
        for c in result.solutions:
            color = "C0" if c.certified else "C1"
            for a, b in c.members:
                rect(a, b, fc=color, ec=color, alpha=0.5, lw=0.5)
            if c.boxes <= 3:  # an isolated solution: mark it (a curve shows as its boxes)
                mid = 0.5 * (c.lo + c.hi)
                ax.plot([mid[i]], [mid[j] if i != j else 0.5], "+", color=color, ms=8)
        ax.set_xlim(*_finite(lo0[i], hi0[i]))
        ax.set_ylim(*(_finite(lo0[j], hi0[j]) if i != j else (0.0, 1.0)))
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j] if i != j else "")
        ax.set_aspect("auto")
    for ax in axes.ravel()[len(pairs):]:
        ax.axis("off")
    n_cert = sum(c.certified for c in result.solutions)
    fig.suptitle(f"{title}: {len(result.solutions)} cluster(s), {n_cert} certified "
                 f"({'with' if result.bisect else 'without'} bisection)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, file)


def _finite(lo, hi):
    """Axis limits: the initial range, or the data's when it is huge or unbounded."""
    if np.isfinite(lo) and np.isfinite(hi) and hi - lo < 1e6:
        pad = 0.02 * (hi - lo) if hi > lo else 1.0
        return lo - pad, hi + pad
    return None, None
