"""Shared fixtures: one headless GL context and one OpenCL device per test session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def cl_device():
    """The session's OpenCL device (GPU if present, else PoCL CPU)."""
    from engine.gpu.cl import create_cl_context

    return create_cl_context()
