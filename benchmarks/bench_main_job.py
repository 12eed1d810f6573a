"""The main job as a user runs it: ``hil run scenarios/launch_and_shift.yaml`` with its plots,
beside the same command with ``--no-plots``, both timed from process start to exit.

Each repeat starts a fresh ``python -m hil run SCENARIO --out DIR`` process, the two ways
alternating (so a burst of load from other tenants hits both alike), and takes the wall time
from just before the process is spawned to just after it has exited.  The run loop's own wall
time is ``timing.wall_time_s`` of the run's summary.json (first step to last step), so
``startup + teardown`` = whole - loop: interpreter start, imports, loading the scenario and
building the bench, then writing the folder (and drawing, with plots).  The machine's load
average is printed before and after.  This shell's ``PYTHONDONTWRITEBYTECODE=1`` would make
every process compile the package from source (0.2-0.4 s), which no installed ``hil`` does; so
the processes keep their bytecode in a cache of their own (``PYTHONPYCACHEPREFIX`` in the
benchmark's temporary folder, filled by one warm-up run that is not counted).  On a shared
machine only ratios from one run mean anything, so the figures are medians (and the fastest,
which interference can only slow).

    python benchmarks/bench_main_job.py [--repeats 7] [--scenario scenarios/launch_and_shift.yaml]

Targets (issue 27): with plots <= 1.5x without; without plots, startup + teardown <= 0.15 s.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 1.5
TARGET_OVERHEAD_S = 0.15


@dataclass(frozen=True)
class Sample:
    """One process: its whole wall time and its run loop's (from summary.json)."""

    whole_s: float
    loop_s: float

    @property
    def overhead_s(self) -> float:
        return self.whole_s - self.loop_s


def _once(scenario: Path, out: Path, plots: bool, pycache: Path) -> Sample:
    cmd = [sys.executable, "-m", "hil", "run", str(scenario), "--out", str(out)]
    if not plots:
        cmd.append("--no-plots")
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONPYCACHEPREFIX=str(pycache))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    whole = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()}")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    pngs = sorted(p.name for p in out.glob("*.png"))
    if plots != bool(pngs):
        raise SystemExit(f"{out}: plots={plots} but PNGs {pngs}")
    return Sample(whole, float(summary["timing"]["wall_time_s"]))


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def _row(name: str, samples: list[Sample]) -> str:
    def med(f: str) -> float:
        return statistics.median(getattr(s, f) for s in samples)

    def low(f: str) -> float:
        return min(getattr(s, f) for s in samples)

    return (
        f"{name:<12} whole {med('whole_s'):6.3f} s (fastest {low('whole_s'):6.3f})   "
        f"loop {med('loop_s'):6.3f} s (fastest {low('loop_s'):6.3f})   "
        f"startup+teardown {med('overhead_s'):6.3f} s (fastest {low('overhead_s'):6.3f})"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios/launch_and_shift.yaml")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_main_job-"))
    ways: dict[str, list[Sample]] = {"plots": [], "--no-plots": []}
    print(f"scenario {args.scenario}, {args.repeats} repeats alternating, {sys.executable}")
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    print(f"git {head or '?'}, {os.cpu_count()} CPUs; load average before: {_load()}")
    try:
        _once(
            args.scenario, work / "warm", True, work / "pycache"
        )  # file cache and .pyc files warm, not counted
        for k in range(args.repeats):
            for name in ("plots", "--no-plots") if k % 2 == 0 else ("--no-plots", "plots"):
                sample = _once(
                    args.scenario,
                    work / f"{name.strip('-')}-{k}",
                    name == "plots",
                    work / "pycache",
                )
                ways[name].append(sample)
                print(f"  repeat {k + 1} {name:<10} whole {sample.whole_s:6.3f} s, "
                      f"loop {sample.loop_s:6.3f} s")  # fmt: skip
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"load average after: {_load()}")
    plots, bare = ways["plots"], ways["--no-plots"]
    print(_row("plots", plots))
    print(_row("--no-plots", bare))
    ratio = statistics.median(s.whole_s for s in plots) / statistics.median(s.whole_s for s in bare)
    pair = [p.whole_s / b.whole_s for p, b in zip(plots, bare, strict=True)]
    overhead = statistics.median(s.overhead_s for s in bare)
    met = "met" if ratio <= TARGET_RATIO else "not met"
    each = " ".join(f"{r:.2f}" for r in pair)
    print(f"plots / --no-plots (medians of the whole command): {ratio:.2f}x; repeat by repeat "
          f"{each}  (target <= {TARGET_RATIO}x: {met})")  # fmt: skip
    met = "met" if overhead <= TARGET_OVERHEAD_S else "not met"
    print(f"--no-plots startup + teardown (median): {overhead:.3f} s"
          f"  (target <= {TARGET_OVERHEAD_S} s: {met})")  # fmt: skip
    drawing = statistics.median(s.overhead_s for s in plots) - overhead
    print(f"drawing the plots (median startup+teardown with plots - without): {drawing:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
