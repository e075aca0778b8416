"""The plugin-facing API is typed without `Any`: App, the frame graph (FrameGraph,
PassDecl, PassContext, FullscreenProgram), FrameData, settings, resources, config and the
schedule's System.

Read statically (ast): every public method's parameters and return, class-level fields and
`self.name: T` attributes of these classes. Run as a script, it prints how many lines of
engine/, systems/ and game/ mention `Any` (imports left out) and how many parameters are
typed exactly `Any`: `python tests/test_plugin_api_types.py [ROOT]`.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("engine", "systems", "game")
# module file -> the public names in it that plugins (features, mods) program against
PLUGIN_API: dict[str, tuple[str, ...]] = {
    "engine/app.py": ("App",),
    "engine/gpu/pass_context.py": ("PassContext",),
    "engine/gpu/framegraph.py": ("FrameGraph",),
    "engine/gpu/graph_types.py": ("PassDecl",),
    "engine/gpu/fullscreen.py": ("FullscreenProgram",),
    "engine/frame_data.py": ("FrameData",),
    "engine/settings.py": ("Settings", "SettingsGroup", "SettingInfo", "setting"),
    "engine/access.py": ("Resources",),
    "engine/config.py": ("Config",),
    "engine/schedule.py": ("System",),
}
_ANY = re.compile(r"\bAny\b")
_UNCHECKED_DUNDERS = {"__repr__", "__str__"}


def _params(fn: ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) -> list[ast.arg]:
    a = fn.args
    return [*a.posonlyargs, *a.args, *a.kwonlyargs, *([a.vararg] if a.vararg else []),
            *([a.kwarg] if a.kwarg else [])]


def any_counts(root: Path) -> tuple[int, int]:
    """(lines mentioning `Any` that are not imports, parameters annotated exactly `Any`)."""
    lines = params = 0
    for path in sorted(p for pkg in PACKAGES for p in (root / pkg).rglob("*.py")):
        text = path.read_text()
        lines += sum(1 for ln in text.splitlines()
                     if _ANY.search(ln) and not re.match(r"\s*(from|import)\s", ln))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                params += sum(1 for arg in _params(node) if arg.annotation is not None
                              and ast.unparse(arg.annotation) in ("Any", "'Any'"))
    return lines, params


def _function_problems(fn: ast.FunctionDef | ast.AsyncFunctionDef, where: str) -> list[str]:
    out = []
    for i, arg in enumerate(_params(fn)):
        if i == 0 and arg.arg in ("self", "cls"):
            continue
        if arg.annotation is None:
            out.append(f"{where}({arg.arg}) has no annotation")
        elif _ANY.search(ast.unparse(arg.annotation)):
            out.append(f"{where}({arg.arg}: {ast.unparse(arg.annotation)})")
    if fn.name != "__init__":
        if fn.returns is None:
            out.append(f"{where} has no return annotation")
        elif _ANY.search(ast.unparse(fn.returns)):
            out.append(f"{where} -> {ast.unparse(fn.returns)}")
    return out


def api_problems(source: str, names: tuple[str, ...], label: str) -> list[str]:
    """Where the public API `names` of module `source` is untyped or typed with Any."""
    out: list[str] = []
    found = set()
    for node in ast.parse(source).body:
        if isinstance(node, ast.FunctionDef) and node.name in names:
            found.add(node.name)
            out += _function_problems(node, f"{label}:{node.name}")
        if not (isinstance(node, ast.ClassDef) and node.name in names):
            continue
        found.add(node.name)
        for item in node.body:
            if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name) \
                    and not item.target.id.startswith("_") \
                    and _ANY.search(ast.unparse(item.annotation)):
                out.append(f"{label}:{node.name}.{item.target.id}: {ast.unparse(item.annotation)}")
            if not isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            public = not item.name.startswith("_") or (
                item.name.startswith("__") and item.name not in _UNCHECKED_DUNDERS)
            if public:
                out += _function_problems(item, f"{label}:{node.name}.{item.name}")
            for sub in ast.walk(item):  # self.name: T = ... in any method
                if isinstance(sub, ast.AnnAssign) and isinstance(sub.target, ast.Attribute) \
                        and isinstance(sub.target.value, ast.Name) \
                        and sub.target.value.id == "self" and not sub.target.attr.startswith("_") \
                        and _ANY.search(ast.unparse(sub.annotation)):
                    out.append(f"{label}:{node.name}.{sub.target.attr}: "
                               f"{ast.unparse(sub.annotation)}")
    out += [f"{label}: no {n}" for n in names if n not in found]
    return out


def test_the_checker_finds_any_and_missing_annotations():
    source = '''
class Api:
    field: Any
    def __init__(self, gl: Any, size) -> None:
        self.runtime: dict[str, Any] = {}
        self._private: Any = None
    def ok(self, x: int) -> int: ...
    def bad(self, x: object) -> Any: ...
    def _hidden(self, x: Any) -> Any: ...
def helper(x: Any) -> None: ...
'''
    assert sorted(api_problems(source, ("Api", "helper", "Gone"), "m")) == sorted([
        "m:Api.field: Any", "m:Api.__init__(gl: Any)", "m:Api.__init__(size) has no annotation",
        "m:Api.runtime: dict[str, Any]", "m:Api.bad -> Any", "m:helper(x: Any)", "m: no Gone"])


def test_the_plugin_facing_api_has_no_any():
    problems = [p for path, names in PLUGIN_API.items()
                for p in api_problems((ROOT / path).read_text(), names, path)]
    assert problems == []


def test_any_counts_count_lines_and_parameters(tmp_path):
    (tmp_path / "engine").mkdir()
    (tmp_path / "engine" / "m.py").write_text(
        "from typing import Any\n"
        "def f(a: Any, b: list[Any], c: int) -> Any: ...\n"
        "x: Any = lambda: 0  # Anyway\n")
    assert any_counts(tmp_path) == (2, 1)


if __name__ == "__main__":
    lines, params = any_counts(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT)
    print(f"{lines} lines mention Any, {params} parameters typed Any")
