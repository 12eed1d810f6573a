"""The run's signal trace: a CSV written row by row as the run goes (nothing kept in memory).

One ``%``-format per row (10 significant digits, ``nan`` for unknown values) keeps the cost at
a few microseconds for fifty columns; it formats straight to bytes into a binary file (the
same ASCII a text file would get, without a text layer encoding every row).  The time column
is printed from the integer bench time, so two virtual runs give identical files.  The file is
flushed every ``flush_interval_ns`` of bench time, so a crashed run still leaves its trace up to
then (in the temporary folder).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

__all__ = ["TraceWriter"]


class TraceWriter:
    """``time_s`` and ``columns``; :meth:`write` one row of floats in column order."""

    def __init__(
        self, path: Path, columns: Sequence[str], *, flush_interval_ns: int = 100_000_000
    ) -> None:
        if len(set(columns)) != len(columns) or "time_s" in columns:
            raise ValueError("columns must be distinct names other than 'time_s'")
        self.path = Path(path)
        self.columns = tuple(columns)
        self.rows = 0
        self._format = b"%d.%09d," + b",".join([b"%.10g"] * len(self.columns)) + b"\n"
        self._flush_interval_ns = flush_interval_ns
        self._next_flush_ns = flush_interval_ns
        self._file = self.path.open("wb")
        self._file.write((",".join(("time_s", *self.columns)) + "\n").encode("utf-8"))

    def write(self, t_ns: int, values: Sequence[float]) -> None:
        seconds, ns = divmod(t_ns, 1_000_000_000)
        self._file.write(self._format % (seconds, ns, *values))
        self.rows += 1
        if t_ns >= self._next_flush_ns:
            self._file.flush()
            self._next_flush_ns = t_ns + self._flush_interval_ns

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
