"""Memory: peak memory of a virtual-time run must not grow with the run's length.

The ``paper_table3`` scenario (full-throttle start, reference TCU, both buses, BLF log, trace,
metrics, checks; plots off) is run for ``--short`` and ``--long`` minutes of simulated time
(default 1 and 10; after 60 s the car just cruises at top speed), each in a fresh process.
Printed per length: peak RSS (``ru_maxrss``), the peak number of live Python memory blocks
(``sys.getallocatedblocks``, sampled every simulated second), and what goes to disk (BLF log
and trace CSV grow with the run; nothing in memory should).  tracemalloc slows a run ≈ 30x, so
its peak is taken in a second pass over ``--short`` and ``--traced-long`` minutes (default 2;
``--no-tracemalloc`` skips it).

    python benchmarks/bench_memory.py [--short 1] [--long 10] [--traced-long 2] [--no-tracemalloc]

Target (issue 7): peak memory flat from 1 to 10 minutes (growth only on disk).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper_table3.yaml"


def role_run(minutes: float, trace_malloc: bool) -> None:
    """One run of ``minutes`` simulated; JSON with its memory and disk figures."""
    import hil.bench
    from hil.scenario.loader import load_scenario
    from hil.scenario.runner import RunOptions, run_scenario

    scenario = dataclasses.replace(
        load_scenario(SCENARIO), duration_ns=round(minutes * 60 * 1_000_000_000)
    )
    blocks = [0]
    original_init = hil.bench.Bench.__init__

    def init_with_sampler(self: hil.bench.Bench, *a: object, **k: object) -> None:
        original_init(self, *a, **k)  # type: ignore[arg-type]

        def sample(bench: hil.bench.Bench, t_ns: int) -> None:
            blocks[0] = max(blocks[0], sys.getallocatedblocks())

        self.add_observer(1_000_000_000, sample)

    hil.bench.Bench.__init__ = init_with_sampler  # type: ignore[method-assign]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        if trace_malloc:
            tracemalloc.start()
        start = time.perf_counter()
        result = run_scenario(scenario, out, RunOptions(plots=False))
        wall = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1] if trace_malloc else None
        disk = {p.name: p.stat().st_size for p in out.iterdir() if p.is_file()}
    print(
        json.dumps(
            {
                "sim_s": result.timing["sim_time_s"],
                "wall_s": wall,
                "maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                "tracemalloc_peak": peak,
                "peak_blocks": blocks[0],
                "disk": disk,
            }
        )
    )


def measure(minutes: float, trace_malloc: bool) -> dict[str, object]:
    argv = [sys.executable, str(Path(__file__).resolve()), "--role", "run"]
    argv += ["--minutes", str(minutes)] + (["--trace-malloc"] if trace_malloc else [])
    done = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, check=True)
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", type=float, default=1.0, help="minutes simulated")
    parser.add_argument("--long", type=float, default=10.0, help="minutes simulated")
    parser.add_argument("--traced-long", type=float, default=2.0, help="minutes, traced pass")
    parser.add_argument("--no-tracemalloc", action="store_true")
    parser.add_argument("--role", choices=("run",), help=argparse.SUPPRESS)
    parser.add_argument("--minutes", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--trace-malloc", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == "run":
        role_run(args.minutes, args.trace_malloc)
        return

    load0 = os.getloadavg()
    lengths = (args.short, args.long)
    plain = {m: measure(m, False) for m in lengths}
    traced_lengths = (args.short, args.traced_long)
    traced = {} if args.no_tracemalloc else {m: measure(m, True) for m in traced_lengths}
    load1 = os.getloadavg()
    print(
        f"memory benchmark: {SCENARIO.name} stretched to {args.short:g} and {args.long:g} min "
        f"simulated; load average {load0[0]:.2f} before, {load1[0]:.2f} after"
    )
    print(f"{'minutes':>8s}{'wall s':>8s}{'peak RSS MiB':>14s}{'peak blocks':>13s}", end="")
    print(f"{'BLF MiB':>9s}{'trace MiB':>11s}")
    for m in lengths:
        p = plain[m]
        disk = p["disk"]
        assert isinstance(disk, dict)
        print(
            f"{m:8g}{p['wall_s']:8.1f}{p['maxrss_kib'] / 1024:14.1f}{p['peak_blocks']:13,}"  # type: ignore[operator]
            f"{disk.get('can.blf', 0) / 2**20:9.2f}{disk.get('trace.csv', 0) / 2**20:11.2f}"
        )
    short, long = plain[args.short], plain[args.long]
    rss_growth = (long["maxrss_kib"] - short["maxrss_kib"]) / 1024  # type: ignore[operator]
    block_growth = long["peak_blocks"] - short["peak_blocks"]  # type: ignore[operator]
    print(
        f"growth {args.short:g} -> {args.long:g} min: peak RSS {rss_growth:+.1f} MiB, "
        f"peak live blocks {block_growth:+,}"
    )
    tm_growth = 0.0
    if traced:
        a, b = (traced[m]["tracemalloc_peak"] for m in traced_lengths)
        tm_growth = (b - a) / 2**20  # type: ignore[operator]
        print(
            f"tracemalloc peak: {a / 2**20:.2f} MiB at {args.short:g} min, "  # type: ignore[operator]
            f"{b / 2**20:.2f} MiB at {args.traced_long:g} min ({tm_growth:+.2f} MiB)"  # type: ignore[operator]
        )
    flat = rss_growth < 5 and block_growth < 50_000 and tm_growth < 2
    print(f"target (flat peak memory): {'met' if flat else 'NOT met'}")


if __name__ == "__main__":
    main()
