"""python-can buses and a clock backed by a :class:`~hil.sil.client.LockstepClient`.

They let a TCU written against python-can and the :class:`hil.clock.Clock` protocol (the
reference :class:`hil.tcu.node.TcuNode`) run in lock-step with no change to its code: its
``recv(0)`` takes the frames the bench granted with the current step, its ``send`` queues a frame
for the step's DONE, and the clock's :meth:`LockstepClock.wait_until` is where time moves, by
finishing steps until the bench grants one at or after the deadline.
"""

from __future__ import annotations

import logging
import threading
from typing import Any

import can

from .client import LockstepClient
from .messages import to_can_message

__all__ = ["LockstepBus", "LockstepClock"]

_RECV_LOG = logging.getLogger("can.bus")  # the logger BusABC.recv writes to


class LockstepBus(can.BusABC):
    """One bus of a lock-step session as a python-can bus.

    ``recv`` never waits (time does not move inside a step): with no frame left in this step it
    returns None whatever the timeout.  ``send`` stamps the frame with the step's time.
    """

    def __init__(self, client: LockstepClient, bus: str, **kwargs: Any) -> None:
        if bus not in client.buses:
            raise ValueError(f"bus {bus!r} is not one of the session's {client.buses}")
        self._client = client
        self._bus = bus
        self.channel_info = f"lock-step {bus} on {client.address}"
        super().__init__(channel=bus, **kwargs)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """The next frame of the step, at once.  With no filter set and python-can's receive
        logging off, ``BusABC.recv`` would only hand on what :meth:`_recv_internal` gives
        (after its timeout arithmetic and a logging call per frame, a third of the TCU's
        receive path in a lock-step run), so it is skipped, as :class:`hil.can.inprocess.
        InProcessBus` skips it; otherwise ``BusABC.recv`` filters and logs as for any bus."""
        if self._filters is None and not _RECV_LOG.isEnabledFor(self.RECV_LOGGING_LEVEL):
            return self._recv_internal(timeout)[0]
        return super().recv(timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        frame = self._client.recv(self._bus)
        if frame is None:
            return None, False
        msg = to_can_message(frame)
        msg.channel = self._bus
        return msg, False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        try:
            self._client.send(
                self._bus,
                msg.arbitration_id,
                msg.data,
                extended=msg.is_extended_id,
                fd=msg.is_fd,
                brs=msg.bitrate_switch,
            )
        except (RuntimeError, ValueError) as exc:
            raise can.CanOperationError(str(exc)) from None


class LockstepClock:
    """The session's virtual time as a :class:`hil.clock.Clock`.

    ``wait_until(deadline)`` finishes the current step (DONE) and waits for grants until one is
    at or after ``deadline``; when the bench shuts the run down it sets ``stop`` and returns.
    """

    is_virtual = True

    def __init__(self, client: LockstepClient, stop: threading.Event) -> None:
        self._client = client
        self._stop = stop

    def now_ns(self) -> int:
        return self._client.now_ns

    def wait_until(self, deadline_ns: int) -> int:
        client = self._client
        while client.now_ns < deadline_ns and not self._stop.is_set():
            if not client.next_step():
                self._stop.set()
        return 0
