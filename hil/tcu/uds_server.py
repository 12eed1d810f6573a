"""The reference TCU's UDS server (ISO 14229-1) on ISO-TP, in every mode the TCU runs in.

:class:`UdsServer` is the pure part: a request PDU in, the response PDU out (or none), with
the session, its S3 timeout and responses that take time.  :class:`UdsEndpoint` puts it on a
can-isotp link (:class:`hil.uds.transport.IsoTpLink`) stepped by the node with the node's time,
so in virtual time, in ``hil tcu`` and in lock-step the same code answers.  Responses are built
with udsoncan's :class:`~udsoncan.Response` and DID values with the udsoncan codecs of
:mod:`hil.uds.description`, the same ones the bench's tester decodes with.

Services (NRC in brackets where a request is refused):

* 0x10 DiagnosticSessionControl: 0x01 default, 0x03 extended [0x12 other sessions]; the
  response carries P2server_max (ms) and P2*server_max (10 ms units); the extended session
  falls back to default after S3 (``diagnostics.s3_ms``) without a request.
* 0x3E TesterPresent 0x00 [0x12 other sub-functions].
* 0x11 ECUReset 0x01 hard reset [0x12 others; 0x22 while the vehicle moves faster than
  2 km/h]: the positive response goes out, then the TCU restarts its strategy (a new
  controller, default session; the fault memory stays).
* 0x19 ReadDTCInformation 0x01, 0x02 (by status mask), 0x04 (snapshot record 0x01 or 0xFF),
  0x06 (extended data: record 0x01 occurrence counter, 0x02 aging counter, 0xFF both), 0x0A
  (supported DTCs) [0x12 other sub-functions; 0x31 unknown DTC or record].
* 0x14 ClearDiagnosticInformation, group 0xFFFFFF only [0x31 other groups]: the EEPROM write
  takes ``diagnostics.nv_write_ms``, more than P2, so the server answers 0x78
  (responsePending) first and the positive response later.
* 0x22 ReadDataByIdentifier, up to 8 DIDs [0x31 when none is supported; unsupported ones
  among supported ones are left out, as ISO 14229-1 says].
* 0x2E WriteDataByIdentifier on 0x0110 (creep torque) in the extended session only [0x7F in
  the default session; 0x31 another DID or a value out of range]; answered through 0x78 as a
  clear is.
* Any other service: 0x11.  A wrong length: 0x13.  A request while a 0x78 is outstanding:
  0x21 (busyRepeatRequest).  Functionally addressed requests get no NRC 0x11, 0x12, 0x31,
  0x7E, 0x7F (ISO 14229-1 7.5); the suppress-positive-response bit is honoured on 0x10,
  0x11 and 0x3E.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import can
from udsoncan import Response, services
from udsoncan.BaseService import BaseService

from hil.resources import package_version
from hil.tcu.calibration import DiagnosticsCal
from hil.tcu.dtc_memory import STATUS_AVAILABILITY, DtcMemory, DtcRecord
from hil.uds.addressing import UdsAddressing
from hil.uds.description import SNAPSHOT_RECORD, find_did
from hil.uds.transport import IsoTpLink

__all__ = [
    "SERVED",
    "SESSIONS",
    "EcuPort",
    "PduServer",
    "ServerTiming",
    "UdsEndpoint",
    "UdsServer",
    "software_version",
]

DEFAULT_SESSION = 0x01
EXTENDED_SESSION = 0x03
SESSIONS = frozenset({DEFAULT_SESSION, EXTENDED_SESSION})
SERVED: dict[int, frozenset[int]] = {
    0x10: SESSIONS,
    0x11: frozenset({0x01}),
    0x14: frozenset(),
    0x19: frozenset({0x01, 0x02, 0x04, 0x06, 0x0A}),
    0x22: frozenset(),
    0x2E: frozenset(),
    0x3E: frozenset({0x00}),
}
"""Service -> the sub-functions served (empty: a service without sub-functions), as the module
docstring lists them; the reference's TCU description and PDX are held to it (and it to the
server's answers) by tests/description."""
_MAX_DIDS = 8
_RESET_MAX_KMH = 2.0
_NO_FUNCTIONAL_NRC = frozenset({0x11, 0x12, 0x31, 0x7E, 0x7F})
_DTC_FORMAT_ISO14229 = 0x01
_EXT_OCCURRENCE = 0x01
_EXT_AGING = 0x02

_SERVICES: dict[int, type[BaseService]] = {
    0x10: services.DiagnosticSessionControl,
    0x11: services.ECUReset,
    0x14: services.ClearDiagnosticInformation,
    0x19: services.ReadDTCInformation,
    0x22: services.ReadDataByIdentifier,
    0x2E: services.WriteDataByIdentifier,
    0x3E: services.TesterPresent,
}


def software_version() -> str:
    """DID 0xF195: 16 ASCII characters, ``DCTHIL REF <package version>``."""
    return f"DCTHIL REF {package_version() or '0.0.0'}"[:16].ljust(16)


class EcuPort(Protocol):
    """What the server needs from the TCU it serves."""

    @property
    def memory(self) -> DtcMemory: ...

    def did_values(self) -> dict[int, tuple[float, ...]]: ...

    def write_did(self, did: int, values: tuple[float, ...]) -> None: ...

    def vehicle_speed_kmh(self) -> float: ...

    def hard_reset(self) -> None: ...

    def clear_dtcs(self) -> None: ...


@dataclass(frozen=True)
class ServerTiming:
    p2_ms: float = 50.0
    p2_star_ms: float = 5000.0
    s3_ms: float = 5000.0
    nv_write_ms: float = 120.0

    @classmethod
    def from_calibration(cls, d: DiagnosticsCal) -> ServerTiming:
        return cls(d.p2_ms, d.p2_star_ms, d.s3_ms, d.nv_write_ms)


class _Refused(Exception):
    def __init__(self, nrc: int) -> None:
        super().__init__(f"NRC 0x{nrc:02X}")
        self.nrc = nrc


def _positive(sid: int, data: bytes) -> bytes:
    return bytes(Response(_SERVICES[sid], Response.Code.PositiveResponse, data).get_payload())


def _negative(sid: int, nrc: int) -> bytes:
    service = _SERVICES.get(sid)
    if service is None:  # udsoncan knows no class for it: the format is the same
        return bytes((0x7F, sid, nrc))
    return bytes(Response(service, nrc).get_payload())


class UdsServer:
    """Request PDUs in, response PDUs out (see the module docstring)."""

    def __init__(self, port: EcuPort, timing: ServerTiming | None = None) -> None:
        self.port = port
        self.timing = timing if timing is not None else ServerTiming()
        self.session = DEFAULT_SESSION
        self._last_request_ns = 0
        self._pending: tuple[int, int, Callable[[], bytes]] | None = None
        """(sid, due ns, the work that gives the final response) of a 0x78 outstanding."""
        self._after_response: Callable[[], None] | None = None
        self.requests = 0
        self.version = software_version()

    # ------------------------------------------------------------------ requests
    def handle(self, request: bytes, now_ns: int, *, functional: bool = False) -> bytes | None:
        """The response to ``request`` at ``now_ns`` (None: no response is due)."""
        if not request:
            return None
        self.requests += 1
        self._last_request_ns = now_ns
        sid = request[0]
        if self._pending is not None:
            if sid == 0x3E and len(request) == 2 and request[1] & 0x80:
                return None  # tester present without response keeps the session, even now
            return _negative(sid, 0x21)
        try:
            response = self._dispatch(sid, request, now_ns)
        except _Refused as refused:
            if functional and refused.nrc in _NO_FUNCTIONAL_NRC:
                return None
            return _negative(sid, refused.nrc)
        return response

    def poll(self, now_ns: int) -> bytes | None:
        """Time passing: the final response of a slow request when it is done, the S3 timeout."""
        if self._pending is not None:
            _sid, due, work = self._pending
            if now_ns >= due:
                self._pending = None
                return work()
            return None
        if (
            self.session != DEFAULT_SESSION
            and now_ns - self._last_request_ns >= self.timing.s3_ms * 1e6
        ):
            self.session = DEFAULT_SESSION
        return None

    @property
    def waiting(self) -> bool:
        """Time matters to the server: a slow request or an action after a response is
        outstanding, or a non-default session runs towards its S3 timeout."""
        return (
            self._pending is not None
            or self._after_response is not None
            or self.session != DEFAULT_SESSION
        )

    def after_response(self) -> None:
        """Call once the last response left the link (the reset waits for it)."""
        action, self._after_response = self._after_response, None
        if action is not None:
            action()

    def _dispatch(self, sid: int, req: bytes, now_ns: int) -> bytes | None:
        handler = {
            0x10: self._session_control,
            0x3E: self._tester_present,
            0x11: self._ecu_reset,
            0x19: self._read_dtc_information,
            0x14: self._clear,
            0x22: self._read_did,
            0x2E: self._write_did,
        }.get(sid)
        if handler is None:
            raise _Refused(0x11)
        return handler(req, now_ns)

    def _slow(self, sid: int, now_ns: int, work: Callable[[], bytes]) -> bytes:
        """A request whose work outlasts P2: 0x78 now, the final answer after the write."""
        if self.timing.nv_write_ms < self.timing.p2_ms:
            return work()
        self._pending = (sid, now_ns + int(self.timing.nv_write_ms * 1e6), work)
        return _negative(sid, 0x78)

    # ------------------------------------------------------------------ services
    def _session_control(self, req: bytes, now_ns: int) -> bytes | None:
        if len(req) != 2:
            raise _Refused(0x13)
        session, suppress = req[1] & 0x7F, bool(req[1] & 0x80)
        if session not in SESSIONS:
            raise _Refused(0x12)
        self.session = session
        if suppress:
            return None
        p2 = round(self.timing.p2_ms)
        p2_star = round(self.timing.p2_star_ms / 10.0)
        return _positive(0x10, bytes([session]) + struct.pack(">HH", p2, p2_star))

    def _tester_present(self, req: bytes, now_ns: int) -> bytes | None:
        if len(req) != 2:
            raise _Refused(0x13)
        if req[1] & 0x7F != 0:
            raise _Refused(0x12)
        return None if req[1] & 0x80 else _positive(0x3E, b"\x00")

    def _ecu_reset(self, req: bytes, now_ns: int) -> bytes | None:
        if len(req) != 2:
            raise _Refused(0x13)
        kind, suppress = req[1] & 0x7F, bool(req[1] & 0x80)
        if kind not in SERVED[0x11]:
            raise _Refused(0x12)
        if self.port.vehicle_speed_kmh() > _RESET_MAX_KMH:
            raise _Refused(0x22)

        def reset() -> None:
            self.session = DEFAULT_SESSION
            self.port.hard_reset()

        self._after_response = reset
        return None if suppress else _positive(0x11, b"\x01")

    def _read_dtc_information(self, req: bytes, now_ns: int) -> bytes:
        if len(req) < 2:
            raise _Refused(0x13)
        sub = req[1]
        memory = self.port.memory
        if sub in (0x01, 0x02):
            if len(req) != 3:
                raise _Refused(0x13)
            records = memory.matching(req[2])
            if sub == 0x01:
                count = struct.pack(">H", len(records))
                return _positive(
                    0x19, bytes([sub, STATUS_AVAILABILITY, _DTC_FORMAT_ISO14229]) + count
                )
            return _positive(0x19, bytes([sub, STATUS_AVAILABILITY]) + _dtc_list(records))
        if sub == 0x0A:
            if len(req) != 2:
                raise _Refused(0x13)
            records = sorted(memory.records.values(), key=lambda r: r.number)
            return _positive(0x19, bytes([sub, STATUS_AVAILABILITY]) + _dtc_list(records))
        if sub in (0x04, 0x06):
            if len(req) != 6:
                raise _Refused(0x13)
            number = int.from_bytes(req[2:5], "big")
            record_number = req[5]
            rec = memory.by_number(number)
            if rec is None:
                raise _Refused(0x31)
            head = bytes([sub]) + req[2:5] + bytes([rec.status_byte])
            if sub == 0x04:
                if record_number not in (SNAPSHOT_RECORD, 0xFF):
                    raise _Refused(0x31)
                return _positive(0x19, head + _snapshot_record(rec))
            if record_number not in (_EXT_OCCURRENCE, _EXT_AGING, 0xFF):
                raise _Refused(0x31)
            data = b""
            if record_number in (_EXT_OCCURRENCE, 0xFF):
                data += bytes([_EXT_OCCURRENCE, rec.occurrence])
            if record_number in (_EXT_AGING, 0xFF):
                data += bytes([_EXT_AGING, rec.aging])
            return _positive(0x19, head + data)
        raise _Refused(0x12)

    def _clear(self, req: bytes, now_ns: int) -> bytes:
        if len(req) != 4:
            raise _Refused(0x13)
        if int.from_bytes(req[1:4], "big") != 0xFFFFFF:
            raise _Refused(0x31)

        def work() -> bytes:
            self.port.clear_dtcs()
            return _positive(0x14, b"")

        return self._slow(0x14, now_ns, work)

    def _read_did(self, req: bytes, now_ns: int) -> bytes:
        if len(req) < 3 or len(req) % 2 != 1 or (len(req) - 1) // 2 > _MAX_DIDS:
            raise _Refused(0x13)
        values = self.port.did_values()
        data = b""
        for i in range(1, len(req), 2):
            did = int.from_bytes(req[i : i + 2], "big")
            definition = find_did(did)
            if definition is None:
                continue
            if definition.text_length:
                encoded = definition.codec().encode(self.version)
            elif did in values:
                encoded = definition.codec().encode(*values[did])
            else:
                continue
            data += req[i : i + 2] + encoded
        if not data:
            raise _Refused(0x31)
        return _positive(0x22, data)

    def _write_did(self, req: bytes, now_ns: int) -> bytes:
        if len(req) < 3:
            raise _Refused(0x13)
        did = int.from_bytes(req[1:3], "big")
        definition = find_did(did)
        if definition is None or not definition.writable:
            raise _Refused(0x31)
        if self.session != EXTENDED_SESSION:
            raise _Refused(0x7F)
        payload = req[3:]
        if len(payload) != definition.size:
            raise _Refused(0x13)
        decoded = definition.codec().decode(payload)
        values = tuple(decoded.values())
        lo, hi = definition.minimum, definition.maximum
        if (lo is not None and values[0] < lo) or (hi is not None and values[0] > hi):
            raise _Refused(0x31)

        def work() -> bytes:
            self.port.write_did(did, values)
            return _positive(0x2E, req[1:3])

        return self._slow(0x2E, now_ns, work)


def _dtc_list(records: list[DtcRecord]) -> bytes:
    return b"".join(r.number.to_bytes(3, "big") + bytes([r.status_byte]) for r in records)


def _snapshot_record(rec: DtcRecord) -> bytes:
    if not rec.snapshot:
        return b""
    data = bytes([SNAPSHOT_RECORD, len(rec.snapshot)])
    for did, value in rec.snapshot.items():
        data += did.to_bytes(2, "big") + value
    return data


class PduServer(Protocol):
    """What :class:`UdsEndpoint` needs of a server: :class:`UdsServer`, or a customer TCU's own
    (examples/second_tcu/uds.py) on the same ISO-TP link."""

    def handle(self, request: bytes, now_ns: int, *, functional: bool = False) -> bytes | None: ...

    def poll(self, now_ns: int) -> bytes | None: ...

    @property
    def waiting(self) -> bool: ...

    def after_response(self) -> None: ...


S = TypeVar("S", bound=PduServer)


class UdsEndpoint(Generic[S]):
    """The server on the bus: ISO-TP frames in and out, stepped with the node's time."""

    def __init__(
        self,
        addressing: UdsAddressing,
        server: S,
        send: Callable[[can.Message], None],
        now_ns: Callable[[], int],
    ) -> None:
        self.addressing = addressing
        self.server = server
        self._now_ns = now_ns
        self.link = IsoTpLink(addressing, send, now_ns, role="server")
        self.received = 0

    @property
    def rx_ids(self) -> frozenset[int]:
        return self.link.rx_ids

    def feed(self, msg: can.Message) -> bool:
        taken = self.link.feed(msg)
        if taken:
            self.received += 1
        return taken

    def step(self) -> None:
        """Complete requests, answer them, send what is due.  An idle link and a server that
        waits for nothing: no tester is talking, and nothing is done."""
        if self.link.idle and not self.server.waiting:
            return
        now = self._now_ns()
        for payload, functional in self.link.step():
            response = self.server.handle(payload, now, functional=functional)
            if response is not None:
                self.link.send(response)
        late = self.server.poll(now)
        if late is not None:
            self.link.send(late)
        self.link.step()
        if not self.link.busy:
            self.server.after_response()
