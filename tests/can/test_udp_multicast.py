"""udp_multicast buses across two processes, inside a network namespace made for the test.

Each bus has its own group and port, so the vehicle and plant buses never hear each other.
Needs root and iproute2 (``ip netns``); skips cleanly where a namespace cannot be made.  No
packet leaves the namespace: it has only its own loopback, with multicast routed to it.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Iterator

import pytest

pytestmark = pytest.mark.netns

SPECS = {
    "vehicle": "vehicle=udp_multicast:239.74.163.2,port=43114",
    "plant": "plant=udp_multicast:239.74.163.3,port=43115",
}
FRAMES = 50

RECEIVER = textwrap.dedent(
    """
    import json, sys, time
    from hil.can.channels import open_bus, parse_bus_spec
    specs = json.loads(sys.argv[1]); n = int(sys.argv[2])
    buses = {name: open_bus(parse_bus_spec(text)) for name, text in specs.items()}
    print("ready", flush=True)
    got = {name: [] for name in buses}
    deadline = time.monotonic() + 20
    try:
        while sum(map(len, got.values())) < 2 * n and time.monotonic() < deadline:
            for name, bus in buses.items():
                msg = bus.recv(0.05)
                if msg is not None:
                    got[name].append([msg.arbitration_id, msg.data.hex()])
    finally:
        for bus in buses.values():
            bus.shutdown()
    print(json.dumps(got), flush=True)
    """
)

SENDER = textwrap.dedent(
    """
    import json, sys
    import can
    from hil.can.channels import open_bus, parse_bus_spec
    specs = json.loads(sys.argv[1]); n = int(sys.argv[2])
    base = {"vehicle": 0x100, "plant": 0x300}
    buses = {name: open_bus(parse_bus_spec(text)) for name, text in specs.items()}
    try:
        for i in range(n):
            for name, bus in buses.items():
                bus.send(can.Message(arbitration_id=base[name] + i, data=bytes([i] * 8),
                                     is_extended_id=False))
    finally:
        for bus in buses.values():
            bus.shutdown()
    """
)


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)


@pytest.fixture
def netns() -> Iterator[str]:
    if shutil.which("ip") is None or os.geteuid() != 0:
        pytest.skip("needs root and iproute2 to make a network namespace")
    name = f"dcthil-can-{os.getpid()}"
    if _ip("netns", "add", name).returncode != 0:
        pytest.skip("cannot create a network namespace here")
    try:
        for cmd in (
            ("link", "set", "lo", "up"),
            ("link", "set", "lo", "multicast", "on"),
            ("route", "add", "224.0.0.0/4", "dev", "lo"),
        ):
            result = _ip("netns", "exec", name, "ip", *cmd)
            if result.returncode != 0:
                pytest.skip(f"cannot set up the namespace: {result.stderr.strip()}")
        yield name
    finally:
        _ip("netns", "delete", name)


def test_two_processes_two_isolated_buses(netns: str) -> None:
    specs = json.dumps(SPECS)
    run_in_ns = ["ip", "netns", "exec", netns, sys.executable, "-c"]
    receiver = subprocess.Popen(
        [*run_in_ns, RECEIVER, specs, str(FRAMES)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert receiver.stdout is not None
        assert receiver.stdout.readline().strip() == "ready"
        subprocess.run([*run_in_ns, SENDER, specs, str(FRAMES)], check=True, timeout=30)
        got = json.loads(receiver.stdout.readline())
    finally:
        receiver.wait(timeout=30)
    assert got["vehicle"] == [[0x100 + i, bytes([i] * 8).hex()] for i in range(FRAMES)]
    assert got["plant"] == [[0x300 + i, bytes([i] * 8).hex()] for i in range(FRAMES)]
