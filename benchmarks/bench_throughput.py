"""Throughput: the bench takes a saturated 1 Mbit/s bus from another process without losing a frame.

In a private network namespace (``tests/netns.py``) two processes run over python-can
``udp_multicast``:

* the sender stands in for a TCU gone wild on the ``plant`` bus: ``--rate`` frames/s (default
  9,000, a saturated 1 Mbit/s bus of 8-byte frames) of the two messages the bench receives there
  (TCU_CLUTCH_CMD, TCU_RAIL_CMD), alternately, each with a correct alive counter and CRC, paced
  in 1 ms batches for ``--seconds`` (default 60) of its own time (a batch it wakes late for
  goes out late, back to back with the next: on a loaded machine the flood comes in bursts);
* the bench, in real time with a 1 ms step: receives, supervises, decodes and logs (BLF) every
  frame while stepping the plant and sending its own messages.

Like is compared with like: the bench runs until the sender has finished and then
:data:`DRAIN_S` more (``--window sender``, the default), so every frame the sender sent was sent
while the bench listened.  Until 2026-12-16 the bench ran a fixed ``--seconds`` + 3 s
(``--window fixed`` keeps that): on a loaded machine the sender's start-up (its imports) and its
own lag pushed its last frames past the bench's end, and those counted as lost (measured: 34,389
"lost" at load 4.5, every one sent after the bench closed its socket, none dropped by the
kernel).  So each lost frame is now attributed: dropped by the kernel (the ``drops`` column of
``/proc/net/udp`` for the bench's socket: a full receive buffer), still queued on the socket
when the bench stopped, or sent after it closed the socket (the rest); and the sender's first
and last send are printed against the bench's run (one monotonic clock for both processes).

Printed: frames sent vs received (lost = sent - received, attributed as above), the sender's
achieved rate, frames rejected and alive-counter gaps seen by supervision, frames logged, the
bench's step lateness and CPU use, and its memory over the run (RSS and Python's allocated
blocks, sampled every second: bounded means the last sample is not above the one after the
first 10 % of the run by more than a few MB).

    python benchmarks/bench_throughput.py [--seconds 60] [--rate 9000] [--window sender|fixed]
                                          [--rt-priority N] [--mlock] [--cpus LIST] [--compiled]

Needs root (``ip netns``).  Targets (issue 17): zero frames lost, bounded memory, and the pace
holds: p99 step lateness <= 1 ms, <= 1 % of steps overrun.  ``--rt-priority N --mlock --cpus
LIST`` give the bench process the options of ``hil run --realtime``; ``--compiled`` runs it
with the optional compiled plant (``tools/compile_plant.py``, built into a temporary folder
first); the line of bench process options says which plant ran.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FLOOD_MESSAGES = ("TCU_CLUTCH_CMD", "TCU_RAIL_CMD")
#: How long the bench keeps stepping after the sender has finished: every frame sent is then in
#: its socket's queue or already taken, so "lost" compares like with like.
DRAIN_S = 0.5


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def role_sender(spec: str, seconds: float, rate: int) -> None:
    """Send ``rate`` frames/s for ``seconds``; print how many were sent (JSON)."""
    from hil.can.channels import open_bus, parse_bus_spec
    from hil.can.frame import Frame
    from hil.clock import RealTimeClock
    from hil.signal_map import load_signal_map

    plant = load_signal_map(None).buses["plant"]
    codecs = [rm.codec for rm in plant.receive if rm.codec.name in FLOOD_MESSAGES]
    # every payload a message can carry (static values, each alive counter), built once
    payloads = []
    for codec in codecs:
        modulo = codec.e2e.counter_modulo if codec.e2e is not None else 1
        payloads.append([codec.encode({}, c) for c in range(modulo)])
    bus = open_bus(parse_bus_spec(f"plant={spec}"))
    clock = RealTimeClock()
    print("ready", flush=True)
    per_ms = rate / 1000
    sent = 0
    counters = [0] * len(codecs)
    owed = 0.0
    t = 0
    end = int(seconds * 1e9)
    late_batches = 0  # 1 ms batches sent > 1 ms after their time (the sender was starved)
    max_late_ns = 0
    first_ns = time.monotonic_ns()
    while t < end:
        t += 1_000_000
        late = clock.wait_until(t)
        late_batches += late > 1_000_000
        max_late_ns = max(max_late_ns, late)
        owed += per_ms
        while owed >= 1:
            owed -= 1
            i = sent % len(codecs)
            codec = codecs[i]
            data = payloads[i][counters[i]]
            counters[i] = (counters[i] + 1) % len(payloads[i])
            bus.send(Frame.data_frame(codec.frame_id, data))
            sent += 1
    last_ns = time.monotonic_ns()
    bus.shutdown()
    report = {
        "sent": sent,
        "seconds": seconds,
        "first_send_ns": first_ns,
        "last_send_ns": last_ns,
        "late_batches": late_batches,
        "max_late_ns": max_late_ns,
    }
    print(json.dumps(report), flush=True)


def _kernel_drops(bus: Any) -> int | None:
    """The kernel's count of datagrams dropped on ``bus``'s socket (the ``drops`` column of
    /proc/net/udp for its inode: a full receive buffer), None where that cannot be read."""
    try:
        inode = os.fstat(bus.fileno()).st_ino
        for path in ("/proc/net/udp", "/proc/net/udp6"):
            with open(path) as f:
                for line in f.readlines()[1:]:
                    cols = line.split()
                    if int(cols[9]) == inode:
                        return int(cols[-1])
    except (OSError, ValueError, IndexError, NotImplementedError):
        return None
    return None


def role_bench(specs: dict[str, str], seconds: float, work: Path, rt: dict[str, Any]) -> None:
    """The bench in real time on udp_multicast (as ``hil run --realtime`` builds it: staggered
    first sends, frames at their tick; ``rt``: the process priority options) until told to stop
    on stdin (the sender is done), then :data:`DRAIN_S` more so every frame sent reaches it;
    ``seconds`` only bounds a run nobody stops.  Its figures as JSON."""
    import threading

    from hil.python_can_import import import_python_can_without_mf4

    # as the hil command starts (hil.cli.console_main): python-can without its MF4 module's
    # asammdf (pandas, canmatrix: 60 MiB of the process), which a run that logs BLF never uses
    import_python_can_without_mf4()
    import plant
    from hil.bench import Bench, BenchConfig
    from hil.can.channels import parse_bus_spec
    from hil.clock import ProcessPriority, RealTimeClock, apply_process_priority
    from hil.recorder import CanRecorder

    for line in apply_process_priority(ProcessPriority(**rt)):
        print(line, file=sys.stderr, flush=True)

    buses = {name: parse_bus_spec(f"{name}={spec}") for name, spec in specs.items()}
    recorder = CanRecorder(work / "can.blf", list(buses), start_epoch_s=time.time())
    samples: list[tuple[float, int, int]] = []

    def sample_memory(bench: Bench, t_ns: int) -> None:
        samples.append((t_ns / 1e9, _rss_bytes(), sys.getallocatedblocks()))

    stop_after_ns: list[int] = []  # monotonic time after which the bench stops (once told)

    def wait_for_stop() -> None:
        if sys.stdin.readline().strip() != "stop":  # closed without a word: run on
            return
        stop_after_ns.append(time.monotonic_ns() + int(DRAIN_S * 1e9))

    def should_stop() -> bool:
        return bool(stop_after_ns) and time.monotonic_ns() >= stop_after_ns[0]

    clock = RealTimeClock()
    config = BenchConfig(buses=buses, run_tag="throughput", tx_phase="spread", tx_at_tick=True)
    with Bench(config, clock, recorder=recorder) as bench:
        bench.add_observer(1_000_000_000, sample_memory)
        threading.Thread(target=wait_for_stop, daemon=True).start()
        print("ready", flush=True)
        bench.clock = RealTimeClock()
        cpu0, wall0 = time.process_time(), time.perf_counter()
        start_ns = time.monotonic_ns()
        bench.run(int(seconds * 1e9), should_stop=should_stop)
        end_ns = time.monotonic_ns()
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
        plant_bus = bench.buses["plant"]
        drops = _kernel_drops(plant_bus)
        flood_ids = {
            rm.codec.frame_id
            for rm in bench.map.buses["plant"].receive
            if rm.codec.name in FLOOD_MESSAGES
        }
        unread = 0  # flood frames queued on the socket but not taken when the bench stopped
        while (msg := plant_bus.recv(0)) is not None:
            unread += msg.arbitration_id in flood_ids
        counts = bench.frame_counts()
        rx = bench.rx_counts()["plant"]
        timing = bench.timing.as_dict()
        told = bool(stop_after_ns)
    recorder.close()
    print(
        json.dumps(
            {
                "received": counts["plant"]["received"],
                "rejected": counts["plant"]["rejected"],
                "logged": counts["plant"]["logged"],
                "sent_by_bench": counts["plant"]["sent"],
                "lost_frames": rx["lost_frames"],
                "rx_rejected_reasons": rx["rejected"],
                "blf_bytes": (work / "can.blf").stat().st_size,
                "memory": samples,
                "maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                "cpu_share": cpu / wall,
                "timing": timing,
                "start_ns": start_ns,
                "end_ns": end_ns,
                "kernel_drops": drops,
                "unread": unread,
                "stopped_when_told": told,
                "plant": "compiled" if plant.compiled() else "python",
            }
        ),
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rate", type=int, default=9000, help="frames per second sent")
    parser.add_argument("--rt-priority", type=int, metavar="N", help="bench under SCHED_FIFO N")
    parser.add_argument("--mlock", action="store_true", help="bench with locked memory")
    parser.add_argument("--cpus", metavar="LIST", help="pin the bench to these CPUs, e.g. 1")
    parser.add_argument(
        "--window",
        choices=("sender", "fixed"),
        default="sender",
        help="sender (default): the bench stops 0.5 s after the sender is done; fixed: the "
        "bench runs SECONDS + 3 s whatever the sender does (the accounting before 2026-12-16)",
    )
    parser.add_argument("--compiled", action="store_true", help="bench with the compiled plant")
    parser.add_argument("--plant-path", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--rt", help=argparse.SUPPRESS)
    parser.add_argument("--role", choices=("sender", "bench"), help=argparse.SUPPRESS)
    parser.add_argument("--specs", help=argparse.SUPPRESS)
    parser.add_argument("--work", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.plant_path is not None:  # the compiled plant's folder, before this checkout
        sys.path.insert(0, str(args.plant_path))
    if args.role == "sender":
        role_sender(args.specs, args.seconds, args.rate)
        return
    if args.role == "bench":
        role_bench(json.loads(args.specs), args.seconds, args.work, json.loads(args.rt))
        return
    cpus = [int(c) for c in args.cpus.split(",")] if args.cpus else None
    rt = {"fifo_priority": args.rt_priority, "lock_memory": args.mlock, "cpus": cpus}

    from tests.netns import network_namespace

    me = [sys.executable, str(Path(__file__).resolve())]
    load0 = os.getloadavg()
    with network_namespace() as ns, tempfile.TemporaryDirectory() as tmp:
        if isinstance(ns, str):
            raise SystemExit(f"cannot run: {ns}")
        specs = ns.bus_specs(0)
        plant_path: list[str] = []
        if args.compiled:
            # imported here, not at the top: bench_plant imports the plant, and the bench role
            # (this script again) must import it only once --plant-path is on sys.path
            from bench_plant import compiled_plant

            built = compiled_plant(Path(tmp) / "cp")
            if built is None:
                raise SystemExit("cannot run: the compiled plant could not be built")
            plant_path = ["--plant-path", str(built)]
        bench = subprocess.Popen(
            [
                *ns.command([*me, "--role", "bench", "--specs", json.dumps(specs)]),
                *plant_path,
                "--seconds",
                str(args.seconds + 3 if args.window == "fixed" else args.seconds + 60),
                "--work",
                tmp,
                "--rt",
                json.dumps(rt),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=ROOT,
        )
        assert bench.stdin is not None
        assert bench.stdout is not None and bench.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        sender = subprocess.run(
            [
                *ns.command([*me, "--role", "sender", "--specs", specs["plant"]]),
                "--seconds",
                str(args.seconds),
                "--rate",
                str(args.rate),
            ],
            capture_output=True,
            text=True,
            cwd=ROOT,
            check=True,
        )
        flood = json.loads(sender.stdout.strip().splitlines()[-1])
        sent = flood["sent"]
        out, _ = bench.communicate(
            "stop\n" if args.window == "sender" else "", timeout=args.seconds + 90
        )
        got = json.loads(out.strip().splitlines()[-1])
    load1 = os.getloadavg()

    memory = got["memory"]
    early = memory[max(0, len(memory) // 10)]
    last = memory[-1]
    peak_rss = max(m[1] for m in memory)
    lost = sent - got["received"]
    timing = got["timing"]
    print(
        f"throughput benchmark: {args.rate} frames/s on 'plant' for {args.seconds:g} s from "
        "another "
        f"process (udp_multicast, netns); load average {load0[0]:.2f} before, {load1[0]:.2f} after"
    )
    options = [f"{k}={v}" for k, v in rt.items() if v]
    print(
        f"  bench process options: {', '.join(options) if options else 'none'}; "
        f"plant: {got['plant']}"
    )
    print(f"  frames sent by the flooding process    {sent:>10,}")
    print(f"  frames received by the bench           {got['received']:>10,}   lost {lost}")
    drops = got["kernel_drops"]
    after = lost - (drops or 0) - got["unread"]
    print(
        f"    of the lost: dropped by the kernel (full socket buffer) "
        f"{'unknown' if drops is None else drops}, queued but unread when the bench stopped "
        f"{got['unread']}, sent after the bench closed its socket {after}"
    )
    print(
        f"  sender: {flood['first_send_ns'] / 1e9 - got['start_ns'] / 1e9:+.2f} s to "
        f"{flood['last_send_ns'] / 1e9 - got['start_ns'] / 1e9:+.2f} s of the bench's run "
        f"(0 to {(got['end_ns'] - got['start_ns']) / 1e9:.2f} s, window {args.window}); "
        f"{flood['sent'] / ((flood['last_send_ns'] - flood['first_send_ns']) / 1e9):,.0f} "
        f"frames/s, {flood['late_batches']} of its 1 ms batches sent > 1 ms late (it catches up "
        f"back to back; latest {flood['max_late_ns'] / 1e6:.1f} ms)"
    )
    print(
        f"  rejected by supervision                {got['rejected']:>10,}   "
        f"{got['rx_rejected_reasons']}"
    )
    print(f"  alive-counter gaps (lost_frames)       {got['lost_frames']:>10,}")
    print(
        f"  frames logged on 'plant' (rx + tx)     {got['logged']:>10,}   "
        f"BLF {got['blf_bytes']:,} bytes"
    )
    print(
        f"  RSS at {early[0]:.0f} s / at {last[0]:.0f} s / peak   {early[1] / 2**20:7.1f} / "
        f"{last[1] / 2**20:.1f} / {peak_rss / 2**20:.1f} MiB"
    )
    print(
        f"  Python allocated blocks {early[0]:.0f} s / {last[0]:.0f} s      "
        f"{early[2]:,} / {last[2]:,}"
    )
    print(
        f"  bench step lateness p50 / p99 / max    {timing['lateness_p50_us']:.0f} / "
        f"{timing['lateness_p99_us']:.0f} / {timing['lateness_max_us']:.0f} us, "
        f"overruns {timing['overruns']}, CPU {got['cpu_share']:.2f} core"
    )
    bounded = last[1] - early[1] < 8 * 2**20
    ok = lost == 0 and got["rejected"] == 0 and got["lost_frames"] == 0 and bounded
    print(f"target (zero lost, bounded memory): {'met' if ok else 'NOT met'}")
    steps = max(1, timing["samples"])
    pace = timing["lateness_p99_us"] <= 1000 and timing["overruns"] <= 0.01 * steps
    print(
        f"target (pace holds: p99 lateness <= 1 ms, <= 1 % of steps overrun): "
        f"{'met' if pace else 'NOT met'} ({100 * timing['overruns'] / steps:.2f} % overrun)"
    )


if __name__ == "__main__":
    main()
