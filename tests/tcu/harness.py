"""A direct plant <-> controller loop for tuning and for the shift-quality tests.

It maps plant Sensors straight onto TcuInputs every 10 ms (all groups valid, or as a test
says) and the controller's outputs onto the plant's actuator inputs, with no CAN in between.
Over CAN the same controller runs inside TcuNode; tests of the CAN path use the bench.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from hil.tcu.calibration import TcuCalibration, load_calibration
from hil.tcu.controller import CYCLE_NS, TcuController
from hil.tcu.values import INPUT_GROUPS, TcuInputs, TcuOutputs
from plant import Plant, load_vehicle
from plant.interface import PlantInputs, Sensors, Truth

STEP_NS = 1_000_000
_SENSOR_FIELDS = tuple(name for names in INPUT_GROUPS.values() for name in names)
_OUTPUT_FIELDS = (
    "clutch1_pressure_cmd_bar",
    "clutch2_pressure_cmd_bar",
    "rail1_target_mm",
    "rail2_target_mm",
    "rail3_target_mm",
    "rail4_target_mm",
)


@dataclass
class Sample:
    """One 10 ms record of the run (plain floats)."""

    t: float
    speed_kmh: float
    accel: float
    distance: float
    engine_rpm: float
    gear: int
    mode: str
    wheel_torque: float
    c1_energy: float
    c2_energy: float
    c1_torque: float
    c2_torque: float
    engine_torque: float
    out: dict[str, object] = field(default_factory=dict)


Driver = Callable[[float, PlantInputs], None]
SensorHook = Callable[[float, TcuInputs], None]


class DirectLoop:
    """Plant at 1 ms, controller at 10 ms, joined without CAN."""

    def __init__(self, cal: TcuCalibration | None = None, *, vehicle: str = "paper_dsg") -> None:
        self.cal = cal or load_calibration("paper_dsg")
        self.plant = Plant(load_vehicle(vehicle), dt_s=0.001)
        self.tcu = TcuController(self.cal)
        self.pin = PlantInputs()
        self.tin = TcuInputs()
        for group in INPUT_GROUPS:
            setattr(self.tin, group + "_valid", True)
        self.now_ns = 0
        self.samples: list[Sample] = []
        self.sensor_hook: SensorHook | None = None
        self.output_hook: Driver | None = None
        """Called after the TCU's outputs are applied: lets a test make an actuator disobey."""

    @property
    def truth(self) -> Truth:
        return self.plant.truth

    def _feed(self, sensors: Sensors) -> None:
        tin = self.tin
        for name in _SENSOR_FIELDS:
            setattr(tin, name, float(getattr(sensors, name)))

    def _apply(self, out: TcuOutputs) -> None:
        pin = self.pin
        for name in _OUTPUT_FIELDS:
            setattr(pin, name, getattr(out, name))
        pin.engine_intervention = out.engine_intervention
        pin.engine_torque_request_nm = out.engine_torque_request_nm

    def run(
        self, seconds: float, driver: Driver, *, stop: Callable[[Truth], bool] | None = None
    ) -> None:
        end = self.now_ns + round(seconds * 1e9)
        plant = self.plant
        while self.now_ns < end:
            t = self.now_ns / 1e9
            driver(t, self.pin)
            if self.now_ns % CYCLE_NS == 0:
                self._feed(plant.sensors())
                if self.sensor_hook is not None:
                    self.sensor_hook(t, self.tin)
                out = self.tcu.step(self.tin, self.now_ns)
                self._apply(out)
                if self.output_hook is not None:
                    self.output_hook(t, self.pin)
                self._record(t, out)
            plant.step(self.pin)
            self.now_ns += STEP_NS
            if stop is not None and stop(plant.truth):
                break

    def _record(self, t: float, out: TcuOutputs) -> None:
        tr = self.plant.truth
        self.samples.append(
            Sample(
                t=t,
                speed_kmh=tr.vehicle_speed_mps * 3.6,
                accel=tr.vehicle_accel_mps2,
                distance=tr.distance_m,
                engine_rpm=tr.engine_speed_rpm,
                gear=tr.gear,
                mode=self.tcu.mode,
                wheel_torque=tr.wheel_torque_nm,
                c1_energy=tr.clutch1_energy_j,
                c2_energy=tr.clutch2_energy_j,
                c1_torque=tr.clutch1_torque_nm,
                c2_torque=tr.clutch2_torque_nm,
                engine_torque=tr.engine_torque_nm,
                out={
                    "p1": out.clutch1_pressure_cmd_bar,
                    "p2": out.clutch2_pressure_cmd_bar,
                    "iv": out.engine_intervention,
                    "req": out.engine_torque_request_nm,
                    "state": out.tcu_state,
                    "dtc": out.active_dtc,
                    "ph": self.tcu.sequencer.phase
                    if self.tcu.mode == "shift"
                    else ("L" if self.tcu.engage.lockup else ""),
                    "slip": self.tcu.state.wheel_slip,
                },
            )
        )


def full_throttle(t: float, pin: PlantInputs) -> None:
    pin.selector = 3
    pin.pedal_pct = 100.0
    pin.brake_pressure_bar = 0.0


def time_to(samples: list[Sample], attr: str, value: float) -> float:
    """First time (interpolated) at which sample ``attr`` reaches ``value``; nan if never."""
    prev = None
    for s in samples:
        v = getattr(s, attr)
        if v >= value:
            if prev is None:
                return s.t
            pv = getattr(prev, attr)
            return prev.t + (s.t - prev.t) * (value - pv) / (v - pv) if v != pv else s.t
        prev = s
    return math.nan
