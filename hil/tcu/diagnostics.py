"""Fault detection and the limp-home decision: DTCs in, constraints on the strategy out.

Each monitor watches one thing the TCU can check from CAN alone (a message missing, a speed that
disagrees with another, a clutch that does not reach its pressure or slips while commanded
locked, a fork that will not engage, an engine that ignores the torque intervention) and raises
its DTC after a debounce time: a test result, failed or passed, that
:class:`~hil.tcu.dtc_memory.DtcMemory` turns into ISO 14229 status bits (it outlives this
object: the node keeps it over ignition cycles).  Monitoring starts ``diagnostics.enable_delay_ms``
after the operation cycle began (ignition on, or power-up without an ignition signal), so a TCU
that was powered before the bench raises nothing from the bench's absence.  A message-lost code
needs the message invalid for ``diagnostics.comm_fault_ms`` (the debounce); the reaction to a
missing message starts at once.  :class:`Diagnostics` turns the failed codes into the
constraints the controller obeys:

* ``safe_state``: open both clutches (no trustworthy way to drive);
* ``hold_gear``: no shifts (speeds or fork positions unknown, the engine speed missing);
* ``shaft_ok[1|2]``: a shaft whose clutch or speed sensor is suspect is not used (limp home on
  the other shaft);
* ``intervention_ok``: engine torque intervention may be requested;
* ``vehicle_speed_ok``: the ESP's vehicle speed may be used (wheel slip, a substitute output
  speed); otherwise the controller takes the speed from the output speed and the wheels.

Reactions by code are in :data:`REACTIONS` so a reader sees them in one table.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.dtc import SYNC_FAILED_BY_RAIL, Dtc
from hil.tcu.dtc_memory import DtcMemory, SnapshotFn
from hil.tcu.values import TcuInputs

__all__ = ["REACTIONS", "Diagnostics", "DtcMemory", "Reaction"]


class Reaction:
    DEGRADED = "degraded"
    """Keep driving; a substitute value or a simpler strategy is used."""
    HOLD_GEAR = "hold_gear"
    AVOID_SHAFT1 = "avoid_shaft1"
    AVOID_SHAFT2 = "avoid_shaft2"
    AVOID_GEAR = "avoid_gear"
    """The gears of a rail that will not engage are no longer asked for (limp home)."""
    NO_INTERVENTION = "no_intervention"
    NO_VEHICLE_SPEED = "no_vehicle_speed"
    """Degraded: the ESP vehicle speed is ignored; output speed and wheel speeds instead."""
    SAFE = "safe"


REACTIONS: dict[Dtc, tuple[str, ...]] = {
    Dtc.ENGINE_MSG_LOST: (Reaction.HOLD_GEAR, Reaction.NO_INTERVENTION),
    Dtc.ENGINE_TORQUE_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.SELECTOR_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.WHEEL_SPEED_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.BRAKE_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.SHAFT_SPEED_MSG_LOST: (Reaction.HOLD_GEAR,),
    Dtc.CLUTCH_PRESSURE_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.RAIL_POSITION_MSG_LOST: (Reaction.HOLD_GEAR,),
    Dtc.TEMPERATURE_MSG_LOST: (Reaction.DEGRADED,),
    Dtc.OUTPUT_SPEED_IMPLAUSIBLE: (Reaction.HOLD_GEAR,),
    Dtc.SHAFT1_SPEED_IMPLAUSIBLE: (Reaction.AVOID_SHAFT1,),
    Dtc.SHAFT2_SPEED_IMPLAUSIBLE: (Reaction.AVOID_SHAFT2,),
    Dtc.VEHICLE_SPEED_IMPLAUSIBLE: (Reaction.NO_VEHICLE_SPEED,),
    Dtc.CLUTCH1_PRESSURE_LOW: (Reaction.AVOID_SHAFT1,),
    Dtc.CLUTCH2_PRESSURE_LOW: (Reaction.AVOID_SHAFT2,),
    Dtc.CLUTCH1_SLIP: (Reaction.AVOID_SHAFT1,),
    Dtc.CLUTCH2_SLIP: (Reaction.AVOID_SHAFT2,),
    Dtc.LINE_PRESSURE_LOW: (Reaction.HOLD_GEAR,),
    Dtc.CLUTCH1_OVERTEMP: (Reaction.DEGRADED,),
    Dtc.CLUTCH2_OVERTEMP: (Reaction.DEGRADED,),
    Dtc.SYNC_RAIL1_FAILED: (Reaction.AVOID_GEAR,),
    Dtc.SYNC_RAIL2_FAILED: (Reaction.AVOID_GEAR,),
    Dtc.SYNC_RAIL3_FAILED: (Reaction.AVOID_GEAR,),
    Dtc.SYNC_RAIL4_FAILED: (Reaction.AVOID_GEAR,),
    Dtc.ENGINE_INTERVENTION_IGNORED: (Reaction.NO_INTERVENTION,),
    Dtc.NO_INPUTS_AT_START: (Reaction.SAFE,),
}

#: (input group, its DTC) in reporting order.
_GROUP_DTCS: tuple[tuple[str, Dtc], ...] = (
    ("engine", Dtc.ENGINE_MSG_LOST),
    ("engine_torques", Dtc.ENGINE_TORQUE_MSG_LOST),
    ("selector", Dtc.SELECTOR_MSG_LOST),
    ("wheels", Dtc.WHEEL_SPEED_MSG_LOST),
    ("brake", Dtc.BRAKE_MSG_LOST),
    ("shaft_speeds", Dtc.SHAFT_SPEED_MSG_LOST),
    ("clutch_pressures", Dtc.CLUTCH_PRESSURE_MSG_LOST),
    ("rails", Dtc.RAIL_POSITION_MSG_LOST),
    ("temps", Dtc.TEMPERATURE_MSG_LOST),
)


_GROUPS: tuple[tuple[str, str, Dtc], ...] = tuple((g, g + "_valid", c) for g, c in _GROUP_DTCS)


class _Debounce:
    """True once a condition has held for ``hold_ns``; a leaky integrator when ``leak`` > 0
    (violations spread over several short episodes still add up)."""

    __slots__ = ("_acc", "_hold", "_leak")

    def __init__(self, hold_ms: float, leak: float = 0.0) -> None:
        self._hold = hold_ms / 1000.0
        self._leak = leak
        self._acc = 0.0

    def update(self, condition: bool, dt_s: float) -> bool:
        if condition:
            self._acc += dt_s
        elif self._leak > 0.0:
            self._acc -= self._leak * dt_s
            if self._acc < 0.0:
                self._acc = 0.0
        else:
            self._acc = 0.0
        return self._acc >= self._hold


class Diagnostics:
    """Runs every monitor once per cycle and derives the constraints (attributes below)."""

    def __init__(self, cal: TcuCalibration, memory: DtcMemory | None = None) -> None:
        d = cal.diagnostics
        self._d = d
        self._cal = cal
        self.memory = (
            memory
            if memory is not None
            else DtcMemory(confirm_cycles=d.confirm_cycles, aging_cycles=d.aging_cycles)
        )
        self._heal_s = d.heal_ms / 1000.0
        self._comm_fault_s = d.comm_fault_ms / 1000.0
        self._enable_ns = int(d.enable_delay_ms * 1e6)
        self.monitoring = False
        """True once the enable delay after the cycle start has passed."""
        self._snapshot: SnapshotFn | None = None
        self._now_ns = 0
        self._qualifying: list[Dtc] = []
        """Message-lost codes whose message is invalid but not yet for the debounce time: their
        reaction applies already."""
        self._invalid_for: dict[str, float] = {g: 0.0 for g, _ in _GROUP_DTCS}
        self._valid_for: dict[str, float] = {g: 0.0 for g, _ in _GROUP_DTCS}
        self._seen: dict[str, bool] = {g: False for g, _ in _GROUP_DTCS}
        self._start_ns: int | None = None
        self._first_inputs_ns = int(cal.timeouts.first_inputs_ms * 1e6)
        self._out_speed = _Debounce(d.speed_fault_ms)
        self._vehicle_speed = _Debounce(d.speed_fault_ms)
        self._shaft = {1: _Debounce(d.speed_fault_ms), 2: _Debounce(d.speed_fault_ms)}
        self._pressure = {1: _Debounce(d.pressure_fault_ms), 2: _Debounce(d.pressure_fault_ms)}
        self._slip = {1: _Debounce(d.slip_fault_ms), 2: _Debounce(d.slip_fault_ms)}
        self._line = _Debounce(d.line_pressure_fault_ms)
        self._intervention = _Debounce(d.intervention_fault_ms, leak=0.25)
        self._intervention_since: float = 0.0
        self._last_intervention = 0
        self._kmh_per_rpm = 2.0 * 3.141592653589793 / 60.0 * cal.gearbox.wheel_radius_m * 3.6
        self.safe_state = False
        self.hold_gear = False
        self.shaft_ok = [True, True, True]
        """Index 1 and 2: may that shaft carry the drive."""
        self.intervention_ok = True
        self.vehicle_speed_ok = True
        self.degraded = False
        self.limp = False

    # ------------------------------------------------------------------ monitors
    def update(
        self,
        inp: TcuInputs,
        now_ns: int,
        dt_s: float,
        *,
        pressure_cmd: tuple[float, float],
        locked: tuple[bool, bool],
        engaged: tuple[int, int],
        overall_ratio: tuple[float, float],
        intervention: int,
        request_nm: float,
        failed_rail: int | None,
        snapshot: SnapshotFn | None = None,
    ) -> None:
        """Run the monitors.  ``pressure_cmd``/``locked``/``engaged``/``overall_ratio`` are per
        shaft (1, 2): last cycle's commands, whether the strategy holds that clutch locked, the
        gear engaged on it (0 none) and that gear's overall ratio.  ``snapshot`` gives the
        snapshot DIDs' values if a code fails now (taken only then)."""
        d = self._d
        if self._start_ns is None:
            self._start_ns = now_ns
        self._snapshot = snapshot
        self._now_ns = now_ns
        since_start = now_ns - self._start_ns
        seen = self._seen
        for group, flag, _ in _GROUPS:
            if getattr(inp, flag):
                seen[group] = True
        self.monitoring = since_start >= self._enable_ns
        if not self.monitoring:
            self._derive()
            return
        startup_over = since_start > self._first_inputs_ns
        self._qualifying = []
        for group, flag, code in _GROUPS:
            if getattr(inp, flag):
                self._invalid_for[group] = 0.0
                self._valid_for[group] += dt_s
                if self._valid_for[group] >= self._heal_s:
                    self.heal(code)
            else:
                self._valid_for[group] = 0.0
                if self._seen[group] or startup_over:
                    self._invalid_for[group] += dt_s
                    if self._invalid_for[group] + 1e-9 >= self._comm_fault_s:
                        self.raise_(code, now_ns)
                    else:
                        self._qualifying.append(code)
        if startup_over and not (self._seen["engine"] and self._seen["shaft_speeds"]):
            self.raise_(Dtc.NO_INPUTS_AT_START, now_ns)
        elif self._seen["engine"] and self._seen["shaft_speeds"] and self._seen["rails"]:
            self.heal(Dtc.NO_INPUTS_AT_START)

        # output speed (the driven wheels) within the range of the four wheel speeds
        output_suspect = self.is_active(Dtc.OUTPUT_SPEED_IMPLAUSIBLE)
        if inp.shaft_speeds_valid and inp.wheels_valid:
            v_out = abs(inp.output_speed_rpm) * self._kmh_per_rpm
            lo = min(
                inp.wheel_speed_fl_kmh,
                inp.wheel_speed_fr_kmh,
                inp.wheel_speed_rl_kmh,
                inp.wheel_speed_rr_kmh,
            )
            hi = max(
                inp.wheel_speed_fl_kmh,
                inp.wheel_speed_fr_kmh,
                inp.wheel_speed_rl_kmh,
                inp.wheel_speed_rr_kmh,
            )
            tol = max(d.speed_tolerance_kmh, d.speed_tolerance_fraction * hi)
            outside = v_out > hi + tol or v_out < lo - tol
            output_suspect = output_suspect or outside
            failed = self._out_speed.update(outside, dt_s)
            self._judge(failed, outside, Dtc.OUTPUT_SPEED_IMPLAUSIBLE)

        # the ESP's vehicle speed (computed from the wheel speeds) against the wheel-speed range
        # and the output speed: implausible only when it disagrees with every reference there
        # is, so a wrong wheel speed or output speed is not blamed on the ESP
        if inp.brake_valid and (inp.wheels_valid or inp.shaft_speeds_valid):
            v_esp = inp.vehicle_speed_kmh
            off_wheels = inp.wheels_valid
            if off_wheels:
                lo = min(inp.wheel_speed_fl_kmh, inp.wheel_speed_fr_kmh)
                lo = min(lo, inp.wheel_speed_rl_kmh, inp.wheel_speed_rr_kmh)
                hi = max(inp.wheel_speed_fl_kmh, inp.wheel_speed_fr_kmh)
                hi = max(hi, inp.wheel_speed_rl_kmh, inp.wheel_speed_rr_kmh)
                tol = max(d.speed_tolerance_kmh, d.speed_tolerance_fraction * hi)
                off_wheels = v_esp > hi + tol or v_esp < lo - tol
            off_output = inp.shaft_speeds_valid
            if off_output:
                v_out = abs(inp.output_speed_rpm) * self._kmh_per_rpm
                tol = max(d.speed_tolerance_kmh, d.speed_tolerance_fraction * v_out)
                off_output = abs(v_esp - v_out) > tol
            disagrees = (off_wheels or not inp.wheels_valid) and (
                off_output or not inp.shaft_speeds_valid
            )
            failed = self._vehicle_speed.update(disagrees, dt_s)
            self._judge(failed, disagrees, Dtc.VEHICLE_SPEED_IMPLAUSIBLE)

        # input-shaft speeds against output speed x ratio of the engaged gear (only while the
        # output speed itself is believed: a wrong output speed would blame both shafts)
        if inp.shaft_speeds_valid and inp.rails_valid and not output_suspect:
            for shaft, code, measured in (
                (1, Dtc.SHAFT1_SPEED_IMPLAUSIBLE, inp.shaft1_speed_rpm),
                (2, Dtc.SHAFT2_SPEED_IMPLAUSIBLE, inp.shaft2_speed_rpm),
            ):
                if engaged[shaft - 1]:
                    # the output speed is signed (negative backwards, and the reverse ratio is
                    # negative), a shaft speed sensor reads a magnitude: compare magnitudes
                    expected = abs(inp.output_speed_rpm * overall_ratio[shaft - 1])
                    bad = abs(abs(measured) - expected) > d.shaft_tolerance_rpm + 0.05 * expected
                else:
                    bad = False
                self._judge(self._shaft[shaft].update(bad, dt_s), bad, code)

        # clutch hydraulics
        if inp.clutch_pressures_valid:
            for shaft, code, measured in (
                (1, Dtc.CLUTCH1_PRESSURE_LOW, inp.clutch1_pressure_bar),
                (2, Dtc.CLUTCH2_PRESSURE_LOW, inp.clutch2_pressure_bar),
            ):
                cmd = pressure_cmd[shaft - 1]
                low = cmd >= d.pressure_min_cmd_bar and measured < cmd - d.pressure_tolerance_bar
                failed = self._pressure[shaft].update(low, dt_s)
                if failed or cmd >= d.pressure_min_cmd_bar:  # the test runs while commanded
                    self._judge(failed, low, code)
            line_low = inp.line_pressure_bar < d.line_pressure_min_bar
            self._judge(self._line.update(line_low, dt_s), line_low, Dtc.LINE_PRESSURE_LOW)
        if inp.engine_valid and inp.shaft_speeds_valid:
            for shaft, code, speed in (
                (1, Dtc.CLUTCH1_SLIP, inp.shaft1_speed_rpm),
                (2, Dtc.CLUTCH2_SLIP, inp.shaft2_speed_rpm),
            ):
                slipping = (
                    locked[shaft - 1] and abs(inp.engine_speed_rpm - speed) > d.slip_fault_rpm
                )
                failed = self._slip[shaft].update(slipping, dt_s)
                if failed or locked[shaft - 1]:  # the test runs while the clutch is held locked
                    self._judge(failed, slipping, code)

        if inp.temps_valid:
            for code, temp in (
                (Dtc.CLUTCH1_OVERTEMP, inp.clutch1_temp_c),
                (Dtc.CLUTCH2_OVERTEMP, inp.clutch2_temp_c),
            ):
                if temp > d.clutch_overtemp_c:
                    self.raise_(code, now_ns)
                elif temp < d.clutch_overtemp_c - 30.0:
                    self.heal(code)

        if failed_rail is not None:
            self.raise_(SYNC_FAILED_BY_RAIL[failed_rail], now_ns)

        # engine following the torque intervention
        if intervention != self._last_intervention:
            self._intervention_since = 0.0
            self._last_intervention = intervention
        else:
            self._intervention_since += dt_s
        bad = False
        evaluated = (
            intervention
            and inp.engine_valid
            and self._intervention_since * 1000.0 >= d.intervention_grace_ms
        )
        if evaluated:
            te = inp.engine_torque_nm
            tol = d.intervention_tolerance_nm
            if intervention == 1:
                bad = te > request_nm + tol
            elif intervention == 2:
                bad = te < request_nm - tol
        failed = self._intervention.update(bad, dt_s)
        if failed:
            self.raise_(Dtc.ENGINE_INTERVENTION_IGNORED, now_ns)
        elif evaluated and not bad:
            self.heal(Dtc.ENGINE_INTERVENTION_IGNORED)

        self._derive()

    # ------------------------------------------------------------------ results
    def raise_(self, code: Dtc, now_ns: int) -> None:
        """A failed test result (with the snapshot of this cycle)."""
        self.memory.fail(code, now_ns, self._snapshot)

    def heal(self, code: Dtc) -> None:
        """A passed test result."""
        self.memory.passed(code)

    def is_active(self, code: Dtc) -> bool:
        return self.memory.is_active(code)

    def _judge(self, failed: bool, condition: bool, code: Dtc) -> None:
        """One debounced monitor's result: failed once debounced, passed when the condition
        did not hold this cycle, nothing while it holds but is not yet debounced."""
        if failed:
            self.raise_(code, self._now_ns)
        elif not condition:
            self.heal(code)

    def restart_monitors(self) -> None:
        """Forget every debounce (after a clear: a persisting fault qualifies again)."""
        fresh = Diagnostics(self._cal, self.memory)
        for name in ("_out_speed", "_vehicle_speed", "_shaft", "_pressure", "_slip", "_line",
                     "_intervention", "_invalid_for", "_valid_for"):  # fmt: skip
            setattr(self, name, getattr(fresh, name))

    def _derive(self) -> None:
        hold = safe = avoid_gear = False
        shaft1 = shaft2 = intervention = vehicle_speed = True
        for code in (*self.memory.active, *self._qualifying):
            for reaction in REACTIONS[code]:
                if reaction == Reaction.HOLD_GEAR:
                    hold = True
                elif reaction == Reaction.AVOID_SHAFT1:
                    shaft1 = False
                elif reaction == Reaction.AVOID_SHAFT2:
                    shaft2 = False
                elif reaction == Reaction.NO_INTERVENTION:
                    intervention = False
                elif reaction == Reaction.NO_VEHICLE_SPEED:
                    vehicle_speed = False
                elif reaction == Reaction.SAFE:
                    safe = True
                elif reaction == Reaction.AVOID_GEAR:
                    avoid_gear = True
        if not shaft1 and not shaft2:
            safe = True
        self.safe_state = safe
        self.hold_gear = hold
        self.shaft_ok[1] = shaft1
        self.shaft_ok[2] = shaft2
        self.intervention_ok = intervention
        self.vehicle_speed_ok = vehicle_speed
        self.degraded = bool(self.memory.active or self._qualifying)
        self.limp = safe or hold or avoid_gear or not shaft1 or not shaft2
