"""The shipped description of the reference TCU (``builtin:reference``) says what the code does.

Each part is held to the code it describes: the DTC catalogue to hil/tcu/dtc.py's tables and the
calibration's debounce and heal times, the DIDs to hil/uds/description.py (layouts compared by
coding the same values with both codecs), the snapshot to the server's record, and the services,
sessions and timing to the UDS server itself, probed request by request.
"""

from __future__ import annotations

import pytest

from hil.description import STATUS_FIELDS, TcuDescription
from hil.description.loader import load_description
from hil.tcu.calibration import load_calibration
from hil.tcu.dtc import LATCHED, UDS_NUMBERS, WARNING_LAMP, Dtc, iso_text
from hil.tcu.dtc_memory import STATUS_AVAILABILITY, DtcMemory
from hil.tcu.signals import read_tcu_map
from hil.tcu.uds_server import ServerTiming, UdsServer
from hil.uds.description import DIDS, SNAPSHOT_DIDS, SNAPSHOT_RECORD


@pytest.fixture(scope="module")
def reference() -> TcuDescription:
    return load_description("builtin:reference")


def _debounce_ms(code: Dtc) -> float | None:
    """The reference's debounce of each code, from its calibration."""
    cal = load_calibration()
    d = cal.diagnostics
    name = code.name
    if name.endswith("_MSG_LOST"):
        return d.comm_fault_ms
    if name.endswith("SPEED_IMPLAUSIBLE"):
        return d.speed_fault_ms
    if name in ("CLUTCH1_PRESSURE_LOW", "CLUTCH2_PRESSURE_LOW"):
        return d.pressure_fault_ms
    if name.endswith("_SLIP"):
        return d.slip_fault_ms
    if code is Dtc.LINE_PRESSURE_LOW:
        return d.line_pressure_fault_ms
    if code is Dtc.ENGINE_INTERVENTION_IGNORED:
        return d.intervention_fault_ms
    if code is Dtc.NO_INPUTS_AT_START:
        return cal.timeouts.first_inputs_ms
    if name.endswith("_OVERTEMP"):
        return 0.0  # raised in the cycle the temperature passes the limit
    return None  # the synchronisers: after the retries, not after a time


def test_dtc_catalogue_is_the_code(reference: TcuDescription) -> None:
    cal = load_calibration().diagnostics
    assert reference.diagnostics is not None
    assert [d.number for d in reference.diagnostics.dtcs] == [UDS_NUMBERS[c] for c in Dtc]
    for code in Dtc:
        (entry,) = reference.dtcs_for(code.name)
        assert entry.number == UDS_NUMBERS[code]
        assert entry.name == iso_text(UDS_NUMBERS[code])
        assert entry.status_code == int(code)
        assert entry.latched == (code in LATCHED), code
        assert entry.warning_lamp == (code in WARNING_LAMP), code
        assert entry.confirm_cycles == cal.confirm_cycles
        assert entry.debounce_ms == _debounce_ms(code), code
        comm = code.name.endswith("_MSG_LOST")
        assert entry.heal_ms == (cal.heal_ms if comm else None), code
    assert reference.diagnostics.aging_cycles == cal.aging_cycles
    assert reference.diagnostics.status_availability_mask == STATUS_AVAILABILITY


def test_dids_code_as_the_reference_server_codes(reference: TcuDescription) -> None:
    assert reference.diagnostics is not None
    assert [d.did for d in reference.diagnostics.dids] == [d.did for d in DIDS]
    for definition in DIDS:
        entry = reference.did(definition.did)
        assert entry is not None
        assert entry.size == definition.size, definition.name
        assert entry.writable == definition.writable, definition.name
        if definition.text_length:
            text = "DCTHIL REF 1.2.3"
            assert entry.codec().encode(text) == definition.codec().encode(text)
            continue
        values = [f.scale * (7 + 3 * i) + f.offset for i, f in enumerate(definition.fields)]
        server = definition.codec().encode(*values)
        assert entry.codec().encode(*values) == server, definition.name
        decoded = entry.codec().decode(server)
        assert list(decoded) == [f.name for f in definition.fields]
        assert list(decoded.values()) == pytest.approx(values)
        for field, layout in zip(definition.fields, entry.fields, strict=True):
            assert (layout.unit or "") == field.unit
    creep = reference.did("calibration")
    assert creep is not None and creep.name == "creep_torque"
    (definition,) = (d for d in DIDS if d.writable)
    assert (creep.fields[0].minimum, creep.fields[0].maximum) == (
        definition.minimum,
        definition.maximum,
    )


def test_snapshot_is_the_servers_record(reference: TcuDescription) -> None:
    assert reference.snapshot_dids(SNAPSHOT_RECORD) == SNAPSHOT_DIDS
    assert reference.diagnostics is not None
    assert set(reference.diagnostics.snapshots) == {SNAPSHOT_RECORD}


class _Port:
    """The least of a TCU a UDS server needs to answer."""

    def __init__(self) -> None:
        self.memory = DtcMemory()

    def did_values(self) -> dict[int, tuple[float, ...]]:
        return {d.did: tuple(0.0 for _ in d.fields) for d in DIDS if not d.text_length}

    def write_did(self, did: int, values: tuple[float, ...]) -> None:
        pass

    def vehicle_speed_kmh(self) -> float:
        return 0.0

    def hard_reset(self) -> None:
        pass

    def clear_dtcs(self) -> None:
        pass


def _refused(server: UdsServer, request: bytes) -> int | None:
    """The NRC of the answer to ``request`` (None: not refused)."""
    response = server.handle(request, 0)
    if response is not None and response[0] == 0x7F:
        return response[2]
    return None


def test_services_and_sub_functions_are_what_the_server_serves(
    reference: TcuDescription,
) -> None:
    assert reference.diagnostics is not None
    served: dict[int, frozenset[int]] = {}
    for sid in range(0x10, 0x3F):
        server = UdsServer(_Port())
        if _refused(server, bytes([sid, 0x01, 0x00, 0x00])) == 0x11:
            continue  # serviceNotSupported
        described = reference.diagnostics.services.get(sid)
        if described is not None and not described:  # no sub-functions: the SID is enough
            served[sid] = frozenset()
            continue
        subs = set()
        for sub in range(0x80):
            server = UdsServer(_Port())
            if _refused(server, bytes([sid, sub])) != 0x12:  # subFunctionNotSupported
                subs.add(sub)
        served[sid] = frozenset(subs)
    assert served == dict(reference.diagnostics.services)


def test_sessions_and_timing_are_the_servers(reference: TcuDescription) -> None:
    diagnostics = reference.diagnostics
    assert diagnostics is not None
    for session in range(1, 0x80):
        server = UdsServer(_Port())
        accepted = _refused(server, bytes([0x10, session])) is None
        assert accepted == (session in diagnostics.sessions), hex(session)
    timing = ServerTiming.from_calibration(load_calibration().diagnostics)
    assert (diagnostics.p2_ms, diagnostics.p2_star_ms, diagnostics.s3_ms) == (
        timing.p2_ms,
        timing.p2_star_ms,
        timing.s3_ms,
    )
    (write,) = (d for d in diagnostics.dids if d.writable)
    assert write.write_sessions == {0x03}


def test_status_fields_are_what_the_reference_tcu_map_sends(reference: TcuDescription) -> None:
    spec = read_tcu_map()
    sent = {f for bus in spec.send.values() for signals in bus.values() for f in signals.values()}
    assert reference.status_fields == sent & set(STATUS_FIELDS)
    assert {"tcu_state", "active_dtc", "gear_actual"} <= reference.status_fields
