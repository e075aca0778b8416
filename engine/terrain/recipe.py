"""World recipe: one config (TOML) that names seed, size, method and biome placements.

The same recipe always gives the same world, bit for bit. Positions are in grid cells
(x = column, z = row), heights and depths in metres.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

from engine.errors import TerraError
from engine.textfile import read_text

from .materials import MATERIAL_NAMES

__all__ = [
    "METHODS",
    "MACROS",
    "MOUNTAIN_KINDS",
    "MountainSpec",
    "DesertSpec",
    "LakeSpec",
    "RiverSpec",
    "WorldRecipe",
    "RecipeKeyError",
    "RANGES",
    "MAX_STAMP_COVER",
    "MAX_RIVER_POINTS",
]

METHODS = ("gradient", "noisemap", "diamond-square")
MAX_RECIPE_BYTES = 4 << 20
MAX_SPECS = 1000  # biome entries per group: each is work for every cell it covers
# No height, depth or factor in a sensible world comes near this (metres or plain factors).
_MAX_ABS = 1e6
MACROS = ("noise", "desert", "mountain1", "mountain2", "mountain3")
MOUNTAIN_KINDS = ("ds", "map1", "map2", "map3")

MAX_STAMP_COVER = 64  # biome boxes may cover the world this many times over, in all
MAX_RIVER_POINTS = 100_000  # river stamps (about two per width along each river), in all
_NOISE_LATTICE = 1 << 21  # finest-octave lattice points in one band of rows (see validate)
_BAND_ROWS, _CHUNK_COLS = 64, 4608  # generate_world's default band and chunk

# Range (inclusive) of every number of a recipe; "group.key" for a biome entry's key.
# Spacing matches what a replay may ask for; the rest keep heights, factors and the
# arrays they size finite and well away from float32's range.
RANGES: dict[str, tuple[float, float]] = {
    "spacing": (0.01, 100.0),
    "height_scale": (0.01, 1e5),
    "sea_level": (-1e5, 1e5),
    "wavelength": (0.01, 1e6),
    "octaves": (1, 32),
    "base": (-100.0, 100.0),
    "ds_roughness": (0.01, 100.0),
    "mountains.height": (-1e5, 1e5),
    "mountains.roughness": (0.0, 10.0),
    "deserts.dune_height": (-1e4, 1e4),
    "deserts.dunes": (0.0, 1000.0),
    "deserts.level": (-1e5, 1e5),
    "lakes.depth": (-1e5, 1e5),
    "lakes.warp": (0.0, 1.0),
    "deserts.warp": (0.0, 1.0),
    "lakes.rotation": (-3600.0, 3600.0),
    "lakes.stretch": (0.01, 100.0),
    "rivers.depth": (-1e5, 1e5),
    "rivers.wiggle": (0.0, 2.0),
}


class RecipeKeyError(TerraError):
    """A recipe value is missing, unknown or out of range: names the file, line and key."""

    def __init__(self, where: str, key: str, detail: str, line: int | None = None) -> None:
        self.where, self.key, self.detail, self.line = where, key, detail, line
        at = f"{where}:{line}" if line is not None else where
        super().__init__(f"{at}: key '{key}': {detail}")


_KEY_PATH = re.compile(r"^(\w+)(?:\[(\d+)\])?(?:\.(\w+))?")
_HEADER = re.compile(r"^\s*(\[\[?)\s*([\w\"']+)\s*\]")
_ASSIGN = re.compile(r"^\s*[\"']?(\w+)[\"']?\s*=")


def _line_of(text: str, key: str) -> int | None:
    """The line of `key` ("size", "lakes[3].stretch", "smoothing.sand") in recipe TOML."""
    m = _KEY_PATH.match(key)
    if m is None:
        return None
    name, index, sub = m.group(1), m.group(2), m.group(3)
    table: tuple[str, int] | None = None  # (name, entry number) of the table we are in
    counts: dict[str, int] = {}
    top = entry = None
    for number, line in enumerate(text.splitlines(), start=1):
        h = _HEADER.match(line)
        if h:
            t = h.group(2).strip("\"'")
            counts[t] = counts.get(t, -1) + 1 if h.group(1) == "[[" else 0
            table = (t, counts[t])
            if table == (name, int(index or 0)):
                entry = number
                if sub is None:
                    return number
            continue
        a = _ASSIGN.match(line)
        if a is None:
            continue
        if table is None and a.group(1) == name and top is None:
            top = number
        elif table == (name, int(index or 0)) and a.group(1) == sub:
            return number
    return entry or top


# Field kinds for validation: f=float, i=int, b=bool, s=str, p=point (x, z), P=list of points,
# F=float or absent.
_KINDS: dict[str, str] = {
    "x": "f",
    "z": "f",
    "range": "f",
    "height": "f",
    "kind": "s",
    "roughness": "f",
    "dune_height": "f",
    "dunes": "f",
    "dune_map": "i",
    "level": "F",
    "radius": "f",
    "depth": "f",
    "rotation": "f",
    "stretch": "f",
    "shore": "b",
    "warp": "f",
    "start": "p",
    "end": "p",
    "width": "f",
    "midpoints": "P",
    "wiggle": "f",
    "seed": "i",
    "size": "i",
    "method": "s",
    "spacing": "f",
    "height_scale": "f",
    "sea_level": "f",
    "wavelength": "f",
    "octaves": "i",
    "jitter": "b",
    "base": "f",
    "macro": "s",
    "ds_roughness": "f",
}


@dataclass(slots=True)
class MountainSpec:
    """A mountain at (x, z) of half-width `range` cells: diamond-square ("ds") or map 1-3."""

    x: float
    z: float
    range: float
    height: float
    kind: str = "ds"
    roughness: float = 0.35


@dataclass(slots=True)
class DesertSpec:
    """A desert: flattened to `level` (default: the terrain at its centre), dunes, sand."""

    x: float
    z: float
    range: float
    dune_height: float = 6.0
    dunes: float = 3.0
    dune_map: int = 2
    level: float | None = None
    warp: float = 0.3  # the outline bent by noise, in radii (0: the report's round desert)


@dataclass(slots=True)
class LakeSpec:
    """A lake: a negative Gaussian `depth` metres below the terrain at its centre."""

    x: float
    z: float
    radius: float
    depth: float
    rotation: float = 0.0
    stretch: float = 1.0
    shore: bool = True
    warp: float = 0.3  # the outline bent by noise, in radii (0: the report's ellipse)


@dataclass(slots=True)
class RiverSpec:
    """A river from `start` to `end` (x, z): a chain of small lakes along a Bezier curve."""

    start: tuple[float, float]
    end: tuple[float, float]
    width: float = 4.0
    depth: float = 2.0
    wiggle: float = 0.12
    midpoints: list[tuple[float, float]] | None = None


_SPECS: dict[str, type] = {
    "mountains": MountainSpec,
    "deserts": DesertSpec,
    "lakes": LakeSpec,
    "rivers": RiverSpec,
}


def _default_smoothing() -> dict[str, int]:
    return {
        "sand": 7,
        "snow": 7,
        "grass": 3,
        "earth": 3,
        "light_rock": 3,
        "dark_rock": 0,
        "sea_bed": 3,
        "lake_bed": 3,
        "river_bed": 3,
    }


@dataclass(slots=True)
class WorldRecipe:
    """Everything that defines a world; `generate_world(recipe)` is a pure function of it."""

    seed: int
    size: int
    method: str = "gradient"
    spacing: float = 1.0
    height_scale: float = 120.0
    sea_level: float = 0.0
    wavelength: float = 400.0
    octaves: int = 8
    jitter: bool = True
    base: float = 0.12
    macro: str = "noise"
    ds_roughness: float = 1.0
    smoothing: dict[str, int] = field(default_factory=_default_smoothing)
    mountains: list[MountainSpec] = field(default_factory=list)
    deserts: list[DesertSpec] = field(default_factory=list)
    lakes: list[LakeSpec] = field(default_factory=list)
    rivers: list[RiverSpec] = field(default_factory=list)

    def validate(self, where: str = "recipe") -> None:
        """Raise TerraError naming `where` and the key for any value out of range."""

        def bad(key: str, msg: str) -> TerraError:
            return RecipeKeyError(where, key, msg)

        if self.size < 3:
            raise bad("size", f"must be >= 3, got {self.size}")
        if self.method not in METHODS:
            raise bad("method", f"unknown method {self.method!r} (known: {', '.join(METHODS)})")
        if self.macro not in MACROS:
            raise bad("macro", f"unknown macro {self.macro!r} (known: {', '.join(MACROS)})")
        self._check_ranges(bad)
        for name, size in self.smoothing.items():
            if name not in MATERIAL_NAMES.values():
                raise bad(
                    f"smoothing.{name}",
                    f"unknown material (known: {', '.join(MATERIAL_NAMES.values())})",
                )
            if size not in (0, 3, 7):
                raise bad(f"smoothing.{name}", f"filter size must be 0, 3 or 7, got {size}")
        for i, m in enumerate(self.mountains):
            if m.kind not in MOUNTAIN_KINDS:
                raise bad(
                    f"mountains[{i}].kind",
                    f"unknown kind {m.kind!r} (known: {', '.join(MOUNTAIN_KINDS)})",
                )
        for group in ("mountains", "deserts", "lakes"):
            for i, spec in enumerate(getattr(self, group)):
                key = "radius" if group == "lakes" else "range"
                if not getattr(spec, key) > 0:
                    raise bad(f"{group}[{i}].{key}", "must be > 0")
        for i, d in enumerate(self.deserts):
            if d.dune_map not in (1, 2):
                raise bad(f"deserts[{i}].dune_map", f"must be 1 or 2, got {d.dune_map}")
        lo, hi = -float(self.size), 2.0 * self.size  # biomes may reach in from off the map

        def point(key: str, p: tuple[float, float]) -> None:
            if not all(lo <= c <= hi for c in p):
                raise bad(key, f"point {list(p)} is far outside the {self.size}-cell world "
                               f"({lo:g}..{hi:g})")

        for group in ("mountains", "deserts", "lakes"):
            for i, spec in enumerate(getattr(self, group)):
                point(f"{group}[{i}]", (spec.x, spec.z))
                key = "radius" if group == "lakes" else "range"
                if getattr(spec, key) > 4 * self.size:
                    raise bad(f"{group}[{i}].{key}", f"must be at most 4 x size ({4 * self.size})")
        for i, rv in enumerate(self.rivers):
            if not 0 < rv.width <= self.size:
                raise bad(f"rivers[{i}].width", f"must be in (0, {self.size}]")
            if not 0 <= rv.wiggle <= 2:
                raise bad(f"rivers[{i}].wiggle", f"must be 0..2, got {rv.wiggle}")
            point(f"rivers[{i}].start", rv.start)
            point(f"rivers[{i}].end", rv.end)
            for j, mid in enumerate(rv.midpoints or ()):
                point(f"rivers[{i}].midpoints[{j}]", mid)
            if len(rv.midpoints or ()) > 64:
                raise bad(f"rivers[{i}].midpoints", "at most 64 points")
        self._check_cost(bad)

    def _check_ranges(self, bad: Any) -> None:
        """Every number within RANGES, and a finest noise octave of bounded lattice size."""
        for key, (lo, hi) in RANGES.items():
            group, _, name = key.rpartition(".")
            items = list(enumerate(getattr(self, group))) if group else [(None, self)]
            for i, spec in items:
                v = getattr(spec, name)
                if v is None:
                    continue
                if not (math.isfinite(v) and lo <= v <= hi):
                    raise bad(f"{group}[{i}].{name}" if group else name,
                              f"must be in {lo:g}..{hi:g}, got {v!r}")
        if self.method == "gradient":
            # the finest octave's lattice rows in one band times the columns of one chunk:
            # a tiny wavelength (or one that many octaves halve) sizes arrays past memory
            cells = self.spacing * 2.0 ** (self.octaves - 1) / self.wavelength
            points = (min(_BAND_ROWS, self.size) * cells + 2) * min(_CHUNK_COLS, self.size)
            if points > _NOISE_LATTICE:
                raise bad("wavelength", f"{self.wavelength:g} m with {self.octaves} octaves "
                                        f"at spacing {self.spacing:g} m makes the finest "
                                        f"octave {cells:.3g} lattice cells a grid step, "
                                        "too fine to compute: raise wavelength or lower "
                                        "octaves")

    def _check_cost(self, bad: Any) -> None:
        """Biome boxes cover the world at most MAX_STAMP_COVER times; rivers are at most
        MAX_RIVER_POINTS stamps in all (each biome costs work for every cell it covers)."""
        n = self.size

        def covered(x: float, z: float, half: float) -> float:
            w = max(0.0, min(x + half, n - 1.0) - max(x - half, 0.0))
            h = max(0.0, min(z + half, n - 1.0) - max(z - half, 0.0))
            return w * h

        world = float(n) * n
        cover = 0.0
        for group in ("mountains", "deserts", "lakes"):
            for i, spec in enumerate(getattr(self, group)):
                half = (spec.radius * math.hypot(1.0, spec.stretch) if group == "lakes"
                        else spec.range)
                cover += covered(spec.x, spec.z, half)
                if cover > MAX_STAMP_COVER * world:
                    raise bad(f"{group}[{i}]", f"the biomes up to here cover the world more "
                                               f"than {MAX_STAMP_COVER} times over (the sum of "
                                               "their boxes): fewer or smaller biomes")
        points = 0.0
        for i, rv in enumerate(self.rivers):
            ctrl = [rv.start, *(rv.midpoints or ()), rv.end]
            length = sum(math.dist(a, b) for a, b in zip(ctrl, ctrl[1:], strict=False))
            if rv.midpoints is None:  # random bends, up to `wiggle` x length sideways each
                length *= 1.0 + 12.0 * rv.wiggle
            count = length / max(0.5, rv.width * 0.5) + 2
            points += count
            cover += count * min(8.0 * rv.width**2, world)
            if points > MAX_RIVER_POINTS or cover > MAX_STAMP_COVER * world:
                raise bad(f"rivers[{i}]", f"the rivers up to here need about {points:.0f} "
                                          f"stamps (at most {MAX_RIVER_POINTS}) and the "
                                          f"biomes cover the world {cover / world:.1f} times "
                                          f"(at most {MAX_STAMP_COVER}): fewer, shorter or "
                                          "narrower rivers")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists and tuples as lists, unset optionals left out)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _SPECS:
                out[f.name] = [_spec_dict(s) for s in v]
            elif f.name == "smoothing":
                out[f.name] = dict(v)
            else:
                out[f.name] = v
        return out

    def to_toml(self) -> str:
        """TOML text that `from_toml` reads back to an equal recipe."""
        d = self.to_dict()
        lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if k not in _SPECS and k != "smoothing"]
        lines += ["", "[smoothing]"] + [f"{k} = {v}" for k, v in d["smoothing"].items()]
        for group in _SPECS:
            for spec in d[group]:
                lines += ["", f"[[{group}]]"] + [f"{k} = {_toml_value(v)}" for k, v in spec.items()]
        return "\n".join(lines) + "\n"

    @classmethod
    def from_toml(cls, path: str | Path) -> WorldRecipe:
        """Read a recipe file; errors name the file and the key (or line) at fault."""
        p = Path(path)
        return cls.from_text(read_text(p, "world config", MAX_RECIPE_BYTES), str(p))

    @classmethod
    def from_text(cls, text: str, where: str = "recipe") -> WorldRecipe:
        """Parse recipe TOML text; errors name `where` and the key (or line) at fault."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise TerraError(f"{where}: invalid TOML: {exc}") from None
        except RecursionError:
            raise TerraError(f"{where}: invalid TOML: nested too deeply") from None
        try:
            return cls.from_dict(data, where=where)
        except RecipeKeyError as exc:
            raise RecipeKeyError(where, exc.key, exc.detail, _line_of(text, exc.key)) from None

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "recipe") -> WorldRecipe:
        """Build and validate a recipe from a plain dict (as from TOML)."""
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise RecipeKeyError(where, key, f"unknown key (known: {', '.join(sorted(known))})")
        for key in ("seed", "size"):
            if key not in data:
                raise RecipeKeyError(where, key, "missing")
        kw: dict[str, Any] = {}
        for key, value in data.items():
            if key in _SPECS:
                if not isinstance(value, list):
                    raise RecipeKeyError(where, key, f"expected an array of tables ([[{key}]])")
                if len(value) > MAX_SPECS:
                    raise RecipeKeyError(where, key, f"{len(value)} entries, at most {MAX_SPECS}")
                kw[key] = [_spec_from(_SPECS[key], v, f"{key}[{i}]", where) for i, v in enumerate(value)]
            elif key == "smoothing":
                if not isinstance(value, dict):
                    raise RecipeKeyError(where, "smoothing", "expected a table")
                sm = _default_smoothing()
                for k, v in value.items():
                    sm[k] = _convert("i", v, f"smoothing.{k}", where)
                kw[key] = sm
            else:
                kw[key] = _convert(_KINDS[key], value, key, where)
        recipe = cls(**kw)
        recipe.validate(where)
        return recipe


def _spec_dict(spec: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(spec):
        v = getattr(spec, f.name)
        if v is None:
            continue
        if isinstance(v, tuple):
            v = list(v)
        elif isinstance(v, list):
            v = [list(p) for p in v]
        out[f.name] = v
    return out


def _spec_from(cls: type, data: Any, key: str, where: str) -> Any:
    if not isinstance(data, dict):
        raise RecipeKeyError(where, key, "expected a table")
    names = {f.name for f in fields(cls)}
    required = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING]
    kw: dict[str, Any] = {}
    for k, v in data.items():
        if k not in names:
            raise RecipeKeyError(where, f"{key}.{k}",
                                 f"unknown key (known: {', '.join(sorted(names))})")
        kw[k] = _convert(_KINDS[k], v, f"{key}.{k}", where)
    for r in required:
        if r not in kw:
            raise RecipeKeyError(where, f"{key}.{r}", "missing")
    return cls(**kw)


def _convert(kind: str, v: Any, key: str, where: str) -> Any:
    def bad(expected: str) -> TerraError:
        return RecipeKeyError(where, key, f"expected {expected}, got {v!r}")

    if kind in ("f", "F"):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise bad("a number")
        if not math.isfinite(v) or abs(v) > _MAX_ABS:
            raise bad(f"a finite number within ±{_MAX_ABS:g}")
        return float(v)
    if kind == "i":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("an integer")
        if not 0 <= v <= 2**32 - 1:
            raise bad("an integer in 0..2**32-1")
        return v
    if kind == "b":
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if kind == "s":
        if not isinstance(v, str):
            raise bad("a string")
        return v
    if kind == "p":
        if (
            not isinstance(v, list)
            or len(v) != 2
            or not all(isinstance(c, int | float) and not isinstance(c, bool) for c in v)
            or not all(math.isfinite(c) and abs(c) <= _MAX_ABS for c in v)
        ):
            raise bad(f"a point [x, z] of finite numbers within ±{_MAX_ABS:g}")
        return (float(v[0]), float(v[1]))
    if kind == "P":
        if not isinstance(v, list):
            raise bad("a list of points [[x, z], ...]")
        return [_convert("p", p, f"{key}[{i}]", where) for i, p in enumerate(v)]
    raise AssertionError(kind)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf") if v == v else "nan"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
