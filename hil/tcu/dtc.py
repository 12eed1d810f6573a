"""The reference TCU's diagnostic trouble codes: one place that names every code.

TCU_STATUS carries ``ActiveDtc`` (the most recently raised code that is still active, 0 if none)
and ``DtcCount`` (codes stored since power-up, active or healed).  Codes are 16-bit, grouped by
the high byte: 0x01xx a message missing (communication), 0x02xx a sensor implausible, 0x03xx the
clutch hydraulics, 0x04xx the synchronisers and rails, 0x05xx the engine, 0x06xx start-up.

A *latched* code stays active until power-down (a new controller): the hardware is suspect and
the TCU keeps its limp-home reaction.  Communication codes heal once the message has been valid
again for the calibration's ``diagnostics.heal_ms``.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["LATCHED", "Dtc", "describe"]


class Dtc(IntEnum):
    ENGINE_MSG_LOST = 0x0101
    """ENG_1 (engine speed/torque/pedal) missing or invalid."""
    ENGINE_TORQUE_MSG_LOST = 0x0102
    """ENG_2 (demand, full-load and drag torque) missing or invalid."""
    SELECTOR_MSG_LOST = 0x0103
    WHEEL_SPEED_MSG_LOST = 0x0104
    BRAKE_MSG_LOST = 0x0105
    SHAFT_SPEED_MSG_LOST = 0x0111
    """MECH_SPEEDS (input-shaft and output speeds) missing or invalid."""
    CLUTCH_PRESSURE_MSG_LOST = 0x0112
    RAIL_POSITION_MSG_LOST = 0x0113
    TEMPERATURE_MSG_LOST = 0x0114

    OUTPUT_SPEED_IMPLAUSIBLE = 0x0201
    """Output speed outside the range of the ESP's four wheel speeds."""
    SHAFT1_SPEED_IMPLAUSIBLE = 0x0202
    """Shaft 1 speed disagrees with output speed x ratio of the gear engaged on it."""
    SHAFT2_SPEED_IMPLAUSIBLE = 0x0203
    VEHICLE_SPEED_IMPLAUSIBLE = 0x0204
    """The ESP's vehicle speed disagrees with both the wheel speeds and the output speed."""

    CLUTCH1_PRESSURE_LOW = 0x0301
    """Clutch 1 does not reach its commanded pressure."""
    CLUTCH2_PRESSURE_LOW = 0x0302
    CLUTCH1_SLIP = 0x0303
    """Clutch 1 slips although commanded locked (capacity lost)."""
    CLUTCH2_SLIP = 0x0304
    LINE_PRESSURE_LOW = 0x0305
    CLUTCH1_OVERTEMP = 0x0306
    CLUTCH2_OVERTEMP = 0x0307

    SYNC_RAIL1_FAILED = 0x0401
    """Rail 1 (gears 1/3) does not engage after the retries."""
    SYNC_RAIL2_FAILED = 0x0402
    SYNC_RAIL3_FAILED = 0x0403
    SYNC_RAIL4_FAILED = 0x0404

    ENGINE_INTERVENTION_IGNORED = 0x0501
    """The engine's torque does not follow the TCU's intervention request."""

    NO_INPUTS_AT_START = 0x0601
    """The essential messages never became valid after power-up."""


#: Codes that stay active until power-down.
LATCHED: frozenset[Dtc] = frozenset(
    {
        Dtc.OUTPUT_SPEED_IMPLAUSIBLE,
        Dtc.SHAFT1_SPEED_IMPLAUSIBLE,
        Dtc.SHAFT2_SPEED_IMPLAUSIBLE,
        Dtc.VEHICLE_SPEED_IMPLAUSIBLE,
        Dtc.CLUTCH1_PRESSURE_LOW,
        Dtc.CLUTCH2_PRESSURE_LOW,
        Dtc.CLUTCH1_SLIP,
        Dtc.CLUTCH2_SLIP,
        Dtc.LINE_PRESSURE_LOW,
        Dtc.SYNC_RAIL1_FAILED,
        Dtc.SYNC_RAIL2_FAILED,
        Dtc.SYNC_RAIL3_FAILED,
        Dtc.SYNC_RAIL4_FAILED,
        Dtc.ENGINE_INTERVENTION_IGNORED,
    }
)

SYNC_FAILED_BY_RAIL: tuple[Dtc, ...] = (
    Dtc.SYNC_RAIL1_FAILED,
    Dtc.SYNC_RAIL2_FAILED,
    Dtc.SYNC_RAIL3_FAILED,
    Dtc.SYNC_RAIL4_FAILED,
)


def describe(code: int) -> str:
    """``"0x0301 CLUTCH1_PRESSURE_LOW"`` for a code, ``"0x1234 unknown"`` otherwise."""
    try:
        return f"0x{code:04X} {Dtc(code).name}"
    except ValueError:
        return f"0x{code:04X} unknown"
