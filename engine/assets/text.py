"""Line splitting shared by the OBJ and MTL readers: BOM, CRLF, comments, continuations."""

from __future__ import annotations

import re
from collections.abc import Iterator

from .model import ObjError

__all__ = ["check_text", "excerpt", "keyword_of", "logical_lines", "split_filenames", "Warnings"]

_WHITE = str.maketrans("\t\v\f\r", "    ")  # every other whitespace reads as a space
MAX_LINE = 16 << 20  # characters in one logical line (a face of a million corners fits)
_KEYWORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,23}")  # what an OBJ or MTL statement starts with


def _too_long(start: int, length: int) -> Exception:
    return ObjError(f"line {start}: a logical line of {length} characters is longer than the "
                    f"{MAX_LINE} limit")


def check_text(data: bytes, label: str, kind: str) -> None:
    """Refuse UTF-16/32 and binary data, and text that is not UTF-8, with one error."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in data:
        raise ObjError(f"{label}: not a text {kind} file (unsupported encoding: UTF-16 or "
                       "binary data)")
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ObjError(f"{label}: unsupported encoding (not UTF-8 text: byte {exc.start} is "
                       f"invalid)") from None


def keyword_of(word: str) -> str | None:
    """`word` quoted if it could be an OBJ or MTL keyword, else None.

    Messages show a line's first word only when it looks like syntax: a file that is not
    OBJ or MTL at all (a system file named by `mtllib`) must not be echoed line by line.
    """
    return f"'{word}'" if _KEYWORD.fullmatch(word) else None


def excerpt(text: str, limit: int = 40) -> str:
    """A short, printable excerpt of a name or value from a file, for messages."""
    clean = "".join(c if c.isprintable() else "?" for c in text[:limit])
    return clean + ("..." if len(text) > limit else "")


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
            if len(pending) > MAX_LINE:
                raise _too_long(start, len(pending))
            continue
        line = pending + line
        pending = ""
        if len(line) > MAX_LINE:
            raise _too_long(start, len(line))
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
    """Collects `file:line: message` warnings: a few per kind, a bounded number in all.

    At most `LIMIT` of one kind and `TOTAL` in all are kept; the rest are only counted.
    `finish` adds a summary line for each of the first `SUMMARIES` kinds that had more,
    then one line for everything else not shown -- so a junk file costs a few dozen
    lines, never millions.
    """

    LIMIT = 5
    TOTAL = 50
    SUMMARIES = 10

    def __init__(self) -> None:
        self.items: list[str] = []
        self._counts: dict[str, int] = {}
        self._shown: dict[str, int] = {}
        self._uncounted = 0  # warnings of kinds past the first TOTAL distinct ones

    def add(self, where: str, message: str, kind: str | None = None) -> None:
        """Record one warning; past the per-kind or total limit, only count it."""
        kind = (kind or message)[:80]
        if kind not in self._counts and len(self._counts) >= self.TOTAL:
            self._uncounted += 1
            return
        n = self._counts[kind] = self._counts.get(kind, 0) + 1
        if n <= self.LIMIT and len(self.items) < self.TOTAL:
            self.items.append(f"{where}: {message[:200]}")
            self._shown[kind] = self._shown.get(kind, 0) + 1

    @property
    def total(self) -> int:
        """Every warning added, shown or not."""
        return sum(self._counts.values()) + self._uncounted

    def finish(self, where: str) -> list[str]:
        """The kept warnings, a summary line per kind with more (a few), one line for the rest."""
        out = list(self.items)
        rest = self.total - len(self.items)
        summaries = 0
        for kind, n in self._counts.items():
            more = n - self._shown.get(kind, 0)
            if more > 0 and n > self.LIMIT and summaries < self.SUMMARIES:
                out.append(f"{where}: {more} more like '{kind}'")
                rest -= more
                summaries += 1
        if rest > 0:
            out.append(f"{where}: {rest} more warnings not shown")
        return out
