"""Virtual time: a whole scenario run per step and as a whole process, beside a bare python-can
+ cantools restbus.

The ``paper_table3`` scenario (60 s full-throttle standing start) runs through
``hil.scenario.runner.run_scenario`` exactly as ``hil run`` does it: the reference TCU on the
bench's own virtual buses, both buses, every frame encoded (counter, CRC), sent, received,
supervised, decoded and logged to BLF, the trace CSV, the metrics and the checks; plots off.  Its
peer (:mod:`restbus_peer`) moves the same periodic messages (read from the run's own CAN log:
same buses, same ids, same senders, the DBC's cycles) over python-can virtual buses for the same
simulated time at the same step, with cantools encoding and decoding every frame and nothing
else to do.  One untimed run in this process gives the peer its schedule (its CAN log, kept for the
workers); then, alternately, ``--repeats`` times, each in a fresh worker subprocess started the
same way: the bench with the default install (the compiled plant ``hil run`` steps when it is
built from these sources, :mod:`hil.compiled_plant`; this script builds it into the cache first
when it is not there, as the install step does), the bench with the pure-Python plant (the
reference), the peer and the plant alone (``bench_plant``'s launch).  Each bench worker says which
plant ran and the figures are refused if it is not the one asked for.  ``--no-compiled`` leaves
the compiled plant out; without mypyc or a C compiler a line says why it is not measured.

Per-step cost is CPU time of the calling thread (``time.thread_time``) over the step loop
(``Bench.run`` for the bench, the peer's loop for the peer), so the figure does not depend on
how many other processes share the 2 cores; wall time is printed beside it.  Every repeat
prints its own figures and its ratio bench / peer (the two measured back to back, so a machine
whose speed drifts during the benchmark moves both), and the table gives the median and the
fastest run of each column.  The figure of merit (target: <= 1.0 with the default install), for
each plant, is the ratio of the fastest bench run to the fastest peer run: on a shared machine
interference (other tenants' cache and memory traffic, which no load average shows) only ever
adds time, so each side's fastest run is the closest to its own cost (``timeit``'s reasoning);
the median and the range of the per-repeat ratios are printed beside it to show the spread.

The whole process (target: <= 1.2): ``hil run SCENARIO --no-plots`` (the default install) and
the peer as a process of its own (``restbus_peer.py --schedule``: it imports python-can and
cantools, loads the DBCs, moves the same messages for the same simulated time and exits), both
timed from spawn to exit, alternately, ``--repeats`` times: CPU time of the process (user +
system, ``os.wait4``) and wall time; the figure of merit again the ratio of the fastest runs.

A profile of one more bench run follows: CPU time by area of the code (cProfile, own time of
each function attributed to its module) and the functions with the most own time; it is of the
pure-Python plant (cProfile cannot see inside compiled functions).

    python benchmarks/bench_virtual.py [--scenario scenarios/paper_table3.yaml] [--repeats 3]
                                       [--top 25] [--no-profile] [--no-compiled]
                                       [--no-whole-process]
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

import restbus_peer

# hil.bench, the runner and the plant are imported where they are used: a bench worker chooses
# its plant (hil.compiled_plant) before any plant module is imported, as the hil process does

ROOT = Path(__file__).resolve().parents[1]
TARGET_LOOP = 1.0
"""The step loop with the default install, against the peer's."""
TARGET_PROCESS = 1.2
"""The whole process, against the peer's."""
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
    # stdlib modules that only python-can's virtual bus calls in the step loop (the bench's own
    # buses are hil.can.inprocess's, which uses neither): send copies each frame for every
    # receiver (copy.deepcopy), delivery is a queue.Queue per endpoint
    ("/copy.py", "python-can virtual bus: copy.deepcopy"),
    ("/queue.py", "python-can virtual bus: queue.Queue"),
    ("/threading.py", "python-can virtual bus: queue.Queue"),
)


class _LoopTimer:
    """CPU and wall seconds spent in ``Bench.run`` (the step loop), by wrapping it."""

    def __init__(self) -> None:
        import hil.bench

        self._bench = hil.bench.Bench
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

        self._bench.run = run  # type: ignore[method-assign,assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        self._bench.run = self._original  # type: ignore[method-assign]


def run_bench(scenario_path: Path, *, keep_log: Path | None = None) -> tuple[Any, _LoopTimer]:
    """One scenario run as ``hil run`` does it (plots off): its result and its step loop's
    times; its CAN log is copied to ``keep_log`` when one is given."""
    from hil.scenario.loader import load_scenario
    from hil.scenario.runner import CAN_LOG, RunOptions, run_scenario

    scenario = load_scenario(scenario_path)
    with tempfile.TemporaryDirectory() as tmp, _LoopTimer() as loop:
        out = Path(tmp) / "run"
        result = run_scenario(scenario, out, RunOptions(plots=False))
        if keep_log is not None:
            shutil.copyfile(out / CAN_LOG, keep_log)
    return result, loop


def run_worker(kind: str, args: list[str]) -> dict[str, Any]:
    """One timed run of ``kind`` ("bench": the default install, "pure": the bench on the
    pure-Python plant, "peer" or "plant") in a fresh worker subprocess; what it measured."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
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
    return result


def _worker(args: argparse.Namespace) -> None:
    """The worker side of :func:`run_worker`: one run, its figures as a JSON line."""
    if args.worker in ("bench", "pure"):
        if args.worker == "bench":
            from hil.compiled_plant import use_compiled_plant

            use_compiled_plant()  # what the hil process does first
        import plant

        result, loop = run_bench(args.scenario)
        figures = {
            "cpu_s": loop.cpu_s,
            "wall_s": loop.wall_s,
            "passed": result.passed,
            "compiled": plant.compiled(),
        }
    elif args.worker == "peer":
        from hil.scenario.loader import load_scenario

        scenario = load_scenario(args.scenario)
        schedule = restbus_peer.schedule_from_log(args.log, scenario.signal_map)
        figures = restbus_peer.measure(schedule, args.sim_ns, scenario.step_ns)
    else:
        import bench_plant

        figures = {"cpu_s": bench_plant._run("launch", args.sim_ns / 1e9)}
    print(json.dumps(figures))


def run_process(command: list[str]) -> dict[str, float]:
    """CPU (user + system) and wall seconds of one whole process, spawn to exit."""
    with tempfile.TemporaryDirectory() as cwd:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        wall0 = time.perf_counter()
        proc = subprocess.Popen(
            command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - wall0
        proc.returncode = os.waitstatus_to_exitcode(status)
        stderr = proc.stderr.read().decode() if proc.stderr else ""
        if proc.stderr:
            proc.stderr.close()
    if proc.returncode not in (0, 1):  # 1: a check failed, still a whole run
        raise SystemExit(f"{' '.join(command)}: exit {proc.returncode}: {stderr.strip()}")
    return {"cpu_s": usage.ru_utime + usage.ru_stime, "wall_s": wall}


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
    parser.add_argument("--no-whole-process", action="store_true", help="the step loop only")
    parser.add_argument(
        "--worker", choices=("bench", "pure", "peer", "plant"), help=argparse.SUPPRESS
    )
    parser.add_argument("--log", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--sim-ns", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _worker(args)
        return
    compiled = False
    if not args.no_compiled:
        from hil.compiled_plant import build_cached, find_build, toolchain_problem

        problem = toolchain_problem()
        if problem is not None:
            print(f"compiled plant: not measured ({problem}): the default install is the pure one")
        else:
            if find_build() is None:
                print("compiled plant: building it into the cache (the install step)")
            build_cached()
            compiled = True
    with tempfile.TemporaryDirectory() as tmp:
        _measure(args, compiled, Path(tmp))


def _ratio_line(
    label: str, runs: list[dict[str, Any]], peers: list[dict[str, Any]]
) -> tuple[str, float]:
    """The fastest run's ratio to the fastest peer's, and a line with it and the per-repeat
    ratios' median and range."""
    ratios = [b["cpu_s"] / p["cpu_s"] for b, p in zip(runs, peers, strict=True)]
    ratio = min(r["cpu_s"] for r in runs) / min(p["cpu_s"] for p in peers)
    return (
        f"{label}: {ratio:.2f}x (per-repeat ratios: median {statistics.median(ratios):.2f}x, "
        f"range {min(ratios):.2f}-{max(ratios):.2f})"
    ), ratio


def _measure(args: argparse.Namespace, compiled: bool, tmp: Path) -> None:
    """The alternating runs and the figures (``compiled``: the default install's plant is the
    compiled one)."""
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
    plant_name = "compiled" if compiled else "pure-Python"
    print(
        f"virtual-time benchmark: {args.scenario.name}, {result.timing['sim_time_s']:g} s "
        f"simulated, {steps} steps, {args.repeats} repeats, default install: the {plant_name} "
        f"plant; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 cores)"
    )
    kinds = ("bench", "pure") if compiled else ("pure",)
    for repeat in range(1, args.repeats + 1):
        for kind in kinds:
            runs[kind].append(figures := run_worker(kind, scenario_args))
            if figures["compiled"] != (kind == "bench"):
                raise SystemExit(f"the {kind} worker ran the wrong plant")
        runs["peer"].append(peer := run_worker("peer", peer_args))
        runs["plant"].append(run_worker("plant", ["--sim-ns", str(sim_ns)]))
        line = f"  repeat {repeat}:" + "".join(
            f" {kind} {runs[kind][-1]['cpu_s'] * us:.1f}," for kind in (*kinds, "peer", "plant")
        )
        line += " CPU us/step; bench / peer " + " and ".join(
            f"{runs[kind][-1]['cpu_s'] / peer['cpu_s']:.2f}x ({kind})" for kind in kinds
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

    print(f"{'':50s}{'CPU us/step':>12s}{'fastest':>9s}{'wall us/step':>14s}")
    rows = [
        ("bench step loop, default install (compiled)", "bench"),
        ("bench step loop, pure-Python plant", "pure"),
        ("peer: bare python-can + cantools restbus", "peer"),
        ("plant alone, pure (bench_plant launch)", "plant"),
    ]
    for label, kind in rows:
        if runs[kind]:
            wall = f"{median(kind, 'wall_s'):14.1f}" if "wall_s" in runs[kind][0] else ""
            print(f"{label:50s}{median(kind, 'cpu_s'):12.1f}{fastest(kind):9.1f}{wall}")
    default = "the compiled plant" if compiled else "the pure-Python plant"
    text, ratio = _ratio_line(
        f"bench with the default install ({default}) / peer (CPU per step, fastest run of each)",
        runs[kinds[0]],
        runs["peer"],
    )
    verdict = "met" if ratio <= TARGET_LOOP else "NOT met"
    print(f"{text}; target <= {TARGET_LOOP:.1f}x: {verdict}; checks passed: {result.passed}")
    if compiled:
        text, _ = _ratio_line("bench with the pure-Python plant / peer", runs["pure"], runs["peer"])
        print(text)
    if not args.no_whole_process:
        _whole_process(args, schedule, result, sim_ns, tmp)
    if not args.no_profile:
        profile_bench(args.scenario, args.top)


def _whole_process(
    args: argparse.Namespace, schedule: list[Any], result: Any, sim_ns: int, tmp: Path
) -> None:
    """``hil run SCENARIO --no-plots`` and the peer as a process, spawn to exit, alternately."""
    sched = tmp / "schedule.json"
    restbus_peer.write_schedule(schedule, result.scenario.signal_map, sched)
    step_ms = result.scenario.step_ns / 1e6
    hil_run = [sys.executable, "-m", "hil", "run", str(args.scenario.resolve()), "--no-plots"]
    peer = [
        sys.executable,
        str(Path(restbus_peer.__file__).resolve()),
        "--schedule",
        str(sched),
        "--seconds",
        f"{sim_ns / 1e9:g}",
        "--step-ms",
        f"{step_ms:g}",
    ]
    runs: dict[str, list[dict[str, float]]] = defaultdict(list)
    print(
        f"\nwhole process, spawn to exit ({args.repeats} repeats, alternating; "
        f"load {os.getloadavg()[0]:.2f}):"
    )
    for repeat in range(1, args.repeats + 1):
        runs["hil"].append(run_process([*hil_run, "--out", str(tmp / f"run{repeat}")]))
        runs["peer"].append(run_process(peer))
        h, p = runs["hil"][-1], runs["peer"][-1]
        print(
            f"  repeat {repeat}: hil run {h['cpu_s']:.2f} s CPU ({h['wall_s']:.2f} s wall), "
            f"peer process {p['cpu_s']:.2f} s CPU ({p['wall_s']:.2f} s wall): "
            f"{h['cpu_s'] / p['cpu_s']:.2f}x (load {os.getloadavg()[0]:.2f})"
        )
    print(f"{'':50s}{'CPU s':>9s}{'fastest':>9s}{'wall s':>9s}{'fastest':>9s}")
    for label, kind in (
        (f"hil run {args.scenario.name} --no-plots", "hil"),
        ("peer process (restbus_peer.py --schedule)", "peer"),
    ):
        cpu = [r["cpu_s"] for r in runs[kind]]
        wall = [r["wall_s"] for r in runs[kind]]
        print(
            f"{label:50s}{statistics.median(cpu):9.2f}{min(cpu):9.2f}"
            f"{statistics.median(wall):9.2f}{min(wall):9.2f}"
        )
    text, ratio = _ratio_line(
        "whole hil run / peer process (CPU, fastest run of each)", runs["hil"], runs["peer"]
    )
    wall_ratio = min(r["wall_s"] for r in runs["hil"]) / min(r["wall_s"] for r in runs["peer"])
    verdict = "met" if ratio <= TARGET_PROCESS else "NOT met"
    print(f"{text}; wall {wall_ratio:.2f}x; target <= {TARGET_PROCESS:.1f}x: {verdict}")


if __name__ == "__main__":
    main()
