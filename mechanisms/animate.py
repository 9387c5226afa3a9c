"""Animations of a mechanism moving along a path of configurations (``--animate FILE``).

:func:`animate` draws one frame per configuration, the bodies, sliders and joints as
:mod:`mechanisms.plot` draws an assembly mode (a planar mechanism in the plane, a spatial
linkage in 3-D, every body through its joints' points), with matplotlib's animation writers:

- ``.gif``: :class:`matplotlib.animation.PillowWriter` (pillow ships with matplotlib);
- ``.html``: :class:`matplotlib.animation.HTMLWriter`, the frames embedded in the page
  (a player with play, step and loop buttons; no other file);
- ``.mp4``: :class:`matplotlib.animation.FFMpegWriter`, which needs ``ffmpeg`` on the
  ``PATH`` (refused in one line, before any work, when it is not there).

The frames are the path's configurations themselves, subsampled evenly to at most
``max_frames`` (never interpolated: every frame is a configuration of the path, which
closes the loop). :func:`animate` returns what it drew (:class:`Animation`): the
configurations and, for each frame, the joint points put on the canvas, so that a
test can check every frame against the mechanism.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cuik.core.errors import CuikInputError

#: the file types written, and their matplotlib writer
SUFFIXES = (".gif", ".html", ".mp4")
#: frames at most (a longer path is subsampled evenly), and frames per second
MAX_FRAMES = 120
FPS = 20


@dataclass
class Animation:
    """What :func:`animate` wrote: the file, the frame configurations ``(F, n)``, and for
    each frame the points drawn for every body (``{body: (k, 2)}``, the ground frame;
    ``(k, 3)`` for a spatial linkage)."""

    file: Path
    configurations: np.ndarray
    drawn: list[dict]


def check_animation_path(file: str | Path, field: str = "--animate") -> None:
    """Refuse a file that is not ``.gif``, ``.html`` or ``.mp4``, in a directory that does not
    exist, or an ``.mp4`` without ``ffmpeg``: one-line input errors, before any work.

    Examples
    --------
    >>> check_animation_path("run.avi")
    Traceback (most recent call last):
    ...
    cuik.core.errors.CuikInputError: --animate: run.avi: an animation is a .gif, .html or .mp4 file
    """
    path = Path(file)
    if path.suffix.lower() not in SUFFIXES:
        raise CuikInputError(f"{file}: an animation is a .gif, .html or .mp4 file", field=field)
    if not path.resolve().parent.is_dir():
        raise CuikInputError(f"{file}: no such directory", field=field)
    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise CuikInputError(f"{file}: an .mp4 needs ffmpeg on the PATH (write a .gif or an .html instead)",
                             field=field)


def frames(points: np.ndarray, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices of at most ``max_frames`` points, evenly spaced, the first and the last included.

    Examples
    --------
    >>> frames(np.zeros((5, 2))).tolist(), frames(np.zeros((300, 2)), 4).tolist()
    ([0, 1, 2, 3, 4], [0, 100, 199, 299])
    """
    n = len(points)
    if n <= max_frames:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(int))


def drawable(mech) -> bool:
    """True for what :func:`animate` draws: a planar mechanism, or a spatial linkage (a body's
    joints' points are known; an URDF model's spatial arm is not drawn)."""
    return mech is not None and (mech.planar or (mech.fk_graph is None and bool(mech.anchors)))


def _drawn(mech, x) -> dict:
    """The points of every body drawn for configuration ``x``, and the slider segments
    (in the plane for a planar mechanism, in 3-D for a spatial one)."""
    dim = 2 if mech.planar else 3
    pts = {body: p[:, :dim].copy() for body, p in mech.points(x).items()}
    frames_ = mech.frames(x)
    segs = []
    for a, pa, b, pb in mech.segments:
        u = (frames_[a] @ np.append(pa, 1.0))[:dim]
        v = (frames_[b] @ np.append(pb, 1.0))[:dim]
        segs.append(np.array([u, v]))
    pts["__segments__"] = np.array(segs).reshape(-1, dim)
    return pts


def animate(mech, configurations, file: str | Path, *, title: str = "", max_frames: int = MAX_FRAMES,
            fps: int = FPS, trail=None) -> Animation:
    """Write the animation of ``mech`` along ``configurations`` (``(K, n)``) to ``file``.

    Parameters
    ----------
    mech : Mechanism
        A planar mechanism or a spatial linkage (:func:`drawable`: its ``points`` and
        ``segments`` are drawn, in 3-D for a spatial one).
    configurations : array ``(K, n)``
        The path, one configuration per row, in the order of ``mech.joints``.
    file : str or Path
        ``.gif``, ``.html`` or ``.mp4`` (:func:`check_animation_path`).
    title : str
        Above every frame, with the frame's number.
    trail : (body, point), optional
        Also draw the curve this point of that body traces (the coupler curve).

    Returns
    -------
    Animation
    """
    check_animation_path(file)
    if not drawable(mech):
        raise CuikInputError("animations draw planar mechanisms and spatial linkages", field="--animate")
    X = np.asarray(configurations, dtype=float)
    chosen = X[frames(X, max_frames)]
    drawn = [_drawn(mech, x) for x in chosen]
    dim = 2 if mech.planar else 3
    trail_xy = None
    if trail is not None:
        link, point = trail
        p = np.append(point, 1.0)
        trail_xy = np.array([(mech.frames(x)[link] @ p)[:dim] for x in X])
    if mech.planar:
        write_frames(drawn, file, title=title, ground=mech.graph.root, fps=fps, trail_xy=trail_xy)
    else:
        write_frames_3d(drawn, file, title=title, ground=mech.graph.root, fps=fps, trail_xyz=trail_xy)
    return Animation(Path(file), chosen, drawn)


def write_frames(drawn: list[dict], file: str | Path, *, title: str = "", ground: str = "ground",
                 fps: int = FPS, trail_xy=None) -> None:
    """Write one frame per entry of ``drawn`` (``{body: (k, 2) points}``, the key
    ``"__segments__"`` holding pairs of slider or leg ends) to ``file``."""
    from cuik.app.plotting import pyplot

    check_animation_path(file)
    plt = pyplot()
    every = np.vstack([np.vstack([p for p in d.values() if len(p)]) for d in drawn])
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = 0.08 * float(max(hi - lo)) + 1e-9
    fig, ax = plt.subplots(figsize=(5.6, 5.0))

    # the artists are made once and moved every frame (redrawing the axes costs ten times more)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    # no ticks: drawing the axes would take most of each frame's time; the ground line gives the scale
    ax.set_axis_off()
    if trail_xy is not None:
        ax.plot(trail_xy[:, 0], trail_xy[:, 1], color="C2", lw=0.8)
    bodies = [b for b in drawn[0] if b != "__segments__" and len(drawn[0][b])]
    fills, rings, dots = {}, {}, {}
    for body in bodies:
        if len(drawn[0][body]) >= 3 and body != ground:
            fills[body] = ax.fill(*drawn[0][body][:, :2].T, color="C0", alpha=0.15, lw=0)[0]
        rings[body] = ax.plot([], [], color="0.35" if body == ground else "C0", lw=1 if body == ground else 2.5,
                              ls="--" if body == ground else "-")[0]
        dots[body] = ax.plot([], [], "o", ms=4, mfc="white", mec="k")[0]
    sliders = [ax.plot([], [], color="C1", lw=3, solid_capstyle="round")[0]
               for _ in range(len(drawn[0]["__segments__"]) // 2)]
    pivots = ax.plot([], [], "^", ms=9, color="0.35")[0]
    heading = ax.set_title("", fontsize=9)

    def draw(k: int):
        d = drawn[k]
        for body in bodies:
            p = d[body]
            if body in fills:
                fills[body].set_xy(p)
            ring = np.vstack([p, p[:1]]) if len(p) >= 3 else p
            rings[body].set_data(ring[:, 0], ring[:, 1])
            dots[body].set_data(p[:, 0], p[:, 1])
        seg = d["__segments__"]
        for line, u, v in zip(sliders, seg[0::2], seg[1::2]):
            line.set_data([u[0], v[0]], [u[1], v[1]])
        if ground in d:
            pivots.set_data(d[ground][:, 0], d[ground][:, 1])
        heading.set_text(f"{title} (frame {k + 1}/{len(drawn)})")
        return []

    _save(plt, fig, draw, len(drawn), file, fps)


def _save(plt, fig, draw, count: int, file, fps: int) -> None:
    """Write the ``count`` frames ``draw(k)`` draws on ``fig`` with the writer of ``file``'s suffix."""
    from matplotlib import animation as manim

    suffix = Path(file).suffix.lower()
    if suffix == ".gif":
        writer = manim.PillowWriter(fps=fps)
    elif suffix == ".html":
        writer = manim.HTMLWriter(fps=fps, embed_frames=True)
    else:
        writer = manim.FFMpegWriter(fps=fps)
    anim = manim.FuncAnimation(fig, draw, frames=count, blit=False, repeat=False)
    try:
        anim.save(str(file), writer=writer, dpi=80)
    except OSError as exc:
        raise CuikInputError(f"{file}: cannot be written ({exc.strerror or exc})", field="--animate") from None
    finally:
        plt.close(fig)


def write_frames_3d(drawn: list[dict], file: str | Path, *, title: str = "", ground: str = "ground",
                    fps: int = FPS, trail_xyz=None) -> None:
    """:func:`write_frames` in 3-D: ``drawn`` holds ``(k, 3)`` points per body (a spatial
    linkage), drawn on one scale on the three axes (a link's length reads true), the
    ground dashed, the sliders' segments in orange."""
    from cuik.app.plotting import pyplot

    check_animation_path(file)
    plt = pyplot()
    every = np.vstack([np.vstack([p for p in d.values() if len(p)]) for d in drawn])
    lo, hi = every.min(axis=0), every.max(axis=0)
    half = 0.54 * float(max(hi - lo)) + 1e-9
    mid = 0.5 * (lo + hi)
    fig = plt.figure(figsize=(5.6, 5.0))
    ax = fig.add_subplot(projection="3d")
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.tick_params(labelsize=6)
    if trail_xyz is not None:
        ax.plot(trail_xyz[:, 0], trail_xyz[:, 1], trail_xyz[:, 2], color="C2", lw=0.8)
    bodies = [b for b in drawn[0] if b != "__segments__" and len(drawn[0][b])]
    lines = {}
    for body in bodies:
        if body == ground:
            lines[body] = ax.plot([], [], [], "--^", color="0.35", ms=7, lw=1)[0]
        else:
            lines[body] = ax.plot([], [], [], "-o", color="C0", lw=2.5, ms=4, mfc="white", mec="k")[0]
    sliders = [ax.plot([], [], [], color="C1", lw=3)[0] for _ in range(len(drawn[0]["__segments__"]) // 2)]
    heading = ax.set_title("", fontsize=9)

    def draw(k: int):
        d = drawn[k]
        for body in bodies:
            p = d[body]
            ring = np.vstack([p, p[:1]]) if len(p) >= 3 else p
            lines[body].set_data_3d(ring[:, 0], ring[:, 1], ring[:, 2])
        seg = d["__segments__"]
        for line, u, v in zip(sliders, seg[0::2], seg[1::2]):
            line.set_data_3d([u[0], v[0]], [u[1], v[1]], [u[2], v[2]])
        heading.set_text(f"{title} (frame {k + 1}/{len(drawn)})")
        return []

    _save(plt, fig, draw, len(drawn), file, fps)
