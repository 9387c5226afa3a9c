"""Pictures of pose and landmark enclosures, as the paper's figures draw them.

Robot poses are red rectangles (their x-y boxes), landmarks blue ones, the truth
a black dot; a second run can be drawn dashed over the first (solid). matplotlib
is imported only when a picture is drawn.
"""

from __future__ import annotations

from pathlib import Path

from cuik.core.errors import CuikInputError


def draw(runs, file: str | Path, *, truth=None, title: str = "", labels=None) -> None:
    """Draw one or two ``(poses, landmarks)`` reports (solid, then dashed) to ``file``.

    ``truth`` is a :class:`~slam.scenario.Truth` (dots) or None.
    """
    file = Path(file)
    if file.suffix.lower() not in (".png", ".svg"):
        raise CuikInputError(f"a plot is a .png or .svg file, got {file.name!r}", field="--plot")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    styles = ["-", "--", ":"]
    for r, (poses, lms) in enumerate(runs):
        for items, colour in ((poses, "red"), (lms, "blue")):
            for name, (lo, hi) in items:
                ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False,
                                       edgecolor=colour, linestyle=styles[r % 3], linewidth=1.0))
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
            f"{s} {l}" for s, l in zip(["solid:", "dashed:", "dotted:"], labels)), fontsize=9)
    elif title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)
