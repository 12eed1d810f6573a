"""Lock-step: the real-time factor of scenarios against an external TCU beside the in-process one.

For each scenario (default ``launch_and_shift`` and ``paper_table3``), in the same process and
the same run, three ways to run the reference-or-equivalent TCU in virtual time:

* ``in-process``: the reference TCU polled on the bench clock (``hil run``'s default);
* ``hil tcu --sil``: the same reference TCU in its own process as a lock-step client
  (python-can adapter buses; its tick is the node's 10 ms grid, one round trip per cycle);
* ``c_tcu``: the example TCU in C (``make -C examples/c_tcu``, 10 ms tick).

The figure per run is ``timing.wall_time_s`` of summary.json (the bench's loop, connection and
reports excluded) and ``realtime_factor`` = simulated / wall time.  Each way repeats
``--repeats`` times, interleaved, and the median is printed with the ratio of wall time per
step to the in-process run's; the load average is printed because the 2 cores are shared.

    python benchmarks/bench_lockstep.py [--repeats 3] [--scenario PATH]...

Target (issue 11): c_tcu within 1.3x of the in-process run's wall time per step.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from hil.scenario.loader import load_scenario
from hil.scenario.runner import RunOptions, run_scenario

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 1.3
Way = tuple[str, Callable[[str], list[str]] | None]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(ROOT), env.get("PYTHONPATH"))))
    return env


def one_run(scenario_path: Path, argv: Callable[[str], list[str]] | None) -> tuple[float, int]:
    """(wall seconds of the bench loop, steps) of one run; ``argv(address)`` starts the TCU."""
    folder = Path(tempfile.mkdtemp(prefix="lsb-", dir="/tmp"))
    try:
        address = f"unix:{folder / 'tcu.sock'}"
        scenario = load_scenario(scenario_path, tcu="external" if argv else None)
        process = None
        if argv is not None:
            process = subprocess.Popen(argv(address), env=_env(), stderr=subprocess.DEVNULL)
        try:
            options = RunOptions(plots=False, sil=address if argv else None)
            result = run_scenario(scenario, folder / "run", options)
        finally:
            if process is not None:
                process.wait(timeout=120)
        if argv is not None and process is not None and process.returncode != 0:
            raise SystemExit(f"{argv(address)[0]}: exit {process.returncode}")
        return float(result.timing["wall_time_s"]), int(result.timing["steps"])
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenario", type=Path, action="append", default=[])
    args = parser.parse_args(argv)
    scenarios = args.scenario or [
        ROOT / "scenarios" / "launch_and_shift.yaml",
        ROOT / "scenarios" / "paper_table3.yaml",
    ]
    built = subprocess.run(["make", "-s", "-C", str(ROOT / "examples" / "c_tcu")], check=False)
    if built.returncode != 0:
        return 1
    c_tcu = str(ROOT / "examples" / "c_tcu" / "tcu")
    ways: list[Way] = [
        ("in-process", None),
        ("hil tcu --sil", lambda a: [sys.executable, "-m", "hil", "tcu", "--sil", a]),
        ("c_tcu", lambda a: [c_tcu, "--sil", a]),
    ]
    print(f"load average {os.getloadavg()[0]:.2f} (2 shared cores), median of {args.repeats}")
    head = ("scenario", "TCU", "wall s", "x real time", "us/step", "ratio")
    print(f"{head[0]:18} {head[1]:14} {head[2]:>7} {head[3]:>11} {head[4]:>8} {head[5]:>6}")
    worst = 0.0
    for path in scenarios:
        walls: dict[str, list[float]] = {name: [] for name, _ in ways}
        steps = 0
        for _ in range(args.repeats):
            for name, start in ways:
                wall, steps = one_run(path, start)
                walls[name].append(wall)
        base = statistics.median(walls["in-process"])
        sim_s = steps * load_scenario(path).step_ns / 1e9
        for name, _ in ways:
            wall = statistics.median(walls[name])
            ratio = wall / base
            if name == "c_tcu":
                worst = max(worst, ratio)
            print(
                f"{path.stem:18} {name:14} {wall:7.2f} {sim_s / wall:11.1f} "
                f"{wall / steps * 1e6:8.1f} {ratio:6.2f}"
            )
    verdict = "met" if worst <= TARGET_RATIO else "NOT met"
    print(f"target: c_tcu within {TARGET_RATIO}x of in-process per step: {verdict} ({worst:.2f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
