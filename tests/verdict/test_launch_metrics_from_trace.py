"""Launch and preselection metrics recomputed from trace.csv (issue 28, item 3).

launch_and_shift runs with a trace row per plant step, and an independent implementation of
scenarios/README.md "Launch metrics" and of its preselection figures recomputes them from the
trace alone: the launch (pedal to settled lock-up: time to lock, settle time, peak jerk, the
lock-up's torque step, slip energy) and the synchronisers' torque and jerk outside the shifts.
The figures the smoke test holds (launch_and_shift.yaml) are then checked against the limits
the shifts are held to.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from tests.verdict.test_shift_metrics_from_trace import STEP_S, _columns, _recompute, run

__all__ = ["run"]  # the module-scoped run of launch_and_shift, traced at every step


def _jerks(c: dict[str, list[float]]) -> list[float]:
    """The documented jerk per row (row 0, the initial state, has none: 0)."""
    aa = STEP_S / (1.0 / (2.0 * math.pi * 10.0) + STEP_S)
    out = [0.0, 0.0]
    a_f = c["vehicle_accel_mps2"][1]
    for a in c["vehicle_accel_mps2"][2:]:
        prev = a_f
        a_f += aa * (a - a_f)
        out.append((a_f - prev) / STEP_S)
    return out


def _launch(c: dict[str, list[float]]) -> dict[str, Any]:
    """scenarios/README.md "Launch metrics", from the text."""
    t = c["time_s"]
    jerk = _jerks(c)
    start = next(
        i for i in range(1, len(t)) if c["pedal_pct"][i] > 5.0 and abs(c["speed_kmh"][i]) < 0.5
    )
    lock = next(
        i
        for i in range(start, len(t))
        if (c["clutch1_locked"][i] and c["shaft1_gear"][i] != 0)
        or (c["clutch2_locked"][i] and c["shaft2_gear"][i] != 0)
    )
    step = max(
        abs(c["wheel_torque_nm"][i] - c["wheel_torque_nm"][i - 1])
        for i in range(lock + 1, len(t))
        if t[i] - t[lock] <= 0.020 + 1e-9
    )
    quiet_since: float | None = None
    settled = lock
    for i in range(lock + 1, len(t)):
        quiet_since = (
            (quiet_since if quiet_since is not None else t[i]) if abs(jerk[i]) <= 3.0 else None
        )
        quiet = quiet_since is not None and t[i] - quiet_since >= 0.050 - 1e-9
        if quiet and t[i] - t[lock] >= 0.050 - 1e-9:
            settled = i
            break
    else:  # pragma: no cover - the run settles its launch
        raise AssertionError("the launch never settled")

    def energy(i: int) -> float:
        return c["clutch1_energy_j"][i] + c["clutch2_energy_j"][i]

    return {
        "launch_time_s": t[start],
        "launch_time_to_lock_s": t[lock] - t[start],
        "launch_settle_s": t[settled] - t[start],
        "launch_peak_jerk_mps3": max(abs(j) for j in jerk[start : settled + 1]),
        "launch_lockup_step_nm": step,
        "launch_slip_energy_kj": (energy(settled) - energy(start)) / 1000.0,
    }


def _preselections(c: dict[str, list[float]], shifts: list[dict[str, Any]]) -> dict[str, float]:
    """max |synchro_torque_nm| over the run; max |jerk| where a cone works outside every shift
    (request to settled)."""
    t = c["time_s"]
    jerk = _jerks(c)
    windows = [(s["start_s"], s["start_s"] + s["settle_s"]) for s in shifts]
    sync = c["synchro_torque_nm"]
    worst = 0.0
    for i in range(1, len(t)):
        if abs(sync[i]) > 0.5 and not any(a - 1e-9 <= t[i] <= b + 1e-9 for a, b in windows):
            worst = max(worst, abs(jerk[i]))
    return {
        "max_synchro_torque_nm": max(abs(x) for x in sync[1:]),
        "max_preselect_jerk_mps3": worst,
    }


def test_launch_metrics_are_recomputed_from_the_trace(run: Path) -> None:
    reported = json.loads((run / "summary.json").read_text())["metrics"]
    mine = _launch(_columns(run / "trace.csv"))
    for key, value in mine.items():
        assert reported[key] == pytest.approx(value, rel=1e-5, abs=1e-4), key


def test_preselection_metrics_are_recomputed_from_the_trace(run: Path) -> None:
    reported = json.loads((run / "summary.json").read_text())["metrics"]
    c = _columns(run / "trace.csv")
    mine = _preselections(c, _recompute(c))
    for key, value in mine.items():
        assert reported[key] == pytest.approx(value, rel=1e-5, abs=1e-4), key


def test_the_launch_locks_up_as_the_shifts_do(run: Path) -> None:
    """The reference TCU's launch lock-up shaped as its shifts' are: within the jerk the
    shifts are held to (15 m/s³), a lock-up step a small part of the wheel torque (the
    rigid-lock clunk of 264 Nm and 39 m/s³ before issue 28), settled within 1 s of the lock."""
    m = json.loads((run / "summary.json").read_text())["metrics"]
    assert m["launch_peak_jerk_mps3"] <= 15.0
    assert m["launch_lockup_step_nm"] < 60.0
    assert m["launch_settle_s"] - m["launch_time_to_lock_s"] < 1.0
    assert m["max_preselect_jerk_mps3"] <= 15.0
