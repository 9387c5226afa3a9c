"""Timings of ``cuik singular --workspace``: the boundary of planar arms' workspaces.

Run from the repository's root::

    python benchmarks/bench_workspace.py            # the table
    python benchmarks/bench_workspace.py --figures  # also the picture of docs/mechanisms.md

Each row is one call of :func:`mechanisms.workspace.workspace` (wall seconds, the
process's CPU seconds beside them: on a shared machine the two differ): the faces of
the joint box, the critical sets found (certified), the image boxes at the default
resolution (48: each at most 1/48 of the workspace's box wide), the solver's boxes,
and whether the search was complete. The picture is written to ``docs/img/``.

``--classify`` adds a second table: :func:`mechanisms.workspace.classify_boundary` on the
same image boxes (wall and CPU seconds), the probes (two a box), those reached by the
numerical inverse kinematics (verified), the emptiness proofs tried and their solver
boxes, and the image boxes and sets by label.
"""

from __future__ import annotations

import argparse

from bench_motion import ROOT, timed  # the repository's root on the path, and the wall and CPU timer

ROBOTS = ROOT / "models" / "robots"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figures", action="store_true", help="also write the picture of docs/mechanisms.md")
    parser.add_argument("--resolution", type=int, default=48, help="image boxes per axis (default 48)")
    parser.add_argument("--classify", action="store_true", help="also time the boundary / interior labels")
    parser.add_argument("--only", metavar="TEXT", help="only the arms whose name holds TEXT")
    args = parser.parse_args(argv)
    from mechanisms.workspace import classify_boundary, load_arm, plot_workspace, serial_arm, workspace

    cases = [
        ("planar-2r.urdf (1.0, 0.6)", lambda: load_arm(ROBOTS / "planar-2r.urdf")),
        ("planar-2r-limits.urdf", lambda: load_arm(ROBOTS / "planar-2r-limits.urdf")),
        ("planar3r.urdf (1.0, 0.8, 0.5)", lambda: load_arm(ROBOTS / "planar3r.urdf")),
        ("3R (2.0, 0.5, 0.4)", lambda: serial_arm([2.0, 0.5, 0.4])),
        ("3R, every joint limited", lambda: serial_arm([1.0, 0.8, 0.5], limits=[(-1.0, 2.0), (-2.5, 2.5),
                                                                               (-1.5, 1.5)])),
        ("4R (1.0, 0.7, 0.5, 0.3)", lambda: serial_arm([1.0, 0.7, 0.5, 0.3])),
        ("5R (1.0, 0.8, 0.6, 0.4, 0.2)", lambda: serial_arm([1.0, 0.8, 0.6, 0.4, 0.2])),
        ("4R, every joint limited", lambda: serial_arm([1.0, 0.7, 0.5, 0.3], limits=[(-1.0, 2.0)] * 4)),
    ]
    print(f"{'arm':34s} {'faces':>5s} {'sets':>5s} {'cert.':>5s} {'images':>6s} {'boxes':>6s} "
          f"{'wall s':>7s} {'cpu s':>6s} complete")
    cases = [c for c in cases if args.only is None or args.only in c[0]]
    done = []
    for name, make in cases:
        arm = make()
        ws, wall, cpu = timed(workspace, arm, resolution=args.resolution)
        st = ws.stats
        print(f"{name:34s} {st['faces']:5d} {st['sets']:5d} {st['certified_sets']:5d} {st['image_boxes']:6d} "
              f"{st['boxes_processed']:6d} {wall:7.3f} {cpu:6.3f} {ws.complete}", flush=True)
        done.append((name, ws))
    if args.classify:
        print(f"\n{'arm (classified)':34s} {'probes':>6s} {'reached':>7s} {'proofs':>6s} {'boxes':>7s} "
              f"{'bound.':>6s} {'inter.':>6s} {'undec.':>6s} {'sets b/i/m/u':>13s} {'wall s':>7s} {'cpu s':>7s}")
        for name, ws in done:
            _, wall, cpu = timed(classify_boundary, ws)
            c = ws.stats["classification"]
            sets = "/".join(str(c["sets"][k]) for k in ("boundary", "interior", "mixed", "undecided"))
            print(f"{name:34s} {c['probes']:6d} {c['reached']:7d} {c['solves']:6d} {c['solver_boxes']:7d} "
                  f"{c['boundary']:6d} {c['interior']:6d} {c['undecided']:6d} {sets:>13s} {wall:7.2f} {cpu:7.2f}",
                  flush=True)
    if args.figures:
        ws = workspace(load_arm(ROBOTS / "planar-2r-limits.urdf"), resolution=args.resolution)
        out = ROOT / "docs" / "img" / "planar-2r-limits-workspace.png"
        plot_workspace(ws, out)
        print(f"wrote {out.relative_to(ROOT)}")
        if args.classify:
            out = ROOT / "docs" / "img" / "planar-2r-limits-workspace-classified.png"
            plot_workspace(classify_boundary(ws), out)
            print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
