"""The signal map: which DBC signal carries which plant quantity, per bus and direction.

A map is YAML (see ``dbc/default_map.yaml``; the format is in ``docs/howto/own-dbc.md``).
Loading it loads each bus's DBC and checks every entry against it, so a user's own DBC plus a
map works with no code change, and a mistake is one line naming the map file, the entry and the
DBC, found before anything runs.  What a production matrix lacks or says differently is said in
the map: per message ``cycle_ms`` and ``e2e``, per signal ``unit``, ``values`` (value-table names),
``constant`` and ``inverted_of``; ``extends`` and ``builtin:`` reuse shipped files.

A scenario written against the library's message names (``ENG_1``, ``TCU_CLUTCH_CMD``...) runs on
any map: a fault or a ``valid.NAME`` that names a message of the default map finds the message of
this map that carries the same quantities (:meth:`SignalMap.resolve_message`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal, NoReturn

from hil.can.codec import (
    RESERVED_NAMES,
    BusDatabase,
    MessageCodec,
    MessageSettings,
    e2e_name_problems,
    message_problems,
    normalise_label,
    physical_raw,
)
from hil.can.e2e import E2EConfig
from hil.config.schema import Where
from hil.config.signal_map import MapBus, MapMessage, MapSignal, SignalMapSpec, read_signal_map
from hil.config.tcu_map import TcuMapSpec
from hil.enums import EnumBindingError, bind_enum, enum_kind, label_lookup
from hil.errors import DbcError, MapError
from hil.quantities import quantity, units_compatible
from hil.resources import dbc_dir
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing

__all__ = [
    "BusMap",
    "ReceiveMessage",
    "ReceiveSignal",
    "SendMessage",
    "SignalMap",
    "check_tcu_fields",
    "cross_check",
    "default_map_path",
    "load_signal_map",
]


@dataclass(frozen=True)
class SendMessage:
    """A message the bench transmits: ``signals`` pairs (DBC signal, sensor quantity).

    ``enums`` holds, per enum signal, the table code -> physical value to send.  Every state
    the bench sends (:data:`hil.enums.SENT_STATES`) is bound, or the map is refused; a code no
    one sends that the DBC has no name for (the selector's M) maps to NaN, its Error value."""

    codec: MessageCodec
    signals: tuple[tuple[str, str], ...]
    enums: tuple[tuple[str, Mapping[float, float]], ...] = ()
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class ReceiveSignal:
    """One received signal: actuates ``input`` or is recorded as ``observe``.

    While the message is invalid, ``safe_value`` (a number) or ``safe_quantity`` (the present
    value of a sensor quantity, e.g. a fork position so the fork holds) is applied instead.
    ``enum`` maps a decoded physical value to the bench's code (None: not an enum)."""

    signal: str
    input: str | None = None
    observe: str | None = None
    safe_value: float | None = None
    safe_quantity: str | None = None
    enum: Mapping[float, float] | None = None


@dataclass(frozen=True)
class ReceiveMessage:
    codec: MessageCodec
    on_invalid: Literal["safe", "hold"]
    signals: tuple[ReceiveSignal, ...]
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class BusMap:
    name: str
    db: BusDatabase
    send: tuple[SendMessage, ...]
    receive: tuple[ReceiveMessage, ...]


@dataclass(frozen=True)
class SignalMap:
    path: Path
    e2e: E2EConfig
    buses: Mapping[str, BusMap]
    warnings: tuple[str, ...] = ()
    _aliases: Mapping[tuple[str, str], str] = field(default_factory=dict)
    _signal_aliases: Mapping[tuple[str, str, str], str] = field(default_factory=dict)
    _targets: Mapping[tuple[str, str, str], tuple[str, str]] = field(default_factory=dict)
    diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
    """Where the TCU's UDS server is (``diagnostics:`` in the map; by default the contract's
    addressing on the ``vehicle`` bus; None: no diagnostics)."""

    def received_names(self) -> tuple[str, ...]:
        """Names of every message the bench receives (and supervises), and the library's names
        that stand for them."""
        return tuple(
            name
            for bus in self.buses.values()
            for msg in bus.receive
            for name in (msg.codec.name, *msg.aliases)
        )

    def observed_names(self) -> tuple[str, ...]:
        """Names of every observed (recorded, not actuated) received signal."""
        return tuple(
            s.observe
            for bus in self.buses.values()
            for msg in bus.receive
            for s in msg.signals
            if s.observe is not None
        )

    def resolve_message(self, bus: str, name: str) -> str:
        """This map's message for ``name`` on ``bus``: ``name`` itself, or the message that
        carries the quantities the default map's ``name`` carries."""
        return self._aliases.get((bus, name), name)

    def resolve_signal(self, bus: str, message: str, signal: str) -> str:
        """This map's signal for the default map's ``message.signal`` (same quantity)."""
        return self._signal_aliases.get((bus, message, signal), signal)

    def resolve_target(self, bus: str, message: str, signal: str) -> tuple[str, str] | None:
        """(message, signal) of this map carrying the quantity of the default map's
        ``message.signal`` on ``bus`` (None: this map uses that name itself, or has none)."""
        return self._targets.get((bus, message, signal))


def default_map_path() -> Path:
    return dbc_dir() / "default_map.yaml"


_PRINTED: set[str] = set()


def _print_warning(text: str) -> None:
    """One ``warning:`` line on stderr, once per process (a run loads its map more than once)."""
    if text not in _PRINTED:
        _PRINTED.add(text)
        print(f"warning: {text}", file=sys.stderr)


def load_signal_map(
    path: Path | str | None = None, *, warn: Callable[[str], None] | None = None
) -> SignalMap:
    """Load and validate a signal map (the default one when ``path`` is None).

    Warnings (a broken message the map does not use, CRC-looking signals without E2E) go to
    ``warn`` (default: one ``warning: ...`` line on stderr each)."""
    map_path = Path(path) if path is not None else default_map_path()
    sink = warn if warn is not None else _print_warning
    collected: list[str] = []

    def say(text: str) -> None:
        collected.append(text)
        sink(text)

    smap = _load(map_path, say)
    smap = SignalMap(
        path=smap.path,
        e2e=smap.e2e,
        buses=smap.buses,
        warnings=tuple(collected),
        diagnostics=smap.diagnostics,
    )
    if map_path.resolve() != default_map_path().resolve():
        smap = _with_aliases(smap)
    return smap


def _load(map_path: Path, say: Callable[[str], None]) -> SignalMap:
    spec = read_signal_map(map_path)
    reserved = (
        RESERVED_NAMES
        if spec.reserved_names is None
        else tuple(normalise_label(n) for n in spec.reserved_names)
    )
    buses = {bus.name: _bind_bus(bus, reserved, say) for bus in spec.buses}
    _check_unique_targets(spec)
    diagnostics = spec.diagnostics
    if spec.diagnostics_at is not None:
        if diagnostics is not None and diagnostics.bus not in buses:
            _fail(spec.diagnostics_at, f"no bus named {diagnostics.bus!r} in the map")
    elif DEFAULT_ADDRESSING.bus not in buses:
        diagnostics = None
    return SignalMap(path=map_path, e2e=spec.e2e, buses=buses, diagnostics=diagnostics)


# --------------------------------------------------------------------------------------------
def _fail(at: Where, problem: str, dbc: Path | None = None) -> NoReturn:
    """The map's one error line: ``MAP: line N: path: problem (DBC name)``."""
    where = f" (DBC {dbc.name})" if dbc is not None else ""
    at.fail(f"{problem}{where}", MapError)


def _bind_bus(spec: MapBus, reserved: tuple[str, ...], say: Callable[[str], None]) -> BusMap:
    """One bus of the map checked against its DBC (compiled with what the map says)."""
    settings = {
        m: MessageSettings(cycle_ms=s.cycle_ms, e2e=s.e2e) for m, s in spec.settings.items()
    }
    # constants and inverted copies of the sent messages: from the signals' layout
    pre_db = _load_db(spec, settings, reserved, lambda text: None, probe=True)
    for msg in spec.send:
        start, inverted = _send_extras(pre_db, msg)
        settings[msg.name] = replace(settings[msg.name], start_raw=start, inverted=inverted)
    db = _load_db(spec, settings, reserved, say)
    for message, given in spec.settings.items():
        codec = _codec(given.at, db, message)
        for problem in e2e_name_problems(codec, given.e2e, spec.e2e):
            _fail(given.at.below("e2e"), problem, db.path)
        if not codec.cycle_time_ms:
            _fail(
                given.at,
                f"message {message} has no cycle time: the DBC gives no GenMsgCycleTime for it; "
                "set cycle_ms for it in the map",
                db.path,
            )
    send = tuple(_bind_send(db, m) for m in spec.send)
    receive = tuple(_bind_receive(db, m) for m in spec.receive)
    sent = {s.codec.name for s in send}
    for msg in spec.receive:
        if msg.name in sent:
            _fail(
                msg.at,
                "the bench sends this message on this bus too; a message has one sender",
                db.path,
            )
    return BusMap(name=spec.name, db=db, send=send, receive=receive)


def _load_db(
    spec: MapBus,
    settings: Mapping[str, MessageSettings],
    reserved: tuple[str, ...],
    say: Callable[[str], None],
    *,
    probe: bool = False,
) -> BusDatabase:
    try:
        if probe:  # only the signals' layout is wanted: no E2E, nothing mapped must be sound
            return BusDatabase.load(spec.dbc, spec.e2e, messages={}, reserved_names=reserved)
        return BusDatabase.load(
            spec.dbc,
            spec.e2e,
            messages=settings,
            reserved_names=reserved,
            warn=say,
            fd=spec.frames.fd,
            data_bitrate=spec.frames.data_bitrate,
        )
    except DbcError as exc:
        _fail(spec.dbc_at, str(exc))


def _send_extras(db: BusDatabase, msg: MapMessage) -> tuple[dict[str, int], dict[str, str]]:
    """Start values (``constant:``) and inverted copies (``inverted_of:``) of a sent message."""
    start: dict[str, int] = {}
    inverted: dict[str, str] = {}
    extras = [s for s in msg.signals if s.constant is not None or s.inverted_of is not None]
    if not extras:
        return start, inverted
    cmsg = _cantools_message(msg.at, db, msg.name)
    message = msg.name
    for spec in extras:
        signal = spec.name
        sig = _signal_of(spec.at, db, cmsg, signal)
        value = spec.constant
        if isinstance(value, str):
            at = spec.where("constant")
            try:
                named_raw = label_lookup(sig.choices or {})(value)
            except EnumBindingError as exc:
                _fail(at, f"{message}.{signal}: {exc}", db.path)
            if named_raw is None:
                _fail(
                    at,
                    f"{message}.{signal} has no value table"
                    if not sig.choices
                    else f"the value table of {message}.{signal} has no name {value!r}",
                    db.path,
                )
            start[signal] = named_raw
        elif value is not None:
            problem = _constant_problem(sig, float(value))
            if problem:
                _fail(spec.where("constant"), f"{message}.{signal}: {problem}", db.path)
            start[signal] = physical_raw(sig, value)
        source = spec.inverted_of
        if source is not None:
            if source not in {s.name for s in cmsg.signals}:
                _fail(
                    spec.where("inverted_of"), f"{source!r} is not a signal of {message}", db.path
                )
            inverted[signal] = source
    return start, inverted


def _constant_problem(sig: Any, value: float) -> str:
    """Why physical ``value`` cannot be sent exactly on ``sig`` ('' if it can): outside the
    DBC's [min, max], past the signal's bits, or between two steps of its resolution (a raw
    value would be masked or rounded into another one without a word)."""
    raw = (value - float(sig.offset)) / float(sig.scale)
    bits = int(sig.length)
    lo_raw, hi_raw = (
        (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if sig.is_signed else (0, (1 << bits) - 1)
    )
    lo = sig.minimum if sig.minimum is not None else -math.inf
    hi = sig.maximum if sig.maximum is not None else math.inf
    if not lo - 1e-9 <= value <= hi + 1e-9:
        return f"constant {value:g} is outside the signal's range [{lo:g}, {hi:g}]"
    if sig.is_float:
        return ""
    if not lo_raw <= round(raw) <= hi_raw:
        return f"constant {value:g} needs raw {round(raw)}, past the signal's {bits} bits"
    if abs(raw - round(raw)) > 1e-6:
        return f"constant {value:g} is not a step of the signal's resolution {float(sig.scale):g}"
    return ""


def _cantools_message(at: Where, db: BusDatabase, message: str) -> Any:
    try:  # a contained PDU too (its codec knows it; the database lists containers only)
        return db.by_name(message).cantools_message
    except DbcError:
        pass
    try:  # in the DBC but left out of the probe's codecs: say why, not "not in the DBC"
        raw = db.cantools_db.get_message_by_name(message)
    except KeyError:
        _fail(at, f"message {message!r} is not in the DBC", db.path)
    problems = message_problems(raw)
    if problems:
        _fail(at, f"message {message}: {'; '.join(problems)}", db.path)
    return raw


def _signal_of(at: Where, db: BusDatabase, msg: Any, signal: str) -> Any:
    try:
        return msg.get_signal_by_name(signal)
    except KeyError:
        _fail(at, f"signal {signal!r} is not in message {msg.name!r}", db.path)


def _codec(at: Where, db: BusDatabase, message: str) -> MessageCodec:
    try:
        return db.by_name(message)
    except DbcError:
        _fail(at, f"message {message!r} is not in the DBC", db.path)


def _dbc_signal(at: Where, db: BusDatabase, codec: MessageCodec, signal: str) -> Any:
    if signal not in codec.signal_names:
        _fail(at, f"signal {signal!r} is not in message {codec.name!r}", db.path)
    return db.cantools_signal(codec.name, signal)


def _check_holds(
    spec: MapSignal, db: BusDatabase, codec: MessageCodec, name: str, *, sensor: bool
) -> None:
    """The signal exists, its unit is the quantity's and its range holds the quantity's."""
    at, signal, unit = spec.at, spec.name, spec.unit
    q = quantity(name, sensor=sensor)
    kind = "sensor" if sensor else "plant input"
    if q is None:
        _fail(at, f"{name!r} is not a {kind} quantity of the plant")
    sig = _dbc_signal(at, db, codec, signal)
    dbc_unit = unit if unit is not None else (sig.unit or "")
    if not units_compatible(q.unit, dbc_unit):
        told = " (the map's unit:)" if unit is not None else ""
        _fail(
            at,
            f"signal {codec.name}.{signal} has unit {dbc_unit!r}{told} but {name} is in "
            f"{q.unit!r}; if the DBC spells {q.unit!r} its own way, say unit: {q.unit!r} for "
            "the signal in the map",
            db.path,
        )
    if enum_kind(name) is not None and sig.choices:
        return  # an enumeration: its range is the value table, bound by name
    lo = sig.minimum if sig.minimum is not None else -math.inf
    hi = sig.maximum if sig.maximum is not None else math.inf
    if q.minimum < lo - 1e-9 or q.maximum > hi + 1e-9:
        _fail(
            at,
            f"signal {codec.name}.{signal} range [{lo:g}, {hi:g}] cannot hold {name} "
            f"(needs [{q.minimum:g}, {q.maximum:g}] {q.unit})",
            db.path,
        )


def _enum_table(
    spec: MapSignal, db: BusDatabase, codec: MessageCodec, name: str
) -> dict[int, int] | None:
    """Code -> raw of an enumeration quantity on the signal (None: not an enum / no table)."""
    kind = enum_kind(name)
    values = spec.values
    if kind is None:
        if values is not None:
            _fail(
                spec.where("values"),
                f"{name} is not an enumeration (values: is for "
                "selector, gear, intervention, direction, state)",
            )
        return None
    sig = db.cantools_signal(codec.name, spec.name)
    try:
        return bind_enum(kind, dict(sig.choices or {}), dict(values or {}))
    except EnumBindingError as exc:
        _fail(
            spec.where("values") if values is not None else spec.at,
            f"{codec.name}.{spec.name}: {exc}",
            db.path,
        )


def _physical(codec: MessageCodec, signal: str, raw: int) -> float:
    lay = codec.layouts[signal]
    return raw * lay.scale + lay.offset


def _bind_send(db: BusDatabase, msg: MapMessage) -> SendMessage:
    from hil.enums import ENUMS, SENT_STATES

    codec = _codec(msg.at, db, msg.name)
    pairs: list[tuple[str, str]] = []
    enums: list[tuple[str, Mapping[float, float]]] = []
    for spec in msg.signals:
        signal = spec.name
        if spec.constant is not None or spec.inverted_of is not None:
            _dbc_signal(spec.at, db, codec, signal)
            continue
        name = spec.carries
        assert name is not None  # the schema's rule
        _check_holds(spec, db, codec, name, sensor=True)
        table = _enum_table(spec, db, codec, name)
        if table is not None:
            kind = enum_kind(name)
            assert kind is not None
            unbound = [n for n in SENT_STATES.get(kind, ()) if ENUMS[kind][n] not in table]
            if unbound:  # it would go out as the signal's Error value without a word
                sig = db.cantools_signal(codec.name, signal)
                _fail(
                    spec.where("values") if spec.values is not None else spec.at,
                    f"{codec.name}.{signal}: the bench sends {kind} {', '.join(unbound)} and "
                    f"the value table ({', '.join(str(v) for v in (sig.choices or {}).values())})"
                    f" names no state for it; pair it with values: {{{unbound[0]}: DBC_NAME}} "
                    "(the nearest state the car has, if it has none)",
                    db.path,
                )
            send_table = {
                float(code): (_physical(codec, signal, table[code]) if code in table else math.nan)
                for code in ENUMS[kind].values()
            }
            enums.append((signal, send_table))
        pairs.append((signal, name))
    return SendMessage(codec=codec, signals=tuple(pairs), enums=tuple(enums))


def _bind_receive(db: BusDatabase, msg: MapMessage) -> ReceiveMessage:
    codec = _codec(msg.at, db, msg.name)
    signals = tuple(_bind_receive_signal(db, codec, s) for s in msg.signals)
    on_invalid: Literal["safe", "hold"] = "safe" if msg.on_invalid == "safe" else "hold"
    return ReceiveMessage(codec=codec, on_invalid=on_invalid, signals=signals)


def _receive_enum(
    codec: MessageCodec, signal: str, table: dict[int, int] | None
) -> dict[float, float] | None:
    if table is None:
        return None
    return {_physical(codec, signal, raw): float(code) for code, raw in table.items()}


def _bind_receive_signal(db: BusDatabase, codec: MessageCodec, spec: MapSignal) -> ReceiveSignal:
    signal = spec.name
    if spec.observe is not None:
        _dbc_signal(spec.at, db, codec, signal)
        table = _enum_table(spec, db, codec, spec.observe)
        return ReceiveSignal(
            signal=signal, observe=spec.observe, enum=_receive_enum(codec, signal, table)
        )
    target = spec.carries
    assert target is not None  # the schema's rule
    _check_holds(spec, db, codec, target, sensor=False)
    table = _enum_table(spec, db, codec, target)
    safe_value: float | None = None
    safe_quantity: str | None = None
    if isinstance(spec.safe, str):
        if quantity(spec.safe, sensor=True) is None:
            _fail(spec.where("safe"), f"{spec.safe!r} is not a sensor quantity of the plant")
        safe_quantity = spec.safe
    elif spec.safe is not None:
        safe_value = float(spec.safe)
    return ReceiveSignal(
        signal=signal,
        input=target,
        safe_value=safe_value,
        safe_quantity=safe_quantity,
        enum=_receive_enum(codec, signal, table),
    )


def _check_unique_targets(spec: SignalMapSpec) -> None:
    """Two received signals driving the same plant input would fight; refuse that."""
    seen: dict[str, Where] = {}
    for bus in spec.buses:
        for msg in bus.receive:
            for s in msg.signals:
                key = s.carries or f"observe:{s.observe}"
                if key in seen:
                    first = seen[key]
                    _fail(s.at, f"{key!r} is already driven by {first.path} (line {first.line})")
                seen[key] = s.at


# ------------------------------------------------------------------ bench map vs TCU map
def _e2e_text(codec: MessageCodec) -> str:
    e2e = codec.e2e
    if e2e is None:
        return "no E2E"
    if e2e.counter_only:
        return f"counter-only ({e2e.counter_signal}, 0..{e2e.counter_modulo - 1})"
    listed = " DataIDList " + bytes(e2e.data_id_list).hex(" ") if e2e.data_id_list else ""
    return (
        f"{e2e.profile} CRC {e2e.crc_signal} in byte {e2e.crc_byte}, counter "
        f"{e2e.counter_signal} 0..{e2e.counter_modulo - 1}, data id 0x{e2e.data_id:X}{listed}"
    )


def cross_check(
    smap: SignalMap, other: Mapping[str, tuple[MessageCodec, ...]], other_path: Path
) -> None:
    """Refuse to start when the bench map and another map (the TCU's) disagree on a message
    both use: its E2E protection or its cycle time.  One :class:`MapError` line naming the
    message and both maps."""
    for bus_name, codecs in other.items():
        bus = smap.buses.get(bus_name)
        if bus is None:
            continue
        mine = {m.codec.name: m.codec for m in bus.send}
        mine.update({m.codec.name: m.codec for m in bus.receive})
        for theirs in codecs:
            codec = mine.get(theirs.name)
            if codec is None:
                continue
            where = f"{smap.path} vs {other_path}: message {theirs.name} on bus {bus_name!r}"
            if codec.e2e != theirs.e2e:
                raise MapError(
                    f"{where}: the maps disagree on E2E: bench {_e2e_text(codec)}; TCU "
                    f"{_e2e_text(theirs)}"
                )
            if codec.cycle_time_ms != theirs.cycle_time_ms:
                raise MapError(
                    f"{where}: the maps disagree on the cycle time: bench "
                    f"{codec.cycle_time_ms:g} ms, TCU {theirs.cycle_time_ms or 0:g} ms"
                )


def check_tcu_fields(
    messages: Iterable[tuple[str, str, MessageCodec, Sequence[tuple[str, str]]]],
    enums: Iterable[tuple[str, str, str]],
    tcu_map: TcuMapSpec | Path,
) -> None:
    """Refuse a TCU map whose physical fields sit on signals that cannot carry them, as the
    bench map's quantities are checked (their range; a TCU map has no unit: to override a DBC's
    spelling with, so units are the bench map's to check): the TCU knows no plant, so the check
    is made here, where a run binds both maps.  ``messages``: (direction, bus, codec, (signal,
    field) pairs) of the TCU map, direction ``receive`` (its inputs: the bench's sensors) or
    ``send`` (its outputs: the plant's inputs); ``enums``: (bus, message, signal) bound by
    value-table name (their range is the table).  ``tcu_map``: the TCU map as read (its
    entries' lines are named) or its path."""
    by_name = set(enums)
    for direction, bus, codec, pairs in messages:
        for signal, name in pairs:
            q = quantity(name, sensor=direction == "receive")
            if q is None or (bus, codec.name, signal) in by_name:
                continue
            sig = codec.cantools_message.get_signal_by_name(signal)
            at = (
                tcu_map.where(bus, direction, codec.name, signal)
                if isinstance(tcu_map, TcuMapSpec)
                else Where(str(tcu_map), 1, f"buses.{bus}.{direction}.{codec.name}.{signal}")
            )
            lay = codec.layouts[signal]
            ends = (lay.raw_lo * lay.scale + lay.offset, lay.raw_hi * lay.scale + lay.offset)
            lo = max(min(ends), sig.minimum if sig.minimum is not None else -math.inf)
            hi = min(max(ends), sig.maximum if sig.maximum is not None else math.inf)
            tol = abs(lay.scale) + 1e-9
            if not lay.is_float and (q.minimum < lo - tol or q.maximum > hi + tol):
                _fail(
                    at,
                    f"signal {codec.name}.{signal} range [{lo:g}, {hi:g}] cannot hold "
                    f"{name} (needs [{q.minimum:g}, {q.maximum:g}] {q.unit})",
                )


# ------------------------------------------------------------------ the library's names
@lru_cache(maxsize=1)
def _default_map() -> SignalMap:
    return _load(default_map_path(), lambda text: None)


def _quantities(bus: BusMap) -> dict[str, tuple[str, dict[str, str]]]:
    """Message -> (direction, {quantity: signal}) of one bus of a map."""
    out: dict[str, tuple[str, dict[str, str]]] = {}
    for sm in bus.send:
        out[sm.codec.name] = ("send", {q: s for s, q in sm.signals})
    for rm in bus.receive:
        out[rm.codec.name] = (
            "receive",
            {(s.input or f"observe:{s.observe}"): s.signal for s in rm.signals},
        )
    return out


def _with_aliases(smap: SignalMap) -> SignalMap:
    """``smap`` with the default map's message and signal names resolved to its own."""
    reference = _default_map()
    aliases: dict[tuple[str, str], str] = {}
    signal_aliases: dict[tuple[str, str, str], str] = {}
    targets: dict[tuple[str, str, str], tuple[str, str]] = {}
    buses: dict[str, BusMap] = {}
    for bus_name, bus in smap.buses.items():
        mine = _quantities(bus)
        ref_bus = reference.buses.get(bus_name)
        theirs = _quantities(ref_bus) if ref_bus is not None else {}
        names: dict[str, list[str]] = {}
        for ref_name, (direction, ref_q) in theirs.items():
            if ref_name in mine:
                continue
            for q, ref_signal in ref_q.items():
                for name, (d, carried) in mine.items():
                    if d == direction and q in carried:
                        targets[(bus_name, ref_name, ref_signal)] = (name, carried[q])
                        break
            best = max(
                (
                    (len(set(ref_q) & set(q)), -len(q), name)
                    for name, (d, q) in mine.items()
                    if d == direction
                ),
                default=(0, 0, ""),
            )
            if best[0] == 0:
                continue
            target = best[2]
            aliases[(bus_name, ref_name)] = target
            names.setdefault(target, []).append(ref_name)
            for q, ref_signal in ref_q.items():
                if q in mine[target][1]:
                    signal_aliases[(bus_name, target, ref_signal)] = mine[target][1][q]
        buses[bus_name] = BusMap(
            name=bus.name,
            db=bus.db,
            send=tuple(
                SendMessage(sm.codec, sm.signals, sm.enums, tuple(names.get(sm.codec.name, ())))
                for sm in bus.send
            ),
            receive=tuple(
                ReceiveMessage(
                    rm.codec, rm.on_invalid, rm.signals, tuple(names.get(rm.codec.name, ()))
                )
                for rm in bus.receive
            ),
        )
    return SignalMap(
        path=smap.path,
        e2e=smap.e2e,
        buses=buses,
        warnings=smap.warnings,
        diagnostics=smap.diagnostics,
        _aliases=aliases,
        _signal_aliases=signal_aliases,
        _targets=targets,
    )
