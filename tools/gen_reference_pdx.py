"""Write the reference TCU's diagnostic description as a PDX (ODX 2.2) with odxtools.

Everything comes from the reference TCU's own tables, so the PDX says what the code does:

* the DTC-DOP ``DTC_REF`` holds every DTC of :mod:`hil.tcu.dtc` (trouble code = the 3-byte UDS
  number, short name = the DTC's name, display code = its SAE text, text = what it means);
* one ``ReadDataByIdentifier`` service per DID of :mod:`hil.uds.description` (request 0x22 and
  the DID as coded constants; the positive response's value parameters give the layout:
  standard-length integers with a linear computation (factor = scale) or an ASCII string), and
  a ``WriteDataByIdentifier`` service for the writable one;
* the other services and sub-functions the server serves (:mod:`hil.tcu.uds_server`), one
  service per sub-function, request SID and sub-function as coded constants;
* the snapshot record as an ``ENV-DATA`` of the environment data description ``SNAPSHOTS``: a
  coded constant ``DTCSnapshotRecordNumber`` (the record) and, per DID it holds, a coded constant
  ``DID_xxxx`` (16 bits) followed by the DID's values.

The ECU variant is ``DCT_REF``; ``hil/tcu/reference.pdx`` is this script's output and
``builtin:reference_odx`` reads the description through it
(``tests/description/test_odx.py`` holds the PDX to the code).

    python tools/gen_reference_pdx.py [OUT.pdx]     # default hil/tcu/reference.pdx
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from a checkout: use this checkout's packages
    sys.path.insert(0, str(ROOT))

import odxtools  # noqa: E402
from odxtools.compumethods.compucategory import CompuCategory  # noqa: E402
from odxtools.compumethods.compuinternaltophys import CompuInternalToPhys  # noqa: E402
from odxtools.compumethods.compurationalcoeffs import CompuRationalCoeffs  # noqa: E402
from odxtools.compumethods.compuscale import CompuScale  # noqa: E402
from odxtools.compumethods.identicalcompumethod import IdenticalCompuMethod  # noqa: E402
from odxtools.compumethods.limit import Limit  # noqa: E402
from odxtools.compumethods.linearcompumethod import LinearCompuMethod  # noqa: E402
from odxtools.database import Database  # noqa: E402
from odxtools.dataobjectproperty import DataObjectProperty  # noqa: E402
from odxtools.diagdatadictionaryspec import DiagDataDictionarySpec  # noqa: E402
from odxtools.diaglayercontainer import DiagLayerContainer  # noqa: E402
from odxtools.diaglayers.diaglayertype import DiagLayerType  # noqa: E402
from odxtools.diaglayers.ecuvariant import EcuVariant  # noqa: E402
from odxtools.diaglayers.ecuvariantraw import EcuVariantRaw  # noqa: E402
from odxtools.diagnostictroublecode import DiagnosticTroubleCode  # noqa: E402
from odxtools.diagservice import DiagService  # noqa: E402
from odxtools.dtcdop import DtcDop  # noqa: E402
from odxtools.environmentdata import EnvironmentData  # noqa: E402
from odxtools.environmentdatadescription import EnvironmentDataDescription  # noqa: E402
from odxtools.internalconstr import InternalConstr  # noqa: E402
from odxtools.nameditemlist import NamedItemList  # noqa: E402
from odxtools.odxlink import DocType, OdxDocFragment, OdxLinkId, OdxLinkRef  # noqa: E402
from odxtools.odxtypes import DataType  # noqa: E402
from odxtools.parameters.codedconstparameter import CodedConstParameter  # noqa: E402
from odxtools.parameters.parameter import Parameter  # noqa: E402
from odxtools.parameters.valueparameter import ValueParameter  # noqa: E402
from odxtools.physicaltype import PhysicalType  # noqa: E402
from odxtools.request import Request  # noqa: E402
from odxtools.response import Response, ResponseType  # noqa: E402
from odxtools.standardlengthtype import StandardLengthType  # noqa: E402
from odxtools.text import Text  # noqa: E402
from odxtools.unit import Unit  # noqa: E402
from odxtools.unitspec import UnitSpec  # noqa: E402

from hil.tcu.dtc import UDS_NUMBERS, WHAT, Dtc, iso_text  # noqa: E402
from hil.tcu.uds_server import SERVED  # noqa: E402
from hil.uds.description import DIDS, SNAPSHOT_DIDS, SNAPSHOT_RECORD, DidDefinition  # noqa: E402

VARIANT = "DCT_REF"
OUT = ROOT / "hil" / "tcu" / "reference.pdx"
_FRAGS = [OdxDocFragment("DCT_REF", DocType.CONTAINER)]
_NO_SUBFUNCTION = frozenset({0x14, 0x22, 0x2E})
_SERVICE_NAMES = {
    0x10: "DiagnosticSessionControl",
    0x11: "ECUReset",
    0x14: "ClearDiagnosticInformation",
    0x19: "ReadDTCInformation",
    0x22: "ReadDataByIdentifier",
    0x2E: "WriteDataByIdentifier",
    0x3E: "TesterPresent",
}


def _id(name: str) -> OdxLinkId:
    return OdxLinkId(f"DCT_REF.{name}", _FRAGS)


def _uint(bits: int) -> StandardLengthType:
    return StandardLengthType(base_data_type=DataType.A_UINT32, bit_length=bits)


def _const(name: str, value: int, bits: int, byte: int) -> CodedConstParameter:
    return CodedConstParameter(
        short_name=name, diag_coded_type=_uint(bits), byte_position=byte,
        coded_value_raw=str(value),
    )  # fmt: skip


def _constr(value_type: DataType, low: str, high: str) -> InternalConstr:
    return InternalConstr(
        value_type=value_type,
        lower_limit=Limit(value_raw=low, value_type=value_type),
        upper_limit=Limit(value_raw=high, value_type=value_type),
    )


class _Builder:
    """Collects the ODX objects of the one ECU variant."""

    def __init__(self) -> None:
        self.dops: list[DataObjectProperty] = []
        self.units: dict[str, Unit] = {}
        self.requests: list[Request] = []
        self.responses: list[Response] = []
        self.services: list[DiagService] = []

    # ------------------------------------------------------------------ data
    def unit(self, name: str) -> OdxLinkRef:
        key = "".join(c if c.isalnum() else "_" for c in name)
        if key not in self.units:
            self.units[key] = Unit(odx_id=_id(f"UNIT.{key}"), short_name=key, display_name=name)
        return OdxLinkRef.from_id(self.units[key].odx_id)

    def dops_of(self, definition: DidDefinition) -> list[DataObjectProperty]:
        if definition.text_length:
            dop = DataObjectProperty(
                odx_id=_id(f"DOP.{definition.name}"),
                short_name=definition.name,
                diag_coded_type=StandardLengthType(
                    base_data_type=DataType.A_ASCIISTRING, bit_length=8 * definition.text_length
                ),
                physical_type=PhysicalType(base_data_type=DataType.A_UNICODE2STRING),
                compu_method=IdenticalCompuMethod(
                    category=CompuCategory.IDENTICAL,
                    internal_type=DataType.A_ASCIISTRING,
                    physical_type=DataType.A_UNICODE2STRING,
                ),
            )
            self.dops.append(dop)
            return [dop]
        out = []
        for f in definition.fields:
            signed = f.fmt.islower()
            internal = DataType.A_INT32 if signed else DataType.A_UINT32
            compu = LinearCompuMethod(
                category=CompuCategory.LINEAR,
                internal_type=internal,
                physical_type=DataType.A_FLOAT64,
                compu_internal_to_phys=CompuInternalToPhys(
                    compu_scales=[
                        CompuScale(
                            compu_rational_coeffs=CompuRationalCoeffs(
                                value_type=DataType.A_FLOAT64,
                                numerators=[f.offset, f.scale],
                                denominators=[1.0],
                            ),
                            domain_type=internal,
                            range_type=DataType.A_FLOAT64,
                        )
                    ]
                ),
            )
            constr = raw_constr = None
            if definition.minimum is not None and definition.maximum is not None:
                low, high = definition.minimum, definition.maximum
                constr = _constr(DataType.A_FLOAT64, repr(low), repr(high))  # what a write may set
                raw_constr = _constr(  # the same in raw values (odxtools writes PHYS-CONSTR
                    internal,  # only beside an INTERNAL-CONSTR)
                    str(round((low - f.offset) / f.scale)),
                    str(round((high - f.offset) / f.scale)),
                )
            dop = DataObjectProperty(
                odx_id=_id(f"DOP.{definition.name}.{f.name}"),
                short_name=f"{definition.name}_{f.name}",
                diag_coded_type=StandardLengthType(base_data_type=internal, bit_length=8 * f.size),
                physical_type=PhysicalType(base_data_type=DataType.A_FLOAT64),
                compu_method=compu,
                unit_ref=self.unit(f.unit) if f.unit else None,
                internal_constr=raw_constr,
                physical_constr=constr,
            )
            self.dops.append(dop)
            out.append(dop)
        return out

    def values(self, definition: DidDefinition, dops: list[DataObjectProperty], byte: int
               ) -> list[Parameter]:  # fmt: skip
        names = [definition.name] if definition.text_length else [f.name for f in definition.fields]
        params: list[Parameter] = []
        for name, dop in zip(names, dops, strict=True):
            params.append(ValueParameter(short_name=name, byte_position=byte,
                                         dop_ref=OdxLinkRef.from_id(dop.odx_id)))  # fmt: skip
            byte += dop.diag_coded_type.bit_length // 8  # type: ignore[attr-defined]
        return params

    # ------------------------------------------------------------------ services
    def service(self, name: str, request: list[Parameter], response: list[Parameter]) -> None:
        rq = Request(odx_id=_id(f"RQ.{name}"), short_name=f"RQ_{name}",
                     parameters=NamedItemList(request))  # fmt: skip
        pr = Response(odx_id=_id(f"PR.{name}"), short_name=f"PR_{name}",
                      response_type=ResponseType.POSITIVE,
                      parameters=NamedItemList(response))  # fmt: skip
        self.requests.append(rq)
        self.responses.append(pr)
        self.services.append(
            DiagService(
                odx_id=_id(f"DS.{name}"), short_name=name,
                request_ref=OdxLinkRef.from_id(rq.odx_id),
                pos_response_refs=[OdxLinkRef.from_id(pr.odx_id)],
            )
        )  # fmt: skip

    def did_services(self, definition: DidDefinition, dops: list[DataObjectProperty]) -> None:
        did = _const("DID", definition.did, 16, 1)
        self.service(
            f"Read_{definition.name}",
            [_const("SID", 0x22, 8, 0), did],
            [_const("SID", 0x62, 8, 0), _const("DID", definition.did, 16, 1),
             *self.values(definition, dops, 3)],
        )  # fmt: skip
        if definition.writable:
            self.service(
                f"Write_{definition.name}",
                [_const("SID", 0x2E, 8, 0), _const("DID", definition.did, 16, 1),
                 *self.values(definition, dops, 3)],
                [_const("SID", 0x6E, 8, 0), _const("DID", definition.did, 16, 1)],
            )  # fmt: skip

    def other_services(self) -> None:
        for sid, subs in SERVED.items():
            if sid in (0x22, 0x2E):
                continue  # one service per DID
            name = _SERVICE_NAMES[sid]
            if sid in _NO_SUBFUNCTION:
                request: list[Parameter] = [_const("SID", sid, 8, 0)]
                if sid == 0x14:
                    request.append(_const("GroupOfDTC", 0xFFFFFF, 24, 1))
                self.service(name, request, [_const("SID", sid + 0x40, 8, 0)])
                continue
            for sub in sorted(subs):
                self.service(
                    f"{name}_{sub:02X}",
                    [_const("SID", sid, 8, 0), _const("SubFunction", sub, 8, 1)],
                    [_const("SID", sid + 0x40, 8, 0), _const("SubFunction", sub, 8, 1)],
                )


def build_database() -> Database:
    """The reference TCU's ODX database (one container, one ECU variant ``DCT_REF``)."""
    b = _Builder()
    did_dops: dict[int, list[DataObjectProperty]] = {}
    for definition in DIDS:
        did_dops[definition.did] = b.dops_of(definition)
        b.did_services(definition, did_dops[definition.did])
    b.other_services()
    dtc_dop = DtcDop(
        odx_id=_id("DTCDOP.DTC_REF"),
        short_name="DTC_REF",
        diag_coded_type=_uint(24),
        physical_type=PhysicalType(base_data_type=DataType.A_UINT32),
        compu_method=IdenticalCompuMethod(
            category=CompuCategory.IDENTICAL,
            internal_type=DataType.A_UINT32,
            physical_type=DataType.A_UINT32,
        ),
        dtcs_raw=[
            DiagnosticTroubleCode(
                odx_id=_id(f"DTC.{code.name}"),
                short_name=code.name,
                trouble_code=UDS_NUMBERS[code],
                display_trouble_code=iso_text(UDS_NUMBERS[code]),
                text=Text(text=WHAT[code]),
            )
            for code in Dtc
        ],
    )
    by_did = {d.did: d for d in DIDS}
    snapshot: list[Parameter] = [_const("DTCSnapshotRecordNumber", SNAPSHOT_RECORD, 8, 0)]
    byte = 1
    for number in SNAPSHOT_DIDS:
        definition = by_did[number]
        snapshot.append(_const(f"DID_{number:04X}", number, 16, byte))
        values = b.values(definition, did_dops[number], byte + 2)
        snapshot.extend(values)
        byte += 2 + definition.size
    record = EnvironmentData(
        odx_id=_id(f"ED.SNAPSHOT_{SNAPSHOT_RECORD:02X}"),
        short_name=f"SNAPSHOT_{SNAPSHOT_RECORD:02X}",
        parameters=NamedItemList(snapshot),
        all_value=True,
    )
    env = EnvironmentDataDescription(  # odxtools writes the records by reference (ODX 2.2)
        odx_id=_id("EDD.SNAPSHOTS"),
        short_name="SNAPSHOTS",
        param_snref="DTC",
        env_data_refs=[OdxLinkRef.from_id(record.odx_id)],
    )
    dds = DiagDataDictionarySpec(
        dtc_dops=NamedItemList([dtc_dop]),
        env_data_descs=NamedItemList([env]),
        env_datas=NamedItemList([record]),
        data_object_props=NamedItemList(b.dops),
        unit_spec=UnitSpec(units=NamedItemList(b.units.values())),
    )
    variant = EcuVariant(
        diag_layer_raw=EcuVariantRaw(
            variant_type=DiagLayerType.ECU_VARIANT,
            odx_id=_id(VARIANT),
            short_name=VARIANT,
            long_name="dct-hil reference TCU",
            diag_data_dictionary_spec=dds,
            diag_comms_raw=list(b.services),
            requests=NamedItemList(b.requests),
            positive_responses=NamedItemList(b.responses),
        )
    )
    container = DiagLayerContainer(
        odx_id=OdxLinkId("DLC.DCT_REF", _FRAGS),
        short_name="DCT_REF",
        ecu_variants=NamedItemList([variant]),
    )
    database = Database()
    database.short_name = "dct_hil_reference"
    database._diag_layer_containers = NamedItemList([container])
    database.refresh()
    return database


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path, default=OUT, help=f"default {OUT}")
    args = parser.parse_args(argv)
    odxtools.write_pdx_file(str(args.out), build_database())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
