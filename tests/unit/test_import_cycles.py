"""No import cycles among the modules of orchestrator/ (the `seasquirt` package).

Every import counts, at module level or inside a function: a function-level
import is still a dependency of one module on another, and the lazy imports of
this package are there to keep optional or heavy packages (dask, matplotlib,
libcosim) off the import path of commands that do not need them, never to
break a cycle. So a cycle hidden in a function, as export.py -> ssp.py ->
export.py was, fails here too. The one exception is the body of an
``if __name__ == "__main__":`` block: it runs only when the file is the
``__main__`` script, when the module is not the package's module at all.

The imports are read with :mod:`ast`, without importing anything.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIR = ROOT / "orchestrator"
PACKAGE = "seasquirt"  # pyproject.toml installs orchestrator/ under this name


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE_DIR).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([PACKAGE, *parts])


def _is_main_guard(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return (isinstance(node, ast.If) and isinstance(test, ast.Compare)
            and isinstance(test.left, ast.Name) and test.left.id == "__name__"
            and any(isinstance(c, ast.Constant) and c.value == "__main__"
                    for c in test.comparators))


def _imports(tree: ast.AST):
    """Every Import and ImportFrom node, outside ``if __name__ == "__main__":`` bodies."""
    pending = [tree]
    while pending:
        node = pending.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        if _is_main_guard(node):
            pending.extend(node.orelse)
            continue
        pending.extend(ast.iter_child_nodes(node))


def _targets(node, module: str, is_package: bool, modules: set) -> set:
    """The package's modules that ``node`` (an import in ``module``) loads."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        if node.level:
            base = module.split(".")
            if not is_package:
                base = base[:-1]
            base = base[:len(base) - (node.level - 1)]
            prefix = ".".join(base + ([node.module] if node.module else []))
        else:
            prefix = node.module or ""
        # `from . import build` loads the module seasquirt.build; `from .x import f`
        # loads seasquirt.x (f is a name in it).
        names = [f"{prefix}.{alias.name}" for alias in node.names] + [prefix]
    found = set()
    for name in names:
        # The named module and the packages above it (importing a.b runs a/__init__).
        parts = name.split(".")
        for k in range(1, len(parts) + 1):
            candidate = ".".join(parts[:k])
            if candidate in modules and candidate != module:
                found.add(candidate)
    return found


def import_graph() -> dict:
    """{module: set of the package's modules it imports}, for every module of the package."""
    paths = {_module_name(p): p for p in sorted(PACKAGE_DIR.rglob("*.py"))}
    modules = set(paths)
    graph = {}
    for module, path in paths.items():
        tree = ast.parse(path.read_text(), str(path))
        is_package = path.name == "__init__.py"
        edges = set()
        for node in _imports(tree):
            edges |= _targets(node, module, is_package, modules)
        # A package's own __init__ is imported before any of its modules: not a cycle
        # by itself, so the edge from a submodule to its parent package is left out.
        graph[module] = {m for m in edges if not module.startswith(f"{m}.")}
    return graph


def cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for peer in sorted(graph.get(node, ())):
            if peer not in index:
                visit(peer)
                low[node] = min(low[node], low[peer])
            elif peer in on_stack:
                low[node] = min(low[node], index[peer])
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
    return sorted(found)


def test_the_graph_sees_relative_and_package_imports():
    graph = import_graph()
    assert "seasquirt.scenario" in graph["seasquirt.master"]  # from .scenario import ...
    assert "seasquirt.run" in graph["seasquirt.studies.common"]  # from ..run import (lazy)
    assert "seasquirt.studies" in graph["seasquirt.cli"]  # from . import studies


def test_no_import_cycles_in_the_package():
    found = cycles(import_graph())
    assert not found, "import cycles among orchestrator/ modules: " + "; ".join(
        " <-> ".join(component) for component in found)


def test_a_cycle_is_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
