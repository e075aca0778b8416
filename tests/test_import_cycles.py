"""No import cycles among engine/, systems/ and game/.

The graph is static (ast): an edge for every import of a first-party module, at module
level or inside a function (a function-local import hides a cycle, it does not break
one). Imports under `if TYPE_CHECKING:` are left out: they never run.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("engine", "systems", "game")


def module_name(path: Path) -> str:
    """Dotted module name of a source file under ROOT (a package is its __init__)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _runtime_imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement that can run, skipping `if TYPE_CHECKING:` bodies."""
    out: list[ast.Import | ast.ImportFrom] = []
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            out.append(node)
        elif isinstance(node, ast.If) and _is_type_checking(node):
            stack.extend(node.orelse)
        else:
            stack.extend(ast.iter_child_nodes(node))
    return out


def import_graph() -> dict[str, dict[str, str]]:
    """Module -> {first-party module it imports: `file:line` of the first such import}."""
    files = {module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    graph: dict[str, dict[str, str]] = {}
    for name, path in files.items():
        is_pkg = path.name == "__init__.py"
        edges: dict[str, str] = {}
        where = path.relative_to(ROOT).as_posix()
        for node in _runtime_imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:  # relative: resolve against this module's package
                    pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                    pkg = pkg[: len(pkg) - (node.level - 1)]
                    base = ".".join([*pkg, base] if base else pkg)
                # `from pkg import sub` imports the submodule; `from mod import obj` the module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base
                           for a in node.names]
            for target in targets:
                if target in files and target != name:
                    edges.setdefault(target, f"{where}:{node.lineno}")
        graph[name] = edges
    return graph


def components(graph: dict[str, dict[str, str]]) -> list[list[str]]:
    """The strongly connected components of more than one module, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan; the graph is a few hundred modules deep at most
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                components.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(components)


def cycles(graph: dict[str, dict[str, str]]) -> list[list[str]]:
    """One shortest cycle through each strongly connected component."""
    return [_cycle_in(graph, set(comp), comp[0]) for comp in components(graph)]


def _cycle_in(graph: dict[str, dict[str, str]], comp: set[str], start: str) -> list[str]:
    """A shortest cycle from `start` back to itself inside one component (breadth first)."""
    parent: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v]):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parent[path[-1]])
                    return [*reversed(path), start]
                if w in comp and w not in parent:
                    parent[w] = v
                    nxt.append(w)
        frontier = nxt
    raise AssertionError(f"{start} is in no cycle")  # pragma: no cover


def describe(graph: dict[str, dict[str, str]], cycle: list[str]) -> str:
    """`a (a.py:3) -> b (b.py:7) -> a`: each step with the file and line of its import."""
    steps = [f"{a} ({graph[a][b]})" for a, b in zip(cycle, cycle[1:], strict=False)]
    return " -> ".join([*steps, cycle[-1]])


def test_the_graph_sees_first_party_imports():
    graph = import_graph()
    assert graph["engine.gpu.shaders"]["engine.errors"].startswith("engine/gpu/shaders.py:")
    assert "engine.terrain.materials" in graph["engine.terrain"]  # relative, from a package


def test_a_cycle_is_found_and_named():
    graph = {"a": {"b": "a.py:1"}, "b": {"c": "b.py:2"}, "c": {"a": "c.py:3", "d": "c.py:4"},
             "d": {}}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert describe(graph, ["a", "b", "c", "a"]) == "a (a.py:1) -> b (b.py:2) -> c (c.py:3) -> a"


def test_no_import_cycles():
    graph = import_graph()
    found = []
    for comp in components(graph):
        cycle = _cycle_in(graph, set(comp), comp[0])
        rest = sorted(set(comp) - set(cycle))
        found.append(describe(graph, cycle) + (f" (its component also holds {', '.join(rest)})"
                                               if rest else ""))
    assert not found, "import cycles:\n" + "\n".join(found)
