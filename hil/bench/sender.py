"""The one way a frame leaves the bench: counted, logged, remembered for echo matching.

Periodic messages, delayed frames, floods, UDS requests and the ignition frames all go through
:meth:`FrameSender.send`, so a silenced channel, a refused send and the log treat them alike.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import can

from hil.bench.config import NS
from hil.can.event_log import SEND_FAILED, EventLog
from hil.can.frame import Frame
from hil.can.supervision import SupervisionEvent
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder

__all__ = ["ChannelCounts", "FrameSender"]


@dataclass
class ChannelCounts:
    """Frames per channel, by what became of them (``summary.json``'s ``frames``)."""

    sent: int = 0
    received: int = 0
    logged: int = 0
    rejected: int = 0
    dropped_by_fault: int = 0
    diagnostic: int = 0
    """Received UDS frames (the diagnostics response id): logged, handed to the tester, never
    supervised or counted as rejected."""
    own_echoes: int = 0
    """Frames the bench sent that its own channel handed back (udp_multicast loops every frame
    back to its sender); neither logged again nor supervised."""
    foreign: int = 0
    """Frames of one of the bench's own ids that are not its echoes: another sender of the
    bench's messages (a spoofer); counted in ``received`` and logged, never supervised."""

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class FrameSender:
    """Sends frames on the bench's open buses.

    ``silenced`` (set by the fault schedule) names the channels a ``silence`` fault holds; a
    frame for one of them is counted as dropped by the fault.
    """

    def __init__(
        self,
        buses: Mapping[str, can.BusABC],
        counts: Mapping[str, ChannelCounts],
        event_log: EventLog,
        recorder: CanRecorder | Mf4Recorder | None,
        echoes: Mapping[str, deque[tuple[int, bytes]]],
    ) -> None:
        self._buses = buses
        self._counts = counts
        self._event_log = event_log
        self._recorder = recorder
        self._echoes = echoes
        self.silenced: frozenset[str] = frozenset()

    def send(
        self,
        bus: str,
        frame_id: int,
        extended: bool,
        payload: bytes,
        t_ns: int,
        *,
        fd: bool,
        brs: bool | None = None,
    ) -> None:
        """Send one frame now (FD frames switch bitrate unless ``brs`` is False)."""
        if bus in self.silenced:
            self._counts[bus].dropped_by_fault += 1
            return
        msg = Frame.data_frame(
            frame_id,
            payload,
            is_extended_id=extended,
            is_fd=fd,
            bitrate_switch=fd and brs is not False,
            timestamp=t_ns / NS,
        )
        try:
            self._buses[bus].send(msg)
        except can.CanError as exc:
            # A real channel can refuse a frame (bus-off, full queue): count it, keep the bench up.
            self._counts[bus].dropped_by_fault += 1
            self._event_log.add(
                SupervisionEvent(
                    time_ns=t_ns,
                    bus=bus,
                    message=f"0x{frame_id:X}",
                    valid=False,
                    reason=f"{SEND_FAILED}: {exc}",
                )
            )
            return
        counts = self._counts[bus]
        counts.sent += 1
        echoes = self._echoes.get(bus)
        if echoes is not None:
            echoes.append((frame_id, payload))
        if self._recorder is not None:
            self._recorder.log(msg, bus, False, t_ns)
            counts.logged += 1
