"""Error types shared across the engine.

`TerraError` is the base of every error a user can cause (bad input, a missing
device, a broken file). The CLI prints its message as one line and exits with
status 2 instead of showing a traceback.
"""

__all__ = ["TerraError", "DeviceUnavailable"]


class TerraError(Exception):
    """An error caused by input or environment; its message says what and where."""


class DeviceUnavailable(TerraError):
    """A GL context, CL device or display could not be made; the message says the fix."""
