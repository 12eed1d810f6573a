"""The second example TCU's UDS server: request PDUs in, response PDUs out.

Its own server, written from docs/tcu-interface.md section 10 and docs/tcu-description.md, not
the reference's: the services, sessions and timing its tcu_description.yaml declares.  The
ISO-TP transport under it is :class:`hil.tcu.uds_server.UdsEndpoint` (the bench's ISO-TP in
virtual time: frames stamped with the lock-step clock, so runs are deterministic); the endpoint
calls ``handle``, ``poll``, ``waiting`` and ``after_response`` as the reference's server's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from examples.second_tcu import diagnostics as d


class Ecu(Protocol):
    memory: d.FaultMemory

    def values(self) -> d.Values: ...

    def write_creep(self, nm: float) -> None: ...

    def reset(self) -> None: ...

    def clear(self) -> None: ...


class Refused(Exception):
    def __init__(self, nrc: int) -> None:
        super().__init__(nrc)
        self.nrc = nrc


def _neg(sid: int, nrc: int) -> bytes:
    return bytes([0x7F, sid, nrc])


class SecondUdsServer:
    """Sessions 0x01/0x03, 0x10 0x11 0x14 0x19 0x22 0x2E 0x3E; S3 4 s; no 0x78 needed."""

    def __init__(self, ecu: Ecu) -> None:
        self.ecu = ecu
        self.session = 0x01
        self._last_ns = 0
        self._after: Callable[[], None] | None = None

    @property
    def waiting(self) -> bool:
        return self._after is not None or self.session != 0x01

    def after_response(self) -> None:
        action, self._after = self._after, None
        if action is not None:
            action()

    def poll(self, now_ns: int) -> bytes | None:
        if self.session != 0x01 and now_ns - self._last_ns >= d.S3_MS * 1_000_000:
            self.session = 0x01
        return None

    def handle(self, req: bytes, now_ns: int, *, functional: bool = False) -> bytes | None:
        if not req:
            return None
        self._last_ns = now_ns
        sid = req[0]
        handler = {
            0x10: self._session,
            0x11: self._reset,
            0x14: self._clear,
            0x19: self._read_dtc,
            0x22: self._read_did,
            0x2E: self._write_did,
            0x3E: self._tester_present,
        }.get(sid)
        try:
            if handler is None:
                raise Refused(d.NRC_SERVICE)
            return handler(req)
        except Refused as refused:
            if functional and refused.nrc in (0x11, 0x12, 0x31, 0x7E, 0x7F):
                return None
            return _neg(sid, refused.nrc)

    # ------------------------------------------------------------------ services
    @staticmethod
    def _sub(req: bytes, length: int | None = 2) -> tuple[int, bool]:
        if len(req) < 2 or (length is not None and len(req) != length):
            raise Refused(d.NRC_LENGTH)
        return req[1] & 0x7F, bool(req[1] & 0x80)

    def _session(self, req: bytes) -> bytes | None:
        sub, quiet = self._sub(req)
        if sub not in (0x01, 0x03):
            raise Refused(d.NRC_SUBFUNCTION)
        self.session = sub
        if quiet:
            return None
        return (
            bytes([0x50, sub])
            + d.P2_MS.to_bytes(2, "big")
            + (d.P2_STAR_MS // 10).to_bytes(2, "big")
        )

    def _tester_present(self, req: bytes) -> bytes | None:
        sub, quiet = self._sub(req)
        if sub != 0x00:
            raise Refused(d.NRC_SUBFUNCTION)
        return None if quiet else b"\x7e\x00"

    def _reset(self, req: bytes) -> bytes | None:
        sub, quiet = self._sub(req)
        if sub != 0x01:
            raise Refused(d.NRC_SUBFUNCTION)
        if self.ecu.values().vehicle_kmh > 2.0:
            raise Refused(d.NRC_CONDITIONS)
        self._after = self._do_reset
        return None if quiet else b"\x51\x01"

    def _do_reset(self) -> None:
        self.session = 0x01
        self.ecu.reset()

    def _clear(self, req: bytes) -> bytes:
        if len(req) != 4:
            raise Refused(d.NRC_LENGTH)
        if req[1:4] != b"\xff\xff\xff":
            raise Refused(d.NRC_RANGE)
        self.ecu.clear()
        return b"\x54"

    def _read_dtc(self, req: bytes) -> bytes:
        if len(req) < 2:
            raise Refused(d.NRC_LENGTH)
        sub = req[1] & 0x7F
        entries = self.ecu.memory.entries
        if sub in (0x01, 0x02):
            if len(req) != 3:
                raise Refused(d.NRC_LENGTH)
            mask = req[2] & d.AVAILABILITY
            hits = [e for e in entries.values() if e.status & mask]
            if sub == 0x01:
                return bytes([0x59, 0x01, d.AVAILABILITY, 0x01]) + len(hits).to_bytes(2, "big")
            return bytes([0x59, 0x02, d.AVAILABILITY]) + b"".join(
                e.number.to_bytes(3, "big") + bytes([e.status]) for e in hits
            )
        if sub == 0x0A:
            if len(req) != 2:
                raise Refused(d.NRC_LENGTH)
            return bytes([0x59, 0x0A, d.AVAILABILITY]) + b"".join(
                e.number.to_bytes(3, "big") + bytes([e.status]) for e in entries.values()
            )
        if sub in (0x04, 0x06):
            if len(req) != 6:
                raise Refused(d.NRC_LENGTH)
            entry = entries.get(int.from_bytes(req[2:5], "big"))
            record = req[5]
            if entry is None:
                raise Refused(d.NRC_RANGE)
            head = bytes([0x59, sub]) + entry.number.to_bytes(3, "big") + bytes([entry.status])
            if sub == 0x04:
                if record not in (d.SNAPSHOT_RECORD, 0xFF):
                    raise Refused(d.NRC_RANGE)
                if not entry.snapshot:
                    return head
                return head + bytes([d.SNAPSHOT_RECORD, len(d.SNAPSHOT_DIDS)]) + entry.snapshot
            records = {0x01: entry.occurrences, 0x02: entry.aging}
            if record == 0xFF:
                return head + b"".join(bytes([r, v]) for r, v in records.items())
            if record not in records:
                raise Refused(d.NRC_RANGE)
            return head + bytes([record, records[record]])
        raise Refused(d.NRC_SUBFUNCTION)

    def _read_did(self, req: bytes) -> bytes:
        if len(req) < 3 or len(req) % 2 != 1 or len(req) > 1 + 2 * 8:
            raise Refused(d.NRC_LENGTH)
        values = self.ecu.values()
        out = b""
        for i in range(1, len(req), 2):
            did = int.from_bytes(req[i : i + 2], "big")
            data = d.encode_did(did, values, self.ecu.memory.stored_since_clear)
            if data is not None:
                out += req[i : i + 2] + data
        if not out:
            raise Refused(d.NRC_RANGE)
        return b"\x62" + out

    def _write_did(self, req: bytes) -> bytes:
        if len(req) < 3:
            raise Refused(d.NRC_LENGTH)
        did = int.from_bytes(req[1:3], "big")
        if did != d.DID_CREEP:
            raise Refused(d.NRC_RANGE)
        if len(req) != 5:
            raise Refused(d.NRC_LENGTH)
        if self.session != 0x03:
            raise Refused(d.NRC_SESSION)
        nm = int.from_bytes(req[3:5], "big") * 0.5
        if nm > d.CREEP_MAX_NM:
            raise Refused(d.NRC_RANGE)
        self.ecu.write_creep(nm)
        return b"\x6e" + req[1:3]
