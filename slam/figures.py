"""The paper's Figs. 3-6 on the lobby preset: ``python -m slam.figures OUTDIR``.

Prints, for each configuration, the largest pose error and the error at pose 8
(the error of a pose being the larger of its x and y box widths), and draws the
pictures next to which ``docs/slam.md`` sets the paper's figures. Nothing runs
at import: the work is in :func:`main`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .cli import session_from_args, slam_parser
from .enclosure import report
from .plot import draw
from .simulate import lobby


def _err(poses):
    return [max(hi[0] - lo[0], hi[1] - lo[1]) for _, (lo, hi) in poses]


def configurations() -> dict[str, list[str]]:
    """The configurations of the paper's section IV: name -> its ``cuik slam`` flags.

    Examples
    --------
    >>> configurations()["closed loop alone"]
    ['--only', 'door2']
    """
    return {
        "odometry, plain": ["--no-landmarks", "--no-reduction"],
        "odometry, reduced": ["--no-landmarks"],
        "landmarks, open path": ["--no-closure"],
        "closed loop alone": ["--only", "door2"],
        "landmarks and closed loop": [],
    }


def run(scenario, flags):
    """The session of ``cuik slam SCENARIO FLAGS`` (the command's own code path).

    Parameters
    ----------
    scenario : Scenario
        What to run, every step.
    flags : list of str
        The SLAM flags (:func:`slam.cli.slam_parser`).

    Returns
    -------
    SlamSession
    """
    session = session_from_args(slam_parser().parse_args(flags), scenario)
    for st in scenario.steps:
        session.add_step(st, noise=scenario.odometry_noise)
    return session


def main(argv=None) -> int:
    """``python -m slam.figures [OUTDIR [SEED]]``: print the errors, draw the four figures.

    ``OUTDIR`` defaults to ``docs/img`` and ``SEED`` (of the lobby) to 1.
    """
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else Path("docs/img")
    seed = int(argv[1]) if len(argv) > 1 else 1
    out.mkdir(parents=True, exist_ok=True)
    sc = lobby(seed)
    reports = {}
    for name, flags in configurations().items():
        reports[name] = report(run(sc, flags))
        e = _err(reports[name][0])
        worst = max(range(len(e)), key=e.__getitem__)
        print(f"{name:28s} largest {e[worst]:7.3f} m at pose {worst + 1}; pose 8 {e[7]:7.3f} m"
              f"   (cuik slam {' '.join(flags) or '(no flags)'})")
    pics = {
        "slam-fig3-odometry.png": (["odometry, plain", "odometry, reduced"], "Fig. 3: odometry only"),
        "slam-fig4-closed-loop.png": (["odometry, reduced", "closed loop alone"], "Fig. 4: closing the loop"),
        "slam-fig5-open-path.png": (["odometry, reduced", "landmarks, open path"], "Fig. 5: landmarks, open path"),
        "slam-fig6-both.png": (["landmarks, open path", "landmarks and closed loop"],
                               "Fig. 6: landmarks and the closed loop"),
    }
    for file, (names, title) in pics.items():
        draw([reports[n] for n in names], out / file, truth=sc.truth, title=title, labels=names)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
