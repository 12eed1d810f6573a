"""The compiled codec is bit-exact with cantools (random values and random payloads, both
default DBCs and the Motorola/signed/FD/multiplexed test DBC), and applies the value rules:
start values, NaN <-> Init/Error, saturation that never lands on a reserved raw value."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from cantools.database.can import Message as CantoolsMessage
from cantools.database.can import Signal as CantoolsSignal
from hypothesis import assume, given
from hypothesis import strategies as st

from hil.can.codec import BusDatabase, MessageCodec
from hil.can.e2e import crc8_sae_j1850
from hil.resources import dbc_dir
from tests.can.support import HYPOTHESIS as SETTINGS
from tests.can.support import MOTOROLA_DBC

DBS = {
    "vehicle": BusDatabase.load(dbc_dir() / "vehicle.dbc"),
    "plant_io": BusDatabase.load(dbc_dir() / "plant_io.dbc"),
    "motorola": BusDatabase.load(MOTOROLA_DBC),
}
CODECS = [c for db in DBS.values() for c in db.codecs.values()]
IDS = [f"{c.name}" for c in CODECS]


def bit_range(sig: CantoolsSignal) -> tuple[int, int]:
    if sig.is_signed:
        return -(1 << (sig.length - 1)), (1 << (sig.length - 1)) - 1
    return 0, (1 << sig.length) - 1


def reserved_raws(sig: CantoolsSignal) -> set[int]:
    """The spec: Init/Error entries among the two highest raw values of the signal."""
    top = bit_range(sig)[1]
    return {
        int(raw)
        for raw, label in (sig.choices or {}).items()
        if str(label).lower() in ("init", "error") and int(raw) >= top - 1
    }


def active_signals(msg: CantoolsMessage, values: dict[str, float]) -> list[CantoolsSignal]:
    if not msg.is_multiplexed():
        return list(msg.signals)
    mux = int(values.get("Mux", 0))
    return [s for s in msg.signals if not s.multiplexer_ids or mux in s.multiplexer_ids]


def physical_value(draw: st.DrawFn, sig: CantoolsSignal) -> float:
    if sig.is_float:
        return draw(st.floats(-1000, 1000, allow_nan=False, width=32))
    lo_raw, hi_raw = bit_range(sig)
    ends = [lo_raw * sig.scale + sig.offset, hi_raw * sig.scale + sig.offset]
    lo = sig.minimum if sig.minimum is not None else min(ends)
    hi = sig.maximum if sig.maximum is not None else max(ends)
    return draw(st.floats(float(lo), float(hi), allow_nan=False))


def with_crc(codec: MessageCodec, payload: bytes) -> bytes:
    spec = codec.e2e
    assert spec is not None
    rest = payload[: spec.crc_byte] + payload[spec.crc_byte + 1 :]
    crc = crc8_sae_j1850(bytes([spec.data_id & 0xFF, spec.data_id >> 8]) + rest)
    out = bytearray(payload)
    out[spec.crc_byte] = crc
    return bytes(out)


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
@SETTINGS
@given(data=st.data())
def test_encode_is_bit_exact_with_cantools(codec: MessageCodec, data: st.DataObject) -> None:
    msg = codec.cantools_message
    values: dict[str, float] = {}
    if msg.is_multiplexed():
        values["Mux"] = data.draw(st.sampled_from([0, 1]))
    for sig in active_signals(msg, values):
        if sig.name in values:
            continue
        v = physical_value(data.draw, sig)
        if not sig.is_float:
            raw = sig.conversion.numeric_scaled_to_raw(v)
            lo, hi = bit_range(sig)
            assume(lo <= raw <= hi and raw not in reserved_raws(sig))
        values[sig.name] = v
    counter = None
    if codec.e2e is not None:
        counter = data.draw(st.integers(0, codec.e2e.counter_modulo - 1))
        values[codec.e2e.counter_signal] = counter
        values[codec.e2e.crc_signal] = 0
    reference = bytes(msg.encode(values, strict=False))
    if codec.e2e is not None:
        reference = with_crc(codec, reference)
        del values[codec.e2e.crc_signal]
    assert codec.encode(values, counter) == reference


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
@SETTINGS
@given(data=st.data())
def test_decode_is_bit_exact_with_cantools(codec: MessageCodec, data: st.DataObject) -> None:
    msg = codec.cantools_message
    payload = bytearray(data.draw(st.binary(min_size=codec.length, max_size=codec.length)))
    if msg.is_multiplexed():
        payload[0] = (payload[0] & 0xF0) | data.draw(st.sampled_from([0, 1]))
    payload = bytes(payload)
    scaled = msg.decode(payload, decode_choices=False)
    raw = msg.decode(payload, decode_choices=False, scaling=False)
    mine = codec.decode(payload)
    assert set(mine) == set(scaled)
    for sig in active_signals(msg, dict(raw)):
        if not sig.is_float and raw[sig.name] in reserved_raws(sig):
            assert math.isnan(mine[sig.name]), sig.name
        elif sig.is_float and math.isnan(scaled[sig.name]):
            assert math.isnan(mine[sig.name])
        else:
            assert mine[sig.name] == float(scaled[sig.name]), sig.name
            assert type(mine[sig.name]) is float


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
@SETTINGS
@given(data=st.data())
def test_round_trip_within_half_a_resolution(codec: MessageCodec, data: st.DataObject) -> None:
    msg = codec.cantools_message
    values: dict[str, float] = {}
    if msg.is_multiplexed():
        values["Mux"] = data.draw(st.sampled_from([0, 1]))
    special = {codec.e2e.crc_signal, codec.e2e.counter_signal} if codec.e2e else set()
    for sig in active_signals(msg, values):
        if sig.name not in values and sig.name not in special:
            values[sig.name] = physical_value(data.draw, sig)
    decoded = codec.decode(codec.encode(values, 0))
    for name, v in values.items():
        sig = msg.get_signal_by_name(name)
        if sig.is_float:
            assert decoded[name] == pytest.approx(v, rel=1e-6, abs=1e-6)
        else:
            # saturation may move a value by up to two resolutions (reserved values skipped)
            assert abs(decoded[name] - v) <= 2.5 * abs(sig.scale) + 1e-9 * abs(v), name


def raw_of(codec: MessageCodec, payload: bytes, name: str) -> int:
    return int(codec.cantools_message.decode(payload, decode_choices=False, scaling=False)[name])


def physical_limits_raw(sig: CantoolsSignal) -> tuple[int, int]:
    a = sig.conversion.numeric_scaled_to_raw(sig.minimum)
    b = sig.conversion.numeric_scaled_to_raw(sig.maximum)
    lo, hi = bit_range(sig)
    return max(lo, min(a, b)), min(hi, max(a, b))


SATURATING = [
    (db, c.name, s.name)
    for db in DBS
    for c in DBS[db].codecs.values()
    if not c.uses_cantools
    for s in c.cantools_message.signals
    if s.minimum is not None
    and (c.e2e is None or s.name not in (c.e2e.crc_signal, c.e2e.counter_signal))
]


@pytest.mark.parametrize(("db", "message", "signal"), SATURATING)
def test_out_of_range_saturates_inside_range_and_off_reserved_values(
    db: str, message: str, signal: str
) -> None:
    codec = DBS[db].by_name(message)
    sig = codec.cantools_message.get_signal_by_name(signal)
    reserved = reserved_raws(sig)
    lo, hi = physical_limits_raw(sig)
    while hi in reserved:
        hi -= 1
    while lo in reserved:
        lo += 1
    big = 10 * (abs(sig.maximum) + abs(sig.minimum) + 1)
    top, bottom = (hi, lo) if sig.scale > 0 else (lo, hi)
    for value, expected in ((big, top), (math.inf, top), (-big, bottom), (-math.inf, bottom)):
        raw = raw_of(codec, codec.encode({signal: value}, 0), signal)
        assert raw == expected, (value, raw)
        assert raw not in reserved
    # the physical limits themselves never encode to a reserved value either
    for value in (sig.minimum, sig.maximum):
        assert raw_of(codec, codec.encode({signal: value}, 0), signal) not in reserved


def test_accelerator_max_is_not_sent_as_init(vehicle_db: BusDatabase) -> None:
    """The DBC's max (101.6 %) is raw 254 = Init; the encoder stops one step short."""
    codec = vehicle_db.by_name("ENG_1")
    sig = codec.cantools_message.get_signal_by_name("AcceleratorPedal")
    init_raw = next(r for r, label in sig.choices.items() if str(label) == "Init")
    assert sig.conversion.numeric_scaled_to_raw(sig.maximum) == init_raw
    payload = codec.encode({"AcceleratorPedal": sig.maximum}, 0)
    assert raw_of(codec, payload, "AcceleratorPedal") == init_raw - 1


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
def test_nan_encodes_error_and_missing_encodes_start_value(codec: MessageCodec) -> None:
    msg = codec.cantools_message
    for sig in active_signals(msg, {"Mux": 0}):
        if codec.e2e is not None and sig.name in (codec.e2e.crc_signal, codec.e2e.counter_signal):
            continue
        labels = {str(label).lower(): int(raw) for raw, label in (sig.choices or {}).items()}
        reserved = reserved_raws(sig)
        nan_payload = codec.encode({sig.name: math.nan}, 0)
        missing_payload = codec.encode({}, 0)
        start = sig.raw_initial if sig.raw_initial is not None else 0
        if sig.is_float:
            continue
        assert raw_of(codec, missing_payload, sig.name) == start
        if labels.get("error") in reserved:
            assert raw_of(codec, nan_payload, sig.name) == labels["error"]
            assert math.isnan(codec.decode(nan_payload)[sig.name])
        else:
            assert raw_of(codec, nan_payload, sig.name) == start


def test_initial_values_are_physical_with_nan_for_init(motorola_db: BusDatabase) -> None:
    codec = motorola_db.by_name("MOTO_A")
    init = codec.initial_values()
    assert math.isnan(init["A1"]) and math.isnan(init["A7"])  # start value = the Init raw value
    a2 = codec.cantools_message.get_signal_by_name("A2")
    assert init["A2"] == a2.raw_initial * a2.scale + a2.offset  # a signed start value
    a3 = codec.cantools_message.get_signal_by_name("A3")
    assert a3.choices[0] == "Init" and init["A3"] == 0.0  # '0 "Init"' is a state, not reserved
    assert codec.decode(codec.encode({}))["A3"] == 0.0
    init["A2"] = 99.0
    assert codec.initial_values()["A2"] != 99.0  # a copy each time


def test_attributes(
    vehicle_db: BusDatabase, plant_db: BusDatabase, motorola_db: BusDatabase
) -> None:
    eng = vehicle_db.by_name("ENG_1")
    ct = eng.cantools_message
    assert (eng.frame_id, eng.length, eng.is_extended) == (ct.frame_id, ct.length, False)
    assert eng.cycle_time_ms == ct.cycle_time and eng.timeout_factor == 3
    assert eng.e2e is not None and eng.e2e.data_id == ct.dbc.attributes["DataID"].value
    temps = plant_db.by_name("MECH_TEMPS")
    assert temps.timeout_factor == temps.cantools_message.dbc.attributes["TimeoutFactor"].value
    assert vehicle_db.bitrate == vehicle_db.cantools_db.dbc.attributes["Baudrate"].value
    assert motorola_db.bitrate == 250_000  # from the attribute definition's default
    fd = motorola_db.by_name("EXT_FD")
    assert fd.is_extended and fd.is_fd and fd.length == 64 and fd.crc_byte_index() == 1
    assert motorola_db.by_name("NEG").cycle_time_ms is None
    assert motorola_db.by_name("MOTO_E2E").crc_byte_index() == 7
    assert eng.signal_names == tuple(s.name for s in ct.signals)
    assert set(vehicle_db.codecs) == {m.frame_id for m in vehicle_db.cantools_db.messages}


def test_decode_rejects_short_payload_and_ignores_excess(vehicle_db: BusDatabase) -> None:
    codec = vehicle_db.by_name("ENG_1")
    payload = codec.encode({"EngineSpeed": 1000.0}, 1)
    with pytest.raises(ValueError, match="ENG_1"):
        codec.decode(payload[:7])
    assert codec.decode(payload + b"\x00") == codec.decode(payload)
    out: dict[str, float] = {}
    codec.decode_into(payload, out)
    assert out == codec.decode(payload)


def test_by_name_unknown_message(vehicle_db: BusDatabase) -> None:
    from hil.errors import DbcError

    with pytest.raises(DbcError, match="NOPE"):
        vehicle_db.by_name("NOPE")
    with pytest.raises(DbcError, match="Nope"):
        vehicle_db.cantools_signal("ENG_1", "Nope")
    assert vehicle_db.cantools_signal("ENG_1", "EngineSpeed").unit == "rpm"


def test_signed_start_value_as_bit_pattern(tmp_path: Path) -> None:
    """Some tools write a signed start value as its unsigned bit pattern (65531 for -5)."""
    path = tmp_path / "start.dbc"
    path.write_text(
        'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: A\n\nBO_ 256 M: 8 A\n'
        ' SG_ S : 0|16@1- (0.5,0) [-1000|1000] "" A\n\n'
        'BA_DEF_ SG_  "GenSigStartValue" INT -2147483648 2147483647;\n'
        'BA_DEF_DEF_  "GenSigStartValue" 0;\n'
        'BA_ "GenSigStartValue" SG_ 256 S 65531;\n'
    )
    codec = BusDatabase.load(path).by_name("M")
    assert codec.initial_values()["S"] == -2.5
    assert codec.decode(codec.encode({}))["S"] == -2.5
