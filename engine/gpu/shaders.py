"""GLSL loading from shaders/ with #include, injected #defines and error locations.

Files hold no `#version` line; the loader adds `#version 330 core`, the
defines, and `#line` markers around every included file. Each file gets a
source-string number, so a compile error `0:12(3): ...` is reported as
`shaders/terrain/basic.frag:12: ...` with the original file and line.

A file (and each file it includes) is looked up under the caller's `root` first, then
under `shaders/`: a mod passes its own folder, so its shader sits beside its `.py` and
still includes `common/...` from the engine.

`build_program` also returns every file a program was made of (includes too), so that a
watcher can rebuild it when one changes (engine.hot_reload); `engine.gpu.program.load_program`
wraps it in a `ReloadableProgram` that does.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import moderngl

from engine.errors import TerraError
from engine.layouts import shader_defines
from engine.paths import ROOT, SHADERS

__all__ = ["ShaderError", "ShaderSource", "preprocess", "build_program"]

_STAGE = re.compile(r"^(vertex|fragment|geometry)_shader$", re.MULTILINE)
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
# Mesa: "0:12(3): error: ..."; NVIDIA: "0(12) : error C0000: ..."
_LOCATIONS = (re.compile(r"^(\d+):(\d+)\(\d+\):\s*(.*)$"), re.compile(r"^(\d+)\((\d+)\)\s*:\s*(.*)$"))


class ShaderError(TerraError):
    """A shader failed to preprocess, compile or link; the message names file and line.

    `paths` are the files involved (a missing one where it was looked for first): fixing
    one of them may fix the shader.
    """

    def __init__(self, message: str, paths: list[Path] | tuple[Path, ...] = ()) -> None:
        super().__init__(message)
        self.paths = list(paths)


@dataclass
class ShaderSource:
    """Preprocessed GLSL plus the table from source-string numbers back to files."""

    text: str
    files: list[str] = field(default_factory=list)
    paths: list[Path] = field(default_factory=list)  # the same files, resolved

    def locate(self, log: str) -> str:
        """Rewrite driver log lines `N:LINE(...)` as `file:LINE:` using the file table."""
        out = []
        for line in log.splitlines():
            for pattern in _LOCATIONS:
                m = pattern.match(line.strip())
                if m and int(m.group(1)) < len(self.files):
                    line = f"{self.files[int(m.group(1))]}:{m.group(2)}: {m.group(3)}"
                    break
            out.append(line)
        return "\n".join(out)


def preprocess(path: str | Path, defines: dict[str, object] | None = None,
               root: Path | None = None, version: str = "330 core") -> ShaderSource:
    """Expand #include directives of `path` (relative to `root`, else to `shaders/`) and
    inject `defines`."""
    root = root or SHADERS
    src = ShaderSource("")
    header = [f"#version {version}"]
    header += [f"#define {k} {_glsl_value(v)}" for k, v in (defines or {}).items()]
    body = _expand(root, Path(path), src, stack=())
    src.text = "\n".join(header) + "\n" + body
    return src


def _glsl_value(v: object) -> str:
    """GLSL literal for a Python value (floats always get a decimal point)."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v) if ("." in repr(v) or "e" in repr(v)) else f"{v}.0"
    return str(v)


def _display(file: Path) -> str:
    """How errors name a shader file: relative to the project when inside it."""
    try:
        return file.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return file.as_posix()


def _find(root: Path, rel: Path) -> Path | None:
    """`rel` under `root`, else under `shaders/`."""
    for base in dict.fromkeys((root, SHADERS)):
        if (base / rel).is_file():
            return base / rel
    return None


def _expand(root: Path, rel: Path, src: ShaderSource, stack: tuple[str, ...]) -> str:
    """Return `rel` with includes expanded; each file gets its own source-string number."""
    file = _find(root, rel)
    if file is None:
        where = stack[-1] if stack else "shader loader"
        looked = "shaders/" if root == SHADERS else f"{_display(root)}/ or shaders/"
        raise ShaderError(f"{where}: cannot find {rel.as_posix()} in {looked}",
                          [*src.paths, (root / rel).resolve()])
    name = _display(file)
    if name in stack:
        raise ShaderError(f"{name}: #include cycle: {' -> '.join((*stack, name))}", src.paths)
    index = len(src.files)
    src.files.append(name)
    src.paths.append(file.resolve())
    lines = [f"#line 1 {index}"]
    for number, line in enumerate(file.read_text().splitlines(), start=1):
        m = _INCLUDE.match(line)
        if m:
            lines.append(_expand(root, Path(m.group(1)), src, (*stack, name)))
            lines.append(f"#line {number + 1} {index}")
        elif line.lstrip().startswith("#version"):
            raise ShaderError(f"{name}:{number}: remove #version; the loader adds it",
                              [*src.paths, file.resolve()])
        else:
            lines.append(line)
    return "\n".join(lines)


def build_program(gl: moderngl.Context, vertex: str, fragment: str, defines: dict[str, object] | None = None,
                  geometry: str | None = None, root: Path | None = None) -> tuple[Any, list[Path]]:
    """The plain moderngl program of `load_program`, and the resolved paths of every file it
    was made of."""
    stages = {"vertex_shader": vertex, "fragment_shader": fragment}
    if geometry:
        stages["geometry_shader"] = geometry

    defines = {**shader_defines(), **(defines or {})}
    sources = {k: preprocess(v, defines, root or SHADERS) for k, v in stages.items()}
    paths = list(dict.fromkeys(p for s in sources.values() for p in s.paths))
    try:
        text = {k: s.text for k, s in sources.items()}
        return gl.program(vertex_shader=text["vertex_shader"],
                          fragment_shader=text["fragment_shader"],
                          geometry_shader=text.get("geometry_shader")), paths
    except Exception as exc:  # moderngl.Error carries the driver log
        log = str(exc)
        m = _STAGE.search(log)  # moderngl names the failing stage on a line of its own
        if m and m.group(1) + "_shader" in sources:
            located = sources[m.group(1) + "_shader"].locate(log)
            failing = stages[m.group(1) + "_shader"]
        else:  # a link error: no stage; try every stage's file table
            located, failing = log, " + ".join(stages.values())
            for src in sources.values():
                located = src.locate(located)
        files = tuple(f"{f}:" for s in sources.values() for f in s.files)
        lines = [ln for ln in located.splitlines() if ln.startswith(files)] or [located.strip()]
        raise ShaderError(f"{failing}: " + "\n".join(lines[:8]), paths) from exc
