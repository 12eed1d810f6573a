"""Work the TCU skips per cycle changes no result: the fault memory knows which passes would
change nothing, and the message monitors that stopped on a healthy bus report again as soon as
the memory or a message asks for it."""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.diagnostics import Diagnostics, DtcMemory
from hil.tcu.dtc import Dtc
from hil.tcu.values import INPUT_GROUPS, TcuInputs, TcuOutputs

CYCLE_NS = 10_000_000


def test_memory_settled_means_a_pass_would_change_nothing() -> None:
    mem = DtcMemory()
    engine = {Dtc.ENGINE_MSG_LOST}
    assert not mem.settled(engine)  # 0x50: not tested since the clear, nor this cycle
    mem.passed(Dtc.ENGINE_MSG_LOST)
    assert mem.settled(engine) and mem.records[Dtc.ENGINE_MSG_LOST].status_byte == 0x00
    mem.fail(Dtc.ENGINE_MSG_LOST, 1)
    assert not mem.settled(engine)
    mem.passed(Dtc.ENGINE_MSG_LOST)
    assert mem.settled(engine)
    mem.fail(Dtc.CLUTCH1_SLIP, 2)
    mem.passed(Dtc.CLUTCH1_SLIP)  # latched: still failed until the cycle ends
    assert not mem.settled({Dtc.CLUTCH1_SLIP}) and mem.is_active(Dtc.CLUTCH1_SLIP)
    mem.end_cycle()
    mem.start_cycle()
    assert not mem.settled(engine)  # a new operation cycle: not completed this cycle
    mem.passed(Dtc.ENGINE_MSG_LOST)
    mem.passed(Dtc.CLUTCH1_SLIP)
    assert mem.settled(engine | {Dtc.CLUTCH1_SLIP})
    mem.clear()
    assert not mem.settled(engine)


def _healthy_inputs() -> TcuInputs:
    """Every message valid, values that no monitor objects to (standstill, clutches open)."""
    inp = TcuInputs()
    for group in INPUT_GROUPS:
        setattr(inp, group + "_valid", True)
    inp.line_pressure_bar = 18.0
    inp.engine_speed_rpm = 800.0
    inp.oil_temp_c = inp.clutch1_temp_c = inp.clutch2_temp_c = 80.0
    return inp


def _run(diag: Diagnostics, inp: TcuInputs, cycles: int, start: int) -> int:
    for i in range(start, start + cycles):
        diag.update(
            inp,
            i * CYCLE_NS,
            CYCLE_NS / 1e9,
            commands=TcuOutputs(),
            locked_shaft=0,
            engaged=(0, 0),
            failed_rail=None,
        )
    return start + cycles


def test_settled_message_monitors_report_again_when_needed(cal: TcuCalibration) -> None:
    diag = Diagnostics(cal)
    inp = _healthy_inputs()
    cycle = _run(diag, inp, 200, 0)  # 2 s: past the enable delay and the heal time
    wheels = diag.memory.records[Dtc.WHEEL_SPEED_MSG_LOST]
    assert wheels.status_byte == 0x00 and diag.memory.stored == []
    # a failure reported from outside the monitor (as a test may): the valid message heals it
    # at the next cycle, as it would had the monitor never stopped
    diag.memory.fail(Dtc.WHEEL_SPEED_MSG_LOST, cycle * CYCLE_NS)
    assert diag.memory.is_active(Dtc.WHEEL_SPEED_MSG_LOST)
    cycle = _run(diag, inp, 1, cycle)
    assert not diag.memory.is_active(Dtc.WHEEL_SPEED_MSG_LOST)
    # a new operation cycle on the same memory: the next pass completes the test again
    diag.memory.start_cycle()
    assert wheels.status.test_not_completed_this_operation_cycle
    cycle = _run(diag, inp, 1, cycle)
    assert not wheels.status.test_not_completed_this_operation_cycle
    # a message lost after the monitors stopped: its reaction at once, its code after the
    # debounce
    inp.wheels_valid = False
    cycle = _run(diag, inp, 1, cycle)
    assert diag.degraded and not diag.memory.is_active(Dtc.WHEEL_SPEED_MSG_LOST)
    _run(diag, inp, round(cal.diagnostics.comm_fault_ms / 10), cycle)
    assert diag.memory.is_active(Dtc.WHEEL_SPEED_MSG_LOST)


def test_restarted_monitors_heal_only_after_the_heal_time(cal: TcuCalibration) -> None:
    """After a clear the monitors restart: a valid message passes its test again only once it
    has been valid for ``heal_ms`` (the stopped monitors start counting again)."""
    diag = Diagnostics(cal)
    inp = _healthy_inputs()
    cycle = _run(diag, inp, 200, 0)
    diag.memory.clear()
    diag.restart_monitors()
    heal_cycles = round(cal.diagnostics.heal_ms / 10)
    cycle = _run(diag, inp, heal_cycles - 1, cycle)
    engine = diag.memory.records[Dtc.ENGINE_MSG_LOST]
    assert engine.status.test_not_completed_since_last_clear
    _run(diag, inp, 1, cycle)
    assert not engine.status.test_not_completed_since_last_clear


def test_restarted_monitors_still_take_the_snapshot(cal: TcuCalibration) -> None:
    """The debounced tests are bound to the memory and the snapshot at construction: the ones
    a clear restarts keep the snapshot."""
    snapshot = {0x0101: b"\x03\x20"}
    diag = Diagnostics(cal, snapshot=lambda: snapshot)
    inp = _healthy_inputs()
    cycle = _run(diag, inp, 200, 0)
    diag.memory.clear()
    diag.restart_monitors()
    inp.line_pressure_bar = 0.0
    _run(diag, inp, round(cal.diagnostics.line_pressure_fault_ms / 10) + 1, cycle)
    record = diag.memory.records[Dtc.LINE_PRESSURE_LOW]
    assert diag.memory.is_active(Dtc.LINE_PRESSURE_LOW) and record.snapshot == snapshot
