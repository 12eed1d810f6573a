"""The bench's UDS tester: requests out, responses in, every exchange recorded, on a clock.

:class:`UdsTester` runs one request at a time (UDS is half duplex per tester), as a queue of
:class:`Exchange` s.  Requests are built by the caller with udsoncan's service classes
(:mod:`hil.uds.requests`) or given as raw bytes; responses are kept as bytes (the checks parse
them with ``udsoncan.Response.from_payload``, :mod:`hil.scenario.uds_checks`).  Time comes
from ``now_ns`` and frames from :meth:`UdsTester.on_frame`, so the tester never reads the wall
clock and runs the same in virtual time (stepped by the bench) and in real time.

Timing, per exchange (definitions used by the reports and the ``timing: p2`` check):

* ``sent_ns``: the request's last frame left (single frame: when it was sent);
* ``latency_ms``: from ``sent_ns`` to the first frame of the first response (P2 is measured
  this way in ISO 14229-2);
* ``final_latency_ms``: from the last 0x78 (responsePending) to the first frame of the final
  response (bounded by P2*); equal to ``latency_ms`` without a 0x78.

The tester gives up waiting after ``timeout_ms`` (first response) or ``pending_timeout_ms``
(after a 0x78): outcome ``timeout``.  A request with the suppress-positive-response bit waits
``suppressed_wait_ms`` for a negative response; a functional one with it expects nothing.
Tester present (3E 80, functional) goes out every ``tester_present_ms`` while switched on.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import can
from udsoncan import Response

from .addressing import UdsAddressing, functional_too_long
from .transport import IsoTpLink

__all__ = ["Exchange", "TesterTiming", "UdsTester", "nrc_name"]

NowNs = Callable[[], int]

_TESTER_PRESENT_SUPPRESSED = bytes((0x3E, 0x80))
_SUBFUNCTION_SERVICES = frozenset({0x10, 0x11, 0x3E, 0x19, 0x85, 0x28, 0x27, 0x31})


def nrc_name(code: int) -> str:
    """``0x31`` -> ``"requestOutOfRange"`` (udsoncan's name, first letter lowered)."""
    name = Response.Code.get_name(code) or f"0x{code:02X}"
    return name[:1].lower() + name[1:] if name else name


@dataclass(frozen=True)
class TesterTiming:
    timeout_ms: float = 1000.0
    pending_timeout_ms: float = 6000.0
    suppressed_wait_ms: float = 100.0
    tester_present_ms: float = 2000.0


@dataclass
class Exchange:
    """One request and what came back (times in bench ns)."""

    label: str
    request: bytes
    functional: bool = False
    expect: str = "response"
    """``response``; ``maybe_negative`` (suppress-positive bit: only an NRC may come);
    ``nothing`` (functional with the bit)."""
    queued_ns: int = 0
    sent_ns: int | None = None
    responses: list[tuple[int, bytes]] = field(default_factory=list)
    """Every response PDU (0x78 included) with the time its first frame arrived."""
    done_ns: int | None = None
    outcome: str = "queued"
    """``queued``, ``waiting``, ``positive``, ``negative``, ``suppressed`` (no response, as
    asked), ``timeout``, ``error`` (ISO-TP failure)."""
    error: str = ""
    p2_ms: float = 50.0
    p2_star_ms: float = 5000.0
    """The server's P2/P2* in force when the request went out (from the last session change)."""

    @property
    def sid(self) -> int:
        return self.request[0] if self.request else 0

    @property
    def final(self) -> bytes | None:
        """The last response that is not a 0x78."""
        for _, payload in reversed(self.responses):
            if not _is_pending(payload):
                return payload
        return None

    @property
    def pending_count(self) -> int:
        return sum(1 for _, p in self.responses if _is_pending(p))

    @property
    def nrc(self) -> int | None:
        final = self.final
        if final is not None and len(final) >= 3 and final[0] == 0x7F:
            return final[2]
        return None

    @property
    def latency_ms(self) -> float | None:
        if self.sent_ns is None or not self.responses:
            return None
        return (self.responses[0][0] - self.sent_ns) / 1e6

    @property
    def final_latency_ms(self) -> float | None:
        if self.sent_ns is None:
            return None
        start = self.sent_ns
        for t, payload in self.responses:
            if _is_pending(payload):
                start = t
            else:
                return (t - start) / 1e6
        return None

    def describe(self) -> str:
        """``positive``, ``NRC 0x31 requestOutOfRange``, ``timeout`` ... for reports."""
        if self.outcome == "negative" and self.nrc is not None:
            return f"NRC 0x{self.nrc:02X} {nrc_name(self.nrc)}"
        if self.outcome == "error":
            return f"error: {self.error}"
        return self.outcome


def _is_pending(payload: bytes) -> bool:
    return len(payload) >= 3 and payload[0] == 0x7F and payload[2] == 0x78


def _starts_pdu(data: bytes | bytearray) -> bool:
    """An ISO-TP single frame (PCI 0x0_) or first frame (0x1_), normal addressing."""
    return bool(data) and data[0] >> 4 in (0x0, 0x1)


def _matches(request: bytes, response: bytes) -> bool:
    if not response or not request:
        return False
    if response[0] == 0x7F:
        return len(response) >= 2 and response[1] == request[0]
    return response[0] == (request[0] + 0x40) & 0xFF


def _suppressed(request: bytes) -> bool:
    return len(request) >= 2 and request[0] in _SUBFUNCTION_SERVICES and bool(request[1] & 0x80)


class UdsTester:
    """A UDS client on an :class:`IsoTpLink` (see the module docstring)."""

    def __init__(
        self,
        addressing: UdsAddressing,
        send: Callable[[can.Message], None],
        now_ns: NowNs,
        *,
        timing: TesterTiming | None = None,
    ) -> None:
        self.addressing = addressing
        self.timing = timing if timing is not None else TesterTiming()
        self._now_ns = now_ns
        self.link = IsoTpLink(addressing, send, now_ns, role="tester")
        self.exchanges: list[Exchange] = []
        self._queue: deque[Exchange] = deque()
        self._current: Exchange | None = None
        self._deadline_ns = 0
        self._first_frame_ns: int | None = None
        self.p2_ms = 50.0
        self.p2_star_ms = 5000.0
        self.tester_present = False
        self._next_tester_present_ns = 0
        self.listeners: list[Callable[[Exchange], None]] = []
        """Called with every exchange when it is done."""
        self.unexpected: list[tuple[int, bytes]] = []
        """Responses that matched no outstanding request."""

    # ------------------------------------------------------------------ requests
    def submit(self, request: bytes, *, label: str = "", functional: bool = False) -> Exchange:
        """Queue ``request``; it goes out when the ones before it are done."""
        if not request:
            raise ValueError("an empty request")
        if functional and len(request) > self.addressing.single_frame_max:
            raise ValueError(functional_too_long(len(request), self.addressing))
        if _suppressed(request):
            expect = "nothing" if functional else "maybe_negative"
        else:
            expect = "response"
        exchange = Exchange(
            label=label or request[:3].hex(" ").upper(),
            request=bytes(request),
            functional=functional,
            expect=expect,
            queued_ns=self._now_ns(),
        )
        self._queue.append(exchange)
        self.exchanges.append(exchange)
        return exchange

    def set_tester_present(self, on: bool) -> None:
        """Start (at once) or stop sending 3E 80 functionally every ``tester_present_ms``."""
        self.tester_present = on
        self._next_tester_present_ns = self._now_ns()

    @property
    def idle(self) -> bool:
        return self._current is None and not self._queue and not self.link.busy

    # ------------------------------------------------------------------ time and frames
    def on_frame(self, msg: can.Message, t_ns: int | None = None) -> None:
        """A received frame with the response id (the bench's receive path hands it in).

        A response starts with its single or first frame: that frame's time is the
        response's (P2 is measured to it).  The server's flow control for a segmented request
        and the response's consecutive frames start nothing."""
        if self.link.feed(msg) and self._first_frame_ns is None and _starts_pdu(msg.data):
            self._first_frame_ns = self._now_ns() if t_ns is None else t_ns

    def step(self) -> None:
        """Move the exchanges on: send, receive, time out (call every bench step)."""
        now = self._now_ns()
        if self.tester_present and now >= self._next_tester_present_ns:
            self._next_tester_present_ns = now + int(self.timing.tester_present_ms * 1e6)
            if not any(e.request == _TESTER_PRESENT_SUPPRESSED for e in self._queue):
                self.submit(_TESTER_PRESENT_SUPPRESSED, label="tester present", functional=True)
        if self._current is None and self._queue:
            self._start(self._queue.popleft(), now)
        for payload, _ in self.link.step():
            first = self._first_frame_ns if self._first_frame_ns is not None else now
            self._first_frame_ns = None
            self._response(payload, first)
        current = self._current
        if current is None:
            return
        if current.sent_ns is None and not self.link.busy:
            current.sent_ns = now
            self._deadline_ns = now + self._wait_ns(current)
            if current.expect == "nothing":
                self._finish(current, "suppressed", now)
                return
        if current.sent_ns is not None and now >= self._deadline_ns:
            if current.expect == "maybe_negative" and not current.responses:
                self._finish(current, "suppressed", now)
            else:
                self._finish(current, "timeout", now)
        if self.link.errors:
            errors, self.link.errors = self.link.errors, []
            if self._current is not None and self._current.outcome == "waiting":
                self._current.error = "; ".join(errors)
                self._finish(self._current, "error", now)
                self.link.reset()

    def _wait_ns(self, exchange: Exchange) -> int:
        if exchange.expect == "maybe_negative":
            return int(self.timing.suppressed_wait_ms * 1e6)
        return int(self.timing.timeout_ms * 1e6)

    def _start(self, exchange: Exchange, now: int) -> None:
        self._current = exchange
        self._first_frame_ns = None  # a response begun for an earlier exchange is not this one's
        exchange.outcome = "waiting"
        exchange.p2_ms, exchange.p2_star_ms = self.p2_ms, self.p2_star_ms
        self.link.send(exchange.request, functional=exchange.functional)
        self.link.step()
        if not self.link.busy:
            exchange.sent_ns = now
            self._deadline_ns = now + self._wait_ns(exchange)
            if exchange.expect == "nothing":
                self._finish(exchange, "suppressed", now)

    def _response(self, payload: bytes, t_ns: int) -> None:
        current = self._current
        if current is None or not _matches(current.request, payload):
            self.unexpected.append((t_ns, payload))
            return
        current.responses.append((t_ns, payload))
        if _is_pending(payload):
            self._deadline_ns = t_ns + int(self.timing.pending_timeout_ms * 1e6)
            return
        if payload[0] == 0x7F:
            self._finish(current, "negative", t_ns)
            return
        if payload[0] == 0x50 and len(payload) >= 6:  # session change: the server's P2/P2*
            self.p2_ms = float(int.from_bytes(payload[2:4], "big"))
            self.p2_star_ms = float(int.from_bytes(payload[4:6], "big")) * 10.0
        self._finish(current, "positive", t_ns)

    def _finish(self, exchange: Exchange, outcome: str, t_ns: int) -> None:
        exchange.outcome = outcome
        exchange.done_ns = t_ns
        self._current = None
        for listener in self.listeners:
            listener(exchange)
