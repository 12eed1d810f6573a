"""The road and the air: grade, adhesion, brakes and driving resistances, as torques at the wheel.

Paper section 2.3 (Figure 9), with ``V`` in km/h and ``G = m·g``:

* rolling resistance ``R_r = f(V)·G·cos(θ)`` with ``f(V) = f0 + f1·V + f2·V²``;
* air resistance ``R_a = ½·ρ·Cx·A·v²`` (the paper's ``k·A·V²/13`` with ``k = ρ·Cx/2``);
* grade ``R_p = G·sin(θ)``;
* the adhesion limit ``F_max = μ·G·cos(θ)·coef`` (coef: the driven axle's share of the load).

Options beyond the paper (docs/plant-options.md; the paper names the rolling-resistance method,
adhesion and temperature among its sources of error): ``rolling_model: iso28580`` replaces
``f(V)`` by an ISO 28580 coefficient (constant with speed: ``f0`` only), taken from the drum to a
flat road (``Cr·sqrt(R_drum / (R_drum + r))``) and from 25 °C to the ambient temperature
(``/ (1 + 0.008·(T - 25))``, the standard's correction for passenger-car tyres); an ambient
temperature scales the air's density (ideal gas at constant pressure, from 15 °C); a centre of
gravity height and wheelbase move load off the front axle as the car accelerates
(``m·a·h / L``), so a front-driven car's adhesion limit falls with its acceleration.

The brakes add ``gain·p_brake`` (N), capped at what the tyres can hold (ABS).  Rolling resistance
and brakes act on the ground contact, which the driveline treats as a friction element: it holds
the car at standstill up to ``f0·G·cos(θ) + F_brake`` and otherwise opposes the motion with
``R_r + F_brake`` (see :mod:`plant.driveline`).
"""

from __future__ import annotations

import math

from plant.interface import PlantInputs
from plant.params import BodyParams, BrakeParams

__all__ = ["ISO28580_TEMP_COEF_PER_K", "Road", "iso28580_flat_coefficient"]

ISO28580_TEMP_COEF_PER_K = 0.008
"""ISO 28580's temperature correction factor for passenger-car (C1) tyres (1/K)."""
_ISA_T_K = 288.15
"""15 °C: the temperature ``air_density_kg_m3`` is taken at when an ambient one is given."""


def iso28580_flat_coefficient(body: BodyParams) -> float:
    """The rolling-resistance coefficient (dimensionless) on a flat road at the ambient
    temperature, from the ISO 28580 drum value at 25 °C."""
    cr = body.rolling_iso_cr_n_per_kn
    drum = body.rolling_iso_drum_radius_m
    if cr is None or drum is None:
        raise ValueError("iso28580 needs rolling_iso_cr_n_per_kn and rolling_iso_drum_radius_m")
    flat = cr / 1000.0 * math.sqrt(drum / (drum + body.wheel_radius_m))
    if body.ambient_temp_c is not None:
        flat /= 1.0 + ISO28580_TEMP_COEF_PER_K * (body.ambient_temp_c - 25.0)
    return flat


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
        "_transfer",
        "_transfer_sign",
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
        rho = body.air_density_kg_m3
        if body.ambient_temp_c is not None:
            rho *= _ISA_T_K / (273.15 + body.ambient_temp_c)
        self._k_air = 0.5 * rho * body.drag_coefficient * body.frontal_area_m2
        if body.rolling_model == "iso28580":
            self._f0 = iso28580_flat_coefficient(body)
            self._f1 = self._f2 = 0.0
        else:
            self._f0 = body.rolling_f0
            self._f1 = body.rolling_f1_h_per_km
            self._f2 = body.rolling_f2_h2_per_km2
        self._transfer = 0.0
        """Load moved between the axles per m/s² of acceleration (N), with a CoG height."""
        if body.cog_height_m is not None and body.wheelbase_m is not None:
            self._transfer = body.mass_kg * body.cog_height_m / body.wheelbase_m
        self._transfer_sign = -1.0 if body.driven_axle == "front" else 1.0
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

    def update(self, inputs: PlantInputs, wb: float, accel: float = 0.0) -> None:
        """Forces for a step starting at body speed ``wb`` (rad/s at the wheel), after a step
        whose acceleration was ``accel`` (m/s²: the load transfer, when modelled)."""
        if (
            inputs.grade_pct != self._grade
            or inputs.adhesion != self._adhesion
            or inputs.brake_pressure_bar != self._brake_bar
        ):
            self._set_contact(inputs)
        if self._transfer != 0.0:
            self._load_transfer(inputs, accel)
        r = self.r
        v = wb * r
        speed_kmh = (v if v >= 0.0 else -v) * 3.6
        roll_f = (self._f0 + (self._f1 + self._f2 * speed_kmh) * speed_kmh) * self.normal
        self.roll_f = roll_f
        self.kin_k = (roll_f + self.brake_f) * r
        aero_t = self._k_air * v * (v if v >= 0.0 else -v) * r
        self.aero_t = aero_t
        self.tau_b = -self.grav_t - aero_t

    def _load_transfer(self, inputs: PlantInputs, accel: float) -> None:
        """The tyres' capacity with the drive axle's load moved by the last acceleration."""
        mu = self._mu_default if inputs.adhesion is None else inputs.adhesion
        load = self._mu_coef * self.normal + self._transfer_sign * self._transfer * accel
        self.cap_t = mu * (load if load > 0.0 else 0.0) * self.r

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
