"""Fuzz: garbage datagrams over udp_multicast into the bench, beside python-can's bare recv loop.

In a private network namespace (``tests/netns.py``; root) a sender process puts ``--frames``
datagrams (default 1,000,000) on the ``plant`` bus's group, drawn with a fixed seed from:

* 30 % well-formed python-can frames of the two messages the bench receives there, with random
  payloads (wrong CRC and counter almost always);
* 20 % well-formed frames of random 11-bit ids, any DLC 0-8;
* 10 % frames of one of the bench's own ids (a spoofer);
* 20 % msgpack frames python-can refuses (``dlc: 99``, a negative id, an id of 2^32);
* 20 % random bytes (1-64) that are no msgpack at all.

The receiver is either the bench (``Bench.step_to`` in virtual time, 1 ms steps: receive,
supervise, decode, log to BLF) or the peer, python-can's own loop ``bus.recv(0)`` catching
``CanError`` and doing nothing else.  The sender keeps at most ``--window`` datagrams in flight
(the receiver reports progress through a pipe), so no datagram is dropped by the kernel and
every one must come out counted: for the bench, received + rejected + own echoes == sent.

Printed per receiver: datagrams sent, counted, frames per second of wall time (its receive path
only; the sender's cost is the same for both), and whether it survived.

    python benchmarks/bench_fuzz.py [--frames 1000000] [--window 2000]

Figures are meaningful only as the ratio bench / peer measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

GROUP, PORT = "239.74.163.21", 43141
SPEC = f"udp_multicast:{GROUP},port={PORT}"


def _datagrams(n: int, seed: int) -> list[bytes]:
    import msgpack

    from hil.signal_map import load_signal_map

    plant = load_signal_map(None).buses["plant"]
    rx_ids = [rm.codec.frame_id for rm in plant.receive]
    own_ids = [sm.codec.frame_id for sm in plant.send]
    rng = random.Random(seed)

    def frame(fid: int, data: bytes, dlc: int | None = None) -> bytes:
        return msgpack.packb(
            {
                "timestamp": 0.0,
                "arbitration_id": fid,
                "is_extended_id": False,
                "is_remote_frame": False,
                "is_error_frame": False,
                "channel": None,
                "dlc": len(data) if dlc is None else dlc,
                "data": data,
                "is_fd": False,
                "bitrate_switch": False,
                "error_state_indicator": False,
            },
            use_bin_type=True,
        )

    out = []
    for _ in range(n):
        kind = rng.random()
        if kind < 0.30:
            out.append(frame(rng.choice(rx_ids), rng.randbytes(8)))
        elif kind < 0.50:
            out.append(frame(rng.randrange(0x800), rng.randbytes(rng.randrange(9))))
        elif kind < 0.60:
            out.append(frame(rng.choice(own_ids), rng.randbytes(8)))
        elif kind < 0.80:
            fid, dlc = rng.choice(((0x100, 99), (-1, 8), (1 << 32, 8)))
            out.append(frame(fid, bytes(8), dlc))
        else:
            out.append(rng.randbytes(rng.randrange(1, 65)))
    return out


def role_sender(frames: int, window: int, seed: int) -> None:
    """Send the datagrams, never more than ``window`` ahead of the receiver's count (stdin)."""
    import socket
    import struct

    datagrams = _datagrams(frames, seed)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, struct.pack("@I", 1))
    done = 0
    for i, data in enumerate(datagrams):
        while i - done >= window:
            done = int(sys.stdin.readline())
        sock.sendto(data, (GROUP, PORT))
    print(json.dumps({"sent": frames}), flush=True)


def _report(sender: subprocess.Popen[str], counted: int) -> int:
    """Tell the sender how far the receiver is (it may have finished sending already)."""
    try:
        assert sender.stdin is not None
        sender.stdin.write(f"{counted}\n")
        sender.stdin.flush()
    except BrokenPipeError:
        pass
    return counted


def role_receiver(kind: str, frames: int, seed: int, out: str) -> None:
    """Receive until ``frames`` datagrams are counted; report progress on stdout."""
    import can

    from hil.can.channels import parse_bus_spec

    spec = parse_bus_spec(f"plant={SPEC}")
    sender = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--role",
            "sender",
            "--frames",
            str(frames),
            "--seed",
            str(seed),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert sender.stdin is not None and sender.stdout is not None
    counted = 0
    reported = 0
    t0: float | None = None
    if kind == "bench":
        from hil.bench import Bench, BenchConfig
        from hil.clock import VirtualClock
        from hil.recorder import VIRTUAL_EPOCH_S, CanRecorder

        recorder = CanRecorder(Path(out), ["vehicle", "plant"], start_epoch_s=VIRTUAL_EPOCH_S)
        bench = Bench(
            BenchConfig(buses={"plant": spec}, run_tag="fuzz"), VirtualClock(), recorder=recorder
        )
        counts = bench.counts["plant"]
        t = 0
        while counted < frames:
            t += 1_000_000
            bench.step_to(t)
            malformed = bench.receivers["plant"].rejected.get("malformed", 0)
            counted = counts.received + malformed + counts.own_echoes - counts.sent
            if t0 is None and counted > 0:
                t0 = time.perf_counter()
            if counted - reported >= 500:
                reported = _report(sender, counted)
        wall = time.perf_counter() - (t0 or time.perf_counter())
        bench.close()
        recorder.close()
        detail = bench.frame_counts()["plant"]
    else:
        from hil.can.channels import open_bus

        bus = open_bus(spec)
        errors = frames_ok = 0
        while counted < frames:
            try:
                msg = bus.recv(0)
            except can.CanError:
                errors += 1
                msg = None
                counted += 1
            else:
                if msg is None:
                    continue
                frames_ok += 1
                counted += 1
            if t0 is None:
                t0 = time.perf_counter()
            if counted - reported >= 500:
                reported = _report(sender, counted)
        wall = time.perf_counter() - (t0 or time.perf_counter())
        bus.shutdown()
        detail = {"frames": frames_ok, "errors": errors}
    sent = json.loads(sender.stdout.readline())["sent"]
    sender.wait(timeout=60)
    print(json.dumps({"sent": sent, "counted": counted, "wall_s": wall, "detail": detail}))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--window", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--role", choices=("main", "sender", "bench", "peer"), default="main")
    parser.add_argument("--out", default="")
    args = parser.parse_args()
    if args.role == "sender":
        role_sender(args.frames, args.window, args.seed)
        return 0
    if args.role in ("bench", "peer"):
        role_receiver(args.role, args.frames, args.seed, args.out)
        return 0

    from tests.netns import network_namespace

    with network_namespace() as ns:
        if isinstance(ns, str):
            print(f"bench_fuzz: {ns}", file=sys.stderr)
            return 2
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        results = {}
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            for role in ("peer", "bench"):
                proc = subprocess.run(
                    ns.command(
                        [
                            sys.executable,
                            __file__,
                            "--role",
                            role,
                            "--frames",
                            str(args.frames),
                            "--seed",
                            str(args.seed),
                            "--out",
                            str(Path(tmp) / "fuzz.blf"),
                        ]
                    ),
                    capture_output=True,
                    text=True,
                    env=env,
                    check=False,
                )
                if proc.returncode != 0:
                    print(f"{role}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
                    return 1
                results[role] = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"fuzz: {args.frames:,} datagrams over udp_multicast (seed {args.seed}), in a netns")
    for role, label in (("peer", "python-can bare recv loop"), ("bench", "bench receive path")):
        r = results[role]
        rate = r["counted"] / r["wall_s"] if r["wall_s"] > 0 else float("nan")
        print(
            f"  {label:28s} counted {r['counted']:>9,} of {r['sent']:,} sent, "
            f"{rate:>9,.0f} datagrams/s  {r['detail']}"
        )
    ratio = (results["bench"]["wall_s"] / results["bench"]["counted"]) / (
        results["peer"]["wall_s"] / results["peer"]["counted"]
    )
    print(
        f"  bench cost per datagram / peer's: {ratio:.1f}x (the bench also supervises, "
        "decodes and logs every frame and steps the plant)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
