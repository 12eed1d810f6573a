"""Virtual time: a whole scenario run per step, beside a bare python-can + cantools restbus.

The ``paper_table3`` scenario (60 s full-throttle standing start) runs through
``hil.scenario.runner.run_scenario`` exactly as ``hil run`` does it: the reference TCU on its own
python-can virtual buses, both buses, every frame encoded (counter, CRC), sent, received,
supervised, decoded and logged to BLF, the trace CSV, the metrics and the checks; plots off.  Its
peer (:mod:`restbus_peer`) moves the same periodic messages (read from the run's own CAN log:
same buses, same ids, same senders, the DBC's cycles) over python-can virtual buses for the same
simulated time at the same step, with cantools encoding and decoding every frame and nothing
else to do.  One untimed run in this process gives the peer its schedule; then, alternately,
``--repeats`` times: the bench in a fresh worker subprocess, the peer in this process, the plant
alone (``bench_plant``'s launch), and the bench with the optional compiled plant
(``tools/compile_plant.py``, built into a temporary folder first; everything else unchanged) in
a fresh worker with that folder first on ``PYTHONPATH``.  Each worker says which plant ran and
the figures are refused if it is not the one asked for.  ``--no-compiled`` leaves the compiled
plant out; without mypyc or a C compiler a line says why it is not measured.

Per-step cost is CPU time of the calling thread (``time.thread_time``) over the step loop
(``Bench.run`` for the bench, the peer's loop for the peer), so the figure does not depend on
how many other processes share the 2 cores; wall time is printed beside it.  The figure of merit
is the ratio bench / peer (target: <= 1.2), for each plant.  A profile of one more bench run
follows: CPU time by area of the code (cProfile, own time of each function attributed to its
module) and the functions with the most own time; it is of the pure-Python plant (cProfile
cannot see inside compiled functions).

    python benchmarks/bench_virtual.py [--scenario scenarios/paper_table3.yaml] [--repeats 3]
                                       [--top 25] [--no-profile] [--no-compiled]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_plant
import restbus_peer

import hil.bench
import plant
from hil.scenario.loader import load_scenario
from hil.scenario.runner import CAN_LOG, RunOptions, RunResult, run_scenario

ROOT = Path(__file__).resolve().parents[1]
COMPILE_PLANT = ROOT / "tools" / "compile_plant.py"
TARGET_RATIO = 1.2
NAN = float("nan")

#: Areas of the code for the profile, by path fragment (first match wins).
_AREAS = (
    ("plant/", "plant (physics)"),
    ("hil/tcu/", "reference TCU"),
    ("hil/bench.py", "bench (hil/bench.py)"),
    ("hil/can/supervision", "supervision"),
    ("hil/can/codec", "codec (hil/can/codec.py)"),
    ("<pack of ", "codec: generated packers (hil/can/codegen.py)"),
    ("<unpack of ", "codec: generated unpackers (hil/can/codegen.py)"),
    ("hil/can/e2e", "E2E"),
    ("hil/can/", "hil/can other"),
    ("hil/recorder", "recorder (BLF log)"),
    ("hil/scenario/", "scenario runner, metrics, checks, trace"),
    ("can/", "python-can"),
    ("cantools/", "cantools"),
    # stdlib modules that only python-can's virtual bus calls in the step loop: send copies
    # each frame for every receiver (copy.deepcopy), delivery is a queue.Queue per endpoint
    ("/copy.py", "python-can virtual bus: copy.deepcopy"),
    ("/queue.py", "python-can virtual bus: queue.Queue"),
    ("/threading.py", "python-can virtual bus: queue.Queue"),
)


class _LoopTimer:
    """CPU and wall seconds spent in ``Bench.run`` (the step loop), by wrapping it."""

    def __init__(self) -> None:
        self.cpu_s = 0.0
        self.wall_s = 0.0
        self._original = hil.bench.Bench.run

    def __enter__(self) -> _LoopTimer:
        original = self._original
        timer = self

        def run(bench: Any, *args: Any, **kwargs: Any) -> None:
            cpu0, wall0 = time.thread_time(), time.perf_counter()
            try:
                original(bench, *args, **kwargs)
            finally:
                timer.cpu_s += time.thread_time() - cpu0
                timer.wall_s += time.perf_counter() - wall0

        hil.bench.Bench.run = run  # type: ignore[method-assign,assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        hil.bench.Bench.run = self._original  # type: ignore[method-assign]


def run_bench(
    scenario_path: Path, *, read_schedule: bool = True
) -> tuple[RunResult, _LoopTimer, list[Any]]:
    """One scenario run as ``hil run`` does it (plots off): its result, its step loop's times,
    and the periodic messages its CAN log shows (read after the run, unless not wanted)."""
    scenario = load_scenario(scenario_path)
    with tempfile.TemporaryDirectory() as tmp, _LoopTimer() as loop:
        out = Path(tmp) / "run"
        result = run_scenario(scenario, out, RunOptions(plots=False))
        schedule = (
            restbus_peer.schedule_from_log(out / CAN_LOG, scenario.signal_map)
            if read_schedule
            else []
        )
    return result, loop, schedule


def build_compiled_plant(into: Path) -> Path | None:
    """The compiled plant built into ``into`` (None, with a line saying why, if it cannot be)."""
    out = into / "compiled-plant"
    done = subprocess.run(
        [sys.executable, str(COMPILE_PLANT), "--out", str(out)], capture_output=True, text=True
    )
    if done.returncode != 0:
        print(f"compiled plant: not measured ({done.stderr.strip() or done.stdout.strip()})")
        return None
    return out


def run_worker(scenario_path: Path, plant_path: Path | None) -> dict[str, float]:
    """One bench run in a fresh worker subprocess (the pure plant, or the compiled one from
    ``plant_path``): its step loop's CPU and wall seconds.  The worker says which plant ran and
    this checks it is the one asked for."""
    paths = [str(ROOT)] if plant_path is None else [str(plant_path), str(ROOT)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    with tempfile.TemporaryDirectory() as cwd:  # no plant/ in the worker's folder
        done = subprocess.run(
            [sys.executable, __file__, "--worker", "--scenario", str(scenario_path)],
            env=env,
            cwd=cwd,
            check=True,
            capture_output=True,
            text=True,
        )
    result: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
    if result["compiled"] != (plant_path is not None):
        raise SystemExit(f"worker ran the {'compiled' if result['compiled'] else 'pure'} plant")
    return result


def _worker(scenario_path: Path) -> None:
    result, loop, _ = run_bench(scenario_path, read_schedule=False)
    print(
        json.dumps(
            {
                "cpu_s": loop.cpu_s,
                "wall_s": loop.wall_s,
                "passed": result.passed,
                "compiled": plant.compiled(),
            }
        )
    )


def profile_bench(scenario_path: Path, top: int) -> None:
    """cProfile one run; print own time by area and the top functions."""
    profiler = cProfile.Profile(time.thread_time)
    profiler.enable()
    run_bench(scenario_path, read_schedule=False)  # the run only, not reading its log after
    profiler.disable()
    stats = pstats.Stats(profiler)
    by_area: dict[str, float] = defaultdict(float)
    total = 0.0
    raw: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    for (path, _, _), (_, _, own, _, _) in raw.items():
        total += own
        area = next((label for frag, label in _AREAS if frag in path), "other (stdlib, builtins)")
        by_area[area] += own
    print(f"\nprofile of one run (cProfile, CPU s; profiling inflates calls): total {total:.2f} s")
    for area, own in sorted(by_area.items(), key=lambda kv: -kv[1]):
        print(f"  {area:42s}{own:7.2f} s {100 * own / total:5.1f} %")
    print(f"\ntop {top} functions by own time:")
    stats.sort_stats("tottime").print_stats(top)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "paper_table3.yaml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--top", type=int, default=25, help="functions listed in the profile")
    parser.add_argument("--no-profile", action="store_true")
    parser.add_argument("--no-compiled", action="store_true", help="not the compiled plant")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _worker(args.scenario)
        return
    with tempfile.TemporaryDirectory() as tmp:
        compiled = None if args.no_compiled else build_compiled_plant(Path(tmp))
        _measure(args, compiled)


def _measure(args: argparse.Namespace, compiled: Path | None) -> None:
    """The alternating runs and the figures (``compiled``: the compiled plant's folder)."""

    load = os.getloadavg()
    bench_cpu: list[float] = []
    bench_wall: list[float] = []
    peer_cpu: list[float] = []
    peer_wall: list[float] = []
    plant_cpu: list[float] = []
    compiled_cpu: list[float] = []
    compiled_wall: list[float] = []
    peer: dict[str, float] = {}
    # one run here for the schedule, the frame counts and the verdict; the timed ones in workers
    result, _, schedule = run_bench(args.scenario)
    sim_ns = round(float(result.timing["sim_time_s"]) * 1e9)
    for _ in range(args.repeats):
        pure = run_worker(args.scenario, None)
        bench_cpu.append(pure["cpu_s"])
        bench_wall.append(pure["wall_s"])
        peer = restbus_peer.measure(schedule, sim_ns, result.scenario.step_ns)
        peer_cpu.append(peer["cpu_s"])
        peer_wall.append(peer["wall_s"])
        plant_cpu.append(bench_plant._run("launch", sim_ns / 1e9))
        if compiled is not None:
            fast = run_worker(args.scenario, compiled)
            compiled_cpu.append(fast["cpu_s"])
            compiled_wall.append(fast["wall_s"])
    steps = int(result.timing["steps"])
    counts = result.frames
    sent = sum(c["sent"] for c in counts.values())
    received = sum(c["received"] for c in counts.values())
    us = 1e6 / steps
    cpu_b, cpu_p = statistics.median(bench_cpu), statistics.median(peer_cpu)
    print(
        f"virtual-time benchmark: {args.scenario.name}, {result.timing['sim_time_s']:g} s "
        f"simulated, {steps} steps, median of {args.repeats}, load average "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 cores)"
    )
    print(
        f"  bench: {sent} frames sent, {received} received (all supervised, decoded, logged); "
        f"peer: {len(schedule)} periodic messages, {peer['sent']:.0f} sent, "
        f"{peer['received']:.0f} received and decoded"
    )
    print(f"{'':44s}{'CPU us/step':>12s}{'wall us/step':>14s}")
    rows = (
        ("bench step loop (paper_table3, everything)", cpu_b, statistics.median(bench_wall)),
        ("peer: bare python-can + cantools restbus", cpu_p, statistics.median(peer_wall)),
        ("plant alone (bench_plant launch)", statistics.median(plant_cpu), NAN),
    )
    if compiled_cpu:
        cpu_c = statistics.median(compiled_cpu)
        rows += (("bench step loop, compiled plant", cpu_c, statistics.median(compiled_wall)),)
    for label, cpu, wall in rows:
        wall_text = f"{wall * us:14.1f}" if wall == wall else ""
        print(f"{label:44s}{cpu * us:12.1f}{wall_text}")
    ratio = cpu_b / cpu_p
    verdict = "met" if ratio <= TARGET_RATIO else "NOT met"
    print(
        f"bench / peer (CPU per step): {ratio:.2f}x; target <= {TARGET_RATIO:g}x: {verdict}; "
        f"checks passed: {result.passed}"
    )
    if compiled_cpu:
        ratio = cpu_c / cpu_p
        verdict = "met" if ratio <= TARGET_RATIO else "NOT met"
        print(
            f"bench with the compiled plant / peer (CPU per step): {ratio:.2f}x; "
            f"target <= {TARGET_RATIO:g}x: {verdict}"
        )
    if not args.no_profile:
        profile_bench(args.scenario, args.top)


if __name__ == "__main__":
    main()
