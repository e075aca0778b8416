"""Shared fixtures: one headless GL context, one OpenCL device and one virtual display per
test session."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from engine.access import enable_checks

# Every test runs systems through the access check: a system that touches a component or
# resource type it did not declare fails with its name (engine.access).
enable_checks()


_cl_device: list[object] = []  # the session's OpenCL device, or why there is none (a str)


def _session_cl_device() -> object:
    """The session's device (engine.gpu.cl.create_cl_context probes each one), created once;
    the reason as a string where no device compiles kernels."""
    if not _cl_device:
        from engine.errors import DeviceUnavailable
        from engine.gpu.cl import create_cl_context

        try:
            _cl_device.append(create_cl_context())
        except DeviceUnavailable as exc:
            _cl_device.append(str(exc))
    return _cl_device[0]


def pytest_runtest_setup(item):
    """A test marked `opencl` is skipped, with the reason, where no device compiles kernels."""
    if item.get_closest_marker("opencl") is not None and isinstance(_session_cl_device(), str):
        pytest.skip(f"needs an OpenCL device: {_session_cl_device()}")


@pytest.fixture(autouse=True, scope="session")
def _demo_without_river_water():
    """The demo's SPH river costs a warm-up of about 2 s and some ms per tick on a shared CPU;
    tests of other things run the demo without it (tests/test_river_water.py turns it on)."""
    from game.scene import DEFAULT_CONFIG

    DEFAULT_CONFIG["river_water"] = False
    yield
    DEFAULT_CONFIG["river_water"] = True


@pytest.fixture(scope="session")
def cl_device():
    """The session's OpenCL device (GPU if present, else PoCL CPU); the tests that need one
    are skipped, with the reason, where no device compiles kernels."""
    device = _session_cl_device()
    if isinstance(device, str):
        pytest.skip(f"needs an OpenCL device: {device}")
    return device


@pytest.fixture(scope="session")
def gl_ctx():
    """One headless OpenGL 3.3+ core context (EGL) shared by the whole test session."""
    from engine.gpu.context import create_headless_context

    ctx = create_headless_context()
    yield ctx


@pytest.fixture(scope="session")
def display():
    """A virtual X display (Xvfb) for the tests that open a window; its name, e.g. ':140'."""
    if shutil.which("Xvfb") is None:
        pytest.skip("needs Xvfb (apt-get install xvfb)")
    # Xvfb picks a free display itself and writes its number to the pipe: test processes
    # running side by side (pytest -n) never race for the same one.
    read, write = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "640x480x24",
                               "-nolisten", "tcp"], pass_fds=(write,),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip()  # written once the server accepts connections
    if not number.isdigit():
        server.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    server.terminate()
    server.wait(10)
