"""The SLAM front end's registration: the ``slam`` model kind and the commands
``cuik slam`` and ``cuik simulate`` (entry point ``cuik.frontends: slam``)."""

from __future__ import annotations

import argparse

from cuik.app.registry import Command, ModelKind, Registry


def _load(path, data):
    from .model import load

    return load(path, data)


def _configure_slam(parser):
    from cuik.app.arguments import add_solving_flags

    from .cli import NOT_FOR_SLAM, configure_slam_parser

    parser.add_argument("model", metavar="SCENARIO",
                        help="a scenario (TOML) or a pose graph (2-D g2o, TORO, GTSAM text), read by content")
    add_solving_flags(parser)
    for action in parser._actions:   # refused by `cuik slam` (it never bisects): not in its --help
        if action.dest in NOT_FOR_SLAM:
            action.help = argparse.SUPPRESS
    configure_slam_parser(parser)


def _run_slam(args):
    from .cli import run_slam

    return run_slam(args)


def _configure_simulate(parser):
    from .cli import configure_simulate_parser

    configure_simulate_parser(parser)


def _run_simulate(args):
    from .cli import run_simulate

    return run_simulate(args)


def register(registry: Registry) -> None:
    """Add the ``slam`` kind (read by ``cuik equations``; ``cuik slam`` runs it) and the commands."""
    registry.add_kind(ModelKind("slam", _load, solvable=False, hint="a slam scenario runs with `cuik slam`"))
    registry.add_command(Command("slam", "run a slam scenario online, without bisection",
                                 _configure_slam, _run_slam))
    registry.add_command(Command("simulate", "write a slam scenario with ground truth",
                                 _configure_simulate, _run_simulate))
