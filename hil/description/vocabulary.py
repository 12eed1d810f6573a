"""The library's vocabulary: the names a TCU description maps its own numbers onto.

A scenario of the library never names a TCU's DTC number or DID: it names a *fault class*
(``uds_dtc: CLUTCH1_PRESSURE_LOW``), a *DID name* (``uds_did: vehicle_speed``), a *capability*
(``requires: [kickdown]``) or a *status field* (``tcu_active_dtc``).  A TCU description says
which of its DTCs, DIDs, behaviours and TCU-map fields these names stand for; whatever a
description leaves out makes the checks that need it not applicable.  Each table here is the
whole list a description may use (anything else is bad input), with a one-line meaning, and
``docs/tcu-description.md`` prints them.

Today's fault classes are the reference TCU's DTC names (a test holds them equal to
:class:`hil.tcu.dtc.Dtc`); a customer TCU maps any number of its DTCs onto each class.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

__all__ = [
    "CALIBRATION_ROLE",
    "CAPABILITIES",
    "DID_NAMES",
    "DID_ROLES",
    "FAULT_CLASSES",
    "LIMP_HOME_KINDS",
    "STATUS_FIELDS",
    "vocabulary_table_markdown",
]


def _table(**rows: str) -> Mapping[str, str]:
    return MappingProxyType(dict(rows))


FAULT_CLASSES: Mapping[str, str] = _table(
    ENGINE_MSG_LOST="the engine message (speed, actual torque, pedal) missing or invalid",
    ENGINE_TORQUE_MSG_LOST="the engine torque message (demand, full-load, drag) missing or invalid",
    SELECTOR_MSG_LOST="the selector lever message missing or invalid",
    WHEEL_SPEED_MSG_LOST="the wheel speed message missing or invalid",
    BRAKE_MSG_LOST="the brake / vehicle speed message missing or invalid",
    SHAFT_SPEED_MSG_LOST="the mechatronic speeds (input shafts, output) missing or invalid",
    CLUTCH_PRESSURE_MSG_LOST="the mechatronic clutch pressure feedback missing or invalid",
    RAIL_POSITION_MSG_LOST="the mechatronic shift-rail positions missing or invalid",
    TEMPERATURE_MSG_LOST="the mechatronic temperatures missing or invalid",
    OUTPUT_SPEED_IMPLAUSIBLE="output speed outside the range of the four wheel speeds",
    SHAFT1_SPEED_IMPLAUSIBLE="input shaft 1 speed against output speed x engaged ratio",
    SHAFT2_SPEED_IMPLAUSIBLE="input shaft 2 speed against output speed x engaged ratio",
    VEHICLE_SPEED_IMPLAUSIBLE="the vehicle speed against the wheel and output speeds",
    CLUTCH1_PRESSURE_LOW="clutch 1 does not reach its commanded pressure",
    CLUTCH2_PRESSURE_LOW="clutch 2 does not reach its commanded pressure",
    CLUTCH1_SLIP="clutch 1 slips although commanded locked",
    CLUTCH2_SLIP="clutch 2 slips although commanded locked",
    LINE_PRESSURE_LOW="line pressure below its minimum",
    CLUTCH1_OVERTEMP="clutch 1 above its temperature limit",
    CLUTCH2_OVERTEMP="clutch 2 above its temperature limit",
    SYNC_RAIL1_FAILED="shift rail 1 (gears 1/3) does not engage",
    SYNC_RAIL2_FAILED="shift rail 2 (gears 5/R) does not engage",
    SYNC_RAIL3_FAILED="shift rail 3 (gears 2/4) does not engage",
    SYNC_RAIL4_FAILED="shift rail 4 (gear 6) does not engage",
    ENGINE_INTERVENTION_IGNORED="the engine torque does not follow the intervention request",
    NO_INPUTS_AT_START="the essential messages never became valid after ignition on",
)
"""Every fault class a scenario may name; a description maps DTCs onto them."""

DID_NAMES: Mapping[str, str] = _table(
    vehicle_speed="the vehicle speed the TCU uses (one numeric field, km/h)",
    engine_speed="the engine speed the TCU uses (one numeric field, rpm)",
    gear="the gear engaged and the target gear (fields 'actual' and 'target'; 0 N, 1-6, 7 R)",
    clutch_temperatures="clutch temperatures (fields 'clutch1' and 'clutch2', degC)",
    clutch_kiss_points="kiss-point pressures (fields 'clutch1' and 'clutch2', bar)",
    dtc_count="the number of DTCs stored since the last clear (one numeric field)",
    software_version="the software version (an ASCII field)",
)
"""Every DID name a scenario may read (``uds_did:``, snapshot checks)."""

CALIBRATION_ROLE = "calibration"
DID_ROLES: Mapping[str, str] = _table(
    calibration="a writable numeric calibration DID (0x2E) the library writes and reads back; "
    "its name is the TCU's own",
)
"""Roles a DID may have besides a library name."""

CAPABILITIES: Mapping[str, str] = _table(
    upshift="automatic upshifts through the gears in D",
    downshift="automatic downshifts when the vehicle slows in D",
    kickdown="a downshift on a sudden full pedal",
    manual_mode="selector position M: the gear follows the driver's tip shifts",
    paddles="paddle-up / paddle-down inputs shift in manual mode",
    reverse="selector R engages reverse",
    park="selector P holds the car (both clutches open, park lock)",
    creep="the car creeps forward in D with the brake released and no pedal",
    launch="a standing start in 1st with a slipping clutch",
    limp_home="a reaction to a fault that keeps the car drivable (see limp_home:)",
    traction_control="the TCU reduces torque or shifts up on wheel spin",
    engine_intervention="torque intervention requests to the engine during shifts",
    grade_hold="a standing start on a steep grade without rolling back",
)
"""Behaviours the library's scenarios exercise (``requires:``)."""

LIMP_HOME_KINDS: Mapping[str, str] = _table(
    hold_gear="the TCU stays in the gear engaged when the fault came",
    fixed_gear="the TCU goes to one fixed gear (e.g. 3rd) and stays there",
    neutral="the TCU opens both clutches (no drive)",
)
"""What a description's ``limp_home:`` says the TCU's limp home is."""

STATUS_FIELDS: Mapping[str, str] = _table(
    gear_actual="the gear engaged, as the TCU reports it on the bus",
    gear_target="the gear the TCU is shifting to",
    selector_actual="the selector position the TCU acts on",
    shift_active="a shift is in progress",
    limp_home="the TCU is in limp home",
    tcu_state="the TCU's state code (init, normal, limp home, safe state)",
    active_dtc="the newest active DTC code (0: none), the code a DTC's status_code gives",
    dtc_count="the number of DTCs stored",
    display_gear="the gear shown in the instrument cluster",
    display_mode="the drive mode shown in the instrument cluster",
)
"""Fields of the TCU's status a TCU map may carry; ``status_fields:`` says which it does."""


def vocabulary_table_markdown(table: Mapping[str, str], heading: str) -> str:
    """A two-column markdown table of ``table`` (docs/tcu-description.md prints each)."""
    lines = [f"| {heading} | meaning |", "|---|---|"]
    lines += [f"| `{name}` | {meaning} |" for name, meaning in table.items()]
    return "\n".join(lines) + "\n"
