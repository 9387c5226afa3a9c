"""The layers import only downwards, and no module imports itself back through others.

The import graph is read from the source (every ``import`` statement, those inside
functions included, relative ones resolved), not from what a run happens to load.
"""

from __future__ import annotations

import ast

import networkx as nx
import pytest

from tests.helpers import ROOT

PACKAGES = ("cuik", "mechanisms", "slam")

#: each layer and the layers it may import (itself included)
ALLOWED = {
    "cuik.core": {"cuik.core"},
    "cuik.kinematics": {"cuik.core", "cuik.kinematics"},
    "cuik.app": {"cuik.core", "cuik.kinematics", "cuik.app"},
    "mechanisms": {"cuik.core", "cuik.kinematics", "cuik.app", "mechanisms"},
    "slam": {"cuik.core", "cuik.kinematics", "cuik.app", "slam"},
}


def _module_name(path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, object]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            out[_module_name(path)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The project module an imported name lives in (``cuik.core.solver.Solver`` → ``cuik.core.solver``)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str, path) -> set[str]:
    """Every project module that ``module`` imports, anywhere in its source."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module
            names = [f"{prefix}.{a.name}" for a in node.names] + [prefix]
        else:
            continue
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                found.add(target)
    return found


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for module, path in MODULES.items():
        g.add_node(module)
        for target in _imports(module, path):
            g.add_edge(module, target)
    return g


GRAPH = _graph()


def _layer(module: str) -> str | None:
    for layer in sorted(ALLOWED, key=len, reverse=True):
        if module == layer or module.startswith(layer + "."):
            return layer
    return None


def test_the_graph_is_read():
    # a check of the check: known edges are seen, relative imports resolved
    assert GRAPH.has_edge("cuik.core.solver", "cuik.core.propagate")
    assert GRAPH.has_edge("mechanisms.linkage", "cuik.app.models")
    assert GRAPH.has_edge("cuik.app.cli", "cuik.app.registry")  # an import inside a function


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layers_import_only_downwards(layer):
    bad = []
    for a, b in GRAPH.edges:
        if _layer(a) == layer and b != "cuik" and _layer(b) not in ALLOWED[layer]:
            bad.append(f"{a} imports {b}")
    assert not bad, "\n".join(bad)


def test_the_core_imports_nothing_above_it():
    above = ("cuik.kinematics", "cuik.app", "mechanisms", "slam")
    for a, b in GRAPH.edges:
        if a.startswith("cuik.core"):
            assert not b.startswith(above), f"{a} imports {b}"


def test_no_import_cycle():
    # the top-level package's lazy public API (``cuik/__init__.py``) imports on
    # attribute access only, and is a leaf of the graph
    cycles = list(nx.simple_cycles(GRAPH))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c + [c[0]]) for c in cycles[:5])


def test_the_core_and_the_kinematic_layer_never_import_the_facade():
    # ``import cuik`` from inside would tie every module to the public API
    for a, b in GRAPH.edges:
        assert b != "cuik" or a == "cuik.__main__", f"{a} imports the package facade"
