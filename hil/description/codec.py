"""One udsoncan DID codec for every layout a TCU description can declare.

A DID's data is a row of fields, each at a bit position counted from the most significant bit
of the first byte (ISO 14229 bit order, MSB first): unsigned and signed big-endian integers of
1, 2 or 4 bytes (physical = raw x scale + offset), ASCII strings of a fixed length, and bit
fields of 1-32 bits (unsigned, scaled the same way).  :class:`LayoutCodec` is a
:class:`udsoncan.DidCodec`, so the reference TCU's server encodes, and the bench's tester
decodes, through udsoncan's own ``didconfig`` machinery with the same code.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from udsoncan import DidCodec

if TYPE_CHECKING:
    from hil.description.model import FieldLayout

__all__ = ["INTEGER_FORMATS", "LayoutCodec", "raw_range"]

INTEGER_FORMATS: Mapping[str, tuple[str, int]] = {
    "uint8": ("B", 8),
    "uint16": ("H", 16),
    "uint32": ("I", 32),
    "int8": ("b", 8),
    "int16": ("h", 16),
    "int32": ("i", 32),
}
"""A description's integer ``type:`` -> (``struct`` format character, bits)."""


def raw_range(field: FieldLayout) -> tuple[int, int]:
    """The lowest and highest raw value a numeric field holds."""
    bits = field.bits
    if field.kind == "int":
        return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    return 0, (1 << bits) - 1


class LayoutCodec(DidCodec):
    """Physical values in, DID bytes out, and back, for a row of :class:`FieldLayout`.

    ``encode`` takes one value per field in order (or one mapping by field name): a number
    for a numeric field, rounded to the resolution and saturated at the raw range; a string
    for an ASCII field, padded with spaces or cut to its length.  ``decode`` gives
    ``{field name: value}`` (a float, or the string of an ASCII field).
    """

    def __init__(self, fields: Sequence[FieldLayout]) -> None:
        super().__init__()
        self.fields = tuple(fields)
        end = max((f.bit_offset + f.bits for f in self.fields), default=0)
        self._size = (end + 7) // 8

    def __len__(self) -> int:
        return self._size

    def encode(self, *values: object) -> bytes:
        if len(values) == 1 and isinstance(values[0], Mapping):
            mapping = values[0]
            values = tuple(mapping[f.name] for f in self.fields)
        if len(values) != len(self.fields):
            raise ValueError(f"expected {len(self.fields)} values, got {len(values)}")
        total = self._size * 8
        word = 0
        for f, value in zip(self.fields, values, strict=True):
            if f.kind == "ascii":
                text = str(value).encode("ascii", errors="replace")[: f.bytes]
                raw = int.from_bytes(text.ljust(f.bytes, b" "), "big")
            else:
                number = float(value)  # type: ignore[arg-type]
                raw = 0 if math.isnan(number) else round((number - f.offset) / f.scale)
                lo, hi = raw_range(f)
                raw = min(max(raw, lo), hi) & ((1 << f.bits) - 1)
            word |= raw << (total - f.bit_offset - f.bits)
        return word.to_bytes(self._size, "big")

    def decode(self, did_payload: bytes) -> dict[str, float | str]:
        data = bytes(did_payload)
        if len(data) < self._size:
            raise ValueError(f"expected {self._size} bytes, got {len(data)}")
        total = self._size * 8
        word = int.from_bytes(data[: self._size], "big")
        out: dict[str, float | str] = {}
        for f in self.fields:
            raw = (word >> (total - f.bit_offset - f.bits)) & ((1 << f.bits) - 1)
            if f.kind == "ascii":
                out[f.name] = raw.to_bytes(f.bytes, "big").decode("ascii", errors="replace")
                continue
            if f.kind == "int" and raw >= 1 << (f.bits - 1):
                raw -= 1 << f.bits
            out[f.name] = raw * f.scale + f.offset
        return out
