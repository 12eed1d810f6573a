"""Straight-line packers and unpackers, generated per message and per choice of signals.

:meth:`MessageCodec.encode <hil.can.codec.MessageCodec.encode>` and :meth:`~hil.can.codec.
MessageCodec.decode` walk the message's compiled signal tuples and take physical values from a
dict: that is the reference, and it stays the code every other path is checked against.  The
bench and the reference TCU send and receive every periodic frame of a run, always the same
signals of the same messages, so they bind a packer or an unpacker once per message instead:
Python source with each signal's shift, mask, scale and offset written in as constants, one
function per (message, selection of signals), compiled with :func:`compile` when the map is
bound.  Per frame it does the arithmetic of the reference and nothing else: no loop over
tuples, no dict, no lookup by name, and the signals the caller does not give are folded into
one constant (their start values) at bind time.

The arithmetic is the reference's, expression for expression, so the bytes and floats are the
same (``tests/can/test_codegen.py`` checks every message of the default and foreign DBCs and
a Motorola/signed test DBC against ``encode``/``decode``, with Hypothesis).  Messages the
reference packs through cantools (multiplexed, IEEE floats) or with inverted signals get a
packer that calls ``encode`` with a dict, and an unpacker that calls ``decode``: the same
values, at the old speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hil.can.codec import MessageCodec, SignalLayout

__all__ = ["Packer", "Unpacker", "bind_packer", "bind_unpacker", "named_or_bound"]

Packer = Callable[..., bytes]
"""``pack(values, counter, corrupt_crc=False) -> payload``: ``values`` in the bound order."""
Unpacker = Callable[[bytes | bytearray], tuple[float | None, ...]]
"""``unpack(payload) -> values`` in the bound order (None: a multiplexed signal not on the page
received); ``payload`` must be exactly the message's length (supervision checks the DLC)."""

_NAN = math.nan
_INFS = (math.inf, -math.inf)


def bind_packer(
    codec: MessageCodec, names: Sequence[str], *, nonfinite_as_error: bool = False
) -> Packer:
    """A function packing the physical values of ``names`` (that order) into a payload.

    Same result as ``codec.encode(dict(zip(names, values)), counter, corrupt_crc=...)``; a
    value None is a missing signal (its start value), and a name given twice counts once, the
    last (as in a dict).  With ``nonfinite_as_error`` an infinite value is sent like NaN (the
    signal's Error raw value) instead of saturating: a TCU output that has no finite value.
    The E2E counter and CRC signals are filled in from ``counter`` whatever ``values`` say.
    ``ValueError`` for a name the message does not have.
    """
    _check_names(codec, names)
    if codec.uses_cantools or codec.inverted:
        return _packer_via_encode(codec, tuple(names), nonfinite_as_error)
    return _generated_packer(codec, tuple(names), nonfinite_as_error)


def bind_unpacker(codec: MessageCodec, names: Sequence[str]) -> Unpacker:
    """A function giving the physical values of ``names`` (that order) of a payload: what
    ``codec.decode(payload)`` gives for them (NaN for a reserved raw value)."""
    _check_names(codec, names)
    if codec.uses_cantools:
        return _unpacker_via_decode(codec, tuple(names))
    return _generated_unpacker(codec, tuple(names))


def _check_names(codec: MessageCodec, names: Sequence[str]) -> None:
    unknown = [n for n in names if n not in codec.layouts]
    if unknown:
        raise ValueError(f"message {codec.name} has no signal {unknown[0]!r}")


# ---------------------------------------------------------------------- fallbacks
def _packer_via_encode(codec: MessageCodec, names: tuple[str, ...], nonfinite: bool) -> Packer:
    encode = codec.encode

    def pack(values: Sequence[float | None], counter: int, corrupt_crc: bool = False) -> bytes:
        given: dict[str, float] = {}
        for name, value in zip(names, values, strict=True):
            if value is None:
                given.pop(name, None)
            else:
                given[name] = _NAN if nonfinite and value in _INFS else value
        return encode(given, counter, corrupt_crc=corrupt_crc)

    return pack


def _unpacker_via_decode(codec: MessageCodec, names: tuple[str, ...]) -> Unpacker:
    decode = codec.decode

    def unpack(data: bytes | bytearray) -> tuple[float | None, ...]:
        values = decode(data)
        return tuple(values.get(name) for name in names)

    return unpack


# ---------------------------------------------------------------------- generated code
def _generated_packer(codec: MessageCodec, names: tuple[str, ...], nonfinite: bool) -> Packer:
    e2e = codec.e2e
    special = {e2e.crc_signal, e2e.counter_signal} if e2e is not None else set()
    last = {name: i for i, name in enumerate(names)}  # a name given twice: the last counts
    given = {name for name in last if name not in special}
    base_le = base_be = 0
    for lay in codec.layouts.values():
        if lay.name in special or lay.name in given:
            continue
        bits = (lay.init_raw & lay.mask) << lay.shift  # a missing signal: its start value
        if lay.big_endian:
            base_be |= bits
        else:
            base_le |= bits
    body = [f"acc = {base_le}", f"big = {base_be}"]
    constants: dict[str, object] = {"_named_or": named_or_bound, "_INFS": _INFS}
    for i, name in enumerate(names):
        if name in given and last[name] == i:
            body += _pack_signal(codec.layouts[name], i, nonfinite, constants)
    length = codec.length
    if e2e is not None:
        counter = codec.layouts[e2e.counter_signal]
        target = "big" if counter.big_endian else "acc"
        body.append(f"{target} |= (counter & {counter.mask}) << {counter.shift}")
    body.append(f"if big: acc |= int.from_bytes(big.to_bytes({length}, 'big'), 'little')")
    crc = codec.crc_function
    if crc is None:  # unprotected or counter-only
        body.append(f"return acc.to_bytes({length}, 'little')")
    else:
        constants["_crc"] = crc
        fixed_mask, fixed_bits, invert = codec.fixed_header
        if fixed_mask:  # header fields the profile fixes (length, data ID)
            body.append(f"acc = (acc & {~fixed_mask}) | {fixed_bits}")
        body += [
            f"crc = _crc(acc.to_bytes({length}, 'little'), counter)",
            f"if corrupt_crc: crc ^= {invert}",
            f"return (acc | (crc << {8 * e2e.crc_byte})).to_bytes({length}, 'little')",  # type: ignore[union-attr]
        ]
    source = "def pack(values, counter, corrupt_crc=False):\n" + _indent(body)
    return _compile(source, "pack", constants, codec)  # type: ignore[return-value]


def _pack_signal(
    lay: SignalLayout, i: int, nonfinite: bool, constants: dict[str, object]
) -> list[str]:
    """The lines that put ``values[i]`` into ``acc`` (or ``big``): the reference's rules."""
    hi, lo = lay.raw_hi, lay.raw_lo
    if lay.named_outside:
        constants[f"_named{i}"] = lay.named_outside
        hi_raw, lo_raw = f"_named_or(r, _named{i}, {hi})", f"_named_or(r, _named{i}, {lo})"
    else:
        hi_raw, lo_raw = str(hi), str(lo)
    if nonfinite:  # only where the value saturates: the common path pays nothing
        hi_raw = f"{lay.nan_raw} if v in _INFS else {hi_raw}"
        lo_raw = f"{lay.nan_raw} if v in _INFS else {lo_raw}"
    target = "big" if lay.big_endian else "acc"
    return [
        f"v = values[{i}]  # {lay.name}",
        "if v is None:",
        f"    raw = {lay.init_raw}",
        "elif v != v:",
        f"    raw = {lay.nan_raw}",
        "else:",
        f"    r = (v - {lay.offset!r}) / {lay.scale!r}",
        f"    if r >= {hi}:",
        f"        raw = {hi_raw}",
        f"    elif r <= {lo}:",
        f"        raw = {lo_raw}",
        "    else:",
        "        raw = round(r)",
        f"{target} |= (raw & {lay.mask}) << {lay.shift}",
    ]


def _generated_unpacker(codec: MessageCodec, names: tuple[str, ...]) -> Unpacker:
    layouts = [codec.layouts[name] for name in names]
    body = []
    if codec.frame_length != codec.length:  # an FD frame padded to the next FD length
        body.append(f"data = data[:{codec.length}]")
    if any(not lay.big_endian for lay in layouts):
        body.append("x = int.from_bytes(data, 'little')")
    if any(lay.big_endian for lay in layouts):
        body.append("xb = int.from_bytes(data, 'big')")
    for i, lay in enumerate(layouts):
        source = "xb" if lay.big_endian else "x"
        body.append(f"r = ({source} >> {lay.shift}) & {lay.mask}  # {lay.name}")
        if lay.signed:
            body.append(f"if r & {1 << (lay.length - 1)}: r -= {lay.mask + 1}")
        value = f"r * {lay.scale!r} + {lay.offset!r}"
        if lay.reserved:
            reserved = ", ".join(str(raw) for raw in sorted(lay.reserved))
            value = f"_NAN if r in {{{reserved}}} else {value}"
        body.append(f"v{i} = {value}")
    body.append("return (" + "".join(f"v{i}, " for i in range(len(layouts))) + ")")
    source = "def unpack(data):\n" + _indent(body)
    return _compile(source, "unpack", {"_NAN": _NAN}, codec)  # type: ignore[return-value]


def named_or_bound(r: float, named: frozenset[int], bound: int) -> int:
    """``r`` itself when it is (to rounding) a raw value the value table names outside the
    signal's range (an SNA sent on purpose), else the saturation ``bound``."""
    if r != r or r in _INFS:
        return bound
    n = round(r)
    return n if n in named and abs(r - n) < 1e-6 else bound


def _indent(lines: list[str]) -> str:
    return "".join(f"    {line}\n" for line in lines)


def _compile(source: str, name: str, constants: dict[str, object], codec: MessageCodec) -> object:
    namespace = dict(constants)
    code = compile(source, f"<{name} of {codec.name}>", "exec")
    exec(code, namespace)  # the source is generated above from the compiled DBC only
    function = namespace[name]
    function.__doc__ = f"Generated {name} of message {codec.name} (hil.can.codegen).\n\n{source}"
    return function
