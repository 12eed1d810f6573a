"""What a TCU description can read from an ODX/PDX file (odxtools): DTCs, DIDs, snapshots,
sessions and services of one ECU variant.

ODX says what a diagnostic layer *is* (its services, their requests and responses, its data
objects and DTCs); it has no field for what the library needs besides (fault classes, debounce,
capabilities), which stay in the YAML.  The reading rules (``docs/tcu-description.md``, "ODX
and PDX"):

* **DTCs**: every DTC of the variant's DTC-DOPs: trouble code (the 3-byte UDS number) and short
  name;
* **DIDs**: every service whose request is 0x22 followed by a 16-bit coded constant (the DID);
  the value parameters of its first positive response give the layout: standard-length
  ``A_UINT32``/``A_INT32`` of 8, 16 or 32 bits on a byte (an integer) or any other length or
  bit position (an unsigned bit field), ``A_ASCIISTRING`` (text), with an identical or linear
  computation (physical = (offset + factor x raw) / denominator) and the unit's display name; a
  0x2E service for the same DID makes it writable;
* **services**: every request's SID (the coded constant at byte 0) and, for services with
  sub-functions, the 8-bit coded constant at byte 1; **sessions**: the sub-functions of 0x10;
* **snapshots**: each ``ENV-DATA`` of the variant's environment data descriptions: the coded
  constant ``DTCSnapshotRecordNumber`` is the record, each 16-bit coded constant after it a
  DID, the value parameters after a DID its layout.

:func:`read_odx_layer` raises :class:`~hil.errors.DescriptionError` (one line) for a file
odxtools cannot read, a variant the file lacks, or a layout these rules cannot express.
"""

from __future__ import annotations

import stat
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hil.description.codec import INTEGER_FORMATS
from hil.description.model import FieldKind, FieldLayout
from hil.errors import DescriptionError
from hil.input_files import file_kind

__all__ = ["OdxDid", "OdxLayer", "read_odx_layer"]

_READ_DID = 0x22
_WRITE_DID = 0x2E
_SESSION_CONTROL = 0x10
_WITH_SUBFUNCTION = frozenset({0x10, 0x11, 0x19, 0x27, 0x28, 0x31, 0x3E, 0x85})
_RECORD = "DTCSnapshotRecordNumber"
_FMT = {(kind, bits): fmt for name, (fmt, bits) in INTEGER_FORMATS.items()
        for kind in ("int" if name.startswith("int") else "uint",)}  # fmt: skip


class _VariantError(DescriptionError):
    """The PDX has no such variant (the loader points at ``odx.variant``)."""

    about_variant = True


@dataclass(frozen=True)
class OdxDid:
    short_name: str
    """The short name of its ReadDataByIdentifier service (what ``dids[i].odx`` names)."""
    did: int
    fields: tuple[FieldLayout, ...]
    writable: bool = False


@dataclass(frozen=True)
class OdxLayer:
    """One ECU variant of a PDX, as the description loader uses it."""

    dtcs: Mapping[int, str]
    """DTC number -> short name."""
    dtc_texts: Mapping[int, str]
    """DTC number -> its display trouble code (``P0746-92``), else its short name."""
    dids: Mapping[int, OdxDid]
    services: Mapping[int, frozenset[int]]
    sessions: frozenset[int]
    snapshots: Mapping[int, tuple[int, ...]]

    @property
    def dtc_by_name(self) -> dict[str, int]:
        return {name: number for number, name in self.dtcs.items()}

    @property
    def did_by_name(self) -> dict[str, int]:
        return {d.short_name: number for number, d in self.dids.items()}


def read_odx_layer(path: Path, variant: str) -> OdxLayer:
    """The ECU variant ``variant`` of PDX ``path``."""
    import odxtools

    try:
        mode = path.stat().st_mode
    except OSError:
        raise DescriptionError(f"no PDX file {path}") from None
    if not stat.S_ISREG(mode):  # a FIFO would block the zip reader: named, never opened
        raise DescriptionError(
            f"cannot read PDX file {path}: {file_kind(mode)}, not a regular file"
        )
    try:
        database = odxtools.load_pdx_file(str(path))
    except Exception as exc:  # odxtools' own exceptions, XML and zip errors: one line
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DescriptionError(f"odxtools cannot read {path}: {text[:200]}") from None
    layers = {layer.short_name: layer for layer in database.diag_layers}
    if variant not in layers:
        known = ", ".join(sorted(layers)) or "none"
        raise _VariantError(f"{path} has no diagnostic layer {variant!r} (it has {known})")
    return _Reader(layers[variant]).layer()


class _Reader:
    def __init__(self, layer: Any) -> None:
        self.layer_ = layer
        self.name = layer.short_name

    def layer(self) -> OdxLayer:
        services: dict[int, set[int]] = {}
        dids: dict[int, OdxDid] = {}
        writable: set[int] = set()
        for service in self.layer_.services:
            request = getattr(service, "request", None)
            if request is None:
                continue
            consts = {p.byte_position: p for p in request.parameters if _is_const(p)}
            sid_param = consts.get(0)
            if sid_param is None:
                continue
            sid = int(sid_param.coded_value)
            subs = services.setdefault(sid, set())
            second = consts.get(1)
            if sid in _WITH_SUBFUNCTION and second is not None and _bits(second) == 8:
                subs.add(int(second.coded_value) & 0x7F)
            if sid in (_READ_DID, _WRITE_DID) and second is not None and _bits(second) == 16:
                did = int(second.coded_value)
                if sid == _WRITE_DID:
                    writable.add(did)
                elif service.positive_responses:
                    params = list(service.positive_responses[0].parameters)
                    fields = self.fields(service.short_name, params, data_start=3)
                    dids[did] = OdxDid(service.short_name, did, fields)
        dids = {n: OdxDid(d.short_name, n, d.fields, n in writable) for n, d in dids.items()}
        all_dtcs = [dtc for dop in self._dds("dtc_dops") for dtc in dop.dtcs]
        dtcs = {int(dtc.trouble_code): dtc.short_name for dtc in all_dtcs}
        texts = {
            int(dtc.trouble_code): dtc.display_trouble_code or dtc.short_name for dtc in all_dtcs
        }
        snapshots = self.snapshots(dids)
        return OdxLayer(
            dtcs=dtcs,
            dtc_texts=texts,
            dids=dids,
            services={sid: frozenset(subs) for sid, subs in services.items()},
            sessions=frozenset({0x01, *services.get(_SESSION_CONTROL, ())}),
            snapshots=snapshots,
        )

    def _dds(self, what: str) -> Iterable[Any]:
        dds = getattr(self.layer_, "diag_data_dictionary_spec", None)
        return getattr(dds, what, ()) if dds is not None else ()

    def fields(self, owner: str, params: list[Any], data_start: int) -> tuple[FieldLayout, ...]:
        """The value parameters of ``params`` as a layout whose data starts at byte
        ``data_start`` of the message."""
        out: list[FieldLayout] = []
        at_byte = data_start
        for p in params:
            dop = getattr(p, "dop", None)
            if _is_const(p) or dop is None:
                continue
            out.append(self.field(owner, p, dop, data_start, at_byte))
            at_byte = data_start + (out[-1].bit_offset + out[-1].bits + 7) // 8
        return tuple(out)

    def field(self, owner: str, p: Any, dop: Any, data_start: int, at_byte: int) -> FieldLayout:
        where = f"{self.name}: {owner}.{p.short_name}"
        coded = dop.diag_coded_type
        bits = getattr(coded, "bit_length", None)
        base = str(getattr(getattr(coded, "base_data_type", None), "value", ""))
        if bits is None:
            raise DescriptionError(f"{where}: only standard-length codings are supported")
        byte = p.byte_position if p.byte_position is not None else at_byte
        bit = p.bit_position or 0
        span = (bit + bits + 7) // 8
        offset_bits = (byte - data_start) * 8 + span * 8 - bit - bits
        if offset_bits < 0:
            raise DescriptionError(f"{where}: lies before the data of its DID")
        unit = getattr(getattr(dop, "unit", None), "display_name", None)
        if "ASCIISTRING" in base:
            if bits % 8 or bit:
                raise DescriptionError(f"{where}: an ASCII string must fill whole bytes")
            return FieldLayout(p.short_name, "ascii", length=bits // 8, bit_offset=offset_bits)
        if "INT32" not in base:
            raise DescriptionError(f"{where}: coding {base or 'unknown'} is not supported")
        scale, offset = _linear(where, dop.compu_method)
        low, high = _physical_limits(dop)
        kind: FieldKind = "int" if "UINT32" not in base else "uint"
        fmt = _FMT.get((kind, bits)) if bit == 0 and offset_bits % 8 == 0 else None
        if fmt is None:
            if kind == "int":
                raise DescriptionError(
                    f"{where}: a signed field must be 8, 16 or 32 bits on a byte"
                )
            return FieldLayout(p.short_name, "bits", bit_offset=offset_bits, bit_length=bits,
                               scale=scale, offset=offset, unit=unit, minimum=low,
                               maximum=high)  # fmt: skip
        return FieldLayout(p.short_name, kind, fmt, bit_offset=offset_bits, scale=scale,
                           offset=offset, unit=unit, minimum=low, maximum=high)  # fmt: skip

    def snapshots(self, dids: dict[int, OdxDid]) -> dict[int, tuple[int, ...]]:
        out: dict[int, tuple[int, ...]] = {}
        for description in self._dds("env_data_descs"):
            for env in description.env_datas:
                params = list(env.parameters)
                record = next((p for p in params if p.short_name == _RECORD and _is_const(p)), None)
                if record is None:
                    continue
                numbers: list[int] = []
                groups: list[list[Any]] = []
                for p in params:
                    if p is record:
                        continue
                    if _is_const(p) and _bits(p) == 16:
                        numbers.append(int(p.coded_value))
                        groups.append([p])
                    elif groups:
                        groups[-1].append(p)
                for number, group in zip(numbers, groups, strict=True):
                    if number not in dids:  # a DID no read service describes: its layout here
                        start = (group[0].byte_position or 0) + 2
                        fields = self.fields(env.short_name, group[1:], data_start=start)
                        dids[number] = OdxDid(f"{env.short_name}_DID_{number:04X}", number, fields)
                out[int(record.coded_value)] = tuple(numbers)
        return out


def _is_const(p: Any) -> bool:
    return type(p).__name__ == "CodedConstParameter"


def _bits(p: Any) -> int | None:
    return getattr(p.diag_coded_type, "bit_length", None)


def _physical_limits(dop: Any) -> tuple[float | None, float | None]:
    """The PHYS-CONSTR limits of a DOP (the range the TCU accepts), None where absent."""
    constr = getattr(dop, "physical_constr", None)

    def value(limit: Any) -> float | None:
        raw = getattr(limit, "value_raw", None) if limit is not None else None
        return float(raw) if raw is not None else None

    if constr is None:
        return None, None
    return value(constr.lower_limit), value(constr.upper_limit)


def _linear(where: str, compu: Any) -> tuple[float, float]:
    """(scale, offset) of an identical or linear computation."""
    kind = type(compu).__name__
    if kind == "IdenticalCompuMethod":
        return 1.0, 0.0
    if kind == "LinearCompuMethod":
        segment = compu.segment
        denominator = float(segment.denominator or 1.0)
        return float(segment.factor) / denominator, float(segment.offset) / denominator
    raise DescriptionError(f"{where}: computation {kind} is not supported (identical or linear)")
