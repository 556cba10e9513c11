"""The package's layers: every module imports cold, imports go only downwards, and no import cycle exists.

The import graph is read from the source (``ast``), counting imports inside functions too: a lazy import
hides a cycle from Python but not from a reader, and breaks the first script that imports the other side
first. Imports under ``if TYPE_CHECKING:`` are for annotations only and do not count.
"""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
import textwrap
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

import chain_of_modality

PACKAGE = "chain_of_modality"
SOURCE = Path(chain_of_modality.__file__).parent

# Lowest first; a unit (top-level module or subpackage) may import only itself and the units before it.
LAYERS: tuple[str, ...] = (
    "errors",
    "_atomic",
    "jsonfile",
    "tiers",
    "media",
    "signals",
    "plan",
    "vlm",
    "hands",
    "demo",
    "sim",
    "robot",
    "tasks",
    "synth",
    "reasoning",
    "codegen",
    "trials",
    "pipeline",
    "viz",
    "report",
    "bench",
    "cli",
)


def module_names(source: Path, package: str) -> dict[str, Path]:
    """Every module of the package under ``source`` by dotted name (packages by their ``__init__``)."""
    names = {}
    for path in sorted(source.rglob("*.py")):
        parts = [package, *path.relative_to(source).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> Iterable[ast.Import | ast.ImportFrom]:
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            yield from (n for child in node.orelse for n in _imports_of(child))
            continue
        yield from _imports_of(node)


def _imports_of(node: ast.AST) -> Iterable[ast.Import | ast.ImportFrom]:
    if isinstance(node, ast.Import | ast.ImportFrom):
        yield node
    else:
        yield from _imports(node)


def import_graph(source: Path, package: str) -> dict[str, set[str]]:
    """Module -> the package's modules it imports, at any depth of the file.

    Importing ``a.b.c`` also runs the ``__init__`` of ``a.b``: an edge to each enclosing package of the
    target except those enclosing the importer itself (its own package is already being imported).
    """
    modules = module_names(source, package)
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = name.split(".")[: len(name.split(".")) - node.level + is_package]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [
                    f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                    for alias in node.names
                ]
            for target in targets:
                while target not in modules and "." in target:
                    target = target.rsplit(".", 1)[0]
                if target not in modules or target == name:
                    continue
                graph[name].add(target)
                parent = target
                while "." in parent:
                    parent = parent.rsplit(".", 1)[0]
                    if parent in modules and parent != package and not name.startswith(parent + "."):
                        graph[name].add(parent)
    return graph


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_violations(graph: Mapping[str, set[str]], layers: tuple[str, ...]) -> list[str]:
    """``importer -> imported`` for each import of a unit at the importer's layer or above (not its own)."""
    rank = {unit: position for position, unit in enumerate(layers)}
    found = []
    for importer, targets in sorted(graph.items()):
        for target in sorted(targets):
            here, there = _unit(importer), _unit(target)
            if here == there or "" in (here, there):
                continue
            if rank[there] >= rank[here]:
                found.append(f"{importer} -> {target}")
    return found


def test_every_unit_of_the_package_has_a_layer():
    units = {_unit(name) for name in module_names(SOURCE, PACKAGE)} - {""}
    assert units == set(LAYERS)


def test_no_import_cycle():
    assert cycles(import_graph(SOURCE, PACKAGE)) == []


def test_imports_go_only_down_the_layers():
    assert layer_violations(import_graph(SOURCE, PACKAGE), LAYERS) == []


def test_the_package_docstring_lists_the_layers_in_order():
    named = re.findall(r"``(\w+)``", chain_of_modality.__doc__.split("1. core", 1)[1])
    assert [unit for unit in named if unit in LAYERS] == list(LAYERS)


def _write_package(root: Path, files: Mapping[str, str]) -> Path:
    for relative, text in files.items():
        path = root / "toy" / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return root / "toy"


def test_the_checks_catch_a_lazy_cycle_and_an_upward_import(tmp_path):
    source = _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "low/__init__.py": "from toy.low.a import f\n",
            "low/a.py": "def f():\n    from toy.low import b\n",
            "low/b.py": "from toy.low.a import f\n",
            "high/__init__.py": "",
            "high/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from toy.low import a\n",
            "low/d.py": "from ..high import c\n",
        },
    )
    graph = import_graph(source, "toy")
    assert cycles(graph) == [["toy.low.a", "toy.low.b"]]
    assert graph["toy.high.c"] == set()  # annotations only
    assert layer_violations(graph, ("low", "high")) == ["toy.low.d -> toy.high", "toy.low.d -> toy.high.c"]


_COLD_IMPORTS = """
import importlib, json, os, sys, traceback
for heavy in ("numpy", "scipy.signal", "scipy.optimize", "mujoco", "pydantic", "typer", "rich", "av", "PIL"):
    importlib.import_module(heavy)  # third-party libraries once, before the fork: only our modules run cold
failed = {}
for name in sys.argv[1:]:
    read, write = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(read)
        try:
            importlib.import_module(name)
            os._exit(0)
        except BaseException:
            os.write(write, traceback.format_exc(limit=-3).encode()[-2000:])
            os._exit(1)
    os.close(write)
    with os.fdopen(read, "rb") as pipe:
        message = pipe.read().decode()
    if os.waitpid(child, 0)[1]:
        failed[name] = message
print(json.dumps(failed))
"""


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_every_module_imports_cold_in_a_fresh_interpreter():
    names = sorted(module_names(SOURCE, PACKAGE))
    done = subprocess.run(
        [sys.executable, "-c", _COLD_IMPORTS, *names], capture_output=True, text=True, timeout=600, check=True
    )
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {}
