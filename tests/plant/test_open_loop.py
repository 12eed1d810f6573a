"""Open loop (no TCU): launch in 1st and a clutch-to-clutch 1->2 shift with 2nd preselected."""

from __future__ import annotations

import math

from plant_helpers import RPM, LaunchAndShift, drive

from plant import Plant, VehicleParams


class Recorder:
    """Per-step checks of the physics while the script drives."""

    def __init__(self, plant: Plant) -> None:
        self.dt = plant.dt_s
        self.prev: tuple[float, ...] | None = None
        self.max_jump = {"engine": 0.0, "shaft1": 0.0, "shaft2": 0.0, "speed": 0.0}
        self.gears: list[int] = []
        self.wrong_direction = 0
        self.slip_steps = [0, 0]
        self.both_carrying = 0
        self.engine_after_shift = 1e9
        self.script: LaunchAndShift | None = None

    def __call__(self, p: Plant) -> None:
        t = p.truth
        now = (t.engine_speed_rpm, t.shaft1_speed_rpm, t.shaft2_speed_rpm, t.vehicle_speed_mps)
        if self.prev is not None:
            for key, a, b in zip(self.max_jump, now, self.prev, strict=True):
                self.max_jump[key] = max(self.max_jump[key], abs(a - b))
        self.prev = now
        if not self.gears or self.gears[-1] != t.gear:
            self.gears.append(t.gear)
        for k, (torque, slip, locked) in enumerate(
            (
                (t.clutch1_torque_nm, t.clutch1_slip_rpm, t.clutch1_locked),
                (t.clutch2_torque_nm, t.clutch2_slip_rpm, t.clutch2_locked),
            )
        ):
            if not locked and abs(slip) > 1.0:
                self.slip_steps[k] += 1
                if torque * slip < 0.0:
                    self.wrong_direction += 1
        if abs(t.clutch1_torque_nm) > 20.0 and abs(t.clutch2_torque_nm) > 20.0:
            self.both_carrying += 1
        if self.script is not None and self.script.shift_t is not None:
            self.engine_after_shift = min(self.engine_after_shift, t.engine_speed_rpm)


def test_launch_and_clutch_to_clutch_upshift(paper: VehicleParams) -> None:
    plant = Plant(paper)
    script = LaunchAndShift(launch_bar=5.0)
    rec = Recorder(plant)
    rec.script = script
    drive(plant, script, 2.5, rec)
    t = plant.truth
    assert script.launch_t is not None and script.shift_t is not None
    # the gear carrying the drive went neutral -> 1 -> 2, nothing else
    assert rec.gears == [0, 1, 2]
    # no torque from a slipping clutch against its slip, ever
    assert rec.slip_steps[0] > 100 and rec.slip_steps[1] > 10
    assert rec.wrong_direction == 0
    # overlap: both clutches carried torque during the handover
    assert rec.both_carrying > 10
    # no speed jumps: per-step changes bounded by the largest physical accelerations
    max_engine_accel = (342.0 + 12.0 * 60.0) / paper.engine.inertia_kgm2  # rad/s²
    assert rec.max_jump["engine"] < max_engine_accel * plant.dt_s * RPM
    assert rec.max_jump["speed"] < 8.0 * plant.dt_s
    assert rec.max_jump["shaft1"] < 50.0 and rec.max_jump["shaft2"] < 50.0
    # after the shift: clutch 2 locked, 2nd carries the drive, engine at shaft-2 speed
    assert t.gear == 2 and t.clutch2_locked == 1 and t.clutch1_capacity_nm == 0.0
    assert math.isclose(t.engine_speed_rpm, t.shaft2_speed_rpm, rel_tol=1e-9)
    ratio2 = paper.overall_ratio(2)
    wheel_rpm = t.vehicle_speed_mps / paper.body.wheel_radius_m * RPM
    assert math.isclose(t.shaft2_speed_rpm, ratio2 * wheel_rpm, rel_tol=1e-6)
    # the engine was pulled down by the 2nd gear's ratio step (1st/2nd = 1.69)
    assert rec.engine_after_shift < script.engine_at_shift_rpm / 1.3
    assert t.vehicle_speed_mps > 10.0
    assert t.clutch1_temp_c > 80.0
