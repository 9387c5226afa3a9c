"""The docs' examples run from a fresh clone (issue 23 row 10): every file a shell
example names is in the repository, the benchmarks find their data without flags,
and the bad-flag message the docs quote is the real one."""

import re
import subprocess
import sys

import pytest

from tests.helpers import ROOT

DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
#: a file argument of a shell example: a relative path with a model or data suffix
FILE_ARG = re.compile(r"(?<![\w./-])((?:\.\./)?[\w.-]+(?:/[\w.-]+)+\.(?:toml|bch|urdf|g2o|txt|graph|json))\b")


def _shell_lines(text):
    """The command lines of the page's shell blocks, and of its plain blocks the lines
    that start with a command (``cuik``, ``python``, ``pip``, ``$``)."""
    for lang, block in re.findall(r"```(sh|bash|console|)\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.strip().removeprefix("$ ")
            if not line or line.startswith("#"):
                continue
            if lang or line.startswith(("cuik ", "python ", "pip ")):
                yield line


def _outputs(line):
    """Files the line writes (``--out F``, ``--json F``, ``--plot F``, ``> F``): not inputs."""
    return set(re.findall(r"(?:--out|--json|--plot|--animate|>)\s+(\S+)", line))


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_file_a_shell_example_names_is_shipped(doc):
    missing = []
    for line in _shell_lines(doc.read_text(encoding="utf-8")):
        written = _outputs(line)
        for arg in FILE_ARG.findall(line.split("#")[0]):
            if arg in written or arg.startswith("../") or (ROOT / arg).exists():
                if arg.startswith("../"):
                    missing.append(f"{arg} (outside the repository)")
                continue
            # a file an earlier command of the same page writes is fine
            if any(arg in _outputs(other) for other in _shell_lines(doc.read_text(encoding="utf-8"))):
                continue
            missing.append(arg)
    assert not missing, f"{doc.name}: {missing}"


def test_the_benchmarks_find_their_data_in_the_repository():
    for script in ("ibex_suite.py", "bench_engine.py", "bench_relax.py", "bench_distributed.py"):
        text = (ROOT / "benchmarks" / script).read_text(encoding="utf-8")
        assert '"shared"' not in text, script
    assert len(list((ROOT / "benchmarks" / "ibex-suite").rglob("*.bch"))) >= 190
    assert (ROOT / "benchmarks" / "ibex" / "Neveu1.bch").exists()


def test_the_bad_flag_message_is_the_one_the_docs_quote():
    quoted = re.search(r"`(cuik: solve: unrecognized arguments: --x)`", (ROOT / "docs" / "cli.md").read_text())
    assert quoted
    run = subprocess.run([sys.executable, "-m", "cuik", "solve", "m.toml", "--x"], capture_output=True, text=True)
    assert run.returncode == 2 and run.stderr.strip() == quoted.group(1)
