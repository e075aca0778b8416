"""OpenCL context: a GPU device when there is one, else PoCL's CPU device.

`create_cl_context()` is the one place the engine picks an OpenCL device. It
prefers GPUs, then any other device, takes only a device that compiles a probe kernel
(an OpenCL driver can list a device it cannot build for: PoCL 3.0's LLVM 14 refuses
CPUs newer than it knows, such as AMD's Zen 5), and raises `DeviceUnavailable` with the
fix in one sentence when pyopencl, every platform or every working device is missing.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any

from engine.errors import DeviceUnavailable, TerraError

__all__ = ["ClDevice", "create_cl_context", "build_program", "set_scalar", "Launcher", "probe_build",
           "STRICT_PRAGMA", "UNSAFE_MATH_OPTIONS"]

# Every program is built without contracting a * b + c into one fused operation and without
# the options that let the compiler reorder or approximate float arithmetic: whether a
# device fuses, and how, is the device's choice, and the replay hashes compare exact bits.
STRICT_PRAGMA = "#pragma OPENCL FP_CONTRACT OFF"
UNSAFE_MATH_OPTIONS = ("-cl-fast-relaxed-math", "-cl-unsafe-math-optimizations", "-cl-mad-enable",
                       "-cl-finite-math-only", "-cl-no-signed-zeros", "-cl-denorms-are-zero")

_FIX = "install pyopencl and pocl-binary-distribution (pip install pyopencl pocl-binary-distribution)"
# the driver that knows newer CPUs than the PoCL bundled with pyopencl's wheel
_FIX_BUILD = ("install the system's PoCL, which is built for it (apt-get install "
              "pocl-opencl-icd), or another OpenCL driver")
_PROBE = "kernel void probe(global float *a) { a[get_global_id(0)] *= 2.0f; }"
_probed: dict[object, str | None] = {}  # device -> why it cannot compile (None: it can)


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

    refused = []
    for device in sorted(devices, key=rank):
        context = cl.Context([device])
        why = probe_build(context, device)
        if why is None:
            return ClDevice(context=context, queue=cl.CommandQueue(context), device=device)
        refused.append(f"{str(device.name).strip()} ({why})")
    refused = list(dict.fromkeys(refused))  # an ICD listed twice lists its device twice
    raise DeviceUnavailable(f"no OpenCL device can compile kernels: {'; '.join(refused)}; "
                            f"{_FIX_BUILD}.")


def probe_build(context: Any, device: Any) -> str | None:
    """None when `device` compiles a trivial kernel, else the compiler's last words; asked
    once per device and process (PoCL's kernel cache makes the probe about a millisecond)."""
    import pyopencl as cl

    # the driver's handle: two PoCLs can name their platform and device alike
    key = getattr(device, "int_ptr", None) or (str(device.platform.name), str(device.name))
    if key not in _probed:
        try:
            cl.Program(context, _PROBE).build(devices=[device])
            _probed[key] = None
        except cl.Error as exc:
            log = [ln.strip() for ln in str(exc).splitlines() if "error" in ln.lower()]
            _probed[key] = (log[-1] if log else str(exc).strip().splitlines()[-1])[:200]
    return _probed[key]


_KERNEL = re.compile(r"\b(__)?kernel\s+void\b")


def build_program(dev: ClDevice, source: str, defines: dict[str, object] | None = None,
                  options: list[str] | tuple[str, ...] = ()) -> Any:
    """Compile OpenCL C `source` with `defines` injected as -D options.

    The source gets `STRICT_PRAGMA` in front of it, division and sqrt are correctly rounded
    where the device can do that, and an option of `UNSAFE_MATH_OPTIONS` is refused, so
    a kernel computes the same bits on every device that builds it. A build failure raises
    `TerraError` carrying the compiler log, so kernel typos name their line.
    """
    import pyopencl as cl  # optional at run time (see create_cl_context)

    unsafe = [o for o in options if o in UNSAFE_MATH_OPTIONS]
    if unsafe:
        raise TerraError(f"OpenCL build option {unsafe[0]} would make results depend on the "
                         "device; it is not allowed")
    flags = [f"-D{k}={v}" for k, v in (defines or {}).items()] + list(options)
    exact = cl.device_fp_config.CORRECTLY_ROUNDED_DIVIDE_SQRT
    if int(getattr(dev.device, "single_fp_config", 0)) & exact:
        flags.append("-cl-fp32-correctly-rounded-divide-sqrt")
    # the #line keeps the compiler's line numbers those of `source`
    program = cl.Program(dev.context, f"{STRICT_PRAGMA}\n#line 1\n{source}")
    try:
        built = program.build(options=flags)
    except cl.RuntimeError as exc:
        raise TerraError(f"OpenCL build failed:\n{exc}") from exc
    if not built.all_kernels() and _KERNEL.search(source):
        # Seen with PoCL after a compiler crash: a cached binary with no kernels in it.
        raise TerraError(
            f"OpenCL build on {dev.device.name.strip()} returned a program without kernels; "
            "the OpenCL driver's kernel cache may hold a broken entry (for PoCL: delete "
            "~/.cache/pocl/kcache, or run with POCL_KERNEL_CACHE=0)")
    return built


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


# the work-group size asked for: a few warps or wavefronts on a GPU; PoCL's CPU device runs
# a work-group as one loop, where the size made no measurable difference
WORK_GROUP_TARGET = 64


class Launcher:
    """Enqueues 1-D kernels over n items with a work-group size from the device.

    The local size is the kernel's preferred work-group size multiple on this device
    (CL_KERNEL_PREFERRED_WORK_GROUP_SIZE_MULTIPLE: 32 on NVIDIA, 64 on AMD, whatever PoCL
    reports) times the whole number that comes closest to WORK_GROUP_TARGET, never above the
    kernel's own limit; the global size is n rounded up to a multiple of it. Every kernel it
    runs must return for ids at or past its item count. Sizes are found once per kernel.
    """

    def __init__(self, dev: ClDevice) -> None:
        self.dev = dev
        self._local: dict[int, int] = {}

    def local_size(self, kernel: Any) -> int:
        """The work-group size this launcher uses for `kernel`."""
        key = id(kernel)
        size = self._local.get(key)
        if size is None:
            import pyopencl as cl

            info = cl.kernel_work_group_info
            device = self.dev.queue.device  # the queue's: the device the kernels run on
            multiple = max(1, int(kernel.get_work_group_info(
                info.PREFERRED_WORK_GROUP_SIZE_MULTIPLE, device)))
            limit = max(1, min(int(kernel.get_work_group_info(info.WORK_GROUP_SIZE, device)),
                               int(device.max_work_item_sizes[0])))
            size = multiple * max(1, round(WORK_GROUP_TARGET / multiple))
            if size > limit:  # the largest whole multiple within the limit, else the limit
                size = (limit // multiple) * multiple or limit
            self._local[key] = size
        return size

    def run(self, kernel: Any, n: int) -> None:
        """Enqueue `kernel` over max(n, 1) items on the device's queue."""
        import pyopencl as cl

        local = self.local_size(kernel)
        total = -(-max(1, n) // local) * local
        cl.enqueue_nd_range_kernel(self.dev.queue, kernel, (total,), (local,))
