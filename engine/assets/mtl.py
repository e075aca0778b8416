"""Wavefront MTL reader: colours, factors and texture maps with their options."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from engine.textfile import InputFileError, read_bytes

from .images import ImageRefused, probe_image, resolve_asset_path
from .model import Material, ObjError, TextureMap
from .text import Warnings, check_text, excerpt, keyword_of, logical_lines

__all__ = ["read_mtl", "parse_map_args", "MAP_KEYS", "MAX_MTL_BYTES"]

MAX_MTL_BYTES = 64 << 20

# statement -> key in Material.maps
MAP_KEYS = {
    "map_ka": "Ka", "map_kd": "Kd", "map_ks": "Ks", "map_ke": "Ke", "map_ns": "Ns",
    "map_d": "d", "map_bump": "bump", "bump": "bump", "map_norm": "norm", "norm": "norm",
    "disp": "disp", "decal": "decal", "refl": "refl",
}
# option -> (min, max) number of arguments
_OPTIONS = {
    "blendu": (1, 1), "blendv": (1, 1), "bm": (1, 1), "boost": (1, 1), "cc": (1, 1),
    "clamp": (1, 1), "imfchan": (1, 1), "mm": (2, 2), "o": (1, 3), "s": (1, 3), "t": (1, 3),
    "texres": (1, 1), "type": (1, 1),
}
_WORD_OPTIONS = {"blendu", "blendv", "clamp", "cc", "imfchan", "type"}
_COLOURS = {"ka": "ka", "kd": "kd", "ks": "ks", "ke": "ke"}
_SCALARS = {"ns": "ns", "ni": "ni"}
_IGNORED = {"tf", "sharpness", "pr", "pm", "ps", "pc", "pcr", "aniso", "anisor", "map_pr",
            "map_pm", "map_ps"}


def _number(token: str, where: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise ObjError(f"{where}: malformed number '{token[:40]}'") from None
    if not math.isfinite(value):
        raise ObjError(f"{where}: number '{token[:40]}' is not finite")
    return value


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def parse_map_args(tokens: list[str], where: str) -> tuple[dict[str, tuple[Any, ...]], str]:
    """Split the arguments of a `map_*` statement into (options, file name)."""
    options: dict[str, tuple[Any, ...]] = {}
    i = 0
    while i < len(tokens) and tokens[i].startswith("-") and tokens[i][1:].lower() in _OPTIONS:
        name = tokens[i][1:].lower()
        lo, hi = _OPTIONS[name]
        i += 1
        values: list[Any] = []
        while len(values) < hi and i < len(tokens) - 1:  # the last token is the file
            tok = tokens[i]
            if name in _WORD_OPTIONS:
                values.append(tok)
            elif _is_number(tok):
                values.append(_number(tok, where))
            else:
                break
            i += 1
        if len(values) < lo:
            raise ObjError(f"{where}: option -{name} needs {lo} value(s)")
        options[name] = tuple(values)
    name = " ".join(tokens[i:])
    if not name:
        raise ObjError(f"{where}: texture statement without a file name")
    return options, name


def read_mtl(path: Path, root: Path, warnings: Warnings, max_texture: int) -> dict[str, Material]:
    """Read all materials of one MTL file; texture problems become warnings."""
    label = path.name
    materials: dict[str, Material] = {}
    current: Material | None = None
    try:
        data = read_bytes(path, "MTL file", MAX_MTL_BYTES)
    except InputFileError as exc:
        raise ObjError(str(exc)) from None
    check_text(data, label, "MTL")
    for line, text in logical_lines(data):
        where = f"{label}:{line}"
        keyword, _, rest = text.partition(" ")
        kw = keyword.lower()
        args = rest.split()
        if kw == "newmtl":
            current = Material(name=rest.strip(), source=label)
            materials[current.name] = current
            continue
        shown = keyword_of(keyword)
        if shown is None:  # not MTL at all: never echo it
            warnings.add(where, "a line that is not MTL syntax skipped", kind="not MTL syntax")
            continue
        if current is None:
            warnings.add(where, f"{shown} before any newmtl; skipped")
            continue
        if kw in _COLOURS:
            if args and args[0].lower() in ("spectral", "xyz"):
                warnings.add(where, f"{keyword} {args[0]} not supported; skipped")
                continue
            if not args:
                raise ObjError(f"{where}: {keyword} needs 1 or 3 numbers")
            vals = [_number(a, where) for a in args[:3]]
            rgb = vals * 3 if len(vals) == 1 else (vals + [vals[-1]] * 2)[:3]
            setattr(current, _COLOURS[kw], (float(rgb[0]), float(rgb[1]), float(rgb[2])))
        elif kw in _SCALARS or kw in ("d", "tr", "illum"):
            words = [a for a in args if a != "-halo"]
            if not words:
                raise ObjError(f"{where}: {keyword} needs a number")
            value = _number(words[0], where)
            if kw == "d":
                current.d = value
            elif kw == "tr":
                current.d = 1.0 - value
            elif kw == "illum":
                if value != int(value) or not 0 <= value <= 10:
                    raise ObjError(f"{where}: illum must be an integer 0..10, got {words[0][:40]}")
                current.illum = int(value)
            else:
                setattr(current, _SCALARS[kw], value)
        elif kw in MAP_KEYS:
            options, name = parse_map_args(args, where)
            resolved = resolve_asset_path(name, path.parent, root, where)
            found: Path | None = resolved
            if not resolved.is_file():
                warnings.add(where, f"texture '{excerpt(name, 60)}' not found; map ignored")
                found = None
            else:
                try:
                    probe_image(resolved, max_texture)
                except ImageRefused as exc:
                    raise ObjError(f"{where}: {exc}") from None
            current.maps[MAP_KEYS[kw]] = TextureMap(file=name, path=found, options=options)
        elif kw in _IGNORED:
            warnings.add(where, f"{shown} not supported; skipped", kind=f"mtl {kw}")
        else:
            warnings.add(where, f"unknown statement {shown} skipped", kind=f"mtl {kw}")
    return materials
