"""Fault reactions: each fault raises its DTC in TCU_STATUS terms and the limp-home reaction.

Direct loop; a sensor hook plays the CAN supervision (an input group invalid) or a wrong
sensor, the plant's actuator faults play the hardware, an output hook an engine that ignores
the torque request.
"""

from __future__ import annotations

from hil.tcu.dtc import Dtc
from hil.tcu.values import TcuInputs, TcuState
from plant.interface import PlantInputs
from tests.tcu.harness import DirectLoop, Sample


def _full(t: float, p: PlantInputs) -> None:
    p.selector = 3
    p.pedal_pct = 100.0


def _cruise(t: float, p: PlantInputs) -> None:
    p.selector = 3
    p.pedal_pct = 40.0


def _between(loop: DirectLoop, a: float, b: float) -> list[Sample]:
    return [s for s in loop.samples if a <= s.t < b]


def _shifts_between(loop: DirectLoop, a: float, b: float) -> list[tuple[int, int]]:
    return [(f, t) for start, f, t, _, _ in loop.tcu.shift_log if a <= start / 1e9 < b]


def test_engine_message_missing_holds_the_gear_then_heals() -> None:
    loop = DirectLoop()

    def hook(t: float, tin: TcuInputs) -> None:
        tin.engine_valid = not 4.0 <= t < 8.0

    loop.sensor_hook = hook
    loop.run(11.0, _full)
    during = _between(loop, 4.1, 8.0)
    assert all(s.out["dtc"] == Dtc.ENGINE_MSG_LOST for s in during)
    assert all(s.out["state"] == TcuState.LIMP_HOME for s in during)
    assert _shifts_between(loop, 4.0, 8.0) == []
    assert all(s.out["iv"] == 0 for s in during)
    assert min(s.speed_kmh for s in during) > 50.0, "the car lost its drive"
    late = _between(loop, 9.5, 11.0)
    assert all(s.out["dtc"] == 0 and s.out["state"] == TcuState.NORMAL for s in late)
    assert loop.tcu.out.dtc_count == 1
    assert _shifts_between(loop, 8.0, 11.0), "shifting did not resume after the message healed"


def test_speed_message_missing_holds_the_gear() -> None:
    loop = DirectLoop()

    def hook(t: float, tin: TcuInputs) -> None:
        tin.shaft_speeds_valid = t < 3.0

    loop.sensor_hook = hook
    loop.run(8.0, _full)
    after = _between(loop, 3.1, 8.0)
    assert all(s.out["dtc"] == Dtc.SHAFT_SPEED_MSG_LOST for s in after)
    assert all(s.out["state"] == TcuState.LIMP_HOME for s in after)
    assert _shifts_between(loop, 3.0, 8.0) == []
    gears = {s.gear for s in after}
    assert len(gears) == 1 and gears != {0}, "the gear was not held"


def test_output_speed_implausible_latches_limp_home() -> None:
    loop = DirectLoop()

    def hook(t: float, tin: TcuInputs) -> None:
        if t >= 5.0:
            tin.output_speed_rpm *= 1.5

    loop.sensor_hook = hook
    loop.run(9.0, _cruise)
    mem = loop.tcu.diagnostics.memory
    assert mem.is_active(Dtc.OUTPUT_SPEED_IMPLAUSIBLE)
    raised = mem.raised_ns[Dtc.OUTPUT_SPEED_IMPLAUSIBLE] / 1e9
    assert 5.0 < raised < 5.6
    late = _between(loop, raised + 0.02, 9.0)
    assert all(s.out["state"] == TcuState.LIMP_HOME for s in late)
    assert _shifts_between(loop, raised, 9.0) == []


def test_clutch_not_reaching_pressure_limps_on_the_other_shaft() -> None:
    loop = DirectLoop()
    loop.plant.faults.clutch2_stuck = True  # clutch 2 holds 0 bar whatever is commanded
    loop.run(12.0, _full)
    mem = loop.tcu.diagnostics.memory
    assert mem.is_active(Dtc.CLUTCH2_PRESSURE_LOW)
    raised = mem.raised_ns[Dtc.CLUTCH2_PRESSURE_LOW] / 1e9
    late = _between(loop, raised + 1.5, 12.0)
    assert all(s.out["state"] == TcuState.LIMP_HOME for s in late)
    assert {s.gear for s in late} <= {0, 1, 3, 5}  # 0: a same-shaft change goes via neutral
    assert loop.samples[-1].gear in (3, 5)
    assert loop.samples[-1].speed_kmh > 60.0, "limp home should still drive on the odd gears"


def test_weak_clutch_slip_is_detected() -> None:
    loop = DirectLoop()
    loop.plant.faults.clutch2_capacity_factor = 0.35  # a worn clutch 2: 35 % of its torque
    loop.run(8.0, _full)
    mem = loop.tcu.diagnostics.memory
    assert mem.stored == [Dtc.CLUTCH2_SLIP]
    assert not loop.tcu.diagnostics.shaft_ok[2]
    assert loop.tcu.out.limp_home == 1


def test_synchroniser_that_will_not_engage() -> None:
    loop = DirectLoop()
    loop.plant.faults.sync_fail_rails = frozenset({3})  # rail 3: gears 2 and 4
    loop.run(14.0, _full)
    mem = loop.tcu.diagnostics.memory
    assert mem.is_active(Dtc.SYNC_RAIL3_FAILED)
    raised = mem.raised_ns[Dtc.SYNC_RAIL3_FAILED] / 1e9
    retries = loop.cal.timeouts.sync_retries + 1
    assert raised >= retries * loop.cal.timeouts.sync_ms / 1000.0
    assert loop.tcu.out.limp_home == 1
    assert {s.gear for s in loop.samples} & {2, 4} == set()
    assert loop.samples[-1].speed_kmh > 60.0, "limp home should still drive without 2 and 4"
    assert abs(loop.plant.truth.rail3_position_mm) < 1.0, "the blocked fork was not withdrawn"


def test_engine_not_following_the_torque_request() -> None:
    loop = DirectLoop()

    def ignore(t: float, p: PlantInputs) -> None:
        p.engine_intervention = 0

    loop.output_hook = ignore
    loop.run(20.0, _full)
    mem = loop.tcu.diagnostics.memory
    assert mem.is_active(Dtc.ENGINE_INTERVENTION_IGNORED)
    assert not loop.tcu.diagnostics.intervention_ok
    raised = mem.raised_ns[Dtc.ENGINE_INTERVENTION_IGNORED] / 1e9
    assert loop.tcu.out.tcu_state == TcuState.DEGRADED
    later = [k for s, *_ in loop.tcu.shift_log if s / 1e9 > raised for k in [s]]
    assert later, "no shift after the reaction"
    after = _between(loop, raised + 0.05, 20.0)
    assert all(s.out["iv"] == 0 for s in after), "intervention still requested"
    assert [g for _, _, g, _, _ in loop.tcu.shift_log][-1] == 6


def test_no_inputs_at_start_is_safe_state() -> None:
    loop = DirectLoop()

    def hook(t: float, tin: TcuInputs) -> None:
        for group in ("engine", "shaft_speeds", "rails"):
            setattr(tin, group + "_valid", False)

    loop.sensor_hook = hook
    loop.run(2.0, _full)
    assert loop.tcu.out.tcu_state == TcuState.SAFE_STATE
    assert loop.tcu.diagnostics.memory.is_active(Dtc.NO_INPUTS_AT_START)
    assert all(s.out["p1"] == 0.0 and s.out["p2"] == 0.0 for s in loop.samples)
    assert loop.samples[-1].speed_kmh < 0.1
