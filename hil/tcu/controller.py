"""The reference TCU's strategy: physical inputs in, commands and status out, every 10 ms.

No I/O and no clock: the node hands in :class:`~hil.tcu.values.TcuInputs` and the time, and
encodes the :class:`~hil.tcu.values.TcuOutputs` it gets back.  The strategy is a small mode
machine over the parts that do the work:

* ``NEUTRAL`` both clutches open (P, N, no gear ready, or a gear change within one shaft); the
  synchronisers preselect the gears the speed calls for;
* ``ENGAGE`` the launch clutch slips (launch, creep, re-engaging while rolling:
  :mod:`hil.tcu.launch`) until it can lock;
* ``DRIVE`` one clutch locked in the current gear, the other shaft preselecting the next gear
  (:mod:`hil.tcu.rails`), the shift schedule (:mod:`hil.tcu.schedule`) deciding when to shift;
* ``SHIFT`` a clutch-to-clutch shift (:mod:`hil.tcu.shift`);
* ``SAFE`` both clutches open, forks held, no intervention (the diagnostics found no safe way
  to drive, :mod:`hil.tcu.diagnostics`).

Limp home narrows the gears the strategy may use (a suspect shaft, a gear that will not engage)
or freezes the gear (speeds or fork positions unknown); everything else stays the same code.

Each concern is a module of its own, so this one is only the mode machine: what the TCU believes
about the vehicle (:mod:`hil.tcu.vehicle_state`: measured values and their substitutes), what the
driver asks (:mod:`hil.tcu.driver`: lever, paddles, manual mode), which gear it wants
(:mod:`hil.tcu.gear_choice`: the schedule under the limp-home limits, the preselection), the
clutches' torques and pressure commands (:mod:`hil.tcu.clutch_control`), the engine guard when
the drive is lost (:mod:`hil.tcu.engine_guard`) and the status it reports (:mod:`hil.tcu.status`).
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch import ClutchModel
from hil.tcu.clutch_control import ClutchControl
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.driver import DriverCommands
from hil.tcu.dtc_memory import DtcMemory
from hil.tcu.engine_guard import OpenEngineGuard
from hil.tcu.gear_choice import GearChoice
from hil.tcu.gearbox import REVERSE, shaft_of_gear
from hil.tcu.launch import EngageController
from hil.tcu.rails import ShaftRails
from hil.tcu.schedule import ShiftSchedule
from hil.tcu.shift import Phase, ShiftSequencer
from hil.tcu.status import CARRYING_MODES, SLIPPING_MODES, Mode, write_status
from hil.tcu.traction import TractionLimiter
from hil.tcu.values import TcuInputs, TcuOutputs
from hil.tcu.vehicle_state import VehicleState
from hil.uds.description import SNAPSHOT_DIDS, did_config

__all__ = ["CYCLE_NS", "Mode", "TcuController"]

_CODECS = did_config()

CYCLE_NS = 10_000_000
"""The controller's cycle: 10 ms."""

_BEFORE_INERTIA = frozenset({Phase.FILL, Phase.TORQUE, Phase.RELEASE})
"""Shift phases before the engine speed moves towards the new gear."""
_ENGAGE_AFTER_OPEN_S = 0.03
"""Both clutches open this long before a launch clutch takes up the drive."""


class TcuController:
    """``step(inputs, now_ns) -> outputs`` at a 10 ms cycle (see the module docstring).

    The parts, each its own module: what the TCU believes about the vehicle (:attr:`state`),
    what the driver asks (:attr:`driver`), which gear it wants (:attr:`choice`: the schedule
    under the limp-home limits), the clutches (:attr:`clutches`), the synchronisers
    (:attr:`rails`), the launch (:attr:`engage`), the shift (:attr:`sequencer`), traction
    control, the engine guard, the diagnostics and the status it reports.  This class is the
    mode machine that uses them.
    """

    def __init__(self, cal: TcuCalibration, memory: DtcMemory | None = None) -> None:
        """``memory``: the fault memory to report to (the node keeps one over ignition cycles);
        None makes a fresh one."""
        self.cal = cal
        self.clutch = ClutchModel(cal)
        self.schedule = ShiftSchedule(cal)
        self.engage = EngageController(cal)
        self.sequencer = ShiftSequencer(cal, self.clutch)
        self.diagnostics = Diagnostics(cal, memory, snapshot=self.snapshot)
        self.traction = TractionLimiter(cal)
        self.rails = {1: ShaftRails(1, cal), 2: ShaftRails(2, cal)}
        self.state = VehicleState(cal, self.diagnostics, self.rails)
        self.driver = DriverCommands(cal)
        self.choice = GearChoice(
            cal, self.schedule, self.diagnostics, self.rails, self.state, self.driver
        )
        self.clutches = ClutchControl(self.clutch, self.rails)
        self.engine_guard = OpenEngineGuard(cal)
        self.out = TcuOutputs()
        self._ratio = self.state.ratio
        self._mode_handlers = {
            Mode.NEUTRAL: self._neutral,
            Mode.ENGAGE: self._engaged_slipping,
            Mode.DRIVE: self._drive,
            Mode.SHIFT: self._shift,
        }
        """The handler of each running mode, built once (Init and Safe have none)."""
        self.mode = Mode.INIT
        self.ignition_on = True
        """False after terminal 15 went off: the strategy stays in Init (clutches open, forks
        held, no intervention) and nothing is monitored; the node starts a new controller at the
        next ignition on."""
        self._inp = TcuInputs()
        self.gear = 0
        """The gear carrying (or about to carry) the drive; the from-gear during a shift."""
        self.target_gear = 0
        self._last_ns: int | None = None
        self.shift_log: list[tuple[int, int, int, str, float]] = []
        """(start ns, from, to, kind, duration s) of every completed shift."""
        self._shift_start_ns = 0
        self._dt = 0.01
        self._now = 0

    @property
    def manual(self) -> bool:
        """Whether the paddles drive (manual mode in D or S)."""
        return self.driver.manual

    # ------------------------------------------------------------------ diagnostics data
    def diagnostic_values(self) -> dict[int, tuple[float, ...]]:
        """Physical values of the numeric DIDs of :mod:`hil.uds.description`, now."""
        inp = self._inp
        speed = inp.vehicle_speed_kmh if inp.brake_valid else self.state.speed
        kiss = self.clutch.kiss_bar
        return {
            0x0100: (speed,),
            0x0101: (self.state.n_e,),
            0x0102: (float(self.out.gear_actual), float(self.out.gear_target)),
            0x0103: (inp.clutch1_temp_c, inp.clutch2_temp_c),
            0x0104: (kiss, kiss),
            0x0105: (float(self.diagnostics.memory.count),),
            0x0110: (self.engage.creep_torque_nm,),
        }

    def snapshot(self) -> dict[int, bytes]:
        """The snapshot record's DIDs (vehicle speed, engine speed, gear, clutch temperatures)
        encoded as UDS returns them: taken when a code first fails."""
        values = self.diagnostic_values()
        return {did: _CODECS[did].encode(*values[did]) for did in SNAPSHOT_DIDS}

    # ------------------------------------------------------------------ cycle
    def step(self, inp: TcuInputs, now_ns: int) -> TcuOutputs:
        """One control cycle at ``now_ns``; returns the (reused) outputs."""
        dt = (now_ns - self._last_ns) / 1e9 if self._last_ns is not None else CYCLE_NS / 1e9
        if dt <= 0.0:
            dt = CYCLE_NS / 1e9
        self._last_ns = now_ns
        self._dt = dt
        self._now = now_ns
        self.state.read(inp, dt, self.gear)
        self.driver.read(inp, now_ns)
        failed_rail = self._take_failed_rail()
        out = self.out
        self._inp = inp
        if not self.ignition_on:
            self.mode = Mode.INIT
            self._set_open()
            self._write_outputs(inp)
            return out
        rails = self.rails
        self.diagnostics.update(
            inp,
            now_ns,
            dt,
            commands=out,  # last cycle's: this cycle's are written below
            locked_shaft=shaft_of_gear(self.gear) if self.mode == Mode.DRIVE else 0,
            engaged=(rails[1].engaged_gear, rails[2].engaged_gear),
            failed_rail=failed_rail,
        )
        self._update_mode(inp)
        self._write_outputs(inp)
        return out

    def _take_failed_rail(self) -> int | None:
        """The rail whose synchroniser gave up since the last cycle (shaft 2's if both did),
        for the diagnostics; each shaft forgets its report."""
        failed_rail = None
        for shaft in (1, 2):
            rails = self.rails[shaft]
            if rails.failed_rail is not None:
                failed_rail = rails.failed_rail
                rails.failed_rail = None
        return failed_rail

    def _request(self) -> str:
        """What the lever asks for: 'N', 'D' or 'R' (a direction change waits for low speed)."""
        state = self.state
        return self.driver.request(state.out_rpm * state.kmh_per_rpm)

    # ------------------------------------------------------------------ modes
    def _update_mode(self, inp: TcuInputs) -> None:
        diag = self.diagnostics
        mode = self.mode
        if mode == Mode.INIT:
            if inp.engine_valid and inp.shaft_speeds_valid and inp.rails_valid and self.ignition_on:
                self._to_neutral()
            else:
                self._set_open()
                return
        if diag.safe_state:
            if self.mode != Mode.SAFE:
                self.mode = Mode.SAFE
                self.sequencer.phase = Phase.IDLE
            self._set_open()
            return
        if self.mode == Mode.SAFE:
            self._to_neutral()
        state = self.state
        if self.mode in CARRYING_MODES and inp.engine_valid:
            self.traction.update(state.wheel_slip, state.te, state.td, self._dt)
        else:
            self.traction.reset()
        self._mode_handlers[self.mode](inp)

    def _to_neutral(self) -> None:
        self.mode = Mode.NEUTRAL
        self.driver.manual_gear = 0
        self.sequencer.phase = Phase.IDLE
        self._set_open()

    def _set_open(self) -> None:
        self.clutches.open_both()
        self._no_intervention()

    def _no_intervention(self) -> None:
        out = self.out
        out.engine_intervention = 0
        out.engine_torque_request_nm = 0.0

    def _preselect(self, shaft: int, gear: int) -> None:
        hold = self.mode == Mode.SAFE or self.diagnostics.hold_gear
        self.clutches.preselect(shaft, gear, self.state.positions, self._now, hold)

    def _neutral(self, inp: TcuInputs) -> None:
        self._set_open()
        choice = self.choice
        request = self._request()
        gear = choice.launch_gear(request == "R")
        if request == "R":
            self._preselect(1, gear)
            self._preselect(2, 2 if choice.allowed(2) else 0)
            self.target_gear = gear
        else:
            self._preselect(shaft_of_gear(gear) or 1, gear)
            other = 2 if shaft_of_gear(gear) == 1 else 1
            self._preselect(other, choice.neighbour(gear, other))
            self.target_gear = gear if request == "D" else 0
        if request == "N" or gear == 0 or not inp.engine_valid:
            return
        engaged = self.rails[shaft_of_gear(gear)].engaged_gear == gear
        if engaged and self.clutches.open_for(_ENGAGE_AFTER_OPEN_S):
            self.mode = Mode.ENGAGE
            self.gear = gear
            self.engage.start(self.state.n_e)
            self._engaged_slipping(inp)

    def _engaged_slipping(self, inp: TcuInputs) -> None:
        gear = self.gear
        shaft = shaft_of_gear(gear)
        request = self._request()
        wrong_direction = (request == "R") != (gear == REVERSE)
        if (
            request == "N"
            or wrong_direction
            or not inp.engine_valid
            or self.rails[shaft].engaged_gear != gear
            or not self.choice.allowed(gear)
        ):
            self._to_neutral()
            return
        other = 3 - shaft
        self._preselect(other, self.choice.neighbour(gear, other))
        state = self.state
        torque = self.engage.step(
            state.pedal,
            state.brake,
            state.n_e,
            state.te,
            state.shaft_speed(shaft, inp),
            state.out_accel * self._ratio[gear],
            self._dt,
        )
        out = self.out
        out.engine_intervention = 0
        out.engine_torque_request_nm = 0.0
        limit = self.traction.limit_nm
        if self.traction.active:
            if torque > limit:
                torque = limit
            wanted = limit + self.cal.launch.speed_gain_nm_per_rpm * (self.engage.n_ref - state.n_e)
            if self.diagnostics.intervention_ok:
                out.engine_intervention = 1
                out.engine_torque_request_nm = wanted if wanted > 0.0 else 0.0
        self.clutches.carry(shaft, torque)
        self.target_gear = gear
        if self.engage.ready_to_lock:
            self.mode = Mode.DRIVE

    def _drive(self, inp: TcuInputs) -> None:
        gear = self.gear
        shaft = shaft_of_gear(gear)
        other = 3 - shaft
        state = self.state
        request = self._request()
        if request == "N" or (request == "R") != (gear == REVERSE):
            self._to_neutral()
            return
        if self.rails[shaft].engaged_gear != gear and inp.rails_valid:
            self._to_neutral()
            return
        if abs(state.shaft_speed(shaft, inp)) < self.cal.engine.stall_guard_rpm:
            self._stalling(inp, gear)
            return
        if inp.engine_valid:
            lock = self.clutch.lock_torque(state.te, state.td)
        else:
            lock = self.clutch.max_torque_nm
        self.clutches.carry(shaft, lock)
        if self.traction.active and self.diagnostics.intervention_ok:
            self.out.engine_intervention = 1
            self.out.engine_torque_request_nm = self.traction.limit_nm
        else:
            self._no_intervention()
        target = self.choice.drive_target(gear)
        self.target_gear = target
        if target == gear:
            if gear != REVERSE and not self.diagnostics.hold_gear:
                self._preselect(other, self.choice.neighbour(gear, other))
            return
        if shaft_of_gear(target) == shaft:
            self._to_neutral()
            return
        self._preselect(other, target)
        ready = (
            self.rails[other].engaged_gear == target
            and inp.engine_valid
            and self.clutches.open_on(other)
        )
        if ready:
            self._start_shift(inp, gear, target)

    def _stalling(self, inp: TcuInputs, gear: int) -> None:
        """The shaft carrying the drive turns too slowly for the engine: slip the clutch again
        in the lowest gear (a launch), else open."""
        lowest = gear == REVERSE or gear == self.choice.best_forward(1)
        if lowest and inp.engine_valid:
            self.mode = Mode.ENGAGE
            self.engage.start(self.state.n_e)
            self._engaged_slipping(inp)
        else:
            self._to_neutral()

    def _start_shift(self, inp: TcuInputs, gear: int, target: int) -> None:
        state = self.state
        # no torque-phase boost while traction control bounds the torque
        full_load = state.engine_max if self.traction.limit_nm > state.engine_max else 0.0
        self.sequencer.start(
            gear,
            target,
            state.te,
            min(state.td, self.traction.limit_nm),
            ratio_step=self._ratio[gear] / self._ratio[target],
            engine_max_nm=full_load,
        )
        self._shift_start_ns = self._now
        self.mode = Mode.SHIFT
        self._shift(inp)

    def _shift(self, inp: TcuInputs) -> None:
        seq = self.sequencer
        from_shaft = shaft_of_gear(seq.from_gear)
        to_shaft = shaft_of_gear(seq.to_gear)
        if self._request() == "N":
            self._to_neutral()
            return
        if not inp.engine_valid or not inp.shaft_speeds_valid:
            before_inertia = seq.phase in _BEFORE_INERTIA
            self.gear = (
                seq.from_gear if before_inertia and seq.to_gear > seq.from_gear else seq.to_gear
            )
            seq.phase = Phase.IDLE
            self.mode = Mode.DRIVE
            self._drive(inp)
            return
        state = self.state
        seq.step(
            state.te,
            min(state.td, self.traction.limit_nm),
            state.n_e,
            state.shaft_speed(to_shaft, inp),
            state.out_accel * self._ratio[seq.to_gear],
            self._dt,
            self.diagnostics.intervention_ok,
        )
        self.clutches.hand_over(from_shaft, seq.t_off, to_shaft, seq.t_on)
        out = self.out
        out.engine_intervention = seq.intervention if self.diagnostics.intervention_ok else 0
        out.engine_torque_request_nm = seq.request_nm if out.engine_intervention else 0.0
        self.target_gear = seq.to_gear
        if seq.phase == Phase.LOCK and seq.t_off <= 0.0:
            # the off-going clutch is empty while the on-coming one locks: its shaft may
            # already preselect the next gear
            self._preselect(from_shaft, self.choice.neighbour(seq.to_gear, from_shaft))
        if seq.phase == Phase.DONE:
            self.shift_log.append(
                (self._shift_start_ns, seq.from_gear, seq.to_gear, seq.kind, seq.elapsed_s)
            )
            seq.phase = Phase.IDLE
            self.gear = seq.to_gear
            self.mode = Mode.DRIVE

    # ------------------------------------------------------------------ outputs
    def _write_outputs(self, inp: TcuInputs) -> None:
        out = self.out
        mode = self.mode
        safe = mode == Mode.SAFE
        out.clutch1_pressure_cmd_bar = self.clutches.command(1, self._dt, safe)
        out.clutch2_pressure_cmd_bar = self.clutches.command(2, self._dt, safe)
        if not safe and mode != Mode.INIT:
            t1, t2 = self.rails[1].targets, self.rails[2].targets
            out.rail1_target_mm = t1[0]
            out.rail2_target_mm = t1[1]
            out.rail3_target_mm = t2[0]
            out.rail4_target_mm = t2[1]
        elif mode == Mode.INIT:
            p = self.state.positions
            if inp.rails_valid:
                out.rail1_target_mm, out.rail2_target_mm = p[0], p[1]
                out.rail3_target_mm, out.rail4_target_mm = p[2], p[3]
        self.engine_guard.apply(out, inp, self.state, self.clutches, mode in SLIPPING_MODES)
        if not self.diagnostics.intervention_ok and out.engine_intervention:
            self._no_intervention()
        write_status(out, mode, self.diagnostics, self.driver, self.gear, self.target_gear)
