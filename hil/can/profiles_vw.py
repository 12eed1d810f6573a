"""VW-style E2E protection: CRC-8H2F (AUTOSAR profile 2) with a per-counter magic byte.

The layout used by VW MQB/MLB control messages (and by ``dbc/foreign/``):

* CRC-8H2F (AUTOSAR ``Crc_CalculateCRC8H2F``: poly 0x2F, init 0xFF, final XOR 0xFF, check value
  0xDF for ``"123456789"``) over every payload byte except the CRC byte, then over one more byte:
  the message's *DataIDList* entry for the frame's alive counter (AUTOSAR profile 2 calls the 16
  entries the DataIDList; VW tooling calls them magic bytes);
* a 4-bit alive counter counting 0..15 and wrapping (no reserved value).

Where the magic bytes live: a real VW DBC does not carry them (openpilot's opendbc, for example,
keeps them in code keyed by CAN ID), so this profile keeps them in :data:`VW_DATA_ID_LISTS`, keyed
by the message's data ID (the DBC attribute named by the map's ``e2e.data_id_attribute``; the
foreign example sets it to the CAN ID, as VW does).  The table holds the public MQB entries of
the messages the example uses plus example entries for its invented mechatronic messages.  A
DBC may carry the bytes itself, in a message string attribute (``DataIDList`` by default, the
map's ``e2e.data_id_list_attribute``: 16 hex bytes, one per counter value); those win over the
table, so a user's own VW-style DBC needs no code.  A message with neither is refused when its
DBC is loaded.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType

from hil.can.e2e_base import (
    BoundProfile,
    Bytes,
    CrcFunction,
    E2EMessageSpec,
    E2EProfile,
    make_crc8_table,
    table_crc8,
)
from hil.errors import DbcError

__all__ = [
    "PROFILES",
    "VW_DATA_ID_LISTS",
    "VW_PROFILE",
    "VwCrc8Profile",
    "crc8_h2f",
]

_H2F_TABLE = make_crc8_table(0x2F)


def crc8_h2f(data: Bytes, init: int = 0xFF) -> int:
    """CRC-8H2F of ``data`` (AUTOSAR ``Crc_CalculateCRC8H2F``): check value 0xDF."""
    return table_crc8(_H2F_TABLE, data, init)


def _table(hex_bytes: str) -> tuple[int, ...]:
    """16 magic bytes from hex text; a single byte stands for all 16 counter values."""
    values = tuple(bytes.fromhex(hex_bytes))
    return values if len(values) == 16 else values * 16


#: Data ID -> the 16 magic bytes (index = alive counter).
VW_DATA_ID_LISTS: Mapping[int, tuple[int, ...]] = MappingProxyType(
    {
        # Public VW MQB entries (as in opendbc), keyed by CAN ID.
        0x0A7: _table("D2 3D CD 28 4C 14 22 4B 24 AC FA 55 66 80 0D 6C"),  # Motor_11
        0x0AD: _table("3F 69 39 DC 94 F9 14 64 D8 6A 34 CE A2 55 B5 2C"),  # Getriebe_11
        0x0FD: _table("B4 EF F8 49 1E E5 C2 C0 97 19 3C C9 F1 98 D6 61"),  # ESP_21
        0x121: _table("E9 65 AE 6B 7B 35 E5 5F 4E C7 86 A2 BB DD EB B4"),  # Motor_20
        # dct-hil example entries for the example's own messages (not VW data).
        0x0A8: _table("5A 11 C3 7E 02 99 E4 38 6D B0 4F 27 8A F1 13 D6"),  # Getriebe_13
        0x1B8: _table("3C"),  # Waehlhebel_04
        0x0A0: _table("91 2E 47 DA 6B 05 F8 33 AC 70 1D E2 58 C9 84 3F"),  # Mech_Kupplung_Soll_01
        0x0A4: _table(
            "0B E7 72 4D B8 26 9F 61 D3 15 AA 3E C4 87 50 F9"
        ),  # Mech_Schaltstangen_Soll_01
        0x0D0: _table("66"),  # Mech_Drehzahlen_01
        0x0D4: _table("21 43 65 87 A9 CB ED 0F 12 34 56 78 9A BC DE F0"),  # Mech_Druecke_01
        0x0D8: _table("C7 1F 84 5B E0 39 72 AD 06 DB 48 93 2C F5 6E B1"),  # Mech_Schaltstangen_01
        0x0E0: _table("7D"),  # Mech_Temperaturen_01
        0x0E8: _table("E8 17 9C 40 B5 6A 03 DF 28 8D 51 F6 3B C0 74 09"),  # Mech_Messwerte_01
    }
)


class VwCrc8Profile(BoundProfile):
    """CRC-8H2F over the payload without its CRC byte, then the magic byte of the counter.

    ``data_id_lists`` maps a data ID to its 16 magic bytes (default :data:`VW_DATA_ID_LISTS`);
    another instance with its own table can be registered under another ``name``.
    """

    counter_modulo = 16
    counter_bits = 4

    def __init__(
        self,
        name: str = "vw_crc8_h2f",
        data_id_lists: Mapping[int, Sequence[int]] = VW_DATA_ID_LISTS,
    ) -> None:
        for data_id, magic in data_id_lists.items():
            if len(magic) != 16 or not all(0 <= int(b) <= 0xFF for b in magic):
                raise ValueError(f"data ID 0x{data_id:X}: the DataIDList needs 16 bytes 0..255")
        self.name = name
        self.data_id_lists: Mapping[int, tuple[int, ...]] = MappingProxyType(
            {int(k): tuple(int(b) for b in v) for k, v in data_id_lists.items()}
        )

    def __repr__(self) -> str:
        return f"VwCrc8Profile({self.name!r}, {len(self.data_id_lists)} data IDs)"

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        magic = spec.data_id_list or self.data_id_lists.get(spec.data_id)
        if not magic:
            raise DbcError(
                f"E2E profile {self.name}: no DataIDList (16 magic bytes) for data ID "
                f"0x{spec.data_id:X} of the message with CRC signal {spec.crc_signal}"
            )
        table = _H2F_TABLE
        skip = spec.crc_byte

        def crc(data: Bytes, counter: int) -> int:
            value = 0xFF
            for i, byte in enumerate(data):
                if i != skip:
                    value = table[value ^ byte]
            return table[value ^ magic[counter & 0x0F]] ^ 0xFF

        if skip != 0:
            return crc

        def crc_first_byte(data: Bytes, counter: int) -> int:
            value = 0xFF
            for byte in data[1:]:
                value = table[value ^ byte]
            return table[value ^ magic[counter & 0x0F]] ^ 0xFF

        return crc_first_byte


VW_PROFILE = VwCrc8Profile()
#: The profiles of this module, registered by :mod:`hil.can.e2e`.
PROFILES: tuple[E2EProfile, ...] = (VW_PROFILE,)
