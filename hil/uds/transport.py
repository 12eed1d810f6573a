"""ISO-TP (ISO 15765-2) through can-isotp, on an injected clock instead of the wall clock.

can-isotp reads time itself: its :class:`isotp.tools.Timer` calls ``time.perf_counter_ns``
for the flow-control, consecutive-frame and STmin timers, and its rate limiter calls
``time.perf_counter``.  A bench in virtual time must drive those timers from its own clock,
so :class:`IsoTpLink` subclasses can-isotp's thread-free ``TransportLayerLogic`` and replaces
its three timers (where it builds them: ``__init__``, ``load_params`` and the two
``_start_rx_*_timer`` methods) with :class:`ClockTimer` s that read ``now_ns`` (the bench's
clock, in integer ns).  The rate limiter is the only other reader of the wall clock: it is
refused here, and switched off (can-isotp 2.0's RateLimiter enables itself in its constructor
and then reads ``time.perf_counter`` in every ``process()``, whatever ``rate_limit_enable``
says).  Nothing is patched globally: other can-isotp users in the same process (a real-time
tester, a udsoncan client) keep the library's own timers.

The link owns no bus.  Frames addressed to it are handed in with :meth:`IsoTpLink.feed`,
frames it sends go to the ``send`` callable, and :meth:`IsoTpLink.step` runs the state
machines (call it whenever time moves: every bench step, every TCU cycle).  In real time the
same code runs with :class:`hil.clock.RealTimeClock`'s ``now_ns``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

import can
import isotp
from isotp.tools import Timer

from .addressing import UdsAddressing

__all__ = ["ClockTimer", "IsoTpLink", "to_can_message"]

NowNs = Callable[[], int]


def _never_waits(seconds: float) -> None:
    """The links' ``wait_func``: they never wait.  can-isotp calls it only from its threaded
    ``TransportLayer`` (the links use the thread-free ``TransportLayerLogic``), and from its
    parameter check, which calls it once with 1 ms to see that it works: with ``time.sleep``
    that was a real 1 ms sleep for every stack built and every parameter set, 4 ms of wall
    time in every run with the reference TCU, before its first step (issue 27)."""


class ClockTimer(Timer):
    """can-isotp's Timer reading an injected clock (integer ns) instead of perf_counter_ns."""

    def __init__(self, timeout: float, now_ns: NowNs) -> None:
        self._now_ns = now_ns
        super().__init__(timeout)

    def start(self, timeout: float | None = None) -> None:
        if timeout is not None:
            self.set_timeout(timeout)
        self.start_time = self._now_ns()

    def elapsed(self) -> float:
        return self.elapsed_ns() / 1e9

    def elapsed_ns(self) -> int:
        if self.start_time is None:
            return 0
        return self._now_ns() - self.start_time


def to_can_message(msg: isotp.CanMessage) -> can.Message:
    """A can-isotp frame as a python-can frame."""
    return can.Message(
        arbitration_id=msg.arbitration_id,
        data=bytes(msg.data),
        is_extended_id=msg.is_extended_id,
        is_fd=msg.is_fd,
        bitrate_switch=msg.bitrate_switch,
    )


class _Link(isotp.TransportLayerLogic):
    """TransportLayerLogic whose timers read ``now_ns``."""

    def __init__(self, now_ns: NowNs, **kwargs: Any) -> None:
        self._now_ns = now_ns
        super().__init__(**kwargs)

    def load_params(self) -> None:
        if self.params.rate_limit_enable:
            raise ValueError("the ISO-TP rate limiter reads the wall clock; it cannot be enabled")
        super().load_params()
        # RateLimiter enables itself in its constructor whatever rate_limit_enable says, and
        # then reads time.perf_counter on every process(): switch it off
        self.rate_limiter.disable()
        self.timer_rx_fc = ClockTimer(self.timer_rx_fc.timeout / 1e9, self._now_ns)
        self.timer_rx_cf = ClockTimer(self.timer_rx_cf.timeout / 1e9, self._now_ns)
        if not isinstance(self.timer_tx_stmin, ClockTimer):
            self.timer_tx_stmin = ClockTimer(0, self._now_ns)

    def idle(self) -> bool:
        """Nothing to send, receive or time: a :meth:`process` now would do nothing.

        The TCU steps its links every cycle for a tester that talks perhaps once a minute;
        can-isotp's ``process()`` costs tens of microseconds even when idle, so an idle link is
        not processed (its timers run only while a transfer is under way, so none is missed).
        """
        return (
            self.tx_queue.empty()
            and self.tx_state == self.TxState.IDLE
            and self.rx_state == self.RxState.IDLE
            and self.rx_queue.empty()
        )

    # can-isotp 2.0 makes a new Timer each time it starts these two: make ours instead
    def _start_rx_fc_timer(self) -> None:
        self.timer_rx_fc = ClockTimer(
            float(self.params.rx_flowcontrol_timeout) / 1000, self._now_ns
        )
        self.timer_rx_fc.start()

    def _start_rx_cf_timer(self) -> None:
        timeout = float(self.params.rx_consecutive_frame_timeout) / 1000
        self.timer_rx_cf = ClockTimer(timeout, self._now_ns)
        self.timer_rx_cf.start()


class IsoTpLink:
    """One ISO-TP endpoint (physical and functional addressing) on an injected clock.

    ``role`` ``"tester"`` sends requests on the request id (physical) or the functional id and
    receives on the response id; ``"server"`` the other way round (its functional stack only
    receives single frames, as ISO 15765-2 allows).  Frames are padded to ``addressing.dlc``
    bytes with ``addressing.padding``.  ``errors`` collects can-isotp's protocol errors
    (timeouts, unexpected frames) as text.
    """

    def __init__(
        self,
        addressing: UdsAddressing,
        send: Callable[[can.Message], None],
        now_ns: NowNs,
        *,
        role: str = "tester",
        stmin_ms: int = 0,
        blocksize: int = 0,
    ) -> None:
        if role not in ("tester", "server"):
            raise ValueError("role must be 'tester' or 'server'")
        self.addressing = addressing
        self.role = role
        self._send = send
        mode = (
            isotp.AddressingMode.Normal_29bits
            if addressing.extended_id
            else isotp.AddressingMode.Normal_11bits
        )
        if role == "tester":
            physical = isotp.Address(mode, txid=addressing.request_id, rxid=addressing.response_id)
            functional = isotp.Address(
                mode, txid=addressing.functional_id, rxid=addressing.response_id
            )
        else:
            physical = isotp.Address(mode, txid=addressing.response_id, rxid=addressing.request_id)
            functional = isotp.Address(
                mode, txid=addressing.response_id, rxid=addressing.functional_id
            )
        params = {
            "stmin": stmin_ms,
            "blocksize": blocksize,
            "tx_data_length": addressing.dlc,
            "tx_data_min_length": addressing.dlc if addressing.padding is not None else None,
            "tx_padding": addressing.padding,
            "max_frame_size": 4095,
            "can_fd": False,
            "blocking_send": False,
            "rate_limit_enable": False,
            "wait_func": _never_waits,
        }
        self.errors: list[str] = []
        a = addressing
        tester = role == "tester"
        self.rx_ids: frozenset[int] = frozenset(
            {a.response_id} if tester else {a.request_id, a.functional_id}
        )
        """The CAN ids this endpoint takes in."""
        self._idle = True
        """Nothing fed, queued or under way since a :meth:`step` found both stacks idle: the
        next step has nothing to do (a link waits for a tester that talks perhaps once a
        minute)."""
        self._rx_physical: deque[isotp.CanMessage] = deque()
        self._rx_functional: deque[isotp.CanMessage] = deque()
        self._physical = _Link(
            now_ns,
            rxfn=self._rx_physical_fn,
            txfn=self._tx,
            address=physical,
            error_handler=self._error,
            params=params,
        )
        self._functional = _Link(
            now_ns,
            rxfn=self._rx_functional_fn,
            txfn=self._tx,
            address=functional,
            error_handler=self._error,
            params=params,
        )

    # ------------------------------------------------------------------ frames in and out
    def feed(self, msg: can.Message) -> bool:
        """Hand in a received frame; False (and ignored) if it is not for this endpoint."""
        if msg.arbitration_id not in self.rx_ids:  # most frames on a shared bus: not ours
            return False
        if msg.is_error_frame or msg.is_remote_frame:
            return False
        if msg.is_extended_id != self.addressing.extended_id:
            return False
        frame = isotp.CanMessage(
            arbitration_id=msg.arbitration_id,
            data=bytes(msg.data),
            dlc=len(msg.data),
            extended_id=msg.is_extended_id,
            is_fd=msg.is_fd,
        )
        self._idle = False
        if self.role == "server" and msg.arbitration_id == self.addressing.functional_id:
            self._rx_functional.append(frame)
            return True
        self._rx_physical.append(frame)
        return True

    def _rx_physical_fn(self, timeout: float = 0.0) -> isotp.CanMessage | None:
        return self._rx_physical.popleft() if self._rx_physical else None

    def _rx_functional_fn(self, timeout: float = 0.0) -> isotp.CanMessage | None:
        return self._rx_functional.popleft() if self._rx_functional else None

    def _tx(self, msg: isotp.CanMessage) -> None:
        self._send(to_can_message(msg))

    def _error(self, error: Exception) -> None:
        self.errors.append(f"{type(error).__name__}: {error}")

    # ------------------------------------------------------------------ payloads
    def send(self, payload: bytes, *, functional: bool = False) -> None:
        """Queue one PDU (a UDS request or response); frames leave on the next :meth:`step`."""
        if functional:
            if self.role != "tester":
                raise ValueError("only a tester sends functionally addressed requests")
            self._functional.send(payload)
        else:
            self._physical.send(payload)
        self._idle = False

    @property
    def idle(self) -> bool:
        """Nothing to send, receive or time: :meth:`step` would do nothing, :attr:`busy` is
        False."""
        return self._idle

    def step(self) -> list[tuple[bytes, bool]]:
        """Run the ISO-TP state machines once; the PDUs completed, as (payload, functional)."""
        out: list[tuple[bytes, bool]] = []
        if self._idle:
            return out
        physical_idle = not self._rx_physical and self._physical.idle()
        functional_idle = not self._rx_functional and self._functional.idle()
        if not physical_idle:
            self._physical.process()
        if not functional_idle:
            self._functional.process()
        while (pdu := self._functional.recv()) is not None:
            out.append((bytes(pdu), True))
        while (pdu := self._physical.recv()) is not None:
            out.append((bytes(pdu), False))
        self._idle = (
            not self._rx_physical
            and not self._rx_functional
            and self._physical.idle()
            and self._functional.idle()
        )
        return out

    @property
    def busy(self) -> bool:
        """A PDU is being sent or received."""
        if self._idle:
            return False
        return (
            self._physical.transmitting()
            or self._functional.transmitting()
            or self._physical.is_rx_active()
        )

    def reset(self) -> None:
        self._physical.reset()
        self._functional.reset()
        self._rx_physical.clear()
        self._rx_functional.clear()
        self._idle = False  # the next step finds out
