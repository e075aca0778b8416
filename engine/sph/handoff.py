"""Particle positions to a GL buffer once per frame, for the water renderer.

With `cl_khr_gl_sharing` and a CL context made with the GL context's properties, the
GL buffer is acquired by OpenCL and filled by a device-side copy. Otherwise (PoCL, or a
context made without sharing) the positions go through one host copy. The sharing path
needs a GPU driver that offers the extension; it is not exercised on PoCL.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyopencl as cl

from engine.errors import TerraError

__all__ = ["ParticleHandoff", "has_gl_sharing"]


def has_gl_sharing(device: Any) -> bool:
    """True when the OpenCL device reports cl_khr_gl_sharing (or the Apple equivalent)."""
    ext = str(getattr(device, "extensions", ""))
    return "cl_khr_gl_sharing" in ext or "cl_APPLE_gl_sharing" in ext


class ParticleHandoff:
    """Copies the solver's float4 positions into a moderngl buffer of n * 16 bytes."""

    def __init__(self, solver: Any, gl_buffer: Any) -> None:
        """Bind a solver to a GL buffer; try CL/GL sharing when the device offers it."""
        need = solver.n * 16
        if gl_buffer.size < need:
            raise TerraError(
                f"GL particle buffer holds {gl_buffer.size} bytes, the SPH state needs {need}"
            )
        self.solver, self.gl_buffer = solver, gl_buffer
        self.shared: Any = None
        self._host = np.empty((solver.n, 4), np.float32)
        if has_gl_sharing(solver.dev.device):
            self.shared = self._try_share(gl_buffer)
        self.mode = "shared" if self.shared is not None else "host"

    def _try_share(self, gl_buffer: Any) -> Any:
        try:
            return cl.GLBuffer(self.solver.dev.context, cl.mem_flags.WRITE_ONLY, gl_buffer.glo)
        except Exception:  # context made without GL properties: fall back to the host copy
            return None

    def upload(self) -> None:
        """Make the GL buffer hold the current positions (xyz, w = age; w < 0: not spawned)."""
        q = self.solver.dev.queue
        if self.shared is not None:
            cl.enqueue_acquire_gl_objects(q, [self.shared])
            cl.enqueue_copy(q, self.shared, self.solver.pos, byte_count=self.solver.n * 16)
            cl.enqueue_release_gl_objects(q, [self.shared])
            q.finish()
            return
        cl.enqueue_copy(q, self._host, self.solver.pos).wait()
        self.gl_buffer.write(self._host.tobytes())
