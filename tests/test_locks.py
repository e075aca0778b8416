"""The lock files pin every dependency pyproject.toml names, within its range, with hashes."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from engine.paths import ROOT

LOCKS = ROOT / "requirements"
# Which extras each lock installs on top of the runtime dependencies (see the Makefile).
SETS = {
    "runtime.lock": ("video",),
    "test.lock": ("video", "dev", "dist"),
    "bench.lock": ("video", "dev", "dist", "bench"),
}
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s\\;]+)")


def pins(lock: Path) -> dict[str, str]:
    """Package name (canonical) -> exact version, from a pip-compile lock file."""
    out: dict[str, str] = {}
    entry: str | None = None
    hashed: set[str] = set()
    for line in lock.read_text().splitlines():
        m = PIN.match(line)
        if m:
            entry = canonicalize_name(m.group(1))
            out[entry] = m.group(2)
        elif entry and line.strip().startswith("--hash=sha256:"):
            hashed.add(entry)
    assert set(out) == hashed, f"{lock.name}: pins without a hash: {sorted(set(out) - hashed)}"
    return out


def declared(pyproject: dict, extras: tuple[str, ...]) -> list[Requirement]:
    """The requirements of the runtime plus the given extras."""
    project = pyproject["project"]
    reqs = list(project["dependencies"])
    for extra in extras:
        reqs += project["optional-dependencies"][extra]
    return [Requirement(r) for r in reqs]


def unpinned(pyproject: dict, lock: Path, extras: tuple[str, ...]) -> list[str]:
    """What pyproject.toml asks for that `lock` leaves out or pins outside the range."""
    pinned = pins(lock)
    problems = []
    for req in declared(pyproject, extras):
        version = pinned.get(canonicalize_name(req.name))
        if version is None:
            problems.append(f"{req} is not pinned in {lock.name}")
        elif not req.specifier.contains(version, prereleases=True):
            problems.append(f"{req} but {lock.name} pins {version}")
    return problems


@pytest.mark.parametrize("lock", list(SETS))
def test_every_declared_dependency_is_pinned_within_its_range(lock):
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert unpinned(pyproject, LOCKS / lock, SETS[lock]) == [], "run `make lock`"


def test_a_dependency_the_lock_does_not_pin_is_found(tmp_path):
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    pyproject["project"]["dependencies"].append("left-pad>=1")
    pyproject["project"]["dependencies"][0] = "esper>=99"
    problems = unpinned(pyproject, LOCKS / "runtime.lock", SETS["runtime.lock"])
    assert "left-pad>=1 is not pinned in runtime.lock" in problems
    assert any(p.startswith("esper>=99 but runtime.lock pins ") for p in problems)


def test_the_locks_agree_and_nest():
    """Each larger set is resolved within the smaller one's pins, so switching from
    `make demo` to `make test` never changes a version the demo ran with."""
    runtime, test, bench = (pins(LOCKS / name) for name in SETS)
    assert {k: test[k] for k in runtime} == runtime
    assert {k: bench[k] for k in test} == test


def test_the_installer_and_build_backend_are_pinned():
    """The Makefile installs the package without build isolation, so setuptools comes from
    the lock too, and pip upgrades itself to the locked version."""
    for name in SETS:
        assert {"pip", "setuptools"} <= set(pins(LOCKS / name)), name
    makefile = (ROOT / "Makefile").read_text()
    assert "--require-hashes" in makefile and "--no-build-isolation" in makefile
