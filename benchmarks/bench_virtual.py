"""Virtual time: a whole scenario run per step, beside a bare python-can + cantools restbus.

The ``paper_table3`` scenario (60 s full-throttle standing start) runs through
``hil.scenario.runner.run_scenario`` exactly as ``hil run`` does it: the reference TCU on its own
python-can virtual buses, both buses, every frame encoded (counter, CRC), sent, received,
supervised, decoded and logged to BLF, the trace CSV, the metrics and the checks; plots off.  Its
peer (:mod:`restbus_peer`) moves the same periodic messages (read from the run's own CAN log:
same buses, same ids, same senders, the DBC's cycles) over python-can virtual buses for the same
simulated time at the same step, with cantools encoding and decoding every frame and nothing
else to do.  One untimed run in this process gives the peer its schedule (its CAN log, kept for the
workers); then, alternately, ``--repeats`` times, each in a fresh worker subprocess started the
same way: the bench, the peer, the plant alone (``bench_plant``'s launch), and the bench with the
optional compiled plant (``tools/compile_plant.py``, built into a temporary folder first;
everything else unchanged; that worker has the folder first on ``PYTHONPATH``).  Each bench
worker says which plant ran and the figures are refused if it is not the one asked for.
``--no-compiled`` leaves the compiled plant out; without mypyc or a C compiler a line says why
it is not measured.

Per-step cost is CPU time of the calling thread (``time.thread_time``) over the step loop
(``Bench.run`` for the bench, the peer's loop for the peer), so the figure does not depend on
how many other processes share the 2 cores; wall time is printed beside it.  Every repeat
prints its own figures and its ratio bench / peer (the two measured back to back, so a machine
whose speed drifts during the benchmark moves both), and the table gives the median and the
fastest run of each column.  The figure of merit (target: <= 1.2), for each plant, is the ratio
of the fastest bench run to the fastest peer run: on a shared machine interference (other
tenants' cache and memory traffic, which no load average shows) only ever adds time, so each
side's fastest run is the closest to its own cost (``timeit``'s reasoning); the median and the
range of the per-repeat ratios are printed beside it to show the spread.  A profile of one more
bench run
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
import shutil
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
TARGET_RATIO = 1.2
NAN = float("nan")

#: Areas of the code for the profile, by path fragment (first match wins).
_AREAS = (
    ("plant/", "plant (physics)"),
    ("hil/tcu/", "reference TCU"),
    ("hil/bench/", "bench (hil/bench/)"),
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


def run_bench(scenario_path: Path, *, keep_log: Path | None = None) -> tuple[RunResult, _LoopTimer]:
    """One scenario run as ``hil run`` does it (plots off): its result and its step loop's
    times; its CAN log is copied to ``keep_log`` when one is given."""
    scenario = load_scenario(scenario_path)
    with tempfile.TemporaryDirectory() as tmp, _LoopTimer() as loop:
        out = Path(tmp) / "run"
        result = run_scenario(scenario, out, RunOptions(plots=False))
        if keep_log is not None:
            shutil.copyfile(out / CAN_LOG, keep_log)
    return result, loop


def run_worker(kind: str, args: list[str], plant_path: Path | None = None) -> dict[str, Any]:
    """One timed run of ``kind`` ("bench", "peer" or "plant") in a fresh worker subprocess, the
    compiled plant from ``plant_path`` first on its path if given; what it measured.  A bench
    worker says which plant ran and this checks it is the one asked for."""
    paths = [str(ROOT)] if plant_path is None else [str(plant_path), str(ROOT)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    with tempfile.TemporaryDirectory() as cwd:  # no plant/ in the worker's folder
        done = subprocess.run(
            [sys.executable, __file__, "--worker", kind, *args],
            env=env,
            cwd=cwd,
            check=True,
            capture_output=True,
            text=True,
        )
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    if kind == "bench" and result["compiled"] != (plant_path is not None):
        raise SystemExit(f"worker ran the {'compiled' if result['compiled'] else 'pure'} plant")
    return result


def _worker(args: argparse.Namespace) -> None:
    """The worker side of :func:`run_worker`: one run, its figures as a JSON line."""
    if args.worker == "bench":
        result, loop = run_bench(args.scenario)
        figures = {
            "cpu_s": loop.cpu_s,
            "wall_s": loop.wall_s,
            "passed": result.passed,
            "compiled": plant.compiled(),
        }
    elif args.worker == "peer":
        scenario = load_scenario(args.scenario)
        schedule = restbus_peer.schedule_from_log(args.log, scenario.signal_map)
        figures = restbus_peer.measure(schedule, args.sim_ns, scenario.step_ns)
    else:
        figures = {"cpu_s": bench_plant._run("launch", args.sim_ns / 1e9)}
    print(json.dumps(figures))


def profile_bench(scenario_path: Path, top: int) -> None:
    """cProfile one run; print own time by area and the top functions."""
    profiler = cProfile.Profile(time.thread_time)
    profiler.enable()
    run_bench(scenario_path)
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
    parser.add_argument("--worker", choices=("bench", "peer", "plant"), help=argparse.SUPPRESS)
    parser.add_argument("--log", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--sim-ns", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _worker(args)
        return
    with tempfile.TemporaryDirectory() as tmp:
        compiled = None if args.no_compiled else bench_plant.compiled_plant(Path(tmp) / "cp")
        _measure(args, compiled, Path(tmp))


def _measure(args: argparse.Namespace, compiled: Path | None, tmp: Path) -> None:
    """The alternating runs and the figures (``compiled``: the compiled plant's folder)."""
    load = os.getloadavg()
    # one run here for the schedule, the frame counts and the verdict; the timed ones in workers
    log = tmp / "schedule.blf"
    result, _ = run_bench(args.scenario, keep_log=log)
    schedule = restbus_peer.schedule_from_log(log, result.scenario.signal_map)
    sim_ns = round(float(result.timing["sim_time_s"]) * 1e9)
    steps = int(result.timing["steps"])
    us = 1e6 / steps
    scenario_args = ["--scenario", str(args.scenario)]
    peer_args = [*scenario_args, "--log", str(log), "--sim-ns", str(sim_ns)]
    runs: dict[str, list[dict[str, Any]]] = defaultdict(list)
    print(
        f"virtual-time benchmark: {args.scenario.name}, {result.timing['sim_time_s']:g} s "
        f"simulated, {steps} steps, {args.repeats} repeats, load average "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 cores)"
    )
    for repeat in range(1, args.repeats + 1):
        runs["bench"].append(run_worker("bench", scenario_args))
        runs["peer"].append(peer := run_worker("peer", peer_args))
        runs["plant"].append(run_worker("plant", ["--sim-ns", str(sim_ns)]))
        line = (
            f"  repeat {repeat}: bench {runs['bench'][-1]['cpu_s'] * us:.1f}, "
            f"peer {peer['cpu_s'] * us:.1f}, plant alone {runs['plant'][-1]['cpu_s'] * us:.1f}"
        )
        if compiled is not None:
            runs["compiled"].append(run_worker("bench", scenario_args, compiled))
            line += f", compiled {runs['compiled'][-1]['cpu_s'] * us:.1f}"
        line += " CPU us/step: bench / peer " + " and ".join(
            f"{runs[kind][-1]['cpu_s'] / peer['cpu_s']:.2f}x"
            for kind in ("bench", "compiled")
            if runs[kind]
        )
        print(line, f"(load {os.getloadavg()[0]:.2f})")
    counts = result.frames
    sent = sum(c["sent"] for c in counts.values())
    received = sum(c["received"] for c in counts.values())
    print(
        f"  bench: {sent} frames sent, {received} received (all supervised, decoded, logged); "
        f"peer: {len(schedule)} periodic messages, {peer['sent']:.0f} sent, "
        f"{peer['received']:.0f} received and decoded"
    )

    def median(kind: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[kind]) * us

    def fastest(kind: str) -> float:
        return min(r["cpu_s"] for r in runs[kind]) * us

    print(f"{'':44s}{'CPU us/step':>12s}{'fastest':>9s}{'wall us/step':>14s}")
    rows = [
        ("bench step loop (paper_table3, everything)", "bench"),
        ("peer: bare python-can + cantools restbus", "peer"),
        ("plant alone (bench_plant launch)", "plant"),
        ("bench step loop, compiled plant", "compiled"),
    ]
    for label, kind in rows:
        if runs[kind]:
            wall = f"{median(kind, 'wall_s'):14.1f}" if "wall_s" in runs[kind][0] else ""
            print(f"{label:44s}{median(kind, 'cpu_s'):12.1f}{fastest(kind):9.1f}{wall}")
    for label, kind in (("bench", "bench"), ("bench with the compiled plant", "compiled")):
        if not runs[kind]:
            continue
        ratios = [b["cpu_s"] / p["cpu_s"] for b, p in zip(runs[kind], runs["peer"], strict=True)]
        ratio = fastest(kind) / fastest("peer")
        verdict = "met" if ratio <= TARGET_RATIO else "NOT met"
        passed = f"; checks passed: {result.passed}" if kind == "bench" else ""
        print(
            f"{label} / peer (CPU per step, fastest run of each): {ratio:.2f}x; target <= "
            f"{TARGET_RATIO:g}x: {verdict}{passed} (per-repeat ratios: median "
            f"{statistics.median(ratios):.2f}x, range {min(ratios):.2f}-{max(ratios):.2f})"
        )
    if not args.no_profile:
        profile_bench(args.scenario, args.top)


if __name__ == "__main__":
    main()
