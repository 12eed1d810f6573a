"""Clutch-to-clutch shift sequencer: the four shift types as phase sequences.

Power-on upshift: *fill* (the on-coming clutch to its kiss point, the off-going one down to just
above its slip point), *torque phase* (the engine torque handed linearly from the off-going to the
on-coming clutch, the off-going capacity falling exactly as the on-coming one rises, a margin
above what it still carries, so it stays locked and never reverses; a raise intervention lifts
the engine torque by the ratio step so the wheel torque does not fall; then a hold of one
actuator lag, so the off-going clutch is empty before the engine is pulled down), *inertia
phase* (the engine pulled down to the new gear's speed along a smoothstep slip profile, planned
one actuator lag ahead and by the slip actually taken away; the boost hands over to a limit
intervention that takes part of the inertia torque away, ramped in and, before synchronisation,
out again, so the on-coming clutch locks carrying the driver's torque), *lock* (the on-coming
clutch to its locked capacity).  At part load the inertia phase is stretched so the clutch's
extra pull stays within ``max_pull_factor`` x the driver's torque.

Power-off upshift: *release* the off-going clutch, the engine falls by its drag (helped by the
on-coming clutch when it falls too slowly), *lock*.

Power-on downshift: *inertia phase* first (the off-going clutch slips so the engine flares up to
just above the new gear's speed, with a raise intervention where the driver's torque is too
small to flare it in time), then the *torque phase* hands the torque over, then *lock*.

Power-off downshift: *release* the off-going clutch and blip the engine with a raise intervention
to the new gear's speed (without intervention the on-coming clutch drags the engine up), *lock*.

Clutch torques come from the engine's dynamics I dw/dt = T_engine - T_clutch: feed-forward from
the measured engine torque and the reference trajectory, plus a proportional speed correction.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch import ClutchModel
from hil.tcu.launch import RPM_TO_RAD, smoothstep, smoothstep_slope

__all__ = ["Phase", "ShiftKind", "ShiftSequencer"]


class ShiftKind:
    UP_POWER_ON = "upshift_power_on"
    UP_POWER_OFF = "upshift_power_off"
    DOWN_POWER_ON = "downshift_power_on"
    DOWN_POWER_OFF = "downshift_power_off"


class Phase:
    IDLE = "idle"
    FILL = "fill"
    TORQUE = "torque"
    INERTIA = "inertia"
    RELEASE = "release"
    LOCK = "lock"
    DONE = "done"


_NOT_RUNNING = frozenset({Phase.IDLE, Phase.DONE})
"""Phases with no shift under way."""
_ENDING = frozenset({Phase.LOCK, Phase.DONE})
"""Phases a timed-out shift no longer needs to be cut short to."""


def _lerp(a: float, b: float, y: float) -> float:
    if y >= 1.0:
        return b
    return a + (b - a) * y


class ShiftSequencer:
    """Runs one shift at a time; the controller reads the torques and the intervention."""

    def __init__(self, cal: TcuCalibration, clutch: ClutchModel) -> None:
        s = cal.shift
        self._s = s
        self._clutch = clutch
        self._inertia = cal.engine.inertia_kgm2
        self._kp = s.speed_gain_nm_per_rpm
        self._max_t = clutch.max_torque_nm
        self._lead_s = s.actuator_lead_ms / 1000.0
        self.kind = ""
        self.phase = Phase.IDLE
        self.from_gear = 0
        self.to_gear = 0
        self.t_off = 0.0
        self.t_on = 0.0
        self.intervention = 0
        self.request_nm = 0.0
        self.elapsed_s = 0.0
        self.timed_out = False
        self._phase_t = 0.0
        self._t_ip = 0.1
        self._e0 = 0.0
        self._e_end = 0.0
        self._t_off0 = 0.0
        self._t_on0 = 0.0
        self._req0 = 0.0
        self._inertia_started = False
        self._ratio_step = 1.0
        self._engine_max_nm = 1e9
        self._boost_nm = 0.0
        self._dt = 0.01
        self._e_prev: float | None = None
        self._base_nm = 0.0
        self._pull_nm = 0.0
        self._reduction_nm = 0.0
        self._on_accel = 0.0

    @property
    def active(self) -> bool:
        return self.phase not in _NOT_RUNNING

    def start(
        self,
        from_gear: int,
        to_gear: int,
        engine_nm: float,
        demand_nm: float,
        *,
        ratio_step: float = 1.0,
        engine_max_nm: float = 1e9,
    ) -> None:
        """Begin a shift.  ``ratio_step`` is the from-gear's overall ratio over the to-gear's
        (the factor the wheel torque falls by in an upshift's torque phase), ``engine_max_nm``
        the engine's full-load torque now (how far a torque-phase boost may go)."""
        up = to_gear > from_gear
        self._ratio_step = ratio_step
        self._engine_max_nm = engine_max_nm
        self._boost_nm = 0.0
        power_on = max(engine_nm, demand_nm) > self._s.power_on_threshold_nm
        if up:
            self.kind = ShiftKind.UP_POWER_ON if power_on else ShiftKind.UP_POWER_OFF
        else:
            self.kind = ShiftKind.DOWN_POWER_ON if power_on else ShiftKind.DOWN_POWER_OFF
        self.from_gear = from_gear
        self.to_gear = to_gear
        self.t_off = self._clutch.lock_torque(engine_nm, demand_nm)
        self.t_on = 0.0
        self.intervention = 0
        self.request_nm = 0.0
        self.elapsed_s = 0.0
        self.timed_out = False
        first = {
            ShiftKind.UP_POWER_ON: Phase.FILL,
            ShiftKind.UP_POWER_OFF: Phase.RELEASE,
            ShiftKind.DOWN_POWER_ON: Phase.INERTIA,
            ShiftKind.DOWN_POWER_OFF: Phase.INERTIA,
        }[self.kind]
        self._enter(first, 0.0, 0.0)

    def _enter(self, phase: str, engine_rpm: float, on_rpm: float) -> None:
        self.phase = phase
        self._phase_t = 0.0
        self._t_off0 = self.t_off
        self._t_on0 = self.t_on
        self._req0 = self.request_nm
        self._e_prev = None
        if phase == Phase.INERTIA:
            self._inertia_started = False

    def _setup_inertia(
        self, engine_rpm: float, on_rpm: float, engine_nm: float, demand_nm: float
    ) -> None:
        s = self._s
        self._e0 = engine_rpm - on_rpm
        up = self.to_gear > self.from_gear
        self._e_end = 0.0 if up else s.downshift_overshoot_rpm
        span = abs(self._e0 - self._e_end)
        t_ip = span / 1000.0 * s.inertia_ms_per_1000rpm
        own_nm = engine_nm - self._boost_nm  # the torque-phase boost is not the driver's
        if up and max(own_nm, demand_nm) <= s.power_on_threshold_nm:
            # the pedal is (or went) off: let the engine's drag do most of the work
            self.kind = ShiftKind.UP_POWER_OFF
            self.intervention = 0
            self.request_nm = 0.0
            drag = -engine_nm if engine_nm < -5.0 else 5.0
            natural_ms = 1000.0 * self._inertia * span * RPM_TO_RAD / drag
            t_ip = max(t_ip, 0.8 * natural_ms)
        elif up:
            # part load: stretch the phase so the clutch's extra pull (smoothstep peak: 1.5 x
            # the mean) stays within a multiple of the driver's torque; full load is unchanged
            pull_ms = 1500.0 * self._inertia * span * RPM_TO_RAD
            driver_nm = max(own_nm, demand_nm, s.power_on_threshold_nm)  # not the boost
            t_ip = max(t_ip, pull_ms / (s.max_pull_factor * driver_nm))
        t_ip = min(max(t_ip, s.min_inertia_ms), s.max_inertia_ms)
        self._t_ip = t_ip / 1000.0
        self._inertia_started = True

    def step(
        self,
        engine_nm: float,
        demand_nm: float,
        engine_rpm: float,
        on_rpm: float,
        on_accel_rpm_s: float,
        dt_s: float,
        intervention_allowed: bool,
    ) -> None:
        """Advance one cycle; sets t_off, t_on, intervention, request_nm and phase."""
        s = self._s
        self._dt = dt_s
        self._on_accel = on_accel_rpm_s
        self.elapsed_s += dt_s
        self._phase_t += dt_s
        t = self._phase_t
        phase = self.phase
        if self.elapsed_s * 1000.0 > s.timeout_ms and phase not in _ENDING:
            self.timed_out = True
            self._enter(Phase.LOCK, engine_rpm, on_rpm)
            phase = Phase.LOCK
            t = 0.0
        t_ref = engine_nm if engine_nm > 0.0 else 0.0
        if phase == Phase.FILL:
            y = t * 1000.0 / s.fill_ms
            self.t_on = 2.0
            self.t_off = _lerp(self._t_off0, t_ref * 1.15 + 25.0, y)
            if y >= 1.0:
                self._enter(Phase.TORQUE, engine_rpm, on_rpm)
        elif phase == Phase.RELEASE:
            y = t * 1000.0 / s.release_ms
            self.t_off = _lerp(self._t_off0, 0.0, y)
            self.t_on = 0.0
            if y >= 1.0:
                self._enter(Phase.INERTIA, engine_rpm, on_rpm)
        elif phase == Phase.TORQUE:
            self._torque_phase(t, t_ref, demand_nm, engine_rpm, on_rpm, intervention_allowed)
        elif phase == Phase.INERTIA:
            self._inertia_phase(
                t, engine_nm, demand_nm, engine_rpm, on_rpm, on_accel_rpm_s, intervention_allowed
            )
        elif phase == Phase.LOCK:
            y = t * 1000.0 / s.lock_ms
            self.t_off = 0.0
            self.t_on = _lerp(self._t_on0, self._clutch.lock_torque(engine_nm, demand_nm), y)
            if self.intervention:
                self.request_nm = _lerp(self._req0, demand_nm if self.intervention == 1 else 0.0, y)
            if y >= 1.0 and (
                abs(engine_rpm - on_rpm) < 2.0 * s.sync_slip_rpm or self.timed_out or t > 0.3
            ):
                self.intervention = 0
                self.request_nm = 0.0
                self.phase = Phase.DONE
        if self.t_on > self._max_t:
            self.t_on = self._max_t
        if self.t_on < 0.0:
            self.t_on = 0.0
        if self.t_off < 0.0:
            self.t_off = 0.0

    def _torque_phase(
        self,
        t: float,
        t_ref: float,
        demand_nm: float,
        engine_rpm: float,
        on_rpm: float,
        intervention_allowed: bool,
    ) -> None:
        s = self._s
        if self.to_gear > self.from_gear:
            # the off-going capacity falls exactly as the on-coming one rises, a margin above
            # what it still carries ((1 - f) of the torque): it stays locked, never reverses.
            # Both actuators lag alike, so the hand-over holds at the clutches too; the
            # inertia phase waits one actuator lag for the off-going clutch to be empty.
            y = t * 1000.0 / s.torque_phase_ms
            f = y if y < 1.0 else 1.0
            self.t_on = f * t_ref
            self.t_off = (1.0 - f) * (t_ref * 1.15 + 25.0)
            if intervention_allowed:
                self._torque_phase_boost(t, demand_nm)
            if t >= s.torque_phase_ms / 1000.0 + self._lead_s:
                self._enter(Phase.INERTIA, engine_rpm, on_rpm)
        else:
            y = t * 1000.0 / (0.8 * s.torque_phase_ms)
            e = engine_rpm - on_rpm
            rate = (e - self._e_prev) / self._dt if self._e_prev is not None else 0.0
            self._e_prev = e
            if y < 1.0:
                n_ref = on_rpm + s.downshift_overshoot_rpm * (1.0 - y)
                correction = self._kp * (engine_rpm - n_ref)
                if e > s.downshift_overshoot_rpm:
                    # the flare overshot: take it away along the shaped approach (a harder
                    # pull just before the lock would clunk)
                    approach = self._approach_decel(e, rate, self._on_accel, _DOWNSHIFT_RATE)
                    if approach < correction:
                        correction = approach
                self.t_on = y * t_ref + correction
                self.t_off = (1.0 - y) * t_ref
                return
            # handed over: the slip left (the flare's overshoot) is taken away along the shaped
            # approach, so the on-coming clutch locks with little inertia torque to lose
            self.t_off = 0.0
            if e < 0.25 * s.sync_slip_rpm or t > 0.8 * s.torque_phase_ms / 1000.0 + 0.3:
                self._enter(Phase.LOCK, engine_rpm, on_rpm)
                return
            goal = t_ref + self._approach_decel(e, rate, self._on_accel, _DOWNSHIFT_RATE)
            self.t_on = _towards(self.t_on, goal, s.inertia_pull_rate_nm_s * self._dt)

    def _inertia_phase(
        self,
        t: float,
        engine_nm: float,
        demand_nm: float,
        engine_rpm: float,
        on_rpm: float,
        on_accel_rpm_s: float,
        intervention_allowed: bool,
    ) -> None:
        s = self._s
        if not self._inertia_started:
            self._setup_inertia(engine_rpm, on_rpm, engine_nm, demand_nm)
        x = t / self._t_ip
        span = self._e_end - self._e0
        e_ref = self._e0 + span * smoothstep(x)
        e_rate = span * smoothstep_slope(x) / self._t_ip
        n_ref = on_rpm + e_ref
        ref_accel = (on_accel_rpm_s + e_rate) * RPM_TO_RAD
        inertia_nm = self._inertia * ref_accel
        error_nm = self._kp * (engine_rpm - n_ref)
        e = engine_rpm - on_rpm
        kind = self.kind
        if kind == ShiftKind.UP_POWER_ON:
            self._power_on_upshift_inertia(
                t,
                engine_nm,
                demand_nm,
                engine_rpm,
                on_rpm,
                n_ref,
                on_accel_rpm_s,
                intervention_allowed,
            )
            # the shaped lock-up ends only when the slip is (nearly) gone: a ramp to the locked
            # capacity while the clutch still slips would pull the engine down again
            done = e < 0.25 * s.sync_slip_rpm and x > 0.3
        elif kind == ShiftKind.UP_POWER_OFF:
            # on-coming clutch slips with the engine faster: it decelerates the engine
            self.t_off = 0.0
            self.t_on = engine_nm - inertia_nm + error_nm
            done = e < s.sync_slip_rpm and x > 0.3
        elif kind == ShiftKind.DOWN_POWER_ON:
            # off-going clutch slips with the engine faster than its shaft: it holds the engine
            self.t_on = 0.0
            if intervention_allowed:
                self._downshift_blip(x, span, demand_nm, on_accel_rpm_s, error_nm)
            self.t_off = engine_nm - inertia_nm + error_nm
            lock = self._clutch.lock_torque(engine_nm, demand_nm)
            if self.t_off > lock:
                self.t_off = lock
            done = e >= 0.5 * s.downshift_overshoot_rpm
        else:
            y = t * 1000.0 / s.release_ms
            self.t_off = _lerp(self._t_off0, 0.0, y)
            if intervention_allowed:
                self.t_on = 0.0
                request = inertia_nm + self.t_off - error_nm
                if request < 0.0:
                    request = 0.0
                elif request > s.max_blip_nm:
                    request = s.max_blip_nm
                self.intervention = 2
                self.request_nm = request
            else:
                # no blip available: the on-coming clutch (shaft faster) drags the engine up
                self.t_on = inertia_nm - engine_nm + self.t_off - error_nm
            done = e >= 0.5 * s.downshift_overshoot_rpm and y >= 1.0
        if done or x >= (2.5 if kind == ShiftKind.UP_POWER_ON else 1.5):
            if kind == ShiftKind.DOWN_POWER_ON:
                # synchronised: the blip ends (the engine's torque lag fades it out) and the
                # torque phase hands the drive over
                self.intervention = 0
                self.request_nm = 0.0
                self._enter(Phase.TORQUE, engine_rpm, on_rpm)
            else:
                self._enter(Phase.LOCK, engine_rpm, on_rpm)

    def _downshift_blip(
        self, x: float, span: float, demand_nm: float, on_accel_rpm_s: float, error_nm: float
    ) -> None:
        """Power-on downshift at part load: the driver's torque alone may not lift the engine
        to the new gear's speed in time (the off-going clutch would open completely and the
        drive is lost); a raise intervention adds what the flare needs, one actuator lag ahead,
        so the off-going clutch keeps carrying the driver's torque."""
        x_lead = x + self._lead_s / self._t_ip
        rate_lead = span * smoothstep_slope(x_lead) / self._t_ip
        # the speed error counts twice: with so little torque of its own the engine would
        # otherwise settle short of the new gear's speed (the off-going clutch holds it)
        need = demand_nm + self._inertia * (on_accel_rpm_s + rate_lead) * RPM_TO_RAD
        need -= 2.0 * error_nm
        if need > demand_nm:
            most = demand_nm + self._s.max_blip_nm
            self.intervention = 2
            self.request_nm = need if need < most else most
        else:
            self.intervention = 0
            self.request_nm = 0.0

    def _torque_phase_boost(self, t: float, demand_nm: float) -> None:
        """Fill the torque phase's hole: as the drive moves to the longer gear the wheel torque
        would fall by the ratio step, so a raise intervention lifts the engine torque by that
        step (within the engine's reserve and ``max_blip_nm``), one actuator lag ahead."""
        s = self._s
        full = demand_nm * (self._ratio_step - 1.0)
        reserve = self._engine_max_nm - demand_nm
        if full > reserve:
            full = reserve
        if full > s.max_blip_nm:
            full = s.max_blip_nm
        y = (t + self._lead_s) * 1000.0 / s.torque_phase_ms
        boost = full * (y if y < 1.0 else 1.0)
        if boost > 5.0:
            self._boost_nm = boost
            self.intervention = 2
            self.request_nm = demand_nm + boost
        else:
            self._boost_nm = 0.0

    def _power_on_upshift_inertia(
        self,
        t: float,
        engine_nm: float,
        demand_nm: float,
        engine_rpm: float,
        on_rpm: float,
        n_ref: float,
        on_accel_rpm_s: float,
        intervention_allowed: bool,
    ) -> None:
        """Pull the engine down to the new gear, mostly with the engine's own torque.

        While the on-coming clutch slips the wheels feel only its torque, not the engine's: so
        the clutch carries the driver's torque (reached from the torque phase's level along a
        slope of ``inertia_pull_rate_nm_s``) plus a small pull (at most
        ``inertia_pull_fraction`` of it, along the same slope), and a limit intervention takes
        the rest of the inertia torque out of the engine.  The slip rate wanted is as fast as
        that budget allows, and near the end ``slip / lockup_tau + lockup_rate`` evaluated one
        actuator lag ahead: the deceleration, and with it the inertia torque the clutch
        carries beyond the engine's, fades out before the lock, so the on-coming clutch locks
        with no clunk (the pull goes first, the intervention last, as the engine's torque does
        not reach the wheels).  A feedback on the slip-rate error corrects the engine's lag and
        the inertia estimate.  Without intervention the clutch pull does it all, on the same
        slope.
        """
        s = self._s
        dt = self._dt
        e = engine_rpm - on_rpm
        rate = (e - self._e_prev) / dt if self._e_prev is not None else 0.0
        if self._e_prev is None:
            self._base_nm = self.t_on
            self._pull_nm = 0.0
            self._reduction_nm = 0.0
        self._e_prev = e
        j = self._inertia * RPM_TO_RAD  # Nm per rpm/s
        demand = demand_nm if demand_nm > 0.0 else 0.0
        red_max = demand * s.intervention_max_fraction if intervention_allowed else 0.0
        pull_cap = demand * (s.inertia_pull_fraction if intervention_allowed else s.max_pull_factor)
        tau = s.lockup_tau_ms / 1000.0
        rate_max = (red_max + pull_cap) / j + on_accel_rpm_s
        if rate_max < s.lockup_rate_rpm_s:
            rate_max = s.lockup_rate_rpm_s
        wanted_now = (e if e > 0.0 else 0.0) / tau + s.lockup_rate_rpm_s
        if wanted_now > rate_max:
            wanted_now = rate_max
        decel_nm = self._approach_decel(e, rate, on_accel_rpm_s, rate_max)
        # near the lock the engine must follow the accelerating shaft: the clutch then carries
        # a little less than the engine (a negative pull), as it will once locked
        reduction = decel_nm if decel_nm < red_max else red_max
        if reduction < 0.0:
            reduction = 0.0
        pull_want = decel_nm - reduction
        if pull_want > pull_cap:
            pull_want = pull_cap
        step = s.inertia_pull_rate_nm_s * dt
        self._pull_nm = _towards(self._pull_nm, pull_want, step)
        # the driver's torque as the engine delivers it (its own estimate may differ): what
        # the clutch carries once locked
        delivered = engine_nm + self._reduction_nm
        self._reduction_nm = reduction
        self._base_nm = _towards(self._base_nm, demand if demand < delivered else delivered, step)
        if decel_nm < 0.0:
            decel_nm = 0.0
        self.t_off = 0.0
        self.t_on = self._base_nm + self._pull_nm
        if intervention_allowed:
            # the engine answers slower than the clutch (its torque lag): its share of the
            # deceleration is planned two actuator lags ahead, so it is back at the clutch's
            # torque when the slip is gone
            e_far = e + 2.0 * rate * self._lead_s
            wanted_far = (e_far if e_far > 0.0 else 0.0) / tau + s.lockup_rate_rpm_s
            if wanted_far > rate_max:
                wanted_far = rate_max
            decel_far = j * (wanted_far - on_accel_rpm_s) + 0.5 * j * (rate + wanted_now)
            if decel_far > decel_nm:
                decel_far = decel_nm
            engine_plan = self.t_on - (decel_far if decel_far > 0.0 else 0.0)
            # ramped in over two actuator lags: the off-going clutch may still hold a little,
            # and an engine torque falling through it would reach the wheels
            ramp = t / (3.0 * self._lead_s)
            if ramp < 1.0:
                start = self._req0 if self._req0 > 0.0 else self.t_on
                engine_plan = start + (engine_plan - start) * ramp
            floor = demand - red_max
            if engine_plan < floor:
                engine_plan = floor
            self._boost_nm = 0.0
            self.intervention = 2 if engine_plan > demand else 1
            self.request_nm = engine_plan if engine_plan > 0.0 else 0.0

    def _approach_decel(
        self, e: float, rate: float, on_accel_rpm_s: float, rate_max: float
    ) -> float:
        """The torque the on-coming clutch must carry beyond the engine's (N·m) so the slip
        ``e`` (rpm; ``rate`` its measured change, rpm/s) falls at ``e / lockup_tau +
        lockup_rate`` one actuator lag ahead (at most ``rate_max``), trimmed by half the
        slip-rate error now: the inertia torque fades out before the lock."""
        s = self._s
        j = self._inertia * RPM_TO_RAD
        tau = s.lockup_tau_ms / 1000.0
        e_lead = e + rate * self._lead_s
        wanted_lead = (e_lead if e_lead > 0.0 else 0.0) / tau + s.lockup_rate_rpm_s
        wanted_now = (e if e > 0.0 else 0.0) / tau + s.lockup_rate_rpm_s
        if wanted_lead > rate_max:
            wanted_lead = rate_max
        if wanted_now > rate_max:
            wanted_now = rate_max
        return j * (wanted_lead - on_accel_rpm_s) + 0.5 * j * (rate + wanted_now)


_DOWNSHIFT_RATE = 2000.0
"""rpm/s: the fastest a power-on downshift's overshoot is taken away before the lock."""


def _towards(value: float, goal: float, step: float) -> float:
    """``value`` moved toward ``goal`` by at most ``step``."""
    if value < goal - step:
        return value + step
    if value > goal + step:
        return value - step
    return goal
