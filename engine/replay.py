"""Recording and replaying input with periodic state hashes.

A replay file is versioned text (never pickle):

    terra-replay 2
    engine 0.1.0
    opencl pthread-AMD EPYC, AuthenticAMD, OpenCL 3.0 PoCL ..., driver 3.0-rc2, platform ...
    numpy 2.4.6 X86_V2 X86_V3 X86_V4 AVX512_ICL
    seed 7
    config {"scene": "demo"}
    hash-every 1
    ticks 600
    e 12 key W press
    h 12 camera=5f1c... sun=0a9b...
    end 600 3b0c...

`e` lines are the input events of a tick, `h` lines the state hashes after
that tick, `r` lines (`r 300 mod glow`, `r 42 shader post/x.frag`) the files reloaded
while playing (engine.hot_reload) before that tick: a replay cannot reproduce a mod's
live edit and refuses such a file; a shader's only changes pixels and is ignored. `end`
closes the file with the number of hash lines and a
checksum of everything above it. `engine`, `opencl` and `numpy` say what the
recording ran on (engine.machine; a version 1 file has none of them: unknown),
so that a divergence on another machine names the differences too. Replaying
feeds the events back in and compares every hash; the first mismatch names the
tick and the component. A file edited after recording fails its checksum:
replaying still locates the first tick where the run differs, and a file whose
remaining hashes all match is still reported as modified. The config's settings of the
mod watchdog (`mods.*`) are set aside when a file is read (`ignored_settings`): a
recording never lowers the limits mods run under.

Version 3 is version 2 with state snapshots: a `snapshot-every N` line after
`hash-every`, and after the `h` line of every Nth tick an `s TICK OFFSET LENGTH
DIGEST` line: the state after that tick (engine.snapshot) is LENGTH bytes at
OFFSET of the file beside the replay, `NAME.snapshots`, with that BLAKE2b-128
digest, so that a snapshot edited or cut short is refused (engine.replay_seek).
A recording without snapshots is still written as version 2, which an older
terra reads.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from engine.atomic import atomic_write_bytes
from engine.config import ConfigError
from engine.errors import TerraError
from engine.input import InputEvent, InputSource, RecordedInput
from engine.machine import Machine, machine_difference, this_machine
from engine.mods import SAFETY_SETTINGS
from engine.numbers import parse_int
from engine.replay_checks import check_config, check_event, check_hash_every
from engine.textfile import InputFileError, read_text

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["FORMAT_VERSION", "Recording", "Divergence", "ReplayError", "Recorder", "record",
           "verify", "hash_mismatch", "RecordingInterrupted", "SnapshotRef", "snapshot_path",
           "snapshot_digest"]

FORMAT_VERSION = 2
SNAPSHOT_VERSION = 3  # a file with snapshot lines
READABLE_VERSIONS = (1, 2, 3)  # version 1: no engine/opencl/numpy lines
MAGIC = "terra-replay"
MAX_TICKS = 10_000_000  # 46 hours at 60 Hz
MAX_SEED = 2**32 - 1
MAX_LINE = 1 << 20  # bytes in one line (the config line is the longest)
MAX_EVENTS_PER_TICK = 1000
MAX_FILE_BYTES = 512 << 20
MAX_MACHINE_TEXT = 1000  # characters of an engine/opencl/numpy line's value
MAX_RELOADS = 100_000  # `r` lines
MAX_SNAPSHOT_FILE = 1 << 40  # offsets and lengths of snapshot lines stay below this
_HEX32 = set("0123456789abcdef")


def snapshot_path(path: str | Path) -> Path:
    """The file beside replay `path` that holds its snapshots."""
    path = Path(path)
    return path.with_name(path.name + ".snapshots")


@dataclass(frozen=True, slots=True)
class SnapshotRef:
    """Where one snapshot lies in the snapshots file, and its BLAKE2b-128 digest."""

    offset: int
    length: int
    digest: str


def snapshot_digest(blob: bytes) -> str:
    """The digest a snapshot line gives for `blob`."""
    return hashlib.blake2b(blob, digest_size=16).hexdigest()


class ReplayError(TerraError):
    """A replay file is malformed, of another version, or does not match the run."""


def _checksum(body: str) -> str:
    return hashlib.blake2b(body.encode(), digest_size=16).hexdigest()


@dataclass
class Recording:
    """Seed, config, per-tick events and per-tick state hashes of one run."""

    seed: int
    config: dict[str, Any]
    ticks: int = 0
    hash_every: int = 1
    events: dict[int, list[InputEvent]] = field(default_factory=dict)
    hashes: dict[int, dict[str, str]] = field(default_factory=dict)
    modified: bool = False  # the file's checksum did not match its content
    machine: Machine = field(default_factory=Machine)  # what it was recorded on
    reloads: list[tuple[int, str, str]] = field(default_factory=list)  # (tick, kind, name)
    snapshot_every: int = 0  # ticks between state snapshots (0: none)
    snapshots: dict[int, SnapshotRef] = field(default_factory=dict)  # tick -> where it lies
    blobs: dict[int, bytes] = field(default_factory=dict)  # snapshots not saved yet
    ignored_settings: list[str] = field(default_factory=list)  # recorded, never applied

    def expected_hash_ticks(self) -> list[int]:
        """The ticks after which a hash line must exist."""
        ticks = list(range(self.hash_every - 1, self.ticks, self.hash_every))
        if self.ticks and (not ticks or ticks[-1] != self.ticks - 1):
            ticks.append(self.ticks - 1)
        return ticks

    def dumps(self) -> str:
        """The recording as replay-file text."""
        version = SNAPSHOT_VERSION if self.snapshots else FORMAT_VERSION
        lines = [f"{MAGIC} {version}"]
        lines += [f"{name} {value}" for name, value in self.machine.items() if value is not None]
        lines += [f"seed {self.seed}",
                 f"config {json.dumps(self.config, sort_keys=True)}",
                 f"hash-every {self.hash_every}"]
        if self.snapshots:
            lines.append(f"snapshot-every {self.snapshot_every}")
        lines.append(f"ticks {self.ticks}")
        reloads: dict[int, list[str]] = {}
        for tick, kind, name in self.reloads:
            reloads.setdefault(tick, []).append(f"r {tick} {kind} {name}")
        for t in range(self.ticks):
            lines += reloads.get(t, [])
            lines += [f"e {t} " + " ".join(ev) for ev in self.events.get(t, ())]
            if t in self.hashes:
                lines.append(f"h {t} " + " ".join(f"{k}={v}" for k, v in self.hashes[t].items()))
            if t in self.snapshots:
                ref = self.snapshots[t]
                lines.append(f"s {t} {ref.offset} {ref.length} {ref.digest}")
        body = "\n".join(lines) + "\n"
        return body + f"end {len(self.hashes)} {_checksum(body)}\n"

    def save(self, path: Path) -> None:
        """Write the recording to `path` (a temporary name, then renamed: never half a file),
        and the snapshots taken while recording to the file beside it."""
        if self.blobs:
            offset, parts = 0, []
            for t in sorted(self.blobs):
                blob = self.blobs[t]
                self.snapshots[t] = SnapshotRef(offset, len(blob), snapshot_digest(blob))
                parts.append(blob)
                offset += len(blob)
            atomic_write_bytes(snapshot_path(path), b"".join(parts))
        atomic_write_bytes(Path(path), self.dumps().encode())

    @classmethod
    def load(cls, path: Path) -> Recording:
        """Read a replay file; errors name the file and line."""
        path = Path(path)
        try:
            text = read_text(path, "replay file", MAX_FILE_BYTES)
        except InputFileError as exc:
            raise ReplayError(str(exc)) from None
        return cls.loads(text, str(path))

    @classmethod
    def loads(cls, text: str, label: str = "replay") -> Recording:
        """Parse replay-file text; `label` names the file in errors."""
        path = label
        lines = text.splitlines()
        head = lines[0].split() if lines else []
        if len(head) != 2 or head[0] != MAGIC:
            raise ReplayError(f"{path}:1: not a terra replay file (expected '{MAGIC} "
                              f"{FORMAT_VERSION}')")
        if head[1] not in [str(v) for v in READABLE_VERSIONS]:
            raise ReplayError(f"{path}:1: replay format version {head[1]} is not supported "
                              f"(this terra reads versions "
                              f"{', '.join(map(str, READABLE_VERSIONS))}); record it again")
        rec = cls(seed=0, config={})
        end = None
        for number, line in enumerate(lines[1:], start=2):
            if line.startswith("end "):
                end = (number, line)
                break
            if len(line) > MAX_LINE:
                raise ReplayError(f"{path}:{number}: line of {len(line)} characters is longer "
                                  f"than the {MAX_LINE} limit")
            try:
                rec._parse_line(line)
            except (ValueError, IndexError, RecursionError) as exc:
                raise ReplayError(f"{path}:{number}: malformed line {line[:60]!r} ({exc})") from None
        if end is None:
            raise ReplayError(f"{path}: truncated: no 'end' line (the recording did not finish)")
        number, line = end
        for after, extra in enumerate(lines[number:], start=number + 1):
            if extra.strip():  # outside the checksum: it could be anything
                raise ReplayError(f"{path}:{after}: text after the 'end' line (line {number}); "
                                  "a recording ends there")
        parts = line.split()
        body = "\n".join(lines[: number - 1]) + "\n"
        rec.modified = len(parts) != 3 or parts[1] != str(len(rec.hashes)) \
            or parts[2] != _checksum(body)
        return rec

    def _parse_line(self, line: str) -> None:
        """Apply one line of a replay file."""
        word, _, rest = line.partition(" ")
        if word == "seed":
            self.seed = parse_int(rest)
            if not 0 <= self.seed <= MAX_SEED:
                raise ValueError(f"seed must be 0..{MAX_SEED}")
        elif word == "config":
            config = json.loads(rest, parse_constant=_no_constant)
            if not isinstance(config, dict):
                raise ValueError("config must be a JSON object")
            try:
                check_config(config)
            except TerraError as exc:
                raise ValueError(str(exc)) from None
            settings = config.get("settings")
            if isinstance(settings, dict):  # the watchdog's limits are the user's to set
                self.ignored_settings = sorted(
                    k for k in settings if str(k).split(".", 1)[0] == SAFETY_SETTINGS)
                config["settings"] = {k: v for k, v in settings.items()
                                      if k not in self.ignored_settings}
            self.config = config
        elif word in ("engine", "opencl", "numpy"):
            if not rest or len(rest) > MAX_MACHINE_TEXT or not rest.isprintable():
                raise ValueError(f"{word} must be 1..{MAX_MACHINE_TEXT} printable characters")
            self.machine = replace(self.machine, **{word: rest})
        elif word == "hash-every":
            self.hash_every = parse_int(rest)
            check_hash_every(self.hash_every)
        elif word == "snapshot-every":
            self.snapshot_every = parse_int(rest)
            if not 1 <= self.snapshot_every <= MAX_TICKS:
                raise ValueError(f"snapshot-every must be 1..{MAX_TICKS}")
        elif word == "s":
            tick_text, offset, length, digest = rest.split(" ")
            tick = parse_int(tick_text)
            if not 0 <= tick < self.ticks:
                raise ValueError(f"tick {tick} outside 0..{self.ticks - 1}")
            ref = SnapshotRef(parse_int(offset), parse_int(length), digest)
            if not (0 <= ref.offset < MAX_SNAPSHOT_FILE and 0 < ref.length < MAX_SNAPSHOT_FILE):
                raise ValueError("snapshot offset and length must be 0.. and 1.. "
                                 f"below {MAX_SNAPSHOT_FILE}")
            if len(digest) != 32 or not set(digest) <= _HEX32:
                raise ValueError("a snapshot digest is 32 hex digits")
            self.snapshots[tick] = ref
        elif word == "ticks":
            self.ticks = parse_int(rest)
            if not 0 <= self.ticks <= MAX_TICKS:
                raise ValueError(f"ticks must be 0..{MAX_TICKS}")
        elif word == "r":
            tick_text, kind, name = rest.split(" ", 2)
            if not 0 <= parse_int(tick_text) < self.ticks:
                raise ValueError(f"tick {tick_text} outside 0..{self.ticks - 1}")
            if kind not in ("mod", "shader") or not name.isprintable() or \
                    len(name) > MAX_MACHINE_TEXT or len(self.reloads) >= MAX_RELOADS:
                raise ValueError(f"a reload is 'r TICK mod|shader NAME' (at most {MAX_RELOADS})")
            self.reloads.append((parse_int(tick_text), kind, name))
        elif word in ("e", "h"):
            tick_text, *items = rest.split(" ")
            tick = parse_int(tick_text)
            if not 0 <= tick < self.ticks:
                raise ValueError(f"tick {tick} outside 0..{self.ticks - 1}")
            if not items or any(not i for i in items):
                raise ValueError("empty field")
            if word == "e":
                evs = self.events.setdefault(tick, [])
                if len(evs) >= MAX_EVENTS_PER_TICK:
                    raise ValueError(f"more than {MAX_EVENTS_PER_TICK} events in tick {tick}")
                evs.append(check_event(items))
            else:
                pairs = [i.split("=", 1) for i in items]
                if any(len(p) != 2 for p in pairs):
                    raise ValueError("hash entries look like name=hex")
                self.hashes[tick] = dict(pairs)
        elif line.strip():
            raise ValueError(f"unknown statement {word!r}")


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not a valid JSON value")


@dataclass(slots=True)
class Divergence:
    """Where a replay first differs from its recording."""

    tick: int
    component: str
    expected: str
    got: str
    machines: str = ""  # "recorded on X, verified on Y" where the machines differ

    def __str__(self) -> str:
        if self.component == "hash line":
            return f"replay file lacks the hash line of tick {self.tick} (edited or truncated)"
        if self.component == "checksum":
            return ("replay file was modified after recording (checksum mismatch); "
                    "every hash that remains matches")
        where = f"; {self.machines}" if self.machines else ""
        return (f"replay diverges at tick {self.tick}: {self.component} "
                f"(recorded {self.expected}, replayed {self.got}){where}")


def hash_mismatch(rec: Recording, tick: int, app: App, machines: str = "") -> Divergence | None:
    """The first component whose state hash after `tick` differs from the one `rec` holds
    for it (None: they match, or `rec` holds no hash line for that tick)."""
    if tick not in rec.hashes:
        return None
    got = app.state_hashes()
    for name, expected in rec.hashes[tick].items():
        if got.get(name) != expected:
            return Divergence(tick, name, expected, got.get(name, "missing"), machines)
    return None


class Recorder:
    """Records the input an app consumes and its state hashes, tick by tick.

    Installs itself between the app and `source`; works for scripted input
    (`terra record`) and for live window input (`terra play --record`).
    """

    def __init__(self, app: App, source: InputSource, hash_every: int = 1,
                 snapshot_every: int = 0) -> None:
        self.recording = Recording(seed=app.seed, config=app.config, hash_every=hash_every,
                                   snapshot_every=snapshot_every)
        self.source = source
        self.start_tick = app.clock.tick
        watch = getattr(app, "hot_reload", None)
        self.reloads_seen = len(watch.events) if watch is not None else 0
        app.resources[InputSource] = self
        app.tick_hooks.append(self._after_tick)

    def events(self, tick: int) -> list[InputEvent]:
        """Events of `tick` from the wrapped source, remembered for the file."""
        evs = self.source.events(tick)
        if evs:
            self.recording.events[tick - self.start_tick] = [tuple(e) for e in evs]
        return evs

    def _after_tick(self, app: App) -> None:
        t = app.clock.tick - 1 - self.start_tick
        self.recording.ticks = t + 1
        if (t + 1) % self.recording.hash_every == 0:
            self.recording.hashes[t] = app.state_hashes()
        every = self.recording.snapshot_every
        if every and (t + 1) % every == 0:
            from engine.snapshot import encode, take_snapshot

            self.recording.blobs[t] = encode(take_snapshot(app))

    def finish(self, app: App, interrupted: bool = False) -> Recording:
        """Close the recording: hash the last tick too, detach from the app.

        After an interruption (Ctrl-C) the app may be half way through a tick, so its state
        is not hashed again: the recording ends at the last tick that has a hash.
        """
        rec = self.recording
        rec.machine = this_machine(app)
        watch = getattr(app, "hot_reload", None)
        if watch is not None:  # a reload before the next tick: noted at that tick
            rec.reloads = [(e.tick - self.start_tick, e.kind, e.name)
                           for e in watch.events[self.reloads_seen:] if e.error is None]
        if interrupted:
            last = max(rec.hashes, default=-1)
            rec.ticks = last + 1
            rec.events = {t: e for t, e in rec.events.items() if t <= last}
            rec.blobs = {t: b for t, b in rec.blobs.items() if t <= last}
        elif rec.ticks and rec.ticks - 1 not in rec.hashes:
            rec.hashes[rec.ticks - 1] = app.state_hashes()
        rec.reloads = [r for r in rec.reloads if r[0] < rec.ticks]  # after the last tick: none
        if self._after_tick in app.tick_hooks:
            app.tick_hooks.remove(self._after_tick)
        return rec


class RecordingInterrupted(KeyboardInterrupt):
    """Ctrl-C during `record`: `recording` holds every tick up to the last hashed one."""

    def __init__(self, recording: Recording) -> None:
        super().__init__()
        self.recording = recording


def record(app: App, source: InputSource, ticks: int, hash_every: int = 1,
           snapshot_every: int = 0) -> Recording:
    """Run `ticks` ticks of `app` on `source`, recording events, state hashes and (every
    `snapshot_every` ticks, 0: never) state snapshots.

    Ctrl-C raises `RecordingInterrupted` carrying what was recorded so far.
    """
    app.run_ticks(0)
    recorder = Recorder(app, source, hash_every, snapshot_every)
    try:
        app.run_ticks(ticks)
    except KeyboardInterrupt as exc:
        raise RecordingInterrupted(recorder.finish(app, interrupted=True)) from exc
    return recorder.finish(app)


def verify(rec: Recording, make_app: Callable[[Recording], App],
           at_divergence: Callable[[App, Divergence], None] | None = None,
           ) -> tuple[Divergence | None, int]:
    """Replay `rec` in a fresh app; return (first divergence or None, hash checks made).

    A divergence names the fields of `rec.machine` that differ from this machine's.
    `at_divergence(app, divergence)` is called with the app at the first diverging tick
    (before it closes), e.g. to dump its state.
    """
    missing = {t for t in rec.expected_hash_ticks() if t not in rec.hashes}
    edits = [(t, name) for t, kind, name in rec.reloads if kind == "mod"]
    if edits:
        t, name = edits[0]
        raise ReplayError(f"mod {name!r} was reloaded from its edited file before tick {t} of "
                          f"the recording ({len(edits)} mod reload(s) in all): a replay cannot "
                          "reproduce a live edit; record again with `terra play --no-watch` "
                          "or without editing mods")
    try:
        app = make_app(rec)
    except (ConfigError, TypeError, ValueError, KeyError) as exc:
        raise ReplayError(f"the recording's config cannot build the scene: {exc}") from None
    checks = 0
    try:
        app.resources[InputSource] = RecordedInput(rec.events)
        app.run_ticks(0)
        machines = machine_difference(rec.machine, this_machine(app))
        for t in range(rec.ticks):
            app.tick()
            if t in missing:
                return Divergence(t, "hash line", "present", "missing"), checks
            if t in rec.hashes:
                checks += 1
                div = hash_mismatch(rec, t, app, machines)
                if div is not None:
                    if at_divergence is not None:
                        at_divergence(app, div)
                    return div, checks
    finally:
        app.close()
    if rec.modified:
        return Divergence(rec.ticks - 1, "checksum", "", ""), checks
    return None, checks
