"""Plant speed: steps per second and real-time factor at 1 ms, medians over repeats.

Run ``python benchmarks/bench_plant.py`` (``--repeats N``, ``--seconds S``).  The budget: the plant
alone at least 100x faster than real time (<= 10 us per 1 ms step), so the whole bench (CAN
encode/decode, reference TCU) can reach 50x.  Three cases:

* idle: standstill, engine idling, neutral (the cheapest path);
* cruise: 100 km/h in 4th, clutch locked, constant pedal;
* launch: full-throttle standing start with timed clutch-to-clutch upshifts 1-2-3-4-5-6
  (clutch slip, wheelspin, synchronisers, tie-up), the busiest path.

Sensors are read every 5 ms, as the bench does at its fastest message cycle.
"""

from __future__ import annotations

import argparse
import statistics
import time

from plant import Plant, PlantInputs, load_vehicle

DT_S = 0.001
SENSOR_EVERY = 5

#: Launch schedule: (time s, clutch 1 bar, clutch 2 bar, rail targets mm) — odd gears on clutch 1.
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


def _set_rail(inputs: PlantInputs, rail: int, mm: float) -> None:
    setattr(inputs, f"rail{rail + 1}_target_mm", mm)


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


def _run(case: str, seconds: float, report: bool = False) -> float:
    """Wall seconds for ``seconds`` of simulated time."""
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
    nxt = 0
    next_at = events[0][0] if events else steps + 1
    start = time.perf_counter()
    for k in range(steps):
        while k >= next_at:
            _, name, value = events[nxt]
            setattr(inputs, name, value)
            nxt += 1
            next_at = events[nxt][0] if nxt < len(events) else steps + 1
        step(inputs)
        if k % SENSOR_EVERY == 0:
            sensors()
    elapsed = time.perf_counter() - start
    if report and case == "launch":
        t = plant.truth
        print(
            f"  (launch check: {t.vehicle_speed_mps * 3.6:.1f} km/h in gear {t.gear} "
            f"after {plant.time_s:.0f} s)"
        )
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    args = parser.parse_args()
    print(
        f"plant benchmark: dt = {DT_S * 1e3:g} ms, {args.seconds:g} s simulated, "
        f"median of {args.repeats}"
    )
    for case in ("idle", "cruise", "launch"):
        walls = [_run(case, args.seconds, report=n == 0) for n in range(args.repeats)]
        wall = statistics.median(walls)
        steps = args.seconds / DT_S
        print(
            f"{case:>7}: {wall / steps * 1e6:6.2f} us/step  {steps / wall:10,.0f} steps/s  "
            f"real-time factor {args.seconds / wall:6.0f}x"
        )


if __name__ == "__main__":
    main()
