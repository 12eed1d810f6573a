"""Reading a TCU description (``docs/tcu-description.md``) into a :class:`TcuDescription`.

Strict on purpose: a description is what the verdict trusts about the TCU, so a name the
library does not know, a DTC number given twice or a layout that cannot hold its range is one
line naming the file, the line and the key (:class:`~hil.errors.DescriptionError`), never a
silent default.  The YAML is read with the project's reader (:mod:`hil.yaml_source`: safe
YAML, line numbers, no key twice, bounded numbers) and checked against the description's schema
(:mod:`hil.config.description`, where every key is declared); a ``diagnostics.odx`` section is
read with odxtools (:mod:`hil.description.odx`) and the YAML's own entries refine it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from hil.config.description import DESCRIPTION, read_name
from hil.config.schema import Section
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
from hil.description.vocabulary import CALIBRATION_ROLE, DID_NAMES
from hil.errors import DescriptionError, ScenarioError
from hil.input_files import read_input_text
from hil.yaml_source import Node, closest, load_yaml_text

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
        root = load_yaml_text(text, str(path), what="TCU description")
        return _Parser(path, source or str(path)).description(DESCRIPTION.read(root))
    except ScenarioError as exc:
        if isinstance(exc, DescriptionError):
            raise
        raise DescriptionError(str(exc)) from None


def _hint(word: str, options: Iterable[str]) -> str:
    hint = closest(word, list(options))
    return f" (did you mean {hint!r}?)" if hint else ""


@dataclass(frozen=True)
class _Behaviour:
    debounce_ms: float | None = None
    confirmation: str = "immediate"
    heal_ms: float | None = None
    latched: bool = False
    warning_lamp: bool = False


class _Parser:
    """The checked sections of a description (:data:`hil.config.description.DESCRIPTION`)
    into its model: the PDX's layer merged in, and what ties entries together (a DTC or DID
    given twice, a snapshot naming a DID no layout decodes, a library DID's fields)."""

    def __init__(self, path: Path, source: str) -> None:
        self.path = path
        self.source = source
        self.odx: OdxLayer | None = None

    # ------------------------------------------------------------------ top level
    def description(self, top: Section) -> TcuDescription:
        d = top["diagnostics"]
        diagnostics = None if d == "none" else self.diagnostics(d)
        return TcuDescription(
            top["name"], self.source, diagnostics, frozenset(top["capabilities"] or ()),
            top["limp_home"], frozenset(top["status_fields"] or ()),
        )  # fmt: skip

    # ------------------------------------------------------------------ diagnostics
    def diagnostics(self, d: Section) -> Diagnostics:
        if d["odx"] is not None:
            self.odx = self.odx_layer(d["odx"])
        services = self.services(d)
        sessions = self.sessions(d, services)
        t = d["timing"]
        timing = (
            (t["p2_ms"], t["p2_star_ms"], t["s3_ms"]) if t is not None else (50.0, 5000.0, 5000.0)
        )
        defaults = _Behaviour()
        if d["dtc_defaults"] is not None:
            defaults = self.behaviour(d["dtc_defaults"], defaults)
        dtcs = self.dtcs(d["dtcs"] or (), defaults)
        dids = self.dids(d["dids"] or (), sessions)
        dids = self.snapshot_layouts_from_odx(dids)
        snapshots = self.snapshots(d["snapshots"], dids)
        return Diagnostics(
            services=services,
            sessions=sessions,
            p2_ms=timing[0],
            p2_star_ms=timing[1],
            s3_ms=timing[2],
            dtcs=dtcs,
            dids=dids,
            snapshots=snapshots,
            aging_cycles=d["aging_cycles"],
            status_availability_mask=d["status_availability_mask"],
        )

    def odx_layer(self, odx: Section) -> OdxLayer:
        from hil.description.odx import read_odx_layer

        pdx = Path(odx["pdx"])
        if not pdx.is_absolute():
            pdx = self.path.parent / pdx
        try:
            return read_odx_layer(pdx, odx["variant"])
        except DescriptionError as exc:
            target = odx.at("variant") if getattr(exc, "about_variant", False) else odx.at("pdx")
            target.fail(str(exc))

    def services(self, d: Section) -> dict[int, frozenset[int]]:
        if d["services"] is None:
            if self.odx is not None:
                return dict(self.odx.services)
            d.node.fail("missing required key 'services' (or give 'odx')")
        return {_SID_BY_NAME[name]: frozenset(subs or ()) for name, subs in d["services"].items()}

    def sessions(self, d: Section, services: Mapping[int, frozenset[int]]) -> frozenset[int]:
        if d["sessions"] is None:
            if self.odx is not None and self.odx.sessions:
                return frozenset({0x01, *self.odx.sessions})
            return frozenset({0x01, *services.get(_SESSION_CONTROL, ())})
        values: set[int] = {0x01, *d["sessions"]}
        for sub in services.get(_SESSION_CONTROL, ()):
            if sub not in values:
                d.at("sessions").fail(
                    f"DiagnosticSessionControl serves session 0x{sub:02X}, which sessions "
                    "does not list"
                )
        return frozenset(values)

    # ------------------------------------------------------------------ DTCs
    def behaviour(self, m: Section, base: _Behaviour) -> _Behaviour:
        def given(key: str, default: Any) -> Any:
            return m[key] if m.given(key) else default

        return _Behaviour(
            debounce_ms=given("debounce_ms", base.debounce_ms),
            confirmation=given("confirmation", base.confirmation),
            heal_ms=given("heal_ms", base.heal_ms),
            latched=given("latched", base.latched),
            warning_lamp=given("warning_lamp", base.warning_lamp),
        )

    def dtcs(self, items: Sequence[Section], defaults: _Behaviour) -> tuple[DtcEntry, ...]:
        seen: dict[int, Node] = {}
        codes: dict[int, Node] = {}
        out: list[DtcEntry] = []
        for m in items:
            number, name, at = self.dtc_number(m)
            if number in seen:
                at.fail(f"DTC 0x{number:06X} given twice (first on line {seen[number].line})")
            seen[number] = at
            if m.given("name"):
                name = m["name"]
            status = m["status_code"]
            if status is not None:
                first = codes.setdefault(status, m.at("status_code"))
                if first is not m.at("status_code"):
                    m.at("status_code").fail(
                        f"status code 0x{status:X} given twice (first on line {first.line})"
                    )
            b = self.behaviour(m, defaults)
            out.append(
                DtcEntry(number, m["class"], name, b.debounce_ms, b.confirmation, b.heal_ms,
                         b.latched, b.warning_lamp, status)
            )  # fmt: skip
        return tuple(out)

    def dtc_number(self, m: Section) -> tuple[int, str | None, Node]:
        if m.given("odx"):
            at = m.at("odx")
            layer = self._need_odx(at)
            short = m["odx"]
            if short not in layer.dtc_by_name:
                at.fail(f"the PDX variant has no DTC {short!r}{_hint(short, layer.dtc_by_name)}")
            number = layer.dtc_by_name[short]
            return number, layer.dtc_texts[number], at
        node = m.at("number")
        number = m["number"]
        if self.odx is not None and self.odx.dtcs and number not in self.odx.dtcs:
            node.fail(f"the PDX variant has no DTC 0x{number:06X}")
        name = self.odx.dtc_texts.get(number) if self.odx is not None else None
        return number, name, node

    def _need_odx(self, node: Node) -> OdxLayer:
        if self.odx is None:
            node.fail("names an ODX entry, but diagnostics has no 'odx' section")
        return self.odx

    # ------------------------------------------------------------------ DIDs
    def dids(self, items: Sequence[Section], sessions: frozenset[int]) -> tuple[DidEntry, ...]:
        by_name: dict[str, Node] = {}
        by_number: dict[int, Node] = {}
        out: list[DidEntry] = []
        calibration: Node | None = None
        for m in items:
            name_node = m.at("name")
            role = m["role"]
            if role is not None:
                name = m["name"]
                if calibration is not None:
                    m.at("role").fail(
                        f"a second calibration DID (the first on line {calibration.line})"
                    )
                calibration = m.at("role")
            else:
                name = read_name(name_node, DID_NAMES, "a DID name of the library")
            if name in by_name:
                name_node.fail(f"DID {name} given twice (first on line {by_name[name].line})")
            by_name[name] = name_node
            number, fields, odx_writable, at = self.did_layout(m)
            if number in by_number:
                at.fail(f"DID 0x{number:04X} given twice (first on line {by_number[number].line})")
            by_number[number] = at
            writable = m["writable"] if m.given("writable") else (
                role == CALIBRATION_ROLE or odx_writable
            )  # fmt: skip
            write_sessions: frozenset[int] = frozenset()
            if m.given("write_sessions"):
                nodes = m.at("write_sessions").sequence()
                for session, node in zip(m["write_sessions"], nodes, strict=True):
                    if session not in sessions:
                        node.fail(f"session 0x{session:02X} is not one of the declared sessions")
                write_sessions = frozenset(m["write_sessions"])
            entry = DidEntry(name, number, fields, writable, write_sessions, role)
            self.check_library_fields(
                entry, m.at("fields") if m.given("fields") else name_node, role
            )
            out.append(entry)
        return tuple(out)

    def did_layout(self, m: Section) -> tuple[int, tuple[FieldLayout, ...], bool, Node]:
        writable = False
        if m.given("odx"):
            at = m.at("odx")
            layer = self._need_odx(at)
            short = m["odx"]
            if short not in layer.did_by_name:
                at.fail(f"the PDX variant reads no DID {short!r}{_hint(short, layer.did_by_name)}")
            number = layer.did_by_name[short]
            if m.given("did") and m["did"] != number:
                m.at("did").fail(f"the PDX gives {short} the DID 0x{number:04X}")
            odx_did = layer.dids[number]
            fields, writable = odx_did.fields, odx_did.writable
        else:
            if not m.given("did"):
                m.node.fail("missing required key 'did'")
            at = m.at("did")
            number = m["did"]
            fields = ()
            if self.odx is not None and number in self.odx.dids:
                fields, writable = self.odx.dids[number].fields, self.odx.dids[number].writable
        if m.given("fields"):
            fields = self.fields(m["fields"])
        elif not fields:
            m.node.fail("missing required key 'fields'")
        return number, fields, writable, at

    def fields(self, items: Sequence[Section]) -> tuple[FieldLayout, ...]:
        out: list[FieldLayout] = []
        names: dict[str, Node] = {}
        at = 0
        for m in items:
            kind_name = m["type"]
            name, name_node = m["name"], m.at("name")
            if name in names:
                name_node.fail(f"field {name} given twice (first on line {names[name].line})")
            names[name] = name_node
            if kind_name == "ascii":
                at = (at + 7) // 8 * 8
                out.append(FieldLayout(name, "ascii", length=m["length"], bit_offset=at))
                at += 8 * m["length"]
                continue
            layout = self.numeric_field(m, at)
            out.append(layout)
            at = layout.bit_offset + layout.bits
        return tuple(out)

    def numeric_field(self, m: Section, at: int) -> FieldLayout:
        """A bits or integer field at bit ``at`` (an integer one starts on a byte)."""
        kind_name = m["type"]
        kind: FieldKind
        fmt = None
        bit_length = None
        if kind_name == "bits":
            kind = "bits"
            bit_length = m["bits"]
        else:
            fmt, _bits = INTEGER_FORMATS[kind_name]
            kind = "int" if kind_name.startswith("int") else "uint"
            at = (at + 7) // 8 * 8
        scale, offset = m["scale"], m["offset"]
        layout = FieldLayout(m["name"], kind, fmt, None, at, bit_length, scale, offset, m["unit"])
        low, high = _physical_range(layout)
        bounds: dict[str, float] = {}
        for key in ("min", "max"):
            if m.given(key):
                value = m[key]
                if not low - abs(scale) * 1e-9 <= value <= high + abs(scale) * 1e-9:
                    m.at(key).fail(
                        f"{value:g} does not fit a {kind_name} with scale {scale:g} and "
                        f"offset {offset:g} ({low:g} to {high:g})"
                    )
                bounds[key] = value
        if "min" in bounds and "max" in bounds and bounds["min"] > bounds["max"]:
            m.at("min").fail(f"min {bounds['min']:g} is above max {bounds['max']:g}")
        return replace(layout, minimum=bounds.get("min"), maximum=bounds.get("max"))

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
        self, items: Sequence[Section] | None, dids: tuple[DidEntry, ...]
    ) -> dict[int, tuple[int, ...]]:
        out: dict[int, tuple[int, ...]] = dict(self.odx.snapshots) if self.odx else {}
        seen: dict[int, Node] = {}
        by_name = {d.name: d.did for d in dids}
        numbers = {d.did for d in dids}
        for m in items or ():
            record, record_node = m["record"], m.at("record")
            if record in seen:
                record_node.fail(
                    f"snapshot record 0x{record:02X} given twice (first on line "
                    f"{seen[record].line})"
                )
            seen[record] = record_node
            contents: list[int] = []
            for value, did_node in zip(m["dids"], m.at("dids").sequence(), strict=True):
                if isinstance(value, str):
                    if value not in by_name:
                        did_node.fail(f"{value!r} is not a DID of dids{_hint(value, by_name)}")
                    contents.append(by_name[value])
                else:
                    if value not in numbers:
                        did_node.fail(
                            f"DID 0x{value:04X} is not in dids (its layout decodes the record)"
                        )
                    contents.append(value)
            out[record] = tuple(contents)
        return out


def _physical_range(field: FieldLayout) -> tuple[float, float]:
    lo, hi = raw_range(field)
    a, b = lo * field.scale + field.offset, hi * field.scale + field.offset
    return min(a, b), max(a, b)
