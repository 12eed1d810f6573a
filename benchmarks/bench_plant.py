"""Plant speed beside its peer: this tree's plant and git's plant before the component split.

Run ``python benchmarks/bench_plant.py`` (``--repeats N``, ``--seconds S``, ``--baseline REV``,
``--compiled``).
The peer is the plant package at ``REV`` (default: the last commit with the one-function step),
extracted with ``git archive`` into a temporary folder; both run as worker subprocesses of this
script, alternately, one per repeat, so they see the same machine.  Each worker also steps every
case once untimed and prints a digest of each truth field and sensor reading over every step
and one of the final energy ledger: equal digests mean the two plants agree bit for bit on that
field; a line says ``bit-identical`` or names the fields that differ (only fields both plants
define the same way are compared; the script names the ones it leaves out: since 89e2d53 the
interface gained ``synchro_torque_nm`` and ``ignition`` and ``wheel_torque_nm`` includes the
synchronisers).  ``--baseline`` may be any revision: the plant before a change is the reference
that checks a refactoring bit for bit on every field.  Three cases:

* idle: standstill, engine idling, neutral (the cheapest path);
* cruise: 100 km/h in 4th, clutch locked, constant pedal;
* launch: full-throttle standing start with timed clutch-to-clutch upshifts 1-2-3-4-5-6
  (clutch slip, wheelspin, synchronisers, tie-up), the busiest path.

With ``--compiled`` the optional compiled plant (``tools/compile_plant.py``, built into a
temporary folder first) runs as a third tree: its time and its ratio to this tree's pure-Python
plant, and whether its digests equal this tree's on every field.

Sensors are read every 5 ms, as the bench does at its fastest message cycle.  Times are CPU
time of the stepping thread (``time.thread_time``), so the ratio holds on a shared machine.
The budget: the plant alone at least 100x faster than real time (<= 10 us per 1 ms step).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from array import array
from dataclasses import asdict
from io import BytesIO
from pathlib import Path
from typing import Any

from plant import Plant, PlantInputs, load_vehicle

DT_S = 0.001
SENSOR_EVERY = 5
CASES = ("idle", "cruise", "launch")
#: The last commit whose plant stepped in one function (the peer of the component split).
BASELINE = "89e2d53"
REPO = Path(__file__).resolve().parents[1]

#: Launch schedule: (time s, gear, clutch) — odd gears on clutch 1.
_SHIFTS = (
    (0.3, "1", 1),
    (1.5, "2", 2),
    (3.2, "3", 1),
    (5.7, "4", 2),
    (9.3, "5", 1),
    (14.8, "6", 2),
)
_RAIL = {
    "1": (0, -8.0),
    "2": (2, -8.0),
    "3": (0, 8.0),
    "4": (2, 8.0),
    "5": (1, -8.0),
    "6": (3, -8.0),
}


def _launch_events() -> list[tuple[int, str, float]]:
    """Input changes at step indices: preselect, launch ramp, overlapping handovers."""
    events: list[tuple[int, str, float]] = []
    for n, (t, gear, clutch) in enumerate(_SHIFTS):
        step = round(t / DT_S)
        rail, mm = _RAIL[gear]
        events.append((max(step - 300, 0), f"rail{rail + 1}_target_mm", mm))
        on = f"clutch{clutch}_pressure_cmd_bar"
        off = f"clutch{3 - clutch}_pressure_cmd_bar"
        for k in range(1, 11):
            events.append((step + 10 * k, on, 0.8 + (5.5 if n == 0 else 11.2) * k / 10))
            if n:
                events.append((step + 10 * k, off, 12.0 * (1 - k / 10)))
        if n:
            prev_rail, _ = _RAIL[_SHIFTS[n - 1][1]]
            events.append((step + 400, f"rail{prev_rail + 1}_target_mm", 0.0))
        if n == 0:
            events.append((step + 700, on, 12.0))
    events.append((0, "pedal_pct", 100.0))
    events.sort(key=lambda e: e[0])
    return events


def _run(
    case: str,
    seconds: float,
    report: bool = False,
    digests: dict[str, str] | None = None,
    fields: tuple[tuple[str, ...], tuple[str, ...]] = ((), ()),
) -> float:
    """CPU seconds (of this thread) for ``seconds`` of simulated time; with ``digests`` (a
    dict to fill), a digest of each truth and sensor field in ``fields`` over every step and
    of the final energy ledger."""
    plant = Plant(load_vehicle("paper_dsg"), dt_s=DT_S)
    inputs = PlantInputs()
    events: list[tuple[int, str, float]] = []
    if case == "cruise":
        plant.set_initial_speed(100.0, 4)
        inputs.rail3_target_mm = 8.0
        inputs.clutch2_pressure_cmd_bar = 12.0
        inputs.pedal_pct = 30.0
    elif case == "launch":
        events = _launch_events()
    steps = round(seconds / DT_S)
    step = plant.step
    sensors = plant.sensors
    columns = [array("d") for _ in (*fields[0], *fields[1])]
    nxt = 0
    next_at = events[0][0] if events else steps + 1
    start = time.thread_time()
    for k in range(steps):
        while k >= next_at:
            _, name, value = events[nxt]
            setattr(inputs, name, value)
            nxt += 1
            next_at = events[nxt][0] if nxt < len(events) else steps + 1
        step(inputs)
        if k % SENSOR_EVERY == 0:
            sensors()
        if digests is not None:
            truth, readings = plant.truth, plant.sensors()
            values = [getattr(truth, f) for f in fields[0]]
            values += [getattr(readings, f) for f in fields[1]]
            for column, value in zip(columns, values, strict=True):
                column.append(value)
    elapsed = time.thread_time() - start
    if report and case == "launch":
        t = plant.truth
        print(
            f"  (launch check: {t.vehicle_speed_mps * 3.6:.1f} km/h in gear {t.gear} "
            f"after {plant.time_s:.0f} s)"
        )
    if digests is not None:
        for name, column in zip((*fields[0], *fields[1]), columns, strict=True):
            digests[name] = hashlib.sha256(column.tobytes()).hexdigest()[:16]
        # the half-shaft accounts (a compliant driveline, since issue 28) count where they hold
        # energy, so a rigid run compares with a peer that has no such accounts
        ledger = asdict(plant.energy_ledger())
        books = tuple(v for k, v in ledger.items() if v != 0.0 or not k.startswith("halfshaft_"))
        digests["energy ledger"] = hashlib.sha256(repr(books).encode()).hexdigest()[:16]
    return elapsed


def _worker(seconds: float, digest: str | None) -> None:
    """One repeat of every case, or (``digest``: JSON of the truth and sensor field names to
    hash) their per-field digests, or (``digest`` "?") the names of the fields this plant has."""
    from plant.interface import Sensors, Truth, field_names

    if digest == "?":
        print(json.dumps([field_names(Truth), field_names(Sensors)]))
        return
    out: dict[str, Any] = {}
    for case in CASES:
        if digest is not None:
            names = json.loads(digest)
            digests: dict[str, str] = {}
            _run(case, seconds, digests=digests, fields=(tuple(names[0]), tuple(names[1])))
            out[case] = digests
        else:
            out[case] = _run(case, seconds)
    print(json.dumps(out))


def _baseline_tree(rev: str, into: Path) -> Path | None:
    """Extract ``plant/`` at ``rev`` into ``into``; None (with a line saying why) if git cannot."""
    try:
        blob = subprocess.run(
            ["git", "-C", str(REPO), "archive", "--format=tar", rev, "plant"],
            check=True,
            capture_output=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        print(f"baseline {rev}: not available ({exc}); measuring this tree only")
        return None
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into


COMPILED = "compiled (mypyc)"


def compiled_plant(into: Path) -> Path | None:
    """This tree's plant compiled into ``into`` by ``tools/compile_plant.py``; None, with a line
    saying why, if it cannot be built (the benchmarks that measure the compiled plant share it)."""
    done = subprocess.run(
        [sys.executable, str(REPO / "tools" / "compile_plant.py"), "--out", str(into)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        print(f"compiled plant: not measured ({done.stderr.strip() or done.stdout.strip()})")
        return None
    return into


def _spawn(pythonpath: Path, seconds: float, digest: str | None) -> Any:
    env = dict(os.environ, PYTHONPATH=str(pythonpath))
    cmd = [sys.executable, __file__, "--worker", "--seconds", str(seconds)]
    if digest is not None:
        cmd += ["--digest", digest]
    done = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


#: Truth fields whose definition changed since the baseline (not comparable bit for bit).
REDEFINED = {"wheel_torque_nm": "includes the synchronisers' reaction since 9bcb104"}


def _common_fields(trees: dict[str, Path]) -> list[list[str]]:
    """Truth and sensor fields every tree defines, minus the redefined ones (said aloud)."""
    names = [_spawn(path, 0.0, "?") for path in trees.values()]
    common = []
    for kind in (0, 1):
        shared = set.intersection(*(set(n[kind]) for n in names))
        common.append(sorted(shared - set(REDEFINED)))
        others = sorted(set.union(*(set(n[kind]) for n in names)) - shared)
        if others and len(trees) > 1:
            print(
                f"  not compared ({'truth' if kind == 0 else 'sensors'}, in one tree only): "
                f"{', '.join(others)}"
            )
    if len(trees) > 1:
        for name, why in REDEFINED.items():
            print(f"  not compared: {name} ({why})")
    return common


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--baseline", default=BASELINE, help="git revision of the peer plant")
    parser.add_argument("--compiled", action="store_true", help="also the compiled plant")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--digest", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        _worker(args.seconds, args.digest)
        return
    print(
        f"plant benchmark: dt = {DT_S * 1e3:g} ms, {args.seconds:g} s simulated, "
        f"median of {args.repeats}, peer = plant at {args.baseline}"
    )
    _run("launch", 20.0, report=True)
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this tree": REPO}
        base = _baseline_tree(args.baseline, Path(tmp) / "baseline")
        if base is not None:
            trees[f"peer {args.baseline}"] = base
        if args.compiled:
            compiled = compiled_plant(Path(tmp) / "compiled")
            if compiled is not None:
                trees[COMPILED] = compiled
        walls: dict[str, dict[str, list[float]]] = {name: {c: [] for c in CASES} for name in trees}
        fields = json.dumps(_common_fields(trees))
        digests = {name: _spawn(path, args.seconds, fields) for name, path in trees.items()}
        for _ in range(args.repeats):
            for name, path in trees.items():
                for case, wall in _spawn(path, args.seconds, None).items():
                    walls[name][case].append(float(wall))
    steps = args.seconds / DT_S
    for case in CASES:
        per_step = {name: statistics.median(w[case]) / steps * 1e6 for name, w in walls.items()}
        ours = digests["this tree"][case]
        line = f"this tree: {per_step['this tree']:6.2f} CPU us/step"
        for name in trees:
            if name == "this tree":
                continue
            theirs = digests[name][case]
            differ = [field for field in ours if ours[field] != theirs[field]]
            same = f"bit-identical ({len(ours)} digests)" if not differ else "DIFFERENT in "
            if name == COMPILED:  # its ratio to this tree's pure-Python plant
                ratio = per_step[name] / per_step["this tree"]
            else:  # this tree's ratio to the peer
                ratio = per_step["this tree"] / per_step[name]
            line += (
                f"  {name}: {per_step[name]:6.2f} CPU us/step, ratio {ratio:4.2f}x, "
                f"{same}{', '.join(differ)}"
            )
        print(f"{case:>7}: {line}")


if __name__ == "__main__":
    main()
