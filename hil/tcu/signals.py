"""The TCU signal map: which DBC signal carries each controller input and output.

The controller knows only physical quantities (:mod:`hil.tcu.values`); this map binds them to
``MESSAGE.SIGNAL`` names per bus, so a foreign DBC needs a new map and no code.  Loading happens
in two steps because the E2E settings are needed to compile the DBCs: :func:`read_tcu_map`
(:mod:`hil.config.tcu_map`, where the file's schema is declared) reads the YAML,
:func:`bind_tcu_map` checks it against the compiled DBCs (messages and signals exist, every input
and output field is placed exactly once, no message both sent and received) and resolves frame
ids.  Errors are :class:`~hil.errors.MapError` lines ``MAP: line N: path.to.key: problem``.

Beyond the signal pairs a TCU map may say, like the bench's map: ``extends:`` another map,
``e2e:`` on top, per bus and per message, a bus ``messages:`` section with ``cycle_ms`` and
``e2e`` per message, the long form ``MESSAGE: {cycle_ms, e2e, signals: {SIGNAL: FIELD or
{field: FIELD, values: {STATE: DBC_NAME}}}}``, and ``input_groups: {GROUP: [MESSAGE, ...]}``: which
messages a group's validity depends on (default: the messages that carry the group's fields).
Fields in :data:`~hil.tcu.values.OPTIONAL_INPUTS` / ``OPTIONAL_OUTPUTS`` may be left out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import NoReturn

from hil.can.codec import BusDatabase, MessageCodec, e2e_name_problems
from hil.config.blocks import BusFrameSettings
from hil.config.schema import Where
from hil.config.tcu_map import BUS_NAMES, DEFAULT_TCU_MAP, TcuMapSpec, read_tcu_map
from hil.enums import ENUMS, EnumBindingError, bind_enum, enum_kind
from hil.errors import DbcError, MapError
from hil.tcu.dtc import Dtc
from hil.tcu.values import (
    INPUT_GROUPS,
    OPTIONAL_INPUTS,
    OPTIONAL_OUTPUTS,
    OUTPUT_FIELDS,
    TcuInputs,
)

__all__ = [
    "BUS_NAMES",
    "DEFAULT_TCU_MAP",
    "MappedMessage",
    "TcuMapSpec",
    "TcuSignalMap",
    "bind_tcu_map",
    "read_tcu_map",
]

_INPUT_FIELDS = frozenset(f.name for f in fields(TcuInputs) if not f.name.endswith("_valid"))
_GROUP_OF_FIELD = {name: group for group, names in INPUT_GROUPS.items() for name in names}


@dataclass(frozen=True)
class MappedMessage:
    bus: str
    name: str
    frame_id: int
    signals: tuple[tuple[str, str], ...]
    """(DBC signal, controller field) pairs."""
    enums: tuple[tuple[str, Mapping[float, float]], ...] = ()
    """Enum signals: receive: DBC physical value -> controller code; send: code -> value."""


@dataclass(frozen=True)
class TcuSignalMap:
    path: Path
    receive: tuple[MappedMessage, ...]
    send: tuple[MappedMessage, ...]
    group_sources: dict[str, tuple[tuple[str, int], ...]]
    """Input group -> the (bus, frame key) pairs whose validity it depends on."""


def _fail(at: Where, problem: str) -> NoReturn:
    """The map's one error line: ``MAP: line N: path: problem``."""
    at.fail(problem, MapError)


def load_tcu_databases(spec: TcuMapSpec, dbc_paths: Mapping[str, Path]) -> dict[str, BusDatabase]:
    """The TCU's DBCs compiled with what its map says about the messages it uses."""
    out: dict[str, BusDatabase] = {}
    for bus in BUS_NAMES:
        try:
            out[bus] = BusDatabase.load(
                Path(dbc_paths[bus]),
                e2e=spec.bus_e2e.get(bus, spec.e2e),
                messages=spec.database_settings(bus),
                fd=spec.frames.get(bus, BusFrameSettings()).fd,
                data_bitrate=spec.frames.get(bus, BusFrameSettings()).data_bitrate,
            )
        except DbcError as exc:
            _fail(spec.where(bus), str(exc))
    return out


def _enum(
    spec: TcuMapSpec,
    where: Where,
    bus: str,
    codec: MessageCodec,
    signal: str,
    name: str,
    kind_of: str,
    db: BusDatabase,
) -> tuple[str, Mapping[float, float]] | None:
    kind = enum_kind(name)
    explicit = spec.values.get((bus, codec.name, signal))
    if kind is None:
        if explicit is not None:
            _fail(where.below("values"), f"{name} is not an enumeration")
        return None
    sig = db.cantools_signal(codec.name, signal)
    try:
        table = bind_enum(kind, dict(sig.choices or {}), explicit)
    except EnumBindingError as exc:
        _fail(where, f"{db.path.name} {codec.name}.{signal}: {exc}")
    if table is None:
        return None
    lay = codec.layouts[signal]
    if kind_of == "receive":
        return signal, {raw * lay.scale + lay.offset: float(code) for code, raw in table.items()}
    return signal, {
        float(code): (table[code] * lay.scale + lay.offset if code in table else math.nan)
        for code in ENUMS[kind].values()
    }


def bind_tcu_map(spec: TcuMapSpec, dbs: Mapping[str, BusDatabase]) -> TcuSignalMap:
    """Check ``spec`` against the compiled DBCs (per bus) and resolve frame ids."""
    path = spec.path
    placed: dict[str, Where] = {}
    receive: list[MappedMessage] = []
    send: list[MappedMessage] = []
    sources: dict[str, list[tuple[str, int]]] = {g: [] for g in INPUT_GROUPS}
    keys: dict[str, tuple[str, int]] = {}
    for kind, table, allowed, out in (
        ("receive", spec.receive, _INPUT_FIELDS, receive),
        ("send", spec.send, frozenset(OUTPUT_FIELDS), send),
    ):
        for bus, messages in table.items():
            db = dbs[bus]
            for message, signals in messages.items():
                where = spec.where(bus, kind, message)
                codec = _codec(db, message, where)
                given = spec.settings.get(bus, {}).get(message)
                inherited = spec.bus_e2e.get(bus, spec.e2e)
                if given is not None and given.e2e is not None:
                    for problem in e2e_name_problems(codec, given.e2e, inherited):
                        _fail(where.below("e2e"), f"{db.path.name}: {problem}")
                if not codec.cycle_time_ms:
                    _fail(
                        where,
                        f"{db.path.name} gives no cycle time (GenMsgCycleTime) for "
                        f"message {message}; set cycle_ms for it in the map",
                    )
                pairs = []
                enums = []
                for signal, fld in signals.items():
                    at = spec.where(bus, kind, message, signal)
                    if signal not in codec.signal_names:
                        _fail(at, f"{db.path.name} message {message} has no signal {signal!r}")
                    if fld not in allowed:
                        what = "controller input" if kind == "receive" else "controller output"
                        _fail(at, f"{fld!r} is not a {what}")
                    if fld in placed:
                        first = placed[fld]
                        _fail(at, f"{fld!r} is already mapped at {first.path} (line {first.line})")
                    placed[fld] = at
                    pairs.append((signal, fld))
                    bound = _enum(spec, at, bus, codec, signal, fld, kind, db)
                    if bound is not None:
                        enums.append(bound)
                    else:
                        _check_range(at, db, codec, signal, fld)
                    if kind == "receive":
                        group_sources = sources[_GROUP_OF_FIELD[fld]]
                        if (bus, codec.key) not in group_sources:
                            group_sources.append((bus, codec.key))
                if kind == "receive":
                    keys[message] = (bus, codec.key)
                out.append(MappedMessage(bus, message, codec.key, tuple(pairs), tuple(enums)))
    for bus in BUS_NAMES:
        both = set(spec.receive.get(bus, {})) & set(spec.send.get(bus, {}))
        if both:
            _fail(spec.where(bus), f"message {sorted(both)[0]} is both received and sent")
    required = (_INPUT_FIELDS - OPTIONAL_INPUTS) | (set(OUTPUT_FIELDS) - OPTIONAL_OUTPUTS)
    missing = sorted(required - set(placed))
    if missing:
        _fail(spec.where("buses"), f"controller field {missing[0]!r} is not mapped to any signal")
    for group, names in spec.input_groups.items():
        sources[group] = [keys[name] for name in names]
    return TcuSignalMap(
        path=path,
        receive=tuple(receive),
        send=tuple(send),
        group_sources={g: tuple(v) for g, v in sources.items()},
    )


def field_range(name: str) -> tuple[float, float] | None:
    """The values a controller status field takes, for the range check at bind time: an
    enumeration's codes (on a signal without a value table), a flag's 0/1, a DTC code's span
    and count.  None for a physical quantity: its range is the plant's, which the TCU does
    not know (the bench's map checks those signals against the plant's quantities)."""
    enum = enum_kind(name)
    if enum is not None:
        return 0.0, float(max(ENUMS[enum].values()))
    if name == "active_dtc":
        return 0.0, float(max(Dtc))
    if name == "dtc_count":
        return 0.0, float(len(Dtc))
    if name in ("shift_active", "limp_home"):
        return 0.0, 1.0
    return None


def _check_range(
    where: Where, db: BusDatabase, codec: MessageCodec, signal: str, name: str
) -> None:
    """A status field onto a signal too small for it is refused (a 16-bit DTC code on a 1-bit
    signal would saturate on every frame)."""
    span = field_range(name)
    if span is None:
        return
    lo, hi = span
    lay = codec.layouts[signal]
    ends = (lay.raw_lo * lay.scale + lay.offset, lay.raw_hi * lay.scale + lay.offset)
    if lay.is_float:
        return
    held_lo, held_hi = min(ends), max(ends)
    tol = abs(lay.scale) / 2 + 1e-9
    if lo < held_lo - tol or hi > held_hi + tol:
        _fail(
            where,
            f"{db.path.name} {codec.name}.{signal} holds [{held_lo:g}, {held_hi:g}] "
            f"({lay.length} bits), which cannot carry {name} (it takes [{lo:g}, {hi:g}])",
        )


def _codec(db: BusDatabase, message: str, where: Where) -> MessageCodec:
    for codec in db.codecs.values():
        if codec.name == message:
            return codec
    _fail(where, f"{db.path.name} has no message {message!r}")
