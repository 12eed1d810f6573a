"""The four shift rails with their forks and synchronisers (layout in :mod:`plant.interface`).

Per step, each rail whose target differs from its position, or whose cone is pressing, moves
its fork (:func:`plant.synchro.advance_fork`) under three rules a reader can check here:

* the blocker holds the fork at the sync point while the shaft is more than
  ``sync_speed_threshold_rpm`` away from the target gear's speed (or the rail's sync fault is on);
* the dogs of an engaged gear that carries more than ``dog_release_torque_nm`` cannot be pulled;
* interlock: a rail may leave the neutral band only while the other rail on its shaft is in it.

While a fork presses the cone (:func:`plant.synchro.cone_pressing`) the shaft feels the cone's
torque toward the gear's speed (:meth:`plant.branch.GearboxBranch.explicit_torque`); a gear is
engaged (transmits torque) beyond ``engaged_mm``.
"""

from __future__ import annotations

from collections.abc import Sequence

from plant.interface import RAIL_GEARS, PlantInputs
from plant.params import SynchroParams
from plant.synchro import advance_fork, cone_pressing

__all__ = ["ShiftRails"]

_RPM_TO_RAD_S = 3.141592653589793 / 30.0
_NO_LIMIT = 1e30


class ShiftRails:
    """Fork positions and cone states of the four rails; rails 1-2 on shaft 1, 3-4 on shaft 2."""

    __slots__ = (
        "_band_mm",
        "_end_mm",
        "_fork_step",
        "_ratios",
        "_release_nm",
        "_sync_mm",
        "_sync_thr",
        "any_pressing",
        "cone_ratio",
        "engaged_mm",
        "gears",
        "pos",
        "pressing",
    )

    def __init__(self, sy: SynchroParams, ratios: dict[int, float], dt_s: float) -> None:
        self._fork_step = sy.fork_speed_mm_per_s * dt_s
        self._band_mm = sy.neutral_band_mm
        self._sync_mm = sy.sync_point_mm
        self.engaged_mm = sy.engaged_mm
        self._end_mm = sy.end_stop_mm
        self._sync_thr = sy.sync_speed_threshold_rpm * _RPM_TO_RAD_S
        self._release_nm = sy.dog_release_torque_nm
        self._ratios = ratios
        self.pos = [0.0, 0.0, 0.0, 0.0]
        """Fork positions (mm), rails 1-4."""
        self.pressing = [False, False, False, False]
        """Rails whose fork presses a synchroniser cone."""
        self.any_pressing = False
        self.cone_ratio = [0.0, 0.0]
        """Per shaft: ratio of the gear whose cone is pressed (0: none)."""
        self.gears = [0, 0]
        """Per shaft: the gear its forks hold engaged after the last step (0: neutral)."""

    def busy(self, inputs: PlantInputs) -> bool:
        """True when a fork has somewhere to go or a cone is pressed (else the step is a no-op)."""
        pos = self.pos
        # a condition rather than a returned expression: the interpreter specialises the float
        # comparisons of a condition (this runs every step)
        if (  # noqa: SIM103
            self.any_pressing
            or inputs.rail1_target_mm != pos[0]
            or inputs.rail2_target_mm != pos[1]
            or inputs.rail3_target_mm != pos[2]
            or inputs.rail4_target_mm != pos[3]
        ):
            return True
        return False

    def step(
        self,
        inputs: PlantInputs,
        shaft_speeds: Sequence[float],
        mesh_torques: Sequence[float],
        ww: float,
        failing: frozenset[int],
    ) -> None:
        """Move the forks one step (speeds in rad/s, mesh torques of the last step); then
        :attr:`cone_ratio`, :attr:`pressing` and :attr:`gears` say where they are."""
        targets = (
            inputs.rail1_target_mm,
            inputs.rail2_target_mm,
            inputs.rail3_target_mm,
            inputs.rail4_target_mm,
        )
        pos = self.pos
        pressing = self.pressing
        ratios = self._ratios
        engaged = self.engaged_mm
        band = self._band_mm
        cones = [0.0, 0.0]
        for rail in range(4):
            target = targets[rail]
            here = pos[rail]
            if target == here and not pressing[rail]:
                continue
            shaft = rail >> 1
            neg_gear, pos_gear = RAIL_GEARS[rail]
            gear_t = pos_gear if target > 0.0 else neg_gear if target < 0.0 else 0
            # the blocker: holds at the sync point while the shaft is off the gear's speed
            blocked = False
            if gear_t != 0:
                if (rail + 1) in failing:
                    blocked = True
                else:
                    dw = shaft_speeds[shaft] - ratios[gear_t] * ww
                    if (dw if dw >= 0.0 else -dw) > self._sync_thr:
                        blocked = True
            # the interlock: out of the neutral band only while the shaft's other rail is in it
            other = pos[rail ^ 1]
            limit = band if (other > band or other < -band) else _NO_LIMIT
            # the dogs: those of a gear engaged here that carry too much cannot be pulled out
            held = False
            if here >= engaged or here <= -engaged:
                mesh = mesh_torques[shaft]
                gear_here = pos_gear if here > 0.0 else neg_gear
                if gear_here != 0 and (mesh if mesh >= 0.0 else -mesh) > self._release_nm:
                    held = True
            new = advance_fork(
                here,
                target,
                self._fork_step,
                sync_mm=self._sync_mm,
                engaged_mm=engaged,
                end_mm=self._end_mm,
                limit_mm=limit,
                blocked=blocked,
                held_in=held,
            )
            pos[rail] = new
            if gear_t != 0 and cone_pressing(new, target, self._sync_mm, engaged):
                pressing[rail] = True
                cones[shaft] = ratios[gear_t]
            else:
                pressing[rail] = False
        self.cone_ratio = cones
        self.any_pressing = cones[0] != 0.0 or cones[1] != 0.0
        gears = [0, 0]
        for rail in (3, 2, 1, 0):  # of a shaft's two rails, the first one engaged counts
            x = pos[rail]
            if x >= engaged:
                gears[rail >> 1] = RAIL_GEARS[rail][1]
            elif x <= -engaged:
                gears[rail >> 1] = RAIL_GEARS[rail][0]
        self.gears = gears
