"""Bus specs parse to typed options, bad ones give one line, and buses open (or fail) cleanly."""

from __future__ import annotations

import can
import pytest

from hil.can.channels import BusSpec, default_bus_specs, format_bus_spec, open_bus, parse_bus_spec
from hil.errors import BusSpecError


def test_parse_with_typed_options() -> None:
    spec = parse_bus_spec("vehicle=pcan:PCAN_USBBUS1,bitrate=500000,fd=true,data_bitrate=2e6,x=ab")
    assert spec == BusSpec(
        name="vehicle",
        interface="pcan",
        channel="PCAN_USBBUS1",
        options=(("bitrate", 500000), ("fd", True), ("data_bitrate", 2e6), ("x", "ab")),
    )
    assert isinstance(spec.options[0][1], int) and isinstance(spec.options[1][1], bool)
    assert parse_bus_spec(format_bus_spec(spec)) == spec


def test_parse_multicast_and_hex() -> None:
    spec = parse_bus_spec("plant=udp_multicast:239.74.163.2,port=43114,hop_limit=0x1")
    assert (spec.interface, spec.channel) == ("udp_multicast", "239.74.163.2")
    assert spec.kwargs() == {"port": 43114, "hop_limit": 1}
    ipv6 = parse_bus_spec("v=udp_multicast:ff15:7079:7468:6f6e:6465:6d6f:6d63:6173")
    assert ipv6.channel == "ff15:7079:7468:6f6e:6465:6d6f:6d63:6173"


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("udp_multicast:239.74.163.2,port=43114", "must start with a bus name"),
        ("virtual:veh", "must start with a bus name"),
        ("vehicle=", "INTERFACE:CHANNEL"),
        ("vehicle=virtual", "INTERFACE:CHANNEL"),
        ("vehicle=virtual:", "no channel"),
        ("vehicle=nosuchcan:0", "unknown interface 'nosuchcan'"),
        ("vehicle=virtual:veh,bitrate", "must be key=value"),
        ("vehicle=virtual:veh,bitrate=", "must be key=value"),
        ("vehicle=virtual:veh,bit rate=5", "not a python-can argument name"),
        ("vehicle=virtual:veh,a=1,a=2", "given twice"),
        ("vehicle=virtual:veh,channel=x", "given by INTERFACE:CHANNEL"),
        ("ve hicle=virtual:veh", "must be a word"),
    ],
)
def test_bad_spec_gives_one_line(text: str, problem: str) -> None:
    with pytest.raises(BusSpecError) as info:
        parse_bus_spec(text)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"bus spec {text!r}: ")
    assert problem in message


def test_open_virtual_pair_talks_and_does_not_echo() -> None:
    spec = parse_bus_spec("vehicle=virtual:test-channels-pair")
    with open_bus(spec, bitrate=500000) as a, open_bus(spec) as b:
        a.send(can.Message(arbitration_id=0x123, data=b"\x01\x02", is_extended_id=False))
        got = b.recv(0)
        assert got is not None and got.arbitration_id == 0x123 and bytes(got.data) == b"\x01\x02"
        assert a.recv(0) is None  # receive_own_messages is off


def test_default_specs_are_unique_per_run() -> None:
    one, two = default_bus_specs("run-a"), default_bus_specs("run-b")
    assert set(one) == {"vehicle", "plant"}
    assert one["vehicle"].interface == "virtual"
    channels = {s.channel for s in (*one.values(), *two.values())}
    assert len(channels) == 4
    with open_bus(one["vehicle"]) as a, open_bus(two["vehicle"]) as b:
        a.send(can.Message(arbitration_id=1, data=b"", is_extended_id=False))
        assert b.recv(0) is None


def test_open_failure_names_bus_and_reason() -> None:
    spec = BusSpec(name="vehicle", interface="socketcan", channel="nosuchcan0")
    with pytest.raises(BusSpecError) as info:
        open_bus(spec)
    message = str(info.value)
    assert message.startswith("bus 'vehicle' (socketcan:nosuchcan0): ")
    assert "\n" not in message and len(message) > len("bus 'vehicle' (socketcan:nosuchcan0): ")


def test_open_unknown_interface() -> None:
    with pytest.raises(BusSpecError, match=r"^bus 'x' \(bogus:0\): unknown interface"):
        open_bus(BusSpec(name="x", interface="bogus", channel="0"))


def test_missing_driver_or_device_is_a_bus_spec_error() -> None:
    spec = parse_bus_spec("plant=slcan:/nonexistent/tty0,bitrate=1000000")
    with pytest.raises(BusSpecError, match=r"^bus 'plant' \(slcan:/nonexistent/tty0\): \S"):
        open_bus(spec)
