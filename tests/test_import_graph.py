"""No import cycles among the sea_design modules (function-level imports included).

The graph has an edge A -> B for every ``import``/``from ... import`` in A
(at any depth) that names a sea_design module B, plus A -> P for every
package P that importing B initializes first and that does not contain A.
A cycle means the architecture's data flow (derivations -> generated ->
model -> tuning -> passivity -> discrete -> export/bench -> pipeline -> CLI)
is broken somewhere, even if a function-level import hides it at run time.
"""

from __future__ import annotations

import ast
from pathlib import Path

import sea_design

PKG = Path(sea_design.__file__).parent


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _resolve(importer: str, is_pkg: bool, level: int, module: str | None) -> str:
    base = importer.split(".") if is_pkg else importer.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def import_graph() -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = (
                    _resolve(name, is_pkg, node.level, node.module)
                    if node.level
                    else node.module or ""
                )
                targets = [f"{base}.{a.name}" for a in node.names]
                if not (name + ".").startswith(base + "."):  # not our own package
                    targets.append(base)
            for t in targets:
                if t not in mods or t == name:
                    continue
                graph[name].add(t)
                # the packages that importing t initializes first, unless they contain us
                parts = t.split(".")
                for i in range(1, len(parts)):
                    parent = ".".join(parts[:i])
                    if parent in mods and not (name + ".").startswith(parent + "."):
                        graph[name].add(parent)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_cycle_detector_can_fail():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(g) == [["a", "b", "c"]]


def test_the_graph_sees_function_level_imports():
    g = import_graph()
    # pipeline imports the bench inside build_design only
    assert "sea_design.bench.identify" in g["sea_design.pipeline"]


#: Most function-level internal imports (issue 22): the CLI's, which keep ``--help``
#: free of the design stack; anything else belongs at module top.
MAX_FUNCTION_LEVEL_IMPORTS = 25
_REASONS = ("lazy", "first use", "cycle", "optional", "--help")


def _function_level_imports() -> list[tuple[Path, int, str]]:
    """(file, line, the reason text) of every ``from .x import y`` inside a function."""
    out = []
    for path in PKG.rglob("*.py"):
        lines = path.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            doc = ast.get_docstring(node) or ""
            for sub in ast.walk(node):
                if isinstance(sub, ast.ImportFrom) and sub.level > 0:
                    near = "\n".join(lines[max(0, sub.lineno - 3) : sub.lineno])
                    out.append((path, sub.lineno, near + "\n" + doc))
    return out


def test_function_level_internal_imports_are_few_and_say_why():
    found = _function_level_imports()
    assert len(found) <= MAX_FUNCTION_LEVEL_IMPORTS, [f"{p.name}:{n}" for p, n, _ in found]
    silent = [
        f"{p.relative_to(PKG)}:{n}" for p, n, why in found if not any(r in why for r in _REASONS)
    ]
    assert not silent, f"function-level imports without a reason (comment or docstring): {silent}"
