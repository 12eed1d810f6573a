"""Timing faults: frames held back by a ``delay`` (either direction) and ``flood`` frames.

A delay never reorders a message's frames: while frames of a message are held, a fresh one
waits behind them (also once the fault has ended), so its counters stay in sequence.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Mapping, Sequence

import can

from hil.bench.config import NS
from hil.can.codec import MessageCodec
from hil.faults import CanFault

__all__ = ["DelayLine", "Flooder"]

_Held = tuple[int, bool, bool, bool, bytes]
"""A held frame: (id, extended, FD, bit-rate switch, payload)."""
Deliver = Callable[[str, can.Message, int], None]
"""Hands a received frame whose delay is over to the receive path: (bus, frame, t_ns)."""


class DelayLine:
    """Frames held until they are due, sent (transmit side) or delivered (receive side) then.

    ``queues`` and ``heap`` are read by the transmit and receive paths to skip this module
    entirely while nothing is held (empty: falsy); both are only ever changed in place.  A held
    frame keeps everything it is sent or delivered with: its id (a contained PDU's, on the
    receive side), id kind, FD and bit-rate-switch flags and payload.
    """

    def __init__(self, send: Callable[..., None]) -> None:
        self.heap: list[tuple[int, int, str, int, bool, _Held]] = []
        self.seq = 0
        """Frames ever held: a caller compares it before and after a fault to tell a frame
        delayed from one dropped."""
        self.queues: dict[tuple[str, int, bool], list[int]] = {}
        """Per message (bus, key, rx) with frames still held by a delay: [count, last due ns]."""
        self._send = send
        self.deliver: Deliver | None = None
        """The receive path's entry for a frame whose delay is over (set by the bench)."""

    @staticmethod
    def key(source: can.Message | MessageCodec) -> int:
        """The message a frame belongs to: a received frame (or contained PDU) by its id, a
        sent one by its codec (a contained PDU: its own, not its container's)."""
        if isinstance(source, can.Message):
            return source.arbitration_id | (source.is_extended_id << 31) | (source.is_fd << 32)
        return source.key | (source.is_fd << 32)

    def held_back(self, bus: str, source: can.Message | MessageCodec, *, rx: bool) -> bool:
        """Whether frames of this message are still held by a delay (a fresh one waits)."""
        return (bus, self.key(source), rx) in self.queues

    def hold_sent(self, due_ns: int, bus: str, codec: MessageCodec, payload: bytes) -> None:
        """Hold a frame of ``codec`` the bench sends until ``due_ns`` (see :meth:`_hold`)."""
        frame = (codec.frame_id, codec.is_extended, codec.is_fd, codec.brs, payload)
        self._hold(due_ns, bus, self.key(codec), False, frame)

    def hold_received(self, due_ns: int, bus: str, msg: can.Message, payload: bytes) -> None:
        """Hold a received frame (or contained PDU) ``msg``, with ``payload`` as its data."""
        frame = (
            msg.arbitration_id,
            msg.is_extended_id,
            msg.is_fd,
            msg.bitrate_switch,
            payload,
        )
        self._hold(due_ns, bus, self.key(msg), True, frame)

    def _hold(self, due_ns: int, bus: str, key: int, rx: bool, frame: _Held) -> None:
        """Hold a frame until ``due_ns``, and never ahead of a frame of the same message held
        before it: when a delay ends (or shrinks), the fresh frames queue behind the delayed
        ones and leave with the last of them, in order, rather than overtake them."""
        queue = self.queues.get((bus, key, rx))
        if queue is None:
            self.queues[(bus, key, rx)] = [1, due_ns]
        else:
            queue[0] += 1
            due_ns = queue[1] = max(due_ns, queue[1])
        self.seq += 1
        heapq.heappush(self.heap, (due_ns, self.seq, bus, key, rx, frame))

    def release(self, t_ns: int) -> None:
        """Send or deliver every held frame due by ``t_ns``, in due order."""
        heap = self.heap
        while heap and heap[0][0] <= t_ns:
            _, _, bus, key, rx, (frame_id, extended, fd, brs, payload) = heapq.heappop(heap)
            queue = self.queues[(bus, key, rx)]
            queue[0] -= 1
            if not queue[0]:
                del self.queues[(bus, key, rx)]
            if rx:
                assert self.deliver is not None  # wired by the bench
                msg = can.Message(
                    arbitration_id=frame_id,
                    data=payload,
                    is_extended_id=extended,
                    is_fd=fd,
                    bitrate_switch=brs,
                    check=False,  # a contained PDU's id is no CAN id (bit 40 set)
                )
                self.deliver(bus, msg, t_ns)
            else:
                self._send(bus, frame_id, extended, payload, t_ns, fd=fd, brs=brs)


class Flooder:
    """``flood`` faults: frames of one id on a bus at a rate of their own, whether or not a
    message is due.  ``floods`` (in place) holds the active ones: empty, nothing to do."""

    def __init__(self, send: Callable[..., None]) -> None:
        self._send = send
        self.floods: list[tuple[str, CanFault]] = []
        self._next: dict[int, int] = {}

    def set_active(self, bus_faults: Mapping[str, Sequence[CanFault]]) -> None:
        """The bus-wide faults now active, by bus (the floods among them act)."""
        self.floods[:] = [
            (bus, f)
            for bus, faults in bus_faults.items()
            for f in faults
            if f.kind == "flood" and f.rate_hz > 0
        ]

    def flood(self, t_ns: int) -> None:
        for bus, f in self.floods:
            key = id(f)
            period = int(NS / f.rate_hz)
            nxt = self._next.setdefault(key, t_ns)
            while nxt <= t_ns:
                self._send(bus, f.frame_id, f.frame_id > 0x7FF, bytes(8), t_ns, fd=False)
                nxt += period
            self._next[key] = nxt
