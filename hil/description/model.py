"""A TCU description as plain frozen data: what a verdict needs to know about the TCU.

Loaded once (:func:`hil.description.loader.load_description`, from YAML and optionally a PDX)
and consulted by the checks: a check resolves the library's names (fault classes, DID names,
capabilities, status fields; :mod:`hil.description.vocabulary`) through it, and where the
description declares nothing the check is *not applicable*, with the reason the ``lacks_*``
helpers word.  The file format is ``docs/tcu-description.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

from udsoncan import DidCodec

from hil.description.codec import LayoutCodec

__all__ = [
    "Diagnostics",
    "DidEntry",
    "DtcEntry",
    "FieldKind",
    "FieldLayout",
    "TcuDescription",
    "service_name",
]

FieldKind = Literal["uint", "int", "ascii", "bits"]

SERVICE_NAMES: Mapping[int, str] = MappingProxyType(
    {
        0x10: "DiagnosticSessionControl",
        0x11: "ECUReset",
        0x14: "ClearDiagnosticInformation",
        0x19: "ReadDTCInformation",
        0x22: "ReadDataByIdentifier",
        0x27: "SecurityAccess",
        0x28: "CommunicationControl",
        0x2E: "WriteDataByIdentifier",
        0x2F: "InputOutputControlByIdentifier",
        0x31: "RoutineControl",
        0x3E: "TesterPresent",
        0x85: "ControlDTCSetting",
    }
)
"""The UDS services a description may declare (ISO 14229-1 names)."""


def service_name(sid: int) -> str:
    """``"0x19 ReadDTCInformation"``."""
    return f"0x{sid:02X} {SERVICE_NAMES.get(sid, 'unknown service')}"


@dataclass(frozen=True)
class FieldLayout:
    """One field of a DID, at ``bit_offset`` bits from the MSB of the DID's first byte.

    ``kind`` ``uint``/``int``: a big-endian integer of ``fmt`` (``struct`` character B H I b h
    i); ``ascii``: ``length`` characters; ``bits``: ``bit_length`` bits, unsigned.  Numeric
    fields are physical = raw x ``scale`` + ``offset``; ``minimum``/``maximum`` bound what the
    library writes to (or expects from) the field."""

    name: str
    kind: FieldKind
    fmt: str | None = None
    length: int | None = None
    """Characters of an ASCII field."""
    bit_offset: int = 0
    bit_length: int | None = None
    """Bits of a bit field."""
    scale: float = 1.0
    offset: float = 0.0
    unit: str | None = None
    minimum: float | None = None
    maximum: float | None = None

    @property
    def bits(self) -> int:
        """Bits the field occupies."""
        if self.kind == "ascii":
            return 8 * (self.length or 0)
        if self.kind == "bits":
            return self.bit_length or 0
        sizes = {"B": 8, "b": 8, "H": 16, "h": 16, "I": 32, "i": 32}
        return sizes[self.fmt or "B"]

    @property
    def bytes(self) -> int:
        return (self.bits + 7) // 8

    @property
    def numeric(self) -> bool:
        return self.kind != "ascii"


@dataclass(frozen=True)
class DidEntry:
    """A data identifier the library reads (by its library ``name``) or writes (``role``)."""

    name: str
    did: int
    fields: tuple[FieldLayout, ...]
    writable: bool = False
    write_sessions: frozenset[int] = frozenset()
    """Sessions a 0x2E write is accepted in (empty: any session the TCU serves)."""
    role: str | None = None
    """``calibration``: the writable numeric calibration DID (its name is the TCU's own)."""

    def codec(self) -> DidCodec:
        """The udsoncan codec of this layout (for ``didconfig``)."""
        return LayoutCodec(self.fields)

    @property
    def size(self) -> int:
        return len(LayoutCodec(self.fields))

    def field_named(self, name: str) -> FieldLayout | None:
        return next((f for f in self.fields if f.name == name), None)


@dataclass(frozen=True)
class DtcEntry:
    """One DTC of the TCU and the library fault class it reports."""

    number: int
    """The 3-byte UDS DTC number (ISO 14229-1 DTC format identifier 0x01)."""
    fault_class: str
    name: str | None = None
    """The TCU's own name or SAE text for it (reports only)."""
    debounce_ms: float | None = None
    """How long the fault must be present before the DTC's test fails (None: not declared)."""
    confirmation: str = "immediate"
    """``immediate`` (confirmedDTC at the first failure) or ``cycles:N`` (failed in N
    operation cycles)."""
    heal_ms: float | None = None
    """How long the fault must be gone before testFailed clears (None: not declared)."""
    latched: bool = False
    """testFailed stays set until the operation cycle ends."""
    warning_lamp: bool = False
    """warningIndicatorRequested (status bit 7) while failed."""
    status_code: int | None = None
    """The code the TCU's ``active_dtc`` status field shows for it (None: not shown)."""

    @property
    def confirm_cycles(self) -> int:
        """Operation cycles with a failure before confirmedDTC is set."""
        if self.confirmation == "immediate":
            return 1
        return int(self.confirmation.partition(":")[2])


@dataclass(frozen=True)
class Diagnostics:
    """The TCU's UDS server as the library may use it.

    The mappings are plain dicts (a description travels to campaign workers by pickle): not
    to be changed once loaded."""

    services: Mapping[int, frozenset[int]] = field(default_factory=dict)
    """SID -> sub-functions served (empty set: a service without sub-functions, or any)."""
    sessions: frozenset[int] = frozenset({0x01})
    p2_ms: float = 50.0
    p2_star_ms: float = 5000.0
    s3_ms: float | None = 5000.0
    dtcs: tuple[DtcEntry, ...] = ()
    dids: tuple[DidEntry, ...] = ()
    snapshots: Mapping[int, tuple[int, ...]] = field(default_factory=dict)
    """Snapshot record number -> the DIDs it holds, in order."""
    aging_cycles: int | None = None
    """Operation cycles without failure that erase a confirmed DTC (None: not declared)."""
    status_availability_mask: int = 0xFF


@dataclass(frozen=True)
class TcuDescription:
    """What the TCU under test declares; ``diagnostics`` None means it serves no UDS."""

    name: str
    source: str
    """Where it was read from (a path or ``builtin:NAME``), for reports."""
    diagnostics: Diagnostics | None
    capabilities: frozenset[str] = frozenset()
    limp_home: str | None = None
    status_fields: frozenset[str] = frozenset()

    # ------------------------------------------------------------------ look-ups
    def dtcs_for(self, fault_class: str) -> tuple[DtcEntry, ...]:
        """The TCU's DTCs of ``fault_class`` (empty: it declares none)."""
        if self.diagnostics is None:
            return ()
        return tuple(d for d in self.diagnostics.dtcs if d.fault_class == fault_class)

    def dtc(self, number: int) -> DtcEntry | None:
        if self.diagnostics is None:
            return None
        return next((d for d in self.diagnostics.dtcs if d.number == number), None)

    def dtc_for_status_code(self, code: int) -> DtcEntry | None:
        """The DTC whose ``active_dtc`` status code is ``code``."""
        if self.diagnostics is None:
            return None
        return next((d for d in self.diagnostics.dtcs if d.status_code == code), None)

    def did(self, key: str | int) -> DidEntry | None:
        """A DID by library name, by number, or by role (``"calibration"``)."""
        if self.diagnostics is None:
            return None
        for entry in self.diagnostics.dids:
            if isinstance(key, int):
                if entry.did == key:
                    return entry
            elif key in (entry.name, entry.role):
                return entry
        return None

    def serves(self, sid: int, subfunction: int | None = None) -> bool:
        """Whether the TCU serves service ``sid`` (and that sub-function of it)."""
        if self.diagnostics is None or sid not in self.diagnostics.services:
            return False
        subs = self.diagnostics.services[sid]
        return subfunction is None or not subs or subfunction in subs

    def snapshot_dids(self, record: int) -> tuple[int, ...] | None:
        if self.diagnostics is None:
            return None
        return self.diagnostics.snapshots.get(record)

    def did_config(self) -> dict[int, DidCodec]:
        """udsoncan's ``didconfig`` for every DID the description declares."""
        if self.diagnostics is None:
            return {}
        return {d.did: d.codec() for d in self.diagnostics.dids}

    # ------------------------------------------------------------------ reasons
    def _lacks_diagnostics(self) -> str | None:
        if self.diagnostics is None:
            return f"the TCU description {self.name!r} declares no diagnostics (diagnostics: none)"
        return None

    def lacks_dtc(self, fault_class: str) -> str | None:
        """Why a check on ``fault_class`` cannot apply, or None."""
        reason = self._lacks_diagnostics()
        if reason is None and not self.dtcs_for(fault_class):
            reason = f"the TCU description {self.name!r} declares no DTC of class {fault_class}"
        return reason

    def lacks_status_code(self, fault_class: str) -> str | None:
        """Why an ``active_dtc`` check on ``fault_class`` cannot apply, or None."""
        reason = self.lacks_status_field("active_dtc") or self.lacks_dtc(fault_class)
        if reason is None and all(d.status_code is None for d in self.dtcs_for(fault_class)):
            reason = (
                f"the TCU description {self.name!r} gives no status_code for the DTCs of "
                f"class {fault_class}"
            )
        return reason

    def lacks_did(self, key: str | int) -> str | None:
        reason = self._lacks_diagnostics()
        if reason is None and self.did(key) is None:
            what = f"0x{key:04X}" if isinstance(key, int) else key
            reason = f"the TCU description {self.name!r} declares no DID {what}"
        return reason

    def lacks_service(self, sid: int, subfunction: int | None = None) -> str | None:
        reason = self._lacks_diagnostics()
        if reason is None and not self.serves(sid):
            reason = f"the TCU description {self.name!r} declares no service {service_name(sid)}"
        elif reason is None and not self.serves(sid, subfunction):
            assert subfunction is not None
            reason = (
                f"the TCU description {self.name!r} declares no sub-function "
                f"0x{subfunction:02X} of service {service_name(sid)}"
            )
        return reason

    def lacks_session(self, session: int) -> str | None:
        reason = self._lacks_diagnostics()
        if reason is None and self.diagnostics and session not in self.diagnostics.sessions:
            reason = f"the TCU description {self.name!r} declares no session 0x{session:02X}"
        return reason

    def lacks_snapshot(self, record: int) -> str | None:
        reason = self._lacks_diagnostics()
        if reason is None and self.snapshot_dids(record) is None:
            reason = f"the TCU description {self.name!r} declares no snapshot record 0x{record:02X}"
        return reason

    def lacks_aging(self) -> str | None:
        reason = self._lacks_diagnostics()
        if reason is None and self.diagnostics and self.diagnostics.aging_cycles is None:
            reason = f"the TCU description {self.name!r} declares no aging_cycles"
        return reason

    def lacks_capability(self, capability: str) -> str | None:
        if capability in self.capabilities:
            return None
        return f"the TCU description {self.name!r} declares no capability {capability}"

    def lacks_status_field(self, name: str) -> str | None:
        if name in self.status_fields:
            return None
        return f"the TCU description {self.name!r} declares no status field {name}"
