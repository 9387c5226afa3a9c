"""The engine is compiled when cuik is installed, never when it runs (issue 23 row 9:
the first compile printed nothing when stderr was not a terminal, and a read-only
install said "compiling, about a minute" on every run)."""

import subprocess
import sys

from tests.helpers import MODELS


def test_a_solve_prints_nothing_on_stderr_and_loads_no_jit():
    code = ("import sys\n"
            "from cuik.app.cli import main\n"
            "status = main(['solve', sys.argv[1]])\n"
            "jit = [m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite')]\n"
            "print('JIT' if jit else 'none')\n"
            "sys.exit(status)")
    run = subprocess.run([sys.executable, "-c", code, str(MODELS / "linkages" / "3rpr.toml")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""                         # no compile message, no warning
    assert run.stdout.splitlines()[-1] == "none"    # numba is not imported, nor needed
    assert "6 solution clusters, 6 certified" in run.stdout


def test_the_engine_is_an_installed_extension():
    import importlib.machinery

    from cuik.core import kernel, kernel_ops

    assert kernel.require() is kernel_ops._engine
    assert kernel_ops._engine.__file__.endswith(tuple(importlib.machinery.EXTENSION_SUFFIXES))
