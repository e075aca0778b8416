"""The `terra` command line.

Every module in `game.commands` adds its subcommands through
`register(subparsers)`. A user mistake -- a `TerraError` raised by a handler,
an argument argparse refuses, or a file the system refuses -- becomes one line
`terra CMD: error: ...` on stderr and exit status 2, never a traceback. At exit, threads
a mod left running get `MOD_THREADS_WAIT_S` seconds, then the process ends without them
(one line each, exit status 3, engine.watchdog).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import signal
import sys
from typing import Any, NoReturn

from engine.errors import TerraError

from . import commands

__all__ = ["build_parser", "main", "UsageError", "TerraParser"]


class UsageError(TerraError):
    """An argument argparse refused; `prog` is the (sub)command, e.g. 'terra worldgen'."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog


class _HelpFormatter(argparse.HelpFormatter):
    """Shows each option's default, unless its help text already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if ("default" in text or action.default in (None, False, argparse.SUPPRESS)
                or action.option_strings == [] or isinstance(action.default, list)):
            return text
        default = action.default
        if isinstance(default, tuple) and len(default) == 2:  # a parsed WxH size
            default = f"{default[0]}x{default[1]}"
        return f"{text} (default: {default})" if text else f"default: {default}"


class TerraParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise `UsageError` instead of printing usage and exiting."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        """Raise instead of exiting, so `main` prints the one line."""
        raise UsageError(self.prog, message)


def _version() -> str:
    from engine.machine import engine_version

    return engine_version()


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every subcommand found in `game.commands`."""
    parser = TerraParser(
        prog="terra", description="terra: a data-oriented ECS game-engine prototype."
    )
    parser.add_argument("--version", action="version", version=f"terra {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM/SIGHUP unwind like Ctrl-C: worker pools shut down, recordings are written."""
    from engine.watchdog import note_interrupt

    note_interrupt()  # the user's, even when it lands inside a mod's code
    raise KeyboardInterrupt


MOD_THREADS_WAIT_S = 2.0  # at exit, how long threads a mod started may take to finish


def _leave_mod_threads(status: int) -> int:
    """Wait a little for non-daemon threads that mods started, then end the process without
    them (they would keep it alive for ever): one line naming each, exit status 3."""
    from engine.watchdog import HUNG_STATUS, stop_mod_threads

    left = stop_mod_threads(MOD_THREADS_WAIT_S)
    if not left:
        return status
    for thread, mod, what in left:
        print(f"terra: mod {mod!r} left thread {thread.name!r} running (started in {what}); "
              "exiting without it", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(HUNG_STATUS)


def _describe_os_error(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}{exc.strerror or exc}"


def main(argv: list[str] | None = None) -> int:
    """Run `terra` with `argv` (default: the process arguments); return the exit status."""
    status = _main(argv)
    if argv is None:  # the real process: threads a mod left running must not keep it alive
        status = _leave_mod_threads(status)
    return status


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
        return 2
    if not getattr(args, "func", None):  # `terra` alone
        names = [n for a in parser._actions if isinstance(a, argparse._SubParsersAction)
                 for n in a.choices]
        print(f"terra: error: no command given (one of: {', '.join(names)}; "
              "`terra --help` describes them)", file=sys.stderr)
        return 2
    previous = {}
    if argv is None:  # the real process, not a test calling main([...])
        for sig in (signal.SIGTERM, signal.SIGHUP):
            previous[sig] = signal.signal(sig, _terminate)
    # "terra sph bench", like argparse's own messages for the same subcommand
    nested = [getattr(args, k, None) for k in ("sph_command", "obj_command", "assets_command")]
    name = " ".join(["terra", args.command, *[str(v) for v in nested if v]])
    try:
        status = args.func(args)
    except UsageError as exc:
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
        return 2
    except TerraError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head and closed early
        sys.stderr.close()
        return 0
    except OSError as exc:  # a file or device the system refused
        print(f"{name}: error: {_describe_os_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if argv is None:  # what the first signal stopped is saved: later ones cannot cut the
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):  # exit short (-2)
                signal.signal(sig, signal.SIG_IGN)
            previous = {}
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return int(status or 0)


if __name__ == "__main__":
    sys.exit(main())
