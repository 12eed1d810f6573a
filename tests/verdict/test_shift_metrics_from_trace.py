"""Shift metrics cover the whole shift and can be recomputed from trace.csv (issue 13, Why 2-3).

The shift metrics used to stop at the on-coming clutch's lock, so the lock-up clunk was never
measured (launch_and_shift: -84 m/s³ right after the 1-2 lock, reported 12.9 m/s³ and a 0 %
hole), and ``wheel_torque_nm`` left out the synchronisers (a 0.4 m/s² push during the gear-3
preselection with flat wheel torque, seen by no metric).  Here launch_and_shift runs with a
trace row per plant step and an independent implementation of scenarios/README.md "Shift
metrics" recomputes every per-shift figure from trace.csv alone.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest

from hil.resources import scenarios_dir
from hil.scenario.loader import load_scenario
from hil.scenario.metrics import RunMetrics
from hil.scenario.runner import run_scenario
from plant.interface import Truth

STEP_S = 0.001


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = (scenarios_dir() / "launch_and_shift.yaml").read_text(encoding="utf-8")
    text = text.replace("seed: 0\n", "seed: 0\ntrace_ms: 1\n")
    folder = tmp_path_factory.mktemp("ls")
    path = folder / "launch_and_shift.yaml"
    path.write_text(text, encoding="utf-8")
    result = run_scenario(load_scenario(path), folder / "run")
    assert result.folder is not None
    return result.folder


def _columns(trace: Path) -> dict[str, list[float]]:
    with trace.open(encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    return {name: [float(r[i]) for r in data] for i, name in enumerate(header)}


def _recompute(c: dict[str, list[float]]) -> list[dict[str, Any]]:
    """scenarios/README.md "Shift metrics", written out again from the text (not the code)."""
    n = len(c["time_s"])
    a_tau = 1.0 / (2.0 * math.pi * 10.0)
    aa = STEP_S / (a_tau + STEP_S)
    at = STEP_S / (0.020 + STEP_S)
    shifts: list[dict[str, Any]] = []
    a_f = t_f = 0.0
    target: int | None = None
    cur: dict[str, Any] | None = None
    quiet_since: float | None = None
    for i in range(1, n):  # row 0 is the initial state, not a sample
        t = c["time_s"][i]
        a = c["vehicle_accel_mps2"][i]
        w = c["wheel_torque_nm"][i]
        if i == 1:
            a_f, t_f = a, w
        prev = a_f
        a_f += aa * (a - a_f)
        j = (a_f - prev) / STEP_S
        t_f += at * (w - t_f)
        energy = (c["clutch1_energy_j"][i], c["clutch2_energy_j"][i])
        g = c["tcu_gear_target"][i]
        if not math.isnan(g) and int(g) != target:
            if cur is not None and cur["lock"] is not None:
                cur.update(settled_t=t, post=t_f, e1=energy, settled=False)
            cur = None
            if target is not None and 1 <= target <= 6 and 1 <= int(g) <= 6:
                cur = {"from": target, "to": int(g), "start": t, "pre": t_f, "e0": energy,
                       "lock": None, "min": w, "max": w, "jerk": abs(j)}  # fmt: skip
                shifts.append(cur)
                target = int(g)
                continue
            target = int(g)
        if cur is None:
            continue
        cur["min"], cur["max"] = min(cur["min"], w), max(cur["max"], w)
        cur["jerk"] = max(cur["jerk"], abs(j))
        if cur["lock"] is None:
            odd = cur["to"] % 2 == 1
            locked = c["clutch1_locked" if odd else "clutch2_locked"][i]
            engaged = c["shaft1_gear" if odd else "shaft2_gear"][i]
            if locked and engaged == cur["to"]:
                cur["lock"] = t
                quiet_since = None
            continue
        quiet_since = (quiet_since if quiet_since is not None else t) if abs(j) <= 3.0 else None
        quiet = quiet_since is not None and t - quiet_since >= 0.050 - 1e-9
        if quiet or t - cur["lock"] >= 1.0 - 1e-9:
            cur.update(settled_t=t, post=t_f, e1=energy, settled=quiet)
            cur = None
    out = []
    for s in shifts:
        lo, hi = min(s["pre"], s["post"]), max(s["pre"], s["post"])
        out.append(
            {
                "from": s["from"],
                "to": s["to"],
                "start_s": s["start"],
                "duration_s": s["lock"] - s["start"],
                "settle_s": s["settled_t"] - s["start"],
                "settled": s["settled"],
                "torque_hole_nm": max(0.0, lo - s["min"]),
                "torque_hole_pct": max(0.0, lo - s["min"]) / lo * 100.0,
                "torque_surge_nm": max(0.0, s["max"] - hi),
                "torque_surge_pct": max(0.0, s["max"] - hi) / hi * 100.0,
                "peak_jerk_mps3": s["jerk"],
                "clutch1_slip_energy_kj": (s["e1"][0] - s["e0"][0]) / 1000.0,
                "clutch2_slip_energy_kj": (s["e1"][1] - s["e0"][1]) / 1000.0,
            }
        )
    return out


def test_every_shift_figure_is_recomputed_from_the_trace(run: Path) -> None:
    summary = json.loads((run / "summary.json").read_text())
    reported = summary["metrics"]["shifts"]
    recomputed = _recompute(_columns(run / "trace.csv"))
    assert [(s["from"], s["to"]) for s in recomputed] == [(1, 2), (2, 3)]
    assert len(reported) == len(recomputed)
    for mine, theirs in zip(recomputed, reported, strict=True):
        for key, value in mine.items():
            if isinstance(value, bool) or key in ("from", "to"):
                assert theirs[key] == value, key
            else:  # the trace prints 10 significant digits
                assert theirs[key] == pytest.approx(value, rel=1e-5, abs=1e-4), key
    worst = max(s["peak_jerk_mps3"] for s in recomputed)
    assert summary["metrics"]["max_shift_jerk_mps3"] == pytest.approx(worst, rel=1e-5)


def test_the_shift_window_ends_after_the_lock_up_transient(run: Path) -> None:
    """The window runs past the lock until the jerk has died down (the clunk is inside)."""
    for s in json.loads((run / "summary.json").read_text())["metrics"]["shifts"]:
        assert s["settled"] is True
        assert s["settle_s"] >= s["duration_s"] + 0.050


def test_a_clunk_after_the_lock_is_a_hole_and_a_jerk() -> None:
    """A wheel-torque dip right after the lock (what the old metrics never looked at)."""
    m = RunMetrics(STEP_S)
    truth = Truth()
    for i in range(1, 4000):
        t = i * STEP_S
        truth.time_s = t
        truth.vehicle_speed_mps = 10.0
        truth.shaft1_gear, truth.shaft2_gear = 1, 2
        truth.clutch1_locked = 1 if t < 2.1 else 0
        truth.clutch2_locked = 1 if t >= 2.3 else 0
        clunk = 2.3 <= t < 2.33
        truth.wheel_torque_nm = 300.0 if clunk else 600.0
        truth.vehicle_accel_mps2 = 0.7 if clunk else 1.5
        m.sample(truth, 30.0, 1.0 if t < 2.0 else 2.0)
    m.finish()
    (shift,) = m.shifts
    assert shift.duration_s == pytest.approx(0.3, abs=STEP_S)
    assert shift.torque_hole_nm == pytest.approx(300.0, abs=5.0)  # post level still recovering
    assert shift.peak_jerk > 40.0  # a -0.8 m/s2 step through the 10 Hz filter
    assert shift.settled and shift.settle_s is not None and shift.settle_s > 0.33


def test_a_clunk_before_the_torque_recovers_is_also_a_surge() -> None:
    m = RunMetrics(STEP_S)
    truth = Truth()
    for i in range(1, 4000):
        t = i * STEP_S
        truth.time_s = t
        truth.shaft1_gear, truth.shaft2_gear = 1, 2
        truth.clutch1_locked = 1 if t < 2.1 else 0
        truth.clutch2_locked = 1 if t >= 2.3 else 0
        truth.wheel_torque_nm = 900.0 if 2.15 <= t < 2.25 else 600.0
        m.sample(truth, 30.0, 1.0 if t < 2.0 else 2.0)
    m.finish()
    # the post level (20 ms filter, at settled) is still a little above 600 Nm
    assert m.shifts[0].torque_surge_nm == pytest.approx(300.0, abs=5.0)
    assert m.value("max_torque_surge_pct") == pytest.approx(50.0, abs=1.0)
    assert m.value("max_torque_hole_nm") == 0.0


def test_the_synchroniser_push_is_wheel_torque_and_a_metric_sees_it(run: Path) -> None:
    """The gear-3 preselection after the 1-2 pushes the car: the wheel torque says so.  The
    cone's torque builds along the plant's force profile (issue 28), so the push is a ramp:
    from the last sample before the cone to its peak, the wheel torque rises by the cones'
    torque and the acceleration by that through the car's inertia."""
    c = _columns(run / "trace.csv")
    m_eff_r = 1316.0 * 1.02 * 0.3  # vehicle mass x rotating-mass factor x wheel radius
    sync = c["synchro_torque_nm"]
    starts = [
        i
        for i in range(2, len(c["time_s"]))
        if abs(sync[i]) > 0.5 >= abs(sync[i - 1])
        and c["speed_kmh"][i] > 5.0  # moving (at rest the brakes hold the push)
    ]
    assert starts, "no preselection started in the run"
    for i in starts:
        peak = i
        while abs(sync[peak + 1]) > abs(sync[peak]):
            peak += 1
        assert abs(sync[peak]) > 100.0
        d_sync = sync[peak] - sync[i - 1]
        d_wheel = c["wheel_torque_nm"][peak] - c["wheel_torque_nm"][i - 1]
        d_accel = c["vehicle_accel_mps2"][peak] - c["vehicle_accel_mps2"][i - 1]
        # less the share the engine, geared to the wheels, takes to speed up with the car
        # (its inertia through 2nd is about 9 % of the car's)
        assert d_wheel == pytest.approx(0.91 * d_sync, rel=0.05)
        assert d_accel == pytest.approx(d_wheel / m_eff_r, rel=0.15)
        # a ramp, not a step: no sample adds more than a tenth of it
        assert max(abs(sync[k + 1] - sync[k]) for k in range(i - 1, peak)) < 0.1 * abs(d_sync)
    summary = json.loads((run / "summary.json").read_text())["metrics"]
    assert summary["max_synchro_torque_nm"] > 100.0
    assert 0.0 < summary["max_preselect_jerk_mps3"] <= 15.0
