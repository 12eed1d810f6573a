"""The plant's whole interface: what goes in each step, what comes out.

The bench (``hil/bench/``) and the signal map bind these field names to CAN signals, so the
names are a contract: a YAML signal map says ``engine_speed_rpm: ENG_1.EngineSpeed``.  Adding a
field is fine; renaming one breaks users' maps.

* :class:`PlantInputs` — driver, road and actuator commands, set by the bench before each step.
* :class:`Sensors` — what the car's sensors read (quantised to their real resolution); the bench
  applies sensor faults on a copy of these and encodes them into frames.
* :class:`Truth` — physical state for traces, plots and metrics; never sent on CAN.
* :class:`ActuatorFaults` — hooks by which scenarios make actuators misbehave.

Units are in the names.  Rails: the gearbox has four shift rails, two per input shaft, each a
double-acting fork with a neutral position (0 mm) and one gear either side (negative / positive
travel): rail 1 = gear 1 (-) / gear 3 (+), rail 2 = gear 5 (-) / reverse (+) on the odd shaft
(clutch 1); rail 3 = gear 2 (-) / gear 4 (+), rail 4 = gear 6 (-) / unused (+) on the even shaft
(clutch 2).  Gear codes: 0 neutral, 1-6, -1 reverse.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

__all__ = [
    "RAIL_GEARS",
    "ActuatorFaults",
    "PlantInputs",
    "Sensors",
    "Truth",
    "field_names",
]

#: For each rail (index 0-3): (gear at negative travel, gear at positive travel); 0 = no gear.
RAIL_GEARS: tuple[tuple[int, int], ...] = ((1, 3), (5, -1), (2, 4), (6, 0))


@dataclass(slots=True)
class PlantInputs:
    """Everything the plant is driven by during one step (mutable; the bench reuses one)."""

    # --- driver and road (from the scenario timeline) ---
    pedal_pct: float = 0.0
    """Accelerator pedal 0-100 %; the engine's load demand (the paper's X) is pedal/100."""
    brake_pressure_bar: float = 0.0
    """Brake master-cylinder pressure; the brake torque at the wheels follows from it."""
    grade_pct: float = 0.0
    """Road grade in percent (positive uphill)."""
    adhesion: float | None = None
    """Tyre-road adhesion coefficient; None uses the vehicle file's value."""
    selector: int = 0
    """Selector lever: 0 P, 1 R, 2 N, 3 D, 4 S (the DBC's SelectorLever value table)."""
    paddle_up: int = 0
    paddle_down: int = 0
    ignition: int = 1
    """Terminal 15 (ignition switch): 1 on, 0 off.  Echoed to the sensors for the bus; the
    plant's engine does not depend on it (the bench switches the TCU's ignition, not the
    engine ECU's)."""

    # --- TCU -> engine (vehicle bus) ---
    engine_torque_request_nm: float = 0.0
    engine_intervention: int = 0
    """0 none, 1 limit (engine torque <= request), 2 raise (engine torque >= request, blip)."""

    # --- TCU -> mechatronic (plant bus) ---
    clutch1_pressure_cmd_bar: float = 0.0
    clutch2_pressure_cmd_bar: float = 0.0
    rail1_target_mm: float = 0.0
    rail2_target_mm: float = 0.0
    rail3_target_mm: float = 0.0
    rail4_target_mm: float = 0.0


@dataclass(slots=True)
class Sensors:
    """Sensor readings after one step, quantised to the sensors' resolution."""

    engine_speed_rpm: float = 0.0
    engine_torque_nm: float = 0.0
    """Actual engine torque at the crank (after intervention)."""
    engine_torque_demand_nm: float = 0.0
    """Torque the driver's pedal asks for (before intervention)."""
    engine_torque_max_nm: float = 0.0
    """Full-load torque available at the current speed."""
    engine_torque_drag_nm: float = 0.0
    """Drag (friction) torque at zero load at the current speed, as a negative number."""
    engine_intervention_active: int = 0
    engine_running: int = 1
    coolant_temp_c: float = 90.0
    pedal_pct: float = 0.0
    selector_lever: int = 0
    paddle_up: int = 0
    paddle_down: int = 0
    ignition: int = 1
    """Terminal 15 as the ignition switch says (the driver's input, echoed)."""

    shaft1_speed_rpm: float = 0.0
    shaft2_speed_rpm: float = 0.0
    output_speed_rpm: float = 0.0
    """Differential (driven-axle) speed, signed: negative when rolling backwards."""

    wheel_speed_fl_kmh: float = 0.0
    wheel_speed_fr_kmh: float = 0.0
    wheel_speed_rl_kmh: float = 0.0
    wheel_speed_rr_kmh: float = 0.0
    vehicle_speed_kmh: float = 0.0
    """Vehicle speed from the ESP, unsigned."""
    driving_direction: int = 0
    """0 standstill, 1 forward, 2 reverse."""
    longitudinal_accel_mps2: float = 0.0
    """Accelerometer reading (includes the grade's g·sin component, as a real sensor does)."""
    brake_pressure_bar: float = 0.0
    brake_pedal_pressed: int = 0

    clutch1_pressure_bar: float = 0.0
    clutch2_pressure_bar: float = 0.0
    line_pressure_bar: float = 0.0
    rail1_position_mm: float = 0.0
    rail2_position_mm: float = 0.0
    rail3_position_mm: float = 0.0
    rail4_position_mm: float = 0.0
    oil_temp_c: float = 80.0
    clutch1_temp_c: float = 80.0
    clutch2_temp_c: float = 80.0


@dataclass(slots=True)
class Truth:
    """Physical state after one step (unquantised); for traces, metrics and plots only."""

    time_s: float = 0.0
    vehicle_speed_mps: float = 0.0
    vehicle_accel_mps2: float = 0.0
    distance_m: float = 0.0
    engine_speed_rpm: float = 0.0
    engine_torque_nm: float = 0.0
    shaft1_speed_rpm: float = 0.0
    shaft2_speed_rpm: float = 0.0
    shaft1_gear: int = 0
    """Gear engaged (dogs in) on the odd shaft: 0, 1, 3, 5 or -1."""
    shaft2_gear: int = 0
    """Gear engaged on the even shaft: 0, 2, 4 or 6."""
    gear: int = 0
    """Gear carrying the drive: the engaged gear on the shaft whose clutch transmits the most
    torque; 0 when neither clutch transmits."""
    clutch1_torque_nm: float = 0.0
    clutch2_torque_nm: float = 0.0
    clutch1_capacity_nm: float = 0.0
    clutch2_capacity_nm: float = 0.0
    clutch1_locked: int = 0
    clutch2_locked: int = 0
    clutch1_slip_rpm: float = 0.0
    clutch2_slip_rpm: float = 0.0
    clutch1_slip_power_w: float = 0.0
    clutch2_slip_power_w: float = 0.0
    clutch1_energy_j: float = 0.0
    clutch2_energy_j: float = 0.0
    clutch1_temp_c: float = 80.0
    clutch2_temp_c: float = 80.0
    wheel_torque_nm: float = 0.0
    """Torque the driveline puts on the wheels (the road sees it): both gear meshes plus the
    synchronisers' reaction (``synchro_torque_nm``); on a compliant driveline the torque the
    half-shafts pass on (which shows the shuffle)."""
    halfshaft_twist_rad: float = 0.0
    """Twist of the half-shafts (final drive ahead of the wheels); 0 on a rigid driveline."""
    synchro_torque_nm: float = 0.0
    """The synchroniser cones' reaction on the wheels while a fork presses one (a preselection
    pulling a free shaft to its gear's speed pushes or drags the car)."""
    tractive_force_n: float = 0.0
    resistance_force_n: float = 0.0
    brake_force_n: float = 0.0
    wheel_slip_limited: int = 0
    """1 while the tractive force is capped by adhesion."""
    rail1_position_mm: float = 0.0
    rail2_position_mm: float = 0.0
    rail3_position_mm: float = 0.0
    rail4_position_mm: float = 0.0
    fuel_cut: int = 0
    engine_energy_j: float = 0.0
    """Work done by the engine's combustion torque (for energy-balance checks)."""


@dataclass(slots=True)
class ActuatorFaults:
    """Actuator misbehaviour a scenario can switch on and off (all off by default)."""

    clutch1_stuck: bool = False
    """Clutch 1 pressure holds its present value whatever is commanded."""
    clutch2_stuck: bool = False
    clutch1_capacity_factor: float = 1.0
    """Scales clutch 1 torque capacity (a weak actuator or worn lining: < 1)."""
    clutch2_capacity_factor: float = 1.0
    line_pressure_factor: float = 1.0
    """Scales the available line pressure (a leak or pump fault: < 1); caps both clutches."""
    sync_fail_rails: frozenset[int] = field(default_factory=frozenset)
    """Rails (1-4) whose synchroniser never completes: the fork blocks at the sync point."""
    clutch1_heat_w: float = 0.0
    """Extra heat flow into clutch 1 (an overheated clutch scenario)."""
    clutch2_heat_w: float = 0.0


def field_names(cls: type) -> tuple[str, ...]:
    """Names of a plant interface dataclass's fields (used to validate signal maps)."""
    return tuple(f.name for f in fields(cls))
