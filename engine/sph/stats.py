"""The SPH counters: the layout of the kernels' int32 `stats` buffer and what a run adds up.

`Stat` is the one place the buffer's layout is written down: the kernels get each slot
as a `STAT_<NAME>` define (`atomic_inc(stats + STAT_KILLED)`), and the solver reads the
slots back by the same names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

__all__ = ["Stat", "NSTATS", "SphStats", "stats_defines", "fresh_counters", "add_counters"]


class Stat(IntEnum):
    """Slots of the kernels' int32 counter buffer (`atomic_inc(stats + STAT_KILLED)`).

    The kernels get each as a `STAT_<NAME>` define, so this is the one place the layout is
    written down; `add_counters` reads the slots back by these names.
    """

    NONFINITE = 0  # count of non-finite values caught
    FIRST_BAD = 1  # min over (substep * N + particle) of corrupt particle state
    KILLED = 2  # particles that left the domain
    OVERFLOW = 3  # atomic grid: insertions beyond the per-cell cap
    ACLAMP = 4  # accelerations clamped to A_MAX
    VCLAMP = 5  # velocities clamped to V_MAX
    FIRST_FORCE = 6  # like FIRST_BAD, for non-finite forces / results


NSTATS = 8  # int32 slots of the counter buffer: the counters, rounded up to 32 bytes
_NONE = np.iinfo(np.int32).max  # FIRST_BAD / FIRST_FORCE before anything went wrong


def stats_defines() -> dict[str, object]:
    """The counter layout as -D defines: STAT_<NAME> per slot, and NSTATS."""
    return {**{f"STAT_{s.name}": int(s) for s in Stat}, "NSTATS": NSTATS}


@dataclass(slots=True)
class SphStats:
    """Counters accumulated over all steps; events name the substep and particle."""

    steps: int = 0
    nonfinite: int = 0
    killed: int = 0
    overflow: int = 0
    accel_clamped: int = 0
    vel_clamped: int = 0
    sim_time: float = 0.0  # simulated seconds over all steps
    # (substep, particle, kind): kind "state" names a particle whose own position or
    # velocity was not finite, "force" one whose force sum or result was not finite
    events: list[tuple[int, int, str]] = field(default_factory=list)


def fresh_counters() -> np.ndarray:
    """The counter buffer's contents before a step: zeros, and no particle gone wrong yet."""
    s = np.zeros(NSTATS, np.int32)
    s[Stat.FIRST_BAD] = s[Stat.FIRST_FORCE] = _NONE
    return s


def add_counters(st: SphStats, host: np.ndarray, n: int) -> None:
    """Add one step's read-back counters `host` (n particles) to `st`, events first."""
    for slot, kind in ((Stat.FIRST_BAD, "state"), (Stat.FIRST_FORCE, "force")):
        if host[Stat.NONFINITE] and host[slot] != _NONE:
            sub, particle = divmod(int(host[slot]), n)
            st.events.append((st.steps + sub, particle, kind))
    st.nonfinite += int(host[Stat.NONFINITE])
    st.killed += int(host[Stat.KILLED])
    st.overflow += int(host[Stat.OVERFLOW])
    st.accel_clamped += int(host[Stat.ACLAMP])
    st.vel_clamped += int(host[Stat.VCLAMP])
