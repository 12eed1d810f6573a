"""The FMI-LS-BUS CAN operation codec against the standard's layouts, byte for byte."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hil.fmi import lsbus


def test_confirm_layout_is_the_standards() -> None:
    # OP code 0x20 (4 bytes LE), total length 12 (header included), ID (4 bytes LE)
    assert lsbus.encode(lsbus.Confirm(0x123)) == bytes.fromhex("200000000c00000023010000")


def test_can_transmit_layout() -> None:
    raw = lsbus.encode(lsbus.CanTransmit(0x1, data=b"\x01\x02\x03\x04"))
    # 0x10, length 16 + 4, id, Ide FALSE, Rtr FALSE, Data Length 4, data
    assert raw == bytes.fromhex("1000000014000000010000000000040001020304")


def test_remote_frame_carries_no_data() -> None:
    raw = lsbus.encode(lsbus.CanTransmit(0x7E1, rtr=True, data_length=8))
    assert raw == bytes.fromhex("1000000010000000e107000000010800")
    (op,) = lsbus.parse_operations(raw)
    assert op == lsbus.CanTransmit(0x7E1, False, True, b"", 8)


def test_the_other_layouts() -> None:
    assert len(lsbus.encode(lsbus.CanFdTransmit(1, data=bytes(12)))) == 17 + 12
    assert len(lsbus.encode(lsbus.CanXlTransmit(1, data=bytes(3)))) == 22 + 3
    assert lsbus.encode(lsbus.BusError(5, 0x05, 0x01, True)) == bytes.fromhex(
        "310000000f00000005000000050101"
    )
    assert lsbus.encode(lsbus.Configuration(1, 500_000)) == bytes.fromhex(
        "400000000d0000000120a10700"
    )
    assert lsbus.encode(lsbus.Configuration(4, 2)) == bytes.fromhex("400000000a0000000402")
    assert lsbus.encode(lsbus.Status(3)) == bytes.fromhex("410000000900000003")
    assert lsbus.encode(lsbus.Wakeup()) == bytes.fromhex("4200000008000000")
    assert lsbus.encode(lsbus.ArbitrationLost(9)) == bytes.fromhex("300000000c00000009000000")
    assert lsbus.encode(lsbus.FormatError(b"\xaa")) == bytes.fromhex("010000000b0000000100aa")


OPERATIONS = st.one_of(
    st.builds(
        lsbus.CanTransmit,
        st.integers(0, 0x7FF),
        st.just(False),
        st.just(False),
        st.binary(max_size=8),
    ),
    st.builds(
        lsbus.CanFdTransmit,
        st.integers(0, 0x1FFFFFFF),
        st.booleans(),
        st.booleans(),
        st.booleans(),
        st.sampled_from([0, 8, 12, 64]).map(bytes),
    ),
    st.builds(lsbus.Confirm, st.integers(0, 2**32 - 1)),
    st.builds(lsbus.ArbitrationLost, st.integers(0, 2**32 - 1)),
    st.builds(
        lsbus.BusError, st.integers(0, 0x7FF), st.integers(1, 6), st.integers(1, 2), st.booleans()
    ),
    st.builds(lsbus.Configuration, st.sampled_from([1, 2, 3]), st.integers(0, 2**32 - 1)),
    st.builds(lsbus.Configuration, st.just(4), st.sampled_from([1, 2])),
    st.builds(lsbus.Status, st.integers(1, 3)),
    st.just(lsbus.Wakeup()),
    st.builds(lsbus.FormatError, st.binary(max_size=40)),
)


@given(st.lists(OPERATIONS, max_size=12))
def test_concatenated_operations_round_trip(ops: list[lsbus.Operation]) -> None:
    assert list(lsbus.parse_operations(b"".join(map(lsbus.encode, ops)))) == ops


def test_a_bad_operation_is_isolated_and_parsing_goes_on() -> None:
    good = lsbus.encode(lsbus.Confirm(1))
    unknown = struct.pack("<II", 0x99, 10) + b"\xab\xcd"
    bad_bool = lsbus.encode(lsbus.CanTransmit(2, data=b"\x00"))[:12] + b"\x07\x00\x01\x00\x00"
    ops = list(lsbus.parse_operations(good + unknown + bad_bool + good))
    assert ops[0] == lsbus.Confirm(1) and ops[3] == lsbus.Confirm(1)
    assert isinstance(ops[1], lsbus.MalformedOperation) and ops[1].raw == unknown
    assert "not a CAN operation" in ops[1].reason
    assert isinstance(ops[2], lsbus.MalformedOperation) and "boolean" in ops[2].reason


@pytest.mark.parametrize(
    "buffer",
    [b"\x10\x00\x00", struct.pack("<II", 0x10, 4), struct.pack("<II", 0x10, 200) + b"x"],
)
def test_an_unreadable_header_ends_the_buffer(buffer: bytes) -> None:
    (op,) = lsbus.parse_operations(buffer)
    assert isinstance(op, lsbus.MalformedOperation) and op.raw == buffer


def test_frame_problems() -> None:
    assert lsbus.frame_problem(lsbus.CanTransmit(0x800)) is not None
    assert lsbus.frame_problem(lsbus.CanTransmit(0x800, ide=True)) is None
    assert lsbus.frame_problem(lsbus.CanTransmit(1, data=bytes(9))) is not None
    assert lsbus.frame_problem(lsbus.CanFdTransmit(1, data=bytes(9))) is not None
    assert lsbus.frame_problem(lsbus.CanFdTransmit(1, data=bytes(64))) is None


@given(st.integers(0, 24 * 3600 * 10**4), st.integers(1, 10**4))
def test_the_step_reaches_the_benchs_time_exactly(start: int, step: int) -> None:
    # bench times are whole multiples of 0.1 ms (the finest step_ms) up to a 24 h run
    from hil.fmi.driver import step_size

    t0, t1 = start * 100_000 / 1e9, (start + step) * 100_000 / 1e9
    h = step_size(t0, t1)
    assert t0 + h >= t1, "the FMU's target below the bench's time: a node would send late"
    # exact wherever a float sum can land on t1 (it lands one ulp above it, never more)
    assert t0 + h == t1 or t0 + h == math.nextafter(t1, math.inf)
