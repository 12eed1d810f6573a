"""Helpers for the plant tests: scripted drivers and quick runners (no fixtures here)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from plant import Plant, PlantInputs, VehicleParams

RPM = 30.0 / 3.141592653589793


def run(
    plant: Plant,
    inputs: PlantInputs,
    seconds: float,
    each: Callable[[Plant], None] | None = None,
) -> None:
    """Step ``plant`` for ``seconds`` of simulated time, calling ``each(plant)`` after a step."""
    for _ in range(round(seconds / plant.dt_s)):
        plant.step(inputs)
        if each is not None:
            each(plant)


def run_until(
    plant: Plant, inputs: PlantInputs, cond: Callable[[Plant], bool], limit_s: float
) -> float:
    """Step until ``cond(plant)``; return the time it took (fails the test past ``limit_s``)."""
    start = plant.time_s
    for _ in range(round(limit_s / plant.dt_s)):
        plant.step(inputs)
        if cond(plant):
            return plant.time_s - start
    raise AssertionError(f"condition not reached within {limit_s} s")


def without_drags(params: VehicleParams) -> VehicleParams:
    """The same car with the open-clutch and free-shaft drags switched off (cleaner analytics)."""
    return replace(
        params,
        clutches=replace(params.clutches, drag_nm_per_rad_s=0.0),
        gearbox=replace(params.gearbox, shaft_drag_nm_per_rad_s=0.0),
    )


class LaunchAndShift:
    """Open-loop script: preselect 1st and 2nd, launch on clutch 1, then a 1->2 handover.

    The clutch pressure is ramped like a launch controller would (capacity near the engine's
    torque, so the engine flares but does not stall), locked, and at ``shift_rpm`` the
    torque is handed over to clutch 2 by crossing ramps of ``ramp_bar_per_s``.
    """

    def __init__(
        self,
        pedal: float = 100.0,
        launch_bar: float = 5.8,
        shift_rpm: float = 3500.0,
        ramp_bar_per_s: float = 60.0,
    ) -> None:
        self.pedal = pedal
        self.launch_bar = launch_bar
        self.shift_rpm = shift_rpm
        self.ramp = ramp_bar_per_s
        self.inputs = PlantInputs(rail1_target_mm=-8.0, rail3_target_mm=-8.0)
        self.launch_t: float | None = None
        self.shift_t: float | None = None
        self.engine_at_shift_rpm = 0.0

    def __call__(self, plant: Plant) -> None:
        """Set the inputs for the next step from the plant's state (call before each step)."""
        i = self.inputs
        t = plant.time_s
        tr = plant.truth
        if self.launch_t is None:
            if tr.shaft1_gear == 1 and tr.shaft2_gear == 2:
                self.launch_t = t
            return
        i.pedal_pct = self.pedal
        if self.shift_t is None:
            tl = t - self.launch_t
            if tr.clutch1_locked and tl > 0.2:
                i.clutch1_pressure_cmd_bar = 12.0
            else:
                i.clutch1_pressure_cmd_bar = min(0.8 + 20.0 * tl, self.launch_bar)
            if tr.clutch1_locked and tr.engine_speed_rpm >= self.shift_rpm:
                self.shift_t = t
                self.engine_at_shift_rpm = tr.engine_speed_rpm
            return
        ts = t - self.shift_t
        i.clutch2_pressure_cmd_bar = min(0.8 + self.ramp * ts, 12.0)
        i.clutch1_pressure_cmd_bar = max(12.0 - self.ramp * ts, 0.0)
        if ts > 0.6:
            i.rail1_target_mm = 0.0


def drive(
    plant: Plant,
    script: LaunchAndShift,
    seconds: float,
    each: Callable[[Plant], None] | None = None,
) -> None:
    for _ in range(round(seconds / plant.dt_s)):
        script(plant)
        plant.step(script.inputs)
        if each is not None:
            each(plant)
