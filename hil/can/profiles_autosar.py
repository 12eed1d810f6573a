"""AUTOSAR E2E profiles 1 and 2 through the ``autosar-e2e`` package (its C implementation).

* ``autosar_p01`` (and ``autosar_p01_alt``, ``autosar_p01_low`` for the other data ID modes):
  CRC-8 SAE J1850 over the data ID and the payload; the CRC in the byte the DBC's CRC signal
  occupies, the 4-bit counter (0..14) in the low nibble of the byte after it.
* ``autosar_p02``: CRC-8H2F over the payload and the DataIDList entry of the counter; CRC in
  byte 0, the 4-bit counter (0..15) in the low nibble of byte 1.  The 16 bytes come from the
  map's ``data_id_list`` or the DBC attribute the map's ``data_id_list_attribute`` names.

The layouts are fixed by the profiles, so binding a message whose counter is elsewhere is a
:class:`~hil.errors.DbcError` naming the message's CRC signal.  ``vw_crc8_h2f`` is the same
arithmetic as ``autosar_p02`` in the bench's own faster routine (the tests check that).
``crc8_sae_j1850`` is *not* P01: AUTOSAR P01 chains ``Crc_CalculateCRC8`` with start value 0xFF
as a "not first" call (a register starting at 0x00) and inverts the result; an ECU that
implements P01 needs ``autosar_p01``.
"""

from __future__ import annotations

from e2e.p01 import (
    E2E_P01_DATAID_ALT,
    E2E_P01_DATAID_BOTH,
    E2E_P01_DATAID_LOW,
    e2e_p01_protect,
)
from e2e.p02 import e2e_p02_protect

from hil.can.e2e_base import BoundProfile, Bytes, CrcFunction, E2EMessageSpec, E2EProfile
from hil.errors import DbcError

__all__ = ["PROFILES", "AutosarP01Profile", "AutosarP02Profile"]


def _check_nibble_after_crc(name: str, spec: E2EMessageSpec, crc_byte: int) -> None:
    if spec.crc_byte != crc_byte and crc_byte >= 0:
        raise DbcError(
            f"E2E profile {name}: CRC signal {spec.crc_signal} must be in byte {crc_byte} "
            f"(it is in byte {spec.crc_byte})"
        )
    if spec.counter_bit != 8 * (spec.crc_byte + 1) or spec.counter_bits != 4:
        raise DbcError(
            f"E2E profile {name}: counter signal {spec.counter_signal} must be the low nibble of "
            f"byte {spec.crc_byte + 1}, right after the CRC (it is {spec.counter_bits} bits at "
            f"bit {spec.counter_bit})"
        )


class AutosarP01Profile(BoundProfile):
    """AUTOSAR profile 1 (``e2e.p01``), one instance per data ID mode."""

    counter_modulo = 15
    counter_bits = 4

    def __init__(self, name: str, data_id_mode: int) -> None:
        self.name = name
        self.data_id_mode = data_id_mode

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        _check_nibble_after_crc(self.name, spec, -1)
        data_id, mode, offset = spec.data_id, self.data_id_mode, spec.crc_byte

        def crc(data: Bytes, counter: int) -> int:
            buf = bytearray(data)
            e2e_p01_protect(buf, data_id, data_id_mode=mode, offset=offset, increment_counter=False)
            return buf[offset]

        return crc


class AutosarP02Profile(BoundProfile):
    """AUTOSAR profile 2 (``e2e.p02``): the DataIDList entry of the counter in the CRC."""

    name = "autosar_p02"
    counter_modulo = 16
    counter_bits = 4

    def bind(self, spec: E2EMessageSpec) -> CrcFunction:
        _check_nibble_after_crc(self.name, spec, 0)
        if len(spec.data_id_list) != 16:
            raise DbcError(
                f"E2E profile {self.name}: no DataIDList (16 bytes) for the message with CRC "
                f"signal {spec.crc_signal}: give e2e.data_id_list in the map or the DBC attribute"
            )
        listed = bytes(spec.data_id_list)

        def crc(data: Bytes, counter: int) -> int:
            buf = bytearray(data)
            e2e_p02_protect(buf, listed, increment_counter=False)
            return buf[0]

        return crc


_P01_MODES: tuple[tuple[str, int], ...] = (
    ("autosar_p01", E2E_P01_DATAID_BOTH),
    ("autosar_p01_alt", E2E_P01_DATAID_ALT),
    ("autosar_p01_low", E2E_P01_DATAID_LOW),
)
#: The profiles of this module, registered by :mod:`hil.can.e2e`.
PROFILES: tuple[E2EProfile, ...] = (
    *(AutosarP01Profile(name, mode) for name, mode in _P01_MODES),
    AutosarP02Profile(),
)
