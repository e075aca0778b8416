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
