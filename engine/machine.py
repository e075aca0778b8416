"""What a run computed on: the engine version, the SPH's OpenCL device, numpy's CPU kernels.

A replay's header keeps a `Machine` so that a replay verified elsewhere can say where the
two runs differ ("recorded on X, verified on Y") next to the first diverging tick. Each
field is one short line of text; None is unknown (a replay older than these fields).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields
from importlib.metadata import PackageNotFoundError, version
from typing import Any

import numpy as np

from engine.gpu.cl import ClDevice

__all__ = ["Machine", "engine_version", "opencl_summary", "numpy_features", "this_machine",
           "machine_difference", "NO_OPENCL"]

NO_OPENCL = "none"  # the run had no OpenCL device (no SPH water)
_LABELS = {"engine": "terra", "opencl": "OpenCL device", "numpy": "numpy"}


@dataclass(frozen=True, slots=True)
class Machine:
    """Engine version, OpenCL device and numpy CPU features of one run (None: unknown)."""

    engine: str | None = None
    opencl: str | None = None
    numpy: str | None = None

    def items(self) -> list[tuple[str, str | None]]:
        """(field, value) pairs in header order."""
        return [(f.name, getattr(self, f.name)) for f in fields(self)]

    def differences(self, other: Machine) -> list[str]:
        """The fields whose values differ from `other`'s (unknown differs from anything)."""
        return [name for name, value in self.items()
                if value is None or value != getattr(other, name)]

    def describe(self, names: list[str], other: Machine | None = None) -> str:
        """The fields `names` as text, e.g. 'terra 0.1.0 and numpy 2.4.6 X86_V2 X86_V3'; of an
        OpenCL device that `other` knows too, only the parts that differ from its."""
        def value(name: str) -> str:
            mine, theirs = getattr(self, name), getattr(other, name, None)
            if mine is None:
                return "unknown"
            if name == "opencl" and theirs is not None:
                a, b = mine.split(", "), theirs.split(", ")
                if len(a) == len(b):
                    return ", ".join(x for x, y in zip(a, b, strict=True) if x != y) or mine
            return str(mine)

        return " and ".join(f"{_LABELS[n]} {value(n)}" for n in names)


def engine_version() -> str:
    """The installed terra's version ('unknown' in a source tree that was not installed)."""
    try:
        return version("terra")
    except PackageNotFoundError:
        return "unknown"


def opencl_summary(device: Any) -> str:
    """One line naming an OpenCL device: name, vendor, version, driver and platform."""
    def text(value: Any) -> str:
        return " ".join(str(value).split())  # one line, single spaces

    platform = device.platform
    return (f"{text(device.name)}, {text(device.vendor)}, {text(device.version)}, "
            f"driver {text(device.driver_version)}, platform {text(platform.name)} "
            f"{text(platform.version)}")


def numpy_features() -> str:
    """numpy's version and the CPU features its kernels use here (baseline and dispatched
    ones this CPU has), with NPY_DISABLE_CPU_FEATURES when it is set."""
    try:
        from numpy._core import _multiarray_umath as umath  # type: ignore[attr-defined]
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath  # type: ignore[no-redef, unused-ignore]
    have = umath.__cpu_features__
    used = [f for f in (*umath.__cpu_baseline__, *umath.__cpu_dispatch__) if have.get(f)]
    text = " ".join([np.__version__, *used])
    disabled = " ".join(os.environ.get("NPY_DISABLE_CPU_FEATURES", "").replace(",", " ").split())
    return f"{text} NPY_DISABLE_CPU_FEATURES={disabled}" if disabled else text


def this_machine(app: Any = None) -> Machine:
    """This process's Machine; the OpenCL device is the one `app` runs its SPH on."""
    dev = app.resources.get(ClDevice) if app is not None else None
    return Machine(engine=engine_version(),
                   opencl=NO_OPENCL if dev is None else opencl_summary(dev.device),
                   numpy=numpy_features())


def machine_difference(recorded: Machine, verifying: Machine) -> str:
    """'recorded on X, verified on Y' over the fields that differ; '' when none does."""
    names = recorded.differences(verifying)
    if not names:
        return ""
    return (f"recorded on {recorded.describe(names, verifying)}, "
            f"verified on {verifying.describe(names, recorded)}")
