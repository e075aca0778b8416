"""GPU contexts: OpenCL device choice and clear messages when GL is missing."""

import numpy as np
import pytest

from engine.errors import DeviceUnavailable


@pytest.mark.opencl
def test_opencl_context_runs_a_kernel(cl_device):
    import pyopencl as cl

    from engine.gpu.cl import build_program

    prog = build_program(cl_device, "__kernel void twice(__global float *x) "
                                    "{ x[get_global_id(0)] *= SCALE; }", {"SCALE": "2.0f"})
    data = np.arange(16, dtype=np.float32)
    buf = cl.Buffer(cl_device.context, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR,
                    hostbuf=data)
    prog.twice(cl_device.queue, data.shape, None, buf)
    out = np.empty_like(data)
    cl.enqueue_copy(cl_device.queue, out, buf)
    assert np.array_equal(out, data * 2) and cl_device.name


def test_opencl_build_error_carries_the_log(cl_device):
    from engine.errors import TerraError
    from engine.gpu.cl import build_program

    with pytest.raises(TerraError, match="OpenCL build failed"):
        build_program(cl_device, "__kernel void k() { undefined_call(); }")


def test_a_program_built_without_its_kernels_names_the_driver_cache(cl_device, monkeypatch):
    """A broken cached binary (PoCL after a compiler crash) builds 'successfully' with no
    kernels; that used to surface later as KeyError: 'grid_reset'."""
    import pyopencl as cl

    from engine.errors import TerraError
    from engine.gpu.cl import build_program

    class Empty:
        def build(self, options):
            return self

        def all_kernels(self):
            return []

    monkeypatch.setattr(cl, "Program", lambda ctx, src: Empty())
    with pytest.raises(TerraError, match="kernel cache"):
        build_program(cl_device, "__kernel void k(__global int* x) { x[0] = 1; }")
    assert build_program(cl_device, "// no kernels here") is not None


def test_missing_egl_is_one_sentence_with_the_fix(monkeypatch):
    import moderngl

    from engine.gpu.context import create_headless_context

    def fail(**kwargs):
        raise Exception("libEGL.so: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(DeviceUnavailable, match=r"apt-get install libegl1"):
        create_headless_context()


def test_no_opencl_platform_is_a_clear_error(monkeypatch):
    import pyopencl as cl

    from engine.gpu.cl import create_cl_context

    monkeypatch.setattr(cl, "get_platforms", lambda: [])
    with pytest.raises(DeviceUnavailable, match="pocl-binary-distribution"):
        create_cl_context()


@pytest.mark.opencl
@pytest.mark.parametrize("grid,solver", [("sorted", "wcsph"), ("atomic", "wcsph"),
                                         ("sorted", "dfsph")])
def test_every_program_is_built_without_contraction_or_fast_math(cl_device, monkeypatch, grid,
                                                                 solver):
    """The SPH solver's program (every grid and solver) starts with FP_CONTRACT OFF and is
    built without an option that lets the device reorder or approximate float arithmetic."""
    import pyopencl as cl

    from engine.gpu.cl import STRICT_PRAGMA, UNSAFE_MATH_OPTIONS
    from engine.sph.params import SphParams
    from engine.sph.scenes import lattice
    from engine.sph.setup import Box
    from engine.sph.solver import SphSolver

    built = []

    class Recorded(cl.Program):
        def __init__(self, context, source):
            self.recorded_source = source
            super().__init__(context, source)

        def build(self, options=None, devices=None, cache_dir=None):
            built.append((self.recorded_source, list(options or [])))
            return super().build(options=options, devices=devices, cache_dir=cache_dir)

    monkeypatch.setattr(cl, "Program", Recorded)
    box = Box((-0.05, 0.0, -0.05), (0.05, 0.1, 0.05))
    SphSolver(cl_device, SphParams(dx=0.01, solver=solver),
              lattice((-0.02, 0.01, -0.02), (4, 4, 4), 0.01), box, walls=box, grid=grid).step()
    assert len(built) == 1
    source, options = built[0]
    assert source.startswith(STRICT_PRAGMA + "\n")
    assert "FP_CONTRACT ON" not in source and "FP_CONTRACT FAST" not in source
    assert not set(options) & set(UNSAFE_MATH_OPTIONS)
    assert "-cl-fast-relaxed-math" in UNSAFE_MATH_OPTIONS


def test_no_program_is_built_outside_build_program():
    """Every OpenCL program goes through engine.gpu.cl.build_program (so gets its pragma)."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    opencl_program = re.compile(r"\b(cl|pyopencl)\.Program\(")
    found = [str(p.relative_to(root)) for d in ("engine", "game", "systems", "bench")
             for p in (root / d).rglob("*.py")
             if opencl_program.search(p.read_text(encoding="utf-8"))
             and p.relative_to(root).as_posix() != "engine/gpu/cl.py"]
    assert found == []


@pytest.mark.opencl
def test_unsafe_math_options_are_refused_and_build_errors_keep_their_lines(cl_device):
    from engine.errors import TerraError
    from engine.gpu.cl import build_program

    with pytest.raises(TerraError, match="-cl-fast-relaxed-math would make results depend"):
        build_program(cl_device, "__kernel void k() {}", options=["-cl-fast-relaxed-math"])
    with pytest.raises(TerraError, match=r"\.cl:3:\d+: "):  # the pragma moves no line
        build_program(cl_device, "__kernel void k() {\n  int a = 0;\n  undefined_call(a);\n}")


class _FakeDevice:
    def __init__(self, name, gpu=False):
        import pyopencl as cl

        self.name, self.type = name, cl.device_type.GPU if gpu else cl.device_type.CPU
        self.platform = type("P", (), {"name": f"platform of {name}"})()


def _fake_platforms(monkeypatch, devices, broken):
    """OpenCL with `devices` (fakes), of which those named in `broken` cannot compile."""
    import pyopencl as cl

    import engine.gpu.cl as terra_cl

    monkeypatch.setattr(cl, "get_platforms",
                        lambda: [type("P", (), {"get_devices": lambda self: devices})()])
    monkeypatch.setattr(cl, "Context", lambda devs: ("context", devs[0].name))
    monkeypatch.setattr(cl, "CommandQueue", lambda ctx: "queue")
    monkeypatch.setattr(terra_cl, "_probed", {})

    class Program:
        def __init__(self, ctx, src):
            self.device = ctx[1]

        def build(self, devices):
            if self.device in broken:
                raise cl.RuntimeError("clBuildProgram failed: BUILD_PROGRAM_FAILURE\n\n"
                                      "error: unknown target CPU 'generic'\n(options: -I x)")
            return self

    monkeypatch.setattr(cl, "Program", Program)


def test_a_device_that_cannot_compile_is_passed_over(monkeypatch):
    """PoCL 3.0 (pyopencl's wheel, LLVM 14) lists AMD Zen 5 as a device but compiles nothing
    for it: the engine used to take it and fail at the first kernel."""
    from engine.gpu.cl import create_cl_context

    devices = [_FakeDevice("pthread-AMD EPYC"), _FakeDevice("pthread-skylake-avx512-AMD EPYC")]
    _fake_platforms(monkeypatch, devices, broken={"pthread-AMD EPYC"})
    assert create_cl_context().name == "pthread-skylake-avx512-AMD EPYC"


def test_no_device_that_compiles_is_one_sentence_naming_the_compiler_and_the_fix(monkeypatch):
    from engine.gpu.cl import create_cl_context

    _fake_platforms(monkeypatch, [_FakeDevice("pthread-AMD EPYC")] * 2, broken={"pthread-AMD EPYC"})
    with pytest.raises(DeviceUnavailable) as info:
        create_cl_context()
    msg = str(info.value)
    assert "pthread-AMD EPYC (error: unknown target CPU 'generic')" in msg
    assert msg.count("pthread-AMD EPYC") == 1 and "apt-get install pocl-opencl-icd" in msg
    assert "\n" not in msg
