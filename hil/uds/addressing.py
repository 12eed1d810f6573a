"""Where diagnostics live on the bus: the UDS addressing of one TCU.

The default is a contract (DESIGN.md): the ``vehicle`` bus, 11-bit normal addressing, physical
request 0x7E1, response 0x7E9, functional request 0x7DF, every frame padded to 8 bytes.  A
signal map, a TCU map or a scenario may change any of it with a ``diagnostics:`` mapping of the
same keys (:func:`parse_addressing`), or switch diagnostics off with ``diagnostics: none``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

__all__ = [
    "ADDRESSING_KEYS",
    "DEFAULT_ADDRESSING",
    "UdsAddressing",
    "functional_too_long",
    "parse_addressing",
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


ADDRESSING_KEYS = ("bus", "request_id", "response_id", "functional_id", "extended_id", "padding")


def parse_addressing(
    raw: Any, base: UdsAddressing | None = DEFAULT_ADDRESSING
) -> UdsAddressing | None:
    """A ``diagnostics:`` value: ``none``/``false`` (no diagnostics) or a mapping of
    :data:`ADDRESSING_KEYS` overriding ``base``.  Raises ValueError with a one-line reason
    (callers add the file and the key)."""
    if raw is None or raw is False or (isinstance(raw, str) and raw.lower() in ("none", "off")):
        return None
    if not isinstance(raw, Mapping):
        raise ValueError(f"expected a mapping of {', '.join(ADDRESSING_KEYS)} or 'none'")
    unknown = sorted(str(k) for k in raw if k not in ADDRESSING_KEYS)
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r} (expected {', '.join(ADDRESSING_KEYS)})")
    result = base if base is not None else DEFAULT_ADDRESSING
    extended = raw.get("extended_id", result.extended_id)
    if not isinstance(extended, bool):
        raise ValueError(f"extended_id: expected true or false, got {extended!r}")
    limit = 0x1FFFFFFF if extended else 0x7FF
    changes: dict[str, Any] = {"extended_id": extended}
    if "bus" in raw:
        if not isinstance(raw["bus"], str) or not raw["bus"]:
            raise ValueError(f"bus: expected a bus name, got {raw['bus']!r}")
        changes["bus"] = raw["bus"]
    for key in ("request_id", "response_id", "functional_id"):
        value = raw.get(key, getattr(result, key))
        value = _int(value, key)
        if not 0 <= value <= limit:
            raise ValueError(f"{key}: 0x{value:X} is not a {'29' if extended else '11'}-bit id")
        changes[key] = value
    if "padding" in raw:
        pad = raw["padding"]
        if pad is None or pad is False:
            changes["padding"] = None
        else:
            pad = _int(pad, "padding")
            if not 0 <= pad <= 0xFF:
                raise ValueError(f"padding: expected a byte (0-255) or none, got {pad}")
            changes["padding"] = pad
    out = replace(result, **changes)
    if len(out.ids) != 3:
        raise ValueError("request_id, response_id and functional_id must be three different ids")
    return out


def _int(value: Any, key: str) -> int:
    if isinstance(value, bool):
        raise ValueError(f"{key}: expected an integer, got {value!r}")
    if isinstance(value, int):
        return value
    if isinstance(value, str):
        try:
            return int(value, 0)
        except ValueError:
            pass
    raise ValueError(f"{key}: expected an integer such as 0x7E1, got {value!r}")
