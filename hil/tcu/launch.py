"""Launch, creep and re-engagement: a slipping clutch controlled on engine speed.

From standstill the launch clutch slips while its torque holds the engine at a target speed that
rises with the pedal (the engine's torque goes to the wheels, its speed stays where it pulls
well).  As the input shaft catches up, a lock-up ramp brings the slip smoothly to zero over
``lockup_ms`` (smoothstep, so the engine's acceleration joins the shaft's with no step), and the
clutch is then handed to the locked-drive logic.  With the pedal released the clutch transmits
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
        self.n_ref = 0.0
        self.lockup = False
        self.ready_to_lock = False
        self.creeping = False
        self.creep_torque_nm = lc.creep_torque_nm
        """The creep torque in use: the calibration's, or what a tester wrote (DID 0x0110)."""
        self._lockup_t = 0.0
        self._slip0 = 0.0

    def start(self, engine_rpm: float) -> None:
        self.n_ref = engine_rpm
        self.lockup = False
        self.ready_to_lock = False
        self._lockup_t = 0.0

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
            self.lockup = True
            self._lockup_t = 0.0
            self._slip0 = slip
        if self.lockup and not may_lock:
            self.lockup = False
        self.creeping = not launching and not self.lockup
        if self.creeping:
            self.ready_to_lock = False
            self.n_ref = engine_rpm
            return lc.creep_brake_torque_nm if brake else self.creep_torque_nm
        if self.lockup:
            self._lockup_t += dt_s
            x = self._lockup_t / self._lockup_s
            slip_ref = self._slip0 * (1.0 - smoothstep(x))
            slip_rate = -self._slip0 * smoothstep_slope(x) / self._lockup_s
            self.n_ref = shaft_rpm + slip_ref
            ref_accel = shaft_accel_rpm_s + slip_rate
            self.ready_to_lock = x >= 1.0 and abs(slip) < lc.lock_slip_rpm
            if abs(slip) < lc.lock_slip_rpm and x >= 0.5:
                self.ready_to_lock = True
        else:
            step = lc.target_rate_rpm_per_s * dt_s
            ref = self.n_ref
            if ref < target - step:
                ref += step
                ref_accel = lc.target_rate_rpm_per_s
            elif ref > target + step:
                ref -= step
                ref_accel = -lc.target_rate_rpm_per_s
            else:
                ref = target
                ref_accel = 0.0
            self.n_ref = ref
            self.ready_to_lock = may_lock and abs(slip) < lc.lock_slip_rpm
        correction = lc.speed_gain_nm_per_rpm * (engine_rpm - self.n_ref)
        inertia_torque = self._inertia * ref_accel * RPM_TO_RAD
        if slip >= 0.0:
            torque = engine_torque_nm - inertia_torque + correction
        else:
            torque = inertia_torque - engine_torque_nm - correction
        if torque < 0.0:
            return 0.0
        return torque if torque < lc.max_clutch_torque_nm else lc.max_clutch_torque_nm
