"""The paper's sources of error as plant options: their effect on Table 3 (issue 28, item 4).

The paper (Tamba, CONAT 2010) simulates the Golf 2.0 TDI DSG at 0-100 km/h 7.84 s, 0-400 m
15.07 s, 0-1000 m 28.09 s, 207.5 km/h; the real car does 9.3 s, 16.7 s, 30.5 s, 203 km/h, and the
paper names the reasons: the method of the rolling-resistance coefficient, the adhesion and the
axle load ("of choice longitudinally"), the efficiency of the selected gear.  This runs
``scenarios/paper_table3.yaml`` (reference TCU, both buses, in virtual time; the brake held
until the pedal, so that every car starts from rest) once per option set, each a copy of
``plant/vehicles/paper_dsg.yaml`` with the option's lines changed, and prints the four
figures, their change from the paper's model and the error against the real car (the mean of
the four relative errors' magnitudes).  The options and their values:
docs/plant-options.md; the table this prints is the one in docs/paper-table3.md.

    python benchmarks/bench_paper_options.py [--only NAME ...]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from hil.resources import scenarios_dir  # noqa: E402
from hil.scenario.loader import load_scenario  # noqa: E402
from hil.scenario.runner import RunOptions, run_scenario  # noqa: E402
from plant.loader import vehicle_path  # noqa: E402

REAL_CAR = {"t_0_100_kmh_s": 9.3, "t_0_400_m_s": 16.7, "t_0_1000_m_s": 30.5, "vmax_kmh": 203.0}
"""The 2003 Golf 2.0 TDI DSG, the paper's Table 3."""
FIGURES = tuple(REAL_CAR)

#: (vehicle key as the file writes it, the value to give): what each option set changes.
ISO: dict[str, object] = {
    "rolling_model": "iso28580",
    # assumed: a 205/55 R16 touring tyre of the car's time, EU label class E (9.1-10.5 N/kN)
    "rolling_iso_cr_n_per_kn": 10.0,
    "rolling_iso_drum_radius_m": 1.0,  # ISO 28580: a 2.0 m drum
}
AXLE: dict[str, object] = {
    "drive_axle_load_coef": 0.61,  # Golf V 2.0 TDI: about 61 % of the weight on the front axle
    "cog_height_m": 0.55,  # assumed: a compact hatchback's centre of gravity
    "wheelbase_m": 2.578,  # Golf V (public data)
}
GEARS: dict[str, object] = {
    # assumed: the DSG's efficiency by gear (gear mesh + final drive + bearings, seals and the
    # pump), highest in the middle gears; the paper's 0.92 for all
    "gear_efficiencies": "[0.90, 0.91, 0.92, 0.93, 0.93, 0.92]",
}
COLD: dict[str, object] = {"ambient_temp_c": 0.0}
HOT: dict[str, object] = {"ambient_temp_c": 35.0}
OPTION_SETS: dict[str, dict[str, object]] = {
    "paper (all options off)": {},
    "rolling resistance: ISO 28580, 10 N/kN": ISO,
    "ambient 0 °C (air density)": COLD,
    "ambient 35 °C (air density)": HOT,
    "efficiency by gear": GEARS,
    "axle load 61 % with load transfer": AXLE,
    "axle load + efficiency by gear": {**AXLE, **GEARS},
    "axle load + efficiency by gear + 0 °C": {**AXLE, **GEARS, **COLD},
    "all: ISO 28580 + axle load + gears, 0 °C": {**ISO, **AXLE, **GEARS, **COLD},
}


def vehicle_text(changes: dict[str, object]) -> str:
    """The shipped vehicle file with ``changes`` written over its lines (or added to its
    ``vehicle:`` / ``gearbox:`` section)."""
    lines = vehicle_path("paper_dsg").read_text(encoding="utf-8").splitlines()
    out = []
    done: set[str] = set()
    for line in lines:
        key = line.strip().split(":", 1)[0]
        if line.startswith("  ") and not line.startswith("   ") and key in changes:
            out.append(f"  {key}: {changes[key]}")
            done.add(key)
        else:
            out.append(line)
    missing = [k for k in changes if k not in done]
    at = out.index("vehicle:") + 1
    for key in missing:
        out.insert(at, f"  {key}: {changes[key]}")
    return "\n".join(out) + "\n"


def run(name: str, changes: dict[str, object], folder: Path) -> dict[str, float]:
    """paper_table3 on the car with ``changes``: its Table 3 figures."""
    case = folder / f"case{len(list(folder.iterdir()))}"
    case.mkdir()
    (case / "car.yaml").write_text(vehicle_text(changes), encoding="utf-8")
    text = (scenarios_dir() / "paper_table3.yaml").read_text(encoding="utf-8")
    assert "seed: 0\n" in text
    text = text.replace("seed: 0\n", "seed: 0\nvehicle: car.yaml\n")
    # the brake held until the pedal: a car with less rolling resistance creeps past the
    # standing start's 0.5 km/h in the scenario's 0.2 s between brake and pedal
    release = "{at_s: 0.8, brake_pressure_bar: 0}"
    assert release in text
    text = text.replace(release, "{at_s: 1.0, brake_pressure_bar: 0}")
    (case / "paper_table3.yaml").write_text(text, encoding="utf-8")
    result = run_scenario(
        load_scenario(case / "paper_table3.yaml"), case / "run", RunOptions(plots=False)
    )
    metrics = result.metrics
    values = {k: metrics[k] for k in FIGURES}
    missing = [k for k, v in values.items() if v is None]
    if missing:
        raise SystemExit(f"{name}: not reached in 60 s: {', '.join(missing)}")
    return {k: float(v) for k, v in values.items()}


def real_car_error_pct(values: dict[str, float]) -> float:
    """Mean magnitude of the four figures' errors against the real car (%)."""
    errors = [abs(values[k] - REAL_CAR[k]) / REAL_CAR[k] * 100.0 for k in FIGURES]
    return sum(errors) / len(errors)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="option sets whose name starts with these")
    args = parser.parse_args(argv)
    chosen = {
        name: changes
        for name, changes in OPTION_SETS.items()
        if not args.only or any(name.startswith(prefix) for prefix in args.only)
    }
    base_name = next(iter(OPTION_SETS))
    with tempfile.TemporaryDirectory(prefix="paper_options_") as tmp:
        folder = Path(tmp)
        rows = {name: run(name, changes, folder) for name, changes in chosen.items()}
    base = rows.get(base_name)
    print("| option set | 0-100 km/h [s] | 0-400 m [s] | 0-1000 m [s] | Vmax [km/h] | "
          "mean error vs the real car |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    print("| the real car (Table 3) | 9.3 | 16.7 | 30.5 | 203 | 0 % |")
    paper = dict(zip(FIGURES, (7.84, 15.07, 28.09, 207.5), strict=True))
    print("| the paper's simulation (Table 3) | 7.84 | 15.07 | 28.09 | 207.5 | "
          f"{real_car_error_pct(paper):.1f} % |")  # fmt: skip
    for name, values in rows.items():
        cells = []
        for key in FIGURES:
            v = values[key]
            text = f"{v:.1f}" if key == "vmax_kmh" else f"{v:.2f}"
            if base is not None and name != base_name:
                d = v - base[key]
                text += f" ({d:+.1f})" if key == "vmax_kmh" else f" ({d:+.2f})"
            cells.append(text)
        print(f"| {name} | {' | '.join(cells)} | {real_car_error_pct(values):.1f} % |")
    closest = min(rows, key=lambda n: real_car_error_pct(rows[n]))
    print(f"\nclosest to the real car: {closest} ({real_car_error_pct(rows[closest]):.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
