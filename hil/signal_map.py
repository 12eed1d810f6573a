"""The signal map: which DBC signal carries which plant quantity, per bus and direction.

A map is YAML (see ``dbc/default_map.yaml``).  Loading it loads each bus's DBC and checks every
entry against it, so a user's own DBC plus a map works with no code change, and a mistake is one
line naming the map file, the entry and the DBC, found before anything runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NoReturn

from hil.can.codec import BusDatabase, MessageCodec
from hil.can.e2e import E2EConfig
from hil.config_yaml import load_config_yaml
from hil.errors import DbcError, MapError
from hil.quantities import quantity, units_compatible
from hil.resources import dbc_dir

__all__ = [
    "BusMap",
    "ReceiveMessage",
    "ReceiveSignal",
    "SendMessage",
    "SignalMap",
    "default_map_path",
    "load_signal_map",
]


@dataclass(frozen=True)
class SendMessage:
    """A message the bench transmits: ``signals`` pairs (DBC signal, sensor quantity)."""

    codec: MessageCodec
    signals: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class ReceiveSignal:
    """One received signal: actuates ``input`` or is recorded as ``observe``.

    While the message is invalid, ``safe_value`` (a number) or ``safe_quantity`` (the present
    value of a sensor quantity, e.g. a fork position so the fork holds) is applied instead.
    """

    signal: str
    input: str | None = None
    observe: str | None = None
    safe_value: float | None = None
    safe_quantity: str | None = None


@dataclass(frozen=True)
class ReceiveMessage:
    codec: MessageCodec
    on_invalid: Literal["safe", "hold"]
    signals: tuple[ReceiveSignal, ...]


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

    def received_names(self) -> tuple[str, ...]:
        """Names of every message the bench receives (and supervises)."""
        return tuple(msg.codec.name for bus in self.buses.values() for msg in bus.receive)

    def observed_names(self) -> tuple[str, ...]:
        """Names of every observed (recorded, not actuated) received signal."""
        return tuple(
            s.observe
            for bus in self.buses.values()
            for msg in bus.receive
            for s in msg.signals
            if s.observe is not None
        )


def default_map_path() -> Path:
    return dbc_dir() / "default_map.yaml"


def load_signal_map(path: Path | str | None = None) -> SignalMap:
    """Load and validate a signal map (the default one when ``path`` is None)."""
    map_path = Path(path) if path is not None else default_map_path()
    raw = _read_yaml(map_path)
    ctx = _Context(map_path)
    version = raw.get("version", 1)
    if version != 1:
        ctx.fail("version", f"unsupported map version {version!r} (expected 1)")
    e2e = _parse_e2e(ctx, raw.get("e2e", {}))
    buses_raw = raw.get("buses")
    if not isinstance(buses_raw, dict) or not buses_raw:
        ctx.fail("buses", "must be a mapping of bus name to its DBC, send and receive sections")
    buses: dict[str, BusMap] = {}
    for bus_name, bus_raw in buses_raw.items():
        buses[str(bus_name)] = _parse_bus(ctx, str(bus_name), bus_raw, e2e)
    _check_unique_targets(ctx, buses)
    if not any(bus.send for bus in buses.values()):
        ctx.fail("buses", "no bus has a 'send' section: the bench would publish no sensor frames")
    return SignalMap(path=map_path, e2e=e2e, buses=buses)


# --------------------------------------------------------------------------------------------
class _Context:
    """Carries the map file name so every error names it."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, entry: str, problem: str, dbc: Path | None = None) -> NoReturn:
        where = f" (DBC {dbc.name})" if dbc is not None else ""
        raise MapError(f"{self.path}: {entry}: {problem}{where}")


def _read_yaml(path: Path) -> dict[str, Any]:
    data = load_config_yaml(path, MapError, "signal map")
    if not isinstance(data, dict):
        raise MapError(f"{path}: a signal map must be a YAML mapping with 'buses'")
    return data


def _parse_e2e(ctx: _Context, raw: Any) -> E2EConfig:
    if not isinstance(raw, dict):
        ctx.fail("e2e", "must be a mapping")
    known = {
        "profile",
        "crc_signal",
        "counter_signal",
        "data_id_attribute",
        "data_id_list_attribute",
    }
    unknown = set(raw) - known
    if unknown:
        ctx.fail("e2e", f"unknown key(s) {sorted(unknown)}; expected {sorted(known)}")
    defaults = E2EConfig()
    return E2EConfig(
        profile=str(raw.get("profile", defaults.profile)),
        crc_signal=str(raw.get("crc_signal", defaults.crc_signal)),
        counter_signal=str(raw.get("counter_signal", defaults.counter_signal)),
        data_id_attribute=str(raw.get("data_id_attribute", defaults.data_id_attribute)),
        data_id_list_attribute=str(
            raw.get("data_id_list_attribute", defaults.data_id_list_attribute)
        ),
    )


def _parse_bus(ctx: _Context, name: str, raw: Any, e2e: E2EConfig) -> BusMap:
    entry = f"buses.{name}"
    if not isinstance(raw, dict):
        ctx.fail(entry, "must be a mapping with 'dbc', 'send' and 'receive'")
    unknown = set(raw) - {"dbc", "send", "receive"}
    if unknown:
        ctx.fail(entry, f"unknown key(s) {sorted(unknown)}")
    dbc_name = raw.get("dbc")
    if not isinstance(dbc_name, str) or not dbc_name:
        ctx.fail(f"{entry}.dbc", "must name a DBC file (relative to the map file)")
    dbc_path = (ctx.path.parent / dbc_name).resolve()
    try:
        db = BusDatabase.load(dbc_path, e2e=e2e)
    except DbcError as exc:
        ctx.fail(f"{entry}.dbc", str(exc))
    send_raw = raw.get("send") or {}
    recv_raw = raw.get("receive") or {}
    if not isinstance(send_raw, dict) or not isinstance(recv_raw, dict):
        ctx.fail(entry, "'send' and 'receive' must be mappings of message name to signals")
    send = tuple(_parse_send(ctx, f"{entry}.send.{m}", db, str(m), s) for m, s in send_raw.items())
    receive = tuple(
        _parse_receive(ctx, f"{entry}.receive.{m}", db, str(m), r) for m, r in recv_raw.items()
    )
    both = {s.codec.name for s in send} & {r.codec.name for r in receive}
    if both:
        ctx.fail(
            f"{entry}.receive.{sorted(both)[0]}",
            "the bench sends this message on this bus too; a message has one sender",
            db.path,
        )
    return BusMap(name=name, db=db, send=send, receive=receive)


def _codec(ctx: _Context, entry: str, db: BusDatabase, message: str) -> MessageCodec:
    try:
        return db.by_name(message)
    except DbcError:
        ctx.fail(entry, f"message {message!r} is not in the DBC", db.path)


def _dbc_signal(ctx: _Context, entry: str, db: BusDatabase, codec: MessageCodec, signal: str):
    if signal not in codec.signal_names:
        ctx.fail(entry, f"signal {signal!r} is not in message {codec.name!r}", db.path)
    return db.cantools_signal(codec.name, signal)


def _check_holds(
    ctx: _Context,
    entry: str,
    db: BusDatabase,
    codec: MessageCodec,
    signal: str,
    name: str,
    *,
    sensor: bool,
) -> None:
    q = quantity(name, sensor=sensor)
    kind = "sensor" if sensor else "plant input"
    if q is None:
        ctx.fail(entry, f"{name!r} is not a {kind} quantity of the plant")
        return
    sig = _dbc_signal(ctx, entry, db, codec, signal)
    if not units_compatible(q.unit, sig.unit or ""):
        ctx.fail(
            entry,
            f"signal {codec.name}.{signal} has unit {sig.unit!r} but {name} is in {q.unit!r}",
            db.path,
        )
    lo = sig.minimum if sig.minimum is not None else -math.inf
    hi = sig.maximum if sig.maximum is not None else math.inf
    if q.minimum < lo - 1e-9 or q.maximum > hi + 1e-9:
        ctx.fail(
            entry,
            f"signal {codec.name}.{signal} range [{lo:g}, {hi:g}] cannot hold {name} "
            f"(needs [{q.minimum:g}, {q.maximum:g}] {q.unit})",
            db.path,
        )


def _parse_send(ctx: _Context, entry: str, db: BusDatabase, message: str, raw: Any) -> SendMessage:
    codec = _codec(ctx, entry, db, message)
    if not isinstance(raw, dict) or not raw:
        ctx.fail(entry, "must map each DBC signal to a sensor quantity")
    pairs: list[tuple[str, str]] = []
    for signal, name in raw.items():
        if not isinstance(name, str):
            ctx.fail(f"{entry}.{signal}", "must name a sensor quantity (a string)")
        _check_holds(ctx, f"{entry}.{signal}", db, codec, str(signal), name, sensor=True)
        pairs.append((str(signal), name))
    return SendMessage(codec=codec, signals=tuple(pairs))


def _parse_receive(
    ctx: _Context, entry: str, db: BusDatabase, message: str, raw: Any
) -> ReceiveMessage:
    codec = _codec(ctx, entry, db, message)
    if not isinstance(raw, dict):
        ctx.fail(entry, "must be a mapping with 'on_invalid' and 'signals'")
    unknown = set(raw) - {"on_invalid", "signals"}
    if unknown:
        ctx.fail(entry, f"unknown key(s) {sorted(unknown)}")
    on_invalid = raw.get("on_invalid", "hold")
    if on_invalid not in ("safe", "hold"):
        ctx.fail(f"{entry}.on_invalid", f"must be 'safe' or 'hold', not {on_invalid!r}")
    sigs_raw = raw.get("signals")
    if not isinstance(sigs_raw, dict) or not sigs_raw:
        ctx.fail(f"{entry}.signals", "must map each DBC signal to {input: ...} or {observe: ...}")
    signals: list[ReceiveSignal] = []
    for signal, spec in sigs_raw.items():
        sentry = f"{entry}.signals.{signal}"
        signals.append(_parse_receive_signal(ctx, sentry, db, codec, str(signal), spec))
        if on_invalid == "safe" and signals[-1].input is not None:
            s = signals[-1]
            if s.safe_value is None and s.safe_quantity is None:
                ctx.fail(sentry, "on_invalid is 'safe' but the signal has no 'safe' value")
    return ReceiveMessage(codec=codec, on_invalid=on_invalid, signals=tuple(signals))


def _parse_receive_signal(
    ctx: _Context, entry: str, db: BusDatabase, codec: MessageCodec, signal: str, spec: Any
) -> ReceiveSignal:
    if not isinstance(spec, dict):
        ctx.fail(entry, "must be {input: QUANTITY[, safe: VALUE]} or {observe: NAME}")
    unknown = set(spec) - {"input", "observe", "safe"}
    if unknown:
        ctx.fail(entry, f"unknown key(s) {sorted(unknown)}")
    target_in, target_obs = spec.get("input"), spec.get("observe")
    if (target_in is None) == (target_obs is None):
        ctx.fail(entry, "needs exactly one of 'input' (actuate the plant) or 'observe' (record)")
    if target_obs is not None:
        if not isinstance(target_obs, str) or not target_obs.isidentifier():
            ctx.fail(entry, f"observe name {target_obs!r} must be an identifier")
        _dbc_signal(ctx, entry, db, codec, signal)
        return ReceiveSignal(signal=signal, observe=target_obs)
    if not isinstance(target_in, str):
        ctx.fail(entry, "input must name a plant input quantity")
    _check_holds(ctx, entry, db, codec, signal, target_in, sensor=False)
    safe = spec.get("safe")
    safe_value: float | None = None
    safe_quantity: str | None = None
    if isinstance(safe, bool) or (safe is not None and not isinstance(safe, (int, float, str))):
        ctx.fail(f"{entry}.safe", "must be a number or the name of a sensor quantity")
    if isinstance(safe, str):
        if quantity(safe, sensor=True) is None:
            ctx.fail(f"{entry}.safe", f"{safe!r} is not a sensor quantity of the plant")
        safe_quantity = safe
    elif safe is not None:
        safe_value = float(safe)
        if not math.isfinite(safe_value):
            ctx.fail(f"{entry}.safe", f"must be a finite number, not {safe!r}")
    return ReceiveSignal(
        signal=signal, input=target_in, safe_value=safe_value, safe_quantity=safe_quantity
    )


def _check_unique_targets(ctx: _Context, buses: Mapping[str, BusMap]) -> None:
    """Two received signals driving the same plant input would fight; refuse that."""
    seen: dict[str, str] = {}
    for bus in buses.values():
        for msg in bus.receive:
            for s in msg.signals:
                key = s.input or f"observe:{s.observe}"
                where = f"buses.{bus.name}.receive.{msg.codec.name}.signals.{s.signal}"
                if key in seen:
                    ctx.fail(where, f"{key!r} is already driven by {seen[key]}")
                seen[key] = where
