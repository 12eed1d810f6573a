"""Reading the files a user hands the bench (scenarios, DBCs, maps, calibrations), defensively.

A scenario and everything it names are data from anywhere, so reading one must neither hang nor
exhaust memory nor leak other files into an error line:

* only regular files are read: a FIFO would block forever and ``/dev/zero`` never ends, so
  anything else (FIFO, device, socket, directory) is refused without reading a byte (the file
  is opened non-blocking, then checked with ``fstat``);
* at most :data:`MAX_INPUT_BYTES` (16 MiB) per file, checked before reading;
* at most the file's own size is read: pseudo-files such as ``/proc/self/environ`` report 0
  bytes and so read as empty, and the process environment never reaches a parser, let alone
  an error message.

Every problem is one line naming the file, as the error type the caller asks for.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from hil.errors import ConfigError

__all__ = [
    "EXCERPT_CHARS",
    "MAX_INPUT_BYTES",
    "excerpt",
    "file_kind",
    "read_input_bytes",
    "read_input_text",
]

MAX_INPUT_BYTES = 16 * 1024 * 1024
"""The largest input file the bench reads (scenario, DBC, signal map, TCU map, calibration)."""

EXCERPT_CHARS = 40
"""An error line quotes at most this many characters of what the user wrote."""

_KINDS = (
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISDIR, "a directory"),
)


def file_kind(mode: int) -> str:
    """What a file that is not a regular one is (``"a FIFO"``), from its ``st_mode``."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a plain file"


def read_input_bytes(
    path: Path | str,
    *,
    what: str = "file",
    error: type[ConfigError] = ConfigError,
    limit: int = MAX_INPUT_BYTES,
    missing: str = "no such file",
) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit``); ``error`` otherwise
    (``"<path>: <missing>"`` when there is no such file)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(
                f"{path}: cannot read the {what}: {file_kind(info.st_mode)}, not a regular file"
            )
        if info.st_size > limit:
            raise error(
                f"{path}: the {what} is {info.st_size:,} bytes; the limit is {limit:,} bytes"
            )
        chunks: list[bytes] = []
        remaining = info.st_size  # a pseudo-file (/proc) says 0: nothing of it is read
        while remaining > 0:
            chunk = os.read(fd, min(remaining, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            remaining -= len(chunk)
        return b"".join(chunks)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def read_input_text(
    path: Path | str,
    *,
    what: str = "file",
    error: type[ConfigError] = ConfigError,
    encoding: str = "utf-8",
    limit: int = MAX_INPUT_BYTES,
    missing: str = "no such file",
) -> str:
    """:func:`read_input_bytes` decoded; text that is not ``encoding`` is ``error``."""
    data = read_input_bytes(path, what=what, error=error, limit=limit, missing=missing)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(f"{path}: line {line}: not {encoding.upper()} text ({exc.reason})") from None


def excerpt(text: str, limit: int = EXCERPT_CHARS) -> str:
    """At most ``limit`` characters of ``text`` for an error line: what does not print (control
    characters, lone surrogates) escaped, the rest cut with an ellipsis."""
    text = text[: limit * 4].encode("utf-8", "backslashreplace").decode("utf-8")
    text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)
    return text if len(text) <= limit else text[: limit - 1] + "…"
