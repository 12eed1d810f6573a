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

from operator import attrgetter

from hil.tcu.calibration import TcuCalibration
from hil.tcu.dtc import SYNC_FAILED_BY_RAIL, Dtc
from hil.tcu.dtc_memory import DtcMemory, SnapshotFn
from hil.tcu.values import TcuInputs, TcuOutputs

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


_GROUP_CODES: tuple[Dtc, ...] = tuple(code for _, code in _GROUP_DTCS)
_ENGINE, _SHAFT_SPEEDS, _RAILS = (
    [group for group, _ in _GROUP_DTCS].index(name) for name in ("engine", "shaft_speeds", "rails")
)
_group_validity = attrgetter(*(group + "_valid" for group, _ in _GROUP_DTCS))
"""The validity flags of the input groups, in _GROUP_DTCS order, as one tuple."""
_ALL_VALID = (True,) * len(_GROUP_DTCS)
_MESSAGE_CODES = frozenset((*_GROUP_CODES, Dtc.NO_INPUTS_AT_START))
"""The codes the message monitors pass when every message is valid."""


class _DebouncedTest:
    """One debounced monitor and its code: failed once the condition has held for ``hold_ms``
    (a leaky integrator when ``leak`` > 0: violations spread over several short episodes still
    add up), passed in a cycle the test ran and the condition did not hold, nothing while it
    holds but is not yet debounced.  The code, the memory and the snapshot are bound once."""

    __slots__ = ("_acc", "_hold", "_leak", "_memory", "_snapshot", "code")

    def __init__(
        self,
        code: Dtc,
        hold_ms: float,
        memory: DtcMemory,
        snapshot: SnapshotFn | None,
        leak: float = 0.0,
    ) -> None:
        self.code = code
        self._hold = hold_ms / 1000.0
        self._leak = leak
        self._acc = 0.0
        self._memory = memory
        self._snapshot = snapshot

    @property
    def quiet(self) -> bool:
        """Nothing counted and no failure reported: a run with the condition false changes
        nothing."""
        return self._acc == 0.0 and self._hold > 0.0

    def run(self, condition: bool, dt_s: float, now_ns: int, tested: bool = True) -> None:
        """Count ``condition`` for ``dt_s`` and report the result (a pass only if ``tested``:
        some tests run only while their object is commanded)."""
        if condition:
            self._acc += dt_s
        elif self._leak > 0.0:
            self._acc -= self._leak * dt_s
            if self._acc < 0.0:
                self._acc = 0.0
        else:
            self._acc = 0.0
        if self._acc >= self._hold:
            self._memory.fail(self.code, now_ns, self._snapshot)
        elif tested and not condition:
            self._memory.passed(self.code)


class Diagnostics:
    """Runs every monitor once per cycle and derives the constraints (attributes below).

    What runs per cycle is only what can change: the message monitors stop once every message
    has been valid for the heal time and passed (until a flag drops or the memory wants a pass
    again), the intervention monitor waits while no intervention is asked for, the wheel-speed
    band is computed once for the two speed monitors, each debounced test is bound to its code
    and the memory at construction, and the constraints are the plain defaults while no code
    is active or qualifying.
    """

    def __init__(
        self,
        cal: TcuCalibration,
        memory: DtcMemory | None = None,
        snapshot: SnapshotFn | None = None,
    ) -> None:
        """``snapshot`` gives the snapshot DIDs' values when a code first fails (None: no
        snapshot is stored)."""
        d = cal.diagnostics
        self._d = d
        self._cal = cal
        self.memory = (
            memory
            if memory is not None
            else DtcMemory(confirm_cycles=d.confirm_cycles, aging_cycles=d.aging_cycles)
        )
        self._snapshot = snapshot
        self._heal_s = d.heal_ms / 1000.0
        self._comm_fault_s = d.comm_fault_ms / 1000.0
        self._enable_ns = int(d.enable_delay_ms * 1e6)
        self.monitoring = False
        """True once the enable delay after the cycle start has passed."""
        self._now_ns = 0
        self._qualifying: list[Dtc] = []
        """Message-lost codes whose message is invalid but not yet for the debounce time: their
        reaction applies already."""
        n_groups = len(_GROUP_DTCS)
        self._invalid_for = [0.0] * n_groups
        self._valid_for = [0.0] * n_groups
        """Seconds each input group (in _GROUP_DTCS order) has been invalid / valid."""
        self._messages_settled = False
        """Every group valid for the heal time at the last full pass of the message monitors."""
        self._seen = [False] * n_groups
        self._all_seen = False
        self._start_ns: int | None = None
        self._first_inputs_ns = int(cal.timeouts.first_inputs_ms * 1e6)

        def test(code: Dtc, hold_ms: float, leak: float = 0.0) -> _DebouncedTest:
            return _DebouncedTest(code, hold_ms, self.memory, snapshot, leak)

        self._out_speed = test(Dtc.OUTPUT_SPEED_IMPLAUSIBLE, d.speed_fault_ms)
        self._vehicle_speed = test(Dtc.VEHICLE_SPEED_IMPLAUSIBLE, d.speed_fault_ms)
        self._shaft = {
            1: test(Dtc.SHAFT1_SPEED_IMPLAUSIBLE, d.speed_fault_ms),
            2: test(Dtc.SHAFT2_SPEED_IMPLAUSIBLE, d.speed_fault_ms),
        }
        self._pressure = {
            1: test(Dtc.CLUTCH1_PRESSURE_LOW, d.pressure_fault_ms),
            2: test(Dtc.CLUTCH2_PRESSURE_LOW, d.pressure_fault_ms),
        }
        self._slip = {
            1: test(Dtc.CLUTCH1_SLIP, d.slip_fault_ms),
            2: test(Dtc.CLUTCH2_SLIP, d.slip_fault_ms),
        }
        self._line = test(Dtc.LINE_PRESSURE_LOW, d.line_pressure_fault_ms)
        self._intervention = test(Dtc.ENGINE_INTERVENTION_IGNORED, d.intervention_fault_ms, 0.25)
        self._intervention_since: float = 0.0
        self._last_intervention = 0
        self._kmh_per_rpm = 2.0 * 3.141592653589793 / 60.0 * cal.gearbox.wheel_radius_m * 3.6
        self._ratio = cal.gearbox.overall_ratios()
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
        commands: TcuOutputs,
        locked_shaft: int,
        engaged: tuple[int, int],
        failed_rail: int | None,
    ) -> None:
        """Run the monitors.  ``commands`` are last cycle's outputs (clutch pressures and the
        intervention asked for), ``locked_shaft`` the shaft whose clutch the strategy holds
        locked (0 none), ``engaged`` the gear engaged on shafts 1 and 2 (0 none),
        ``failed_rail`` a rail whose synchroniser gave up this cycle."""
        if self._start_ns is None:
            self._start_ns = now_ns
        self._now_ns = now_ns
        since_start = now_ns - self._start_ns
        valid = _group_validity(inp)
        if not self._all_seen:
            self._note_seen(valid)
        self.monitoring = since_start >= self._enable_ns
        if not self.monitoring:
            self._derive()
            return
        self._watch_messages(valid, dt_s, since_start > self._first_inputs_ns)
        output_suspect = self._check_speeds(inp, dt_s)
        # input-shaft speeds against output speed x ratio of the engaged gear (only while the
        # output speed itself is believed: a wrong output speed would blame both shafts)
        if inp.shaft_speeds_valid and inp.rails_valid and not output_suspect:
            out_rpm = inp.output_speed_rpm
            self._check_shaft(1, inp.shaft1_speed_rpm, out_rpm, engaged[0], dt_s)
            self._check_shaft(2, inp.shaft2_speed_rpm, out_rpm, engaged[1], dt_s)
        if inp.clutch_pressures_valid:
            cmd1, cmd2 = commands.clutch1_pressure_cmd_bar, commands.clutch2_pressure_cmd_bar
            self._check_pressure(1, inp.clutch1_pressure_bar, cmd1, dt_s)
            self._check_pressure(2, inp.clutch2_pressure_bar, cmd2, dt_s)
            line_low = inp.line_pressure_bar < self._d.line_pressure_min_bar
            self._line.run(line_low, dt_s, now_ns)
        if inp.engine_valid and inp.shaft_speeds_valid:
            engine_rpm = inp.engine_speed_rpm
            self._check_slip(1, engine_rpm, inp.shaft1_speed_rpm, locked_shaft == 1, dt_s)
            self._check_slip(2, engine_rpm, inp.shaft2_speed_rpm, locked_shaft == 2, dt_s)
        if inp.temps_valid:
            self._check_temperature(Dtc.CLUTCH1_OVERTEMP, inp.clutch1_temp_c)
            self._check_temperature(Dtc.CLUTCH2_OVERTEMP, inp.clutch2_temp_c)
        if failed_rail is not None:
            self.raise_(SYNC_FAILED_BY_RAIL[failed_rail], now_ns)
        self._check_intervention(inp, commands, dt_s)
        self._derive()

    def _note_seen(self, valid: tuple[bool, ...]) -> None:
        """Remember which groups have been valid at least once (for good: once all have, this
        is not called again)."""
        seen = self._seen
        for i, ok in enumerate(valid):
            if ok:
                seen[i] = True
        self._all_seen = all(seen)

    def _watch_messages(self, valid: tuple[bool, ...], dt_s: float, startup_over: bool) -> None:
        """The message-lost monitors (one per input group) and the start-up monitor.

        A cycle with every group valid, after a full pass that found each valid for the heal
        time, changes nothing as long as the memory holds no pass of these codes to be made:
        it returns at once (a healthy bus, nearly every cycle)."""
        if valid == _ALL_VALID and self._messages_settled and self.memory.settled(_MESSAGE_CODES):
            return
        qualifying: list[Dtc] = []
        settled = True
        for i, code in enumerate(_GROUP_CODES):
            if valid[i]:
                self._invalid_for[i] = 0.0
                self._valid_for[i] += dt_s
                if self._valid_for[i] >= self._heal_s:
                    self.heal(code)
                else:
                    settled = False
            else:
                settled = False
                self._valid_for[i] = 0.0
                if self._seen[i] or startup_over:
                    self._invalid_for[i] += dt_s
                    if self._invalid_for[i] + 1e-9 >= self._comm_fault_s:
                        self.raise_(code, self._now_ns)
                    else:
                        qualifying.append(code)
        self._qualifying = qualifying
        self._messages_settled = settled
        seen = self._seen
        if startup_over and not (seen[_ENGINE] and seen[_SHAFT_SPEEDS]):
            self.raise_(Dtc.NO_INPUTS_AT_START, self._now_ns)
        elif seen[_ENGINE] and seen[_SHAFT_SPEEDS] and seen[_RAILS]:
            self.heal(Dtc.NO_INPUTS_AT_START)

    def _check_speeds(self, inp: TcuInputs, dt_s: float) -> bool:
        """The output speed and the ESP's vehicle speed against the band of the four wheel
        speeds (computed once for both) and against each other; True if the output speed is
        suspect (implausible now or already)."""
        d = self._d
        output_suspect = self.is_active(Dtc.OUTPUT_SPEED_IMPLAUSIBLE)
        wheels_valid = inp.wheels_valid
        shafts_valid = inp.shaft_speeds_valid
        lo = hi = tol = 0.0
        if wheels_valid:
            fl, fr = inp.wheel_speed_fl_kmh, inp.wheel_speed_fr_kmh
            rl, rr = inp.wheel_speed_rl_kmh, inp.wheel_speed_rr_kmh
            lo = min(fl, fr, rl, rr)
            hi = max(fl, fr, rl, rr)
            tol = max(d.speed_tolerance_kmh, d.speed_tolerance_fraction * hi)
        v_out = abs(inp.output_speed_rpm) * self._kmh_per_rpm
        # output speed (the driven wheels) within the range of the four wheel speeds
        if shafts_valid and wheels_valid:
            outside = v_out > hi + tol or v_out < lo - tol
            output_suspect = output_suspect or outside
            self._out_speed.run(outside, dt_s, self._now_ns)
        # the ESP's vehicle speed (computed from the wheel speeds) against the wheel-speed range
        # and the output speed: implausible only when it disagrees with every reference there
        # is, so a wrong wheel speed or output speed is not blamed on the ESP
        if inp.brake_valid and (wheels_valid or shafts_valid):
            v_esp = inp.vehicle_speed_kmh
            off_wheels = wheels_valid and (v_esp > hi + tol or v_esp < lo - tol)
            off_output = False
            if shafts_valid:
                out_tol = max(d.speed_tolerance_kmh, d.speed_tolerance_fraction * v_out)
                off_output = abs(v_esp - v_out) > out_tol
            disagrees = (off_wheels or not wheels_valid) and (off_output or not shafts_valid)
            self._vehicle_speed.run(disagrees, dt_s, self._now_ns)
        return output_suspect

    def _check_shaft(
        self, shaft: int, measured_rpm: float, out_rpm: float, gear: int, dt_s: float
    ) -> None:
        """One input-shaft speed sensor against output speed x the engaged gear's ratio."""
        if gear:
            # the output speed is signed (negative backwards, and the reverse ratio is
            # negative), a shaft speed sensor reads a magnitude: compare magnitudes
            expected = abs(out_rpm * self._ratio[gear])
            tolerance = self._d.shaft_tolerance_rpm + 0.05 * expected
            bad = abs(abs(measured_rpm) - expected) > tolerance
        else:
            bad = False
        self._shaft[shaft].run(bad, dt_s, self._now_ns)

    def _check_pressure(self, shaft: int, measured_bar: float, cmd_bar: float, dt_s: float) -> None:
        """One clutch reaching its commanded pressure (tested while commanded)."""
        d = self._d
        commanded = cmd_bar >= d.pressure_min_cmd_bar
        low = commanded and measured_bar < cmd_bar - d.pressure_tolerance_bar
        self._pressure[shaft].run(low, dt_s, self._now_ns, tested=commanded)

    def _check_slip(
        self, shaft: int, engine_rpm: float, shaft_rpm: float, locked: bool, dt_s: float
    ) -> None:
        """One clutch slipping although held locked (tested while held locked)."""
        slipping = locked and abs(engine_rpm - shaft_rpm) > self._d.slip_fault_rpm
        self._slip[shaft].run(slipping, dt_s, self._now_ns, tested=locked)

    def _check_temperature(self, code: Dtc, temp_c: float) -> None:
        """A clutch over temperature, healed 30 degC below the limit."""
        limit = self._d.clutch_overtemp_c
        if temp_c > limit:
            self.raise_(code, self._now_ns)
        elif temp_c < limit - 30.0:
            self.heal(code)

    def _check_intervention(self, inp: TcuInputs, commands: TcuOutputs, dt_s: float) -> None:
        """The engine following the torque intervention asked for last cycle.

        With none asked for then or before and nothing left to leak away in the debounce, the
        monitor has nothing to watch (the time since the request changed counts only while
        one is asked for, and restarts when it is)."""
        intervention = commands.engine_intervention
        if intervention != self._last_intervention:
            self._intervention_since = 0.0
            self._last_intervention = intervention
        elif not intervention and self._intervention.quiet:
            return
        else:
            self._intervention_since += dt_s
        d = self._d
        bad = False
        evaluated = bool(
            intervention
            and inp.engine_valid
            and self._intervention_since * 1000.0 >= d.intervention_grace_ms
        )
        if evaluated:
            te = inp.engine_torque_nm
            tol = d.intervention_tolerance_nm
            request_nm = commands.engine_torque_request_nm
            if intervention == 1:
                bad = te > request_nm + tol
            elif intervention == 2:
                bad = te < request_nm - tol
        self._intervention.run(bad, dt_s, self._now_ns, tested=evaluated)

    # ------------------------------------------------------------------ results
    def raise_(self, code: Dtc, now_ns: int) -> None:
        """A failed test result (with the snapshot of this cycle)."""
        self.memory.fail(code, now_ns, self._snapshot)

    def heal(self, code: Dtc) -> None:
        """A passed test result."""
        self.memory.passed(code)

    def is_active(self, code: Dtc) -> bool:
        return self.memory.is_active(code)

    def restart_monitors(self) -> None:
        """Forget every debounce (after a clear: a persisting fault qualifies again)."""
        fresh = Diagnostics(self._cal, self.memory, self._snapshot)
        for name in ("_out_speed", "_vehicle_speed", "_shaft", "_pressure", "_slip", "_line",
                     "_intervention", "_invalid_for", "_valid_for",
                     "_messages_settled"):  # fmt: skip
            setattr(self, name, getattr(fresh, name))

    def _derive(self) -> None:
        """The constraints from the codes active or qualifying (none: no constraint)."""
        active, qualifying = self.memory.active, self._qualifying
        hold = safe = avoid_gear = False
        shaft1 = shaft2 = intervention = vehicle_speed = True
        if active or qualifying:
            for code in (*active, *qualifying):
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
        self.degraded = bool(active or qualifying)
        self.limp = safe or hold or avoid_gear or not shaft1 or not shaft2
