"""OpenCL context: a GPU device when there is one, else PoCL's CPU device.

`create_cl_context()` is the one place the engine picks an OpenCL device. It
prefers GPUs, then any other device, and raises `DeviceUnavailable` with the
fix in one sentence when pyopencl or every platform is missing.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from engine.errors import DeviceUnavailable, TerraError

__all__ = ["ClDevice", "create_cl_context", "build_program", "set_scalar"]

_FIX = "install pyopencl and pocl-binary-distribution (pip install pyopencl pocl-binary-distribution)"


@dataclass(slots=True)
class ClDevice:
    """An OpenCL context with one device and an in-order queue."""

    context: Any
    queue: Any
    device: Any

    @property
    def name(self) -> str:
        """Human-readable device name, e.g. 'pthread-Intel(R) Xeon(R)' for PoCL."""
        return str(self.device.name).strip()

    @property
    def is_gpu(self) -> bool:
        """True when the device is a GPU."""
        import pyopencl as cl  # optional at run time (see create_cl_context); 0.3 s to import

        return bool(self.device.type & cl.device_type.GPU)


def create_cl_context(prefer: str = "gpu") -> ClDevice:
    """Make an OpenCL context on the best device: GPU first unless `prefer='cpu'`.

    The environment variable TERRA_CL_DEVICE=cpu|gpu overrides `prefer`.
    Raises DeviceUnavailable when no OpenCL device can be found.
    """
    try:  # pyopencl is imported here, not at start-up: without it the engine runs with no water
        import pyopencl as cl
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise DeviceUnavailable(f"OpenCL is not available: {_FIX}.") from exc
    prefer = os.environ.get("TERRA_CL_DEVICE", prefer).lower()
    try:
        platforms = cl.get_platforms()
    except cl.Error as exc:
        raise DeviceUnavailable(f"no OpenCL platform found: {_FIX}.") from exc
    devices = [d for p in platforms for d in p.get_devices()]
    if not devices:
        raise DeviceUnavailable(f"no OpenCL device found: {_FIX}.")

    def rank(dev: Any) -> int:
        is_gpu = bool(dev.type & cl.device_type.GPU)
        return 0 if is_gpu == (prefer == "gpu") else 1

    device = sorted(devices, key=rank)[0]
    context = cl.Context([device])
    queue = cl.CommandQueue(context)
    return ClDevice(context=context, queue=queue, device=device)


def build_program(dev: ClDevice, source: str, defines: dict[str, object] | None = None) -> Any:
    """Compile OpenCL C `source` with `defines` injected as -D options.

    A build failure raises `TerraError` carrying the compiler log, so kernel
    typos name their line.
    """
    import pyopencl as cl  # optional at run time (see create_cl_context)

    options = [f"-D{k}={v}" for k, v in (defines or {}).items()]
    program = cl.Program(dev.context, source)
    try:
        return program.build(options=options)
    except cl.RuntimeError as exc:
        raise TerraError(f"OpenCL build failed:\n{exc}") from exc


def set_scalar(kernel: Any, index: int, value: Any) -> None:
    """Set scalar argument `index` of `kernel` to `value`, a NumPy scalar (np.float32, np.int32).

    pyopencl's generic ``Kernel.set_arg`` inspects the value's type on every call: about
    10 us here, and the next enqueue is slower after it, where a DFSPH substep sets
    about 28 scalars. Handing the scalar's bytes over directly costs 0.2 us; without that entry
    point (another pyopencl) it falls back to ``set_arg``.
    """
    fast = getattr(kernel, "_set_arg_buf", None)
    if fast is None:
        kernel.set_arg(index, value)
    else:
        fast(index, value)
