"""Real time across processes: the bench and a TCU in separate processes over python-can.

What the suite held here until issue 24 (tests/cross/test_cross_process.py, test_vcan.py,
test_tcu_kill_restart.py, tests/uds/test_cross_process_uds.py): on a shared 2-core machine a
scheduling stall of tens of ms times a TCU message out, and a TCU that sees its inputs vanish
rightly holds its gear, so these runs failed under load and passed alone.  What they claim is
now held by deterministic tests (lock-step ``hil tcu --sil`` in its own process:
tests/sil/test_lockstep_run.py, tests/uds/test_lockstep_uds.py; the minimal TCU in virtual
time: tests/cross/test_minimal_tcu_virtual.py; a killed and restarted TCU in virtual time:
tests/cross/test_tcu_kill_restart.py; udsoncan's Client in virtual time:
tests/uds/test_udsoncan_client.py; an external TCU on a scripted wall clock:
tests/scenario/test_run_command.py; udp_multicast across processes: tests/can/
test_udp_multicast.py).  This benchmark runs the real thing and says how often it holds:

* ``reference``: ``hil tcu`` in its own process, ``hil run --tcu external --realtime``;
* ``minimal``: ``examples/minimal_tcu.py`` (python-can and cantools only) instead;
* ``uds``: the bench reads and clears the DTCs of ``hil tcu``
  (``benchmarks/cross_read_clear.yaml``), then ``benchmarks/udsoncan_client.py`` (udsoncan's
  ``Client`` on can-isotp's ``CanStack``) reads, writes and clears;
* ``kill``: ``hil tcu`` SIGKILLed 4 s into a 12 s run and restarted 1.5 s later.

Each run checks what must hold whatever the timing (the frames: none refused, the log holds
every frame) and reports what timing decides (1→2→3 driven, the checks' verdict, the step
lateness).  Over udp_multicast in a private network namespace (tests/netns.py; needs root),
or SocketCAN vcan (``--transport vcan``: root and the vcan module).

    python benchmarks/bench_cross_process.py [--runs reference,minimal,uds,kill] [--repeats 3]
                                             [--transport udp_multicast|vcan] [--compete]

``--compete`` starts one CPU-bound process beside them for the whole benchmark.  Exit 0 when
every run held its timing-free claims.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import can

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCENARIO = ROOT / "scenarios" / "launch_and_shift.yaml"
UDS_SCENARIO = ROOT / "benchmarks" / "cross_read_clear.yaml"
KILL_SCENARIO = """\
scenario: tcu_kill_restart
duration_s: 12
tcu: {type: external, startup_timeout_s: 5}
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
checks:
  - {name: TCU_CLUTCH_CMD stays valid, always: valid.TCU_CLUTCH_CMD == 1, from_s: 0.5}
  - {name: TCU_RAIL_CMD stays valid, always: valid.TCU_RAIL_CMD == 1, from_s: 0.5}
"""

Wrap = Callable[[list[str]], list[str]]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(ROOT), env.get("PYTHONPATH"))))
    return env


def _bus_args(specs: dict[str, str]) -> list[str]:
    return [a for name, spec in specs.items() for a in ("--bus", f"{name}={spec}")]


def _start_tcu(wrap: Wrap, argv: list[str], specs: dict[str, str]) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        wrap([*argv, *_bus_args(specs)]),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=_env(),
    )
    assert proc.stderr is not None
    first = proc.stderr.readline()  # the TCU says it is running once its buses are open
    if "running" not in first:
        raise RuntimeError(f"the TCU did not start: {first}")
    return proc


def _hil_run(wrap: Wrap, scenario: Path, specs: dict[str, str], out: Path) -> list[str]:
    run = [sys.executable, "-m", "hil", "run", str(scenario), "--tcu", "external", "--realtime"]
    return wrap([*run, "--no-plots", "--out", str(out), *_bus_args(specs)])


def frame_problems(summary: dict[str, Any], out: Path) -> list[str]:
    """What must hold whatever the timing: nothing refused, the log holds every frame."""
    problems = []
    frames = summary["frames"]
    logged = sum(1 for _ in can.BLFReader(out / "can.blf"))
    if logged != sum(c["logged"] for c in frames.values()):
        problems.append(f"can.blf holds {logged} frames, summary counts another number")
    for channel, counts in frames.items():
        if counts["rejected"]:
            problems.append(f"{channel}: {counts['rejected']} frames refused")
        if counts["logged"] != counts["sent"] + counts["received"]:
            problems.append(f"{channel}: logged != sent + received")
    return problems


def _shifts(summary: dict[str, Any]) -> list[tuple[int, int]]:
    return [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]]


def _result(summary: dict[str, Any], out: Path, **extra: Any) -> dict[str, Any]:
    timing = summary["timing"]
    return {
        "problems": frame_problems(summary, out),
        "passed": summary["passed"],
        "shifts": _shifts(summary)[:3],
        "p99_us": timing.get("lateness_p99_us"),
        "overruns": timing.get("overruns"),
        **extra,
    }


# ------------------------------------------------------------------ the runs
def run_drive(wrap: Wrap, specs: dict[str, str], out: Path, tcu_argv: list[str]) -> dict[str, Any]:
    tcu = _start_tcu(wrap, tcu_argv, specs)
    try:
        bench = subprocess.run(
            _hil_run(wrap, SCENARIO, specs, out), capture_output=True, text=True, timeout=300
        )
    finally:
        _, tcu_err = tcu.communicate(timeout=120)
    if bench.returncode not in (0, 1):
        return {"problems": [bench.stderr.strip().splitlines()[-1:]]}
    summary = json.loads((out / "summary.json").read_text())
    result = _result(summary, out)
    drove = _shifts(summary)[:2] == [(1, 2), (2, 3)] and summary["metrics"]["vmax_kmh"] > 30
    result["timing_claim"] = drove  # 1-2-3 driven: what a stall can break
    # the TCU heard every frame the bench sent (the rest are its own, looped back)
    heard = re.findall(r"(\w+) sent \d+ received (\d+) \(unknown ids (\d+)\)", tcu_err)
    for bus, received, unknown in heard:
        if int(received) - int(unknown) != summary["frames"][bus]["sent"]:
            result["problems"].append(f"{bus}: the TCU heard another number than the bench sent")
    return result


def run_reference(wrap: Wrap, specs: dict[str, str], out: Path) -> dict[str, Any]:
    argv = [sys.executable, "-m", "hil", "tcu", "--duration", "16"]
    return run_drive(wrap, specs, out, argv)


def run_minimal(wrap: Wrap, specs: dict[str, str], out: Path) -> dict[str, Any]:
    minimal = ROOT / "examples" / "minimal_tcu.py"
    argv = [sys.executable, str(minimal), "--duration", "16", "--dbc-dir", str(ROOT / "dbc")]
    return run_drive(wrap, specs, out, argv)


def run_uds(wrap: Wrap, specs: dict[str, str], out: Path) -> dict[str, Any]:
    tcu = _start_tcu(wrap, [sys.executable, "-m", "hil", "tcu", "--duration", "60"], specs)
    try:
        bench = subprocess.run(
            _hil_run(wrap, UDS_SCENARIO, specs, out), capture_output=True, text=True, timeout=300
        )
        if bench.returncode not in (0, 1):
            return {"problems": [bench.stderr.strip().splitlines()[-1:]]}
        summary = json.loads((out / "summary.json").read_text())
        result = _result(summary, out)
        result["timing_claim"] = summary["passed"]  # DTCs set and cleared as the scenario says
        client = ROOT / "benchmarks" / "udsoncan_client.py"
        if specs["vehicle"].startswith("udp_multicast:"):
            channel, port = specs["vehicle"].split(":", 1)[1].split(",port=")
            done = subprocess.run(
                wrap([sys.executable, str(client), channel, port]),
                capture_output=True,
                text=True,
                timeout=120,
                env=_env(),
            )
            if done.returncode != 0:
                result["problems"].append("udsoncan client: " + done.stderr.strip()[-200:])
            else:
                got = json.loads(done.stdout.strip().splitlines()[-1])
                result["uds_client"] = {k: got[k] for k in ("count", "after_clear", "supported")}
        return result
    finally:
        tcu.terminate()
        tcu.communicate(timeout=60)


def run_kill(wrap: Wrap, specs: dict[str, str], out: Path) -> dict[str, Any]:
    scenario = out.with_suffix(".yaml")
    scenario.write_text(KILL_SCENARIO)
    argv = [sys.executable, "-m", "hil", "tcu"]
    tcu = _start_tcu(wrap, argv, specs)
    bench = subprocess.Popen(
        _hil_run(wrap, scenario, specs, out),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    time.sleep(4.0)  # a wall-clock moment of the real-time run
    tcu.send_signal(signal.SIGKILL)
    tcu.wait(timeout=30)
    time.sleep(1.5)
    restarted = _start_tcu(wrap, argv, specs)
    _, stderr = bench.communicate(timeout=300)
    restarted.send_signal(signal.SIGTERM)
    restarted.communicate(timeout=60)
    if bench.returncode != 1:  # the verdict must fail (exit 1), never crash
        return {"problems": [f"exit {bench.returncode}: {stderr.strip()[-200:]}"]}
    summary = json.loads((out / "summary.json").read_text())
    result = _result(summary, out)
    failed = {c["name"] for c in summary["checks"] if not c["passed"]}
    result["timing_claim"] = failed == {"TCU_CLUTCH_CMD stays valid", "TCU_RAIL_CMD stays valid"}
    return result


RUNS = {"reference": run_reference, "minimal": run_minimal, "uds": run_uds, "kill": run_kill}


# ------------------------------------------------------------------ transports
@contextmanager
def transport(kind: str) -> Iterator[tuple[Wrap, Callable[[int], dict[str, str]]]]:
    if kind == "udp_multicast":
        from tests.netns import network_namespace

        with network_namespace() as ns:
            if isinstance(ns, str):
                raise SystemExit(f"bench_cross_process: {ns}")
            yield ns.command, ns.bus_specs
        return
    tag = uuid.uuid4().hex[:6]
    names = (f"vcanv{tag}", f"vcanp{tag}")
    made: list[str] = []
    try:
        for name in names:
            subprocess.run(["ip", "link", "add", "dev", name, "type", "vcan"], check=True)
            made.append(name)
            subprocess.run(["ip", "link", "set", "up", name], check=True)
        specs = {"vehicle": f"socketcan:{names[0]}", "plant": f"socketcan:{names[1]}"}
        yield (lambda argv: argv), (lambda index: specs)
    finally:
        for name in made:
            subprocess.run(["ip", "link", "del", name], check=False)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", default=",".join(RUNS))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--transport", choices=("udp_multicast", "vcan"), default="udp_multicast")
    parser.add_argument("--compete", action="store_true", help="one CPU-bound process beside")
    args = parser.parse_args()
    names = [n for n in args.runs.split(",") if n]
    hog = None
    if args.compete:
        hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    held = True
    try:
        with transport(args.transport) as (wrap, bus_specs), tempfile.TemporaryDirectory() as tmp:
            for repeat in range(args.repeats):
                for index, name in enumerate(names):
                    load = os.getloadavg()[0]
                    out = Path(tmp) / f"{name}-{repeat}"
                    t0 = time.perf_counter()
                    result = RUNS[name](wrap, bus_specs(index), out)
                    result["wall_s"] = round(time.perf_counter() - t0, 1)
                    result["load"] = round(load, 2)
                    held = held and not result["problems"]
                    print(f"{name:9s} repeat {repeat}: {json.dumps(result)}", flush=True)
    finally:
        if hog is not None:
            hog.kill()
            hog.wait()
    print("timing-free claims " + ("held in every run" if held else "FAILED"))
    return 0 if held else 1


if __name__ == "__main__":
    sys.exit(main())
