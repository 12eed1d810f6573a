"""The road and the air: grade, adhesion, brakes and driving resistances, as torques at the wheel.

Paper section 2.3 (Figure 9), with ``V`` in km/h and ``G = m·g``:

* rolling resistance ``R_r = f(V)·G·cos(θ)`` with ``f(V) = f0 + f1·V + f2·V²``;
* air resistance ``R_a = ½·ρ·Cx·A·v²`` (the paper's ``k·A·V²/13`` with ``k = ρ·Cx/2``);
* grade ``R_p = G·sin(θ)``;
* the adhesion limit ``F_max = μ·G·cos(θ)·coef`` (coef: the driven axle's share of the load).

The brakes add ``gain·p_brake`` (N), capped at what the tyres can hold (ABS).  Rolling resistance
and brakes act on the ground contact, which the driveline treats as a friction element: it holds
the car at standstill up to ``f0·G·cos(θ) + F_brake`` and otherwise opposes the motion with
``R_r + F_brake`` (see :mod:`plant.driveline`).
"""

from __future__ import annotations

import math

from plant.interface import PlantInputs
from plant.params import BodyParams, BrakeParams

__all__ = ["Road"]


class Road:
    """Forces between car and road for this step (recomputed by :meth:`update`)."""

    __slots__ = (
        "_adhesion",
        "_brake_bar",
        "_brake_gain",
        "_f0",
        "_f1",
        "_f2",
        "_grade",
        "_k_air",
        "_mass_g",
        "_mu_coef",
        "_mu_default",
        "aero_t",
        "brake_f",
        "cap_k",
        "cap_t",
        "cos",
        "grav_t",
        "kin_k",
        "normal",
        "r",
        "roll_f",
        "sin",
        "static_roll_n",
        "tau_b",
    )

    def __init__(self, body: BodyParams, brakes: BrakeParams) -> None:
        self.r = body.wheel_radius_m
        self._mass_g = body.mass_kg * body.gravity_mps2
        self._k_air = 0.5 * body.air_density_kg_m3 * body.drag_coefficient * body.frontal_area_m2
        self._f0 = body.rolling_f0
        self._f1 = body.rolling_f1_h_per_km
        self._f2 = body.rolling_f2_h2_per_km2
        self._mu_coef = body.drive_axle_load_coef
        self._mu_default = body.adhesion
        self._brake_gain = brakes.force_per_bar_n
        self._grade = math.nan
        self._adhesion: float | None = math.nan
        self._brake_bar = math.nan
        """Grade, adhesion and brake pressure the contact terms were computed for."""
        self.sin = 0.0
        self.cos = 1.0
        self.normal = self._mass_g
        """Normal force ``G·cos(θ)`` (N)."""
        self.grav_t = 0.0
        """Grade torque at the wheel, ``G·sin(θ)·r`` (N·m, positive uphill)."""
        self.cap_t = 0.0
        """Tyre capacity: the adhesion limit as a torque at the wheel (N·m)."""
        self.brake_f = 0.0
        """Brake force (N), after the ABS cap."""
        self.roll_f = 0.0
        """Rolling resistance at the present speed (N)."""
        self.static_roll_n = 0.0
        """Rolling resistance at standstill, ``f0·G·cos(θ)`` (N)."""
        self.kin_k = 0.0
        """Ground torque while the car moves: rolling resistance plus brakes (N·m)."""
        self.cap_k = 0.0
        """Ground capacity at standstill: static rolling resistance plus brakes (N·m)."""
        self.aero_t = 0.0
        """Air drag torque at the wheel, signed with the speed (N·m)."""
        self.tau_b = 0.0
        """Explicit torque on the car body: minus grade and air drag (N·m at the wheel)."""

    def set_grade(self, grade_pct: float) -> None:
        self._grade = grade_pct
        theta = math.atan(grade_pct * 0.01)
        self.sin = math.sin(theta)
        self.cos = math.cos(theta)
        self.normal = self._mass_g * self.cos
        self.grav_t = self._mass_g * self.sin * self.r

    def update(self, inputs: PlantInputs, wb: float) -> None:
        """Forces for a step starting at body speed ``wb`` (rad/s at the wheel)."""
        if (
            inputs.grade_pct != self._grade
            or inputs.adhesion != self._adhesion
            or inputs.brake_pressure_bar != self._brake_bar
        ):
            self._set_contact(inputs)
        r = self.r
        v = wb * r
        speed_kmh = (v if v >= 0.0 else -v) * 3.6
        roll_f = (self._f0 + (self._f1 + self._f2 * speed_kmh) * speed_kmh) * self.normal
        self.roll_f = roll_f
        self.kin_k = (roll_f + self.brake_f) * r
        aero_t = self._k_air * v * (v if v >= 0.0 else -v) * r
        self.aero_t = aero_t
        self.tau_b = -self.grav_t - aero_t

    def _set_contact(self, inputs: PlantInputs) -> None:
        """What the grade, the adhesion and the brakes set (recomputed when one changes): the
        tyre's capacity, the brake force after the ABS cap, the ground's capacity at rest."""
        if inputs.grade_pct != self._grade:
            self.set_grade(inputs.grade_pct)
        adhesion = self._adhesion = inputs.adhesion
        self._brake_bar = inputs.brake_pressure_bar
        r = self.r
        normal = self.normal
        mu = self._mu_default if adhesion is None else adhesion
        self.cap_t = mu * self._mu_coef * normal * r
        brake_f = self._brake_gain * inputs.brake_pressure_bar
        grip_f = mu * normal
        if brake_f > grip_f:  # ABS: the brakes cannot decelerate beyond the tyres' grip
            brake_f = grip_f
        elif brake_f < 0.0:
            brake_f = 0.0
        self.brake_f = brake_f
        static_n = self._f0 * normal
        self.static_roll_n = static_n
        self.cap_k = (static_n + brake_f) * r
