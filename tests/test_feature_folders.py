"""A feature lives together: each folder under shaders/ (but common/) belongs to the feature
module or package of the same name under systems/, and only that feature loads from it.

A feature module is `systems/NAME.py`, `systems/NAME_*.py` (the clipmap's three modules) or
the package `systems/NAME/`. Shared GLSL (`common/`) and `#include`s of another feature's
library code (lighting includes the shadow and atmosphere functions) are not loads.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"
SYSTEMS = ROOT / "systems"
LOAD = re.compile(r"[\"']([a-z_]+)/[\w.]+\.(?:frag|vert|glsl|geom)[\"']")
# The water surfaces (open sea, lakes and rivers, the SPH fluid) share one material shader.
SHARED = {"water": {"water", "sea", "still_water"}}


def feature_of(path: Path) -> str | None:
    """The feature a source file belongs to (None: engine code, not a feature)."""
    rel = path.relative_to(ROOT)
    if rel.parts[0] != "systems" or rel.name == "__init__.py" and len(rel.parts) == 2:
        return None
    return rel.parts[1] if len(rel.parts) > 2 else rel.stem


def owns(feature: str | None, folder: str) -> bool:
    """Whether `feature` may load shaders from `folder`."""
    if folder == "common":
        return True
    if feature is None:
        return False
    return (feature == folder or feature.startswith(folder + "_")
            or feature in SHARED.get(folder, ()))


def loads() -> list[tuple[Path, int, str]]:
    """(file, line, folder) of every shader path literal in engine/ and systems/."""
    found = []
    for top in ("engine", "systems"):
        for path in sorted((ROOT / top).rglob("*.py")):
            for number, line in enumerate(path.read_text().splitlines(), start=1):
                found += [(path, number, m.group(1)) for m in LOAD.finditer(line)]
    return found


def test_every_shader_folder_has_its_feature_module():
    modules = {p.stem for p in SYSTEMS.glob("*.py")} | {p.name for p in SYSTEMS.iterdir()
                                                        if (p / "__init__.py").exists()}
    orphans = [d.name for d in SHADERS.iterdir() if d.is_dir() and d.name != "common"
               and not any(owns(m, d.name) for m in modules)]
    assert not orphans, f"shader folders without a feature module in systems/: {orphans}"


def test_features_load_only_their_own_shaders():
    assert len(loads()) > 30  # the scan sees the built-in features' loads
    wrong = [f"{p.relative_to(ROOT)}:{n} loads from shaders/{folder}/"
             for p, n, folder in loads() if not owns(feature_of(p), folder)]
    assert not wrong, "a feature's shaders loaded from outside it:\n" + "\n".join(wrong)


def test_the_scan_catches_a_foreign_load():
    assert not owns("bloom", "god_rays") and not owns(None, "vegetation")
    assert owns("clipmap_draw", "clipmap") and owns("sea", "water") and owns("ssao", "common")
