"""Line splitting shared by the OBJ and MTL readers: BOM, CRLF, comments, continuations."""

from __future__ import annotations

from collections.abc import Iterator

__all__ = ["logical_lines", "split_filenames", "Warnings"]

_WHITE = str.maketrans("\t\v\f\r", "    ")  # every other whitespace reads as a space


def logical_lines(data: bytes) -> Iterator[tuple[int, str]]:
    """Yield (first line number, text) of each non-empty logical line, comments removed.

    A trailing backslash joins a line with the next; BOM and CR are dropped.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    text = data.decode("utf-8", errors="replace")
    if "\n" not in text:
        text = text.replace("\r", "\n")
    text = text.replace("\r\n", "\n").translate(_WHITE)
    pending = ""
    start = 0
    for number, raw in enumerate(text.split("\n"), start=1):
        line = raw
        if not pending:
            start = number
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line = pending + line
        pending = ""
        cut = line.find("#")
        if cut >= 0:
            line = line[:cut]
        line = line.strip()
        if line:
            yield start, line
    if pending.strip():
        yield start, pending.strip()


def split_filenames(rest: str, exists: object = None) -> list[str]:
    """Split a `mtllib` argument into file names; names may contain spaces.

    The whole argument is one name when `exists(name)` says so; otherwise the
    list is cut after every token ending in `.mtl`, and quoted names are kept whole.
    """
    rest = rest.strip()
    if callable(exists) and exists(rest):
        return [rest]
    if '"' in rest:
        parts = [p.strip() for p in rest.split('"')]
        return [p for p in parts if p]
    names: list[str] = []
    current: list[str] = []
    for token in rest.split():
        current.append(token)
        if token.lower().endswith(".mtl"):
            names.append(" ".join(current))
            current = []
    if current:
        names.append(" ".join(current))
    return names


class Warnings:
    """Collects `file:line: message` warnings, keeping at most a few per kind."""

    LIMIT = 5

    def __init__(self) -> None:
        self.items: list[str] = []
        self._counts: dict[str, int] = {}

    def add(self, where: str, message: str, kind: str | None = None) -> None:
        """Record one warning; after `LIMIT` of one kind, only count them."""
        kind = kind or message
        n = self._counts.get(kind, 0) + 1
        self._counts[kind] = n
        if n <= self.LIMIT:
            self.items.append(f"{where}: {message}")

    def finish(self, where: str) -> list[str]:
        """The warnings, plus one line per kind that had more than `LIMIT`."""
        out = list(self.items)
        for kind, n in self._counts.items():
            if n > self.LIMIT:
                out.append(f"{where}: {n - self.LIMIT} more like '{kind}'")
        return out
