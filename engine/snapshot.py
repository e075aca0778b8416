"""State snapshots of an app: every system's simulation state, settings and RNG states.

A snapshot is a flat dict of named numpy arrays, `"system/Component.field"` (e.g.
`camera/Camera.position`, `sph/FluidState.positions`), plus `app/settings` and
`app/rng.N.NAME` (JSON text as uint8). Systems provide theirs with `System.snapshot` and
take it back with `System.restore`. Encoded it is a compressed npz (`np.savez_compressed`),
read back with `allow_pickle=False`, bounded in size and refused when a float is not
finite: a snapshot file is input like any other and never runs code.
"""

from __future__ import annotations

import io
import json
import zipfile
from contextlib import AbstractContextManager, nullcontext
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.access import checking
from engine.errors import TerraError
from engine.mods import mod_call
from engine.numbers import parse_int

if TYPE_CHECKING:
    from engine.app import App
    from engine.schedule import System

__all__ = ["SnapshotError", "take_snapshot", "restore_snapshot", "encode", "decode",
           "differences", "text_array", "array_text", "MAX_SNAPSHOT_BYTES"]

MAX_SNAPSHOT_BYTES = 256 << 20  # decompressed; the demo's water is a few MB at most
_APP = "app"


class SnapshotError(TerraError):
    """A snapshot is corrupt, too large, not finite, or does not fit the app."""


def text_array(value: Any) -> np.ndarray:
    """`value` as JSON text in a uint8 array (npz holds no objects)."""
    return np.frombuffer(json.dumps(value, sort_keys=True).encode(), np.uint8).copy()


def array_text(arr: np.ndarray, what: str) -> Any:
    """The JSON value stored by `text_array`; a SnapshotError naming `what` if malformed."""
    try:
        return json.loads(np.asarray(arr, np.uint8).tobytes().decode(),
                          parse_constant=_no_constant)
    except (ValueError, UnicodeDecodeError) as exc:
        raise SnapshotError(f"{what}: malformed text ({exc})") from None


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not a valid JSON value")


def _scope(app: App, system: System, what: str) -> AbstractContextManager[object]:
    """A mod's system snapshots and restores under the watchdog (engine.watchdog)."""
    if system.owner is None:
        return nullcontext()
    return mod_call(app, system.owner, f"{what} of {system.name!r}")


def take_snapshot(app: App) -> dict[str, np.ndarray]:
    """The app's state now: each running system's arrays, the settings, the RNG states."""
    app.activate()
    out: dict[str, np.ndarray] = {}
    for system in app.order:
        if system.owner in app.dropped:
            continue
        with checking(f"system {system.name!r}", system.reads, system.writes), \
                _scope(app, system, "snapshot"):
            arrays = system.snapshot(app)
        for key, arr in (arrays or {}).items():
            out[f"{system.name}/{key}"] = np.ascontiguousarray(arr)
    out[f"{_APP}/settings"] = text_array({k: app.settings.value(k)
                                          for k in app.settings.keys()})
    for i, (name, gen) in enumerate(app.rngs):
        out[f"{_APP}/rng.{i}.{name}"] = text_array(gen.bit_generator.state)
    return out


def restore_snapshot(app: App, state: dict[str, np.ndarray], what: str = "snapshot") -> None:
    """Put `state` (from `take_snapshot` of an app built the same way) back into `app`.

    Systems restore in schedule order (a system that rebuilds the water runs before the one
    that fills its buffers). State of a system this app lacks is an error naming it.
    """
    app.activate()
    by_system: dict[str, dict[str, np.ndarray]] = {}
    for key, arr in state.items():
        owner, sep, name = key.partition("/")
        if not sep or not name:
            raise SnapshotError(f"{what}: entry {key!r} is not 'system/field'")
        by_system.setdefault(owner, {})[name] = arr
    app_state = by_system.pop(_APP, {})
    names = {s.name for s in app.order if s.owner not in app.dropped}
    unknown = sorted(set(by_system) - names)
    if unknown:
        raise SnapshotError(f"{what}: state of system(s) {', '.join(unknown)} that this app "
                            "does not run (a mod missing?)")
    if "settings" in app_state:
        values = array_text(app_state.pop("settings"), f"{what}: app/settings")
        if not isinstance(values, dict):
            raise SnapshotError(f"{what}: app/settings is not an object")
        known = set(app.settings.keys())
        app.settings.set_many({key: value for key, value in values.items()
                               if key in known and app.settings.value(key) != value})
    _restore_rngs(app, app_state, what)
    for system in app.order:
        if system.name in by_system:
            try:
                with checking(f"system {system.name!r}", system.reads, system.writes), \
                        _scope(app, system, "restore"):
                    system.restore(app, by_system[system.name])
            except (KeyError, ValueError, IndexError) as exc:
                raise SnapshotError(f"{what}: state of system {system.name!r} does not fit "
                                    f"({type(exc).__name__}: {exc})") from None


def _restore_rngs(app: App, app_state: dict[str, np.ndarray], what: str) -> None:
    for key, arr in app_state.items():
        kind, _, rest = key.partition(".")
        index_text, _, name = rest.partition(".")
        try:
            index = parse_int(index_text)  # str.isdigit() also passes '²', which int() refuses
        except ValueError:
            index = -1
        if kind != "rng" or index < 0:
            raise SnapshotError(f"{what}: unknown entry app/{key}")
        if index >= len(app.rngs) or app.rngs[index][0] != name:
            raise SnapshotError(f"{what}: random generator {name!r} (#{index}) is not one "
                                "this app made")
        try:
            app.rngs[index][1].bit_generator.state = array_text(arr, f"{what}: app/{key}")
        except (TypeError, ValueError, KeyError) as exc:
            raise SnapshotError(f"{what}: random generator {name!r}: bad state ({exc})") from None


def encode(state: dict[str, np.ndarray]) -> bytes:
    """`state` as compressed npz bytes."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **state)  # type: ignore[arg-type]
    return buf.getvalue()


def decode(blob: bytes, what: str = "snapshot") -> dict[str, np.ndarray]:
    """Arrays of npz bytes: no pickled objects, at most MAX_SNAPSHOT_BYTES, floats finite."""
    try:
        with zipfile.ZipFile(io.BytesIO(blob)) as z:
            total = sum(i.file_size for i in z.infolist())
        if total > MAX_SNAPSHOT_BYTES:
            raise SnapshotError(f"{what}: {total} bytes unpacked, over the "
                                f"{MAX_SNAPSHOT_BYTES} limit")
        with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
            state = {key: npz[key] for key in npz.files}
    except SnapshotError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise SnapshotError(f"{what}: corrupt ({type(exc).__name__}: {exc})") from None
    for key, arr in state.items():
        if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
            raise SnapshotError(f"{what}: {key} holds values that are not finite")
        if arr.dtype.kind not in "biufcU":
            raise SnapshotError(f"{what}: {key} has unsupported type {arr.dtype}")
    return state


def differences(recorded: dict[str, np.ndarray],
                replayed: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """Per entry that differs: its key, system, field, and where and how much it differs."""
    out: list[dict[str, Any]] = []
    for key in sorted(set(recorded) | set(replayed)):
        system, _, name = key.partition("/")
        entry: dict[str, Any] = {"key": key, "system": system, "field": name}
        a, b = recorded.get(key), replayed.get(key)
        if a is None or b is None:
            entry["only_in"] = "recorded" if b is None else "replayed"
            out.append(entry)
            continue
        if a.shape != b.shape or a.dtype != b.dtype:
            entry.update(recorded_shape=list(a.shape), replayed_shape=list(b.shape),
                         recorded_dtype=str(a.dtype), replayed_dtype=str(b.dtype))
            out.append(entry)
            continue
        if (a.dtype == np.uint8 and name.startswith(("settings", "rng."))) or a.dtype.kind == "U":
            if not np.array_equal(a, b):
                entry.update(recorded=_plain(a), replayed=_plain(b))
                out.append(entry)
            continue
        if a.tobytes() == b.tobytes():
            continue
        differ = np.flatnonzero((a != b).ravel())
        first = int(differ[0])
        entry.update(shape=list(a.shape), elements_differing=int(len(differ)),
                     first_index=[int(i) for i in np.unravel_index(first, a.shape)],
                     recorded=a.ravel()[first].item(), replayed=b.ravel()[first].item())
        if a.dtype.kind in "fiu":
            entry["max_abs_difference"] = float(np.max(np.abs(a.astype(np.float64)
                                                               - b.astype(np.float64))))
        out.append(entry)
    return out


def _plain(arr: np.ndarray) -> Any:
    if arr.dtype == np.uint8:
        try:
            return json.loads(arr.tobytes().decode())
        except ValueError:
            return arr.tolist()
    return arr.tolist()
