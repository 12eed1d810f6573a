"""The TCU signal map: which DBC signal carries each controller input and output.

The controller knows only physical quantities (:mod:`hil.tcu.values`); this map binds them to
``MESSAGE.SIGNAL`` names per bus, so a foreign DBC needs a new map and no code.  Loading happens
in two steps because the E2E settings are needed to compile the DBCs: :func:`read_tcu_map`
parses the YAML, :func:`bind_tcu_map` checks it against the compiled DBCs (messages and signals
exist, every input and output field is placed exactly once, no message both sent and received)
and resolves frame ids.  Errors are :class:`~hil.errors.MapError` lines naming the file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from hil.can.codec import BusDatabase
from hil.can.e2e import E2EConfig
from hil.errors import MapError
from hil.tcu.values import INPUT_GROUPS, OUTPUT_FIELDS, TcuInputs

__all__ = [
    "BUS_NAMES",
    "DEFAULT_TCU_MAP",
    "MappedMessage",
    "TcuMapSpec",
    "TcuSignalMap",
    "bind_tcu_map",
    "read_tcu_map",
]

DEFAULT_TCU_MAP = Path(__file__).resolve().parent / "default_tcu_map.yaml"
BUS_NAMES = ("vehicle", "plant")

_INPUT_FIELDS = frozenset(f.name for f in fields(TcuInputs) if not f.name.endswith("_valid"))
_GROUP_OF_FIELD = {name: group for group, names in INPUT_GROUPS.items() for name in names}


@dataclass(frozen=True)
class TcuMapSpec:
    """The parsed YAML, not yet checked against a DBC."""

    path: Path
    e2e: E2EConfig
    receive: dict[str, dict[str, dict[str, str]]]
    """bus -> message -> {signal: input field}."""
    send: dict[str, dict[str, dict[str, str]]]
    """bus -> message -> {signal: output field}."""


@dataclass(frozen=True)
class MappedMessage:
    bus: str
    name: str
    frame_id: int
    signals: tuple[tuple[str, str], ...]
    """(DBC signal, controller field) pairs."""


@dataclass(frozen=True)
class TcuSignalMap:
    path: Path
    receive: tuple[MappedMessage, ...]
    send: tuple[MappedMessage, ...]
    group_sources: dict[str, tuple[tuple[str, int], ...]]
    """Input group -> the (bus, frame id) pairs whose validity it depends on."""


def _fail(path: Path, problem: str) -> MapError:
    return MapError(f"{path}: {problem}")


def _mapping(value: Any, path: Path, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise _fail(path, f"{where}: expected a mapping, got {type(value).__name__}")
    return value


def read_tcu_map(path: Path | None = None) -> TcuMapSpec:
    """Parse a TCU map (the shipped default when ``path`` is None)."""
    path = Path(path) if path is not None else DEFAULT_TCU_MAP
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise _fail(path, "TCU map not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot read the TCU map: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}: " if mark is not None else ""
        raise _fail(path, f"{line}{getattr(exc, 'problem', None) or 'invalid YAML'}") from None
    top = _mapping(data, path, "top level")
    unknown = sorted(set(top) - {"version", "e2e", "buses"})
    if unknown:
        raise _fail(path, f"unknown key {unknown[0]!r} (expected version, e2e, buses)")
    if top.get("version", 1) != 1:
        raise _fail(path, f"version {top.get('version')!r} is not supported (expected 1)")
    e2e_data = _mapping(top.get("e2e", {}), path, "e2e")
    e2e_keys = {
        "profile",
        "crc_signal",
        "counter_signal",
        "data_id_attribute",
        "data_id_list_attribute",
    }
    bad = sorted(set(e2e_data) - e2e_keys)
    if bad:
        raise _fail(path, f"e2e: unknown key {bad[0]!r}")
    e2e = E2EConfig(**{k: str(v) for k, v in e2e_data.items()})
    buses = _mapping(top.get("buses"), path, "buses")
    receive: dict[str, dict[str, dict[str, str]]] = {}
    send: dict[str, dict[str, dict[str, str]]] = {}
    for bus in BUS_NAMES:
        if bus not in buses:
            raise _fail(path, f"buses: bus {bus!r} missing (the TCU needs {', '.join(BUS_NAMES)})")
    for bus, section in buses.items():
        if bus not in BUS_NAMES:
            raise _fail(path, f"buses: unknown bus {bus!r} (expected {', '.join(BUS_NAMES)})")
        section = _mapping(section, path, f"buses.{bus}")
        bad = sorted(set(section) - {"receive", "send"})
        if bad:
            raise _fail(path, f"buses.{bus}: unknown key {bad[0]!r} (expected receive, send)")
        for kind, target in (("receive", receive), ("send", send)):
            messages = _mapping(section.get(kind, {}), path, f"buses.{bus}.{kind}")
            target[bus] = {}
            for message, signals in messages.items():
                where = f"buses.{bus}.{kind}.{message}"
                sigs = _mapping(signals, path, where)
                entry: dict[str, str] = {}
                for signal, field in sigs.items():
                    if not isinstance(field, str):
                        raise _fail(path, f"{where}.{signal}: expected a field name, got {field!r}")
                    entry[str(signal)] = field
                target[bus][str(message)] = entry
    return TcuMapSpec(path=path, e2e=e2e, receive=receive, send=send)


def bind_tcu_map(spec: TcuMapSpec, dbs: Mapping[str, BusDatabase]) -> TcuSignalMap:
    """Check ``spec`` against the compiled DBCs (per bus) and resolve frame ids."""
    path = spec.path
    placed: dict[str, str] = {}
    receive: list[MappedMessage] = []
    send: list[MappedMessage] = []
    sources: dict[str, list[tuple[str, int]]] = {g: [] for g in INPUT_GROUPS}
    for kind, table, allowed, out in (
        ("receive", spec.receive, _INPUT_FIELDS, receive),
        ("send", spec.send, frozenset(OUTPUT_FIELDS), send),
    ):
        for bus, messages in table.items():
            db = dbs[bus]
            for message, signals in messages.items():
                where = f"buses.{bus}.{kind}.{message}"
                codec = db.codecs.get(_frame_id(db, message, path, where))
                assert codec is not None
                pairs = []
                for signal, field in signals.items():
                    if signal not in codec.signal_names:
                        raise _fail(
                            path,
                            f"{where}: {db.path.name} message {message} has no signal {signal!r}",
                        )
                    if field not in allowed:
                        what = "controller input" if kind == "receive" else "controller output"
                        raise _fail(path, f"{where}.{signal}: {field!r} is not a {what}")
                    if field in placed:
                        raise _fail(
                            path,
                            f"{where}.{signal}: {field!r} is already mapped at {placed[field]}",
                        )
                    placed[field] = f"{where}.{signal}"
                    pairs.append((signal, field))
                    if kind == "receive":
                        group_sources = sources[_GROUP_OF_FIELD[field]]
                        if (bus, codec.frame_id) not in group_sources:
                            group_sources.append((bus, codec.frame_id))
                out.append(MappedMessage(bus, message, codec.frame_id, tuple(pairs)))
    for bus in BUS_NAMES:
        both = set(spec.receive.get(bus, {})) & set(spec.send.get(bus, {}))
        if both:
            raise _fail(path, f"buses.{bus}: message {sorted(both)[0]} is both received and sent")
    missing = sorted((_INPUT_FIELDS | set(OUTPUT_FIELDS)) - set(placed))
    if missing:
        raise _fail(path, f"controller field {missing[0]!r} is not mapped to any signal")
    return TcuSignalMap(
        path=path,
        receive=tuple(receive),
        send=tuple(send),
        group_sources={g: tuple(v) for g, v in sources.items()},
    )


def _frame_id(db: BusDatabase, message: str, path: Path, where: str) -> int:
    for codec in db.codecs.values():
        if codec.name == message:
            return codec.frame_id
    raise _fail(path, f"{where}: {db.path.name} has no message {message!r}")
