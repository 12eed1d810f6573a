"""What the controller reads and writes each cycle: physical values, no frames, no I/O.

:class:`TcuInputs` holds the decoded receive signals plus one validity flag per *input group*
(the quantities one message carries in the default DBCs: ``engine`` = ENG_1, ``shaft_speeds`` =
MECH_SPEEDS, ...).  The node sets a group invalid while supervision reports any message feeding it
invalid (timeout, counter, CRC) or a value decodes as Init/Error (NaN), so the controller never
sees a stale number as if it were fresh.  :class:`TcuOutputs` holds the commands and status
values the node encodes.  Both are mutable and reused: the node fills one of each per cycle.

Status codes follow the default vehicle DBC's value tables: GearActual/GearTarget 0 N, 1-6, 7 R;
SelectorActual/DisplayMode 0 P, 1 R, 2 N, 3 D, 4 S, 5 M; DisplayGear 8 P; TcuState 0 Init,
1 Normal, 2 Degraded, 3 LimpHome, 4 SafeState.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

__all__ = [
    "INPUT_GROUPS",
    "OPTIONAL_INPUTS",
    "OPTIONAL_OUTPUTS",
    "OUTPUT_FIELDS",
    "TcuInputs",
    "TcuOutputs",
    "TcuState",
]


class TcuState:
    """TcuState codes sent in TCU_STATUS."""

    INIT = 0
    NORMAL = 1
    DEGRADED = 2
    LIMP_HOME = 3
    SAFE_STATE = 4


#: Input group -> the TcuInputs fields it covers; its validity flag is ``<group>_valid``.
INPUT_GROUPS: dict[str, tuple[str, ...]] = {
    "engine": (
        "engine_speed_rpm",
        "engine_torque_nm",
        "pedal_pct",
        "engine_intervention_active",
        "engine_running",
    ),
    "engine_torques": (
        "engine_torque_demand_nm",
        "engine_torque_max_nm",
        "engine_torque_drag_nm",
        "coolant_temp_c",
    ),
    "selector": ("selector_lever", "paddle_up", "paddle_down"),
    "wheels": (
        "wheel_speed_fl_kmh",
        "wheel_speed_fr_kmh",
        "wheel_speed_rl_kmh",
        "wheel_speed_rr_kmh",
    ),
    "brake": (
        "brake_pedal_pressed",
        "driving_direction",
        "brake_pressure_bar",
        "vehicle_speed_kmh",
        "longitudinal_accel_mps2",
    ),
    "shaft_speeds": ("shaft1_speed_rpm", "shaft2_speed_rpm", "output_speed_rpm"),
    "clutch_pressures": ("clutch1_pressure_bar", "clutch2_pressure_bar", "line_pressure_bar"),
    "rails": ("rail1_position_mm", "rail2_position_mm", "rail3_position_mm", "rail4_position_mm"),
    "temps": ("oil_temp_c", "clutch1_temp_c", "clutch2_temp_c"),
    "ignition": ("ignition",),
}


@dataclass(slots=True)
class TcuInputs:
    """Physical values received, with a validity flag per input group (see INPUT_GROUPS)."""

    engine_speed_rpm: float = 0.0
    engine_torque_nm: float = 0.0
    pedal_pct: float = 0.0
    engine_intervention_active: float = 0.0
    engine_running: float = 0.0
    engine_torque_demand_nm: float = 0.0
    engine_torque_max_nm: float = 0.0
    engine_torque_drag_nm: float = 0.0
    coolant_temp_c: float = 0.0
    selector_lever: float = 2.0
    paddle_up: float = 0.0
    paddle_down: float = 0.0
    wheel_speed_fl_kmh: float = 0.0
    wheel_speed_fr_kmh: float = 0.0
    wheel_speed_rl_kmh: float = 0.0
    wheel_speed_rr_kmh: float = 0.0
    brake_pedal_pressed: float = 0.0
    driving_direction: float = 0.0
    brake_pressure_bar: float = 0.0
    vehicle_speed_kmh: float = 0.0
    longitudinal_accel_mps2: float = 0.0
    shaft1_speed_rpm: float = 0.0
    shaft2_speed_rpm: float = 0.0
    output_speed_rpm: float = 0.0
    clutch1_pressure_bar: float = 0.0
    clutch2_pressure_bar: float = 0.0
    line_pressure_bar: float = 0.0
    rail1_position_mm: float = 0.0
    rail2_position_mm: float = 0.0
    rail3_position_mm: float = 0.0
    rail4_position_mm: float = 0.0
    oil_temp_c: float = 0.0
    clutch1_temp_c: float = 0.0
    clutch2_temp_c: float = 0.0
    ignition: float = 0.0
    """Terminal 15: 1 on, 0 off (off until a frame says on)."""

    engine_valid: bool = False
    engine_torques_valid: bool = False
    selector_valid: bool = False
    wheels_valid: bool = False
    brake_valid: bool = False
    shaft_speeds_valid: bool = False
    clutch_pressures_valid: bool = False
    rails_valid: bool = False
    temps_valid: bool = False
    ignition_valid: bool = False


@dataclass(slots=True)
class TcuOutputs:
    """Commands and status values the TCU sends (defaults are the safe values)."""

    engine_intervention: int = 0
    """0 none, 1 limit (engine torque <= request), 2 raise (engine torque >= request)."""
    engine_torque_request_nm: float = 0.0
    clutch1_pressure_cmd_bar: float = 0.0
    clutch2_pressure_cmd_bar: float = 0.0
    rail1_target_mm: float = 0.0
    rail2_target_mm: float = 0.0
    rail3_target_mm: float = 0.0
    rail4_target_mm: float = 0.0
    gear_actual: int = 0
    gear_target: int = 0
    selector_actual: int = 2
    shift_active: int = 0
    limp_home: int = 0
    tcu_state: int = TcuState.INIT
    active_dtc: int = 0
    dtc_count: int = 0
    display_gear: int = 0
    display_mode: int = 2


#: Names of every TcuOutputs field (the TCU map must place each one).
OUTPUT_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(TcuOutputs))


#: Inputs a car may not carry; a TCU map may leave them out.  Without them the reference TCU
#: keeps the field's default: no drag torque, coolant and oil taken as warm (not used for
#: decisions), intervention and running flags 0 (not used), no longitudinal acceleration or brake
#: pressure (not used: the brake switch decides), driving direction "standstill" (the output
#: speed's sign is trusted instead), no paddles (no manual tip shifts), no ignition (terminal
#: 15: the operation cycle starts at power-up and lasts until the TCU stops).
OPTIONAL_INPUTS: frozenset[str] = frozenset(
    {
        "ignition",
        "engine_torque_drag_nm",
        "coolant_temp_c",
        "engine_intervention_active",
        "engine_running",
        "longitudinal_accel_mps2",
        "brake_pressure_bar",
        "driving_direction",
        "paddle_up",
        "paddle_down",
    }
)
#: Outputs a car's matrix may have no signal for; the reference TCU then simply does not send
#: them (display gear and mode, DTC count, shift-active flag, selector echo, and its own state
#: and DTC codes, which a production status message rarely carries: its TCU description then
#: leaves ``tcu_state``/``active_dtc`` out of ``status_fields`` and checks on them do not apply).
OPTIONAL_OUTPUTS: frozenset[str] = frozenset(
    {
        "display_gear",
        "display_mode",
        "dtc_count",
        "shift_active",
        "selector_actual",
        "tcu_state",
        "active_dtc",
    }
)
