"""The full list of a run's supervision events, streamed to a file while the run goes on.

:class:`EventSpool` is an :class:`~hil.can.event_log.EventLog` sink: it appends each event as
one CSV row to a file (buffered, so memory stays a few KiB whatever the number of events) and
:func:`read_spool` gives the events back, in the order they were written, one at a time.  The
runner keeps the spool inside the run's staging folder and turns it into ``events.csv`` when the
reports are written (the staging folder is renamed into place only once complete, so a spool
is never part of a finished run folder).

Spool format (private to this module; ``events.csv`` is the public file): UTF-8 CSV, no header,
one row per event: ``time_ns`` (integer), ``bus``, ``message``, ``valid`` (``0``/``1``),
``reason``.  CSV quoting keeps any text (a refused send's error may hold commas or newlines).
"""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from hil.can.supervision import SupervisionEvent

__all__ = ["EventSpool", "read_spool"]


class EventSpool:
    """Appends every event it is given to ``path`` (created, or truncated); :meth:`close` it."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.written = 0
        self._file: IO[str] | None = self.path.open("w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file, lineterminator="\n")

    def __repr__(self) -> str:
        return f"EventSpool({str(self.path)!r}, {self.written} events)"

    def __call__(self, event: SupervisionEvent) -> None:
        """Write ``event`` (the sink interface)."""
        if self._file is None:
            raise ValueError(f"{self.path}: the event spool is closed")
        reason = getattr(event.reason, "value", event.reason)
        self._writer.writerow(
            (event.time_ns, event.bus, event.message, int(event.valid), str(reason))
        )
        self.written += 1

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._file is not None:
            file, self._file = self._file, None
            file.close()

    def __enter__(self) -> EventSpool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_spool(path: Path) -> Iterator[SupervisionEvent]:
    """The events of the spool at ``path``, oldest first, read as they are consumed."""
    with Path(path).open(newline="", encoding="utf-8") as f:
        for time_ns, bus, message, valid, reason in csv.reader(f):
            yield SupervisionEvent(int(time_ns), bus, message, valid == "1", reason)
