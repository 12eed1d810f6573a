"""A fault reaction of the reference TCU: keep an unloaded engine off its fuel cut.

When both clutches are open (or commanded closed while the engine runs away from both shafts:
no pressure reaches the clutches, the drive is lost) and the engine is above
``engine.open_limit_rpm``, a torque-limit request proportional to the excess speed (never above
the driver's torque) keeps a driver on the pedal from holding the engine on its limiter, as after
a hydraulics fault that opened the clutches at speed.  A launch or a shift slips a clutch on
purpose and is left alone.
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.clutch_control import ClutchControl
from hil.tcu.values import TcuInputs, TcuOutputs
from hil.tcu.vehicle_state import VehicleState

__all__ = ["OpenEngineGuard"]


class OpenEngineGuard:
    """Writes the torque-limit request of an engine running free (see the module docstring)."""

    def __init__(self, cal: TcuCalibration) -> None:
        self._engine = cal.engine
        self._slip_fault_rpm = cal.diagnostics.slip_fault_rpm

    def apply(
        self,
        out: TcuOutputs,
        inp: TcuInputs,
        state: VehicleState,
        clutches: ClutchControl,
        slipping: bool,
    ) -> None:
        """Request the limit in ``out`` if the engine runs free; ``slipping``: a launch or a
        shift is under way."""
        if not inp.engine_valid or slipping:
            return
        if clutches.closed_on_any:
            # commanded closed, yet the engine runs away from both shafts: the drive is lost
            if not inp.shaft_speeds_valid:
                return
            fastest = max(state.shaft_speed(1, inp), state.shaft_speed(2, inp))
            if state.n_e - fastest < self._slip_fault_rpm:
                return
        e = self._engine
        excess = state.n_e - e.open_limit_rpm
        if excess <= 0.0:
            return
        demand = state.td if state.td > 0.0 else 0.0
        request = demand - e.open_limit_gain_nm_per_rpm * excess
        out.engine_intervention = 1
        out.engine_torque_request_nm = request if request > 0.0 else 0.0
