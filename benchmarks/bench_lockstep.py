"""Lock-step: scenarios against an external TCU beside the in-process one, whole command and loop.

For each scenario (default ``launch_and_shift`` and ``paper_table3``), in the same run, five
ways to run ``hil run SCENARIO --no-plots`` in virtual time, each a fresh process:

* ``in-process``: the reference TCU polled on the bench clock (``hil run``'s default);
* ``hil tcu --sil``: the same reference TCU in its own process as a lock-step client
  (python-can adapter buses; its tick is the node's 10 ms grid, one round trip per cycle);
* ``c_tcu``: the example TCU in C (``make -C examples/c_tcu``, 10 ms tick);
* ``client.py``: the shipped Python client (:mod:`hil.sil.client`) answering every STEP with
  nothing (``benchmarks/lockstep_peers.py client``, 10 ms tick);
* ``echo``: a bare socket client of the same protocol doing the same (``lockstep_peers.py
  echo``): the floor of a Python client; ``client.py`` beside it is the client's own cost.

The figures per run: ``whole s``, the ``hil run`` process from start to exit (the TCU process
is started just before it and is not waited for in that time), ``loop s``,
``timing.wall_time_s`` of summary.json (the bench's loop), and ``cpu s``, the CPU time (user +
system, from the kernel's accounting of each child, ``RUSAGE_CHILDREN``) of the bench process
and the TCU process together: on a machine whose cores are all busy, the wall time follows
the CPU the two processes need, so this column is the least noisy way to see what a lock-step
TCU costs (the second interpreter's start, the protocol on both sides).  The do-nothing TCUs
leave the car standing, so their runs fail checks (exit 1): their figure is the protocol's
cost, not a run.
Each way repeats ``--repeats`` times, interleaved; medians are printed with the ratio to the
in-process run's, then the ratio of the fastest runs (the least disturbed by other work), and the
load average, because the 2 cores are shared.

    python benchmarks/bench_lockstep.py [--repeats 3] [--scenario PATH]...

Targets (issue 27): ``hil tcu --sil`` within 1.3x of the in-process run's whole command, the
C example within 1.15x.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"hil tcu --sil": 1.3, "c_tcu": 1.15}
Way = tuple[str, Callable[[str], list[str]] | None]
NO_OP = ("client.py", "echo")
"""TCUs that send nothing: their runs get ``startup_timeout_s: 60`` (the loader's maximum) so
the bench's startup watch does not stop them at 2 s; scenarios of 60 s or more (paper_table3)
are left out for them, the watch would end those runs."""


PYCACHE = Path(tempfile.gettempdir()) / "bench-lockstep-pycache"
_cached = True


def _env() -> dict[str, str]:
    """The children's environment: the checkout on the path and, unless ``--compile-each-run``,
    bytecode cached under :data:`PYCACHE` (as an installed package has it) rather than every
    process compiling dct-hil from source when PYTHONDONTWRITEBYTECODE is set; a lock-step run
    starts two Python processes, so compiling costs it twice."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(ROOT), env.get("PYTHONPATH"))))
    if _cached:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(PYCACHE)
    return env


def _patient(scenario_path: Path, folder: Path) -> Path:
    """A copy of the scenario whose external TCU may stay silent for 60 s."""
    lines = scenario_path.read_text().splitlines()
    tcu = [i for i, line in enumerate(lines) if line.startswith("tcu:")]
    if len(tcu) != 1:
        raise SystemExit(f"{scenario_path}: expected one top-level 'tcu:' line")
    lines[tcu[0]] = "tcu: {type: external, startup_timeout_s: 60}"
    copy = folder / scenario_path.name
    copy.write_text("\n".join(lines) + "\n")
    return copy


def _duration_s(scenario_path: Path) -> float:
    for line in scenario_path.read_text().splitlines():
        if line.startswith("duration_s:"):
            return float(line.partition(":")[2].split("#")[0])
    raise SystemExit(f"{scenario_path}: no top-level duration_s line")


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def one_run(
    scenario_path: Path, argv: Callable[[str], list[str]] | None, silent: bool = False
) -> tuple[float, float, float]:
    """(whole-command seconds, bench-loop seconds, CPU seconds of bench and TCU processes) of
    one ``hil run --no-plots``; ``argv(address)`` starts the external TCU (None: the
    in-process one), ``silent`` when it sends nothing (see :data:`NO_OP`)."""
    folder = Path(tempfile.mkdtemp(prefix="lsb-", dir="/tmp"))
    try:
        if silent:
            scenario_path = _patient(scenario_path, folder)
        address = f"unix:{folder / 'tcu.sock'}"
        command = [sys.executable, "-m", "hil", "run", str(scenario_path), "--no-plots"]
        command += ["--out", str(folder / "run")]
        process = None
        cpu0 = _children_cpu_s()  # every earlier child has been waited for
        if argv is not None:
            command += ["--tcu", "external", "--sil", address]
            process = subprocess.Popen(argv(address), env=_env(), stderr=subprocess.DEVNULL)
        try:
            t0 = time.perf_counter()
            bench = subprocess.run(command, env=_env(), capture_output=True, text=True)
            whole = time.perf_counter() - t0
        finally:
            if process is not None:
                process.wait(timeout=120)
        if bench.returncode not in (0, 1):
            raise SystemExit(f"{' '.join(command)}: exit {bench.returncode}: {bench.stderr}")
        if process is not None and process.returncode != 0:
            raise SystemExit(f"{argv(address)[0] if argv else ''}: exit {process.returncode}")
        cpu = _children_cpu_s() - cpu0
        summary = json.loads((folder / "run" / "summary.json").read_text())
        return whole, float(summary["timing"]["wall_time_s"]), cpu
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenario", type=Path, action="append", default=[])
    parser.add_argument(
        "--compile-each-run",
        action="store_true",
        help="keep the environment's bytecode setting (PYTHONDONTWRITEBYTECODE: compile each time)",
    )
    args = parser.parse_args(argv)
    global _cached
    _cached = not args.compile_each_run
    scenarios = args.scenario or [
        ROOT / "scenarios" / "launch_and_shift.yaml",
        ROOT / "scenarios" / "paper_table3.yaml",
    ]
    built = subprocess.run(["make", "-s", "-C", str(ROOT / "examples" / "c_tcu")], check=False)
    if built.returncode != 0:
        return 1
    c_tcu = str(ROOT / "examples" / "c_tcu" / "tcu")
    peers = str(ROOT / "benchmarks" / "lockstep_peers.py")
    ways: list[Way] = [
        ("in-process", None),
        ("hil tcu --sil", lambda a: [sys.executable, "-m", "hil", "tcu", "--sil", a]),
        ("c_tcu", lambda a: [c_tcu, "--sil", a]),
        ("client.py", lambda a: [sys.executable, peers, "client", a]),
        ("echo", lambda a: [sys.executable, peers, "echo", a]),
    ]
    bytecode = (
        f"bytecode cached in {PYCACHE}"
        if _cached
        else "bytecode as the environment says: "
        + ("compiled each run" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "cached")
    )
    print(
        f"load average {os.getloadavg()[0]:.2f} (2 shared cores), median of {args.repeats}, "
        f"{bytecode}",
        flush=True,
    )
    for _name, start in ways[:2]:  # untimed: fills the bytecode cache of both processes
        one_run(scenarios[0], start)
    head = ("scenario", "TCU", "whole s", "ratio", "loop s", "ratio", "cpu s", "ratio")
    print(
        f"{head[0]:18} {head[1]:14} {head[2]:>8} {head[3]:>6} {head[4]:>7} {head[5]:>6} "
        f"{head[6]:>6} {head[7]:>6}  fastest whole/loop"
    )
    worst = dict.fromkeys(TARGETS, 0.0)
    peer_lines: list[str] = []
    for path in scenarios:
        runs: dict[str, list[tuple[float, float, float]]] = {name: [] for name, _ in ways}
        # the startup watch waits at most 60 s: a silent TCU cannot run a scenario that long
        silent_ok = _duration_s(path) < 60
        for _ in range(args.repeats):
            for name, start in ways:
                if name in NO_OP and not silent_ok:
                    continue
                runs[name].append(one_run(path, start, silent=name in NO_OP))
        base = [statistics.median(r[k] for r in runs["in-process"]) for k in range(3)]
        fastest_base = [min(r[k] for r in runs["in-process"]) for k in range(2)]
        for name, _ in ways:
            if not runs[name]:
                print(f"{path.stem:18} {name:14} {'n/a: 60 s or longer, see NO_OP':>31}")
                continue
            whole, loop, cpu = (statistics.median(r[k] for r in runs[name]) for k in range(3))
            if name in worst:
                worst[name] = max(worst[name], whole / base[0])
            fast_whole, fast_loop = (
                min(r[k] for r in runs[name]) / fastest_base[k] for k in range(2)
            )
            print(
                f"{path.stem:18} {name:14} {whole:8.2f} {whole / base[0]:6.2f} "
                f"{loop:7.2f} {loop / base[1]:6.2f} {cpu:6.2f} {cpu / base[2]:6.2f}  "
                f"{fast_whole:.2f} / {fast_loop:.2f}",
                flush=True,
            )
        if runs["client.py"] and runs["echo"]:
            ratios = [
                statistics.median(r[k] for r in runs["client.py"])
                / statistics.median(r[k] for r in runs["echo"])
                for k in range(3)
            ]
            peer_lines.append(
                f"{path.stem}: the shipped client (hil/sil/client.py) beside the bare echo "
                f"client, both answering every STEP with nothing: whole {ratios[0]:.2f}x, "
                f"loop {ratios[1]:.2f}x, CPU of bench + client {ratios[2]:.2f}x"
            )
    for line in peer_lines:
        print(line)
    for name, target in TARGETS.items():
        verdict = "met" if worst[name] <= target else "NOT met"
        print(
            f"target: {name} within {target}x of in-process, whole command: {verdict} "
            f"(worst {worst[name]:.2f}x)"
        )
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
