"""The house rules of the source tree, checked by reading the files with :mod:`ast`.

* No Python file under orchestrator/ or fmus/ is longer than :data:`MAX_LINES`.
* No import cycle among the modules of orchestrator/ (the ``seasquirt``
  package). Every import counts, at module level or inside a function: a
  function-level import is still a dependency of one module on another, and the
  lazy imports of this package are there to keep optional or heavy packages
  (dask, matplotlib, libcosim) off the import path of commands that do not need
  them, never to break a cycle. So a cycle hidden in a function, as export.py ->
  ssp.py -> export.py was, fails here too. The one exception is the body of an
  ``if __name__ == "__main__":`` block: it runs only when the file is the
  ``__main__`` script, when the module is not the package's module at all.
* No module imports a private name (``_x``) from another module of
  ``seasquirt`` or ``seasquirt_fmus``: what a module shares, it names publicly.
* No words from the issue tracker ("issue 32", "item 5") in the code, the docs,
  README.md or the scenario and campaign TOMLs: they mean nothing to a reader
  without the tracker.

Nothing is imported, built or run; every failure names the file and the line.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIR = ROOT / "orchestrator"
PACKAGE = "seasquirt"  # pyproject.toml installs orchestrator/ under this name
FMU_PACKAGE_DIR = ROOT / "fmus"  # installed as seasquirt_fmus
MAX_LINES = 450
# "issue 32", "items 2 and 5"; not a range such as "its items 1..n".
TRACKER_WORDS = re.compile(r"\b(?:issue|item)s? \d+\b(?!\.\.)", re.IGNORECASE)
# The one allowed: pythonfmu's own tracker, cited in build.py as the upstream
# report of the shared-module problem the FMU vendoring works around.
UPSTREAM_REFERENCE = "pythonfmu issue 228"
TEXT_SUFFIXES = {".py", ".toml", ".md", ".tmpl", ".c", ".h", ".txt"}
PUBLIC_DUNDERS = {"__version__"}


def _python_files(*folders: Path) -> list:
    return sorted(p for folder in folders for p in folder.rglob("*.py")
                  if "__pycache__" not in p.parts)


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT))


# -- file length ------------------------------------------------------------------

def too_long(path: Path, text: str, allowed: int = MAX_LINES) -> list:
    """``["file:line: ..."]`` naming the first line past ``allowed``, or nothing."""
    count = len(text.splitlines())
    if count <= allowed:
        return []
    return [f"{path}:{allowed + 1}: {count} lines, over the {allowed}-line limit"]


def test_no_source_file_is_over_the_line_limit():
    found = []
    for path in _python_files(PACKAGE_DIR, FMU_PACKAGE_DIR):
        found += too_long(_shown(path), path.read_text())
    assert not found, "\n".join(found)


def test_a_long_file_is_named_with_its_first_line_past_the_limit():
    assert too_long("a.py", "x = 1\n" * 451) == ["a.py:451: 451 lines, over the 450-line limit"]
    assert too_long("a.py", "x = 1\n" * 450) == []


# -- import cycles ------------------------------------------------------------------

def _module_name(path: Path, package_dir: Path = PACKAGE_DIR, package: str = PACKAGE) -> str:
    parts = list(path.relative_to(package_dir).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([package, *parts])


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


def _source_module(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    """The absolute name of the module ``from ... import`` reads, in ``module``."""
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _targets(node, module: str, is_package: bool, modules: set) -> set:
    """The package's modules that ``node`` (an import in ``module``) loads."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        prefix = _source_module(node, module, is_package)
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


def import_edges() -> dict:
    """{module: {imported module: "file:line" of its first import}} over the package."""
    paths = {_module_name(p): p for p in _python_files(PACKAGE_DIR)}
    modules = set(paths)
    edges = {}
    for module, path in paths.items():
        tree = ast.parse(path.read_text(), str(path))
        is_package = path.name == "__init__.py"
        found = {}
        for node in sorted(_imports(tree), key=lambda n: n.lineno):
            for target in _targets(node, module, is_package, modules):
                # A package's own __init__ is imported before any of its modules: not
                # a cycle by itself, so the edge to a parent package is left out.
                if not module.startswith(f"{target}."):
                    found.setdefault(target, f"{_shown(path)}:{node.lineno}")
        edges[module] = found
    return edges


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
    edges = import_edges()
    assert "seasquirt.scenario" in edges["seasquirt.master"]  # from .scenario import ...
    assert "seasquirt.run" in edges["seasquirt.studies.common"]  # from ..run import (lazy)
    assert "seasquirt.studies" in edges["seasquirt.cli"]  # from . import studies
    # from ..studies.ceiling import FIT_COLUMNS, inside a function
    assert "seasquirt.studies.ceiling" in edges["seasquirt.campaign.runner"]
    assert edges["seasquirt.master"]["seasquirt.scenario"].startswith("orchestrator/master.py:")


def test_no_import_cycles_in_the_package():
    edges = import_edges()
    found = cycles(edges)
    lines = [f"{edges[a][b]}: {a} imports {b}"
             for component in found for a in component for b in component if b in edges[a]]
    assert not found, "import cycles among orchestrator/ modules:\n" + "\n".join(lines)


def test_a_cycle_is_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


# -- private names --------------------------------------------------------------------

def private_imports(path: str, text: str, module: str, packages=(PACKAGE,)) -> list:
    """``["file:line: ..."]`` for each private name ``module`` imports from ``packages``."""
    tree = ast.parse(text, path)
    is_package = path.endswith("__init__.py")
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        source = _source_module(node, module, is_package)
        if source.split(".")[0] not in packages:
            continue  # another distribution's, or __future__
        for alias in node.names:
            if alias.name.startswith("_") and alias.name not in PUBLIC_DUNDERS:
                found.append(f"{path}:{node.lineno}: imports the private {alias.name} "
                             f"from {source}")
    return found


def test_no_module_imports_a_private_name_of_another():
    found = []
    for package_dir, package in ((PACKAGE_DIR, PACKAGE), (FMU_PACKAGE_DIR, "seasquirt_fmus")):
        for path in _python_files(package_dir):
            found += private_imports(_shown(path), path.read_text(),
                                     _module_name(path, package_dir, package),
                                     packages=(PACKAGE, "seasquirt_fmus"))
    # the benchmarks measure the package through its public names too
    for path in _python_files(ROOT / "benchmarks"):
        found += private_imports(_shown(path), path.read_text(), f"benchmarks.{path.stem}",
                                 packages=(PACKAGE, "seasquirt_fmus"))
    assert not found, "\n".join(found)


def test_a_private_import_is_named_with_its_line():
    text = "from __future__ import annotations\nimport os\nfrom .runner import Table, _Table\n"
    assert private_imports("orchestrator/campaign/__init__.py", text, "seasquirt.campaign") == [
        "orchestrator/campaign/__init__.py:3: imports the private _Table "
        "from seasquirt.campaign.runner"]
    assert private_imports("a.py", "from seasquirt import __version__\n", "seasquirt.a") == []
    assert private_imports("a.py", "from os import _exit\n", "seasquirt.a") == []
    assert private_imports("orchestrator/studies/a.py", "from ..scenario import _suggest\n",
                           "seasquirt.studies.a") == [
        "orchestrator/studies/a.py:1: imports the private _suggest from seasquirt.scenario"]


# -- tracker words ---------------------------------------------------------------------

def tracker_words(path: str, text: str) -> list:
    """``["file:line: 'issue 32'"]`` for each tracker reference in ``text``."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for match in TRACKER_WORDS.finditer(line.replace(UPSTREAM_REFERENCE, "")):
            found.append(f"{path}:{number}: {match.group(0)!r}")
    return found


def _prose_files() -> list:
    folders = (PACKAGE_DIR, FMU_PACKAGE_DIR, ROOT / "docs")
    files = [p for folder in folders for p in folder.rglob("*")
             if p.suffix in TEXT_SUFFIXES and p.is_file() and "__pycache__" not in p.parts]
    return sorted(files) + [ROOT / "README.md"]


def test_no_tracker_words_in_code_docs_or_tomls():
    found = []
    for path in _prose_files():
        found += tracker_words(_shown(path), path.read_text())
    assert not found, "words from the issue tracker:\n" + "\n".join(found)


def test_the_tracker_words_are_found_and_the_upstream_reference_is_not():
    text = "a fix\nfor Issue 32 and items 2 and 5\nsee pythonfmu issue 228\nits items 1..n\n"
    assert tracker_words("x.md", text) == ["x.md:2: 'Issue 32'", "x.md:2: 'items 2'"]
    assert tracker_words("x.md", "item 5 of pythonfmu issue 228") == ["x.md:1: 'item 5'"]
    assert tracker_words("x.md", "pythonfmu issue 229") == ["x.md:1: 'issue 229'"]
    assert (ROOT / "docs" / "design.md") in _prose_files()
    assert PACKAGE_DIR / "scenarios" / "autonomous.toml" in _prose_files()
