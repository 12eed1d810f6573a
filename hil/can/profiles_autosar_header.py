"""AUTOSAR E2E profiles 4, 5, 6, 7 and 11 through the ``autosar-e2e`` package (its C code).

Each profile puts a header at a byte offset of the payload; the bench finds the offset from
where the database's CRC signal sits and checks that the counter signal (and the CRC's width
and byte order) are where the profile puts them, so a layout the profile cannot protect is one
:class:`~hil.errors.DbcError` line at load time, never a wrong CRC on the bus:

===========  =========================================================================  =======
profile      header at offset ``o`` (bytes; BE = big-endian)                            counter
===========  =========================================================================  =======
autosar_p04  length 16 BE, counter 16 BE, data ID 32 BE, CRC-32P4 BE (12 bytes)         0..65535
autosar_p05  CRC-16 (CCITT) little-endian, counter 8 (3 bytes)                          0..255
autosar_p06  CRC-16 BE, length 16 BE, counter 8 (5 bytes)                               0..255
autosar_p07  CRC-64 BE, length 32 BE, counter 32 BE, data ID 32 BE (20 bytes)           0..2³²-1
autosar_p11  CRC-8 SAE J1850, counter in the low nibble of the next byte (2 bytes)      0..14
===========  =========================================================================  =======

``autosar_p11_nibble`` is P11 with the data ID's high nibble in the counter byte's high nibble.
The length and data ID fields are fixed per message: the codec writes them
(:meth:`AutosarHeaderProfile.fixed_bits`) and the CRC covers them, so a receiver checking a
frame whose length or data ID field is wrong sees a wrong CRC.  The CRC itself is computed by
``e2e_pNN_protect`` on a copy of the payload (counter kept as it is), and read back.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from e2e.p04 import e2e_p04_protect
from e2e.p05 import e2e_p05_protect
from e2e.p06 import e2e_p06_protect
from e2e.p07 import e2e_p07_protect
from e2e.p11 import E2E_P11_DATAID_BOTH, E2E_P11_DATAID_NIBBLE, e2e_p11_protect

from hil.can.e2e_base import BoundProfile, Bytes, CrcFunction, E2EMessageSpec, E2EProfile, crc_of
from hil.errors import DbcError

__all__ = ["PROFILES", "AutosarHeaderProfile", "HeaderLayout"]

Protect = Callable[..., None]


@dataclass(frozen=True)
class HeaderLayout:
    """Where a profile's header fields sit, in bytes from the header's offset."""

    crc_at: int
    crc_bytes: int
    crc_big_endian: bool
    counter_at: int
    counter_bits: int
    counter_big_endian: bool
    header_bytes: int
    fixed: tuple[tuple[int, int, str], ...] = ()
    """(first byte, byte count, name) of the fields the profile fixes (length, data ID)."""
    counter_modulo: int = 0
    data_id_bits: int = 16
    counter_shift: int = 0
    """The counter's first bit inside its byte (P11: 0, the low nibble)."""
    nibble_fixed: bool = False
    """P11 nibble mode: the counter byte's high nibble carries the data ID's high nibble."""


class AutosarHeaderProfile(BoundProfile):
    """One AUTOSAR profile with a header at an offset: ``protect`` is autosar-e2e's routine."""

    def __init__(self, name: str, layout: HeaderLayout, protect: Protect, **options: int) -> None:
        self.name = name
        self.layout = layout
        self.counter_modulo = layout.counter_modulo or 1 << layout.counter_bits
        self.counter_bits = layout.counter_bits
        self.crc_bits = 8 * layout.crc_bytes
        self.data_id_bits = layout.data_id_bits
        self.counter_from_signal = False
        self._protect = protect
        self._options = options

    def __repr__(self) -> str:
        return f"AutosarHeaderProfile({self.name!r})"

    def offset(self, spec: E2EMessageSpec) -> int:
        """The header's offset in the payload (from where the CRC signal sits)."""
        return spec.crc_byte - self.layout.crc_at

    def check(self, spec: E2EMessageSpec, data: Bytes, counter: int) -> bool:
        end = spec.crc_byte + spec.crc_bits // 8
        return len(data) >= end and self.compute(spec, data, counter) == crc_of(spec, data)

    def _verify(self, spec: E2EMessageSpec) -> int:
        lay, name = self.layout, self.name
        if spec.crc_bits != self.crc_bits:
            raise DbcError(
                f"E2E profile {name}: CRC signal {spec.crc_signal} must be {self.crc_bits} bits "
                f"(it is {spec.crc_bits} bits)"
            )
        if self.crc_bits > 8 and spec.crc_big_endian != lay.crc_big_endian:
            order = "big-endian (Motorola)" if lay.crc_big_endian else "little-endian (Intel)"
            raise DbcError(f"E2E profile {name}: CRC signal {spec.crc_signal} must be {order}")
        offset = self.offset(spec)
        if offset < 0:
            raise DbcError(
                f"E2E profile {name}: CRC signal {spec.crc_signal} must start at byte "
                f"{lay.crc_at} of the header or later (it is in byte {spec.crc_byte})"
            )
        if offset + lay.header_bytes > spec.length:
            raise DbcError(
                f"E2E profile {name}: the {lay.header_bytes}-byte header at byte {offset} does "
                f"not fit the message's {spec.length} bytes"
            )
        want_bit = 8 * (offset + lay.counter_at) + lay.counter_shift
        order_ok = lay.counter_bits <= 8 or spec.counter_big_endian == lay.counter_big_endian
        if spec.counter_bit != want_bit or spec.counter_bits != lay.counter_bits or not order_ok:
            order = ""
            if lay.counter_bits > 8:
                order = " big-endian" if lay.counter_big_endian else " little-endian"
            raise DbcError(
                f"E2E profile {name}: counter signal {spec.counter_signal} must be the "
                f"{lay.counter_bits}-bit{order} field at bit {want_bit} (byte "
                f"{offset + lay.counter_at}) (it is {spec.counter_bits} bits at bit "
                f"{spec.counter_bit})"
            )
        if not 0 <= spec.data_id < 1 << lay.data_id_bits:
            raise DbcError(
                f"E2E profile {name}: data ID 0x{spec.data_id:X} of the message with CRC signal "
                f"{spec.crc_signal} does not fit {lay.data_id_bits} bits"
            )
        return offset

    def fixed_bits(self, spec: E2EMessageSpec) -> tuple[int, int]:
        """(mask, bits) of the header fields the profile fixes, in the little-endian payload
        integer: what ``protect`` writes into them on an empty payload."""
        offset = self._verify(spec)
        lay = self.layout
        buf = bytearray(spec.length)
        self._run(buf, spec, offset)
        mask = 0
        for first, count, _ in lay.fixed:
            for i in range(offset + first, offset + first + count):
                mask |= 0xFF << (8 * i)
        if lay.nibble_fixed:
            mask |= 0xF0 << (8 * (offset + lay.counter_at))
        return mask, int.from_bytes(buf, "little") & mask

    def _run(self, buf: bytearray, spec: E2EMessageSpec, offset: int) -> None:
        self._protect(
            buf,
            spec.data_id,
            length=spec.length,
            offset=offset,
            increment_counter=False,
            **self._options,
        )

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        offset = self._verify(spec)
        protect, data_id, length, options = self._protect, spec.data_id, spec.length, self._options
        start, end = spec.crc_byte, spec.crc_byte + spec.crc_bits // 8

        def crc(data: Bytes, counter: int) -> int:
            buf = bytearray(data[:length])
            protect(buf, data_id, length=length, offset=offset, increment_counter=False, **options)
            return int.from_bytes(buf[start:end], "little")

        return crc


#: The profiles of this module, registered by :mod:`hil.can.e2e`.
PROFILES: tuple[E2EProfile, ...] = (
    AutosarHeaderProfile(
        "autosar_p04",
        HeaderLayout(
            crc_at=8,
            crc_bytes=4,
            crc_big_endian=True,
            counter_at=2,
            counter_bits=16,
            counter_big_endian=True,
            header_bytes=12,
            fixed=((0, 2, "length"), (4, 4, "data ID")),
            data_id_bits=32,
        ),
        e2e_p04_protect,
    ),
    AutosarHeaderProfile(
        "autosar_p05",
        HeaderLayout(
            crc_at=0,
            crc_bytes=2,
            crc_big_endian=False,
            counter_at=2,
            counter_bits=8,
            counter_big_endian=False,
            header_bytes=3,
        ),
        e2e_p05_protect,
    ),
    AutosarHeaderProfile(
        "autosar_p06",
        HeaderLayout(
            crc_at=0,
            crc_bytes=2,
            crc_big_endian=True,
            counter_at=4,
            counter_bits=8,
            counter_big_endian=False,
            header_bytes=5,
            fixed=((2, 2, "length"),),
        ),
        e2e_p06_protect,
    ),
    AutosarHeaderProfile(
        "autosar_p07",
        HeaderLayout(
            crc_at=0,
            crc_bytes=8,
            crc_big_endian=True,
            counter_at=12,
            counter_bits=32,
            counter_big_endian=True,
            header_bytes=20,
            fixed=((8, 4, "length"), (16, 4, "data ID")),
            data_id_bits=32,
        ),
        e2e_p07_protect,
    ),
    AutosarHeaderProfile(
        "autosar_p11",
        HeaderLayout(
            crc_at=0,
            crc_bytes=1,
            crc_big_endian=False,
            counter_at=1,
            counter_bits=4,
            counter_big_endian=False,
            header_bytes=2,
            counter_modulo=15,
        ),
        e2e_p11_protect,
        data_id_mode=E2E_P11_DATAID_BOTH,
    ),
    AutosarHeaderProfile(
        "autosar_p11_nibble",
        HeaderLayout(
            crc_at=0,
            crc_bytes=1,
            crc_big_endian=False,
            counter_at=1,
            counter_bits=4,
            counter_big_endian=False,
            header_bytes=2,
            counter_modulo=15,
            nibble_fixed=True,
        ),
        e2e_p11_protect,
        data_id_mode=E2E_P11_DATAID_NIBBLE,
    ),
)
