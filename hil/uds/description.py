"""The default diagnostic description: the DIDs the reference TCU serves and the bench names.

What CANoe reads from a CDD/ODX file, as plain data: every data identifier with its layout,
and a udsoncan :class:`~udsoncan.DidCodec` for it, so the server encodes and the tester decodes
with the same library code.  A numeric field is an unsigned or signed integer in big-endian
order (``struct`` format ``B``, ``H``, ``h``) with a scale and an offset: physical = raw x scale
+ offset.  The codec is the TCU description's (:class:`hil.description.codec.LayoutCodec`), and
the reference TCU's shipped description (``hil/tcu/tcu_description.yaml``, held to this table by
a test) declares the same DIDs; other TCUs declare theirs in their own description, so nothing
here binds the bench to the reference TCU.

The DIDs (all readable with 0x22 in every session; 0x0110 writable with 0x2E in the extended
session only):

======  ======================  ==========================================================
DID     name                    layout
======  ======================  ==========================================================
0xF195  software_version        16 ASCII characters (systemSupplierECUSoftwareVersionNumber)
0x0100  vehicle_speed           H, 0.01 km/h
0x0101  engine_speed            H, 1 rpm
0x0102  gear                    B actual, B target (0 N, 1-6, 7 R: the TCU_STATUS codes)
0x0103  clutch_temperatures     h clutch 1, h clutch 2, 0.1 degC
0x0104  clutch_kiss_points      H clutch 1, H clutch 2, 0.001 bar
0x0105  dtc_count               B: DTCs stored (failed since the last clear, not aged out)
0x0110  creep_torque            B, 1 Nm (calibration: launch creep torque, 0-100 Nm)
======  ======================  ==========================================================

The snapshot record 0x01 of every DTC (0x19 0x04) holds 0x0100, 0x0101, 0x0102 and 0x0103 as
they were at the DTC's first failure.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from udsoncan import AsciiCodec, DidCodec

from hil.description.codec import LayoutCodec
from hil.description.model import FieldKind, FieldLayout

__all__ = [
    "DIDS",
    "DID_BY_NAME",
    "SNAPSHOT_DIDS",
    "SNAPSHOT_RECORD",
    "DidDefinition",
    "Field",
    "FieldCodec",
    "did_config",
    "did_table_markdown",
    "field_layouts",
    "find_did",
]


@dataclass(frozen=True)
class Field:
    """One numeric field of a DID."""

    name: str
    fmt: str
    """``struct`` format character (big-endian): B, H, h, I, i, b."""
    scale: float = 1.0
    offset: float = 0.0
    unit: str = ""

    @property
    def size(self) -> int:
        return struct.calcsize(">" + self.fmt)


class FieldCodec(LayoutCodec):
    """The udsoncan codec of a row of :class:`Field`: the TCU description's
    :class:`~hil.description.codec.LayoutCodec` with the fields laid end to end.

    ``encode`` takes one physical value per field (or a mapping by field name), rounds to the
    resolution and saturates at the raw range; ``decode`` gives ``{field: physical value}``.
    """

    def __init__(self, fields: Sequence[Field]) -> None:
        super().__init__(field_layouts(fields))


def field_layouts(fields: Sequence[Field]) -> tuple[FieldLayout, ...]:
    """The description's layouts of ``fields``, laid end to end from bit 0."""
    layouts = []
    at = 0
    for f in fields:
        kind: FieldKind = "int" if f.fmt.islower() else "uint"
        layouts.append(
            FieldLayout(f.name, kind, f.fmt, bit_offset=at, scale=f.scale, offset=f.offset,
                        unit=f.unit or None)
        )  # fmt: skip
        at += 8 * f.size
    return tuple(layouts)


@dataclass(frozen=True)
class DidDefinition:
    did: int
    name: str
    fields: tuple[Field, ...] = ()
    """Numeric fields (empty for a text DID)."""
    text_length: int = 0
    """Length of an ASCII DID (0 for a numeric one)."""
    writable: bool = False
    minimum: float | None = None
    """Lowest value a write may set (of the first field)."""
    maximum: float | None = None
    description: str = ""

    def codec(self) -> DidCodec:
        if self.text_length:
            return AsciiCodec(self.text_length)
        return FieldCodec(self.fields)

    @property
    def size(self) -> int:
        return self.text_length or sum(f.size for f in self.fields)


_C = "clutch1"
_D = "clutch2"
DIDS: tuple[DidDefinition, ...] = (
    DidDefinition(
        0xF195, "software_version", text_length=16,
        description="systemSupplierECUSoftwareVersionNumber",
    ),
    DidDefinition(
        0x0100, "vehicle_speed", (Field("vehicle_speed", "H", 0.01, unit="km/h"),),
        description="vehicle speed the TCU uses",
    ),
    DidDefinition(
        0x0101, "engine_speed", (Field("engine_speed", "H", 1.0, unit="rpm"),),
        description="engine speed from ENG_1",
    ),
    DidDefinition(
        0x0102, "gear", (Field("actual", "B"), Field("target", "B")),
        description="gear actual and target (0 N, 1-6, 7 R)",
    ),
    DidDefinition(
        0x0103, "clutch_temperatures",
        (Field(_C, "h", 0.1, unit="degC"), Field(_D, "h", 0.1, unit="degC")),
        description="clutch temperatures from MECH_TEMPS",
    ),
    DidDefinition(
        0x0104, "clutch_kiss_points",
        (Field(_C, "H", 0.001, unit="bar"), Field(_D, "H", 0.001, unit="bar")),
        description="kiss-point pressures the clutch model uses",
    ),
    DidDefinition(
        0x0105, "dtc_count", (Field("dtc_count", "B"),),
        description="DTCs stored since the last clear",
    ),
    DidDefinition(
        0x0110, "creep_torque", (Field("creep_torque", "B", 1.0, unit="Nm"),),
        writable=True, minimum=0.0, maximum=100.0,
        description="calibration: creep torque in D with the brake released",
    ),
)  # fmt: skip

DID_BY_NAME: dict[str, DidDefinition] = {d.name: d for d in DIDS}
_DID_BY_NUMBER: dict[int, DidDefinition] = {d.did: d for d in DIDS}

SNAPSHOT_RECORD = 0x01
SNAPSHOT_DIDS: tuple[int, ...] = (0x0100, 0x0101, 0x0102, 0x0103)
"""The DIDs of snapshot record 0x01, in order."""


def find_did(key: int | str) -> DidDefinition | None:
    """A DID of the default description by number or name."""
    if isinstance(key, int):
        return _DID_BY_NUMBER.get(key)
    return DID_BY_NAME.get(key)


def did_config() -> dict[int, DidCodec]:
    """udsoncan's ``didconfig`` for every DID of the description."""
    return {d.did: d.codec() for d in DIDS}


def did_table_markdown() -> str:
    """The DID table of docs/howto/diagnostics.md (tests/uds/test_docs.py keeps it equal)."""
    lines = ["| DID | name | layout | access |", "|---|---|---|---|"]
    for d in DIDS:
        if d.text_length:
            layout = f"{d.text_length} ASCII characters"
        else:
            parts = []
            for f in d.fields:
                unit = f" {f.unit}" if f.unit else ""
                scale = f"{f.scale:g}{unit}" if f.scale != 1.0 or unit else "code"
                parts.append(f"{f.name}: {f.fmt} x {scale}")
            layout = "; ".join(parts)
        access = "read; write in the extended session" if d.writable else "read"
        if d.writable and d.minimum is not None and d.maximum is not None:
            access += f" ({d.minimum:g}-{d.maximum:g})"
        lines.append(f"| 0x{d.did:04X} | `{d.name}` | {layout} ({d.description}) | {access} |")
    return "\n".join(lines) + "\n"
