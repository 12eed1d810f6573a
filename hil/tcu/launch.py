"""Launch, creep and re-engagement: a slipping clutch controlled on engine speed.

From standstill the launch clutch slips while its torque holds the engine at a target speed that
rises with the pedal (the engine's torque goes to the wheels, its speed stays where it pulls
well).  As the input shaft catches up (``lockup_slip_rpm`` from the target), the lock-up shapes
the slip as the shift lock-ups do: it closes at ``slip / lockup_tau + lockup_rate``, planned one
actuator lag ahead (reached from the closing rate at the start along a slope of
``lockup_jerk_rpm_s2``), so the slip rate fades with the slip and the clutch locks with only
``lockup_rate`` left: the engine's inertia torque, which the slipping clutch carries and the
locked one does not, is nearly gone at the lock (no clunk).  The clutch is handed to the
locked-drive logic once the slip is gone (or below ``lock_slip_rpm`` ``lockup_ms`` into the
lock-up).  With the pedal released the clutch transmits
the creep torque (less with the brake pressed).  Rolling with no gear carrying the drive, the same
ramp closes the clutch onto a moving shaft from either side (shaft faster or slower).

Clutch torque follows from the engine's dynamics I dw/dt = T_engine - T_clutch (with the sign of
the slip): feed-forward from the measured engine torque and the reference acceleration, plus a
proportional correction on the engine-speed error.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.schedule import interp

__all__ = ["EngageController", "smoothstep"]

RPM_TO_RAD = 0.10471975511965977  # 2 pi / 60
_LOCKED_RPM = 1.0
"""Slip below this (four steps of the speed signals' 0.25 rpm): the clutch has locked."""


def smoothstep(x: float) -> float:
    """0 -> 1 with zero slope at both ends."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def smoothstep_slope(x: float) -> float:
    if x <= 0.0 or x >= 1.0:
        return 0.0
    return 6.0 * x * (1.0 - x)


class EngageController:
    """Clutch torque for a slipping launch clutch, cycle by cycle."""

    def __init__(self, cal: TcuCalibration) -> None:
        lc = cal.launch
        self._cal = lc
        self._inertia = cal.engine.inertia_kgm2
        self._idle = cal.engine.idle_rpm
        self._lockup_s = lc.lockup_ms / 1000.0
        self._tau_s = lc.lockup_tau_ms / 1000.0
        self._target_tau_s = lc.target_tau_ms / 1000.0
        self._lead_s = cal.shift.actuator_lead_ms / 1000.0
        self.n_ref = 0.0
        self.lockup = False
        self.ready_to_lock = False
        self.creeping = False
        self.creep_torque_nm = lc.creep_torque_nm
        """The creep torque in use: the calibration's, or what a tester wrote (DID 0x0110)."""
        self._lockup_t = 0.0
        self._slip0 = 0.0
        self._rate_ref = 0.0
        """The lock-up's planned closing rate (rpm/s)."""
        self._slip_prev: float | None = None
        """The slip of the last cycle (its change is the closing rate)."""
        self._ref_accel = 0.0
        """The engine acceleration the last cycle asked for (rpm/s)."""

    def start(self, engine_rpm: float) -> None:
        self.n_ref = engine_rpm
        self.lockup = False
        self.ready_to_lock = False
        self._lockup_t = 0.0
        self._ref_accel = 0.0
        self._slip_prev = None

    def target_rpm(self, pedal_pct: float) -> float:
        return interp(pedal_pct, self._cal.pedal_pct, self._cal.target_rpm)

    def step(
        self,
        pedal_pct: float,
        brake: bool,
        engine_rpm: float,
        engine_torque_nm: float,
        shaft_rpm: float,
        shaft_accel_rpm_s: float,
        dt_s: float,
    ) -> float:
        """Return the clutch torque capacity (Nm) for this cycle."""
        lc = self._cal
        slip = engine_rpm - shaft_rpm
        launching = pedal_pct >= lc.active_pedal_pct
        target = self.target_rpm(pedal_pct) if launching else self._idle
        may_lock = shaft_rpm >= lc.min_lock_rpm
        if not self.lockup and may_lock and shaft_rpm + lc.lockup_slip_rpm >= target:
            # the slip closes now at the shaft's acceleration less the engine's; the shaped
            # approach takes over where it asks for no more than that (at least twice the
            # lock-up rate), so the clutch's torque does not jump at the start either
            sign = 1.0 if slip >= 0.0 else -1.0
            closing = sign * (shaft_accel_rpm_s - self._ref_accel)
            rate0 = lc.lockup_rate_rpm_s
            reach = closing - rate0 if closing > 2.0 * rate0 else rate0
            if sign * slip <= reach * self._tau_s or shaft_rpm >= target:
                self.lockup = True
                self._lockup_t = 0.0
                self._slip0 = slip
                self._rate_ref = closing if closing > 0.0 else 0.0
        if self.lockup and not may_lock:
            self.lockup = False
        self.creeping = not launching and not self.lockup
        if self.creeping:
            self.ready_to_lock = False
            self.n_ref = engine_rpm
            self._ref_accel = 0.0
            return lc.creep_brake_torque_nm if brake else self.creep_torque_nm
        if self.lockup:
            # the shifts' shaped approach: the slip e closes at e / tau + lockup_rate, planned
            # one actuator lag ahead, the plan moving at most lockup_jerk a second, with a
            # feedback on the closing rate's error
            sign = 1.0 if self._slip0 >= 0.0 else -1.0
            e = sign * slip
            rate = sign * (slip - self._slip_prev) / dt_s if self._slip_prev is not None else 0.0
            e_lead = e + rate * self._lead_s
            wanted_lead = (e_lead if e_lead > 0.0 else 0.0) / self._tau_s + lc.lockup_rate_rpm_s
            wanted_now = (e if e > 0.0 else 0.0) / self._tau_s + lc.lockup_rate_rpm_s
            goal = wanted_lead + 0.5 * (rate + wanted_now)
            closing = self._rate_ref
            step = lc.lockup_jerk_rpm_s2 * dt_s
            if closing < goal - step:
                closing += step
            elif closing > goal + step:
                closing -= step
            else:
                closing = goal
            self._rate_ref = closing
            self.n_ref = engine_rpm  # (no speed correction: the closing rate is the control)
            ref_accel = shaft_accel_rpm_s - sign * closing
            self._lockup_t += dt_s
            # handed over once the clutch has locked (no slip left to the sensors' resolution):
            # the locked-drive capacity, raised on a slipping clutch, would snap it shut
            gone = abs(slip) < _LOCKED_RPM or slip * self._slip0 < 0.0
            self.ready_to_lock = gone or (
                self._lockup_t >= self._lockup_s and abs(slip) < lc.lock_slip_rpm
            )
        else:
            # toward the target at target_rate, the rate fading over the last target_tau of
            # the way (the engine's inertia torque, which the clutch does not carry while the
            # engine flares, comes back to the clutch gradually, not as a step)
            ref = self.n_ref
            gap = target - ref
            far = gap if gap >= 0.0 else -gap
            rate = far / self._target_tau_s
            if rate > lc.target_rate_rpm_per_s:
                rate = lc.target_rate_rpm_per_s
            move = rate * dt_s
            if move >= far:
                ref = target
                ref_accel = 0.0
            else:
                ref += move if gap > 0.0 else -move
                ref_accel = rate if gap > 0.0 else -rate
            self.n_ref = ref
            self.ready_to_lock = may_lock and abs(slip) < lc.lock_slip_rpm
        self._ref_accel = ref_accel
        self._slip_prev = slip
        correction = lc.speed_gain_nm_per_rpm * (engine_rpm - self.n_ref)
        inertia_torque = self._inertia * ref_accel * RPM_TO_RAD
        if slip >= 0.0:
            torque = engine_torque_nm - inertia_torque + correction
        else:
            torque = inertia_torque - engine_torque_nm - correction
        if launching and not self.lockup and torque < self.creep_torque_nm:
            # the clutch goes on pulling with the creep torque while the engine flares (no
            # hole between creeping and the launch)
            torque = self.creep_torque_nm
        if torque < 0.0:
            return 0.0
        return torque if torque < lc.max_clutch_torque_nm else lc.max_clutch_torque_nm
