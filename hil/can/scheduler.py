"""Which periodic messages are due at a tick: a deterministic transmit schedule.

Each message is first due at its offset and then every cycle on a fixed grid
(``offset + k * cycle``).  :meth:`PeriodicScheduler.due` returns the messages due at or before a
tick, ordered by due time and then frame id, and moves each to its next grid point after the
tick: a late tick sends each message once, never a burst of catch-up frames, and keeps the
phase.  A cycle override (the "change cycle time" fault) takes effect from the last
transmission: the next frame is due one new cycle after it (or now, if that is already past).

Offsets: :func:`zero_offsets` sends every message at t = 0; :func:`spread_offsets` gives the
i-th message (in frame-id order) the offset ``(i * step_ns) % cycle``, so messages of one cycle
are spread over consecutive steps instead of all leaving in the same step.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from hil.can.codec import MessageCodec

__all__ = ["PeriodicMessage", "PeriodicScheduler", "spread_offsets", "zero_offsets"]


@dataclass(frozen=True)
class PeriodicMessage:
    """A message sent every ``cycle_ns``, first at ``offset_ns``."""

    frame_id: int
    cycle_ns: int
    offset_ns: int = 0

    def __post_init__(self) -> None:
        if self.cycle_ns <= 0:
            raise ValueError(f"frame 0x{self.frame_id:X}: cycle must be positive")
        if self.offset_ns < 0:
            raise ValueError(f"frame 0x{self.frame_id:X}: offset must be >= 0")


def _cyclic(codecs: Iterable[MessageCodec]) -> list[MessageCodec]:
    return sorted((c for c in codecs if c.cycle_time_ms), key=lambda c: c.frame_id)


def zero_offsets(codecs: Iterable[MessageCodec]) -> list[PeriodicMessage]:
    """Every cyclic message (``cycle_time_ms`` set) first due at t = 0."""
    return [
        PeriodicMessage(c.frame_id, int(c.cycle_time_ms or 0) * 1_000_000) for c in _cyclic(codecs)
    ]


def spread_offsets(codecs: Iterable[MessageCodec], step_ns: int) -> list[PeriodicMessage]:
    """Cyclic messages with offsets ``(i * step_ns) % cycle`` (i: position in frame-id order)."""
    out = []
    for i, c in enumerate(_cyclic(codecs)):
        cycle = int(c.cycle_time_ms or 0) * 1_000_000
        out.append(PeriodicMessage(c.frame_id, cycle, (i * step_ns) % cycle))
    return out


class PeriodicScheduler:
    """Due times of periodic messages (rules in the module docstring)."""

    def __init__(self, messages: Iterable[PeriodicMessage]) -> None:
        self._base: dict[int, int] = {}
        self._cycle: dict[int, int] = {}
        self._next: dict[int, int] = {}
        self._last: dict[int, int | None] = {}
        for m in messages:
            if m.frame_id in self._base:
                raise ValueError(f"frame 0x{m.frame_id:X} scheduled twice")
            self._base[m.frame_id] = m.cycle_ns
            self._cycle[m.frame_id] = m.cycle_ns
            self._next[m.frame_id] = m.offset_ns
            self._last[m.frame_id] = None
        self._earliest = min(self._next.values(), default=None)

    def __repr__(self) -> str:
        return f"PeriodicScheduler({len(self._base)} messages)"

    @property
    def frame_ids(self) -> tuple[int, ...]:
        return tuple(self._base)

    def next_due_ns(self, frame_id: int | None = None) -> int | None:
        """When ``frame_id`` (or, without it, the earliest message) is next due."""
        if frame_id is None:
            return self._earliest
        return self._next[frame_id]

    def cycle_ns(self, frame_id: int) -> int:
        return self._cycle[frame_id]

    def set_cycle(self, frame_id: int, cycle_ns: int | None, *, now_ns: int | None = None) -> None:
        """Override the cycle of ``frame_id`` (None restores its own).

        The next frame is due one new cycle after the last one sent (or at its offset if none
        was sent yet), but not before ``now_ns`` when given: a shorter cycle then starts its
        grid at ``now_ns`` instead of sending a late frame right before an on-time one.
        """
        base = self._base[frame_id]
        cycle = base if cycle_ns is None else cycle_ns
        if cycle <= 0:
            raise ValueError(f"frame 0x{frame_id:X}: cycle must be positive")
        self._cycle[frame_id] = cycle
        last = self._last[frame_id]
        if last is not None:
            nxt = last + cycle
            self._next[frame_id] = nxt if now_ns is None else max(nxt, now_ns)
        self._earliest = min(self._next.values(), default=None)

    def due(self, now_ns: int) -> Sequence[int]:
        """Frame ids due at or before ``now_ns``, by due time then frame id; marks them sent."""
        earliest = self._earliest
        if earliest is None or now_ns < earliest:
            return ()
        nxt = self._next
        due = sorted((t, fid) for fid, t in nxt.items() if t <= now_ns)
        for t, fid in due:
            cycle = self._cycle[fid]
            self._last[fid] = t
            nxt[fid] = t + cycle * (1 + (now_ns - t) // cycle)
        self._earliest = min(nxt.values())
        return [fid for _, fid in due]
