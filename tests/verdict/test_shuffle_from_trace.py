"""A compliant driveline's shuffle, seen in trace.csv at the analytic frequency (issue 28, item 1).

launch_and_shift runs against the reference TCU on the paper's car with the half-shafts made
compliant (``vehicle.halfshaft_stiffness_nm_per_rad``, a copy of the vehicle file beside the
scenario) and a trace row per plant step.  After each shift, once the gearbox stops changing
(the next gear preselected, the on-coming clutch locked), the car's acceleration swings at the
damped frequency of the two-mass system the vehicle file defines: the wheel node with everything
geared to it against the body.  The shift metrics recomputed from the trace by the documented
definitions (scenarios/README.md) still match the summary.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from hil.resources import scenarios_dir
from hil.scenario.loader import load_scenario
from hil.scenario.runner import run_scenario
from plant import VehicleParams, load_vehicle
from plant.loader import vehicle_path
from tests.verdict.test_shift_metrics_from_trace import _columns, _recompute

K = 15000.0
C = 150.0


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("shuffle")
    car = vehicle_path("paper_dsg").read_text(encoding="utf-8")
    for key, value in (("stiffness_nm_per_rad", K), ("damping_nm_s_per_rad", C)):
        off = f"  halfshaft_{key}: null "
        assert off in car
        car = car.replace(off, f"  halfshaft_{key}: {value} ")
    (folder / "car.yaml").write_text(car, encoding="utf-8")
    text = (scenarios_dir() / "launch_and_shift.yaml").read_text(encoding="utf-8")
    text = text.replace("seed: 0\n", "seed: 0\ntrace_ms: 1\nvehicle: car.yaml\n")
    path = folder / "launch_and_shift.yaml"
    path.write_text(text, encoding="utf-8")
    result = run_scenario(load_scenario(path), folder / "run")
    assert result.folder is not None
    return result.folder


def _analytic_hz(p: VehicleParams, locked_gear: int, other_gear: int, accelerating: bool) -> float:
    """Damped shuffle frequency: J1 = wheel node + (engine + its shaft) through the driving
    mesh (η) + the other, idling shaft through its mesh (1/η while the wheels speed it up,
    η while they slow it down: the plant's mesh efficiency by power flow); J2 = δ·m·r²."""
    gb = p.gearbox

    def shaft_j(gear: int) -> float:
        return gb.shaft1_inertia_kgm2 if gear in (1, 3, 5, -1) else gb.shaft2_inertia_kgm2

    n = p.overall_ratio(locked_gear)
    j1 = p.body.driven_wheel_inertia_kgm2
    j1 += p.gear_efficiency(locked_gear) * n * n * (p.engine.inertia_kgm2 + shaft_j(locked_gear))
    if other_gear:
        n_o = p.overall_ratio(other_gear)
        eta = p.gear_efficiency(other_gear)
        j1 += (1.0 / eta if accelerating else eta) * n_o * n_o * shaft_j(other_gear)
    j2 = p.body.rotating_mass_factor * p.body.mass_kg * p.body.wheel_radius_m**2
    omega = math.sqrt(K * (1.0 / j1 + 1.0 / j2))
    zeta = C / (2.0 * math.sqrt(K * j1 * j2 / (j1 + j2)))
    return omega * math.sqrt(1.0 - zeta * zeta) / (2.0 * math.pi)


def _shuffle_after(c: dict[str, list[float]], shift: dict[str, Any]) -> tuple[float, int, int, int]:
    """The frequency of the swing in the trace's acceleration once the gearbox stops changing
    after ``shift`` (two full periods from the first extremum), and the state it swings in."""
    t = c["time_s"]
    state = ("shaft1_gear", "shaft2_gear", "clutch1_locked", "clutch2_locked")
    rows = [i for i in range(1, len(t)) if shift["start_s"] <= t[i] <= shift["start_s"] + 1.5]
    last = rows[0]
    for i in rows:
        if any(c[k][i] != c[k][i - 1] for k in state):
            last = i
    a = c["vehicle_accel_mps2"]
    extrema = [
        t[i] for i in range(last + 2, last + 800) if (a[i] - a[i - 1]) * (a[i + 1] - a[i]) < 0.0
    ]
    assert len(extrema) >= 5, f"no shuffle after the {shift['from']}-{shift['to']} shift"
    hz = 2.0 / (extrema[4] - extrema[0])
    s1, s2 = int(c["shaft1_gear"][last]), int(c["shaft2_gear"][last])
    to = shift["to"]
    return hz, to, s2 if to % 2 else s1, 1 if a[last] > 0.0 else 0


def test_every_shift_shows_the_shuffle_at_the_analytic_frequency(run: Path) -> None:
    p = load_vehicle("paper_dsg")
    c = _columns(run / "trace.csv")
    shifts = json.loads((run / "summary.json").read_text())["metrics"]["shifts"]
    assert [(s["from"], s["to"]) for s in shifts] == [(1, 2), (2, 3)]
    for shift in shifts:
        hz, gear, other, accelerating = _shuffle_after(c, shift)
        want = _analytic_hz(p, gear, other, bool(accelerating))
        assert 3.0 < want < 10.0
        assert hz == pytest.approx(want, rel=0.05), (shift["from"], shift["to"], hz, want)


def test_shift_metrics_recomputed_from_the_trace_match_the_summary(run: Path) -> None:
    summary = json.loads((run / "summary.json").read_text())
    reported = summary["metrics"]["shifts"]
    recomputed = _recompute(_columns(run / "trace.csv"))
    assert len(reported) == len(recomputed) == 2
    for mine, theirs in zip(recomputed, reported, strict=True):
        for key, value in mine.items():
            if isinstance(value, bool) or key in ("from", "to"):
                assert theirs[key] == value, key
            else:
                assert theirs[key] == pytest.approx(value, rel=1e-5, abs=1e-4), key


def test_the_shuffle_shows_in_the_metrics(run: Path) -> None:
    """The swing after the lock keeps the jerk up longer than on the rigid car: the shifts
    settle later (launch_and_shift on the rigid car settles within 0.6 s)."""
    shifts = json.loads((run / "summary.json").read_text())["metrics"]["shifts"]
    assert max(s["settle_s"] for s in shifts) > 0.6
