"""Where a Ctrl-C is delivered (:mod:`cuik.app.interrupts`).

The two defects it fixes, each reproduced here without the fix first, so that the
test shows it can fail:

- a KeyboardInterrupt raised inside llvmlite is swallowed ("Exception ignored"):
  the handler defers it until llvmlite has returned;
- on CPython 3.11, a KeyboardInterrupt out of ``exec`` of a string, even caught,
  makes the process end by SIGINT (status -2) at exit.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import pytest

from cuik.app import interrupts

ROOT = Path(__file__).resolve().parents[2]


def _in_module(name: str, source: str, func: str):
    """``func`` from ``source`` run as if it were defined in module ``name``."""
    module = types.ModuleType(name)
    exec(compile(textwrap.dedent(source), f"<{name}>", "exec"), module.__dict__)
    return getattr(module, func)


FAKE = """
import signal, time
def send_and_work(seconds):
    signal.raise_signal(signal.SIGINT)
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:   # bytecodes: where a handler would raise
        pass
    return "returned"
"""


def test_in_unsafe_code_sees_an_llvmlite_frame_anywhere_on_the_stack():
    probe = _in_module("llvmlite.binding.fake", "import sys\ndef f(g):\n    return g()\n", "f")
    assert probe(lambda: interrupts.in_unsafe_code(sys._getframe()))
    assert not interrupts.in_unsafe_code(sys._getframe())
    lookalike = _in_module("llvmlite_extras", "import sys\ndef f(g):\n    return g()\n", "f")
    assert not lookalike(lambda: interrupts.in_unsafe_code(sys._getframe()))


@pytest.fixture
def cuik_handler():
    previous, hook = signal.getsignal(signal.SIGINT), sys.unraisablehook
    interrupts.install()
    interrupts._last_raise[0] = -1e9     # each test's Ctrl-C is a new one
    yield
    interrupts._pending.clear()
    signal.signal(signal.SIGINT, previous)
    sys.unraisablehook = hook


def test_a_ctrl_c_inside_llvmlite_waits_for_it_to_return_then_arrives(cuik_handler):
    work = _in_module("llvmlite.fake", FAKE, "send_and_work")
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        assert work(0.2) == "returned"   # not interrupted inside ...
        time.sleep(5)                    # ... and interrupted as soon as it is out
    assert 0.2 <= time.perf_counter() - t0 < 2.0


def test_a_ctrl_c_elsewhere_raises_at_once(cuik_handler):
    work = _in_module("numba.fake", FAKE, "send_and_work")
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        work(5.0)
    assert time.perf_counter() - t0 < 1.0


class _RaisesInDel:
    def __del__(self):
        raise KeyboardInterrupt   # what a Ctrl-C landing in a finaliser looks like


def test_a_ctrl_c_swallowed_by_a_finaliser_is_delivered_again(cuik_handler, capsys):
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        _RaisesInDel()           # "Exception ignored in ..." without the hook
        time.sleep(5)
    assert time.perf_counter() - t0 < 2.0
    assert "Exception ignored" not in capsys.readouterr().err


EXEC_CAUGHT = """
import sys
{clear}
try:
    exec("raise KeyboardInterrupt")
except KeyboardInterrupt:
    pass
print("handled")
{call}
sys.exit(3)
"""


def _run(folder: Path, clear: bool) -> subprocess.CompletedProcess:
    """The program as ``python -m`` runs it (``cuik`` is run so; a script file is not hit)."""
    code = EXEC_CAUGHT.format(clear="from cuik.app.interrupts import clear_stale_flag" if clear else "",
                              call="clear_stale_flag()" if clear else "")
    (folder / "caught_in_exec.py").write_text(code, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "caught_in_exec"], cwd=folder, env=env, capture_output=True,
                          text=True, timeout=60)


def test_a_caught_interrupt_out_of_exec_leaves_the_exit_status_alone(tmp_path):
    bare = _run(tmp_path, clear=False)
    if bare.returncode != -signal.SIGINT:
        pytest.skip(f"this interpreter ({sys.version.split()[0]}) does not have the defect")
    fixed = _run(tmp_path, clear=True)
    assert (fixed.returncode, fixed.stdout.strip()) == (3, "handled"), fixed.stderr
