"""The package's layers import downward only, at module top and inside functions.

models <- systems <- diagrams <- analysis <- optimization <- reports <- commands: a module may
import from its own layer and the layers to its left, never to its right. Below them all sit
the shared helpers (errors, io, formatting, progress, processes, provenance, metrics, codegen,
matrix_exponential, defaults); ``config`` sits between ``models`` (which it reads: body regions,
the arm) and ``systems``; the thesis's reproduction between ``optimization`` and ``reports``.
Every ``import``/``from ... import`` of an ``hrisafe`` module anywhere in a file counts (the AST
is walked, so an import deferred into a function cannot hide one that runs up). A module whose
layer is not known fails the test: a new package must say where it sits.
"""

import ast
from pathlib import Path

import pytest

import hrisafe

PACKAGE = Path(hrisafe.__file__).parent
#: Dotted prefixes (longest match wins) and their layer; higher may import lower, not the reverse.
LAYERS = {
    "hrisafe": 0,  # the package root: __version__; its front door loads names lazily by string
    "hrisafe.errors": 0,
    "hrisafe.io": 0,
    "hrisafe.progress": 0,
    "hrisafe.processes": 0,
    "hrisafe.provenance": 0,
    "hrisafe.metrics": 0,
    "hrisafe.codegen": 0,
    "hrisafe.matrix_exponential": 0,
    "hrisafe.formatting": 0,
    "hrisafe.defaults": 0,
    "hrisafe.models": 1,
    "hrisafe.config": 2,
    "hrisafe.systems": 3,
    "hrisafe.diagrams": 4,
    "hrisafe.analysis": 5,
    "hrisafe.optimization": 6,
    "hrisafe.thesis": 7,
    "hrisafe.reports": 8,
    "hrisafe.commands": 9,
    "hrisafe.cli": 9,
    "hrisafe.__main__": 9,
}
NAMES = {layer: name for name, layer in sorted(LAYERS.items(), key=lambda kv: -len(kv[0]))}


def layer_of(module: str) -> int | None:
    """The layer of a dotted module name (longest known prefix), or None if unknown."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYERS and (n > 1 or len(parts) == 1):
            return LAYERS[prefix]
    return None


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(tree: ast.AST, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, dotted name) of every hrisafe module ``tree`` imports, relative ones resolved.

    ``from hrisafe.x import y`` counts as importing ``hrisafe.x.y`` when that has a layer (a
    module, or a name under a known prefix), else as importing ``hrisafe.x``.
    """
    out = []
    base = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "hrisafe"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[: len(base) - node.level + 1]
                source = ".".join(anchor + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if source.split(".")[0] != "hrisafe":
                continue
            for alias in node.names:
                name = f"{source}.{alias.name}"  # a module, or a name defined in ``source``
                out.append((node.lineno, name if layer_of(name) is not None else source))
    return out


def violations(path: Path) -> list[str]:
    module = module_name(path)
    own = layer_of(module)
    if own is None:
        return [f"{module}: its layer is unknown; add it to LAYERS in {Path(__file__).name}"]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for line, name in imported_modules(tree, module, path.name == "__init__.py"):
        target = layer_of(name)
        if target is None or target > own:
            where = "an unknown layer" if target is None else f"layer {NAMES[target]}"
            out.append(f"{module}:{line} imports {name} ({where}, above {NAMES[own]})")
    return out


def test_imports_go_down_the_layers():
    modules = sorted(PACKAGE.rglob("*.py"))
    assert len(modules) > 40  # the walk found the package
    found = [v for path in modules for v in violations(path)]
    assert not found, "imports that run up the layers:\n" + "\n".join(found)


@pytest.mark.parametrize(
    ("source", "module", "expected"),
    [
        # inside a function, relative, and a from-import of a module: all seen
        ("def f():\n    from hrisafe.reports import report\n", "hrisafe.analysis.x", True),
        ("from ..optimization import verify\n", "hrisafe.analysis.sweep", True),
        ("from . import tables\n", "hrisafe.analysis.batch.engine", False),
        ("import hrisafe.commands.sweep\n", "hrisafe.cli", False),
        ("from hrisafe.diagrams.simulate import run_scenario\n", "hrisafe.systems.x", True),
        ("from hrisafe import __version__\n", "hrisafe.reports.report", False),
        ("from hrisafe.config import ScenarioConfig\n", "hrisafe.models.gen3", True),
    ],
)
def test_the_checker_sees_upward_imports(source, module, expected):
    found = [
        name
        for _, name in imported_modules(ast.parse(source), module, False)
        if layer_of(name) is None or layer_of(name) > layer_of(module)
    ]
    assert bool(found) is expected, found


#: Packages whose modules may import inside functions without saying why: a command imports its
#: engine when it runs, so that ``hrisafe --help`` and argument errors load no Drake.
DEFERRED_ANYWHERE = ("hrisafe.commands", "hrisafe.cli", "hrisafe.__main__")


def unexplained_deferred_imports(source: str) -> list[int]:
    """Lines of the imports inside a function that no comment explains.

    An import belongs at the module's top; one inside a function (an import cycle, an optional
    or heavy dependency loaded only where it is used) says why in a comment on its line or on
    the line just above it.
    """
    lines = source.splitlines()
    found = []
    for func in ast.walk(ast.parse(source)):
        if not isinstance(func, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for node in ast.walk(func):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            here = lines[node.lineno - 1]
            above = lines[node.lineno - 2].strip() if node.lineno > 1 else ""
            if "#" not in here and not above.startswith("#"):
                found.append(node.lineno)
    return sorted(set(found))


def test_imports_inside_functions_say_why():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = module_name(path)
        if module.startswith(DEFERRED_ANYWHERE):
            continue
        lines = unexplained_deferred_imports(path.read_text(encoding="utf-8"))
        found += [f"{module}:{line}" for line in lines]
    assert not found, (
        "imports inside functions without a comment saying why (move them to the top, or say "
        "why they wait: an import cycle, an optional or heavy dependency):\n" + "\n".join(found)
    )


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("import numpy as np\n\ndef f():\n    return np\n", []),
        ("def f():\n    import numpy as np\n    return np\n", [2]),
        ("def f():\n    import pyarrow  # optional extra\n", []),
        ("def f():\n    # an import cycle: y imports this module\n    from x import y\n", []),
        ("class A:\n    def m(self):\n        from x import (\n            y,\n        )\n", [3]),
        ("def f():\n    def g():\n        import os\n", [3]),
    ],
)
def test_the_checker_sees_unexplained_deferred_imports(source, expected):
    assert unexplained_deferred_imports(source) == expected


def module_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports (deferred imports included), each import
    resolved to the longest dotted prefix that is a module or package of hrisafe."""
    paths = sorted(PACKAGE.rglob("*.py"))
    known = {module_name(path) for path in paths}

    def resolve(name: str) -> str | None:
        parts = name.split(".")
        for n in range(len(parts), 0, -1):
            if ".".join(parts[:n]) in known:
                return ".".join(parts[:n])
        return None

    graph: dict[str, set[str]] = {}
    for path in paths:
        module = module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        targets = {
            resolve(n) for _, n in imported_modules(tree, module, path.name == "__init__.py")
        }
        graph[module] = {t for t in targets if t and t != module and t != "hrisafe"}
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_package_has_no_import_cycle():
    cycles = import_cycles(module_graph())
    assert not cycles, "modules that import each other:\n" + "\n".join(map(" <-> ".join, cycles))


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert import_cycles(graph) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []
