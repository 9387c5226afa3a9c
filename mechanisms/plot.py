"""Drawings of a mechanism's solutions.

- isolated solutions (assembly modes, inverse-kinematics solutions): one panel
  per solution, the mechanism drawn at the midpoint of its cluster; planar
  mechanisms in the plane, spatial ones in 3-D;
- one degree of freedom left: the cover of the configuration curve, every
  solution box projected on the plane of the first two unknowns.

matplotlib comes through :func:`cuik.app.plotting.pyplot` and the figure is
written by :func:`cuik.app.plotting.save_figure` (a one-line input error naming
the file when it cannot be written).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cuik.app.plotting import pyplot, save_figure

from .mechanism import Mechanism


def _draw_planar(ax, mech: Mechanism, x, title: str) -> None:
    """Draw a planar mechanism at configuration ``x`` on the axes ``ax``: bodies, sliders, joints."""
    pts = mech.points(x)
    ground = mech.graph.root
    for body, p in pts.items():
        color = "0.35" if body == ground else "C0"
        if len(p) >= 3 and body != ground:
            ax.fill(p[:, 0], p[:, 1], color="C0", alpha=0.15, lw=0)
        if len(p) >= 2:
            ring = np.vstack([p, p[:1]]) if len(p) >= 3 else p
            ax.plot(ring[:, 0], ring[:, 1], color=color, lw=2 if body != ground else 1,
                    ls="-" if body != ground else "--")
    frames = mech.frames(x)
    for a, pa, b, pb in mech.segments:
        u = (frames[a] @ np.append(pa, 1.0))[:2]
        v = (frames[b] @ np.append(pb, 1.0))[:2]
        ax.plot([u[0], v[0]], [u[1], v[1]], color="C1", lw=3, solid_capstyle="round")
    # joints: where two bodies meet
    for p in pts.values():
        ax.plot(p[:, 0], p[:, 1], "o", ms=4, mfc="white", mec="k")
    if ground in pts:
        g = pts[ground]
        ax.plot(g[:, 0], g[:, 1], "^", ms=9, color="0.35")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def _draw_spatial(ax, mech: Mechanism, x, title: str) -> None:
    """Draw a spatial mechanism at configuration ``x`` on the 3-D axes ``ax``.

    A linkage (no tree of its own for forward kinematics) is drawn as the planar one
    is: every body through its joints' points (:func:`spatial_bodies`), the ground
    dashed, the sliders' segments; an URDF model, one segment per joint of its tree,
    from frame origin to frame origin (a joint's frame is its child link's).
    """
    if mech.fk_graph is None and mech.anchors:
        bodies, segments = spatial_bodies(mech, x)
        ground = mech.graph.root
        for body, p in bodies.items():
            ring = np.vstack([p, p[:1]]) if len(p) >= 3 else p
            if body == ground:
                ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], "--^", color="0.35", ms=7, lw=1)
            else:
                ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], "-o", color="C0", ms=3, lw=2,
                        mfc="white", mec="k")
        for u, v in segments:
            ax.plot([u[0], v[0]], [u[1], v[1]], [u[2], v[2]], color="C1", lw=3)
        every = np.vstack([p for p in bodies.values()] + [np.reshape(segments, (-1, 3))])
        _equal_3d(ax, every)
    else:
        frames = mech.frames(x)
        graph = mech.fk_graph or mech.graph
        for e in graph.edges:
            if e.source in frames and e.target in frames:
                a, b = frames[e.source][:3, 3], frames[e.target][:3, 3]
                ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], "-o", color="C0", ms=3, lw=2)
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=6)


def spatial_bodies(mech: Mechanism, x) -> tuple[dict, np.ndarray]:
    """What a drawing of the linkage ``mech`` at ``x`` joins: every body's joint points in the
    ground frame (``{body: (k, 3)}``, :meth:`~mechanisms.mechanism.Mechanism.points`) and the
    sliders' segments, ``(s, 2, 3)``.

    A body is drawn through its points, not from frame origin to frame origin: a body's
    frame sits where its file puts it (the RSSR's rocker at its pivot), and its other
    joints are elsewhere on it (the rocker's ball end ``B``, 1.5 from the pivot).

    Examples
    --------
    The RSSR of ``models/linkages/rssr.toml`` at one of its assembly modes:

    >>> from .linkage import build
    >>> joints = [
    ...     {"name": "O2", "type": "revolute", "bodies": ["ground", "crank"], "axis": [0, 0, 1], "angle": 0.7},
    ...     {"name": "A", "type": "spherical", "bodies": ["crank", "coupler"], "points": [[1, 0, 0], [0, 0, 0]]},
    ...     {"name": "B", "type": "universal", "bodies": ["coupler", "rocker"], "points": [[0, 0, 3], [0, 0, 1.5]],
    ...      "axis": [1, 0, 0], "axis2": [0, 1, 0]},
    ...     {"name": "O4", "type": "revolute", "bodies": ["ground", "rocker"], "points": [[1.5, 2, 1], [0, 0, 0]],
    ...      "axis": [1, 0, 0]},
    ... ]
    >>> mech = build(Path("rssr.toml"), {"kind": "linkage", "space": "spatial", "joints": joints})
    >>> x = [-0.72650554551719, 0.271926419733455, -0.53002762256028, 0.431638294066497,
    ...      -0.273183305908077, -0.09476296918965]
    >>> bodies, _ = spatial_bodies(mech, x)
    >>> [(b, len(p)) for b, p in sorted(bodies.items())]
    [('coupler', 2), ('crank', 2), ('ground', 2), ('rocker', 2)]
    >>> a, b = bodies["coupler"]
    >>> round(float(np.linalg.norm(b - a)), 9)   # the coupler, 3 long, from A to B
    3.0
    """
    frames = mech.frames(x)
    bodies = mech.points(x)
    segs = []
    for a, pa, b, pb in mech.segments:
        segs.append([(frames[a] @ np.append(pa, 1.0))[:3], (frames[b] @ np.append(pb, 1.0))[:3]])
    return bodies, np.array(segs, dtype=float).reshape(-1, 2, 3)


def _equal_3d(ax, points) -> None:
    """One scale on the three axes of ``ax``, around ``points`` (a link's length reads true)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    half = 0.5 * float(max(hi - lo)) * 1.08 + 1e-9
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))


def plot(mech: Mechanism, result, file: str | Path) -> None:
    """Draw the solutions of ``result`` into ``file`` (``.png`` or ``.svg``).

    Parameters
    ----------
    mech : Mechanism
        The mechanism the solutions are configurations of.
    result : SolveResult
        What the solver returned for ``mech.store``.
    file : str or Path
        The picture to write.

    Raises
    ------
    CuikInputError
        When matplotlib is missing or the file cannot be written.
    """
    plt = pyplot()
    if mech.dof >= 1 and len(mech.joints) >= 2:
        fig = _curve_figure(plt, mech, result)
    else:
        fig = _modes_figure(plt, mech, list(result.solutions))
    fig.tight_layout()
    save_figure(fig, file)


def _curve_figure(plt, mech: Mechanism, result):
    """The cover of a configuration curve: solution boxes on the plane of the first two unknowns."""
    sols = list(result.solutions)
    fig, ax = plt.subplots(figsize=(6, 5))
    i, j = 0, 1
    for k, c in enumerate(sols):
        for lo, hi in (c.members or [(c.lo, c.hi)]):
            ax.add_patch(plt.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j],
                                       fc=f"C{k % 10}", ec=f"C{k % 10}", alpha=0.5, lw=0.5))
    for lo, hi in result.unfinished:
        ax.add_patch(plt.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], fc="none", ec="red", lw=0.5))
    a, b = mech.joints[i], mech.joints[j]
    ax.set_xlim(max(a.lo, -10 * math.pi), min(a.hi, 10 * math.pi))
    ax.set_ylim(max(b.lo, -10 * math.pi), min(b.hi, 10 * math.pi))
    ax.set_xlabel(a.name)
    ax.set_ylabel(b.name)
    ax.set_title(f"{mech.name}: cover of the configuration curve "
                 f"({sum(c.boxes for c in sols)} boxes)", fontsize=10)
    return fig


def _modes_figure(plt, mech: Mechanism, sols: list):
    """One panel per isolated solution, the mechanism drawn at the midpoint of its cluster."""
    n = max(1, len(sols))
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    kw = {} if mech.planar else {"subplot_kw": {"projection": "3d"}}
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.8 * rows), squeeze=False, **kw)
    for k, ax in enumerate(axes.ravel()):
        if k >= len(sols):
            ax.set_axis_off()
            continue
        c = sols[k]
        x = (np.asarray(c.lo) + np.asarray(c.hi)) / 2
        title = f"solution {k + 1}" + (" (certified)" if c.certified else "")
        (_draw_planar if mech.planar else _draw_spatial)(ax, mech, x, title)
    if not sols:
        axes[0, 0].text(0.5, 0.5, "no solution", ha="center", va="center")
    fig.suptitle(f"{mech.name}: {len(sols)} solution{'s' if len(sols) != 1 else ''}")
    return fig
