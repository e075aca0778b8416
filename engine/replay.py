"""Recording and replaying input with periodic state hashes.

A replay file is versioned text (never pickle):

    terra-replay 1
    seed 7
    config {"scene": "demo"}
    hash-every 1
    ticks 600
    e 12 key W press
    h 12 camera=5f1c... sun=0a9b...

`e` lines are the input events of a tick, `h` lines the state hashes after
that tick. Replaying feeds the events back in and compares every hash; the
first mismatch names the tick and the component.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from engine.errors import TerraError
from engine.input import InputEvent, InputSource, RecordedInput

__all__ = ["FORMAT_VERSION", "Recording", "Divergence", "ReplayError", "record", "verify"]

FORMAT_VERSION = 1
MAGIC = "terra-replay"


class ReplayError(TerraError):
    """A replay file is malformed, of another version, or does not match the run."""


@dataclass
class Recording:
    """Seed, config, per-tick events and per-tick state hashes of one run."""

    seed: int
    config: dict[str, Any]
    ticks: int = 0
    hash_every: int = 1
    events: dict[int, list[InputEvent]] = field(default_factory=dict)
    hashes: dict[int, dict[str, str]] = field(default_factory=dict)

    def dumps(self) -> str:
        """The recording as replay-file text."""
        lines = [f"{MAGIC} {FORMAT_VERSION}", f"seed {self.seed}",
                 f"config {json.dumps(self.config, sort_keys=True)}",
                 f"hash-every {self.hash_every}", f"ticks {self.ticks}"]
        for t in range(self.ticks):
            lines += [f"e {t} " + " ".join(ev) for ev in self.events.get(t, ())]
            if t in self.hashes:
                lines.append(f"h {t} " + " ".join(f"{k}={v}" for k, v in self.hashes[t].items()))
        return "\n".join(lines) + "\n"

    def save(self, path: Path) -> None:
        """Write the recording to `path`."""
        Path(path).write_text(self.dumps())

    @classmethod
    def load(cls, path: Path) -> Recording:
        """Read a replay file; errors name the file and line."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ReplayError(f"{path}: cannot read replay: {exc.strerror}") from None
        lines = text.splitlines()
        if not lines or not lines[0].startswith(MAGIC + " "):
            raise ReplayError(f"{path}:1: not a terra replay file (expected '{MAGIC} "
                              f"{FORMAT_VERSION}')")
        version = lines[0].split()[1]
        if version != str(FORMAT_VERSION):
            raise ReplayError(f"{path}:1: replay format version {version} is not supported "
                              f"(this terra reads version {FORMAT_VERSION}); record it again")
        rec = cls(seed=0, config={})
        for number, line in enumerate(lines[1:], start=2):
            try:
                rec._parse_line(line)
            except (ValueError, IndexError, json.JSONDecodeError) as exc:
                raise ReplayError(f"{path}:{number}: malformed line {line[:60]!r} ({exc})") from None
        return rec

    def _parse_line(self, line: str) -> None:
        """Apply one line of a replay file."""
        word, _, rest = line.partition(" ")
        if word == "seed":
            self.seed = int(rest)
        elif word == "config":
            self.config = json.loads(rest)
        elif word == "hash-every":
            self.hash_every = int(rest)
        elif word == "ticks":
            self.ticks = int(rest)
        elif word == "e":
            tick, *event = rest.split(" ")
            if not event:
                raise ValueError("event line without an event")
            self.events.setdefault(int(tick), []).append(tuple(event))
        elif word == "h":
            tick, *pairs = rest.split(" ")
            self.hashes[int(tick)] = dict(p.split("=", 1) for p in pairs)
        elif line.strip():
            raise ValueError(f"unknown statement {word!r}")


@dataclass(slots=True)
class Divergence:
    """Where a replay first differs from its recording."""

    tick: int
    component: str
    expected: str
    got: str

    def __str__(self) -> str:
        return (f"replay diverges at tick {self.tick}: {self.component} "
                f"(recorded {self.expected}, replayed {self.got})")


def record(app: Any, source: InputSource, ticks: int, hash_every: int = 1) -> Recording:
    """Run `ticks` ticks of `app` on `source`, recording events and state hashes."""
    rec = Recording(seed=app.seed, config=app.config, ticks=ticks, hash_every=hash_every)
    app.resources[InputSource] = _Tap(source, rec)
    app.run_ticks(0)
    for t in range(ticks):
        app.tick()
        if (t + 1) % hash_every == 0 or t == ticks - 1:
            rec.hashes[t] = app.state_hashes()
    return rec


def verify(rec: Recording, make_app: Callable[[Recording], Any]) -> Divergence | None:
    """Replay `rec` in a fresh app from `make_app(rec)`; return the first divergence or None."""
    app = make_app(rec)
    try:
        app.resources[InputSource] = RecordedInput(rec.events)
        app.run_ticks(0)
        for t in range(rec.ticks):
            app.tick()
            if t in rec.hashes:
                got = app.state_hashes()
                for name, expected in rec.hashes[t].items():
                    if got.get(name) != expected:
                        return Divergence(t, name, expected, got.get(name, "missing"))
    finally:
        app.close()
    return None


class _Tap:
    """Passes a source's events through and writes them into a recording."""

    def __init__(self, source: InputSource, rec: Recording) -> None:
        self.source = source
        self.rec = rec

    def events(self, tick: int) -> list[InputEvent]:
        """Events of `tick` from the wrapped source, remembered for the file."""
        evs = self.source.events(tick)
        if evs:
            self.rec.events[tick] = [tuple(e) for e in evs]
        return evs
