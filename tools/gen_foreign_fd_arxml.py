"""Write ``dbc/foreign_fd/fdx_vehicle.arxml``: the CAN FD vehicle bus of the third foreign example.

The example's matrix is an AUTOSAR 4 system description as a current platform's tooling exports
it (a CAN FD cluster at 500 kbit/s / 2 Mbit/s, I-SIGNAL-I-PDUs in CAN FD frames of 16 to 64
bytes, E2E through E2E transformers on signal groups: profile 5 with a 16-bit data ID, profile 4
with a 32-bit one, value tables as TEXTTABLE compu methods, units, cyclic timings, and two
container PDUs: one carrying the wheel speeds and brake PDUs the maps use, one nobody maps).
The file is generated from the tables below so its numbers are easy to read and review; the
bench loads the written file unmodified, and nothing in ``hil`` reads this script.

    python tools/gen_foreign_fd_arxml.py          # rewrite the file
    python tools/gen_foreign_fd_arxml.py --check  # exit 1 if the file is stale
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "dbc" / "foreign_fd" / "fdx_vehicle.arxml"


@dataclass(frozen=True)
class Sig:
    name: str
    start: int
    """Bit position as AUTOSAR writes it (little-endian: the LSB; big-endian: the MSB)."""
    length: int
    scale: float = 1.0
    offset: float = 0.0
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    """Physical range (None: the raw range)."""
    signed: bool = False
    big_endian: bool = False
    values: tuple[tuple[int, str], ...] = ()
    init: int = 0
    desc: str = ""


@dataclass(frozen=True)
class Pdu:
    name: str
    length: int
    signals: tuple[Sig, ...]
    cycle_ms: int
    e2e: tuple[str, tuple[int, ...]] | None = None
    """(transformer profile name, data IDs)."""
    header_id: int | None = None
    """The short header ID when the PDU travels in a container."""


@dataclass(frozen=True)
class Frame:
    name: str
    frame_id: int
    length: int
    pdu: Pdu | None = None
    sender: str = ""
    desc: str = ""
    container: tuple[Pdu, ...] = ()


def _p05_header(msg: str) -> tuple[Sig, ...]:
    return (
        Sig(f"{msg}_CRC", 0, 16, desc="E2E profile 5 CRC-16"),
        Sig(f"{msg}_Counter", 16, 8, desc="E2E profile 5 sequence counter"),
    )


def _p04_header(msg: str) -> tuple[Sig, ...]:
    return (
        Sig(f"{msg}_Length", 7, 16, big_endian=True, desc="E2E profile 4 length"),
        Sig(f"{msg}_Counter", 23, 16, big_endian=True, desc="E2E profile 4 counter"),
        Sig(f"{msg}_DataID", 39, 32, big_endian=True, desc="E2E profile 4 data ID"),
        Sig(f"{msg}_CRC", 71, 32, big_endian=True, desc="E2E profile 4 CRC-32P4"),
    )


SNA16 = ((65535, "SNA"),)
SNA12 = ((4095, "SNA"),)
GEARS = ((0, "Neutral"), *((g, f"Gear_{g}") for g in range(1, 7)), (7, "Reverse"), (15, "SNA"))

FRAMES: tuple[Frame, ...] = (
    Frame(
        "EngineData_01",
        0x0C0,
        16,
        Pdu(
            "EngineData_01_PDU",
            16,
            (
                *_p05_header("EngineData_01"),
                Sig("EngineSpeed", 24, 16, 0.25, 0, "rpm", 0, 16383.5, values=SNA16),
                Sig("EngineTorque", 40, 12, 0.5, -500, "Nm", -500, 1546.5, values=SNA12),
                Sig("PedalPosition", 52, 8, 0.4, 0, "%", 0, 100, values=((255, "SNA"),)),
                Sig("TorqueInterventionActive", 60, 1),
                Sig("EngineRunning", 61, 1),
            ),
            10,
            ("Profile5", (0x0C01,)),
        ),
        "ECM",
        "Engine speed, torque and pedal",
    ),
    Frame(
        "EngineData_02",
        0x0C4,
        16,
        Pdu(
            "EngineData_02_PDU",
            16,
            (
                *_p05_header("EngineData_02"),
                Sig("TorqueDemand", 24, 12, 0.5, -500, "Nm", -500, 1546.5, values=SNA12),
                Sig("TorqueMax", 36, 12, 0.5, -500, "Nm", -500, 1546.5, values=SNA12),
                Sig("TorqueFriction", 48, 12, 0.5, -500, "Nm", -500, 1546.5, values=SNA12),
                Sig("CoolantTemperature", 64, 8, 1, -40, "degC", -40, 214, values=((255, "SNA"),)),
            ),
            10,
            ("Profile5", (0x0C02,)),
        ),
        "ECM",
        "Engine torques and coolant temperature",
    ),
    Frame(
        "GearSelector_01",
        0x0E0,
        16,
        Pdu(
            "GearSelector_01_PDU",
            16,
            (
                *_p05_header("GearSelector_01"),
                Sig(
                    "SelectorPosition",
                    24,
                    4,
                    values=(
                        (0, "Park"),
                        (1, "Reverse"),
                        (2, "Neutral"),
                        (3, "Drive"),
                        (4, "Sport"),
                        (5, "Manual"),
                        (15, "Fault"),
                    ),
                ),
                Sig("PaddleUp", 28, 1),
                Sig("PaddleDown", 29, 1),
            ),
            20,
            ("Profile5", (0x0E01,)),
        ),
        "SBW",
        "Shift-by-wire selector",
    ),
    Frame(
        "Chassis_Container_01",
        0x110,
        64,
        sender="ESP",
        desc="Container PDU (short headers) of the wheel speeds and the brake PDUs",
        container=(
            Pdu(
                "WheelSpeeds_01",
                24,
                (
                    *_p04_header("WheelSpeeds_01"),
                    Sig("WheelSpeedFL", 96, 16, 0.01, 0, "km/h", 0, 655.33, values=SNA16),
                    Sig("WheelSpeedFR", 112, 16, 0.01, 0, "km/h", 0, 655.33, values=SNA16),
                    Sig("WheelSpeedRL", 128, 16, 0.01, 0, "km/h", 0, 655.33, values=SNA16),
                    Sig("WheelSpeedRR", 144, 16, 0.01, 0, "km/h", 0, 655.33, values=SNA16),
                ),
                20,
                ("Profile4", (0x01100110,)),
                header_id=0x110001,
            ),
            Pdu(
                "Brake_01",
                16,
                (
                    *_p05_header("Brake_01"),
                    Sig("BrakePedalPressed", 24, 1),
                    Sig("BrakePressure", 32, 12, 0.1, 0, "bar", 0, 409.4, values=SNA12),
                    Sig(
                        "LongitudinalAcceleration",
                        48,
                        12,
                        0.01,
                        -20.48,
                        "m/s^2",
                        -20.48,
                        20.46,
                        values=SNA12,
                    ),
                    Sig("VehicleSpeed", 64, 16, 0.01, 0, "km/h", 0, 655.33, values=SNA16),
                ),
                20,
                ("Profile5", (0x1201,)),
                header_id=0x120001,
            ),
        ),
    ),
    Frame(
        "BodyControl_01",
        0x3C0,
        16,
        Pdu(
            "BodyControl_01_PDU",
            16,
            (
                *_p05_header("BodyControl_01"),
                Sig("Terminal15", 24, 1, values=((0, "Off"), (1, "On"))),
            ),
            100,
            ("Profile5", (0x3C01,)),
        ),
        "BCM",
        "Ignition (terminal 15)",
    ),
    Frame(
        "Comfort_Container_01",
        0x3E0,
        64,
        container=(
            Pdu(
                "Climate_01_PDU",
                8,
                (Sig("AmbientTemperature", 0, 8, 0.5, -40, "degC", -40, 87),),
                200,
                header_id=0x3E0101,
            ),
            Pdu(
                "Doors_01_PDU",
                8,
                (Sig("DriverDoorOpen", 0, 1), Sig("PassengerDoorOpen", 1, 1)),
                200,
                header_id=0x3E0102,
            ),
        ),
        sender="BCM",
        desc="Container PDU of comfort PDUs (short headers); the bench does not use it",
    ),
    Frame(
        "TCU_01",
        0x180,
        16,
        Pdu(
            "TCU_01_PDU",
            16,
            (
                *_p05_header("TCU_01"),
                Sig(
                    "TorqueInterventionType",
                    24,
                    2,
                    values=((0, "NoRequest"), (1, "Reduction"), (2, "Increase"), (3, "SNA")),
                ),
                Sig("TorqueInterventionValue", 32, 12, 0.5, -500, "Nm", -500, 1546.5, values=SNA12),
            ),
            10,
            ("Profile5", (0x1801,)),
        ),
        "TCU",
        "Engine torque intervention request",
    ),
    Frame(
        "TCU_02",
        0x184,
        32,
        Pdu(
            "TCU_02_PDU",
            32,
            (
                *_p04_header("TCU_02"),
                Sig("GearActual", 96, 4, values=GEARS),
                Sig("GearTarget", 100, 4, values=GEARS),
                Sig(
                    "TcuState",
                    104,
                    3,
                    values=(
                        (0, "Initialisation"),
                        (1, "Normal"),
                        (2, "Degraded"),
                        (3, "LimpHome"),
                        (4, "SafeState"),
                    ),
                ),
                Sig("LimpHomeActive", 107, 1),
                Sig("ActiveDtc", 112, 16),
                Sig("DtcCount", 128, 8),
            ),
            20,
            ("Profile4", (0x01840184,)),
        ),
        "TCU",
        "Gears, state, limp home and fault memory (E2E profile 4)",
    ),
)


def _num(value: float) -> str:
    return repr(float(value)) if value != int(value) else str(int(value))


def _compu(sig: Sig) -> str:
    scales = []
    for raw, label in sig.values:
        scales.append(
            f"<COMPU-SCALE><LOWER-LIMIT>{raw}</LOWER-LIMIT><UPPER-LIMIT>{raw}</UPPER-LIMIT>"
            f"<COMPU-CONST><VT>{escape(label)}</VT></COMPU-CONST></COMPU-SCALE>"
        )
    raw_hi = (1 << (sig.length - 1)) - 1 if sig.signed else (1 << sig.length) - 1
    raw_lo = -(1 << (sig.length - 1)) if sig.signed else 0
    lo = raw_lo if sig.lo is None else round((sig.lo - sig.offset) / sig.scale)
    hi = raw_hi if sig.hi is None else round((sig.hi - sig.offset) / sig.scale)
    linear = sig.scale != 1 or sig.offset != 0 or sig.lo is not None
    if linear or not sig.values:
        scales.append(
            f"<COMPU-SCALE><LOWER-LIMIT>{lo}</LOWER-LIMIT><UPPER-LIMIT>{hi}</UPPER-LIMIT>"
            "<COMPU-RATIONAL-COEFFS><COMPU-NUMERATOR>"
            f"<V>{_num(sig.offset)}</V><V>{_num(sig.scale)}</V></COMPU-NUMERATOR>"
            "<COMPU-DENOMINATOR><V>1</V></COMPU-DENOMINATOR></COMPU-RATIONAL-COEFFS>"
            "</COMPU-SCALE>"
        )
    category = (
        "SCALE_LINEAR_AND_TEXTTABLE"
        if sig.values and linear
        else "TEXTTABLE"
        if sig.values
        else "LINEAR"
    )
    unit = f'<UNIT-REF DEST="UNIT">/Unit/{_unit_name(sig.unit)}</UNIT-REF>' if sig.unit else ""
    return (
        f"<COMPU-METHOD><SHORT-NAME>{sig.name}_Compu</SHORT-NAME><CATEGORY>{category}</CATEGORY>"
        f"{unit}<COMPU-INTERNAL-TO-PHYS><COMPU-SCALES>{''.join(scales)}</COMPU-SCALES>"
        "</COMPU-INTERNAL-TO-PHYS></COMPU-METHOD>"
    )


def _unit_name(unit: str) -> str:
    return {"%": "Percent", "m/s^2": "MeterPerSecondSquared", "km/h": "KilometerPerHour"}.get(
        unit, unit.replace("/", "Per")
    )


def _pdus() -> list[Pdu]:
    out = []
    for frame in FRAMES:
        if frame.pdu is not None:
            out.append(frame.pdu)
        out.extend(frame.container)
    return out


def _signals() -> list[Sig]:
    return [sig for pdu in _pdus() for sig in pdu.signals]


def _isignal(sig: Sig) -> str:
    bits = "8" if sig.length <= 8 else "16" if sig.length <= 16 else "32"
    base = ("S" if sig.signed else "U") + bits
    return (
        f"<I-SIGNAL><SHORT-NAME>{sig.name}</SHORT-NAME>"
        f"<INIT-VALUE><NUMERICAL-VALUE-SPECIFICATION><VALUE>{sig.init}</VALUE>"
        "</NUMERICAL-VALUE-SPECIFICATION></INIT-VALUE>"
        f"<LENGTH>{sig.length}</LENGTH><NETWORK-REPRESENTATION-PROPS><SW-DATA-DEF-PROPS-VARIANTS>"
        f'<SW-DATA-DEF-PROPS-CONDITIONAL><BASE-TYPE-REF DEST="SW-BASE-TYPE">/SwBaseType/{base}'
        "</BASE-TYPE-REF></SW-DATA-DEF-PROPS-CONDITIONAL></SW-DATA-DEF-PROPS-VARIANTS>"
        "</NETWORK-REPRESENTATION-PROPS>"
        f'<SYSTEM-SIGNAL-REF DEST="SYSTEM-SIGNAL">/SystemSignal/{sig.name}</SYSTEM-SIGNAL-REF>'
        "</I-SIGNAL>"
    )


def _system_signal(sig: Sig) -> str:
    desc = f'<DESC><L-2 L="EN">{escape(sig.desc)}</L-2></DESC>' if sig.desc else ""
    return (
        f"<SYSTEM-SIGNAL><SHORT-NAME>{sig.name}</SHORT-NAME>{desc}<PHYSICAL-PROPS>"
        "<SW-DATA-DEF-PROPS-VARIANTS><SW-DATA-DEF-PROPS-CONDITIONAL>"
        f'<COMPU-METHOD-REF DEST="COMPU-METHOD">/CompuMethod/{sig.name}_Compu</COMPU-METHOD-REF>'
        "</SW-DATA-DEF-PROPS-CONDITIONAL></SW-DATA-DEF-PROPS-VARIANTS></PHYSICAL-PROPS>"
        "</SYSTEM-SIGNAL>"
    )


def _pdu(pdu: Pdu) -> str:
    maps = []
    for sig in pdu.signals:
        order = "MOST-SIGNIFICANT-BYTE-FIRST" if sig.big_endian else "MOST-SIGNIFICANT-BYTE-LAST"
        maps.append(
            f"<I-SIGNAL-TO-I-PDU-MAPPING><SHORT-NAME>{sig.name}_Mapping</SHORT-NAME>"
            f'<I-SIGNAL-REF DEST="I-SIGNAL">/ISignal/{sig.name}</I-SIGNAL-REF>'
            f"<PACKING-BYTE-ORDER>{order}</PACKING-BYTE-ORDER>"
            f"<START-POSITION>{sig.start}</START-POSITION></I-SIGNAL-TO-I-PDU-MAPPING>"
        )
    if pdu.e2e is not None:
        maps.append(
            f"<I-SIGNAL-TO-I-PDU-MAPPING><SHORT-NAME>{pdu.name}_Group_Mapping</SHORT-NAME>"
            f'<I-SIGNAL-GROUP-REF DEST="I-SIGNAL-GROUP">/ISignal/{pdu.name}_Group'
            "</I-SIGNAL-GROUP-REF></I-SIGNAL-TO-I-PDU-MAPPING>"
        )
    header = (
        f"<CONTAINED-I-PDU-PROPS><HEADER-ID-SHORT-HEADER>0x{pdu.header_id:06X}"
        "</HEADER-ID-SHORT-HEADER></CONTAINED-I-PDU-PROPS>"
        if pdu.header_id is not None
        else ""
    )
    period = f"{pdu.cycle_ms / 1000:g}"
    timing = (
        "<I-PDU-TIMING-SPECIFICATIONS><I-PDU-TIMING><TRANSMISSION-MODE-DECLARATION>"
        "<TRANSMISSION-MODE-TRUE-TIMING><CYCLIC-TIMING><TIME-OFFSET><VALUE>0</VALUE></TIME-OFFSET>"
        f"<TIME-PERIOD><VALUE>{period}</VALUE></TIME-PERIOD></CYCLIC-TIMING>"
        "</TRANSMISSION-MODE-TRUE-TIMING></TRANSMISSION-MODE-DECLARATION></I-PDU-TIMING>"
        "</I-PDU-TIMING-SPECIFICATIONS>"
    )
    return (
        f"<I-SIGNAL-I-PDU><SHORT-NAME>{pdu.name}</SHORT-NAME><LENGTH>{pdu.length}</LENGTH>"
        f"{header}{timing}<I-SIGNAL-TO-PDU-MAPPINGS>{''.join(maps)}</I-SIGNAL-TO-PDU-MAPPINGS>"
        "</I-SIGNAL-I-PDU>"
    )


def _signal_group(pdu: Pdu) -> str:
    assert pdu.e2e is not None
    profile, data_ids = pdu.e2e
    refs = "".join(
        f'<I-SIGNAL-REF DEST="I-SIGNAL">/ISignal/{sig.name}</I-SIGNAL-REF>' for sig in pdu.signals
    )
    ids = "".join(f"<DATA-ID>{i}</DATA-ID>" for i in data_ids)
    return (
        f"<I-SIGNAL-GROUP><SHORT-NAME>{pdu.name}_Group</SHORT-NAME><I-SIGNAL-REFS>{refs}"
        "</I-SIGNAL-REFS><TRANSFORMATION-I-SIGNAL-PROPSS><END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS>"
        "<END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS-VARIANTS>"
        "<END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS-CONDITIONAL>"
        f'<TRANSFORMER-REF DEST="TRANSFORMATION-TECHNOLOGY">/Transformers/E2E/{profile}'
        f"</TRANSFORMER-REF><DATA-IDS>{ids}</DATA-IDS>"
        "</END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS-CONDITIONAL>"
        "</END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS-VARIANTS>"
        "</END-TO-END-TRANSFORMATION-I-SIGNAL-PROPS></TRANSFORMATION-I-SIGNAL-PROPSS>"
        "</I-SIGNAL-GROUP>"
    )


def _package(name: str, elements: list[str]) -> str:
    inner = "".join(elements)
    return f"<AR-PACKAGE><SHORT-NAME>{name}</SHORT-NAME><ELEMENTS>{inner}</ELEMENTS></AR-PACKAGE>"


def _cluster() -> str:
    frames, pdus = [], []
    for frame in FRAMES:
        frames.append(
            f"<CAN-FRAME-TRIGGERING><SHORT-NAME>{frame.name}_Triggering</SHORT-NAME>"
            f'<FRAME-REF DEST="CAN-FRAME">/CanFrame/{frame.name}</FRAME-REF>'
            "<CAN-ADDRESSING-MODE>STANDARD</CAN-ADDRESSING-MODE>"
            "<CAN-FRAME-RX-BEHAVIOR>CAN-FD</CAN-FRAME-RX-BEHAVIOR>"
            "<CAN-FRAME-TX-BEHAVIOR>CAN-FD</CAN-FRAME-TX-BEHAVIOR>"
            f"<IDENTIFIER>{frame.frame_id}</IDENTIFIER></CAN-FRAME-TRIGGERING>"
        )
    for pdu in _pdus():
        pdus.append(
            f"<PDU-TRIGGERING><SHORT-NAME>{pdu.name}_Triggering</SHORT-NAME>"
            f'<I-PDU-REF DEST="I-SIGNAL-I-PDU">/ISignalIPdu/{pdu.name}</I-PDU-REF></PDU-TRIGGERING>'
        )
    return (
        "<CAN-CLUSTER><SHORT-NAME>VehicleCanFd</SHORT-NAME>"
        '<DESC><L-2 L="EN">Vehicle CAN FD bus of the dct-hil foreign_fd example</L-2></DESC>'
        "<CAN-CLUSTER-VARIANTS><CAN-CLUSTER-CONDITIONAL><BAUDRATE>500000</BAUDRATE>"
        "<PHYSICAL-CHANNELS><CAN-PHYSICAL-CHANNEL><SHORT-NAME>VehicleChannel</SHORT-NAME>"
        f"<FRAME-TRIGGERINGS>{''.join(frames)}</FRAME-TRIGGERINGS>"
        f"<PDU-TRIGGERINGS>{''.join(pdus)}</PDU-TRIGGERINGS>"
        "</CAN-PHYSICAL-CHANNEL></PHYSICAL-CHANNELS>"
        "<PROTOCOL-VERSION>ISO 11898-1:2015</PROTOCOL-VERSION>"
        "<CAN-FD-BAUDRATE>2000000</CAN-FD-BAUDRATE>"
        "</CAN-CLUSTER-CONDITIONAL></CAN-CLUSTER-VARIANTS></CAN-CLUSTER>"
    )


def _frame(frame: Frame) -> str:
    desc = f'<DESC><L-2 L="EN">{escape(frame.desc)}</L-2></DESC>' if frame.desc else ""
    if frame.pdu is not None:
        kind, name = "I-SIGNAL-I-PDU", f"/ISignalIPdu/{frame.pdu.name}"
        short = frame.pdu.name
    else:
        short = f"{frame.name}_PDU"
        kind, name = "CONTAINER-I-PDU", f"/ContainerIPdu/{short}"
    return (
        f"<CAN-FRAME><SHORT-NAME>{frame.name}</SHORT-NAME>{desc}"
        f"<FRAME-LENGTH>{frame.length}</FRAME-LENGTH><PDU-TO-FRAME-MAPPINGS>"
        f"<PDU-TO-FRAME-MAPPING><SHORT-NAME>{short}_Mapping</SHORT-NAME>"
        f'<PDU-REF DEST="{kind}">{name}</PDU-REF><START-POSITION>0</START-POSITION>'
        "</PDU-TO-FRAME-MAPPING></PDU-TO-FRAME-MAPPINGS></CAN-FRAME>"
    )


def _container(frame: Frame) -> str:
    refs = "".join(
        '<CONTAINED-PDU-TRIGGERING-REF DEST="PDU-TRIGGERING">'
        f"/Cluster/VehicleCanFd/VehicleChannel/{pdu.name}_Triggering"
        "</CONTAINED-PDU-TRIGGERING-REF>"
        for pdu in frame.container
    )
    return (
        f"<CONTAINER-I-PDU><SHORT-NAME>{frame.name}_PDU</SHORT-NAME><LENGTH>{frame.length}</LENGTH>"
        f"<CONTAINED-PDU-TRIGGERING-REFS>{refs}</CONTAINED-PDU-TRIGGERING-REFS>"
        "<HEADER-TYPE>SHORT-HEADER</HEADER-TYPE></CONTAINER-I-PDU>"
    )


def _base_types() -> list[str]:
    out = []
    for sign, encoding in (("U", "NONE"), ("S", "2C")):
        for bits in (8, 16, 32):
            out.append(
                f"<SW-BASE-TYPE><SHORT-NAME>{sign}{bits}</SHORT-NAME><CATEGORY>FIXED_LENGTH"
                f"</CATEGORY><BASE-TYPE-SIZE>{bits}</BASE-TYPE-SIZE>"
                f"<BASE-TYPE-ENCODING>{encoding}</BASE-TYPE-ENCODING></SW-BASE-TYPE>"
            )
    return out


def _transformers() -> str:
    techs = "".join(
        f"<TRANSFORMATION-TECHNOLOGY><SHORT-NAME>{profile}</SHORT-NAME><PROTOCOL>E2E</PROTOCOL>"
        "<TRANSFORMATION-DESCRIPTIONS><END-TO-END-TRANSFORMATION-DESCRIPTION>"
        f"<PROFILE-NAME>{profile}</PROFILE-NAME></END-TO-END-TRANSFORMATION-DESCRIPTION>"
        "</TRANSFORMATION-DESCRIPTIONS></TRANSFORMATION-TECHNOLOGY>"
        for profile in ("Profile4", "Profile5")
    )
    return (
        "<DATA-TRANSFORMATION-SET><SHORT-NAME>E2E</SHORT-NAME>"
        f"<TRANSFORMATION-TECHNOLOGYS>{techs}</TRANSFORMATION-TECHNOLOGYS></DATA-TRANSFORMATION-SET>"
    )


def render() -> str:
    """The whole ARXML document, one element per line (readable diffs)."""
    units = sorted({sig.unit for sig in _signals() if sig.unit})
    packages = [
        _package("Cluster", [_cluster()]),
        _package("CanFrame", [_frame(f) for f in FRAMES]),
        _package("ISignalIPdu", [_pdu(p) for p in _pdus()]),
        _package("ContainerIPdu", [_container(f) for f in FRAMES if f.container]),
        _package(
            "ISignal",
            [_isignal(s) for s in _signals()] + [_signal_group(p) for p in _pdus() if p.e2e],
        ),
        _package("Transformers", [_transformers()]),
        _package("SystemSignal", [_system_signal(s) for s in _signals()]),
        _package("CompuMethod", [_compu(s) for s in _signals()]),
        _package(
            "Unit",
            [
                f"<UNIT><SHORT-NAME>{_unit_name(u)}</SHORT-NAME><DISPLAY-NAME>{escape(u)}"
                "</DISPLAY-NAME></UNIT>"
                for u in units
            ],
        ),
        _package("SwBaseType", _base_types()),
    ]
    body = "".join(packages)
    for tag in (
        "<AR-PACKAGE>",
        "<CAN-FRAME>",
        "<CAN-FRAME-TRIGGERING>",
        "<PDU-TRIGGERING>",
        "<I-SIGNAL-I-PDU>",
        "<I-SIGNAL-TO-I-PDU-MAPPING>",
        "<I-SIGNAL>",
        "<I-SIGNAL-GROUP>",
        "<SYSTEM-SIGNAL>",
        "<COMPU-METHOD>",
        "<COMPU-SCALE>",
        "<UNIT>",
        "<SW-BASE-TYPE>",
        "<CONTAINER-I-PDU>",
        "<TRANSFORMATION-TECHNOLOGY>",
    ):
        body = body.replace(tag, "\n" + tag)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        "<!-- Generated by tools/gen_foreign_fd_arxml.py: the dct-hil foreign_fd example's "
        "vehicle CAN FD bus. -->\n"
        '<AUTOSAR xmlns="http://autosar.org/schema/r4.0" '
        'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
        'xsi:schemaLocation="http://autosar.org/schema/r4.0 AUTOSAR_4-3-0.xsd">\n'
        f"<AR-PACKAGES>{body}\n</AR-PACKAGES>\n</AUTOSAR>\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        current = TARGET.read_text(encoding="utf-8") if TARGET.is_file() else ""
        if current != text:
            print(f"{TARGET.relative_to(ROOT)} is stale: run python tools/gen_foreign_fd_arxml.py")
            return 1
        return 0
    TARGET.parent.mkdir(parents=True, exist_ok=True)
    TARGET.write_text(text, encoding="utf-8")
    print(f"{TARGET.relative_to(ROOT)}: written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
