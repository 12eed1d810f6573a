"""What a scenario may reach: bus specs in a scenario file stay on this machine; ``--bus`` on
the command line is the user's choice and is not limited.  udp_multicast stays on loopback."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.can.channels import parse_bus_spec, scenario_bus_problem
from hil.cli import main

from .conftest import ROOT

HEAD = "scenario: reach\nduration_s: 1\ntimeline:\n  - {at_s: 0.0, selector: D}\n"


@pytest.mark.parametrize(
    ("spec", "allowed"),
    [
        ("virtual:x", True),
        ("socketcan:vcan0", True),
        ("udp_multicast:239.74.163.2,port=43114", True),
        ("udp_multicast:239.74.163.2,port=43114,hop_limit=1", True),
        ("udp_multicast:239.74.163.2,port=43114,hop_limit=255", False),
        ("udp_multicast:239.74.163.2,port=43114,loopback=false", False),
        ("socketcand:can0,host=203.0.113.7,port=29536", False),
        ("pcan:PCAN_USBBUS1", False),
        ("slcan:/dev/ttyUSB0", False),
    ],
)
def test_which_buses_a_scenario_may_name(spec: str, allowed: bool) -> None:
    assert (scenario_bus_problem(parse_bus_spec(f"vehicle={spec}")) is None) is allowed


def test_a_scenario_naming_a_remote_bus_is_refused_before_anything_opens(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(HEAD + "buses:\n  vehicle: socketcand:can0,host=203.0.113.7,port=29536\n")
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "line 6: buses.vehicle" in err and "give any other with --bus" in err


def test_a_scenario_udp_multicast_with_a_hop_limit_is_refused(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(
        HEAD + "buses:\n  plant: udp_multicast:239.74.163.3,port=43115,hop_limit=255\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    assert "hop_limit=1" in capsys.readouterr().err


def test_an_unknown_interface_in_a_scenario_names_file_and_line(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(HEAD + "buses:\n  vehicle: nosuchiface:x\n")
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: line 6: buses.vehicle" in err and "unknown interface" in err


# --------------------------------------------------------------- udp_multicast stays on loopback
@pytest.fixture
def two_hosts() -> Iterator[tuple[str, str]]:
    """Two network namespaces joined by a veth pair: a bench host (10.99.7.1, default route
    over the veth, as on a LAN) and another host on that segment (10.99.7.2)."""
    import os
    import shutil
    import uuid

    if shutil.which("ip") is None or os.geteuid() != 0:
        pytest.skip("needs root and iproute2 for network namespaces")
    tag = uuid.uuid4().hex[:6]
    bench, other = f"dcthil-b{tag}", f"dcthil-o{tag}"

    def ip(*args: str) -> None:
        subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)

    try:
        ip("netns", "add", bench)
        ip("netns", "add", other)
        ip("link", "add", f"vb{tag}", "type", "veth", "peer", "name", f"vo{tag}")
        ip("link", "set", f"vb{tag}", "netns", bench)
        ip("link", "set", f"vo{tag}", "netns", other)
        for ns, dev, addr in ((bench, f"vb{tag}", "10.99.7.1"), (other, f"vo{tag}", "10.99.7.2")):
            ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
            ip("-n", ns, "link", "set", dev, "up")
            ip("-n", ns, "link", "set", "lo", "up")
        ip("-n", bench, "route", "add", "default", "via", "10.99.7.2")
        ip("-n", other, "route", "add", "224.0.0.0/4", "dev", f"vo{tag}")
    except (subprocess.SubprocessError, OSError) as exc:
        for ns in (bench, other):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, check=False)
        pytest.skip(f"cannot build the two namespaces: {exc}")
    try:
        yield bench, other
    finally:
        for ns in (bench, other):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, check=False)


LISTEN = textwrap.dedent(
    """
    import json, sys, threading, time
    import can
    from hil.can.channels import open_bus, parse_bus_spec
    bus = open_bus(parse_bus_spec(sys.argv[1]))
    local = open_bus(parse_bus_spec(sys.argv[1].replace("vehicle=", "local=")))
    print("ready", flush=True)
    got, errors = [], 0
    # listen until the test says the attack is over (a line on stdin), then 0.5 s more: no
    # fixed window that a slow start of the attacker on a loaded machine could miss
    over = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.readline(), over.set()), daemon=True).start()
    deadline = time.monotonic() + 60  # a bound, should the test never say so
    while time.monotonic() < deadline:
        if over.is_set():
            over.clear()
            deadline = time.monotonic() + 0.5
        try:
            msg = bus.recv(0.05)
        except can.CanError:
            errors += 1
            continue
        if msg is not None:
            got.append(msg.arbitration_id)
        if not got:  # a sender on this host (the same bus spec) still gets through
            local.send(can.Message(arbitration_id=0x321, data=b"\\x01", is_extended_id=False))
    bus.shutdown(); local.shutdown()
    print(json.dumps({"ids": sorted(set(got)), "errors": errors}), flush=True)
    """
)

ATTACK = textwrap.dedent(
    """
    import socket, sys, msgpack
    frame = msgpack.packb({"timestamp": 0.0, "arbitration_id": 0x123, "is_extended_id": False,
        "is_remote_frame": False, "is_error_frame": False, "channel": None, "dlc": 1,
        "data": b"\\x01", "is_fd": False, "bitrate_switch": False,
        "error_state_indicator": False}, use_bin_type=True)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 5)
    for _ in range(20):
        s.sendto(frame, ("239.74.163.9", 43190))   # to the group, from the LAN
        s.sendto(frame, ("10.99.7.1", 43190))      # straight to the port
    """
)


@pytest.mark.netns
@pytest.mark.parametrize("loopback", [True, False])
def test_udp_multicast_hears_only_this_machine(two_hosts: tuple[str, str], loopback: bool) -> None:
    import os

    bench, other = two_hosts
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    spec = "vehicle=udp_multicast:239.74.163.9,port=43190" + ("" if loopback else ",loopback=false")
    listener = subprocess.Popen(
        ["ip", "netns", "exec", bench, sys.executable, "-c", LISTEN, spec],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert listener.stdout is not None
        assert listener.stdout.readline().strip() == "ready"
        subprocess.run(
            ["ip", "netns", "exec", other, sys.executable, "-c", ATTACK],
            check=True,
            env=env,
            timeout=30,
        )
        assert listener.stdin is not None
        listener.stdin.write("over\n")
        listener.stdin.flush()
        result = json.loads(listener.stdout.readline())
    finally:
        listener.wait(timeout=30)
    if loopback:  # the default: the other host's frames never arrive; this host's do
        assert result["ids"] == [0x321]
    else:  # python-can's own behaviour, now only on request: the LAN reaches the bench
        assert 0x123 in result["ids"]
