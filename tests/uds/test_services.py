"""Every service, sub-function and NRC of the reference TCU's UDS server, through the bench's
tester (can-isotp + udsoncan codecs) on a virtual bus in virtual time."""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

import pytest
from udsoncan import Response, services

from hil.tcu.dtc import UDS_NUMBERS, Dtc
from hil.tcu.dtc_memory import INITIAL_STATUS
from hil.uds import requests as rq
from hil.uds.description import SNAPSHOT_DIDS, did_config, find_did
from tests.uds.rig import Rig

CLUTCH1 = UDS_NUMBERS[Dtc.CLUTCH1_PRESSURE_LOW]
WHEELS = UDS_NUMBERS[Dtc.WHEEL_SPEED_MSG_LOST]


def _fail(rig: Rig, code: Dtc) -> None:
    rig.node.memory.fail(code, rig.now, rig.node.controller.snapshot)


def _nrc(rig: Rig, request: bytes, *, functional: bool = False) -> int | None:
    return rig.ask(request, functional=functional).nrc


def _interpret_dtcs(payload: bytes, sub: int) -> services.ReadDTCInformation.ResponseData:
    response = Response.from_payload(payload)
    services.ReadDTCInformation.interpret_response(
        response, sub, extended_data_size=1, didconfig=did_config()
    )
    return response.service_data  # type: ignore[return-value]


# ------------------------------------------------------------------ 0x10, 0x3E
def test_session_control_reports_p2_and_p2_star(rig: Rig) -> None:
    exchange = rig.ask(rq.session_control(0x03))
    assert exchange.outcome == "positive"
    response = Response.from_payload(exchange.final or b"")
    services.DiagnosticSessionControl.interpret_response(response)
    data = response.service_data
    assert data.session_echo == 0x03
    assert data.p2_server_max == pytest.approx(0.050)
    assert data.p2_star_server_max == pytest.approx(5.0)
    assert rig.node.uds is not None and rig.node.uds.server.session == 0x03
    assert rig.tester.p2_ms == 50.0 and rig.tester.p2_star_ms == 5000.0
    assert rig.ask(rq.session_control(0x01)).outcome == "positive"
    assert rig.node.uds.server.session == 0x01


def test_session_control_refusals(rig: Rig) -> None:
    assert _nrc(rig, rq.session_control(0x02)) == 0x12  # programming: not supported
    assert _nrc(rig, bytes((0x10,))) == 0x13
    assert _nrc(rig, bytes((0x10, 0x03, 0x00))) == 0x13


def test_extended_session_ends_after_s3_without_requests(rig: Rig) -> None:
    assert rig.ask(rq.session_control(0x03)).outcome == "positive"
    server = rig.node.uds.server  # type: ignore[union-attr]
    rig.run_ms(4900)
    assert server.session == 0x03
    rig.run_ms(200)
    assert server.session == 0x01


def test_tester_present_keeps_the_extended_session(rig: Rig) -> None:
    assert rig.ask(rq.session_control(0x03)).outcome == "positive"
    rig.tester.set_tester_present(True)
    rig.run_ms(12_000)
    assert rig.node.uds.server.session == 0x03  # type: ignore[union-attr]
    present = [e for e in rig.tester.exchanges if e.label == "tester present"]
    assert len(present) >= 6 and all(e.outcome == "suppressed" for e in present)
    assert all(e.functional for e in present)
    rig.tester.set_tester_present(False)
    rig.run_ms(5200)
    assert rig.node.uds.server.session == 0x01  # type: ignore[union-attr]


def test_tester_present(rig: Rig) -> None:
    exchange = rig.ask(rq.tester_present(suppress=False))
    assert exchange.final == bytes((0x7E, 0x00))
    suppressed = rig.ask(rq.tester_present())
    assert suppressed.outcome == "suppressed" and suppressed.responses == []
    assert _nrc(rig, bytes((0x3E, 0x01))) == 0x12
    assert _nrc(rig, bytes((0x3E,))) == 0x13


# ------------------------------------------------------------------ 0x11
def test_hard_reset_restarts_the_strategy_and_keeps_the_fault_memory(rig: Rig) -> None:
    _fail(rig, Dtc.WHEEL_SPEED_MSG_LOST)
    before = rig.node.controller
    assert rig.ask(rq.session_control(0x03)).outcome == "positive"
    exchange = rig.ask(rq.ecu_reset(0x01))
    assert exchange.final == bytes((0x51, 0x01))
    rig.run_ms(20)
    assert rig.node.controller is not before and rig.node.resets == 1
    assert rig.node.uds.server.session == 0x01  # type: ignore[union-attr]
    assert rig.node.memory.records[Dtc.WHEEL_SPEED_MSG_LOST].status.confirmed


def test_hard_reset_refusals(rig: Rig) -> None:
    assert _nrc(rig, rq.ecu_reset(0x02)) == 0x12  # key off/on reset: not supported
    assert _nrc(rig, bytes((0x11,))) == 0x13
    ctl = rig.node.controller
    # a moving car (no inputs: the last output speed)
    ctl.state.out_rpm = 30.0 / ctl.state.kmh_per_rpm
    assert _nrc(rig, rq.ecu_reset(0x01)) == 0x22
    assert rig.node.resets == 0


# ------------------------------------------------------------------ 0x19
def test_dtc_by_status_mask_and_count(rig: Rig) -> None:
    assert _interpret_dtcs(rig.ask(rq.read_dtcs(0x2F)).final or b"", 2).dtcs == []
    # mask 0xFF matches the "test not completed" bits too: every DTC, as ISO 14229-1 says
    assert len(_interpret_dtcs(rig.ask(rq.read_dtcs(0xFF)).final or b"", 2).dtcs) == len(Dtc)
    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    _fail(rig, Dtc.WHEEL_SPEED_MSG_LOST)
    rig.node.memory.passed(Dtc.WHEEL_SPEED_MSG_LOST)  # healed: confirmed, no longer failed
    data = _interpret_dtcs(rig.ask(rq.read_dtcs(0x09)).final or b"", 2)
    by_id = {d.id: d.status for d in data.dtcs}
    assert set(by_id) == {CLUTCH1, WHEELS}
    assert data.status_availability.get_byte_as_int() == 0xFF
    assert by_id[CLUTCH1].test_failed and by_id[CLUTCH1].confirmed
    assert not by_id[WHEELS].test_failed and by_id[WHEELS].confirmed
    assert by_id[CLUTCH1].get_byte_as_int() == 0x2F | 0x80  # + warning lamp (limp home)
    only_failed = _interpret_dtcs(rig.ask(rq.read_dtcs(0x01)).final or b"", 2)
    assert [d.id for d in only_failed.dtcs] == [CLUTCH1]
    count = _interpret_dtcs(rig.ask(rq.read_dtc_count(0x08)).final or b"", 1)
    assert count.dtc_count == 2 and count.dtc_format == 0x01
    # every supported DTC is reported by 0x0A, the untouched ones with status 0x50
    supported = _interpret_dtcs(rig.ask(rq.read_supported_dtcs()).final or b"", 0x0A)
    assert {d.id for d in supported.dtcs} == set(UDS_NUMBERS.values())
    untouched = [d for d in supported.dtcs if d.id not in (CLUTCH1, WHEELS)]
    assert {d.status.get_byte_as_int() for d in untouched} == {INITIAL_STATUS}


def test_snapshot_at_first_failure(rig: Rig) -> None:
    ctl = rig.node.controller
    ctl._inp.clutch1_temp_c, ctl._inp.clutch2_temp_c = 123.4, 88.0
    ctl.state.n_e, ctl.state.speed = 2100.0, 42.5
    ctl.out.gear_actual, ctl.out.gear_target = 3, 4
    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    ctl.state.n_e = 900.0  # later failures do not overwrite the first snapshot
    rig.node.memory.passed(Dtc.CLUTCH1_PRESSURE_LOW)
    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    exchange = rig.ask(rq.read_dtc_snapshot(CLUTCH1, 0xFF))
    data = _interpret_dtcs(exchange.final or b"", 4)
    (dtc,) = data.dtcs
    assert dtc.id == CLUTCH1
    assert {s.record_number for s in dtc.snapshots} == {0x01}
    values = {s.did: s.data for s in dtc.snapshots}  # type: ignore[attr-defined]
    assert set(values) == set(SNAPSHOT_DIDS)
    assert values[0x0100]["vehicle_speed"] == pytest.approx(42.5)
    assert values[0x0101]["engine_speed"] == 2100.0
    assert values[0x0102] == {"actual": 3.0, "target": 4.0}
    assert values[0x0103]["clutch1"] == pytest.approx(123.4)
    assert values[0x0103]["clutch2"] == pytest.approx(88.0)
    # record 0x01 alone gives the same; a DTC without a failure has no record
    assert rig.ask(rq.read_dtc_snapshot(CLUTCH1, 0x01)).final == exchange.final
    empty = _interpret_dtcs(rig.ask(rq.read_dtc_snapshot(WHEELS, 0xFF)).final or b"", 4)
    assert empty.dtcs[0].snapshots == []


def test_extended_data_counts_occurrences_and_aging(rig: Rig) -> None:
    for _ in range(3):
        _fail(rig, Dtc.WHEEL_SPEED_MSG_LOST)
        rig.node.memory.passed(Dtc.WHEEL_SPEED_MSG_LOST)
    memory = rig.node.memory
    memory.end_cycle()  # it failed this cycle: no aging
    memory.start_cycle()
    memory.passed(Dtc.WHEEL_SPEED_MSG_LOST)
    memory.end_cycle()  # a cycle completed without failure: aging 1
    memory.start_cycle()
    final = rig.ask(rq.read_dtc_extended(WHEELS, 0xFF)).final or b""
    assert final[:6] == bytes((0x59, 0x06)) + WHEELS.to_bytes(3, "big") + bytes((final[5],))
    assert final[6:] == bytes((0x01, 3, 0x02, 1))  # occurrence 3, aging 1
    only_aging = rig.ask(rq.read_dtc_extended(WHEELS, 0x02)).final or b""
    assert only_aging[6:] == bytes((0x02, 1))
    data = _interpret_dtcs(rig.ask(rq.read_dtc_extended(WHEELS, 0x01)).final or b"", 6)
    assert data.dtcs[0].extended_data[0].raw_data == bytes((3,))


def test_read_dtc_information_refusals(rig: Rig) -> None:
    assert _nrc(rig, bytes((0x19, 0x03))) == 0x12  # snapshot identification: not supported
    assert _nrc(rig, bytes((0x19, 0x42, 0xFF, 0xFF, 0xFF))) == 0x12
    assert _nrc(rig, bytes((0x19, 0x02))) == 0x13  # no mask
    assert _nrc(rig, bytes((0x19,))) == 0x13
    assert _nrc(rig, bytes((0x19, 0x04, 0x07, 0x46))) == 0x13
    assert _nrc(rig, rq.read_dtc_snapshot(0x123456, 0xFF)) == 0x31  # no such DTC
    assert _nrc(rig, rq.read_dtc_snapshot(CLUTCH1, 0x05)) == 0x31  # no such record
    assert _nrc(rig, rq.read_dtc_extended(CLUTCH1, 0x10)) == 0x31


# ------------------------------------------------------------------ 0x14
def test_clear_answers_response_pending_then_clears(rig: Rig) -> None:
    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    exchange = rig.ask(rq.clear_dtcs())
    assert exchange.outcome == "positive" and exchange.final == bytes((0x54,))
    assert exchange.pending_count == 1
    assert exchange.responses[0][1] == bytes((0x7F, 0x14, 0x78))
    assert exchange.latency_ms is not None and exchange.latency_ms <= 50.0  # within P2
    assert exchange.final_latency_ms is not None and 100.0 <= exchange.final_latency_ms <= 5000.0
    assert rig.node.memory.count == 0
    record = rig.node.memory.records[Dtc.CLUTCH1_PRESSURE_LOW]
    assert record.status_byte == INITIAL_STATUS and record.snapshot is None


def test_clear_refusals_and_busy(rig: Rig) -> None:
    assert _nrc(rig, rq.clear_dtcs(0x000100)) == 0x31  # a group the TCU does not have
    assert _nrc(rig, bytes((0x14, 0xFF, 0xFF))) == 0x13
    first = rig.tester.submit(rq.clear_dtcs())
    rig.run_ms(30)  # the 0x78 is out, the write is running
    assert first.pending_count == 1 and first.done_ns is None
    # a second tester on the same server: busy while the write runs
    server = rig.node.uds.server  # type: ignore[union-attr]
    assert server.handle(rq.read_dtcs(0xFF), rig.now) == bytes((0x7F, 0x19, 0x21))
    rig.run_ms(200)
    assert first.outcome == "positive"


# ------------------------------------------------------------------ 0x22, 0x2E
def test_read_data_by_identifier(rig: Rig) -> None:
    dids = [0xF195, 0x0100, 0x0101, 0x0102, 0x0103, 0x0104, 0x0105, 0x0110]
    _fail(rig, Dtc.BRAKE_MSG_LOST)
    exchange = rig.ask(rq.read_did(dids, did_config()))
    response = Response.from_payload(exchange.final or b"")
    services.ReadDataByIdentifier.interpret_response(response, dids, did_config())
    values = response.service_data.values
    assert values[0xF195].startswith("DCTHIL REF ") and len(values[0xF195]) == 16
    assert values[0x0102] == {"actual": 0.0, "target": 0.0}
    assert values[0x0104] == {"clutch1": 0.8, "clutch2": 0.8}  # the calibration's kiss point
    assert values[0x0105] == {"dtc_count": 1.0}
    assert values[0x0110] == {"creep_torque": 30.0}
    # an unsupported DID among supported ones is left out; none supported: 0x31
    mixed = rig.ask(bytes((0x22, 0x01, 0x02, 0xAB, 0xCD))).final or b""
    assert mixed[:3] == bytes((0x62, 0x01, 0x02)) and len(mixed) == 5
    assert _nrc(rig, bytes((0x22, 0xAB, 0xCD))) == 0x31
    assert _nrc(rig, bytes((0x22, 0x01))) == 0x13
    assert _nrc(rig, bytes((0x22,)) + bytes(18)) == 0x13  # 9 DIDs: too many


def test_write_calibration_did_only_in_the_extended_session(rig: Rig) -> None:
    codec = find_did(0x0110).codec()  # type: ignore[union-attr]
    assert _nrc(rig, rq.write_did(0x0110, 45, codec)) == 0x7F  # default session
    assert rig.ask(rq.session_control(0x03)).outcome == "positive"
    exchange = rig.ask(rq.write_did(0x0110, 45, codec))
    assert exchange.final == bytes((0x6E, 0x01, 0x10)) and exchange.pending_count == 1
    assert rig.node.controller.engage.creep_torque_nm == 45.0
    assert _nrc(rig, rq.write_did(0x0110, 120, codec)) == 0x31  # above 100 Nm
    assert _nrc(rig, bytes((0x2E, 0x01, 0x10, 0x01, 0x02))) == 0x13  # two bytes for one
    assert _nrc(rig, bytes((0x2E, 0x01, 0x02, 0x03))) == 0x31  # gear: not writable
    assert _nrc(rig, bytes((0x2E, 0x01))) == 0x13
    # non-volatile: the written value survives a reset
    assert rig.ask(rq.ecu_reset()).outcome == "positive"
    rig.run_ms(20)
    assert rig.node.controller.engage.creep_torque_nm == 45.0
    read = rig.ask(rq.read_did([0x0110], did_config())).final or b""
    assert read == bytes((0x62, 0x01, 0x10, 45))


# ------------------------------------------------------------------ other services, addressing
def test_unknown_services_and_functional_addressing(rig: Rig) -> None:
    assert _nrc(rig, bytes((0x31, 0x01, 0x02, 0x03))) == 0x11  # RoutineControl: not served
    assert _nrc(rig, bytes((0x27, 0x01))) == 0x11
    # functional requests: answered on the physical response id, NRC 0x11/0x12/0x31 suppressed
    answered = rig.ask(rq.session_control(0x01), functional=True)
    assert answered.outcome == "positive"
    for request in (bytes((0x31, 0x01)), rq.session_control(0x02), bytes((0x22, 0xAB, 0xCD))):
        assert rig.ask(request, functional=True).outcome == "timeout"
    assert _nrc(rig, bytes((0x22, 0x01)), functional=True) == 0x13  # not a suppressed NRC


def test_frames_are_padded_to_eight_bytes_on_the_contract_ids(rig: Rig) -> None:
    rig.ask(rq.read_dtcs(0xFF))
    rig.ask(rq.tester_present(), functional=True)
    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    _fail(rig, Dtc.WHEEL_SPEED_MSG_LOST)
    rig.ask(rq.read_supported_dtcs())  # 26 DTCs: a multi-frame response
    requests = [m for _, m in rig.sent]
    responses = [m for _, m in rig.frames if m.arbitration_id == 0x7E9]
    assert {m.arbitration_id for m in requests} == {0x7E1, 0x7DF}
    assert all(len(m.data) == 8 and not m.is_extended_id for m in requests + responses)
    assert requests[0].data == bytes((0x03, 0x19, 0x02, 0xFF, 0xCC, 0xCC, 0xCC, 0xCC))
    assert responses[-1].data[0] >> 4 == 0x2  # consecutive frames
    assert any(m.data[0] >> 4 == 0x3 for m in requests)  # the tester's flow control


def test_no_wall_clock_is_read_in_virtual_time(rig: Rig, monkeypatch: pytest.MonkeyPatch) -> None:
    """can-isotp's timers read the injected clock: a multi-frame exchange with can-isotp's
    wall clock broken (its modules' ``time``) still completes, and its timeouts follow the
    virtual clock."""
    import isotp.protocol
    import isotp.tools

    class Broken:
        def __getattr__(self, name: str) -> object:
            raise AssertionError(f"can-isotp read the wall clock (time.{name})")

    _fail(rig, Dtc.CLUTCH1_PRESSURE_LOW)
    monkeypatch.setattr(isotp.tools, "time", Broken())
    monkeypatch.setattr(isotp.protocol, "time", Broken())
    exchange = rig.ask(rq.read_supported_dtcs())
    assert exchange.outcome == "positive" and len(exchange.final or b"") == 3 + 4 * len(Dtc)
    # a first frame whose consecutive frames never come: the receiver's N_Cr timeout (1 s of
    # virtual time) ends the reception, reported as an ISO-TP error
    link = rig.tester.link
    first_frame = bytes((0x10, 0x20, 0x59, 0x02, 0xFF, 0, 0, 0))
    import can

    link.feed(can.Message(arbitration_id=0x7E9, data=first_frame, is_extended_id=False))
    link.step()
    assert link._physical.is_rx_active()
    rig.now += 999_000_000
    link.step()
    assert link._physical.is_rx_active()
    rig.now += 2_000_000
    link.step()
    assert not link._physical.is_rx_active()
    assert any("ConsecutiveFrameTimeout" in e for e in link.errors)


def test_status_byte_layout_matches_udsoncan(rig: Rig) -> None:
    _fail(rig, Dtc.ENGINE_TORQUE_MSG_LOST)
    status = rig.node.memory.records[Dtc.ENGINE_TORQUE_MSG_LOST].status_byte
    # testFailed, testFailedThisOperationCycle, pending, confirmed, testFailedSinceLastClear
    assert status == 0x01 | 0x02 | 0x04 | 0x08 | 0x20
    assert struct.pack("B", status) == rq.dtc_status(status).get_byte()


# ------------------------------------------------------------------ idle server
def test_an_idle_server_does_no_iso_tp_work_per_cycle(
    rig: Rig, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No tester talking, nothing outstanding, default session: the endpoint's step returns at
    once, without even asking can-isotp's stacks whether they are idle; the next request wakes
    it (the link knows it was fed)."""
    assert rig.ask(rq.session_control(0x01)).outcome == "positive"
    rig.run_ms(20)
    uds = rig.node.uds
    assert uds is not None and uds.link.idle and not uds.server.waiting
    calls: list[str] = []

    def counted(name: str, original: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            calls.append(name)
            return original(*args, **kwargs)

        return call

    for stack in (uds.link._physical, uds.link._functional):
        for method in ("idle", "process", "transmitting"):
            monkeypatch.setattr(stack, method, counted(method, getattr(stack, method)))
    rig.run_ms(100)  # ten TCU cycles
    assert calls == []
    assert rig.ask(rq.read_did([0x0101])).outcome == "positive"
    assert "process" in calls and uds.link.idle
    assert rig.ask(rq.session_control(0x03)).outcome == "positive"
    assert uds.server.waiting  # the S3 timeout runs: the server is stepped
