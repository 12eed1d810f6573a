"""One branch of the gearbox: a wet clutch, the input shaft behind it, the gear engaged on it.

The paper (section 2.2, Figures 5 and 7) splits the DCT into two identical branches, odd gears
behind clutch 1 and even gears behind clutch 2; so does the plant: both clutches run through
this one class, with their own numbers.

Clutch (paper 2.2.1, here with slip and capacity): torque capacity ``k·(p - p_kiss)``, scaled by
an actuator fault; while the clutch slips it carries its capacity in the direction of the slip
``we - w_shaft`` plus a viscous drag ``c_d·slip`` (open-clutch drag, which spins a free shaft);
while it is locked it carries whatever the driveline solve says it must.

Input shaft: inertia ``j``; free (no gear), it feels bearing drag ``-c_s·w``; with a gear
engaged it turns at ``n·w_wheel`` (``n = i_gear·i_final``) and the mesh passes torque with
efficiency ``η`` (``1/η`` when power flows back from the wheels).

Synchroniser cone (while a fork presses it): a friction torque that pulls the shaft toward the
target gear's speed, at most ``cone_max``, never overshooting within one step; its reaction
acts on the wheel node through that gear.  With the vehicle file's force profile
(``cone_rise_nm_per_s`` / ``cone_release_nm_per_s``) the cone's capacity builds from zero at the
rise rate once the sleeve touches the cone and falls at the release rate ahead of the
synchronisation, when the slip left is what the falling torque still removes
(``j·|Δω| = c²/(2·R_release)``), so that it reaches zero with the slip: the blocker then
releases, the sleeve indexes and the dogs go in with no step in the torque at any phase change.
Without it (the rates null) the cone grips at full capacity at once and lets go at the
synchronisation, a step each time.
"""

from __future__ import annotations

import math

from plant.hydraulics import PressureActuator

__all__ = ["GearboxBranch"]


class GearboxBranch:
    """State and explicit torques of one clutch + input shaft + engaged gear."""

    __slots__ = (
        "a",
        "actuator",
        "cap",
        "cone_c",
        "cone_half",
        "cone_max",
        "cone_rise",
        "cone_turn",
        "d",
        "drag",
        "dt_s",
        "e",
        "eta",
        "gear",
        "index",
        "j",
        "locked",
        "m",
        "n",
        "nc",
        "q",
        "shaft_drag",
        "slip_j",
        "t",
        "tau",
        "tc",
        "ts",
        "w",
        "w0",
    )

    def __init__(
        self,
        index: int,
        actuator: PressureActuator,
        inertia_kgm2: float,
        clutch_drag_nm_per_rad_s: float,
        shaft_drag_nm_per_rad_s: float,
        cone_torque_nm: float,
        dt_s: float,
        cone_rise_nm_per_s: float = 0.0,
        cone_release_nm_per_s: float = 0.0,
    ) -> None:
        self.index = index
        """1 (odd gears) or 2 (even gears): the clutch's number in names and faults."""
        self.actuator = actuator
        self.j = inertia_kgm2
        self.drag = clutch_drag_nm_per_rad_s
        self.shaft_drag = shaft_drag_nm_per_rad_s
        self.cone_max = cone_torque_nm
        """Most torque the synchroniser cone can pull with (N·m)."""
        self.cone_rise = cone_rise_nm_per_s * dt_s
        """Cone capacity gained per step while building (0: no force profile, full at once)."""
        self.cone_half = 0.5 * cone_release_nm_per_s * dt_s
        self.cone_turn = (
            8.0 / (cone_release_nm_per_s * dt_s * dt_s) if cone_release_nm_per_s > 0.0 else 0.0
        )
        """The release's ramp: ``Δ/2`` and ``8/(R·dt²)`` (see :meth:`explicit_torque`)."""
        self.cone_c = 0.0
        """The cone's capacity now (N·m), with the force profile."""
        self.dt_s = dt_s
        self.cap = 0.0
        """Clutch torque capacity this step (N·m), from the actuator (:mod:`plant.hydraulics`)."""
        self.locked = False
        self.d = 1.0
        """Direction of slip to use while the slip is exactly zero (the way it last broke away)."""
        self.w = 0.0
        """Input-shaft speed (rad/s)."""
        self.w0 = 0.0
        """Input-shaft speed at the start of the step being integrated."""
        self.gear = 0
        self.n = 0.0
        """Overall ratio of the engaged gear (0: no gear, the shaft is free)."""
        self.eta = 1.0
        """Mesh efficiency of the engaged gear."""
        self.e = 1.0
        """Efficiency factor in use: ``eta`` driving the wheels, ``1/eta`` driven by them."""
        self.t = 0.0
        """Clutch torque, engine -> shaft (N·m)."""
        self.m = 0.0
        """Torque the mesh takes from the shaft into the gear (N·m)."""
        self.a = 0.0
        """Shaft acceleration (rad/s²)."""
        self.tau = 0.0
        """Explicit torque on the shaft: bearing drag (free shaft) plus synchroniser cone."""
        self.ts = 0.0
        """Net torque on a free shaft whose clutch slips."""
        self.nc = 0.0
        """Ratio of the gear whose cone is pressed (0: no cone)."""
        self.tc = 0.0
        """Synchroniser cone torque on the shaft (N·m)."""
        self.q = 0.0
        """Heat the clutch took this step: slip work plus the snap of locking (J)."""
        self.slip_j = 0.0
        """Heat the clutch took since the start (J)."""

    def slip(self, we: float, ww: float) -> float:
        """Clutch slip speed: engine minus the shaft (geared to the wheels or free)."""
        n = self.n
        return we - (n * ww if n != 0.0 else self.w)

    def kinetic_torque(self, slip: float) -> float:
        """Torque of the slipping clutch: capacity in the slip's direction plus viscous drag."""
        cap = self.cap
        return (cap if slip > 0.0 else -cap if slip < 0.0 else self.d * cap) + self.drag * slip

    def explicit_torque(self, ww: float) -> float:
        """Set ``tau`` (bearing drag of a free shaft + cone torque); return the cone's reaction
        on the wheel node."""
        w = self.w
        tau = -self.shaft_drag * w if self.n == 0.0 else 0.0
        nc = self.nc
        if nc == 0.0:
            self.tc = 0.0
            self.tau = tau
            return 0.0
        dw = w - nc * ww
        slip = dw if dw >= 0.0 else -dw
        tc = slip * self.j / self.dt_s  # stop the slip within the step,
        rise = self.cone_rise
        if rise == 0.0:
            limit = self.cone_max
        else:  # the force profile: build at the rise rate, release ahead of the synchronisation
            c = self.cone_c + rise
            if c > self.cone_max:
                c = self.cone_max
            # what brings the slip to zero on a ramp down at the release rate R: the torque m·Δ
            # whose steps m·Δ, (m-1)·Δ, ..., Δ (Δ = R·dt) take out j·|Δω| = Δ·dt·m·(m+1)/2, so
            # that it falls by Δ a step, reaching zero with the slip (≈ sqrt(2·R·j·|Δω|))
            ramp = self.cone_half * (math.sqrt(1.0 + self.j * slip * self.cone_turn) - 1.0)
            if c > ramp:
                c = ramp
            self.cone_c = c
            limit = c
        if tc > limit:
            tc = limit  # ... or pull with all the cone has
        if dw > 0.0:
            tc = -tc
        self.tc = tc
        self.tau = tau + tc
        return -nc * tc
