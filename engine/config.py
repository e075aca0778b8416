"""The app's configuration: plain data from the command line and config files, read typed.

`Config` is a dict of str keys; a feature reads its entries with `number`, `integer`,
`flag`, `text` and `optional_text`, which return the default for a missing (or None) entry and raise
`ConfigError` naming the key for a value of the wrong kind.
"""

from __future__ import annotations

import math

from engine.errors import TerraError
from engine.numbers import parse_float

__all__ = ["Config", "ConfigError"]


class ConfigError(TerraError):
    """A config entry is missing or holds the wrong kind of value; the message names it."""


def _as_float(value: object) -> float:
    """A number or a numeric string (the one number grammar) as a float; nan otherwise."""
    if isinstance(value, str):
        try:
            return parse_float(value.strip(), nonfinite=True)
        except ValueError:
            return math.nan
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return math.nan


class Config(dict[str, object]):
    """Configuration entries by key, with typed reads."""

    def _raw(self, key: str, default: object) -> object:
        value = self.get(key)
        if value is None:
            if default is None:
                raise ConfigError(f"config {key!r} is missing")
            return default
        return value

    def number(self, key: str, default: float | None = None) -> float:
        """Entry `key` as a finite float (an int or a numeric string converts)."""
        value = self._raw(key, default)
        out = _as_float(value)
        if not math.isfinite(out):
            raise ConfigError(f"config {key!r}: expected a number, got {value!r}")
        return out

    def integer(self, key: str, default: int | None = None) -> int:
        """Entry `key` as an int (an integral float or an integer string converts)."""
        value = self._raw(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise ConfigError(f"config {key!r}: expected an integer, got {value!r}")
        out = value if isinstance(value, int) else _as_float(value)
        if isinstance(out, float) and not out.is_integer():
            raise ConfigError(f"config {key!r}: expected an integer, got {value!r}")
        return int(out)

    def flag(self, key: str, default: bool | None = None) -> bool:
        """Entry `key` as a bool (true/false, yes/no, on/off, 1/0 as strings too)."""
        value = self._raw(key, default)
        if isinstance(value, bool):
            return value
        text = str(value).strip().lower()
        if text in ("1", "true", "yes", "on"):
            return True
        if text in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"config {key!r}: expected true or false, got {value!r}")

    def optional_text(self, key: str) -> str | None:
        """Entry `key` as a string, None when it is missing or None."""
        return None if self.get(key) is None else self.text(key)

    def text(self, key: str, default: str | None = None) -> str:
        """Entry `key` as a string (numbers are not converted)."""
        value = self._raw(key, default)
        if not isinstance(value, str):
            raise ConfigError(f"config {key!r}: expected a string, got {value!r}")
        return value
