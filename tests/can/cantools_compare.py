"""The compiled codec held to cantools, message by message, bit for bit.

:func:`compare_database` loads a DBC twice, with cantools (the reference) and with
:class:`hil.can.codec.BusDatabase`, and for every message the codec compiles checks:

* encode: the codec's payload equals cantools' ``encode(..., strict=False)`` for values
  cantools and the codec agree on -- every raw value of the signal's saturation range
  ``[raw_lo, raw_hi]`` (its ends and random ones between), every value the value table names
  (an ``SNA`` outside [min, max] included: it is sent as it is), and no reserved raw value
  *inside* [min, max] (the codec never saturates onto an Init/Error value; NaN sends those);
* decode: random payloads and payloads holding each named raw value decode to cantools'
  ``decode(decode_choices=False)`` floats, except reserved raw values, which give NaN;
* NaN: a NaN encodes a raw value that decodes back to NaN when the signal has a reserved value,
  else the signal's start value;
* the generated packers and unpackers (:mod:`hil.can.codegen`) give what encode / decode give.

Each difference is one line naming the file, message, signal and values.  Run it on a folder of
databases (DBC, ARXML, KCD, SYM; for instance cantools' own ``tests/files/dbc`` from its source
distribution; container PDUs are left out, cantools packs them from contained PDUs)::

    python -m tests.can.cantools_compare DIR [DIR ...]

and ``tests/can/test_cantools_compare.py`` runs it on the DBCs kept in
``tests/can/files/cantools/dbc``.
"""

from __future__ import annotations

import math
import random
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

import cantools
from cantools.database.can import Message as CantoolsMessage
from cantools.database.can import Signal as CantoolsSignal

from hil.can.codec import RESERVED_NAMES, BusDatabase, MessageCodec, SignalLayout, normalise_label
from hil.errors import DbcError

__all__ = ["compare_database", "compare_message", "main"]

ROUNDS = 40
"""Random value sets and random payloads per message."""


def _bit_range(sig: CantoolsSignal) -> tuple[int, int]:
    if sig.is_signed:
        return -(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1
    return 0, (1 << sig.length) - 1


def _signed_raw(sig: CantoolsSignal, raw: int) -> int:
    """A value-table raw value as the signal's bits read it (a signed signal's table may
    name 254 for the pattern that decodes to -2)."""
    hi = _bit_range(sig)[1]
    if sig.is_signed and raw > hi:
        raw -= 1 << sig.length
    return raw


def _reserved(sig: CantoolsSignal) -> frozenset[int]:
    """The reserved raw values by the rule of :mod:`hil.can.codec` (written again here, so the
    comparison does not take the codec's word for it): entries the value table names with a
    reserved name, among the two highest raw values (of a signed signal: or bit patterns, -2
    and -1) or outside [min, max], on a signal of more than one bit, as the bits read them."""
    if sig.length < 2:
        return frozenset()
    lo, hi = _dbc_range(sig)
    top = _bit_range(sig)[1]
    out = set()
    for raw, label in (sig.choices or {}).items():
        r = _signed_raw(sig, int(raw))
        highest = r >= top - 1 or (sig.is_signed and r in (-2, -1))  # the highest patterns
        if normalise_label(label) in RESERVED_NAMES and (highest or not lo <= r <= hi):
            out.add(r)
    return frozenset(out)


def _pages(msg: CantoolsMessage) -> list[dict[str, int]]:
    """Multiplexer settings to try: one per page (every signal active at least once)."""
    if not msg.is_multiplexed():
        return [{}]
    muxes = [s for s in msg.signals if s.is_multiplexer]
    settings: list[dict[str, int]] = []
    for mux in muxes:
        ids = sorted(
            {i for s in msg.signals if s.multiplexer_signal == mux.name for i in s.multiplexer_ids}
        )
        for i in ids or [0]:
            settings.append({mux.name: i})
    # a cascaded multiplexer needs its own multiplexer set: try each first setting combined
    out = []
    for setting in settings:
        full = dict(setting)
        for mux in muxes:
            if mux.name not in full:
                full[mux.name] = 0
                if mux.multiplexer_ids:
                    full[mux.multiplexer_signal] = mux.multiplexer_ids[0]  # type: ignore[index]
        out.append(full)
    return out


def _active(msg: CantoolsMessage, page: Mapping[str, int]) -> list[CantoolsSignal]:
    active = []
    for sig in msg.signals:
        parent = sig.multiplexer_signal
        if parent is None or (parent in page and page[parent] in (sig.multiplexer_ids or ())):
            active.append(sig)
    return active


def _physical(sig: CantoolsSignal, raw: int) -> float:
    return float(raw) * float(sig.scale) + float(sig.offset)


def _exact(sig: CantoolsSignal, raw: int) -> bool:
    """The physical float of ``raw`` encodes back to ``raw`` (not so for 2**64 - 1: floats
    have 53 bits, and a value a float cannot hold is nothing to compare)."""
    return round((_physical(sig, raw) - float(sig.offset)) / float(sig.scale)) == raw


def _random_raw(sig: CantoolsSignal, lay: SignalLayout, rng: random.Random) -> int:
    """A raw value inside the DBC's [min, max] (and the bits), not a reserved one."""
    lo, hi = _dbc_range(sig)
    for _ in range(20):
        raw = rng.randint(lo, hi)
        if _exact(sig, raw) and raw not in _reserved(sig):
            return raw
    return lay.raw_lo


def _candidates(sig: CantoolsSignal, lay: SignalLayout, rng: random.Random) -> list[int]:
    """Raw values whose encoding the codec and cantools must agree on."""
    dbc_lo, dbc_hi = _dbc_range(sig)
    reserved = _reserved(sig)
    raws = {dbc_lo, dbc_hi, lay.raw_lo, lay.raw_hi} - (reserved & {dbc_lo, dbc_hi})
    raws.update(_random_raw(sig, lay, rng) for _ in range(4))
    for raw in sig.choices or {}:
        r = _signed_raw(sig, int(raw))
        lo, hi = _bit_range(sig)
        if not lo <= r <= hi:
            continue
        if r in reserved and dbc_lo <= r <= dbc_hi:
            continue  # saturation keeps off reserved values inside the range: NaN sends them
        raws.add(r)
    return sorted(r for r in raws if _exact(sig, r))


def _dbc_range(sig: CantoolsSignal) -> tuple[int, int]:
    lo, hi = _bit_range(sig)
    if sig.minimum is None or sig.maximum is None or sig.is_float:
        return lo, hi
    a = round((float(sig.minimum) - float(sig.offset)) / float(sig.scale))
    b = round((float(sig.maximum) - float(sig.offset)) / float(sig.scale))
    return max(lo, min(a, b)), min(hi, max(a, b))


def _value_sets(
    msg: CantoolsMessage, codec: MessageCodec, rng: random.Random
) -> Iterator[tuple[str, dict[str, float]]]:
    """(what is being tried, physical values of every active signal)."""
    for page in _pages(msg):
        active = _active(msg, page)
        plain = [s for s in active if not s.is_float and s.name not in page]
        floats = [s for s in active if s.is_float and s.name not in page]

        def base(
            page: Mapping[str, int] = page,
            plain: list[CantoolsSignal] = plain,
            floats: list[CantoolsSignal] = floats,
        ) -> dict[str, float]:
            values: dict[str, float] = {n: float(v) for n, v in page.items()}
            for s in plain:
                lay = codec.layouts[s.name]
                values[s.name] = _physical(s, _random_raw(s, lay, rng))
            for s in floats:
                values[s.name] = float(rng.randint(-1000, 1000)) / 8.0
            return values

        for _ in range(ROUNDS):
            yield "random values", base()
        for s in plain:
            for raw in _candidates(s, codec.layouts[s.name], rng):
                values = base()
                values[s.name] = _physical(s, raw)
                yield f"signal {s.name} raw {raw}", values


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def compare_message(
    path: Path, msg: CantoolsMessage, codec: MessageCodec, seed: int = 0
) -> list[str]:
    """Every difference between the codec and cantools for one message (empty: none)."""
    rng = random.Random(f"{path.name}:{msg.name}:{seed}")
    where = f"{path.name}: message {msg.name}"
    out: list[str] = []
    names = [s.name for s in msg.signals]
    pack = codec.packer(names)
    unpack = codec.unpacker(names)
    for what, values in _value_sets(msg, codec, rng):
        try:
            reference = bytes(msg.encode(values, padding=False, strict=False))
        except (cantools.database.EncodeError, KeyError):
            continue  # a page cantools cannot encode (nothing to compare)
        mine = codec.encode(values)
        if mine != reference:
            out.append(f"{where}: encode ({what}) gives {mine.hex()}, cantools {reference.hex()}")
            continue
        packed = pack([values.get(n) for n in names], 0)
        if packed != mine:
            out.append(f"{where}: packer ({what}) gives {packed.hex()}, encode {mine.hex()}")
    payloads = [bytes(rng.getrandbits(8) for _ in range(codec.length)) for _ in range(ROUNDS)]
    for page in _pages(msg):
        try:
            payloads.append(bytes(msg.encode(dict.fromkeys(page, 0) | page, strict=False)))
        except Exception:  # a page cantools cannot encode by itself: nothing to compare
            continue
    for payload in payloads:
        try:
            scaled = msg.decode(payload, decode_choices=False)
            raws = msg.decode(payload, decode_choices=False, scaling=False)
        except cantools.database.DecodeError:
            continue  # an undefined multiplexer value: the codec raises too
        assert isinstance(scaled, dict) and isinstance(raws, dict)
        mine_values = codec.decode(payload)
        unpacked = unpack(payload)
        for name, ref in scaled.items():
            got = mine_values.get(name)
            reserved = _reserved(msg.get_signal_by_name(name))
            expected = math.nan if raws[name] in reserved else float(ref)  # type: ignore[arg-type]
            if got is None or not _same(got, expected):
                out.append(
                    f"{where}: decode of {payload.hex()} gives {name} {got}, cantools {ref}"
                    f"{' (reserved: NaN)' if math.isnan(expected) else ''}"
                )
            if not _same(unpacked[names.index(name)] or math.nan, got or math.nan):
                out.append(f"{where}: unpacker of {payload.hex()} gives {name} differently")
    for page in _pages(msg):
        for sig in _active(msg, page):
            if sig.is_float or sig.name in page:
                continue
            values = {n: float(v) for n, v in page.items()}
            values[sig.name] = math.nan
            try:
                back = codec.decode(codec.encode(values))[sig.name]
                start = codec.decode(
                    codec.encode({n: v for n, v in values.items() if n != sig.name})
                )
            except ValueError:
                continue
            expected = math.nan if _reserved(sig) else start[sig.name]
            if not _same(back, expected):
                out.append(
                    f"{where}: NaN on signal {sig.name} decodes to {back}, expected {expected}"
                )
    return out


def compare_database(path: Path) -> tuple[int, list[str]]:
    """(messages compared, differences) for one DBC; a DBC the codec refuses counts none.

    Every message is loaded as a message no map uses (no E2E), so a broken one is left out
    as the bench leaves it out."""
    try:
        db = BusDatabase.load(path, messages={})
    except DbcError:
        return 0, []
    out: list[str] = []
    compared = 0
    for codec in db.codecs.values():
        if codec.cantools_message.is_container:  # cantools packs contained PDUs, not signals
            continue
        compared += 1
        out += compare_message(path, codec.cantools_message, codec)
    return compared, out


def main(argv: list[str]) -> int:
    files = sorted(
        p
        for arg in argv
        for p in ([Path(arg)] if Path(arg).is_file() else Path(arg).iterdir())
        if p.suffix.lower() in (".dbc", ".arxml", ".kcd", ".sym")
    )
    compared = 0
    differing: set[str] = set()
    for path in files:
        count, problems = compare_database(path)
        compared += count
        for line in problems:
            print(line)
            differing.add(":".join(line.split(":")[:2]))
    print(f"{len(files)} database files, {compared} messages compared, {len(differing)} differ")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
