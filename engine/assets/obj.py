"""Wavefront OBJ importer: `load_obj(path)` -> `Model` with one drawable part per material.

The bytes go through a vectorized reader first (`obj_fast`); any line it does not
understand sends the whole file to the line-by-line reader (`obj_slow`), which
also names `file:line` on errors. Both produce the same arrays, so the output
does not depend on which one ran.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from engine.textfile import InputFileError, read_bytes

from .images import MAX_TEXTURE_SIZE, PathRefused, resolve_asset_path
from .model import Material, Model, ObjError, default_material
from .mtl import read_mtl
from .obj_build import build_parts, collect_triangles
from .obj_fast import parse_fast
from .obj_ir import ObjIR
from .obj_slow import parse_slow
from .text import Warnings, check_text, excerpt, keyword_of, split_filenames

__all__ = ["load_obj", "parse_obj", "ObjError"]

# Statements of the OBJ spec this importer reads past (free-form geometry, display attributes).
_UNSUPPORTED = {"l", "p", "vp", "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm",
                "trim", "hole", "scrv", "sp", "end", "con", "mg", "bevel", "c_interp",
                "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech", "maplib",
                "usemap", "call", "csh"}


MAX_OBJ_BYTES = 1 << 30
_MAX_SMOOTH = 2**31 - 1


def _finite(ir: ObjIR) -> bool:
    return bool(np.isfinite(ir.pos).all() and np.isfinite(ir.uv).all()
                and np.isfinite(ir.nrm).all())


def _events(values: list[tuple[int, object]]) -> tuple[np.ndarray, list[object]]:
    return np.array([v[0] for v in values], dtype=np.int64), [v[1] for v in values]


def _state(event_lines: np.ndarray, face_lines: np.ndarray) -> np.ndarray:
    """Index of the last event at or before each face line (-1 when none)."""
    return np.searchsorted(event_lines, face_lines, side="right") - 1


def parse_obj(data: bytes, label: str, base: Path, root: Path,
              max_texture: int = MAX_TEXTURE_SIZE,
              progress: Callable[[int, int], None] | None = None) -> Model:
    """Import OBJ `data`; `label` names the file in messages, `base` resolves `mtllib` names.

    `progress(faces done, faces in all)` is called as faces are triangulated."""
    check_text(data, label, "OBJ")
    warnings = Warnings()
    ir: ObjIR | None = parse_fast(data)
    if ir is None or not _finite(ir):
        ir = parse_slow(data, label)  # names the file:line of what the fast reader refused
    materials: dict[str, Material] = {}
    uses: list[tuple[int, object]] = []
    groups: list[tuple[int, object]] = []
    smooth: list[tuple[int, object]] = []

    def exists(name: str) -> bool:
        p = base / name.replace("\\", "/")
        return p.is_file()

    for line, kw, rest in ir.directives:
        where = f"{label}:{line}"
        if kw == "usemtl":
            uses.append((line, rest.strip() or "default"))
        elif kw in ("o", "g"):
            groups.append((line, rest.strip() or "default"))
        elif kw == "s":
            word = rest.strip().lower()
            if word in ("off", "0", ""):
                smooth.append((line, 0))
            else:
                try:
                    group = int(word)
                except ValueError:
                    raise ObjError(f"{where}: malformed smoothing group '{rest.strip()}'") from None
                if not 0 <= group <= _MAX_SMOOTH:
                    raise ObjError(f"{where}: smoothing group {word[:20]} out of range "
                                   f"(0..{_MAX_SMOOTH})")
                smooth.append((line, group))
        elif kw == "mtllib":
            for name in split_filenames(rest, exists):
                path = resolve_asset_path(name, base, root, where)
                if not path.is_file():
                    warnings.add(where, f"material library '{excerpt(name, 60)}' not found; "
                                        "default materials used")
                    continue
                for mname, mat in read_mtl(path, root, warnings, max_texture).items():
                    materials.setdefault(mname, mat)
        elif kw in _UNSUPPORTED:
            warnings.add(where, f"'{kw}' statement not supported; skipped", kind=kw)
        elif (shown := keyword_of(kw)) is None:  # not OBJ at all: never echo it
            warnings.add(where, "a line that is not OBJ syntax skipped", kind="not OBJ syntax")
        else:
            warnings.add(where, f"unknown statement {shown} skipped", kind=kw)

    tri = collect_triangles(ir, label, warnings, progress)
    use_lines, use_names = _events(uses)
    grp_lines, grp_names = _events(groups)
    sm_lines, sm_vals = _events(smooth)
    use_idx = _state(use_lines, tri.line)
    name_of_use = ["default"] + [str(n) for n in use_names]
    first_use: dict[str, int] = {}  # name -> first index in name_of_use (dicts keep this linear)
    for i, n in enumerate(name_of_use):
        first_use.setdefault(n, i)
    part_names = sorted(set(name_of_use[i + 1] for i in np.unique(use_idx)),
                        key=lambda n: first_use[n])
    part_index = {n: i for i, n in enumerate(part_names)}
    part_of_use = np.array([part_index.get(n, -1) for n in name_of_use])
    material_of = part_of_use[use_idx + 1]
    sm = np.array([0, *sm_vals], dtype=np.int64)[_state(sm_lines, tri.line) + 1]
    grp_idx = _state(grp_lines, tri.line)

    first_named: dict[object, int] = {}
    for i, used in enumerate(use_names):
        first_named.setdefault(used, i)
    part_mats: list[Material] = []
    names: list[str] = []
    for m, mname in enumerate(part_names):
        defined = materials.get(mname)
        if defined is None:
            if mname != "default" or uses:
                k = first_named.get(mname)
                line = int(use_lines[k]) if k is not None else 0
                warnings.add(f"{label}:{line}", f"material '{excerpt(mname)}' not defined; "
                                                 "default used")
            defined = default_material(mname)
            materials.setdefault(mname, defined)
        part_mats.append(defined)
        first = int(np.argmax(material_of == m))
        g = int(grp_idx[first])
        names.append(str(grp_names[g]) if g >= 0 else mname)
    parts = build_parts(ir, tri, material_of, sm, part_mats, names)
    return Model(source=label, parts=parts, materials=materials,
                 warnings=warnings.finish(label))


def load_obj(path: str | Path, root: str | Path | None = None,
             max_texture: int = MAX_TEXTURE_SIZE,
             progress: Callable[[int, int], None] | None = None) -> Model:
    """Import the OBJ file `path`; files it names must stay under `root` (default: its folder).

    Raises `ObjError` (file:line) for malformed content, `PathRefused` for a
    reference outside the root; missing MTL files or textures are warnings.
    """
    path = Path(path)
    root_path = Path(root) if root is not None else path.parent
    if root is not None and root_path.resolve() not in path.resolve().parents:
        raise PathRefused(f"{path}: the model is not under its asset root {root_path}/; "
                          "files it names must stay under the root, so it must be inside it")
    try:
        data = read_bytes(path, "OBJ file", MAX_OBJ_BYTES)
    except InputFileError as exc:
        raise ObjError(str(exc)) from None
    return parse_obj(data, path.name, path.parent, root_path, max_texture, progress)
