"""The E2E building blocks every protection profile is written against.

The payload type, the CRC function a profile binds for one message, the resolved
:class:`E2EMessageSpec`, the :class:`E2EProfile` protocol, the table-driven CRC-8 helpers and the
default profile (CRC-8 SAE J1850, AUTOSAR profile 1/2 style).  Why a module of its own: the
profile modules (:mod:`hil.can.profiles_autosar`, :mod:`hil.can.profiles_autosar_header`,
:mod:`hil.can.profiles_vw`) import only this, and :mod:`hil.can.e2e` imports them to fill its
registry, so imports flow one way (base <- profiles <- e2e) and no module is ever imported
half-initialised.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from e2e.crc import calculate_crc8 as _c_crc8

__all__ = [
    "BoundProfile",
    "Bytes",
    "Crc8SaeJ1850Profile",
    "CrcFunction",
    "E2EMessageSpec",
    "E2EProfile",
    "crc8_sae_j1850",
    "crc_of",
    "make_crc8_table",
    "table_crc8",
]

Bytes = bytes | bytearray | memoryview
_crc8: Callable[[Bytes, int, bool], int] = _c_crc8  # type: ignore[assignment]
"""autosar-e2e's C ``Crc_CalculateCRC8`` (its stub says bytes; it reads any bytes-like object,
which tests/can/test_e2e.py checks)."""
#: A CRC bound to one message: (payload, counter) -> CRC byte.
CrcFunction = Callable[[Bytes, int], int]


def make_crc8_table(poly: int) -> tuple[int, ...]:
    """The 256-entry lookup table of a non-reflected CRC-8 with generator ``poly``."""
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_J1850_TABLE = make_crc8_table(0x1D)


def table_crc8(table: tuple[int, ...], data: Bytes, init: int = 0xFF) -> int:
    """A table-driven CRC-8 with final XOR 0xFF (the AUTOSAR CRC-8 routines)."""
    crc = init & 0xFF
    for byte in data:
        crc = table[crc ^ byte]
    return crc ^ 0xFF


def crc8_sae_j1850(data: Bytes, init: int = 0xFF) -> int:
    """CRC-8 SAE J1850 of ``data`` (AUTOSAR ``Crc_CalculateCRC8``): check value 0x4B."""
    return table_crc8(_J1850_TABLE, data, init)


@dataclass(frozen=True)
class E2EMessageSpec:
    """The protection of one message, resolved from the DBC by :class:`~hil.can.codec.BusDatabase`.

    ``counter_modulo`` is the number of counter values in use (15: the counter runs 0..14).
    ``crc_byte`` is the payload byte holding the CRC; ``profile`` names the registry entry.
    """

    crc_signal: str | None
    """None: a counter-only message (no CRC; the counter is still supervised)."""
    counter_signal: str
    data_id: int
    counter_modulo: int
    crc_byte: int = 0
    profile: str = "crc8_sae_j1850"
    data_id_list: tuple[int, ...] = ()
    """The 16 per-counter magic bytes from the map or the DBC (empty: none given there)."""
    counter_bit: int = 8
    """Position of the counter's LSB in the payload, as a little-endian bit index (byte * 8 +
    bit); profiles with a fixed layout (AUTOSAR P01/P02) check it."""
    counter_bits: int = 4
    crc_bits: int = 8
    """Width of the CRC signal (8, 16, 32 or 64 bits, whole bytes from ``crc_byte`` on)."""
    crc_big_endian: bool = False
    """The CRC signal's byte order (AUTOSAR P04, P06 and P07 send theirs big-endian)."""
    counter_big_endian: bool = False
    length: int = 0
    """The message's payload length in bytes (profiles with a length field write it)."""

    @property
    def counter_only(self) -> bool:
        return self.crc_signal is None


class E2EProfile(Protocol):
    """What a protection scheme provides; registered under :attr:`name`.

    A profile may also have ``crc_bits`` (the CRC signal's width, 8 when absent),
    ``data_id_bits`` (16 when absent) and ``fixed_bits(spec) -> (mask, bits)``: header fields
    the profile fixes (AUTOSAR P04's length and data ID), as a mask and their bits in the
    little-endian payload integer; the codec writes them before the CRC is computed.
    """

    name: str
    #: Number of alive-counter values in use (the counter wraps from modulo-1 to 0).
    counter_modulo: int
    #: Minimum width of the counter signal in bits.
    counter_bits: int

    def compute(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> int:
        """The CRC for payload ``data`` (whose CRC bytes are ignored) sent with ``counter``:
        the CRC's bytes as they stand in the payload, read as a little-endian integer (for an
        8-bit CRC, the CRC byte)."""
        ...

    def check(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> bool:
        """Whether the CRC of ``data`` is right for its payload and ``counter``."""
        ...

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        """``compute`` for one message, with whatever can be precomputed done once (the codec
        calls it per frame); :class:`~hil.errors.DbcError` when the message's layout does not
        fit the profile."""
        ...


class BoundProfile:
    """:meth:`compute` and :meth:`check` written once over the profile's own :meth:`bind` (the
    concrete profiles derive from this; :class:`E2EProfile` is the interface the codec and the
    supervision see).  ``check`` compares the one CRC byte; a profile with a wider CRC
    overrides it."""

    name: str

    def compute(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> int:
        return self.bind(spec)(data, counter)

    def check(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> bool:
        return (
            len(data) > spec.crc_byte and self.compute(spec, data, counter) == data[spec.crc_byte]
        )

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        raise NotImplementedError


class Crc8SaeJ1850Profile(BoundProfile):
    """AUTOSAR-style profile: CRC-8 SAE J1850 over the 16-bit data ID (low byte first) and the
    payload without its CRC byte; 4-bit alive counter 0..14."""

    name = "crc8_sae_j1850"
    counter_modulo = 15
    counter_bits = 4
    counter_from_signal = True
    """The counter may be wider than 4 bits: it then counts 0..2**width - 2 (top value reserved,
    as 15 is for a 4-bit counter)."""

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        # The counter is inside the payload bytes already, so it needs no separate treatment.
        # The CRC runs in autosar-e2e's C routine (AUTOSAR Crc_CalculateCRC8, continued from
        # the data ID's CRC: start_value is the previous call's result); crc8_sae_j1850 above
        # is the pure-Python reference the tests hold it to.
        data_id = spec.data_id
        after_id = _crc8(bytes([data_id & 0xFF, (data_id >> 8) & 0xFF]), 0xFF, True)
        skip = spec.crc_byte

        if skip == 0:

            def crc_first_byte(data: Bytes, counter: int) -> int:
                return _crc8(data[1:], after_id, False)

            return crc_first_byte

        def crc_any_byte(data: Bytes, counter: int) -> int:
            head = _crc8(data[:skip], after_id, False)
            return _crc8(data[skip + 1 :], head, False)

        return crc_any_byte


def crc_of(spec: E2EMessageSpec, data: Bytes) -> int:
    """The CRC a payload carries, as :meth:`E2EProfile.compute` gives it."""
    start = spec.crc_byte
    return int.from_bytes(bytes(data[start : start + spec.crc_bits // 8]), "little")
