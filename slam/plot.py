"""Pictures of pose and landmark enclosures, as the paper's figures draw them.

Robot poses are red rectangles (their x-y boxes), landmarks blue ones, the truth
a black dot; a second run can be drawn dashed over the first (solid). Drawing
goes through :mod:`cuik.app.plotting`, so matplotlib is imported only when a
picture is drawn.
"""

from __future__ import annotations

from pathlib import Path

from cuik.app.plotting import check_image_path, pyplot, save_figure

#: the line style of the first, second and third run drawn
STYLES = ("-", "--", ":")
#: resolution of a .png picture, dots per inch
DPI = 110


def draw(runs, file: str | Path, *, truth=None, title: str = "", labels=None) -> None:
    """Draw one or more ``(poses, landmarks)`` reports (solid, dashed, dotted) to ``file``.

    Parameters
    ----------
    runs : sequence of (poses, landmarks)
        Reports of :func:`slam.enclosure.report`: lists of ``(name, (lo, hi))``.
    file : str or Path
        A ``.png`` or ``.svg`` path.
    truth : Truth, optional
        A :class:`~slam.scenario.Truth` (drawn as dots), or None.
    title : str
        The picture's title.
    labels : sequence of str, optional
        A name for every run, set in the title after its line style.

    Raises
    ------
    CuikInputError
        For a path that is not ``.png``/``.svg``, whose directory does not exist
        or that cannot be written (without a flag: the command line adds it).
    """
    check_image_path(file)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 6.4), dpi=DPI)
    for r, (poses, lms) in enumerate(runs):
        for items, colour in ((poses, "red"), (lms, "blue")):
            for name, (lo, hi) in items:
                ax.add_patch(plt.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False,
                                           edgecolor=colour, linestyle=STYLES[r % 3], linewidth=1.0))
                if r == 0:
                    ax.annotate(name, (hi[0], hi[1]), fontsize=7, color=colour)
    if truth is not None:
        xs = [p[0] for p in truth.poses]
        ys = [p[1] for p in truth.poses]
        ax.plot(xs, ys, "k:", linewidth=0.8)
        ax.plot(xs, ys, "k.", markersize=4)
        ax.plot([p[0] for p in truth.landmarks.values()], [p[1] for p in truth.landmarks.values()],
                "k+", markersize=6)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m, frame of pose 1)")
    ax.set_ylabel("y (m)")
    if labels:
        ax.set_title(title + ("\n" if title else "") + "  ".join(
            f"{style} {label}" for style, label in zip(["solid:", "dashed:", "dotted:"], labels)), fontsize=9)
    elif title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, file)
