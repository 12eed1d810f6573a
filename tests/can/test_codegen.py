"""The generated packers and unpackers give exactly what ``encode`` and ``decode`` give.

Every message of the default DBCs (with the default map's E2E settings), the foreign MQB and
HKMC matrices (with theirs) and the Motorola/signed test DBC: random physical values (in and out
of range, NaN, infinities, missing), random choices and orders of signals (a name twice too),
random counters and CRC corruption; random payloads for the decoders.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hil.can.codec import BusDatabase, MessageCodec
from hil.resources import dbc_dir
from hil.signal_map import load_signal_map
from tests.can.support import HYPOTHESIS as SETTINGS
from tests.can.support import MOTOROLA_DBC


def _codecs() -> list[MessageCodec]:
    out: dict[tuple[str, int], MessageCodec] = {}
    for map_path in (
        None,
        dbc_dir() / "foreign" / "mqb_map.yaml",
        dbc_dir() / "foreign_hkmc" / "hkmc_map.yaml",
    ):
        signal_map = load_signal_map(map_path)
        for bus_map in signal_map.buses.values():
            for codec in bus_map.db.codecs.values():
                out.setdefault((str(bus_map.db.path), codec.key), codec)
    for codec in BusDatabase.load(MOTOROLA_DBC).codecs.values():
        out.setdefault((str(MOTOROLA_DBC), codec.key), codec)
    return list(out.values())


CODECS = _codecs()
IDS = [f"{c.name}@{c.frame_id:X}" for c in CODECS]


def _value(sig_min: float, sig_max: float) -> st.SearchStrategy[float | None]:
    span = max(abs(sig_min), abs(sig_max), 1.0)
    return st.one_of(
        st.floats(sig_min, sig_max, allow_nan=False),
        st.floats(-4 * span, 4 * span, allow_nan=False),
        st.sampled_from([math.nan, math.inf, -math.inf, None, sig_min, sig_max, 0.0]),
        st.integers(-3, 300),
    )


def _draw_values(data: st.DataObject, codec: MessageCodec) -> tuple[list[str], list[float | None]]:
    signals = {s.name: s for s in codec.cantools_message.signals}
    names = data.draw(st.lists(st.sampled_from(sorted(signals)), max_size=2 * len(signals)))
    values = []
    for name in names:
        sig = signals[name]
        lo = float(sig.minimum) if sig.minimum is not None else -1000.0
        hi = float(sig.maximum) if sig.maximum is not None else 1000.0
        values.append(data.draw(_value(min(lo, hi), max(lo, hi))))
    if codec.cantools_message.is_multiplexed():  # a defined page, or the reference refuses
        mux = next(s.name for s in codec.cantools_message.signals if s.is_multiplexer)
        names.append(mux)
        values.append(data.draw(st.sampled_from(sorted(_mux_pages(codec)))))
    return names, values


def _mux_pages(codec: MessageCodec) -> set[int]:
    pages: set[int] = set()
    for sig in codec.cantools_message.signals:
        pages.update(sig.multiplexer_ids or ())
    return pages


def _as_dict(
    names: list[str], values: list[float | None], *, nonfinite: bool = False
) -> dict[str, float]:
    given_values: dict[str, float] = {}
    for name, value in zip(names, values, strict=True):
        if value is None:
            given_values.pop(name, None)
        elif nonfinite and value in (math.inf, -math.inf):
            given_values[name] = math.nan
        else:
            given_values[name] = value
    return given_values


def _counter(data: st.DataObject, codec: MessageCodec) -> int:
    modulo = codec.e2e.counter_modulo if codec.e2e is not None else 16
    return data.draw(st.integers(0, modulo))


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
@SETTINGS
@given(data=st.data())
def test_packer_is_encode(codec: MessageCodec, data: st.DataObject) -> None:
    names, values = _draw_values(data, codec)
    counter = _counter(data, codec)
    corrupt = data.draw(st.booleans())
    nonfinite = data.draw(st.booleans())
    pack = codec.packer(names, nonfinite_as_error=nonfinite)
    expected = codec.encode(
        _as_dict(names, values, nonfinite=nonfinite), counter, corrupt_crc=corrupt
    )
    assert pack(values, counter, corrupt) == expected


@pytest.mark.parametrize("codec", CODECS, ids=IDS)
@SETTINGS
@given(data=st.data())
def test_unpacker_is_decode(codec: MessageCodec, data: st.DataObject) -> None:
    payload = bytearray(data.draw(st.binary(min_size=codec.length, max_size=codec.length)))
    if codec.cantools_message.is_multiplexed():
        mux = next(s for s in codec.cantools_message.signals if s.is_multiplexer)
        page = data.draw(st.sampled_from(sorted(_mux_pages(codec))))
        payload = bytearray(codec.encode({mux.name: page}, 0)) if mux else payload
    names = data.draw(st.lists(st.sampled_from(codec.signal_names), max_size=12))
    reference = codec.decode(bytes(payload))
    got = codec.unpacker(names)(bytes(payload))
    assert len(got) == len(names)
    for name, value in zip(names, got, strict=True):
        expected = reference.get(name)
        if expected is None or value is None:
            assert value is expected is None, name
        elif math.isnan(expected):
            assert math.isnan(value), name
        else:
            assert value == expected and type(value) is float, name


def test_the_default_messages_get_generated_code() -> None:
    """The fast path is the one taken: straight-line source, not the dict fallback."""
    signal_map = load_signal_map(None)
    for bus_map in signal_map.buses.values():
        for codec in bus_map.db.codecs.values():
            pack = codec.packer(codec.signal_names)
            unpack = codec.unpacker(codec.signal_names)
            assert "Generated pack" in (pack.__doc__ or ""), codec.name
            assert "Generated unpack" in (unpack.__doc__ or ""), codec.name
            assert " for " not in (pack.__doc__ or "") + (unpack.__doc__ or "")


def test_an_unknown_signal_is_refused_at_bind_time() -> None:
    codec = CODECS[0]
    with pytest.raises(ValueError, match=f"message {codec.name} has no signal 'NoSuchSignal'"):
        codec.packer(["NoSuchSignal"])
    with pytest.raises(ValueError, match="NoSuchSignal"):
        codec.unpacker([codec.signal_names[0], "NoSuchSignal"])
