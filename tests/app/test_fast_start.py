"""A fast start (issue 19 item 4): what ``cuik --version``, ``--help`` and a small solve import.

Each command runs in a fresh interpreter (a module imported by an earlier test would
hide a new import), from the repository's root, and reports the modules it left in
``sys.modules``. The wall time itself is a benchmark (``benchmarks/bench_startup.py``),
not a test: it depends on the machine.
"""

import json
import subprocess
import sys
from importlib.metadata import entry_points

import pytest

from cuik.app.registry import ENTRY_POINT_GROUP, declared_entry_points
from tests.helpers import MODELS, ROOT

#: the slow imports (sympy about 0.5 s, scipy 0.2 s, numpy 0.1 s, matplotlib 0.3 s)
HEAVY = {"numpy", "sympy", "mpmath", "scipy", "matplotlib", "networkx", "yourdfpy", "dask"}

# cuik.__main__.main runs the command as the console script does, but returns (the
# script ends the process with os._exit, before anything could be printed); the last
# line of stdout is the report
PROBE = """
import json, sys
from cuik.__main__ import main
try:
    status = main({argv!r})
except SystemExit as exc:   # --help and --version end through argparse
    status = exc.code
sys.stdout.flush()
print()
print(json.dumps({{"status": status, "modules": sorted(sys.modules)}}))
"""


def imported(*argv: str) -> tuple[int, set[str]]:
    """``(exit status, modules)``: every module that ``cuik ARGV`` imported, and every
    top-level package of them, in a fresh interpreter."""
    run = subprocess.run([sys.executable, "-c", PROBE.format(argv=list(argv))], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout.strip().splitlines()[-1])
    modules = set(report["modules"])
    return report["status"], modules | {m.split(".")[0] for m in modules}


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["solve", "--help"], ["slam", "--help"],
                                  ["trace", "--help"]])
def test_version_and_help_import_nothing_heavy(argv):
    status, modules = imported(*argv)
    assert status == 0
    assert not modules & HEAVY, sorted(modules & HEAVY)
    assert "importlib.metadata" not in modules   # 50 ms of imports: the entry points are read directly


def test_version_looks_up_no_front_end():
    _, modules = imported("--version")
    assert not {m for m in modules if m.startswith(("mechanisms", "slam", "cuik.app.registry"))}


def test_help_imports_no_front_end_command():
    """``cuik --help`` lists every command by its one-line summary: the front ends are
    registered, but none of their command modules is imported."""
    _, modules = imported("--help")
    assert {"mechanisms.frontend", "slam.frontend"} <= modules
    assert not {m for m in modules if m.endswith("_cli") or m in {"slam.cli", "slam.cli3d"}}


def test_a_command_imports_only_its_own_arguments():
    _, modules = imported("slam", "--help")
    assert "slam.cli" in modules
    assert not {m for m in modules if m.startswith("mechanisms.") and m.endswith("_cli")}


@pytest.mark.parametrize("model", ["equations/circle-parabola.toml", "minibex/circle-parabola.bch"])
def test_a_small_solve_imports_no_sympy_scipy_matplotlib_or_networkx(model):
    status, modules = imported("solve", str(MODELS / model))
    assert status == 0
    assert "numpy" in modules
    # read into the engine's own expressions, compiled and differentiated without sympy
    assert not modules & {"sympy", "scipy", "matplotlib", "networkx", "yourdfpy", "dask"}, modules & HEAVY


def test_a_linkage_solve_imports_no_scipy_matplotlib_or_networkx():
    # its graph checks are the kinematics layer's and the linkage reader's own
    status, modules = imported("solve", str(MODELS / "linkages" / "four-bar.toml"))
    assert status == 0
    assert not modules & {"scipy", "matplotlib", "networkx", "yourdfpy", "dask"}, modules & HEAVY


def test_the_parser_lists_every_command_and_configures_the_one_run(capsys):
    from cuik.app.cli import build_parser
    from cuik.app.registry import registry

    names = ["solve", "compare", "equations", *registry().commands]
    listed = build_parser("solve")._subparsers._group_actions[0].choices
    assert list(listed) == names
    assert [a.dest for a in listed["slam"]._actions] == ["help"]   # listed, not configured
    everything = build_parser()._subparsers._group_actions[0].choices
    assert all(len(everything[name]._actions) > 1 for name in names)   # None: every command's arguments
    assert list(build_parser("solve", frontends=False)._subparsers._group_actions[0].choices) == names[:3]


@pytest.mark.parametrize("group", [ENTRY_POINT_GROUP, "console_scripts"])
def test_the_entry_points_are_those_importlib_metadata_finds(group):
    found = declared_entry_points(group)
    assert sorted(found) == sorted((ep.name, ep.value) for ep in entry_points(group=group))


def test_a_path_without_distributions_asks_importlib_metadata(tmp_path):
    (tmp_path / "other-1.0.dist-info").mkdir()
    (tmp_path / "other-1.0.dist-info" / "entry_points.txt").write_text("[console_scripts]\nother = other:main\n")
    assert declared_entry_points("console_scripts", [str(tmp_path)]) == [("other", "other:main")]
    # nothing declared in the group on that path: the answer is importlib.metadata's (sys.path's)
    assert sorted(declared_entry_points(ENTRY_POINT_GROUP, [str(tmp_path)])) == sorted(
        (ep.name, ep.value) for ep in entry_points(group=ENTRY_POINT_GROUP))
