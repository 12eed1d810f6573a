"""Real time: how well the bench's periodic frames keep their absolute schedule, seen from outside.

In a private network namespace (``tests/netns.py``: loopback only, multicast routed to lo) three
processes run at once:

* the bench: ``hil run SCENARIO --realtime`` with both buses on python-can ``udp_multicast``
  (1 ms plant step, the reference TCU in-process on its own bus objects, counters, CRCs, BLF
  log, trace and metrics: the whole product);
* the peer: python-can ``send_periodic`` sending the same frame ids at the same periods with
  static payloads, on two buses of its own (own groups and ports);
* the receiver: joins all four groups and keeps every frame's kernel receive timestamp
  (``SO_TIMESTAMPNS``, which python-can's udp_multicast uses).

The bench runs in one or several variants in turn, to weigh each lever (``--variants``; the
default is ``at-tick,at-tick+no-slice``: what ``hil run --realtime`` does, and what it did
before 2026-12-24):

* ``after-step``: frames due at t sent after the step's work (``tx_at_tick=False``, what
  ``hil run --realtime`` did first), staggered first sends (``tx_phase="spread"``), the clock
  waiting with naps;
* ``naps``: frames due at t sent first, from the previous step's state, then the step
  (``tx_at_tick=True``), the clock waiting as it did until 2026-12-16 (``wait="naps"``: sleep
  to 300 µs before the deadline, ``sleep(0)`` naps to 100 µs before it, spin the rest);
* ``at-tick``: what ``hil run --realtime`` does now: frames at the tick, the adaptive wait
  (one sleep to a learnt margin before the deadline, then a short spin) and a 100 µs
  fair-scheduler slice for the thread that waits (see :class:`hil.clock.RealTimeClock`);
* ``at-tick+no-slice``: the same with the kernel's default slice (``fair_slice_ns=None``,
  what ``hil run --realtime`` did until 2026-12-24);
* ``at-tick+slice``: the slice asked for by ``--rt-slice 100`` (no privilege), the same as
  the default since 2026-12-24;
* ``at-tick+fifo``: under ``SCHED_FIFO`` priority 50 with locked memory
  (``--rt-priority 50 --mlock``: needs the privilege);
* ``at-tick+fifo+cpu1``: and pinned to CPU 1 (``--cpus 1``).

The bench process runs ``hil run`` through ``--role bench``, which only forces the runner's
``BenchConfig`` fields and ``RealTimeClock`` arguments of the variant.

The issue's two conditions are made by the benchmark itself (``--conditions``, both by
default): ``idle`` adds nothing; ``compete`` starts one CPU-bound process (a Python busy loop,
outside the namespace, normal priority) beside the three for the whole of each run.  Repeats
interleave conditions and variants, and each run prints the load average before it, so the
bench and its peer always share the same minute of the machine.

For each (bus, id) the receiver's timestamps are fitted to an absolute grid ``t0 + k * T``
(:func:`fit_grid`: the nominal period and the median offset, refitted over the on-time frames
only, so stalls do not tilt it), and a frame is
on time when it is within 100 µs of its grid point; a frame never received counts as late.  The
share of on-time frames is computed the same way for the bench and the peer over the same time
window, per repeat; a table per condition gives medians over repeats, the bench's own step
lateness (p50/p99 from its summary) and the bench process's CPU use (user + sys over wall, for
the whole process and for the run loop alone).

    python benchmarks/bench_realtime.py [--scenario scenarios/launch_and_shift.yaml]
                                        [--repeats 3] [--variants at-tick,...]
                                        [--conditions idle,compete]

Needs root (``ip netns``).  Target (issue 27, 4): at idle and with the competitor, the bench's
share >= send_periodic's - 0.03 in every run (three of three by default); each target line
gives every run's pair, the step lateness p99 and the overruns.  Issue 17's bars beside it:
p50 lateness <= 20 µs, CPU in the loop <= half a core.  ``BENCH_RT_STALLS=FILE`` (diagnostics)
makes the bench append each step later than 300 µs and each garbage-collector pass to FILE,
with its bench time.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

if TYPE_CHECKING:
    import can

WITHIN_NS = 100_000


# ------------------------------------------------------------------ roles (run in the netns)
def _udp(spec: str) -> can.BusABC:
    import can

    head, _, opts = spec.partition(",")
    _, _, group = head.partition(":")
    port = int(opts.split("=")[1])
    return can.Bus(interface="udp_multicast", channel=group, port=port, receive_own_messages=False)


def role_receiver(specs: dict[str, str], seconds: float, out: Path) -> None:
    """Record (id, kernel timestamp) of every frame on each labelled group for ``seconds``."""
    stop = threading.Event()
    seen: dict[str, list[tuple[int, float]]] = {label: [] for label in specs}
    buses = {label: _udp(spec) for label, spec in specs.items()}

    def listen(label: str) -> None:
        bus, sink = buses[label], seen[label]
        while not stop.is_set():
            msg = bus.recv(0.2)
            if msg is not None:
                sink.append((msg.arbitration_id, msg.timestamp))

    threads = [threading.Thread(target=listen, args=(label,), daemon=True) for label in specs]
    for t in threads:
        t.start()
    print("ready", flush=True)
    time.sleep(seconds)
    stop.set()
    for t in threads:
        t.join()
    for bus in buses.values():
        bus.shutdown()
    out.write_text(json.dumps(seen))


def role_peer(specs: dict[str, str], schedule: dict[str, list[list[int]]], seconds: float) -> None:
    """python-can send_periodic: the same ids and periods, static payloads, for ``seconds``."""
    import can

    buses = {name: _udp(spec) for name, spec in specs.items()}
    tasks = []
    for name, entries in schedule.items():
        for frame_id, period_ms, length in entries:
            msg = can.Message(arbitration_id=frame_id, data=bytes(length), is_extended_id=False)
            tasks.append(buses[name].send_periodic(msg, period_ms / 1000))
    print("ready", flush=True)
    time.sleep(seconds)
    for task in tasks:
        task.stop()
    for bus in buses.values():
        bus.shutdown()


# ------------------------------------------------------------------ analysis
def fit_grid(ts: list[int], period_ns: int) -> tuple[list[int], float, float]:
    """Each stamp's grid index ``k`` and the grid ``t0 + k * T`` fitted to the on-time frames.

    T starts at the nominal period (both sides schedule on CLOCK_MONOTONIC and the receiver
    stamps with CLOCK_REALTIME, which the kernel slews at the same rate), t0 at the median
    residual; then T and t0 are refitted by least squares over the frames within 100 µs of
    that grid only, twice.  A least-squares fit over every frame (:func:`fit_grid_all`, this
    benchmark's fit until 2026-12-24) lets the late frames of stalls tilt the grid, the more
    the nearer they are to either end of the window (their lever arm is up to half the
    window): in a recorded run at load 2.5 one 10 ms message of the bench came out 285 ns per
    period slow, its punctual frames' residuals spread evenly over -200..+100 µs, and the
    bench's share was 0.82 by that fit against 0.86 by this one (send_periodic's 0.93 by both);
    at load 5.7, 0.44 against 0.80 (send_periodic 0.84 and 0.88).  The bench's stalls are the
    ones that tilt: it catches up after one in a burst of back-to-back steps, while each of
    send_periodic's threads sends its own frames.
    """
    first = ts[0]
    ks = [round((t - first) / period_ns) for t in ts]
    period = float(period_ns)
    t0 = statistics.median(t - k * period for k, t in zip(ks, ts, strict=True))
    for _ in range(2):
        inliers = [
            (k, t) for k, t in zip(ks, ts, strict=True) if abs(t - t0 - k * period) <= WITHIN_NS
        ]
        if len(inliers) < 3:
            break
        mk = statistics.fmean(k for k, _ in inliers)
        mt = statistics.fmean(t for _, t in inliers)
        var = sum((k - mk) ** 2 for k, _ in inliers)
        if not var:
            break
        period = sum((k - mk) * (t - mt) for k, t in inliers) / var
        t0 = statistics.median(t - k * period for k, t in zip(ks, ts, strict=True))
    return ks, t0, period


def fit_grid_all(ts: list[int], period_ns: int) -> tuple[list[int], float, float]:
    """The fit before 2026-12-24, for comparison: T by least squares over every frame, t0 by
    the median residual."""
    first = ts[0]
    ks = [round((t - first) / period_ns) for t in ts]
    mk, mt = statistics.fmean(ks), statistics.fmean(ts)
    var = sum((k - mk) ** 2 for k in ks)
    period = sum((k - mk) * (t - mt) for k, t in zip(ks, ts, strict=True)) / var if var else 0
    t0 = statistics.median(t - k * period for k, t in zip(ks, ts, strict=True))
    return ks, t0, period


def on_time(
    stamps: list[float], period_ns: int, t_lo: float, t_hi: float, fit: Any = fit_grid
) -> tuple[int, int]:
    """(frames within 100 µs of the fitted absolute grid, frames the grid expects) in a window."""
    ts = sorted(int(t * 1e9) for t in stamps if t_lo <= t <= t_hi)
    if len(ts) < 3:
        return 0, max(1, round((t_hi - t_lo) * 1e9 / period_ns))
    ks, t0, period = fit(ts, period_ns)
    best: dict[int, float] = {}
    for k, t in zip(ks, ts, strict=True):
        err = abs(t - (t0 + k * period))
        best[k] = min(best.get(k, err), err)
    good = sum(1 for err in best.values() if err <= WITHIN_NS)
    return good, ks[-1] - ks[0] + 1


def analyse(
    seen: dict[str, list[list[float]]], periods: dict[str, dict[int, int]]
) -> dict[str, float]:
    """On-time shares of the bench and the peer over the window where both sent."""
    bench = [t for label in ("bench-vehicle", "bench-plant") for _, t in seen[label]]
    peer = [t for label in ("peer-vehicle", "peer-plant") for _, t in seen[label]]
    if not bench or not peer:
        raise SystemExit("no frames received (bench or peer did not run)")
    lo, hi = max(min(bench), min(peer)) + 0.5, min(max(bench), max(peer)) - 0.5
    shares = {}
    for who in ("bench", "peer"):
        for suffix, fit in (("", fit_grid), ("_fit_all", fit_grid_all)):
            good = expected = 0
            for bus in ("vehicle", "plant"):
                by_id: dict[int, list[float]] = {}
                for frame_id, t in seen[f"{who}-{bus}"]:
                    by_id.setdefault(int(frame_id), []).append(t)
                for frame_id, period_ns in periods[bus].items():
                    g, e = on_time(by_id.get(frame_id, []), period_ns, lo, hi, fit)
                    good, expected = good + g, expected + e
            shares[who + suffix] = good / expected
    shares["window_s"] = hi - lo
    return shares


# ------------------------------------------------------------------ orchestration
def _schedule() -> tuple[dict[str, list[list[int]]], dict[str, dict[int, int]]]:
    from hil.signal_map import load_signal_map

    smap = load_signal_map(None)
    schedule: dict[str, list[list[int]]] = {}
    periods: dict[str, dict[int, int]] = {}
    for name, bus_map in smap.buses.items():
        schedule[name] = [
            [m.codec.frame_id, int(m.codec.cycle_time_ms or 0), m.codec.length]
            for m in bus_map.send
        ]
        periods[name] = {fid: ms * 1_000_000 for fid, ms, _ in schedule[name]}
    return schedule, periods


AT_TICK = {"tx_phase": "spread", "tx_at_tick": True}

#: Variant name -> (BenchConfig fields forced on the runner's bench, RealTimeClock arguments
#: forced on the runner's clocks, extra ``hil run`` options).
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any], list[str]]] = {
    "after-step": ({"tx_phase": "spread", "tx_at_tick": False}, {"wait": "naps"}, []),
    "naps": (AT_TICK, {"wait": "naps"}, []),
    "at-tick": (AT_TICK, {}, []),
    "at-tick+no-slice": (AT_TICK, {"fair_slice_ns": None}, []),
    "at-tick+slice": (AT_TICK, {}, ["--rt-slice", "100"]),
    "at-tick+fifo": (AT_TICK, {}, ["--rt-priority", "50", "--mlock"]),
    "at-tick+fifo+cpu1": (AT_TICK, {}, ["--rt-priority", "50", "--mlock", "--cpus", "1"]),
}
DEFAULT_VARIANTS = ("at-tick", "at-tick+no-slice")
CONDITIONS = ("idle", "compete")


def role_compete(seconds: float) -> None:
    """A CPU-bound competitor: a Python busy loop for ``seconds``."""
    end = time.perf_counter() + seconds
    print("ready", flush=True)
    x = 0
    while time.perf_counter() < end:
        x = (x * 31 + 7) % 1_000_003


def role_bench(variant: str, argv: list[str]) -> int:
    """``hil run ARGV`` with the runner's bench built with ``variant``'s fields (shim).

    The process starts as the ``hil`` command's does (:func:`hil.cli.console_main`): python-can
    without its MF4 module's asammdf, and the compiled plant when one is built from the
    plant's sources in use (unless ``--pure-plant``), both before the shims import the bench.
    """
    from hil import compiled_plant
    from hil.python_can_import import import_python_can_without_mf4

    import_python_can_without_mf4()
    if "--pure-plant" not in argv:
        compiled_plant.use_compiled_plant()
    import plant

    print(f"PLANT {'compiled' if plant.compiled() else 'python'}", file=sys.stderr, flush=True)
    import hil.bench
    import hil.scenario.runner
    from hil.bench import BenchConfig
    from hil.cli import main as hil_main
    from hil.clock import RealTimeClock

    forced, clock_args, _ = VARIANTS[variant]

    def shim(**fields: Any) -> BenchConfig:
        return BenchConfig(**{**fields, **forced})

    def clock_shim(**kwargs: Any) -> RealTimeClock:
        return RealTimeClock(**{**kwargs, **clock_args})

    hil.scenario.runner.BenchConfig = shim  # type: ignore[misc,assignment]
    hil.scenario.runner.RealTimeClock = clock_shim  # type: ignore[misc,assignment]
    run = hil.bench.Bench.run

    def timed_run(self: hil.bench.Bench, *a: Any, **k: Any) -> None:
        cpu0, wall0 = time.process_time(), time.perf_counter()
        try:
            run(self, *a, **k)
        finally:
            cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
            print(f"LOOP_CPU {cpu / wall:.4f}", file=sys.stderr, flush=True)

    hil.bench.Bench.run = timed_run  # type: ignore[method-assign]
    if os.environ.get("BENCH_RT_STALLS"):
        _watch_stalls(Path(os.environ["BENCH_RT_STALLS"]))
    return hil_main(argv)


def _watch_stalls(path: Path) -> None:
    """Diagnostics: print each step later than 300 µs and each GC pass, with bench time."""
    import gc

    import hil.clock

    wait = hil.clock.RealTimeClock.wait_until
    gc_start = [0]
    first = [0]
    sink = path.open("a", encoding="utf-8")

    def watched(self: Any, deadline_ns: int) -> int:
        late = wait(self, deadline_ns)
        first[0] = first[0] or time.perf_counter_ns() - deadline_ns
        if late > 300_000:
            print(f"STALL t={deadline_ns / 1e9:.3f} late={late / 1e3:.0f}us", file=sink)
        return late

    def on_gc(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            gc_start[0] = time.perf_counter_ns()
        else:
            took = (time.perf_counter_ns() - gc_start[0]) / 1e3
            if took > 100 or info["generation"] == 2:
                at = (gc_start[0] - first[0]) / 1e9 if first[0] else -1.0
                print(f"GC gen{info['generation']} {took:.0f}us t={at:.3f}", file=sink)

    hil.clock.RealTimeClock.wait_until = watched  # type: ignore[method-assign]
    gc.callbacks.append(on_gc)


def one_repeat(
    ns: object, scenario: Path, work: Path, index: int, variant: str, compete: bool
) -> dict[str, float]:
    from tests.netns import NetNamespace

    assert isinstance(ns, NetNamespace)
    bench_specs, peer_specs = ns.bus_specs(0), ns.bus_specs(1)
    schedule, periods = _schedule()
    labelled = {f"bench-{k}": v for k, v in bench_specs.items()}
    labelled |= {f"peer-{k}": v for k, v in peer_specs.items()}
    from hil.scenario.loader import load_scenario

    duration = load_scenario(scenario).duration_s
    window = duration + 5.0
    seen_path = work / f"seen-{index}.json"
    me = [sys.executable, str(Path(__file__).resolve())]
    receiver = subprocess.Popen(
        ns.command(
            [
                *me,
                "--role",
                "receiver",
                "--specs",
                json.dumps(labelled),
                "--seconds",
                str(window),
                "--out",
                str(seen_path),
            ]
        ),
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert receiver.stdout is not None and receiver.stdout.readline().strip() == "ready"
    peer = subprocess.Popen(
        ns.command(
            [
                *me,
                "--role",
                "peer",
                "--specs",
                json.dumps(peer_specs),
                "--seconds",
                str(window - 1),
                "--schedule",
                json.dumps(schedule),
            ]
        ),
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert peer.stdout is not None and peer.stdout.readline().strip() == "ready"
    competitor = None
    if compete:
        competitor = subprocess.Popen(
            [*me, "--role", "compete", "--seconds", str(window - 1)],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert competitor.stdout is not None and competitor.stdout.readline().strip() == "ready"
    out = work / f"run-{index}"
    argv = [*me, "--role", "bench", "--variant", variant, "--"]
    argv += ["run", str(scenario), "--realtime", "--out", str(out), *VARIANTS[variant][2]]
    for name, spec in bench_specs.items():
        argv += ["--bus", f"{name}={spec}"]
    wall0 = time.perf_counter()
    bench = subprocess.Popen(
        ns.command(argv), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    _, status, usage = os.wait4(bench.pid, 0)
    wall = time.perf_counter() - wall0
    bench.returncode = os.waitstatus_to_exitcode(status)
    if bench.returncode not in (0, 1):
        raise SystemExit(f"hil run failed: {bench.stderr.read().decode() if bench.stderr else ''}")
    errors = bench.stderr.read().decode() if bench.stderr else ""
    loop_cpu = [float(line.split()[1]) for line in errors.splitlines() if line.startswith("LOOP_")]
    compiled = any(line == "PLANT compiled" for line in errors.splitlines())
    refused = [line for line in errors.splitlines() if "refused" in line]
    if refused:
        print(f"  {variant}: {'; '.join(refused)}", flush=True)
    peer.wait()
    receiver.wait()
    if competitor is not None:
        competitor.wait()
    summary = json.loads((out / "summary.json").read_text())
    shares = analyse(json.loads(seen_path.read_text()), periods)
    timing = summary["timing"]
    return {
        **shares,
        "p50_us": timing["lateness_p50_us"],
        "p99_us": timing["lateness_p99_us"],
        "max_us": timing["lateness_max_us"],
        "overruns": timing["overruns"],
        "step_within_100us": timing["within_100us_share"],
        # the ip-netns-exec wrapper execs python, so this is the bench process itself
        "cpu_share": (usage.ru_utime + usage.ru_stime) / wall,
        "loop_cpu_share": loop_cpu[0] if loop_cpu else float("nan"),
        "compiled_plant": 1.0 if compiled else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios/launch_and_shift.yaml")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--variants",
        default=",".join(DEFAULT_VARIANTS),
        help=f"comma-separated, of {', '.join(VARIANTS)} (default {','.join(DEFAULT_VARIANTS)})",
    )
    parser.add_argument(
        "--conditions",
        default=",".join(CONDITIONS),
        help="comma-separated, of idle (nothing added) and compete (one CPU-bound process "
        "started by the benchmark for the whole of each run); default both",
    )
    parser.add_argument("--compete", action="store_true", help="same as --conditions compete")
    parser.add_argument("--variant", choices=tuple(VARIANTS), help=argparse.SUPPRESS)
    parser.add_argument(
        "--role", choices=("receiver", "peer", "bench", "compete"), help=argparse.SUPPRESS
    )
    parser.add_argument("hil_args", nargs="*", help=argparse.SUPPRESS)
    parser.add_argument("--specs", help=argparse.SUPPRESS)
    parser.add_argument("--schedule", help=argparse.SUPPRESS)
    parser.add_argument("--seconds", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role == "receiver":
        role_receiver(json.loads(args.specs), args.seconds, args.out)
        return
    if args.role == "peer":
        role_peer(json.loads(args.specs), json.loads(args.schedule), args.seconds)
        return
    if args.role == "bench":
        raise SystemExit(role_bench(args.variant, args.hil_args))
    if args.role == "compete":
        role_compete(args.seconds)
        return
    phases = tuple(v for v in args.variants.split(",") if v)
    unknown = [v for v in phases if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"--variants: no variant {unknown[0]!r} (have {', '.join(VARIANTS)})")
    conditions = ("compete",) if args.compete else tuple(c for c in args.conditions.split(",") if c)
    if not conditions or any(c not in CONDITIONS for c in conditions):
        raise SystemExit(f"--conditions: of {', '.join(CONDITIONS)}")

    from tests.netns import network_namespace

    # a SIGTERM unwinds like Ctrl-C, so the namespace is removed
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    rows: dict[tuple[str, str], list[dict[str, float]]] = {
        (c, p): [] for c in conditions for p in phases
    }
    loads: dict[str, list[float]] = {c: [] for c in conditions}
    load0 = os.getloadavg()
    print(
        f"load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} at the start (2 cores); "
        f"{args.repeats} repeats of {', '.join(phases)} in turn, under {', '.join(conditions)}",
        flush=True,
    )
    index = 0
    with network_namespace() as ns, tempfile.TemporaryDirectory() as tmp:
        if isinstance(ns, str):
            raise SystemExit(f"cannot run: {ns}")
        for repeat in range(args.repeats):
            for condition in conditions:
                for phase in phases:
                    load = os.getloadavg()[0]
                    loads[condition].append(load)
                    row = one_repeat(
                        ns, args.scenario, Path(tmp), index, phase, condition == "compete"
                    )
                    index += 1
                    rows[(condition, phase)].append(row)
                    print(
                        f"repeat {repeat + 1} {condition:>7s} {phase:>13s} (load {load:.2f}): "
                        f"bench {row['bench']:.1%} peer {row['peer']:.1%} on time, "
                        f"lateness p50 {row['p50_us']:.0f} us p99 {row['p99_us']:.0f} us, "
                        f"{row['overruns']:.0f} overruns, "
                        f"CPU {row['loop_cpu_share']:.2f} core in the loop, "
                        f"window {row['window_s']:.1f} s, "
                        f"{'compiled' if row['compiled_plant'] else 'pure-Python'} plant",
                        flush=True,
                    )
    load1 = os.getloadavg()

    for condition in conditions:
        report(args, condition, phases, rows, loads[condition], load1[0])


def report(
    args: argparse.Namespace,
    condition: str,
    phases: tuple[str, ...],
    rows: dict[tuple[str, str], list[dict[str, float]]],
    loads: list[float],
    load_end: float,
) -> None:
    """One table per condition: medians over repeats, each variant beside its peer."""

    def med(phase: str, key: str) -> float:
        return statistics.median(float(r[key]) for r in rows[(condition, phase)])

    what = "with one competing CPU-bound process" if condition == "compete" else "at idle"
    print(
        f"\nreal-time benchmark {what}: {args.scenario.name}, 1 ms step, udp_multicast in a "
        f"netns, median of {args.repeats}; load average (1 min) before each run "
        f"{min(loads):.2f}-{max(loads):.2f}, {load_end:.2f} at the end (2 cores)"
    )
    head = "".join(f"{p:>19s}{'send_periodic':>15s}" for p in phases)
    print(f"{'':44s}{head}")

    def line(label: str, key: str, fmt: str, peer: bool | str = False) -> None:
        cells = ""
        for p in phases:
            cells += f"{med(p, key):19{fmt}}"
            peer_key = peer if isinstance(peer, str) else "peer"
            cells += f"{med(p, peer_key):15{fmt}}" if peer else f"{'':15s}"
        print(f"{label:44s}{cells}")

    line("frames within 100 us of the fitted schedule", "bench", ".1%", peer=True)
    line("  the same by the fit before 2026-12-24", "bench_fit_all", ".1%", peer="peer_fit_all")
    line("bench step lateness p50 (us)", "p50_us", ".0f")
    line("bench step lateness p99 (us)", "p99_us", ".0f")
    line("bench step lateness max (us)", "max_us", ".0f")
    line("bench steps within 100 us of their deadline", "step_within_100us", ".1%")
    line("bench overruns (steps > 1 ms late)", "overruns", ".0f")
    line("bench CPU use (cores, whole process)", "cpu_share", ".2f")
    line("bench CPU use (cores, during the run loop)", "loop_cpu_share", ".2f")
    runs = {p: rows[(condition, p)] for p in phases}
    for p in phases:
        held = sum(1 for r in runs[p] if r["bench"] >= r["peer"] - 0.03)
        pairs = ", ".join(f"{r['bench']:.3f} vs {r['peer']:.3f}" for r in runs[p])
        p99s = "/".join(f"{r['p99_us']:.0f}" for r in runs[p])
        overruns = "/".join(f"{r['overruns']:.0f}" for r in runs[p])
        print(
            f"target {what} with {p}: share >= send_periodic's - 0.03 in {held} of "
            f"{len(runs[p])} runs ({pairs}); step lateness p99 {p99s} us, overruns {overruns}: "
            f"{'met' if held == len(runs[p]) else 'NOT met'}"
        )
    for p in phases:
        p50, cpu = med(p, "p50_us"), med(p, "loop_cpu_share")
        ok = p50 <= 20 and cpu <= 0.5
        print(
            f"issue 17's bars {what} with {p} (p50 <= 20 us: {p50:.0f}; CPU in the loop <= 0.5 "
            f"core: {cpu:.2f}): {'met' if ok else 'NOT met'}"
        )


if __name__ == "__main__":
    main()
