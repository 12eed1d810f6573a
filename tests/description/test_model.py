"""The description model and its codec: layouts round-trip through udsoncan, look-ups and the
reasons a check is not applicable name what is missing."""

from __future__ import annotations

import pytest
import udsoncan

from hil.description import (
    FAULT_CLASSES,
    Diagnostics,
    DidEntry,
    DtcEntry,
    FieldLayout,
    LayoutCodec,
    TcuDescription,
)
from hil.tcu.dtc import Dtc


def test_fault_classes_are_the_reference_dtc_names() -> None:
    assert list(FAULT_CLASSES) == [code.name for code in Dtc]


def test_integers_with_scale_and_offset_round_trip() -> None:
    codec = LayoutCodec(
        (
            FieldLayout("speed", "uint", "H", scale=0.01, bit_offset=0),
            FieldLayout("temp", "int", "h", scale=0.1, offset=-40.0, bit_offset=16),
        )
    )
    data = codec.encode(123.45, -52.5)
    assert data == bytes.fromhex("3039") + (-125).to_bytes(2, "big", signed=True)
    assert len(codec) == 4
    decoded = codec.decode(data)
    assert decoded["speed"] == pytest.approx(123.45)
    assert decoded["temp"] == pytest.approx(-52.5)


def test_ascii_and_bit_fields_share_a_did() -> None:
    fields = (
        FieldLayout("mode", "bits", bit_offset=0, bit_length=3),
        FieldLayout("flag", "bits", bit_offset=3, bit_length=1),
        FieldLayout("level", "bits", bit_offset=4, bit_length=12, scale=0.5),
        FieldLayout("tag", "ascii", length=4, bit_offset=16),
    )
    codec = LayoutCodec(fields)
    data = codec.encode({"mode": 5, "flag": 1, "level": 100.0, "tag": "AB"})
    assert data == bytes([0b1011_0000, 200]) + b"AB  "
    assert codec.decode(data) == {"mode": 5.0, "flag": 1.0, "level": 100.0, "tag": "AB  "}


def test_encode_saturates_at_the_raw_range() -> None:
    codec = LayoutCodec((FieldLayout("x", "bits", bit_offset=0, bit_length=4),))
    assert codec.encode(99) == bytes([0xF0])
    assert codec.encode(-3) == bytes([0x00])


def test_codec_serves_udsoncan_read_data_by_identifier() -> None:
    entry = DidEntry(
        "gear",
        0x0102,
        (FieldLayout("actual", "uint", "B"), FieldLayout("target", "uint", "B", bit_offset=8)),
    )
    response = udsoncan.Response.from_payload(bytes([0x62, 0x01, 0x02, 3, 4]))
    udsoncan.services.ReadDataByIdentifier.interpret_response(
        response, didlist=[0x0102], didconfig={0x0102: entry.codec()}
    )
    assert response.service_data.values[0x0102] == {"actual": 3.0, "target": 4.0}


def _description(diagnostics: Diagnostics | None) -> TcuDescription:
    return TcuDescription(
        "customer",
        "customer.yaml",
        diagnostics,
        capabilities=frozenset({"kickdown"}),
        status_fields=frozenset({"tcu_state"}),
    )


def test_look_ups_and_reasons() -> None:
    lost_timeout = DtcEntry(0xD51234, "ENGINE_MSG_LOST", status_code=0x11)
    lost_crc = DtcEntry(0xD51235, "ENGINE_MSG_LOST")
    calibration = DidEntry(
        "idle_target", 0x2001, (FieldLayout("rpm", "uint", "H"),), writable=True, role="calibration"
    )
    d = _description(
        Diagnostics(
            services={0x19: frozenset({0x02}), 0x22: frozenset()},
            dtcs=(lost_timeout, lost_crc),
            dids=(calibration,),
            snapshots={0x20: (0x2001,)},
        )
    )
    assert d.dtcs_for("ENGINE_MSG_LOST") == (lost_timeout, lost_crc)
    assert d.lacks_dtc("ENGINE_MSG_LOST") is None
    assert d.lacks_dtc("CLUTCH1_PRESSURE_LOW") == (
        "the TCU description 'customer' declares no DTC of class CLUTCH1_PRESSURE_LOW"
    )
    assert d.did("calibration") is calibration and d.did(0x2001) is calibration
    assert d.did("idle_target") is calibration and d.did("vehicle_speed") is None
    assert (
        d.lacks_did("vehicle_speed")
        == "the TCU description 'customer' declares no DID vehicle_speed"
    )
    assert d.serves(0x19, 0x02) and not d.serves(0x19, 0x06) and d.serves(0x22, 0x00)
    assert d.lacks_service(0x19, 0x06) == (
        "the TCU description 'customer' declares no sub-function 0x06 of service "
        "0x19 ReadDTCInformation"
    )
    assert d.lacks_service(0x11) == (
        "the TCU description 'customer' declares no service 0x11 ECUReset"
    )
    assert d.lacks_snapshot(0x20) is None and d.lacks_snapshot(0x01) is not None
    assert d.lacks_capability("kickdown") is None
    assert (
        d.lacks_capability("creep") == "the TCU description 'customer' declares no capability creep"
    )
    assert d.lacks_status_code("ENGINE_MSG_LOST") == (
        "the TCU description 'customer' declares no status field active_dtc"
    )
    assert d.dtc_for_status_code(0x11) is lost_timeout
    assert set(d.did_config()) == {0x2001}
    assert d.lacks_aging() == "the TCU description 'customer' declares no aging_cycles"


def test_no_diagnostics_makes_every_uds_need_not_applicable() -> None:
    d = _description(None)
    reason = "the TCU description 'customer' declares no diagnostics (diagnostics: none)"
    assert d.lacks_dtc("ENGINE_MSG_LOST") == reason
    assert d.lacks_did("gear") == reason
    assert d.lacks_service(0x19, 0x02) == reason
    assert d.did_config() == {} and d.dtcs_for("ENGINE_MSG_LOST") == ()
