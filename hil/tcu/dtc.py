"""The reference TCU's diagnostic trouble codes: one place that names every code.

TCU_STATUS carries ``ActiveDtc`` (the most recently raised code that is still active, 0 if none)
and ``DtcCount`` (codes stored since power-up, active or healed).  Codes are 16-bit, grouped by
the high byte: 0x01xx a message missing (communication), 0x02xx a sensor implausible, 0x03xx the
clutch hydraulics, 0x04xx the synchronisers and rails, 0x05xx the engine, 0x06xx start-up.

A *latched* code stays active until the end of the operation cycle (ignition off): the hardware
is suspect and the TCU keeps its limp-home reaction.  Communication codes heal once the message
has been valid again for the calibration's ``diagnostics.heal_ms``.

Over UDS every code has a 3-byte DTC number (:data:`UDS_NUMBERS`): the two-byte SAE J2012 code
(P0xxx powertrain, U0xxx network; P1xxx/U1xxx manufacturer specific) and a failure type byte
(0x00 none, 0x4B over temperature, 0x64 signal plausibility failure, 0x87 missing message,
0x92 performance or incorrect operation).  :func:`iso_text` spells a number the way a scan tool
does (``P0746-92``).  The DTC tables of docs/howto/diagnostics.md and of the site's
reference are generated from :data:`DTC_TABLE` (and tested against it).
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "DTC_TABLE",
    "LATCHED",
    "UDS_NUMBERS",
    "WARNING_LAMP",
    "Dtc",
    "describe",
    "dtc_by_number",
    "dtc_table_markdown",
    "iso_text",
]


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


#: The 3-byte UDS DTC number of every code (ISO 14229-1 format 0x01: SAE J2012 code + FTB).
UDS_NUMBERS: dict[Dtc, int] = {
    Dtc.ENGINE_MSG_LOST: 0xC10087,  # U0100-87 lost communication with ECM, missing message
    Dtc.ENGINE_TORQUE_MSG_LOST: 0xD10087,  # U1100-87 ECM torque message missing
    Dtc.SELECTOR_MSG_LOST: 0xC10387,  # U0103-87 lost communication with gear shift module
    Dtc.WHEEL_SPEED_MSG_LOST: 0xC12187,  # U0121-87 lost communication with ABS
    Dtc.BRAKE_MSG_LOST: 0xC12987,  # U0129-87 lost communication with brake system module
    Dtc.SHAFT_SPEED_MSG_LOST: 0xD20087,  # U1200-87 mechatronic speeds message missing
    Dtc.CLUTCH_PRESSURE_MSG_LOST: 0xD20187,  # U1201-87 mechatronic clutch message missing
    Dtc.RAIL_POSITION_MSG_LOST: 0xD20287,  # U1202-87 mechatronic rails message missing
    Dtc.TEMPERATURE_MSG_LOST: 0xD20387,  # U1203-87 mechatronic temperatures message missing
    Dtc.OUTPUT_SPEED_IMPLAUSIBLE: 0x072064,  # P0720-64 output speed sensor, plausibility
    Dtc.SHAFT1_SPEED_IMPLAUSIBLE: 0x071564,  # P0715-64 input speed sensor A, plausibility
    Dtc.SHAFT2_SPEED_IMPLAUSIBLE: 0x276564,  # P2765-64 input speed sensor B, plausibility
    Dtc.VEHICLE_SPEED_IMPLAUSIBLE: 0x050064,  # P0500-64 vehicle speed sensor A, plausibility
    Dtc.CLUTCH1_PRESSURE_LOW: 0x074692,  # P0746-92 pressure control solenoid A performance
    Dtc.CLUTCH2_PRESSURE_LOW: 0x077692,  # P0776-92 pressure control solenoid B performance
    Dtc.CLUTCH1_SLIP: 0x081100,  # P0811-00 excessive clutch A slippage
    Dtc.CLUTCH2_SLIP: 0x181100,  # P1811-00 excessive clutch B slippage
    Dtc.LINE_PRESSURE_LOW: 0x086800,  # P0868-00 transmission fluid pressure low
    Dtc.CLUTCH1_OVERTEMP: 0x17414B,  # P1741-4B clutch A over temperature
    Dtc.CLUTCH2_OVERTEMP: 0x17424B,  # P1742-4B clutch B over temperature
    Dtc.SYNC_RAIL1_FAILED: 0x176192,  # P1761-92 shift rail 1 (gears 1/3) does not engage
    Dtc.SYNC_RAIL2_FAILED: 0x176292,  # P1762-92 shift rail 2 (gears 5/R)
    Dtc.SYNC_RAIL3_FAILED: 0x176392,  # P1763-92 shift rail 3 (gears 2/4)
    Dtc.SYNC_RAIL4_FAILED: 0x176492,  # P1764-92 shift rail 4 (gear 6)
    Dtc.ENGINE_INTERVENTION_IGNORED: 0xC40100,  # U0401-00 invalid data received from ECM
    Dtc.NO_INPUTS_AT_START: 0xC00187,  # U0001-87 high speed CAN bus, messages missing
}
assert set(UDS_NUMBERS) == set(Dtc), "every DTC needs a UDS number"
assert len(set(UDS_NUMBERS.values())) == len(UDS_NUMBERS), "UDS numbers must be unique"

_BY_NUMBER: dict[int, Dtc] = {number: code for code, number in UDS_NUMBERS.items()}

#: Codes whose reaction is a limp home (or the safe state): they request the warning lamp
#: (status bit 7, warningIndicatorRequested) while they are failed.
WARNING_LAMP: frozenset[Dtc] = frozenset(LATCHED | {Dtc.NO_INPUTS_AT_START, Dtc.ENGINE_MSG_LOST,
                                                   Dtc.SHAFT_SPEED_MSG_LOST,
                                                   Dtc.RAIL_POSITION_MSG_LOST})


def dtc_by_number(number: int) -> Dtc | None:
    """The code with this 3-byte UDS number, None if the reference TCU has none."""
    return _BY_NUMBER.get(number)


def iso_text(number: int) -> str:
    """``0x074692`` -> ``"P0746-92"`` (the SAE J2012 spelling scan tools show)."""
    letter = "PCBU"[(number >> 22) & 0x3]
    return f"{letter}{(number >> 20) & 0x3}{(number >> 8) & 0xFFF:03X}-{number & 0xFF:02X}"


#: (name, TCU_STATUS code, UDS number, SAE text, latched, warning lamp) for every code.
DTC_TABLE: tuple[tuple[str, int, int, str, bool, bool], ...] = tuple(
    (code.name, int(code), UDS_NUMBERS[code], iso_text(UDS_NUMBERS[code]), code in LATCHED,
     code in WARNING_LAMP)
    for code in Dtc
)  # fmt: skip


#: What each code means, in a few words (the documentation's table).
WHAT: dict[Dtc, str] = {
    Dtc.ENGINE_MSG_LOST: "ENG_1 (engine speed, torque, pedal) missing or invalid",
    Dtc.ENGINE_TORQUE_MSG_LOST: "ENG_2 (demand, full-load, drag torque) missing or invalid",
    Dtc.SELECTOR_MSG_LOST: "SELECTOR missing or invalid",
    Dtc.WHEEL_SPEED_MSG_LOST: "ESP_WHEELS missing or invalid",
    Dtc.BRAKE_MSG_LOST: "ESP_BRAKE missing or invalid",
    Dtc.SHAFT_SPEED_MSG_LOST: "MECH_SPEEDS (shaft and output speeds) missing or invalid",
    Dtc.CLUTCH_PRESSURE_MSG_LOST: "MECH_CLUTCH missing or invalid",
    Dtc.RAIL_POSITION_MSG_LOST: "MECH_RAILS missing or invalid",
    Dtc.TEMPERATURE_MSG_LOST: "MECH_TEMPS missing or invalid",
    Dtc.OUTPUT_SPEED_IMPLAUSIBLE: "output speed outside the four wheel speeds",
    Dtc.SHAFT1_SPEED_IMPLAUSIBLE: "shaft 1 speed against output speed x engaged ratio",
    Dtc.SHAFT2_SPEED_IMPLAUSIBLE: "shaft 2 speed against output speed x engaged ratio",
    Dtc.VEHICLE_SPEED_IMPLAUSIBLE: "ESP vehicle speed against wheel and output speeds",
    Dtc.CLUTCH1_PRESSURE_LOW: "clutch 1 does not reach its commanded pressure",
    Dtc.CLUTCH2_PRESSURE_LOW: "clutch 2 does not reach its commanded pressure",
    Dtc.CLUTCH1_SLIP: "clutch 1 slips although commanded locked",
    Dtc.CLUTCH2_SLIP: "clutch 2 slips although commanded locked",
    Dtc.LINE_PRESSURE_LOW: "line pressure below its minimum",
    Dtc.CLUTCH1_OVERTEMP: "clutch 1 above its temperature limit",
    Dtc.CLUTCH2_OVERTEMP: "clutch 2 above its temperature limit",
    Dtc.SYNC_RAIL1_FAILED: "rail 1 (gears 1/3) does not engage after the retries",
    Dtc.SYNC_RAIL2_FAILED: "rail 2 (gears 5/R) does not engage after the retries",
    Dtc.SYNC_RAIL3_FAILED: "rail 3 (gears 2/4) does not engage after the retries",
    Dtc.SYNC_RAIL4_FAILED: "rail 4 (gear 6) does not engage after the retries",
    Dtc.ENGINE_INTERVENTION_IGNORED: "engine torque does not follow the intervention request",
    Dtc.NO_INPUTS_AT_START: "essential messages never valid after ignition on",
}
assert set(WHAT) == set(Dtc), "every DTC needs a description"


def dtc_table_markdown() -> str:
    """The DTC table of docs/howto/diagnostics.md (tests/uds/test_docs.py keeps it equal)."""
    lines = [
        "| DTC | UDS number | TCU_STATUS code | name | what | latched | lamp |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, code, number, text, latched, lamp in DTC_TABLE:
        what = WHAT[Dtc[name]]
        lines.append(
            f"| {text} | 0x{number:06X} | 0x{code:04X} | `{name}` | {what} | "
            f"{'yes' if latched else ''} | {'yes' if lamp else ''} |"
        )
    return "\n".join(lines) + "\n"
