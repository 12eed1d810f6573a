"""ODX/PDX import: the reference TCU's PDX (written with odxtools from its own tables) loads
back and says what the code does; the description through it equals the YAML one; a PDX odxtools
cannot read, a variant or entry it lacks, is one line naming the file, line and key."""

from __future__ import annotations

import dataclasses
import importlib.util
import shutil
import zipfile
from pathlib import Path
from types import ModuleType

import pytest

from hil.description import load_description
from hil.description.odx import read_odx_layer
from hil.errors import DescriptionError
from hil.tcu.dtc import UDS_NUMBERS, Dtc, iso_text
from hil.tcu.uds_server import SERVED, SESSIONS
from hil.uds.description import DIDS, SNAPSHOT_DIDS, SNAPSHOT_RECORD

ROOT = Path(__file__).resolve().parents[2]
PDX = ROOT / "hil" / "tcu" / "reference.pdx"


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "gen_ref_pdx", ROOT / "tools" / "gen_reference_pdx.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_shipped_pdx_is_the_code() -> None:
    layer = read_odx_layer(PDX, "DCT_REF")
    assert dict(layer.dtcs) == {UDS_NUMBERS[c]: c.name for c in Dtc}
    assert dict(layer.dtc_texts) == {UDS_NUMBERS[c]: iso_text(UDS_NUMBERS[c]) for c in Dtc}
    assert dict(layer.services) == SERVED
    assert layer.sessions == SESSIONS
    assert dict(layer.snapshots) == {SNAPSHOT_RECORD: SNAPSHOT_DIDS}
    assert sorted(layer.dids) == sorted(d.did for d in DIDS)
    for definition in DIDS:
        odx = layer.dids[definition.did]
        assert odx.writable == definition.writable
        codec = dataclasses.replace(
            load_description("builtin:reference").did(definition.did), fields=odx.fields
        ).codec()  # type: ignore[type-var]
        if definition.text_length:
            assert codec.encode("DCTHIL REF 1.2.3") == definition.codec().encode("DCTHIL REF 1.2.3")
            continue
        values = [f.scale * (5 + 2 * i) + f.offset for i, f in enumerate(definition.fields)]
        assert codec.encode(*values) == definition.codec().encode(*values), definition.name


def test_the_shipped_pdx_is_current(tmp_path: Path) -> None:
    out = tmp_path / "regenerated.pdx"
    _tool().main([str(out)])
    assert read_odx_layer(out, "DCT_REF") == read_odx_layer(PDX, "DCT_REF")


def test_the_description_through_the_pdx_is_the_yaml_one() -> None:
    yaml_one = load_description("builtin:reference")
    odx_one = load_description("builtin:reference_odx")
    assert odx_one.source == "builtin:reference_odx"
    assert dataclasses.replace(odx_one, source="") == dataclasses.replace(yaml_one, source="")


def _description(tmp_path: Path, odx: str, rest: str = "") -> Path:
    path = tmp_path / "acme.yaml"
    path.write_text(
        f"tcu_description: 1\nname: acme\ndiagnostics:\n  odx: {odx}\n{rest}",
        encoding="utf-8",
    )
    return path


def _error(path: Path) -> str:
    with pytest.raises(DescriptionError) as caught:
        load_description(path)
    message = str(caught.value)
    assert "\n" not in message
    return message


def test_a_pdx_odxtools_cannot_read(tmp_path: Path) -> None:
    (tmp_path / "bad.pdx").write_bytes(b"not a zip at all")
    path = _description(tmp_path, "{pdx: bad.pdx, variant: DCT_REF}")
    assert _error(path).startswith(
        f"{path}: line 4: diagnostics.odx.pdx: odxtools cannot read {tmp_path / 'bad.pdx'}: "
    )
    broken = tmp_path / "broken.pdx"
    with zipfile.ZipFile(broken, "w") as z:
        z.writestr("index.xml", "<CATALOG><ABLOCKS><ABLOCK>")
    path = _description(tmp_path, "{pdx: broken.pdx, variant: DCT_REF}")
    assert f"diagnostics.odx.pdx: odxtools cannot read {broken}: " in _error(path)
    path = _description(tmp_path, "{pdx: none.pdx, variant: DCT_REF}")
    assert (
        _error(path) == f"{path}: line 4: diagnostics.odx.pdx: no PDX file {tmp_path / 'none.pdx'}"
    )


def test_entries_the_pdx_lacks(tmp_path: Path) -> None:
    shutil.copy(PDX, tmp_path / "ref.pdx")
    path = _description(tmp_path, "{pdx: ref.pdx, variant: DCT_REV}")
    assert _error(path) == (
        f"{path}: line 4: diagnostics.odx.variant: {tmp_path / 'ref.pdx'} has no diagnostic "
        "layer 'DCT_REV' (it has DCT_REF)"
    )
    odx = "{pdx: ref.pdx, variant: DCT_REF}"
    path = _description(
        tmp_path, odx, "  dtcs:\n    - {odx: ENGINE_MSG_LOSS, class: ENGINE_MSG_LOST}\n"
    )
    assert _error(path) == (
        f"{path}: line 6: diagnostics.dtcs[0].odx: the PDX variant has no DTC "
        "'ENGINE_MSG_LOSS' (did you mean 'ENGINE_MSG_LOST'?)"
    )
    path = _description(
        tmp_path, odx, "  dtcs:\n    - {number: 0xC10088, class: ENGINE_MSG_LOST}\n"
    )
    assert _error(path) == (
        f"{path}: line 6: diagnostics.dtcs[0].number: the PDX variant has no DTC 0xC10088"
    )
    path = _description(tmp_path, odx, "  dids:\n    - {name: gear, odx: Read_gears}\n")
    assert _error(path) == (
        f"{path}: line 6: diagnostics.dids[0].odx: the PDX variant reads no DID 'Read_gears' "
        "(did you mean 'Read_gear'?)"
    )


def test_odx_entries_need_an_odx_section(tmp_path: Path) -> None:
    path = tmp_path / "acme.yaml"
    path.write_text(
        "tcu_description: 1\nname: acme\ndiagnostics:\n  services: {ReadDataByIdentifier: []}\n"
        "  dids:\n    - {name: gear, odx: Read_gear}\n",
        encoding="utf-8",
    )
    assert _error(path) == (
        f"{path}: line 6: diagnostics.dids[0].odx: names an ODX entry, but diagnostics has no "
        "'odx' section"
    )


def test_the_pdx_fills_what_the_yaml_leaves_out(tmp_path: Path) -> None:
    shutil.copy(PDX, tmp_path / "ref.pdx")
    path = _description(
        tmp_path, "{pdx: ref.pdx, variant: DCT_REF}",
        "  services: {ReadDataByIdentifier: []}\n"
        "  dtcs:\n    - {number: 0x074692, class: CLUTCH1_PRESSURE_LOW}\n"
        "  dids:\n    - {name: gear, did: 0x0102}\n",
    )  # fmt: skip
    d = load_description(path)
    assert d.diagnostics is not None
    assert dict(d.diagnostics.services) == {0x22: frozenset()}  # the YAML's wins
    assert d.diagnostics.sessions == SESSIONS
    (pressure,) = d.dtcs_for("CLUTCH1_PRESSURE_LOW")
    assert pressure.name == "P0746-92"
    gear = d.did("gear")
    assert gear is not None and [f.name for f in gear.fields] == ["actual", "target"]
    # the snapshot's other DIDs come from the PDX too, named after it, readable by number
    assert d.snapshot_dids(SNAPSHOT_RECORD) == SNAPSHOT_DIDS
    speed = d.did(0x0100)
    assert speed is not None and speed.fields[0].scale == pytest.approx(0.01)


def _bit_field_pdx(path: Path) -> None:
    """A PDX whose DID 0x2011 packs two 4-bit fields in a byte, then a signed byte."""
    from odxtools import write_pdx_file
    from odxtools.compumethods.compucategory import CompuCategory
    from odxtools.compumethods.compuinternaltophys import CompuInternalToPhys
    from odxtools.compumethods.compurationalcoeffs import CompuRationalCoeffs
    from odxtools.compumethods.compuscale import CompuScale
    from odxtools.compumethods.identicalcompumethod import IdenticalCompuMethod
    from odxtools.compumethods.linearcompumethod import LinearCompuMethod
    from odxtools.database import Database
    from odxtools.dataobjectproperty import DataObjectProperty
    from odxtools.diagdatadictionaryspec import DiagDataDictionarySpec
    from odxtools.diaglayercontainer import DiagLayerContainer
    from odxtools.diaglayers.diaglayertype import DiagLayerType
    from odxtools.diaglayers.ecuvariant import EcuVariant
    from odxtools.diaglayers.ecuvariantraw import EcuVariantRaw
    from odxtools.diagservice import DiagService
    from odxtools.nameditemlist import NamedItemList
    from odxtools.odxlink import DocType, OdxDocFragment, OdxLinkId, OdxLinkRef
    from odxtools.odxtypes import DataType
    from odxtools.parameters.valueparameter import ValueParameter
    from odxtools.physicaltype import PhysicalType
    from odxtools.request import Request
    from odxtools.response import Response, ResponseType
    from odxtools.standardlengthtype import StandardLengthType

    tool = _tool()
    frags = [OdxDocFragment("ACME", DocType.CONTAINER)]
    u32, i32 = DataType.A_UINT32, DataType.A_INT32
    nibble = DataObjectProperty(
        odx_id=OdxLinkId("ACME.DOP.nibble", frags), short_name="nibble",
        diag_coded_type=StandardLengthType(base_data_type=u32, bit_length=4),
        physical_type=PhysicalType(base_data_type=u32),
        compu_method=IdenticalCompuMethod(category=CompuCategory.IDENTICAL, internal_type=u32,
                                          physical_type=u32),
    )  # fmt: skip
    temp = DataObjectProperty(
        odx_id=OdxLinkId("ACME.DOP.temp", frags), short_name="temp",
        diag_coded_type=StandardLengthType(base_data_type=i32, bit_length=8),
        physical_type=PhysicalType(base_data_type=DataType.A_FLOAT64),
        compu_method=LinearCompuMethod(
            category=CompuCategory.LINEAR, internal_type=i32, physical_type=DataType.A_FLOAT64,
            compu_internal_to_phys=CompuInternalToPhys(compu_scales=[CompuScale(
                compu_rational_coeffs=CompuRationalCoeffs(
                    value_type=DataType.A_FLOAT64, numerators=[-80.0, 1.0], denominators=[2.0]),
                domain_type=i32, range_type=DataType.A_FLOAT64)]),
        ),
    )  # fmt: skip
    ref = OdxLinkRef.from_id
    request = Request(
        odx_id=OdxLinkId("ACME.RQ.gear", frags), short_name="RQ_gear",
        parameters=NamedItemList(
            [tool._const("SID", 0x22, 8, 0), tool._const("DID", 0x2011, 16, 1)]
        ),
    )  # fmt: skip
    response = Response(
        odx_id=OdxLinkId("ACME.PR.gear", frags), short_name="PR_gear",
        response_type=ResponseType.POSITIVE,
        parameters=NamedItemList([
            tool._const("SID", 0x62, 8, 0), tool._const("DID", 0x2011, 16, 1),
            ValueParameter(short_name="actual", byte_position=3, bit_position=4,
                           dop_ref=ref(nibble.odx_id)),
            ValueParameter(short_name="target", byte_position=3, bit_position=0,
                           dop_ref=ref(nibble.odx_id)),
            ValueParameter(short_name="temp", byte_position=4, dop_ref=ref(temp.odx_id)),
        ]),
    )  # fmt: skip
    service = DiagService(
        odx_id=OdxLinkId("ACME.DS.gear", frags), short_name="GearRead",
        request_ref=ref(request.odx_id), pos_response_refs=[ref(response.odx_id)],
    )  # fmt: skip
    variant = EcuVariant(diag_layer_raw=EcuVariantRaw(
        variant_type=DiagLayerType.ECU_VARIANT, odx_id=OdxLinkId("ACME.V1", frags),
        short_name="ACME_V1",
        diag_data_dictionary_spec=DiagDataDictionarySpec(
            data_object_props=NamedItemList([nibble, temp])),
        diag_comms_raw=[service], requests=NamedItemList([request]),
        positive_responses=NamedItemList([response]),
    ))  # fmt: skip
    database = Database()
    database.short_name = "acme"
    database._diag_layer_containers = NamedItemList([DiagLayerContainer(
        odx_id=OdxLinkId("DLC.ACME", frags), short_name="ACME",
        ecu_variants=NamedItemList([variant]))])  # fmt: skip
    database.refresh()
    write_pdx_file(str(path), database)


def test_bit_fields_and_linear_computations_from_odx(tmp_path: Path) -> None:
    _bit_field_pdx(tmp_path / "acme.pdx")
    path = _description(
        tmp_path, "{pdx: acme.pdx, variant: ACME_V1}",
        "  dids:\n    - {name: gear, odx: GearRead}\n",
    )  # fmt: skip
    d = load_description(path)
    gear = d.did("gear")
    assert gear is not None and gear.did == 0x2011 and gear.size == 2
    assert [(f.name, f.kind, f.bit_offset, f.bits) for f in gear.fields] == [
        ("actual", "bits", 0, 4), ("target", "bits", 4, 4), ("temp", "int", 8, 8)
    ]  # fmt: skip
    assert d.serves(0x22) and d.diagnostics is not None and d.diagnostics.sessions == {0x01}
    decoded = gear.codec().decode(bytes([0x35, 0xF6]))  # raw -10: (-80 - 10) / 2
    assert decoded == {"actual": 3.0, "target": 5.0, "temp": -45.0}
    # odxtools decodes the same response to the same values
    import odxtools

    database = odxtools.load_pdx_file(str(tmp_path / "acme.pdx"))  # kept: odxtools links weakly
    service = database.ecu_variants["ACME_V1"].services["GearRead"]
    theirs = service.positive_responses[0].decode(bytes([0x62, 0x20, 0x11, 0x35, 0xF6]))
    values = {k: float(theirs[k]) for k in ("actual", "target", "temp")}  # type: ignore[arg-type,index]
    assert values == decoded
