"""UDS requests by name, built with udsoncan's service classes, and DTC status masks by name.

The names are what a scenario's timeline and checks use; each builder returns the request
payload udsoncan's ``make_request`` produced, so the bytes on the bus are the library's.
Status bit names follow ISO 14229-1 (``testFailed``, ``confirmedDTC`` ...) or udsoncan's
attribute names (``test_failed``, ``confirmed`` ...).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from udsoncan import DidCodec, Dtc, services

__all__ = [
    "STATUS_BITS",
    "clear_dtcs",
    "ecu_reset",
    "parse_hex",
    "read_did",
    "read_dtc_count",
    "read_dtc_extended",
    "read_dtc_snapshot",
    "read_dtcs",
    "read_supported_dtcs",
    "session_control",
    "status_mask",
    "status_names",
    "tester_present",
    "write_did",
]

#: ISO 14229-1 status bit names -> (bit value, udsoncan Dtc.Status attribute).
STATUS_BITS: dict[str, tuple[int, str]] = {
    "testFailed": (0x01, "test_failed"),
    "testFailedThisOperationCycle": (0x02, "test_failed_this_operation_cycle"),
    "pendingDTC": (0x04, "pending"),
    "confirmedDTC": (0x08, "confirmed"),
    "testNotCompletedSinceLastClear": (0x10, "test_not_completed_since_last_clear"),
    "testFailedSinceLastClear": (0x20, "test_failed_since_last_clear"),
    "testNotCompletedThisOperationCycle": (0x40, "test_not_completed_this_operation_cycle"),
    "warningIndicatorRequested": (0x80, "warning_indicator_requested"),
}
_ALIASES: dict[str, int] = {}
for _iso, (_bit, _attr) in STATUS_BITS.items():
    _ALIASES[_iso.lower()] = _bit
    _ALIASES[_attr] = _bit
_ALIASES.update({"pending": 0x04, "confirmed": 0x08, "all": 0xFF, "any": 0xFF})

SESSIONS: dict[str, int] = {"default": 0x01, "programming": 0x02, "extended": 0x03}


def status_mask(spec: Any) -> int:
    """A status mask from a number (0x09), a bit name or a list of names; ValueError naming
    what is wrong."""
    if isinstance(spec, bool):
        raise ValueError(f"expected a status mask, got {spec!r}")
    if isinstance(spec, int):
        if not 0 <= spec <= 0xFF:
            raise ValueError(f"a status mask is one byte, got 0x{spec:X}")
        return spec
    names: Iterable[Any] = [spec] if isinstance(spec, str) else spec
    if not isinstance(names, (list, tuple)) and not isinstance(spec, str):
        raise ValueError(f"expected a status bit name, a list of them or a byte, got {spec!r}")
    mask = 0
    for name in names:
        if isinstance(name, int) and not isinstance(name, bool) and 0 <= name <= 0xFF:
            mask |= name
            continue
        if not isinstance(name, str):
            raise ValueError(f"expected a status bit name, got {name!r}")
        text = name.strip()
        try:
            mask |= int(text, 0)
            continue
        except ValueError:
            pass
        bit = _ALIASES.get(text.lower()) or _ALIASES.get(text)
        if bit is None:
            raise ValueError(f"unknown DTC status bit {text!r} (known: {', '.join(STATUS_BITS)})")
        mask |= bit
    return mask


def status_names(status: int) -> list[str]:
    """The ISO names of the bits set in ``status``."""
    return [name for name, (bit, _) in STATUS_BITS.items() if status & bit]


def parse_hex(text: str) -> bytes:
    """``"19 02 FF"`` / ``"1902ff"`` / ``"0x19 0x02"`` -> bytes; ValueError otherwise."""
    cleaned = text.replace("0x", "").replace("0X", "").replace(",", " ")
    compact = "".join(cleaned.split())
    if not compact or len(compact) % 2:
        raise ValueError(f"{text!r} is not a whole number of hex bytes")
    try:
        return bytes.fromhex(compact)
    except ValueError:
        raise ValueError(f"{text!r} is not hex") from None


def _payload(request: Any, suppress: bool = False) -> bytes:
    return bytes(request.get_payload(suppress_positive_response=suppress or None))


def read_dtcs(mask: int) -> bytes:
    sub = services.ReadDTCInformation.Subfunction.reportDTCByStatusMask
    return _payload(services.ReadDTCInformation.make_request(sub, status_mask=mask))


def read_dtc_count(mask: int) -> bytes:
    sub = services.ReadDTCInformation.Subfunction.reportNumberOfDTCByStatusMask
    return _payload(services.ReadDTCInformation.make_request(sub, status_mask=mask))


def read_dtc_snapshot(dtc: int, record: int = 0xFF) -> bytes:
    sub = services.ReadDTCInformation.Subfunction.reportDTCSnapshotRecordByDTCNumber
    return _payload(
        services.ReadDTCInformation.make_request(sub, dtc=dtc, snapshot_record_number=record)
    )


def read_dtc_extended(dtc: int, record: int = 0xFF) -> bytes:
    sub = services.ReadDTCInformation.Subfunction.reportDTCExtendedDataRecordByDTCNumber
    return _payload(
        services.ReadDTCInformation.make_request(sub, dtc=dtc, extended_data_record_number=record)
    )


def read_supported_dtcs() -> bytes:
    sub = services.ReadDTCInformation.Subfunction.reportSupportedDTCs
    return _payload(services.ReadDTCInformation.make_request(sub))


def clear_dtcs(group: int = 0xFFFFFF) -> bytes:
    return _payload(services.ClearDiagnosticInformation.make_request(group))


def read_did(dids: Iterable[int], didconfig: Mapping[int, DidCodec | str] | None = None) -> bytes:
    config: dict[Any, Any] = dict(didconfig) if didconfig is not None else {d: "B" for d in dids}
    return _payload(services.ReadDataByIdentifier.make_request(list(dids), config))


def write_did(did: int, value: Any, codec: DidCodec) -> bytes:
    return _payload(services.WriteDataByIdentifier.make_request(did, value, {did: codec}))


def session_control(session: int, *, suppress: bool = False) -> bytes:
    return _payload(services.DiagnosticSessionControl.make_request(session), suppress)


def tester_present(*, suppress: bool = True) -> bytes:
    return _payload(services.TesterPresent.make_request(), suppress)


def ecu_reset(kind: int = 0x01, *, suppress: bool = False) -> bytes:
    return _payload(services.ECUReset.make_request(kind), suppress)


def dtc_status(byte: int) -> Dtc.Status:
    """udsoncan's status object for a status byte."""
    return Dtc.Status.from_byte(byte)
