"""Shared fixtures: one headless GL context and one OpenCL device per test session."""

from __future__ import annotations

import pytest

from engine.access import enable_checks

# Every test runs systems through the access check: a system that touches a component or
# resource type it did not declare fails with its name (engine.access).
enable_checks()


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
