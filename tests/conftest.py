"""Shared fixtures: one headless GL context and one OpenCL device per test session."""

from __future__ import annotations

import pytest

from engine.access import enable_checks

# Every test runs systems through the access check: a system that touches a component or
# resource type it did not declare fails with its name (engine.access).
enable_checks()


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
    """The session's OpenCL device (GPU if present, else PoCL CPU)."""
    from engine.gpu.cl import create_cl_context

    return create_cl_context()


@pytest.fixture(scope="session")
def gl_ctx():
    """One headless OpenGL 3.3+ core context (EGL) shared by the whole test session."""
    from engine.gpu.context import create_headless_context

    ctx = create_headless_context()
    yield ctx
