"""udp_multicast: a datagram that is not a python-can frame ends neither ``hil run``'s bench
nor ``hil tcu``; a foreign sender of the bench's ids shows up as such.  Runs in a network
namespace made for the test (root and iproute2; skips otherwise): nothing leaves it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.netns import NetNamespace, network_namespace

pytestmark = pytest.mark.netns

ROOT = Path(__file__).resolve().parents[2]

# What an attacker on the segment can send: 16 bytes that are no msgpack frame, and a msgpack
# frame python-can refuses (dlc 99).
INJECT = textwrap.dedent(
    """
    import socket, struct, sys
    import msgpack
    group, port = sys.argv[1], int(sys.argv[2])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, struct.pack("@I", 1))
    sock.sendto(b"\\x00" * 16, (group, port))
    frame = {"timestamp": 0.0, "arbitration_id": 0x7FF, "is_extended_id": False,
             "is_remote_frame": False, "is_error_frame": False, "channel": None, "dlc": 99,
             "data": bytes(8), "is_fd": False, "bitrate_switch": False,
             "error_state_indicator": False}
    sock.sendto(msgpack.packb(frame, use_bin_type=True), (group, port))
    """
)

BENCH = textwrap.dedent(
    """
    import json, subprocess, sys, time
    import can
    from hil.bench import Bench, BenchConfig
    from hil.can.channels import parse_bus_spec
    from hil.clock import VirtualClock
    specs = json.loads(sys.argv[1]); inject = sys.argv[2]
    buses = {n: parse_bus_spec(f"{n}={t}") for n, t in specs.items()}
    bench = Bench(BenchConfig(buses=buses), VirtualClock())
    group, port = specs["plant"].split(":")[1].split(",port=")
    subprocess.run([sys.executable, "-c", inject, group, port], check=True)
    own = next(s.codec for s in bench.map.buses["plant"].send)
    spoofer = can.Bus(interface="udp_multicast", channel=group, port=int(port))
    spoofer.send(can.Message(arbitration_id=own.frame_id, data=bytes(own.length)))
    spoofer.shutdown()
    deadline = time.monotonic() + 20
    t = 0
    while time.monotonic() < deadline:
        t += 1_000_000
        bench.step_to(t)
        c = bench.counts["plant"]
        if c.rejected >= 2 and c.foreign >= 1 and t > 50_000_000:
            break
    bench.close()
    print(json.dumps(bench.frame_counts()))
    """
)


@pytest.fixture
def netns() -> Iterator[NetNamespace]:
    with network_namespace() as ns:
        if isinstance(ns, str):
            pytest.skip(ns)
        yield ns


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def test_the_bench_counts_garbage_datagrams_and_goes_on(netns: NetNamespace) -> None:
    specs = netns.bus_specs(3)
    proc = subprocess.run(
        netns.command([sys.executable, "-c", BENCH, json.dumps(specs), INJECT]),
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    counts = json.loads(proc.stdout)["plant"]
    assert counts["rejected"] == 2  # the 16 bytes and the dlc-99 frame
    assert counts["foreign"] == 1  # the spoofed frame, and none of the bench's own echoes
    assert 0 < counts["own_echoes"] <= counts["sent"]


def test_hil_tcu_survives_garbage_datagrams(netns: NetNamespace) -> None:
    specs = netns.bus_specs(4)
    argv = [sys.executable, "-m", "hil", "tcu", "--duration", "1.5"]
    for name, text in specs.items():
        argv += ["--bus", f"{name}={text}"]
    tcu = subprocess.Popen(netns.command(argv), stderr=subprocess.PIPE, text=True, env=_env())
    try:
        assert tcu.stderr is not None
        assert tcu.stderr.readline().startswith("hil tcu: running")
        for text in specs.values():
            group, port = text.split(":")[1].split(",port=")
            subprocess.run(
                netns.command([sys.executable, "-c", INJECT, group, port]),
                check=True,
                env=_env(),
                timeout=30,
            )
        rest = tcu.stderr.read()
    finally:
        code = tcu.wait(timeout=60)
    assert code == 0, rest
    assert "Traceback" not in rest
    assert "stopped" in rest
