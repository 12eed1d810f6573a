"""The blocks both kinds of map share: ``e2e:``, a bus's ``fd:``/``data_bitrate:``, a message's
``cycle_ms:`` and ``diagnostics:`` (the UDS addressing, also a scenario's).

Each is declared once here as a :mod:`hil.config.schema` table and read into what the runtime
takes: E2E overrides for :meth:`hil.can.e2e.E2EConfig.merged`, a :class:`BusFrameSettings`, a
:class:`hil.uds.addressing.UdsAddressing`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

from hil.can.e2e import NO_PROFILE, E2EConfig, expand_pattern, known_profiles
from hil.config.schema import (
    Choice,
    Either,
    Flag,
    Integer,
    Key,
    Kind,
    ListOf,
    Number,
    Off,
    Rule,
    Section,
    Table,
    Text,
    Where,
)
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing
from hil.yaml_source import Node, closest

__all__ = [
    "ADDRESSING",
    "CYCLE_MS",
    "DIAGNOSTICS",
    "E2E_BLOCK",
    "E2E_DEFAULT_BLOCK",
    "FD_KEYS",
    "BusFrameSettings",
    "MessageSetting",
    "e2e_overrides",
    "frame_settings",
    "merge_settings",
    "read_addressing",
]


@dataclass(frozen=True)
class _Pattern(Kind):
    """An E2E signal name pattern: text whose only field is ``{message}``."""

    def read(self, node: Node) -> str:
        pattern = node.string()
        try:
            expand_pattern(pattern, "M")
        except ValueError as exc:
            shown = pattern if len(pattern) <= 60 else pattern[:60] + "..."
            node.fail(f"pattern {shown!r} is not valid: {exc} (the only field is {{message}})")
        return pattern

    def describe(self) -> str:
        return "signal name pattern (`{message}` the message's name)"


@dataclass(frozen=True)
class _Profile(Kind):
    """A registered E2E profile's name, or ``none`` (read when the file is: profiles register
    themselves on import)."""

    def read(self, node: Node) -> str:
        known = (*known_profiles(), NO_PROFILE)
        name = node.string()
        if name not in known:
            hint = closest(name, known)
            node.fail(
                f"E2E profile {name!r} is not known (known: {', '.join(known)})"
                + (f" (did you mean {hint!r}?)" if hint else "")
            )
        return name

    def describe(self) -> str:
        return "E2E profile: " + ", ".join(f"`{p}`" for p in (*known_profiles(), NO_PROFILE))


@dataclass(frozen=True)
class _HexBytes(Kind):
    count: int = 16

    def read(self, node: Node) -> tuple[int, ...]:
        value = node.value
        try:
            listed = tuple(bytes.fromhex(str(value).replace(",", " ")))
        except ValueError:
            listed = ()
        if isinstance(value, (dict, list)) or len(listed) != self.count:
            node.fail(
                f"must be {self.count} hex bytes, one per alive counter value "
                f"(it is {node.plain()!r})"
            )
        return listed

    def describe(self) -> str:
        return f'{self.count} hex bytes (`"0A 1B ..."`)'


_PATTERNS = Either((_Pattern(), ListOf(_Pattern())))
_ONE_MESSAGE = "belongs to one message: give it in the message's e2e block"


def _e2e_keys(message_level: bool) -> tuple[Key, ...]:
    return (
        Key("profile", _Profile(), "the protection scheme (`none`: no protection)"),
        Key(
            "crc_signal",
            _PATTERNS,
            "where the CRC is: the first pattern naming a signal wins",
            default="{message}_CRC",
        ),
        Key(
            "counter_signal",
            _PATTERNS,
            "where the alive counter is (a counter without a CRC signal: a counter-only message)",
            default="{message}_Counter",
        ),
        Key(
            "data_id_attribute",
            Text(),
            "the DBC message attribute holding the data ID",
            default="DataID",
        ),
        Key(
            "data_id_list_attribute",
            Text(),
            "the DBC string attribute holding the 16 per-counter bytes (hex)",
            default="DataIDList",
        ),
        Key(
            "data_id",
            Integer(0, 0xFFFFFFFF),
            "the message's data ID (instead of the DBC's)",
            refused=None if message_level else f"a data ID {_ONE_MESSAGE}",
        ),
        Key(
            "data_id_list",
            _HexBytes(),
            "the 16 per-counter bytes (VW, AUTOSAR P02)",
            refused=None if message_level else f"a DataIDList {_ONE_MESSAGE}",
        ),
    )


E2E_TABLE = Table(
    "e2e block",
    _e2e_keys(True),
    "How protected messages are found and checked (the keys a block gives override the "
    "enclosing level's: top, bus, message).",
)
E2E_DEFAULT_TABLE = Table("e2e block", _e2e_keys(False), E2E_TABLE.doc)
E2E_BLOCK: Kind = Either((Choice((NO_PROFILE,)), E2E_TABLE))
"""A message's ``e2e:``: ``none`` or a block."""
E2E_DEFAULT_BLOCK: Kind = Either((Choice((NO_PROFILE,)), E2E_DEFAULT_TABLE))
"""A map's or a bus's ``e2e:`` (no data ID: that belongs to one message)."""


def e2e_overrides(value: Section | str | None) -> dict[str, Any]:
    """The keys an ``e2e:`` value gives, for :meth:`~hil.can.e2e.E2EConfig.merged`."""
    if value is None:
        return {}
    if isinstance(value, str):
        return {"profile": NO_PROFILE}
    out: dict[str, Any] = {}
    for key in value:
        if value.given(key):
            v = value[key]
            out[key] = (
                (v[0] if len(v) == 1 else v)
                if isinstance(v, tuple) and key.endswith("_signal")
                else v
            )
    return out


CYCLE_MS = Key(
    "cycle_ms",
    Number(maximum=60000, positive=True, unit="ms"),
    "the message's cycle time, where the DBC gives none or another",
)


@dataclass(frozen=True)
class BusFrameSettings:
    """A map's ``fd:`` (CAN FD bus or classic; None: as the database says) and
    ``data_bitrate:`` (the FD data phase's; None: the database's) of one bus."""

    fd: bool | None = None
    data_bitrate: int | None = None


def _rate_needs_fd(s: Section) -> tuple[str | None, str] | None:
    if s["data_bitrate"] is not None and s["fd"] is False:
        return "data_bitrate", "a data bitrate belongs to a CAN FD bus (fd: false)"
    return None


FD_KEYS = (
    Key("fd", Flag(), "a CAN FD bus (true) or classic CAN (false); absent: as the database says"),
    Key(
        "data_bitrate",
        Integer(10_000, 20_000_000, unit="bit/s"),
        "the FD data phase's bitrate; absent: the database's",
    ),
)
FD_RULE = Rule("`data_bitrate` belongs to a CAN FD bus (not with `fd: false`).", _rate_needs_fd)


def frame_settings(bus: Section) -> BusFrameSettings:
    """A bus's ``fd:`` / ``data_bitrate:`` as the codec takes them (None: as the database says)."""
    return BusFrameSettings(fd=bus["fd"], data_bitrate=bus["data_bitrate"])


_ID = Integer(0, 0x1FFFFFFF, text=True)
ADDRESSING = Table(
    "diagnostics addressing",
    (
        Key("bus", Text("a bus name"), "the bus the TCU's UDS server is on", default="vehicle"),
        Key("request_id", _ID, "physical request id", default="0x7E1"),
        Key("response_id", _ID, "response id", default="0x7E9"),
        Key("functional_id", _ID, "functional request id", default="0x7DF"),
        Key("extended_id", Flag(), "29-bit ids (normal addressing)", default=False),
        Key(
            "padding",
            Either((Off(), Integer(0, 255, text=True))),
            "fill byte of short frames (`none`: frames as short as their data)",
            default="0xCC",
        ),
    ),
    "ISO-TP normal addressing of the TCU's UDS server; each key given overrides the "
    "default (or, in a scenario, the signal map's).  The three ids are different; 11-bit "
    "unless `extended_id`.",
)
DIAGNOSTICS: Kind = Either((Off(), ADDRESSING))
"""``diagnostics:``: ``none`` (no diagnostics) or the addressing."""


def read_addressing(
    node: Node, base: UdsAddressing | None = DEFAULT_ADDRESSING
) -> UdsAddressing | None:
    """A ``diagnostics:`` value over ``base`` (None: diagnostics off); errors at the node."""
    value = DIAGNOSTICS.read(node)
    if value is None:
        return None
    result = base if base is not None else DEFAULT_ADDRESSING
    extended = value["extended_id"] if value.given("extended_id") else result.extended_id
    limit = 0x1FFFFFFF if extended else 0x7FF
    changes: dict[str, Any] = {"extended_id": extended}
    for key in ("bus", "request_id", "response_id", "functional_id", "padding"):
        if value.given(key):
            changes[key] = value[key]
    for key in ("request_id", "response_id", "functional_id"):
        ident = changes.get(key, getattr(result, key))
        if not 0 <= ident <= limit:
            where = value.at(key) if value.given(key) else node
            where.fail(
                f"{key}: 0x{ident:X} is not a {'29' if extended else '11'}-bit id"
                if where is node
                else f"0x{ident:X} is not a {'29' if extended else '11'}-bit id"
            )
    out = replace(result, **changes)
    if len(out.ids) != 3:
        node.fail("request_id, response_id and functional_id must be three different ids")
    return out


@dataclass(frozen=True)
class MessageSetting:
    """What a map says about one message beyond the DBC: ``cycle_ms`` (None: the DBC's) and
    its E2E configuration (the bus's when the map gives none for the message); ``at``: the
    entry that said it (the one giving ``e2e``, else the first naming the message)."""

    cycle_ms: float | None
    e2e: E2EConfig
    at: Where


def merge_settings(
    entries: Iterable[tuple[str, Where, float | None, Section | str | None, bool]],
    bus_e2e: E2EConfig,
) -> dict[str, MessageSetting]:
    """Message -> its settings, from every entry naming it (``messages:``, long-form ``send:``
    and ``receive:`` entries): (message, where, cycle_ms, e2e value, whether e2e was given).
    A message given two cycle times or two E2E blocks is refused at the second."""
    out: dict[str, MessageSetting] = {}
    gave_e2e: set[str] = set()
    for message, where, cycle, e2e_value, has_e2e in entries:
        e2e = bus_e2e.merged(e2e_overrides(e2e_value)) if has_e2e else None
        previous = out.get(message)
        at = where
        if previous is not None:
            first = f"(the first is at {previous.at.path}, line {previous.at.line})"
            if e2e is not None and message in gave_e2e:
                where.fail(f"a second E2E setting for message {message} {first}")
            if cycle is not None and previous.cycle_ms is not None:
                where.fail(f"a second cycle_ms for message {message} {first}")
            cycle = cycle if cycle is not None else previous.cycle_ms
            if e2e is None:
                e2e, at = previous.e2e, previous.at
        if e2e is not None:
            gave_e2e.add(message)
        out[message] = MessageSetting(cycle, e2e if e2e is not None else bus_e2e, at)
    return out
