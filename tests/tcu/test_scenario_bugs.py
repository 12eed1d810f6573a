"""Regression tests for the reference-TCU bugs the scenario library found.

Each test fails on the TCU as it was before the fix: reverse raised SHAFT2_SPEED_IMPLAUSIBLE,
a down-paddle asked for the lower gear for one cycle only, a frozen ESP vehicle speed went
unnoticed (and its false wheel slip cut the engine torque), and part-throttle power-on upshifts
had a deep torque hole with the off-going clutch dragging backwards.  Direct plant <-> TCU loop
(no CAN); the scenarios check the same over CAN.
"""

from __future__ import annotations

from itertools import pairwise

from hil.tcu.calibration import TcuCalibration
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.dtc import Dtc
from hil.tcu.gearbox import REVERSE, shaft_of_gear
from hil.tcu.values import INPUT_GROUPS, TcuInputs, TcuOutputs, TcuState
from plant.interface import PlantInputs
from tests.tcu.harness import DirectLoop
from tests.tcu.metrics import shift_metrics

# ------------------------------------------------------------------ 1: reverse plausibility


def test_shaft_speeds_plausible_while_reversing(cal: TcuCalibration) -> None:
    """Output speed is signed (negative backwards), shaft sensors read magnitudes."""
    diag = Diagnostics(cal)
    inp = TcuInputs()
    for group in INPUT_GROUPS:
        setattr(inp, group + "_valid", True)
    ratio_r = cal.gearbox.overall_ratio(REVERSE)  # negative
    ratio_2 = cal.gearbox.overall_ratio(2)
    inp.output_speed_rpm = -60.0  # about 6 km/h backwards
    inp.shaft1_speed_rpm = abs(inp.output_speed_rpm * ratio_r)
    inp.shaft2_speed_rpm = abs(inp.output_speed_rpm * ratio_2)  # 2nd preselected
    kmh = abs(inp.output_speed_rpm) * 2.0 * 3.141592653589793 / 60.0 * 0.3 * 3.6
    for name in INPUT_GROUPS["wheels"]:
        setattr(inp, name, kmh)
    inp.vehicle_speed_kmh = kmh
    inp.driving_direction = 2.0
    inp.line_pressure_bar = 18.0
    inp.clutch1_pressure_bar = 3.0  # as commanded: clutch 1 locked in reverse
    inp.engine_speed_rpm = inp.shaft1_speed_rpm
    inp.oil_temp_c = inp.clutch1_temp_c = inp.clutch2_temp_c = 80.0
    commands = TcuOutputs(clutch1_pressure_cmd_bar=3.0)  # clutch 1 locked, 2 open, no intervention
    for i in range(100):  # 1 s, well past the debounce
        diag.update(
            inp,
            i * 10_000_000,
            0.01,
            commands=commands,
            locked_shaft=1,
            engaged=(REVERSE, 2),
            failed_rail=None,
        )
    assert diag.memory.stored == []
    # and a shaft sensor really reading wrong is still caught while reversing
    inp.shaft2_speed_rpm *= 2.0
    for i in range(100, 200):
        diag.update(
            inp,
            i * 10_000_000,
            0.01,
            commands=commands,
            locked_shaft=1,
            engaged=(REVERSE, 2),
            failed_rail=None,
        )
    assert diag.memory.stored == [Dtc.SHAFT2_SPEED_IMPLAUSIBLE]


def test_reversing_raises_no_dtc() -> None:
    def driver(t: float, p: PlantInputs) -> None:
        p.selector = 1 if t >= 0.5 else 0
        p.brake_pressure_bar = 30.0 if t < 1.2 else 0.0
        p.pedal_pct = 15.0 if 1.5 <= t < 5.0 else 0.0

    loop = DirectLoop()
    loop.run(5.0, driver)
    assert min(s.speed_kmh for s in loop.samples) < -3.0, "did not reverse"
    assert all(s.out["dtc"] == 0 for s in loop.samples)
    assert loop.tcu.diagnostics.memory.stored == []


# ------------------------------------------------------------------ 2: down-paddle


def test_down_paddle_request_is_held_until_the_shift() -> None:
    def driver(t: float, p: PlantInputs) -> None:
        p.selector = 3
        p.brake_pressure_bar = 30.0 if t < 0.8 else 0.0
        p.pedal_pct = 40.0 if 1.0 <= t < 7.5 else (20.0 if t >= 7.5 else 0.0)
        p.paddle_up = 1 if (3.0 <= t < 3.2 or 5.0 <= t < 5.2) else 0
        p.paddle_down = 1 if 8.0 <= t < 8.2 else 0

    loop = DirectLoop()
    loop.run(10.0, driver)
    shifts = [(f, g) for _, f, g, _, _ in loop.tcu.shift_log]
    assert shifts == [(1, 2), (2, 3), (3, 2)]
    start_32 = next(s for s, f, g, _, _ in loop.tcu.shift_log if (f, g) == (3, 2)) / 1e9
    assert 8.0 < start_32 < 8.5, "the down-shift did not start once 2nd was synchronised"
    assert loop.tcu.manual
    assert all(s.gear == 2 for s in loop.samples if s.t >= 8.8)
    # the part-load power-on downshift lifts the engine with a raise intervention (blip)
    flare = [s for s in loop.samples if s.t >= start_32 and s.mode == "shift"]
    assert any(s.out["iv"] == 2 for s in flare)


# ------------------------------------------------------------------ 3: frozen vehicle speed


def _launch_40(t: float, p: PlantInputs) -> None:
    p.selector = 3
    p.brake_pressure_bar = 30.0 if t < 0.8 else 0.0
    p.pedal_pct = 40.0 if t >= 1.0 else 0.0


def test_frozen_vehicle_speed_is_found_and_not_used() -> None:
    loop = DirectLoop()

    def hook(t: float, tin: TcuInputs) -> None:
        if t >= 2.5:
            tin.vehicle_speed_kmh = 12.0  # a hung ESP: the frame stays healthy

    loop.sensor_hook = hook
    loop.run(9.0, _launch_40)
    mem = loop.tcu.diagnostics.memory
    assert mem.stored == [Dtc.VEHICLE_SPEED_IMPLAUSIBLE]
    raised = mem.raised_ns[Dtc.VEHICLE_SPEED_IMPLAUSIBLE] / 1e9
    assert 2.5 < raised < 4.5
    late = [s for s in loop.samples if s.t > raised + 0.02]
    assert all(s.out["state"] == TcuState.DEGRADED for s in late)
    assert not loop.tcu.diagnostics.vehicle_speed_ok
    # no false wheel slip cutting the torque: the schedule runs on as in a healthy launch
    log = loop.tcu.shift_log
    assert [(f, g) for _, f, g, _, _ in log][:2] == [(1, 2), (2, 3)]
    assert log[1][0] / 1e9 < 6.0, "2-3 came late: the torque was cut"
    assert loop.samples[-1].speed_kmh > 45.0


def test_healthy_and_wheel_fault_runs_do_not_blame_the_esp() -> None:
    def full(t: float, p: PlantInputs) -> None:
        p.selector = 3
        p.pedal_pct = 100.0

    healthy = DirectLoop()
    healthy.run(8.0, full)
    assert Dtc.VEHICLE_SPEED_IMPLAUSIBLE not in healthy.tcu.diagnostics.memory.stored

    stuck = DirectLoop()
    frozen: dict[str, float] = {}

    def hook(t: float, tin: TcuInputs) -> None:
        for name in INPUT_GROUPS["wheels"]:
            if t >= 3.0:
                setattr(tin, name, frozen.setdefault(name, getattr(tin, name)))

    stuck.sensor_hook = hook
    stuck.run(8.0, _launch_40)
    stored = stuck.tcu.diagnostics.memory.stored
    assert Dtc.OUTPUT_SPEED_IMPLAUSIBLE in stored
    assert Dtc.VEHICLE_SPEED_IMPLAUSIBLE not in stored


# ------------------------------------------------------------------ 4: part-throttle upshifts


def test_part_throttle_upshifts_hand_over_without_a_hole() -> None:
    def driver(t: float, p: PlantInputs) -> None:
        p.selector = 3
        p.brake_pressure_bar = 30.0 if t < 0.8 else 0.0
        p.pedal_pct = 30.0 if t >= 1.0 else 0.0

    loop = DirectLoop()
    loop.run(8.0, driver)
    metrics = shift_metrics(loop.samples, loop.tcu.shift_log)
    assert [(m.from_gear, m.to_gear) for m in metrics] == [(1, 2), (2, 3)]
    for m in metrics:
        assert m.kind == "upshift_power_on"
        where = f"{m.from_gear}->{m.to_gear} at {m.start_s:.2f} s"
        assert m.torque_hole <= 0.30, where  # 0.51 before the fix
        assert m.jerk_max_mps3 <= 120.0, where  # 231 before
        assert m.duration_s <= 0.56, where  # 0.45 before the shaped lock-up (issue 13)
        window = [s for s in loop.samples if m.start_s <= s.t <= m.start_s + m.duration_s]
        off = [s.c1_torque if shaft_of_gear(m.from_gear) == 1 else s.c2_torque for s in window]
        assert min(off) > -5.0, f"{where}: the off-going clutch dragged backwards"
        # the intervention is released smoothly: no request jump above 40 % of the torque
        reqs = [float(s.out["req"]) for s in window if s.out["iv"] == 1]
        assert reqs, where
        steps = [abs(b - a) for a, b in pairwise(reqs)]
        assert max(steps) <= 0.4 * max(reqs), where
