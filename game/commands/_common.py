"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
from pathlib import Path

from engine.errors import TerraError
from engine.numbers import parse_int
from game.presets import HEADLESS_PRESET, PRESETS

from ._checks import input_file, look_target, point3, seed

__all__ = ["parse_size", "add_app_arguments", "add_strict_mods"]


def parse_size(text: str) -> tuple[int, int]:
    """Parse 'WxH' into (w, h); a clear error otherwise."""
    try:
        w, h = (parse_int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 640x360, got {text!r}") from None
    if not (8 <= w <= 8192 and 8 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {text} out of range (8..8192 per side)")
    return w, h


def add_app_arguments(p: argparse.ArgumentParser, size: str = "640x360",
                      preset: str | None = HEADLESS_PRESET) -> None:
    """Options every engine-running command takes: seed, size, preset, mods. `preset` None:
    the command chooses from the renderer (`terra play`)."""
    p.add_argument("--seed", type=seed, default=0, help="world seed, 0..2**32-1 (default 0)")
    p.add_argument("--size", type=parse_size, default=parse_size(size),
                   help=f"output size WxH (default {size})")
    p.add_argument("--mod", action="append", default=[], metavar="FILE",
                   help="load a mod from a Python file defining mod(app); repeatable")
    p.add_argument("--no-entry-point-mods", action="store_true",
                   help="ignore mods installed through the terra.mods entry point")
    add_strict_mods(p)
    p.add_argument("--world", type=Path, default=None, metavar="FILE",
                   help="stream this world store (from `terra worldgen --out`); default: the "
                        "generated demo world")
    p.add_argument("--scene", choices=("world", "mesh"), default="world",
                   help="world: clipmap over the streamed store (default); mesh: a small static mesh")
    p.add_argument("--allow-partial", action="store_true",
                   help="stream a --world store that is not completely generated (missing "
                        "blocks read as flat sea)")
    p.add_argument("--preset", choices=tuple(PRESETS), default=None,
                   help="quality preset; --set changes apply on top (default "
                        + (f"{preset}" if preset else "low on a software renderer, else high")
                        + "; `terra settings --json` lists what each sets)")
    p.set_defaults(default_preset=preset)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="settings",
                   help="change a feature setting, e.g. --set shadow.enabled=false; repeatable "
                        "(`terra settings` lists them)")


def add_view_arguments(p: argparse.ArgumentParser) -> None:
    """Where the camera starts: `--camera NAME`, `--pos X,Y,Z`, `--look-at X,Y,Z|sun`."""
    p.add_argument("--camera", default=None, metavar="NAME",
                   help="start at a named camera (`terra cameras` lists them)")
    p.add_argument("--pos", type=point3, default=None, metavar="X,Y,Z",
                   help="put the camera here (metres; after --camera, which it moves)")
    p.add_argument("--look-at", type=look_target, default=None, metavar="X,Y,Z|sun",
                   help="turn the camera towards this point, or towards the sun")


def placed_camera(args: argparse.Namespace) -> bool:
    """Whether the command line puts the camera somewhere (then it stands still)."""
    return any(getattr(args, k, None) is not None for k in ("camera", "pos", "look_at"))


def add_strict_mods(p: argparse.ArgumentParser) -> None:
    """The `--strict-mods` switch of every command that loads mods."""
    p.add_argument("--strict-mods", action="store_true",
                   help="a failing mod is an error (exit 2) instead of being dropped with a "
                        "warning while the rest goes on")


def scene_config(args: argparse.Namespace) -> dict[str, object]:
    """The scene part of the config from --world, --scene and --set."""
    from engine.settings import parse_assignments

    for mod in args.mod:
        input_file(mod, "--mod")
    config: dict[str, object] = {"scene": args.scene}
    if args.world is not None and args.scene != "world":
        raise TerraError(f"--world streams a store into the world scene; it does nothing with "
                         f"--scene {args.scene}")
    settings = parse_assignments(getattr(args, "settings", []) or [])
    preset = getattr(args, "preset", None)
    if preset is not None and settings.get("graphics.preset", preset) != preset:
        raise TerraError(f"--preset {preset} and --set graphics.preset="
                         f"{settings['graphics.preset']}: choose one")
    preset = preset or getattr(args, "default_preset", None)
    if preset is not None and "graphics.preset" not in settings:
        settings = {"graphics.preset": preset, **settings}
    if settings:
        config["settings"] = settings
    if getattr(args, "camera", None) is not None:  # '' too: an unknown name, not "no camera"
        config["camera"] = args.camera
    if getattr(args, "pos", None) is not None:
        config["camera_pos"] = list(args.pos)
    target = getattr(args, "look_at", None)
    if target is not None:
        config["camera_look_at"] = target if target == "sun" else list(target)
    if args.world is not None:
        if not args.world.exists():
            raise TerraError(f"--world {args.world}: no such world store "
                             "(make one with `terra worldgen --size N --out FILE`)")
        input_file(args.world, "--world")
        check_store_complete(args.world, getattr(args, "allow_partial", False))
        config["world"] = str(args.world)
    return config


def check_store_complete(path: Path, allow_partial: bool) -> None:
    """Refuse a world store that is not completely written, unless `allow_partial`."""
    from engine.world.store import WorldStore

    with WorldStore.open(path, readonly=True) as store:
        have, total = store.completeness()
    if have < total and not allow_partial:
        raise TerraError(f"--world {path}: incomplete store, {have} of {total} blocks written "
                         "(finish it with `terra worldgen --out`, or pass --allow-partial)")


def report_mods(app: object) -> None:
    """Print one line per failed mod on stderr, and one per dropped mod whose settings were
    ignored (each once, however often this is called)."""
    import sys

    reports = getattr(app, "mod_reports", [])
    done = getattr(app, "_mod_reports_printed", 0)
    for r in reports[done:]:
        print(f"terra: {r}", file=sys.stderr)
    app._mod_reports_printed = len(reports)  # type: ignore[attr-defined]
    ignored = getattr(app, "ignored_settings", [])
    done = getattr(app, "_ignored_settings_printed", 0)
    for line in ignored[done:]:
        print(f"terra: {line}", file=sys.stderr)
    app._ignored_settings_printed = len(ignored)  # type: ignore[attr-defined]


def report_reloads(app: object) -> None:
    """Print each reload once: what was reloaded on stdout, a failure (`file:line: ...`)
    on stderr, each on one line."""
    import sys

    watch = getattr(app, "hot_reload", None)
    if watch is None:
        return
    done = getattr(app, "_reloads_printed", 0)
    for event in watch.events[done:]:
        line = " | ".join(ln.strip() for ln in str(event).splitlines() if ln.strip())
        print(f"terra: {line}", file=sys.stderr if event.error else sys.stdout, flush=True)
    app._reloads_printed = len(watch.events)  # type: ignore[attr-defined]


def check_streamed_blocks(app: object) -> None:
    """Raise a `TerraError` naming the blocks the terrain stream found damaged (drawn as sea)."""
    try:
        view = app.system("streaming").view  # type: ignore[attr-defined]
    except (TerraError, AttributeError):
        return  # a scene without streaming
    errors = dict(getattr(view, "errors", {}))
    if errors:
        first = next(iter(errors.values()))
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise TerraError(f"damaged world store: {first}{more}; `terra verify` lists them all")


def require_positive(value: int, what: str) -> int:
    """Raise a TerraError unless `value` > 0."""
    if value <= 0:
        raise TerraError(f"{what} must be positive, got {value}")
    return value
