"""Shift-quality metrics from a DirectLoop record: shift time, torque hole, jerk, slip energy."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

from tests.tcu.harness import Sample


@dataclass(frozen=True)
class ShiftMetrics:
    from_gear: int
    to_gear: int
    kind: str
    start_s: float
    duration_s: float
    torque_before_nm: float
    torque_after_nm: float
    torque_min_nm: float
    torque_max_nm: float
    torque_hole: float
    """How far the wheel torque fell below the lower of its levels before and after the shift,
    as a fraction of the larger of the two, at least 200 Nm (0 = no hole)."""
    jerk_max_mps3: float
    slip_energy_j: float


def _at(samples: list[Sample], t: float) -> Sample:
    best = samples[0]
    for s in samples:
        if s.t <= t:
            best = s
        else:
            break
    return best


def shift_metrics(
    samples: list[Sample], log: list[tuple[int, int, int, str, float]]
) -> list[ShiftMetrics]:
    out = []
    for start_ns, frm, to, kind, duration in log:
        t0 = start_ns / 1e9
        t1 = t0 + duration
        before = _at(samples, t0 - 0.01)
        after = _at(samples, t1 + 0.1)
        window = [s for s in samples if t0 <= s.t <= t1 + 0.05]
        wheel = [s.wheel_torque for s in window]
        lo = min(before.wheel_torque, after.wheel_torque)
        scale = max(abs(before.wheel_torque), abs(after.wheel_torque), 200.0)
        hole = max(0.0, lo - min(wheel)) / scale
        jerk = 0.0
        span = [s for s in samples if t0 - 0.05 <= s.t <= t1 + 0.1]
        for a, b in pairwise(span):
            j = abs(b.accel - a.accel) / (b.t - a.t)
            jerk = max(jerk, j)
        energy = (after.c1_energy + after.c2_energy) - (before.c1_energy + before.c2_energy)
        out.append(
            ShiftMetrics(
                frm,
                to,
                kind,
                t0,
                duration,
                before.wheel_torque,
                after.wheel_torque,
                min(wheel),
                max(wheel),
                hole,
                jerk,
                energy,
            )
        )
    return out
