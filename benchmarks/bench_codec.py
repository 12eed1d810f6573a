"""Throughput of the CAN layer: encode + send + receive + supervise + decode + log per frame.

Every message of the default DBCs (vehicle and plant buses) goes round-robin through the whole
path a bench frame takes: ``MessageCodec.encode`` (counter, CRC) -> ``can.Message`` -> python-can
virtual bus ``send`` -> ``recv`` on a second bus -> ``BusReceiver.accept`` (DLC, CRC, counter,
decode) -> ``CanRecorder.log`` (BLF, flushed every 100 ms of bench time, frames spaced as on a
saturated 1 Mbit/s bus).  It prints frames per second of wall time and of CPU time, and the
ratio of this codec's encode and decode time to cantools' on the same messages and values.

Targets: a saturated 1 Mbit/s bus is about 9,000 frames/s; doing that in under a quarter of a
core needs >= 36,000 frames/s of CPU throughput.

    python benchmarks/bench_codec.py [--frames 100000] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import can

from hil.can.channels import BusSpec, open_bus
from hil.can.codec import BusDatabase, MessageCodec
from hil.can.supervision import BusReceiver
from hil.recorder import VIRTUAL_EPOCH_S, CanRecorder
from hil.resources import dbc_dir

FRAME_SPACING_NS = 111_000  # one 8-byte frame every ~111 us: a saturated 1 Mbit/s bus
TARGET_WALL_FPS = 9_000
TARGET_CPU_FPS = 36_000


def sample_values(codec: MessageCodec) -> dict[str, float]:
    """Mid-range physical values for every signal except counter and CRC."""
    special = {codec.e2e.crc_signal, codec.e2e.counter_signal} if codec.e2e else set()
    values = {}
    for sig in codec.cantools_message.signals:
        if sig.name in special:
            continue
        lo = sig.minimum if sig.minimum is not None else 0.0
        hi = sig.maximum if sig.maximum is not None else 1.0
        values[sig.name] = lo + (hi - lo) * 0.37
    return values


def pipeline(dbs: dict[str, BusDatabase], frames: int, tmp: Path) -> dict[str, float]:
    names = list(dbs)
    tx_buses = {n: open_bus(BusSpec(n, "virtual", f"bench-codec-{n}")) for n in names}
    rx_buses = {n: open_bus(BusSpec(n, "virtual", f"bench-codec-{n}")) for n in names}
    try:
        receivers = {n: BusReceiver(n, db, list(db.codecs)) for n, db in dbs.items()}
        work = [
            (n, codec, sample_values(codec))
            for n, db in dbs.items()
            for codec in db.codecs.values()
        ]
        counters = {id(codec): 0 for _, codec, _ in work}
        accepted = 0
        with CanRecorder(tmp / "bench.blf", names, start_epoch_s=VIRTUAL_EPOCH_S) as recorder:
            wall0, cpu0 = time.perf_counter(), time.process_time()
            t_ns = 0
            for i in range(frames):
                bus, codec, values = work[i % len(work)]
                counter = counters[id(codec)]
                payload = codec.encode(values, counter)
                counters[id(codec)] = codec.next_counter(counter)
                tx_buses[bus].send(
                    can.Message(
                        arbitration_id=codec.frame_id,
                        data=payload,
                        is_extended_id=codec.is_extended,
                        is_fd=codec.is_fd,
                    )
                )
                msg = rx_buses[bus].recv(0)
                assert msg is not None
                if receivers[bus].accept(msg, t_ns) is not None:
                    accepted += 1
                recorder.log(msg, bus, True, t_ns)
                recorder.flush_due(t_ns)
                t_ns += FRAME_SPACING_NS
            wall = time.perf_counter() - wall0
            cpu = time.process_time() - cpu0
        assert accepted == frames, f"only {accepted} of {frames} frames accepted"
        return {
            "frames": frames,
            "wall_s": wall,
            "cpu_s": cpu,
            "frames_per_s_wall": frames / wall,
            "frames_per_s_cpu": frames / cpu,
            "blf_bytes": (tmp / "bench.blf").stat().st_size,
        }
    finally:
        for channel in (*tx_buses.values(), *rx_buses.values()):
            channel.shutdown()


def _best_of(fn: Callable[[], None], repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def codec_vs_cantools(dbs: dict[str, BusDatabase], loops: int) -> dict[str, float]:
    cases = []
    for db in dbs.values():
        for codec in db.codecs.values():
            values = sample_values(codec)
            full = dict(values)
            if codec.e2e is not None:  # cantools needs every signal; give it counter and CRC
                full[codec.e2e.counter_signal] = 3
                full[codec.e2e.crc_signal] = 0
            cases.append((codec, values, full, codec.encode(values, 3)))

    def ours_encode() -> None:
        for codec, values, _, _ in cases:
            for _ in range(loops):
                codec.encode(values, 3)

    def cantools_encode() -> None:
        for codec, _, full, _ in cases:
            encode = codec.cantools_message.encode
            for _ in range(loops):
                encode(full, strict=False)

    def ours_decode() -> None:
        for codec, _, _, payload in cases:
            for _ in range(loops):
                codec.decode(payload)

    def cantools_decode() -> None:
        for codec, _, _, payload in cases:
            decode = codec.cantools_message.decode
            for _ in range(loops):
                decode(payload, decode_choices=False)

    n = loops * len(cases)
    ours_e, ct_e = _best_of(ours_encode), _best_of(cantools_encode)
    ours_d, ct_d = _best_of(ours_decode), _best_of(cantools_decode)
    return {
        "encode_us": ours_e / n * 1e6,
        "cantools_encode_us": ct_e / n * 1e6,
        "encode_speedup": ct_e / ours_e,
        "decode_us": ours_d / n * 1e6,
        "cantools_decode_us": ct_d / n * 1e6,
        "decode_speedup": ct_d / ours_d,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--loops", type=int, default=2_000, help="codec comparison loops")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    dbs = {
        "vehicle": BusDatabase.load(dbc_dir() / "vehicle.dbc"),
        "plant": BusDatabase.load(dbc_dir() / "plant_io.dbc"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        result = pipeline(dbs, args.frames, Path(tmp))
    result.update(codec_vs_cantools(dbs, args.loops))
    result["meets_targets"] = (
        result["frames_per_s_wall"] >= TARGET_WALL_FPS
        and result["frames_per_s_cpu"] >= TARGET_CPU_FPS
    )
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"pipeline: {result['frames']} frames (encode+send+recv+supervise+decode+log)")
        print(f"  wall {result['frames_per_s_wall']:,.0f} frames/s (target {TARGET_WALL_FPS:,})")
        print(
            f"  cpu  {result['frames_per_s_cpu']:,.0f} frames/s (target {TARGET_CPU_FPS:,}: "
            f"{TARGET_WALL_FPS / result['frames_per_s_cpu']:.0%} of a core at 9,000 frames/s)"
        )
        print(f"  BLF {result['blf_bytes'] / result['frames']:.1f} bytes/frame")
        print("codec vs cantools (same messages and values, best of 5):")
        print(
            f"  encode {result['encode_us']:.2f} us vs {result['cantools_encode_us']:.2f} us "
            f"(x{result['encode_speedup']:.2f}, ours includes counter + CRC)"
        )
        print(
            f"  decode {result['decode_us']:.2f} us vs {result['cantools_decode_us']:.2f} us "
            f"(x{result['decode_speedup']:.2f})"
        )
        print("targets met" if result["meets_targets"] else "TARGETS MISSED")
    return 0 if result["meets_targets"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
