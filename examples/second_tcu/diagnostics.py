"""The second example TCU's own diagnostics: DTC catalogue, fault memory and UDS server.

Nothing here is the reference TCU's: the DTC numbers (0xC4xxxx network, 0xD6xxxx mechatronic
network, 0x2Axxxx components), one network fault reported by two DTCs (message timeout, FTB 0x87,
against a message that arrives but is corrupt, FTB 0x81), the debounce/heal/aging, the DIDs and
their layouts (an ASCII DID, a bit-field DID, scaled and offset integers) and the snapshot record
(0x10: gear, vehicle speed, engine speed) are this example's.  What a fault *is* comes from two
sources: the input-group validity of the reference node's supervision (E2E, timeout) for the
network DTCs, which this module debounces and heals itself, and the reference controller's
component monitors (pressure, slip, plausibility, rails) for the component DTCs.

``tcu_description.yaml`` next to this file declares exactly this module's tables;
tests/sil/test_second_tcu.py holds the two to each other.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field

from hil.tcu.dtc import Dtc

# ---------------------------------------------------------------------------------- catalogue
FTB_TIMEOUT, FTB_CORRUPT = 0x87, 0x81
NET_DEBOUNCE_S = 0.080
NET_HEAL_S = 0.400
AGING_CYCLES = 5
MONITOR_DELAY_S = 0.5
"""A group never seen valid is monitored this long after ignition on."""
CORRUPT_CYCLES = 1.5
"""A group invalid although a frame of each of its messages arrived within this many of the
message's cycle times (the DBC's GenMsgCycleTime): corrupt (frames come, none valid), not
timeout.  A message that stops is invalid only after its timeout (several cycles)."""

NETWORK_GROUPS: dict[str, tuple[int, str]] = {
    # input group of the reference node -> (DTC number without FTB, fault class)
    "engine": (0xC401, "ENGINE_MSG_LOST"),
    "engine_torques": (0xC402, "ENGINE_TORQUE_MSG_LOST"),
    "selector": (0xC403, "SELECTOR_MSG_LOST"),
    "wheels": (0xC404, "WHEEL_SPEED_MSG_LOST"),
    "brake": (0xC405, "BRAKE_MSG_LOST"),
    "shaft_speeds": (0xD601, "SHAFT_SPEED_MSG_LOST"),
    "clutch_pressures": (0xD602, "CLUTCH_PRESSURE_MSG_LOST"),
    "rails": (0xD603, "RAIL_POSITION_MSG_LOST"),
    "temps": (0xD604, "TEMPERATURE_MSG_LOST"),
}


@dataclass(frozen=True)
class Component:
    """A component DTC: set while the reference monitor ``source`` holds its fault."""

    number: int
    source: Dtc
    lamp: bool


COMPONENTS: tuple[Component, ...] = (
    Component(0x2A0164, Dtc.OUTPUT_SPEED_IMPLAUSIBLE, True),
    Component(0x2A0264, Dtc.SHAFT1_SPEED_IMPLAUSIBLE, True),
    Component(0x2A0364, Dtc.SHAFT2_SPEED_IMPLAUSIBLE, True),
    Component(0x2A0464, Dtc.VEHICLE_SPEED_IMPLAUSIBLE, False),
    Component(0x2A1192, Dtc.CLUTCH1_PRESSURE_LOW, True),
    Component(0x2A1292, Dtc.CLUTCH2_PRESSURE_LOW, True),
    Component(0x2A1300, Dtc.CLUTCH1_SLIP, True),
    Component(0x2A1400, Dtc.CLUTCH2_SLIP, True),
    Component(0x2A1592, Dtc.LINE_PRESSURE_LOW, True),
    Component(0x2A2198, Dtc.CLUTCH1_OVERTEMP, False),
    Component(0x2A2298, Dtc.CLUTCH2_OVERTEMP, False),
    Component(0x2A3171, Dtc.SYNC_RAIL1_FAILED, True),
    Component(0x2A3271, Dtc.SYNC_RAIL2_FAILED, True),
    Component(0x2A3371, Dtc.SYNC_RAIL3_FAILED, True),
    Component(0x2A3471, Dtc.SYNC_RAIL4_FAILED, True),
    Component(0x2A4100, Dtc.ENGINE_INTERVENTION_IGNORED, True),
    Component(0xC40087, Dtc.NO_INPUTS_AT_START, True),
)


def status_code(number: int) -> int:
    """The 16-bit code ``TCU_STATUS.ActiveDtc`` shows while DTC ``number`` is the newest
    active one: 0x11g7 / 0x11g1 per message group g (timeout / corrupt), 0x2Ann the n-th
    component DTC (its position in COMPONENTS, from 1)."""
    for g, (base, _cls) in enumerate(NETWORK_GROUPS.values()):
        if number >> 8 == base:
            return 0x1100 | g << 4 | (0x7 if number & 0xFF == FTB_TIMEOUT else 0x1)
    for n, c in enumerate(COMPONENTS, start=1):
        if c.number == number:
            return 0x2A00 | n
    raise KeyError(f"DTC 0x{number:06X} is not in the catalogue")


# ---------------------------------------------------------------------------------- DIDs
DID_SOFTWARE = 0xF1A0
DID_VEHICLE_SPEED = 0x4A10
DID_ENGINE_SPEED = 0x4A11
DID_GEAR = 0x4A12
DID_CLUTCH_TEMPS = 0x4A13
DID_KISS_POINTS = 0x4A14
DID_DTC_COUNT = 0x4A15
DID_CREEP = 0x4B00
SOFTWARE_VERSION = "SDQ6-EX-0102"
CREEP_MAX_NM = 60.0
SNAPSHOT_RECORD = 0x10
SNAPSHOT_DIDS = (DID_GEAR, DID_VEHICLE_SPEED, DID_ENGINE_SPEED)
NRC_GENERAL, NRC_SERVICE, NRC_SUBFUNCTION, NRC_LENGTH = 0x10, 0x11, 0x12, 0x13
NRC_CONDITIONS, NRC_RANGE, NRC_SESSION = 0x22, 0x31, 0x7F
P2_MS, P2_STAR_MS, S3_MS = 25, 2000, 4000
AVAILABILITY = 0xFF


@dataclass(frozen=True)
class Values:
    """The physical values the DIDs and snapshots carry, read from the reference node."""

    vehicle_kmh: float
    engine_rpm: float
    gear_actual: int
    gear_target: int
    shift_active: bool
    limp_home: bool
    temps_c: tuple[float, float]
    kiss_bar: tuple[float, float]
    creep_nm: float


def _u(value: float, scale: float, offset: float, fmt: str) -> bytes:
    top = (1 << (8 * struct.calcsize(fmt))) - 1
    raw = round((value - offset) / scale)
    return struct.pack(">" + fmt, min(max(raw, 0), top))


def encode_did(did: int, v: Values, dtc_count: int) -> bytes | None:
    """The DID's bytes in this TCU's own layouts (tcu_description.yaml), None if unknown."""
    if did == DID_SOFTWARE:
        return SOFTWARE_VERSION.encode("ascii")
    if did == DID_VEHICLE_SPEED:
        return _u(v.vehicle_kmh, 0.1, 0.0, "H")
    if did == DID_ENGINE_SPEED:
        return _u(v.engine_rpm, 0.25, 0.0, "H")
    if did == DID_GEAR:  # actual:4 target:4 | shift_active:1 limp_home:1 reserved:6
        return bytes([(v.gear_actual & 0xF) << 4 | (v.gear_target & 0xF),
                      int(v.shift_active) << 7 | int(v.limp_home) << 6])  # fmt: skip
    if did == DID_CLUTCH_TEMPS:
        return _u(v.temps_c[0], 1.0, -40.0, "B") + _u(v.temps_c[1], 1.0, -40.0, "B")
    if did == DID_KISS_POINTS:
        return _u(v.kiss_bar[0], 0.02, 0.0, "B") + _u(v.kiss_bar[1], 0.02, 0.0, "B")
    if did == DID_DTC_COUNT:
        return struct.pack(">H", min(dtc_count, 0xFFFF))
    if did == DID_CREEP:
        return _u(v.creep_nm, 0.5, 0.0, "H")
    return None


# ---------------------------------------------------------------------------------- memory
@dataclass
class Entry:
    """One DTC of the catalogue and its state in the fault memory."""

    number: int
    lamp: bool
    latched: bool
    status: int = 0x50  # testNotCompletedSinceLastClear, testNotCompletedThisOperationCycle
    failing_s: float = 0.0
    passing_s: float = 0.0
    occurrences: int = 0
    aging: int = 0
    stored: bool = False
    snapshot: bytes = b""
    latched_on: bool = False
    failed_ns: int = 0
    """When testFailed was last set (the newest active DTC is on TCU_STATUS)."""


@dataclass
class FaultMemory:
    """ISO 14229-1 status bits, occurrence and aging counters, one snapshot per DTC."""

    entries: dict[int, Entry] = field(default_factory=dict)
    stored_since_clear: int = 0

    def add(self, number: int, lamp: bool, latched: bool) -> None:
        self.entries[number] = Entry(number, lamp, latched)

    def fail(self, e: Entry, now_ns: int, snapshot: Callable[[], bytes]) -> None:
        if e.status & 0x01:
            return
        e.failed_ns = now_ns
        first = not e.status & 0x02
        e.status |= 0x01 | 0x02 | 0x04 | 0x08 | 0x20
        e.status &= ~0x50 & 0xFF
        if e.lamp:
            e.status |= 0x80
        e.aging = 0
        if first:
            e.occurrences = min(e.occurrences + 1, 0xFF)
        if not e.stored:
            e.stored = True
            e.snapshot = snapshot()
            self.stored_since_clear += 1
        e.latched_on = e.latched

    def pass_(self, e: Entry) -> None:
        e.status &= ~0x50 & 0xFF
        if e.latched_on:
            return
        e.status &= ~0x01 & 0xFF
        if e.status & 0x80 and not e.status & 0x01:
            e.status &= ~0x80 & 0xFF

    def end_cycle(self) -> None:
        """Ignition off: latches release, pending and aging follow the cycle's result."""
        for e in self.entries.values():
            e.latched_on = False
            failed = bool(e.status & 0x02)
            if not failed and not e.status & 0x40:
                e.status &= ~0x04 & 0xFF
            if e.status & 0x08 and not failed:
                e.aging += 1
                if e.aging >= AGING_CYCLES:
                    e.status &= ~(0x08 | 0x80) & 0xFF
                    e.stored, e.snapshot, e.aging = False, b"", 0
            e.status &= ~0x01 & 0xFF

    def start_cycle(self) -> None:
        for e in self.entries.values():
            e.status = (e.status & ~0x02 & 0xFF) | 0x40
            e.failing_s = e.passing_s = 0.0

    def clear(self) -> None:
        for number, e in self.entries.items():
            self.entries[number] = Entry(number, e.lamp, e.latched)
        self.stored_since_clear = 0

    @property
    def active_code(self) -> int:
        """The status code of the newest DTC with testFailed set (0: none)."""
        active = [e for e in self.entries.values() if e.status & 0x01]
        if not active:
            return 0
        return status_code(max(active, key=lambda e: e.failed_ns).number)

    @property
    def count(self) -> int:
        return sum(e.stored for e in self.entries.values())
