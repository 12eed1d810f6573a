"""Vehicle parameters: frozen dataclasses, one per subsystem, filled from a vehicle YAML file.

Each field's metadata says how the loader checks it (``check``: ``positive``, ``nonneg``,
``fraction``, ``any``; ``kind``: ``float``, ``floats``, ``table``, ``str``), so the rules live next
to the field they guard.  Units are in the names.  :mod:`plant.loader` builds these from YAML and
:class:`plant.model.Plant` turns them into plain floats once, at construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "BodyParams",
    "BrakeParams",
    "ClutchParams",
    "EngineParams",
    "GearboxParams",
    "SensorParams",
    "SynchroParams",
    "ThermalParams",
    "TorqueMapParams",
    "VehicleParams",
]


def _num(check: str = "positive", **extra: Any) -> Any:
    """A float field; ``check`` names the rule the loader applies."""
    return field(metadata={"kind": "float", "check": check, **extra})


def _floats(check: str = "positive", length: int | None = None, optional: bool = False) -> Any:
    meta = {"kind": "floats", "check": check, "length": length, "optional": optional}
    if optional:
        return field(default=None, metadata=meta)
    return field(metadata=meta)


@dataclass(frozen=True, kw_only=True)
class BodyParams:
    """The car body and tyres (paper Table 1 and the paper's vehicle model, section 2.3)."""

    mass_kg: float = _num()
    wheel_radius_m: float = _num()
    drag_coefficient: float = _num()
    frontal_area_m2: float = _num()
    air_density_kg_m3: float = _num()
    rolling_f0: float = _num("nonneg")
    rolling_f1_h_per_km: float = _num("any")
    rolling_f2_h2_per_km2: float = _num("any")
    drive_axle_load_coef: float = _num("fraction")
    adhesion: float = _num()
    rotating_mass_factor: float = _num(minimum=1.0)
    gravity_mps2: float = _num()
    driven_wheel_inertia_kgm2: float = _num()
    """Output shaft, differential and half-shafts: the part of the driveline downstream of the
    gearbox that is not inside the rotating-mass factor (which holds the wheels)."""
    driven_axle: str = field(metadata={"kind": "str", "choices": ("front", "rear")})
    halfshaft_stiffness_nm_per_rad: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """Torsional stiffness between the final drive and the wheels (both half-shafts and the
    tyres' carcass, at the wheel); None (the default) keeps the driveline rigid.  With a value
    the wheel node and the car body are two bodies on a spring and damper: the shuffle mode."""
    rolling_model: str = field(
        default="paper", metadata={"kind": "str", "choices": ("paper", "iso28580")}
    )
    """How rolling resistance is computed: ``paper``, the paper's ``f(V) = f0 + f1·V + f2·V²``
    (T1); ``iso28580``, a tyre's rolling-resistance coefficient as ISO 28580 measures it (on a
    drum at 80 km/h, reported at 25 °C: the EU tyre label's value), constant with speed, taken
    from the drum to a flat road and to the ambient temperature (docs/plant-options.md)."""
    rolling_iso_cr_n_per_kn: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """ISO 28580 rolling-resistance coefficient at 25 °C (N per kN of load), for ``iso28580``."""
    rolling_iso_drum_radius_m: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """The test drum's radius (ISO 28580: a 2.0 m drum, radius 1.0 m), for ``iso28580``."""
    ambient_temp_c: float | None = field(
        default=None, metadata={"kind": "float", "check": "any", "optional": True, "minimum": -60.0}
    )
    """Ambient temperature; None keeps ``air_density_kg_m3`` as given.  With a value the air's
    density is ``air_density_kg_m3`` (taken as at 15 °C, ISA) times 288.15 / (273.15 + T) at the
    same pressure, and an ISO 28580 coefficient is corrected from 25 °C to it."""
    cog_height_m: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """Height of the centre of gravity: with ``wheelbase_m``, the load moves off the front
    axle while the car accelerates (``m·a·h/L``), which takes grip from a front-driven car
    (and gives it to a rear-driven one); None: the drive axle's load stays static."""
    wheelbase_m: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    halfshaft_damping_nm_s_per_rad: float | None = field(
        default=None, metadata={"kind": "float", "check": "nonneg", "optional": True}
    )
    """Viscous damping in parallel with the half-shaft spring (needs the stiffness)."""


@dataclass(frozen=True, kw_only=True)
class TorqueMapParams:
    """Full engine map: crank torque by speed (rows) and load 0..1 (columns), paper Table 2."""

    speed_rpm: tuple[float, ...] = _floats()
    load: tuple[float, ...] = _floats("fraction")
    torque_nm: tuple[tuple[float, ...], ...] = field(metadata={"kind": "table", "check": "nonneg"})


@dataclass(frozen=True, kw_only=True)
class EngineParams:
    """Engine: map, inertia, idle governor, limits, drag and torque response."""

    inertia_kgm2: float = _num()
    idle_rpm: float = _num()
    """Idle governor set point."""
    idle_floor_rpm: float = _num()
    """Below this the governor asks for all the torque the engine has (defends idle)."""
    max_rpm: float = _num()
    """Fuel cut speed."""
    fuel_cut_hysteresis_rpm: float = _num("nonneg")
    stall_rpm: float = _num()
    drag_nm: float = _num("nonneg")
    """Drag (motoring) torque at zero load, magnitude at 0 rpm extrapolated: T = -(drag_nm +
    drag_nm_per_krpm * n / 1000)."""
    drag_nm_per_krpm: float = _num("nonneg")
    torque_lag_s: float = _num("nonneg")
    governor_kp_nm_per_rpm: float = _num("nonneg")
    governor_ki_nm_per_rpm_s: float = _num("nonneg")
    coolant_temp_c: float = _num("any")
    torque_map: TorqueMapParams = field(metadata={"kind": "section"})


@dataclass(frozen=True, kw_only=True)
class ClutchParams:
    """Both wet clutches and their pressure actuators (same hardware on both)."""

    torque_gain_nm_per_bar: float = _num()
    kiss_pressure_bar: float = _num("nonneg")
    dead_time_s: float = _num("nonneg")
    lag_s: float = _num("nonneg")
    line_pressure_bar: float = _num()
    pump_full_speed_rpm: float = _num()
    """Engine speed at and above which the engine-driven pump delivers full line pressure."""
    drag_nm_per_rad_s: float = _num("nonneg")
    """Viscous drag of an open (or slipping) wet clutch, per rad/s of slip."""
    heat_capacity_j_per_k: float = _num()
    cooling_w_per_k: float = _num("nonneg")


@dataclass(frozen=True, kw_only=True)
class GearboxParams:
    """Gear ratios, final drives by output shaft, efficiency and the input shafts."""

    gear_ratios: tuple[float, ...] = _floats(length=6)
    reverse_ratio: float = _num()
    final_drives: tuple[float, ...] = _floats(length=6)
    """Final drive of each forward gear's output shaft (DQ250: 4.059 for 1-4, 3.136 for 5-6)."""
    reverse_final_drive: float = _num()
    efficiency: float = _num("fraction")
    gear_efficiencies: tuple[float, ...] | None = _floats("fraction", length=6, optional=True)
    """Optional per-gear efficiency (1-6); None uses ``efficiency`` for every gear."""
    reverse_efficiency: float | None = field(
        default=None, metadata={"kind": "float", "check": "fraction", "optional": True}
    )
    shaft1_inertia_kgm2: float = _num()
    shaft2_inertia_kgm2: float = _num()
    shaft_drag_nm_per_rad_s: float = _num("nonneg")
    """Bearing and churning drag of an input shaft with no gear engaged (an engaged gear's losses
    are inside the efficiency)."""


@dataclass(frozen=True, kw_only=True)
class SynchroParams:
    """Shift rails, forks and synchronisers (all four rails alike)."""

    fork_speed_mm_per_s: float = _num()
    neutral_band_mm: float = _num()
    sync_point_mm: float = _num()
    engaged_mm: float = _num()
    end_stop_mm: float = _num()
    sync_speed_threshold_rpm: float = _num()
    cone_torque_nm: float = _num()
    dog_release_torque_nm: float = _num()
    """Above this torque through the gear the dogs cannot be pulled out (back-taper)."""
    cone_rise_nm_per_s: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """Force profile: the rate at which the cone's torque builds once the sleeve touches it
    (the actuator's force rising against the blocker); None: full torque at once."""
    cone_release_nm_per_s: float | None = field(
        default=None, metadata={"kind": "float", "check": "positive", "optional": True}
    )
    """Force profile: the rate at which the cone's torque falls ahead of the synchronisation
    (needs ``cone_rise_nm_per_s``)."""


@dataclass(frozen=True, kw_only=True)
class BrakeParams:
    force_per_bar_n: float = _num()
    pedal_switch_bar: float = _num("nonneg")


@dataclass(frozen=True, kw_only=True)
class ThermalParams:
    initial_oil_temp_c: float = _num("any")
    oil_heat_capacity_j_per_k: float = _num()
    oil_cooler_w_per_k: float = _num("nonneg")
    oil_cooler_reference_c: float = _num("any")


@dataclass(frozen=True, kw_only=True)
class SensorParams:
    """Sensor resolutions (the default DBC's signal factors) and thresholds."""

    speed_rpm: float = _num()
    wheel_speed_kmh: float = _num()
    vehicle_speed_kmh: float = _num()
    torque_nm: float = _num()
    pedal_pct: float = _num()
    pressure_bar: float = _num()
    brake_pressure_bar: float = _num()
    position_mm: float = _num()
    temperature_c: float = _num()
    coolant_temp_c: float = _num()
    accel_mps2: float = _num()
    standstill_kmh: float = _num()
    """Below this speed the ESP reports standstill (driving direction 0)."""


@dataclass(frozen=True, kw_only=True)
class VehicleParams:
    """Everything the plant needs to know about one car, loaded from one YAML file."""

    name: str
    source: str
    """Where the parameters came from (the file path), for error messages and reports."""
    body: BodyParams
    engine: EngineParams
    clutches: ClutchParams
    gearbox: GearboxParams
    synchronisers: SynchroParams
    brakes: BrakeParams
    thermal: ThermalParams
    sensors: SensorParams

    def overall_ratio(self, gear: int) -> float:
        """Input-shaft speed / wheel speed in ``gear`` (1-6, -1 reverse; negative for reverse)."""
        gb = self.gearbox
        if gear == -1:
            return -gb.reverse_ratio * gb.reverse_final_drive
        if 1 <= gear <= 6:
            return gb.gear_ratios[gear - 1] * gb.final_drives[gear - 1]
        raise ValueError(f"no such gear: {gear}")

    def gear_efficiency(self, gear: int) -> float:
        gb = self.gearbox
        if gear == -1:
            return gb.efficiency if gb.reverse_efficiency is None else gb.reverse_efficiency
        if gb.gear_efficiencies is not None:
            return gb.gear_efficiencies[gear - 1]
        return gb.efficiency
