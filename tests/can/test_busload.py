"""Frame lengths with stuff bits, bus load and achieved cycle times."""

from __future__ import annotations

import can
from hypothesis import given, settings
from hypothesis import strategies as st

from hil.can.busload import _stuffed_length, bus_load, frame_bits


def test_stuffing_of_long_runs() -> None:
    assert _stuffed_length([0] * 5) == 6
    assert _stuffed_length([0] * 98) == 98 + 19  # a stuff bit after every five equal bits
    assert _stuffed_length([1, 0] * 20) == 40  # no run, no stuffing


@settings(max_examples=300, deadline=None)
@given(
    frame_id=st.integers(0, 0x7FF),
    data=st.binary(min_size=0, max_size=8),
)
def test_classic_frame_length_lies_between_nominal_and_worst_case(
    frame_id: int, data: bytes
) -> None:
    n = len(data)
    bits = frame_bits(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
    nominal = 47 + 8 * n  # 44 + 8n frame bits + 3 bits interframe space
    assert nominal <= bits <= nominal + (34 + 8 * n - 1) // 4


def test_periodic_stream_gives_its_cycle_and_load() -> None:
    frames = [
        (
            "veh",
            can.Message(
                timestamp=0.010 * k, arbitration_id=0x100, data=bytes(8), is_extended_id=False
            ),
        )
        for k in range(101)
    ]
    frames.insert(
        50,
        (
            "veh",
            can.Message(timestamp=0.4995, arbitration_id=0x200, data=b"", is_extended_id=False),
        ),
    )
    loads = bus_load(frames, {"veh": 500_000}, duration_s=1.0)
    veh = loads["veh"].as_dict({0x100: "ENG_1"})
    eng = veh["messages"][0]
    assert eng == {
        "id": "0x100",
        "name": "ENG_1",
        "count": 101,
        "cycle_ms_mean": 10.0,
        "cycle_ms_max": 10.0,
    }
    bits = 101 * frame_bits(frames[0][1]) + frame_bits(frames[50][1])
    assert veh["load_pct"] == round(100 * bits / 500_000, 3)
