"""Reading a TCU description (``docs/tcu-description.md``) into a :class:`TcuDescription`.

Strict on purpose: a description is what the verdict trusts about the TCU, so a name the
library does not know, a DTC number given twice or a layout that cannot hold its range is one
line naming the file, the line and the key (:class:`~hil.errors.DescriptionError`), never a
silent default.  The YAML is read with the project's reader (:mod:`hil.yaml_source`: safe
YAML, line numbers, no key twice, bounded numbers); a ``diagnostics.odx`` section is read with
odxtools (:mod:`hil.description.odx`) and the YAML's own entries refine it.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

from hil.description.codec import INTEGER_FORMATS, raw_range
from hil.description.model import (
    SERVICE_NAMES,
    Diagnostics,
    DidEntry,
    DtcEntry,
    FieldKind,
    FieldLayout,
    TcuDescription,
)
from hil.description.vocabulary import (
    CALIBRATION_ROLE,
    CAPABILITIES,
    DID_NAMES,
    DID_ROLES,
    FAULT_CLASSES,
    LIMP_HOME_KINDS,
    STATUS_FIELDS,
)
from hil.errors import DescriptionError, ScenarioError
from hil.input_files import read_input_text
from hil.yaml_source import Node, load_yaml_text

if TYPE_CHECKING:
    from hil.description.odx import OdxLayer

__all__ = [
    "BUILTIN_DESCRIPTIONS",
    "FORMAT_VERSION",
    "load_description",
    "load_description_text",
    "resolve_description",
]

FORMAT_VERSION = 1
BUILTIN = "builtin:"
_TCU_DIR = Path(__file__).resolve().parents[1] / "tcu"
BUILTIN_DESCRIPTIONS: Mapping[str, Path] = MappingProxyType(
    {
        "reference": _TCU_DIR / "tcu_description.yaml",
        "reference_odx": _TCU_DIR / "tcu_description_odx.yaml",
    }
)
"""``builtin:NAME`` -> the shipped file (data files of the reference TCU: read, not imported)."""

_TOP_KEYS = (
    "tcu_description",
    "name",
    "capabilities",
    "limp_home",
    "status_fields",
    "diagnostics",
)
_DIAGNOSTICS_KEYS = (
    "odx",
    "sessions",
    "services",
    "timing",
    "aging_cycles",
    "status_availability_mask",
    "dtc_defaults",
    "dtcs",
    "dids",
    "snapshots",
)
_DTC_BEHAVIOUR = ("debounce_ms", "confirmation", "heal_ms", "latched", "warning_lamp")
_DTC_KEYS = ("number", "odx", "class", "name", "status_code", *_DTC_BEHAVIOUR)
_DID_KEYS = ("name", "role", "did", "odx", "writable", "write_sessions", "fields")
_FIELD_TYPES = (*INTEGER_FORMATS, "ascii", "bits")
_NUMERIC_FIELD_KEYS = ("name", "type", "scale", "offset", "unit", "min", "max")
_MAX_MS = 600_000.0
_SID_BY_NAME = {name: sid for sid, name in SERVICE_NAMES.items()}
_SESSION_CONTROL = 0x10

DID_FIELDS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "gear": ("actual",),
        "clutch_temperatures": ("clutch1", "clutch2"),
        "clutch_kiss_points": ("clutch1", "clutch2"),
    }
)
"""Library DIDs read by field name: the fields a description must name so."""
_ONE_NUMBER = frozenset({"vehicle_speed", "engine_speed", "dtc_count"})


def resolve_description(spec: str | Path, relative_to: Path | None = None) -> tuple[Path, str]:
    """The file ``spec`` names and how reports name it: ``builtin:NAME`` -> the shipped file;
    a relative path is taken from ``relative_to``'s folder (a scenario) or the working folder."""
    text = str(spec)
    if text.startswith(BUILTIN):
        name = text[len(BUILTIN) :]
        if name not in BUILTIN_DESCRIPTIONS:
            known = ", ".join(BUILTIN + n for n in BUILTIN_DESCRIPTIONS)
            raise DescriptionError(f"{text}: no such shipped TCU description (there are {known})")
        return BUILTIN_DESCRIPTIONS[name], text
    path = Path(text)
    if relative_to is not None and not path.is_absolute():
        path = relative_to.parent / path
    return path, str(path)


def load_description(spec: str | Path, relative_to: Path | None = None) -> TcuDescription:
    """The description at ``spec`` (a path or ``builtin:NAME``); one-line
    :class:`DescriptionError` on any problem."""
    path, source = resolve_description(spec, relative_to)
    text = read_input_text(
        path, what="TCU description", error=DescriptionError,
        missing="cannot read TCU description: no such file",
    )  # fmt: skip
    return load_description_text(text, path, source)


def load_description_text(text: str, path: Path, source: str | None = None) -> TcuDescription:
    """Parse description ``text`` read from ``path`` (relative ``odx.pdx`` paths start there)."""
    try:
        root = load_yaml_text(text, str(path))
        return _Parser(path, source or str(path)).description(root)
    except ScenarioError as exc:
        if isinstance(exc, DescriptionError):
            raise
        raise DescriptionError(str(exc)) from None


def _closest(word: str, options: Sequence[str]) -> str | None:
    found = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return found[0] if found else None


def _name_of(node: Node, table: Mapping[str, str], what: str) -> str:
    """``node``'s string value if it is a name of ``table``, else the error naming ``what``."""
    value = node.value
    if isinstance(value, str) and value in table:
        return value
    hint = _closest(str(value), list(table)) if isinstance(value, str) else None
    suggestion = f" (did you mean {hint!r}?)" if hint else ""
    shown = repr(value) if isinstance(value, str) else str(value)
    node.fail(f"{shown} is not {what}{suggestion}; see docs/tcu-description.md")


@dataclass(frozen=True)
class _Behaviour:
    debounce_ms: float | None = None
    confirmation: str = "immediate"
    heal_ms: float | None = None
    latched: bool = False
    warning_lamp: bool = False


class _Parser:
    def __init__(self, path: Path, source: str) -> None:
        self.path = path
        self.source = source
        self.odx: OdxLayer | None = None

    # ------------------------------------------------------------------ top level
    def description(self, root: Node) -> TcuDescription:
        top = root.mapping(_TOP_KEYS)
        version = _require(top, "tcu_description", root)
        if version.integer() != FORMAT_VERSION:
            version.fail(f"format version {version.value} is not supported (expected 1)")
        name = _require(top, "name", root).string()
        capabilities = self._names(top.get("capabilities"), CAPABILITIES, "a capability")
        limp_home = None
        if "limp_home" in top and top["limp_home"].value is not None:
            limp_home = _name_of(top["limp_home"], LIMP_HOME_KINDS, "a limp-home kind")
        status_fields = self._names(top.get("status_fields"), STATUS_FIELDS, "a status field")
        diag_node = _require(top, "diagnostics", root)
        diagnostics = None if diag_node.value == "none" else self.diagnostics(diag_node)
        return TcuDescription(
            name, self.source, diagnostics, frozenset(capabilities), limp_home,
            frozenset(status_fields),
        )  # fmt: skip

    def _names(self, node: Node | None, table: Mapping[str, str], what: str) -> list[str]:
        if node is None or node.value is None:
            return []
        out: dict[str, Node] = {}
        for item in node.sequence():
            name = _name_of(item, table, what)
            if name in out:
                item.fail(f"{name} given twice (first on line {out[name].line})")
            out[name] = item
        return list(out)

    # ------------------------------------------------------------------ diagnostics
    def diagnostics(self, node: Node) -> Diagnostics:
        if isinstance(node.value, str):
            node.fail(f"{node.value!r}: expected a mapping or 'none'")
        d = node.mapping(_DIAGNOSTICS_KEYS)
        if "odx" in d:
            self.odx = self.odx_layer(d["odx"])
        services = self.services(d, node)
        sessions = self.sessions(d.get("sessions"), services)
        timing = self.timing(d.get("timing"))
        aging = None
        if "aging_cycles" in d and d["aging_cycles"].value is not None:
            aging = d["aging_cycles"].integer(minimum=1, maximum=255)
        mask = 0xFF
        if "status_availability_mask" in d:
            mask = d["status_availability_mask"].integer(minimum=0, maximum=0xFF)
        defaults = _Behaviour()
        if "dtc_defaults" in d:
            defaults = self.behaviour(d["dtc_defaults"].mapping(_DTC_BEHAVIOUR), defaults)
        dtcs = self.dtcs(d.get("dtcs"), defaults)
        dids = self.dids(d.get("dids"), sessions)
        dids = self.snapshot_layouts_from_odx(dids)
        snapshots = self.snapshots(d.get("snapshots"), dids)
        return Diagnostics(
            services=services,
            sessions=sessions,
            p2_ms=timing[0],
            p2_star_ms=timing[1],
            s3_ms=timing[2],
            dtcs=dtcs,
            dids=dids,
            snapshots=snapshots,
            aging_cycles=aging,
            status_availability_mask=mask,
        )

    def odx_layer(self, node: Node) -> OdxLayer:
        from hil.description.odx import read_odx_layer

        odx = node.mapping(("pdx", "variant"))
        pdx_node = _require(odx, "pdx", node)
        variant_node = _require(odx, "variant", node)
        pdx = Path(pdx_node.string())
        if not pdx.is_absolute():
            pdx = self.path.parent / pdx
        try:
            return read_odx_layer(pdx, variant_node.string())
        except DescriptionError as exc:
            target = variant_node if getattr(exc, "about_variant", False) else pdx_node
            target.fail(str(exc))

    def services(self, d: Mapping[str, Node], owner: Node) -> dict[int, frozenset[int]]:
        if "services" not in d:
            if self.odx is not None:
                return dict(self.odx.services)
            owner.fail("missing required key 'services' (or give 'odx')")
        out: dict[int, frozenset[int]] = {}
        for name, subs in d["services"].mapping(list(_SID_BY_NAME)).items():
            values: list[int] = []
            if subs.value is not None:
                for item in subs.sequence():
                    sub = item.integer(minimum=0, maximum=0x7F)
                    if sub in values:
                        item.fail(f"sub-function 0x{sub:02X} given twice")
                    values.append(sub)
            out[_SID_BY_NAME[name]] = frozenset(values)
        return out

    def sessions(self, node: Node | None, services: Mapping[int, frozenset[int]]) -> frozenset[int]:
        if node is None:
            if self.odx is not None and self.odx.sessions:
                return frozenset({0x01, *self.odx.sessions})
            return frozenset({0x01, *services.get(_SESSION_CONTROL, ())})
        values: set[int] = {0x01}
        for item in node.sequence():
            values.add(item.integer(minimum=0x01, maximum=0x7F))
        for sub in services.get(_SESSION_CONTROL, ()):
            if sub not in values:
                node.fail(
                    f"DiagnosticSessionControl serves session 0x{sub:02X}, which sessions "
                    "does not list"
                )
        return frozenset(values)

    def timing(self, node: Node | None) -> tuple[float, float, float | None]:
        if node is None:
            return 50.0, 5000.0, 5000.0
        t = node.mapping(("p2_ms", "p2_star_ms", "s3_ms"))
        p2 = t["p2_ms"].number(minimum=1.0, maximum=10_000.0) if "p2_ms" in t else 50.0
        star = 5000.0
        if "p2_star_ms" in t:
            star = t["p2_star_ms"].number(minimum=1.0, maximum=100_000.0)
        s3: float | None = 5000.0
        if "s3_ms" in t:
            s3 = None if t["s3_ms"].value is None else t["s3_ms"].number(
                minimum=1.0, maximum=100_000.0
            )  # fmt: skip
        return p2, star, s3

    # ------------------------------------------------------------------ DTCs
    def behaviour(self, m: Mapping[str, Node], base: _Behaviour) -> _Behaviour:
        def ms(key: str, default: float | None) -> float | None:
            if key not in m:
                return default
            return None if m[key].value is None else m[key].number(minimum=0, maximum=_MAX_MS)

        def flag(key: str, default: bool) -> bool:
            return m[key].boolean() if key in m else default

        return _Behaviour(
            debounce_ms=ms("debounce_ms", base.debounce_ms),
            confirmation=(
                _confirmation(m["confirmation"]) if "confirmation" in m else base.confirmation
            ),
            heal_ms=ms("heal_ms", base.heal_ms),
            latched=flag("latched", base.latched),
            warning_lamp=flag("warning_lamp", base.warning_lamp),
        )

    def dtcs(self, node: Node | None, defaults: _Behaviour) -> tuple[DtcEntry, ...]:
        if node is None or node.value is None:
            return ()
        seen: dict[int, Node] = {}
        codes: dict[int, Node] = {}
        out: list[DtcEntry] = []
        for item in node.sequence():
            m = item.mapping(_DTC_KEYS)
            number, name, at = self.dtc_number(m, item)
            if number in seen:
                at.fail(f"DTC 0x{number:06X} given twice (first on line {seen[number].line})")
            seen[number] = at
            fault_class = _name_of(_require(m, "class", item), FAULT_CLASSES, "a fault class")
            if "name" in m:
                name = m["name"].string()
            status = None
            if "status_code" in m and m["status_code"].value is not None:
                status = m["status_code"].integer(minimum=1, maximum=0xFFFFFFFF)
                first = codes.setdefault(status, m["status_code"])
                if first is not m["status_code"]:
                    m["status_code"].fail(
                        f"status code 0x{status:X} given twice (first on line {first.line})"
                    )
            b = self.behaviour(m, defaults)
            out.append(
                DtcEntry(number, fault_class, name, b.debounce_ms, b.confirmation, b.heal_ms,
                         b.latched, b.warning_lamp, status)
            )  # fmt: skip
        return tuple(out)

    def dtc_number(self, m: Mapping[str, Node], item: Node) -> tuple[int, str | None, Node]:
        if "number" in m and "odx" in m:
            m["odx"].fail("give either number or odx, not both")
        if "odx" in m:
            layer = self._need_odx(m["odx"])
            short = m["odx"].string()
            if short not in layer.dtc_by_name:
                hint = _closest(short, list(layer.dtc_by_name))
                extra = f" (did you mean {hint!r}?)" if hint else ""
                m["odx"].fail(f"the PDX variant has no DTC {short!r}{extra}")
            number = layer.dtc_by_name[short]
            return number, layer.dtc_texts[number], m["odx"]
        node = _require(m, "number", item)
        number = node.integer(minimum=0x000001, maximum=0xFFFFFE)
        if self.odx is not None and self.odx.dtcs and number not in self.odx.dtcs:
            node.fail(f"the PDX variant has no DTC 0x{number:06X}")
        name = self.odx.dtc_texts.get(number) if self.odx is not None else None
        return number, name, node

    def _need_odx(self, node: Node) -> OdxLayer:
        if self.odx is None:
            node.fail("names an ODX entry, but diagnostics has no 'odx' section")
        return self.odx

    # ------------------------------------------------------------------ DIDs
    def dids(self, node: Node | None, sessions: frozenset[int]) -> tuple[DidEntry, ...]:
        if node is None or node.value is None:
            return ()
        by_name: dict[str, Node] = {}
        by_number: dict[int, Node] = {}
        out: list[DidEntry] = []
        calibration: Node | None = None
        for item in node.sequence():
            m = item.mapping(_DID_KEYS)
            name_node = _require(m, "name", item)
            role = None
            if "role" in m:
                role = _name_of(m["role"], DID_ROLES, "a DID role")
                name = name_node.string()
                if calibration is not None:
                    m["role"].fail(
                        f"a second calibration DID (the first on line {calibration.line})"
                    )
                calibration = m["role"]
            else:
                name = _name_of(name_node, DID_NAMES, "a DID name of the library")
            if name in by_name:
                name_node.fail(f"DID {name} given twice (first on line {by_name[name].line})")
            by_name[name] = name_node
            number, fields, odx_writable, at = self.did_layout(m, item)
            if number in by_number:
                at.fail(f"DID 0x{number:04X} given twice (first on line {by_number[number].line})")
            by_number[number] = at
            writable = role == CALIBRATION_ROLE or odx_writable
            if "writable" in m:
                writable = m["writable"].boolean()
            write_sessions: frozenset[int] = frozenset()
            if "write_sessions" in m:
                values = set()
                for s in m["write_sessions"].sequence():
                    session = s.integer(minimum=1, maximum=0x7F)
                    if session not in sessions:
                        s.fail(f"session 0x{session:02X} is not one of the declared sessions")
                    values.add(session)
                write_sessions = frozenset(values)
            entry = DidEntry(name, number, fields, writable, write_sessions, role)
            self.check_library_fields(entry, m.get("fields", name_node), role)
            out.append(entry)
        return tuple(out)

    def did_layout(
        self, m: Mapping[str, Node], item: Node
    ) -> tuple[int, tuple[FieldLayout, ...], bool, Node]:
        writable = False
        if "odx" in m:
            layer = self._need_odx(m["odx"])
            short = m["odx"].string()
            if short not in layer.did_by_name:
                hint = _closest(short, list(layer.did_by_name))
                extra = f" (did you mean {hint!r}?)" if hint else ""
                m["odx"].fail(f"the PDX variant reads no DID {short!r}{extra}")
            number = layer.did_by_name[short]
            if "did" in m and m["did"].integer() != number:
                m["did"].fail(f"the PDX gives {short} the DID 0x{number:04X}")
            odx_did = layer.dids[number]
            at = m["odx"]
            fields, writable = odx_did.fields, odx_did.writable
        else:
            at = _require(m, "did", item)
            number = at.integer(minimum=0, maximum=0xFFFF)
            fields = ()
            if self.odx is not None and number in self.odx.dids:
                fields, writable = self.odx.dids[number].fields, self.odx.dids[number].writable
        if "fields" in m:
            fields = self.fields(m["fields"])
        elif not fields:
            item.fail("missing required key 'fields'")
        return number, fields, writable, at

    def fields(self, node: Node) -> tuple[FieldLayout, ...]:
        out: list[FieldLayout] = []
        names: dict[str, Node] = {}
        at = 0
        items = node.sequence()
        if not items:
            node.fail("a DID needs at least one field")
        for item in items:
            m = item.mapping()
            type_node = _require(m, "type", item)
            kind_name = type_node.choice(_FIELD_TYPES, "field type")
            allowed: tuple[str, ...]
            if kind_name == "ascii":
                allowed = ("name", "type", "length")
            elif kind_name == "bits":
                allowed = (*_NUMERIC_FIELD_KEYS, "bits")
            else:
                allowed = _NUMERIC_FIELD_KEYS
            item.mapping(allowed)
            name_node = _require(m, "name", item)
            name = name_node.string()
            if name in names:
                name_node.fail(f"field {name} given twice (first on line {names[name].line})")
            names[name] = name_node
            if kind_name == "ascii":
                length = _require(m, "length", item).integer(minimum=1, maximum=255)
                at = (at + 7) // 8 * 8
                out.append(FieldLayout(name, "ascii", length=length, bit_offset=at))
                at += 8 * length
                continue
            kind: FieldKind
            fmt = None
            bit_length = None
            if kind_name == "bits":
                kind = "bits"
                bit_length = _require(m, "bits", item).integer(minimum=1, maximum=32)
            else:
                fmt, _bits = INTEGER_FORMATS[kind_name]
                kind = "int" if kind_name.startswith("int") else "uint"
                at = (at + 7) // 8 * 8
            scale = 1.0
            if "scale" in m:
                scale = m["scale"].number()
                if scale == 0.0:
                    m["scale"].fail("must not be 0")
            offset = m["offset"].number() if "offset" in m else 0.0
            unit = m["unit"].string() if "unit" in m else None
            layout = FieldLayout(name, kind, fmt, None, at, bit_length, scale, offset, unit)
            low, high = _physical_range(layout)
            bounds: dict[str, float] = {}
            for key in ("min", "max"):
                if key in m:
                    value = m[key].number()
                    if not low - abs(scale) * 1e-9 <= value <= high + abs(scale) * 1e-9:
                        m[key].fail(
                            f"{value:g} does not fit a {kind_name} with scale {scale:g} and "
                            f"offset {offset:g} ({low:g} to {high:g})"
                        )
                    bounds[key] = value
            if "min" in bounds and "max" in bounds and bounds["min"] > bounds["max"]:
                m["min"].fail(f"min {bounds['min']:g} is above max {bounds['max']:g}")
            layout = replace(layout, minimum=bounds.get("min"), maximum=bounds.get("max"))
            out.append(layout)
            at += layout.bits
        return tuple(out)

    def check_library_fields(self, entry: DidEntry, at: Node, role: str | None) -> None:
        numeric = [f for f in entry.fields if f.numeric]
        if role == CALIBRATION_ROLE:
            if not numeric:
                at.fail("a calibration DID needs a numeric field")
            return
        name = entry.name
        if name in _ONE_NUMBER and (len(entry.fields) != 1 or not numeric):
            at.fail(f"the library reads {name} as one numeric field")
        if name == "software_version" and all(f.numeric for f in entry.fields):
            at.fail("the library reads software_version as an ascii field")
        for wanted in DID_FIELDS.get(name, ()):
            field = entry.field_named(wanted)
            if field is None or not field.numeric:
                at.fail(f"the library reads {name}.{wanted}: give it a numeric field {wanted!r}")

    # ------------------------------------------------------------------ snapshots
    def snapshot_layouts_from_odx(self, dids: tuple[DidEntry, ...]) -> tuple[DidEntry, ...]:
        """``dids`` and, from the PDX, every DID its snapshot records hold that ``dids`` does
        not name (by its ODX short name: a snapshot check reads it by number)."""
        if self.odx is None:
            return dids
        declared = {d.did for d in dids}
        extra = []
        for numbers in self.odx.snapshots.values():
            for number in numbers:
                if number not in declared and number in self.odx.dids:
                    odx_did = self.odx.dids[number]
                    extra.append(DidEntry(odx_did.short_name, number, odx_did.fields))
                    declared.add(number)
        return (*dids, *extra)

    def snapshots(
        self, node: Node | None, dids: tuple[DidEntry, ...]
    ) -> dict[int, tuple[int, ...]]:
        out: dict[int, tuple[int, ...]] = dict(self.odx.snapshots) if self.odx else {}
        if node is None or node.value is None:
            return out
        seen: dict[int, Node] = {}
        by_name = {d.name: d.did for d in dids}
        numbers = {d.did for d in dids}
        for item in node.sequence():
            m = item.mapping(("record", "dids"))
            record_node = _require(m, "record", item)
            record = record_node.integer(minimum=0x01, maximum=0xFE)
            if record in seen:
                record_node.fail(
                    f"snapshot record 0x{record:02X} given twice (first on line "
                    f"{seen[record].line})"
                )
            seen[record] = record_node
            contents: list[int] = []
            for did_node in _require(m, "dids", item).sequence():
                value = did_node.value
                if isinstance(value, str):
                    if value not in by_name:
                        hint = _closest(value, list(by_name))
                        extra = f" (did you mean {hint!r}?)" if hint else ""
                        did_node.fail(f"{value!r} is not a DID of dids{extra}")
                    contents.append(by_name[value])
                else:
                    number = did_node.integer(minimum=0, maximum=0xFFFF)
                    if number not in numbers:
                        did_node.fail(
                            f"DID 0x{number:04X} is not in dids (its layout decodes the record)"
                        )
                    contents.append(number)
            out[record] = tuple(contents)
        return out


def _require(mapping: Mapping[str, Node], key: str, owner: Node) -> Node:
    if key not in mapping:
        owner.fail(f"missing required key {key!r}")
    return mapping[key]


def _confirmation(node: Node) -> str:
    value = node.value
    if value == "immediate":
        return "immediate"
    if isinstance(value, str) and value.startswith("cycles:"):
        count = value.partition(":")[2]
        if count.isdigit() and 1 <= int(count) <= 255:
            return f"cycles:{int(count)}"
    node.fail(f"{value!r} is not 'immediate' or 'cycles:N' (N from 1 to 255)")


def _physical_range(field: FieldLayout) -> tuple[float, float]:
    lo, hi = raw_range(field)
    a, b = lo * field.scale + field.offset, hi * field.scale + field.offset
    return min(a, b), max(a, b)
