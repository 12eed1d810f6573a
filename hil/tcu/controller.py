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
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch import ClutchModel
from hil.tcu.diagnostics import Diagnostics
from hil.tcu.dtc_memory import DtcMemory
from hil.tcu.gearbox import REVERSE, shaft_of_gear, status_gear_code
from hil.tcu.launch import EngageController
from hil.tcu.rails import ShaftRails
from hil.tcu.schedule import ShiftSchedule
from hil.tcu.shift import Phase, ShiftSequencer
from hil.tcu.traction import TractionLimiter
from hil.tcu.values import TcuInputs, TcuOutputs, TcuState
from hil.uds.description import SNAPSHOT_DIDS, did_config

__all__ = ["CYCLE_NS", "Mode", "TcuController"]

_CODECS = did_config()

CYCLE_NS = 10_000_000
"""The controller's cycle: 10 ms."""

# Selector lever codes (DBC value table SelectorLever) and status codes.
_P, _R, _N, _D, _S = 0, 1, 2, 3, 4
_M = 5
_DISPLAY_P = 8


class Mode:
    INIT = "init"
    NEUTRAL = "neutral"
    ENGAGE = "engage"
    DRIVE = "drive"
    SHIFT = "shift"
    SAFE = "safe"


_DRIVE_LEVERS = frozenset({_D, _S})
"""Lever positions asking for forward drive (the paddles shift in these)."""
_CARRYING_MODES = frozenset({Mode.ENGAGE, Mode.DRIVE, Mode.SHIFT})
"""Modes in which a clutch carries the drive, or is taking it up."""
_SLIPPING_MODES = frozenset({Mode.ENGAGE, Mode.SHIFT})
"""Modes that slip a clutch on purpose (a launch, a shift)."""
_BEFORE_INERTIA = frozenset({Phase.FILL, Phase.TORQUE, Phase.RELEASE})
"""Shift phases before the engine speed moves towards the new gear."""


class TcuController:
    """``step(inputs, now_ns) -> outputs`` at a 10 ms cycle (see the module docstring)."""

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
        self.out = TcuOutputs()
        gb = cal.gearbox
        self._ratio = gb.overall_ratios()
        self._kmh_per_rpm = 2.0 * 3.141592653589793 / 60.0 * gb.wheel_radius_m * 3.6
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
        self.manual = False
        self._manual_until_ns = 0
        self._manual_gear = 0
        """The gear the paddles asked for and the strategy still pursues (0 none): one step
        from the engaged gear at most, held until the shift is done or the request is dropped."""
        self._lever = _N
        self._paddle_up = False
        self._paddle_down = False
        self._last_ns: int | None = None
        self._positions = [0.0, 0.0, 0.0, 0.0]
        self._out_rpm = 0.0
        self._out_accel = 0.0
        self._prev_out: float | None = None
        self._clutch_open_s = [0.0, 1.0, 1.0]
        self._torque = [0.0, 0.0, 0.0]
        self._prefill = [False, False, False]
        self.shift_log: list[tuple[int, int, int, str, float]] = []
        """(start ns, from, to, kind, duration s) of every completed shift."""
        self._shift_start_ns = 0
        # per-cycle values shared by the mode handlers
        self._n_e = 0.0
        self._te = 0.0
        self._td = 0.0
        self._engine_max = 0.0
        self._pedal = 0.0
        self._brake = False
        self._speed = 0.0
        self._wheel_slip = 0.0
        self._dt = 0.01
        self._now = 0

    # ------------------------------------------------------------------ helpers
    def shaft_speed(self, shaft: int, inp: TcuInputs) -> float:
        """Measured input-shaft speed, or output speed x ratio of the gear engaged on it."""
        if inp.shaft_speeds_valid and self.diagnostics.shaft_ok[shaft]:
            return inp.shaft1_speed_rpm if shaft == 1 else inp.shaft2_speed_rpm
        gear = self.rails[shaft].engaged_gear
        return self._out_rpm * self._ratio[gear]

    def gear_speed(self, gear: int) -> float:
        """Input-shaft speed the gear would impose at the present output speed."""
        return self._out_rpm * self._ratio[gear]

    def allowed(self, gear: int) -> bool:
        if gear == 0:
            return True
        shaft = shaft_of_gear(gear)
        return self.diagnostics.shaft_ok[shaft] and gear not in self.rails[shaft].failed_gears

    def _best_forward(self, wanted: int) -> int:
        """The allowed forward gear nearest to ``wanted`` that keeps the engine in range."""
        if self.allowed(wanted):
            return wanted
        s = self.cal.schedule
        best, best_cost = 0, 1e9
        for gear in (1, 2, 3, 4, 5, 6):
            if not self.allowed(gear):
                continue
            rpm = self.gear_speed(gear)
            cost = abs(gear - wanted) + (10.0 if rpm > s.manual_max_rpm else 0.0)
            if gear > 1 and rpm < s.manual_min_rpm and self._speed > 8.0:
                cost += 5.0
            if cost < best_cost:
                best, best_cost = gear, cost
        return best

    def _launch_gear(self, reverse: bool) -> int:
        if reverse:
            return REVERSE if self.allowed(REVERSE) else 0
        if self._speed < 8.0:
            return self._best_forward(1)
        wanted = self.schedule.gear_for_speed(self._pedal, self._speed, self._lever == _S)
        return self._best_forward(wanted)

    def _request(self) -> str:
        """What the lever asks for: 'N', 'D' or 'R' (a direction change waits for low speed)."""
        lever = self._lever
        if lever == _R:
            moving_forward = self._out_rpm * self._kmh_per_rpm > self.cal.schedule.reverse_max_kmh
            return "N" if moving_forward else "R"
        if lever in _DRIVE_LEVERS:
            moving_back = -self._out_rpm * self._kmh_per_rpm > self.cal.schedule.reverse_max_kmh
            return "N" if moving_back else "D"
        return "N"

    # ------------------------------------------------------------------ diagnostics data
    def diagnostic_values(self) -> dict[int, tuple[float, ...]]:
        """Physical values of the numeric DIDs of :mod:`hil.uds.description`, now."""
        inp = self._inp
        speed = inp.vehicle_speed_kmh if inp.brake_valid else self._speed
        kiss = self.clutch.kiss_bar
        return {
            0x0100: (speed,),
            0x0101: (self._n_e,),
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
        self._read_inputs(inp, dt)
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

    def _read_inputs(self, inp: TcuInputs, dt: float) -> None:
        if inp.rails_valid:
            p = self._positions
            p[0] = inp.rail1_position_mm
            p[1] = inp.rail2_position_mm
            p[2] = inp.rail3_position_mm
            p[3] = inp.rail4_position_mm
        self.rails[1].read_engaged(self._positions)
        self.rails[2].read_engaged(self._positions)
        if inp.shaft_speeds_valid:
            out_rpm = inp.output_speed_rpm
        elif inp.brake_valid and self.diagnostics.vehicle_speed_ok:
            sign = -1.0 if inp.driving_direction == 2 else 1.0
            out_rpm = sign * inp.vehicle_speed_kmh / self._kmh_per_rpm
        elif inp.wheels_valid:
            mean = 0.5 * (inp.wheel_speed_fl_kmh + inp.wheel_speed_fr_kmh)
            out_rpm = (-1.0 if self._out_rpm < 0.0 else 1.0) * mean / self._kmh_per_rpm
        else:
            out_rpm = self._out_rpm
        if self._prev_out is not None:
            raw = (out_rpm - self._prev_out) / dt
            self._out_accel += (raw - self._out_accel) * dt / (0.04 + dt)
        self._prev_out = out_rpm
        self._out_rpm = out_rpm
        self._speed = abs(out_rpm) * self._kmh_per_rpm
        if inp.engine_valid:
            self._n_e = inp.engine_speed_rpm
            self._te = inp.engine_torque_nm
            self._pedal = inp.pedal_pct
        else:
            shaft = shaft_of_gear(self.gear)
            self._n_e = self.shaft_speed(shaft, inp) if shaft else self.cal.engine.idle_rpm
            self._te = 0.0
            self._pedal = 0.0
        self._td = inp.engine_torque_demand_nm if inp.engine_torques_valid else self._te
        # full-load torque now (0: unknown, so no torque-phase boost is asked for)
        self._engine_max = inp.engine_torque_max_nm if inp.engine_torques_valid else 0.0
        if inp.shaft_speeds_valid and inp.brake_valid and self.diagnostics.vehicle_speed_ok:
            self._wheel_slip = self._speed - inp.vehicle_speed_kmh
        elif inp.shaft_speeds_valid and inp.wheels_valid:
            # the ESP's speed is not believed: the undriven rear wheels give the car's speed
            # (front-wheel drive, as the output-speed substitute below assumes too)
            rear = 0.5 * (inp.wheel_speed_rl_kmh + inp.wheel_speed_rr_kmh)
            self._wheel_slip = self._speed - rear
        else:
            self._wheel_slip = 0.0
        self._brake = inp.brake_valid and inp.brake_pedal_pressed > 0.5
        if inp.selector_valid:
            lever = int(inp.selector_lever + 0.5)
            if lever != self._lever:
                self.manual = False
            self._lever = lever if 0 <= lever <= 4 else _N
            up = inp.paddle_up > 0.5
            down = inp.paddle_down > 0.5
            self._edge_up = up and not self._paddle_up
            self._edge_down = down and not self._paddle_down
            self._paddle_up, self._paddle_down = up, down
        else:
            self._edge_up = self._edge_down = False
        if (self._edge_up or self._edge_down) and self._lever in _DRIVE_LEVERS:
            self.manual = True
            self._manual_until_ns = self._now + int(self.cal.schedule.manual_timeout_s * 1e9)
        elif self.manual and self._lever == _D and self._now > self._manual_until_ns:
            self.manual = False
        if not self.manual:
            self._manual_gear = 0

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
        if self.mode in _CARRYING_MODES and inp.engine_valid:
            self.traction.update(self._wheel_slip, self._te, self._td, self._dt)
        else:
            self.traction.reset()
        self._mode_handlers[self.mode](inp)

    def _to_neutral(self) -> None:
        self.mode = Mode.NEUTRAL
        self._manual_gear = 0
        self.sequencer.phase = Phase.IDLE
        self._set_open()

    def _set_open(self) -> None:
        self._torque[1] = self._torque[2] = 0.0
        self._prefill[1] = self._prefill[2] = False
        out = self.out
        out.engine_intervention = 0
        out.engine_torque_request_nm = 0.0

    def _neutral(self, inp: TcuInputs) -> None:
        self._set_open()
        request = self._request()
        gear = self._launch_gear(request == "R")
        if request == "R":
            self._preselect(1, gear)
            self._preselect(2, 2 if self.allowed(2) else 0)
            self.target_gear = gear
        else:
            self._preselect(shaft_of_gear(gear) or 1, gear)
            other = 2 if shaft_of_gear(gear) == 1 else 1
            self._preselect(other, self._neighbour(gear, other))
            self.target_gear = gear if request == "D" else 0
        if request == "N" or gear == 0 or not inp.engine_valid:
            return
        if self.rails[shaft_of_gear(gear)].engaged_gear == gear and self._clutches_open_for(0.03):
            self.mode = Mode.ENGAGE
            self.gear = gear
            self.engage.start(self._n_e)
            self._engaged_slipping(inp)

    def _neighbour(self, gear: int, shaft: int) -> int:
        """The gear to hold ready on ``shaft`` next to ``gear`` (0 for none)."""
        if gear == REVERSE or gear == 0:
            return 2 if shaft == 2 and self.allowed(2) and self._speed < 8.0 else 0
        up, down = gear + 1, gear - 1
        pre = self.cal.preselect
        prefer_down = (
            self._out_accel * self._kmh_per_rpm / 3.6 < pre.decel_threshold_mps2 or self._brake
        ) and not self._pedal > 50.0
        if not prefer_down and gear < 6 and self._pedal < 5.0:
            mid = (
                0.5
                * (
                    self.schedule.upshift_kmh(gear, self._pedal)
                    + self.schedule.downshift_kmh(gear, self._pedal)
                )
                if gear > 1
                else 0.0
            )
            prefer_down = self._speed < mid
        order = (down, up) if prefer_down else (up, down)
        for cand in order:
            if 1 <= cand <= 6 and shaft_of_gear(cand) == shaft and self.allowed(cand):
                rpm = abs(self.gear_speed(cand))
                if rpm <= pre.max_shaft_rpm and (
                    cand > down or rpm >= pre.min_shaft_rpm or cand == 1
                ):
                    return cand
        return 0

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
            or not self.allowed(gear)
        ):
            self._to_neutral()
            return
        other = 3 - shaft
        self._preselect(other, self._neighbour(gear, other))
        torque = self.engage.step(
            self._pedal,
            self._brake,
            self._n_e,
            self._te,
            self.shaft_speed(shaft, inp),
            self._out_accel * self._ratio[gear],
            self._dt,
        )
        out = self.out
        out.engine_intervention = 0
        out.engine_torque_request_nm = 0.0
        limit = self.traction.limit_nm
        if self.traction.active:
            if torque > limit:
                torque = limit
            wanted = limit + self.cal.launch.speed_gain_nm_per_rpm * (self.engage.n_ref - self._n_e)
            if self.diagnostics.intervention_ok:
                out.engine_intervention = 1
                out.engine_torque_request_nm = wanted if wanted > 0.0 else 0.0
        self._torque[shaft] = torque
        self._torque[other] = 0.0
        self._prefill[shaft] = True
        self._prefill[other] = False
        self.target_gear = gear
        if self.engage.ready_to_lock:
            self.mode = Mode.DRIVE

    def _drive(self, inp: TcuInputs) -> None:
        gear = self.gear
        shaft = shaft_of_gear(gear)
        other = 3 - shaft
        diag = self.diagnostics
        request = self._request()
        if request == "N" or (request == "R") != (gear == REVERSE):
            self._to_neutral()
            return
        if self.rails[shaft].engaged_gear != gear and inp.rails_valid:
            self._to_neutral()
            return
        shaft_rpm = self.shaft_speed(shaft, inp)
        if abs(shaft_rpm) < self.cal.engine.stall_guard_rpm:
            lowest = gear == REVERSE or gear == self._best_forward(1)
            if lowest and inp.engine_valid:
                self.mode = Mode.ENGAGE
                self.engage.start(self._n_e)
                self._engaged_slipping(inp)
            else:
                self._to_neutral()
            return
        if inp.engine_valid:
            lock = self.clutch.lock_torque(self._te, self._td)
        else:
            lock = self.clutch.max_torque_nm
        self._torque[shaft] = lock
        self._torque[other] = 0.0
        self._prefill[shaft] = True
        self._prefill[other] = False
        if self.traction.active and self.diagnostics.intervention_ok:
            self.out.engine_intervention = 1
            self.out.engine_torque_request_nm = self.traction.limit_nm
        else:
            self.out.engine_intervention = 0
            self.out.engine_torque_request_nm = 0.0
        target = gear
        if gear != REVERSE and not diag.hold_gear:
            if not self.allowed(gear):
                target = self._best_forward(gear)
            elif self.manual:
                target = self._manual_target(gear)
            else:
                target = self.schedule.automatic(gear, self._pedal, self._speed, self._lever == _S)
            if target != gear and not self.allowed(target):
                target = self._best_forward(target)
                if target == gear - 2 or target == gear + 2:
                    # a same-shaft change is a slow shift: only when the engine leaves its range
                    rpm = self._n_e
                    s = self.cal.schedule
                    if s.manual_min_rpm < rpm < s.manual_max_rpm:
                        target = gear
        self.target_gear = target
        if target == gear:
            if gear != REVERSE and not diag.hold_gear:
                self._preselect(other, self._neighbour(gear, other))
            return
        if shaft_of_gear(target) == shaft:
            self._to_neutral()
            return
        self._preselect(other, target)
        ready = (
            self.rails[other].engaged_gear == target
            and inp.engine_valid
            and self._clutch_open_on(other)
        )
        if ready:
            # no torque-phase boost while traction control bounds the torque
            full_load = self._engine_max if self.traction.limit_nm > self._engine_max else 0.0
            self.sequencer.start(
                gear,
                target,
                self._te,
                min(self._td, self.traction.limit_nm),
                ratio_step=self._ratio[gear] / self._ratio[target],
                engine_max_nm=full_load,
            )
            self._shift_start_ns = self._now
            self.mode = Mode.SHIFT
            self._shift(inp)

    def _manual_target(self, gear: int) -> int:
        """Manual mode: the paddle request pending (a pull lasts one cycle, the shift longer),
        moved by this cycle's pulls, within one step of ``gear`` and the rpm limits."""
        pending = self._manual_gear
        base = pending if pending and abs(pending - gear) == 1 else gear
        target = self.schedule.manual(base, self._edge_up, self._edge_down, self._speed)
        if abs(target - gear) > 1:
            target = base
        self._manual_gear = target if target != gear else 0
        return target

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
        seq.step(
            self._te,
            min(self._td, self.traction.limit_nm),
            self._n_e,
            self.shaft_speed(to_shaft, inp),
            self._out_accel * self._ratio[seq.to_gear],
            self._dt,
            self.diagnostics.intervention_ok,
        )
        self._torque[from_shaft] = seq.t_off
        self._torque[to_shaft] = seq.t_on
        self._prefill[from_shaft] = True
        self._prefill[to_shaft] = True
        out = self.out
        out.engine_intervention = seq.intervention if self.diagnostics.intervention_ok else 0
        out.engine_torque_request_nm = seq.request_nm if out.engine_intervention else 0.0
        self.target_gear = seq.to_gear
        if seq.phase == Phase.LOCK and seq.t_off <= 0.0:
            # the off-going clutch is empty while the on-coming one locks: its shaft may
            # already preselect the next gear
            self._preselect(from_shaft, self._neighbour(seq.to_gear, from_shaft))
        if seq.phase == Phase.DONE:
            self.shift_log.append(
                (self._shift_start_ns, seq.from_gear, seq.to_gear, seq.kind, seq.elapsed_s)
            )
            seq.phase = Phase.IDLE
            self.gear = seq.to_gear
            self.mode = Mode.DRIVE

    # ------------------------------------------------------------------ rails and clutches
    def _clutch_open_on(self, shaft: int) -> bool:
        return self._clutch_open_s[shaft] >= 0.03

    def _clutches_open_for(self, seconds: float) -> bool:
        return self._clutch_open_s[1] >= seconds and self._clutch_open_s[2] >= seconds

    def _preselect(self, shaft: int, gear: int) -> None:
        rails = self.rails[shaft]
        may_move = (
            self._clutch_open_on(shaft) and self._torque[shaft] <= 0.0 and self.mode != Mode.SAFE
        )
        if self.diagnostics.hold_gear:
            may_move = False
        rails.update(gear, self._positions, self._now, may_move)

    def _limit_open_engine(self, inp: TcuInputs) -> None:
        """Both clutches open (or commanded closed while the engine runs away from both
        shafts: the drive is lost) and the engine above ``engine.open_limit_rpm``: a torque
        limit request (proportional to the excess speed, never above the driver's torque) keeps
        a driver on the pedal from holding the unloaded engine on its fuel cut, as after a
        hydraulics fault that opened the clutches at speed."""
        if not inp.engine_valid or self.mode in _SLIPPING_MODES:
            return  # a launch or a shift slips the clutches on purpose
        if self._torque[1] > 0.0 or self._torque[2] > 0.0:
            # commanded closed, yet the engine runs away from both shafts: the drive is lost
            # (no pressure reaches the clutches)
            if not inp.shaft_speeds_valid:
                return
            fastest = max(self.shaft_speed(1, inp), self.shaft_speed(2, inp))
            if self._n_e - fastest < self.cal.diagnostics.slip_fault_rpm:
                return
        e = self.cal.engine
        excess = self._n_e - e.open_limit_rpm
        if excess <= 0.0:
            return
        demand = self._td if self._td > 0.0 else 0.0
        request = demand - e.open_limit_gain_nm_per_rpm * excess
        out = self.out
        out.engine_intervention = 1
        out.engine_torque_request_nm = request if request > 0.0 else 0.0

    def _clutch_command(self, shaft: int) -> float:
        """The pressure command of ``shaft``'s clutch for this cycle's torque (pre-filled unless
        its synchroniser works or the TCU is safe); counts how long the clutch has been open."""
        torque = self._torque[shaft]
        moving = self.rails[shaft].busy() or (self.mode == Mode.SAFE)
        pressure = self.clutch.pressure_for(torque, self._prefill[shaft] and not moving)
        if torque <= 0.0:
            self._clutch_open_s[shaft] += self._dt
        else:
            self._clutch_open_s[shaft] = 0.0
        return pressure

    def _write_outputs(self, inp: TcuInputs) -> None:
        out = self.out
        out.clutch1_pressure_cmd_bar = self._clutch_command(1)
        out.clutch2_pressure_cmd_bar = self._clutch_command(2)
        if self.mode != Mode.SAFE and self.mode != Mode.INIT:
            t1, t2 = self.rails[1].targets, self.rails[2].targets
            out.rail1_target_mm = t1[0]
            out.rail2_target_mm = t1[1]
            out.rail3_target_mm = t2[0]
            out.rail4_target_mm = t2[1]
        elif self.mode == Mode.INIT:
            p = self._positions
            if inp.rails_valid:
                out.rail1_target_mm, out.rail2_target_mm = p[0], p[1]
                out.rail3_target_mm, out.rail4_target_mm = p[2], p[3]
        self._limit_open_engine(inp)
        if not self.diagnostics.intervention_ok and out.engine_intervention:
            out.engine_intervention = 0
            out.engine_torque_request_nm = 0.0
        diag = self.diagnostics
        mode = self.mode
        if mode == Mode.INIT:
            state = TcuState.SAFE_STATE if diag.safe_state else TcuState.INIT
        elif diag.safe_state or mode == Mode.SAFE:
            state = TcuState.SAFE_STATE
        elif diag.limp:
            state = TcuState.LIMP_HOME
        elif diag.degraded:
            state = TcuState.DEGRADED
        else:
            state = TcuState.NORMAL
        out.tcu_state = state
        out.limp_home = 1 if state >= TcuState.LIMP_HOME else 0
        out.active_dtc = diag.memory.active_dtc
        out.dtc_count = diag.memory.count
        carrying = self.gear if mode in _CARRYING_MODES else 0
        out.gear_actual = status_gear_code(carrying)
        out.gear_target = status_gear_code(self.target_gear)
        out.shift_active = 1 if mode == Mode.SHIFT else 0
        lever = self._lever
        selector = _M if self.manual and lever in _DRIVE_LEVERS else lever
        out.selector_actual = selector
        out.display_mode = selector
        if lever == _P:
            out.display_gear = _DISPLAY_P
        elif lever == _N:
            out.display_gear = 0
        else:
            out.display_gear = status_gear_code(
                self.target_gear if mode == Mode.SHIFT else carrying
            )
