"""Where diagnostics live on the bus: the UDS addressing of one TCU.

The default is a contract (DESIGN.md): the ``vehicle`` bus, 11-bit normal addressing, physical
request 0x7E1, response 0x7E9, functional request 0x7DF, every frame padded to 8 bytes.  A
signal map, a TCU map or a scenario may change any of it with a ``diagnostics:`` mapping of the
same keys, or switch diagnostics off with ``diagnostics: none`` (the keys are declared and read
by :mod:`hil.config.blocks`: ``ADDRESSING``, ``read_addressing``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "DEFAULT_ADDRESSING",
    "UdsAddressing",
    "functional_too_long",
]


@dataclass(frozen=True)
class UdsAddressing:
    """ISO-TP normal addressing of one diagnostic server (ids are CAN arbitration ids)."""

    bus: str = "vehicle"
    request_id: int = 0x7E1
    response_id: int = 0x7E9
    functional_id: int = 0x7DF
    extended_id: bool = False
    """29-bit ids (normal addressing with 29-bit identifiers) instead of 11-bit ones."""
    padding: int | None = 0xCC
    """Fill byte of short frames (None: frames as short as their data)."""
    dlc: int = 8

    def describe(self) -> str:
        width = 8 if self.extended_id else 3
        return (
            f"bus {self.bus!r}, request 0x{self.request_id:0{width}X}, response "
            f"0x{self.response_id:0{width}X}, functional 0x{self.functional_id:0{width}X}"
        )

    @property
    def single_frame_max(self) -> int:
        """The longest PDU one ISO-TP single frame carries (7 bytes in 8-byte frames; CAN FD
        frames spend a second byte on the length).  A functional request must fit: ISO
        15765-2 has no flow control for functional addressing, so no segmented one."""
        return self.dlc - 1 if self.dlc <= 8 else self.dlc - 2

    @property
    def ids(self) -> frozenset[int]:
        return frozenset({self.request_id, self.response_id, self.functional_id})


DEFAULT_ADDRESSING = UdsAddressing()


def functional_too_long(length: int, addressing: UdsAddressing = DEFAULT_ADDRESSING) -> str:
    """Why a functional request of ``length`` bytes cannot be sent (one line)."""
    return (
        f"a functional request must fit one single frame ({addressing.single_frame_max} bytes "
        f"in {addressing.dlc}-byte frames; ISO 15765-2 allows no segmented functional request), "
        f"this one has {length} bytes"
    )
