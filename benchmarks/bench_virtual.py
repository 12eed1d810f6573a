"""Virtual time: real-time factor of a whole scenario run next to the plant-only loop's.

The ``paper_table3`` scenario (60 s full-throttle standing start) runs through
``hil.scenario.runner.run_scenario`` exactly as ``hil run`` does it: the reference TCU on its own
python-can virtual buses, both buses, every frame encoded (counter, CRC), sent, received,
supervised, decoded and logged to BLF, the trace CSV and the metrics, plots off.  In the same
process and the same run, the plant alone (``bench_plant``'s full-throttle launch with timed
shifts, same 60 s) gives the ceiling, so the cost of everything but the physics is a ratio.
Figures are medians over ``--repeats``; the load average is printed because other engineers'
test suites share the 2 cores.  ``--breakdown`` adds one instrumented run that times each part
of the step (the wrappers add ≈ 0.3 µs per call, so the parts sum to more than the plain run).

    python benchmarks/bench_virtual.py [--scenario scenarios/paper_table3.yaml] [--repeats 3]
                                       [--breakdown] [--profile]

Target (issue 7): the scenario at least 50x faster than real time.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_plant

from hil.scenario.loader import load_scenario
from hil.scenario.runner import RunOptions, RunResult, run_scenario

ROOT = Path(__file__).resolve().parents[1]
TARGET_FACTOR = 50.0


def run_once(scenario_path: Path) -> tuple[float, RunResult]:
    """Wall seconds of one scenario run (load + run + reports, plots off) and its result."""
    scenario = load_scenario(scenario_path)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        result = run_scenario(scenario, Path(tmp) / "run", RunOptions(plots=False))
        return time.perf_counter() - start, result


def _wrap(owner: Any, name: str, label: str, totals: dict[str, int]) -> Callable[[], None]:
    original = getattr(owner, name)
    clock = time.perf_counter_ns

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return original(*args, **kwargs)
        finally:
            totals[label] += clock() - t0

    setattr(owner, name, timed)
    return lambda: setattr(owner, name, original)


def breakdown(scenario_path: Path) -> tuple[dict[str, int], int]:
    """ns spent per part of the step over one instrumented run, and the number of steps."""
    import can.interfaces.virtual as virtual

    import hil.bench as bench
    import hil.can.codec as codec
    import hil.can.supervision as supervision
    import hil.recorder as recorder
    import hil.tcu.controller as controller
    import hil.tcu.node as node
    import plant.model as model

    totals: dict[str, int] = defaultdict(int)
    parts = [
        (bench.Bench, "step_to", "bench step (all of it)"),
        (model.Plant, "step", "plant.step"),
        (model.Plant, "sensors", "plant.sensors"),
        (bench.Bench, "_receive", "bench receive (drain, supervise, decode, log)"),
        (bench.Bench, "_transmit", "bench transmit (encode, send, log)"),
        (node.TcuNode, "_receive", "TCU receive"),
        (node.TcuNode, "_send_due", "TCU transmit"),
        (controller.TcuController, "step", "TCU controller"),
        (recorder.CanRecorder, "flush_due", "recorder flush"),
        (recorder.CanRecorder, "log", "  of which recorder.log"),
        (codec.MessageCodec, "encode", "  of which codec.encode"),
        (supervision.BusReceiver, "accept", "  of which BusReceiver.accept"),
        (virtual.VirtualBus, "send", "  of which VirtualBus.send"),
        (virtual.VirtualBus, "recv", "  of which VirtualBus.recv"),
    ]
    undo = [_wrap(owner, name, label, totals) for owner, name, label in parts]
    original_add = bench.Bench.add_observer

    def add_observer(self: bench.Bench, every_ns: int, fn: Any) -> None:
        label = f"runner observer {fn.__name__}"

        def timed(b: bench.Bench, t_ns: int) -> None:
            t0 = time.perf_counter_ns()
            fn(b, t_ns)
            totals[label] += time.perf_counter_ns() - t0

        original_add(self, every_ns, timed)

    bench.Bench.add_observer = add_observer  # type: ignore[method-assign]
    try:
        _, result = run_once(scenario_path)
    finally:
        bench.Bench.add_observer = original_add  # type: ignore[method-assign]
        for restore in undo:
            restore()
    return dict(totals), int(result.timing["steps"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "paper_table3.yaml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--breakdown", action="store_true", help="time each part of the step")
    parser.add_argument("--profile", action="store_true", help="cProfile one run (top 25)")
    args = parser.parse_args()

    load = os.getloadavg()
    walls: list[float] = []
    loop_walls: list[float] = []
    plant_walls: list[float] = []
    result: RunResult | None = None
    for _ in range(args.repeats):
        wall, result = run_once(args.scenario)
        walls.append(wall)
        loop_walls.append(float(result.timing["wall_time_s"]))
        sim_s = float(result.timing["sim_time_s"])
        plant_walls.append(bench_plant._run("launch", sim_s))
    assert result is not None
    sim_s = float(result.timing["sim_time_s"])
    steps = int(result.timing["steps"])
    frames = sum(c["sent"] for c in result.frames.values())
    wall, plant_wall = statistics.median(walls), statistics.median(plant_walls)
    loop_wall = statistics.median(loop_walls)
    factor, plant_factor = sim_s / wall, sim_s / plant_wall
    loop_factor = sim_s / loop_wall
    print(f"virtual-time benchmark: {args.scenario.name}, {sim_s:g} s simulated, {steps} steps,")
    print(
        f"  {frames} frames sent by the bench (+ the TCU's), median of {args.repeats}, "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 cores)"
    )
    print(f"{'':28s}{'wall s':>9s}{'us/step':>10s}{'x real time':>13s}")
    print(
        f"{'whole run (load+run+reports)':28s}{wall:9.3f}{wall / steps * 1e6:10.1f}{factor:13.1f}"
    )
    print(
        f"{'  of which the step loop':28s}{loop_wall:9.3f}{loop_wall / steps * 1e6:10.1f}"
        f"{loop_factor:13.1f}"
    )
    print(
        f"{'plant-only loop':28s}{plant_wall:9.3f}{plant_wall / steps * 1e6:10.1f}"
        f"{plant_factor:13.1f}"
    )
    print(
        f"step loop minus plant (CAN + TCU + runner observers): "
        f"{(loop_wall - plant_wall) / steps * 1e6:.1f} us/step; plant-only / step loop = "
        f"{plant_factor / loop_factor:.2f}; load + reports {wall - loop_wall:.2f} s"
    )
    print(f"checks passed: {result.passed}; runs (s): {', '.join(f'{w:.3f}' for w in walls)}")
    verdict = "met" if factor >= TARGET_FACTOR else "NOT met"
    print(
        f"target {TARGET_FACTOR:g}x real time: {verdict} ({factor:.1f}x whole run, "
        f"{loop_factor:.1f}x step loop)"
    )

    if args.breakdown:
        totals, n = breakdown(args.scenario)
        print("\nbreakdown (one instrumented run, us per 1 ms step):")
        for label, ns in sorted(totals.items(), key=lambda item: -item[1]):
            print(f"  {label:48s}{ns / n / 1000:7.2f}")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.enable()
        run_once(args.scenario)
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


if __name__ == "__main__":
    main()
