"""Run metrics computed online, one sample per bench step, in bounded memory.

Definitions (what a check on a metric measures):

* Standing-start times ``t_0_100_kmh_s``, ``t_0_400_m_s``, ``t_0_1000_m_s`` run from the *launch*:
  the first sample with the pedal above 5 % while the car is at rest (below 0.5 km/h).  Crossing
  instants are interpolated linearly between samples.  None when not reached.
* ``vmax_kmh``: the highest vehicle speed (Truth).
* ``peak_accel_mps2`` / ``peak_decel_mps2``: extremes of the acceleration averaged over a sliding
  100 ms window (Δv/Δt over 100 ms), so single-step clutch transients do not count.
* Shifts (full definitions, to recompute from trace.csv: scenarios/README.md "Shift metrics"):
  a shift is *requested* when the TCU's gear target (``tcu_gear_target`` from TCU_STATUS)
  changes from one forward gear to another; it *locks* when the on-coming clutch (1 for odd
  gears, 2 for even) is locked with the target gear engaged on its shaft (``duration_s``:
  request to lock, the shift time); it is *settled* at the end of the lock-up transient: the
  first instant at least ``SETTLE_HOLD_S`` (50 ms) after the lock whose preceding 50 ms all had
  |jerk| <= ``SETTLE_JERK_MPS3`` (3 m/s³), at most ``SETTLE_MAX_S`` (1 s) after the lock
  (``settled`` false then).  Every per-shift figure below spans request to settled, so the
  lock-up clunk counts.  A shift superseded by a new request or still open at the end is
  incomplete (``duration_s`` None).
* Levels: the wheel torque (``Truth.wheel_torque_nm``, synchronisers included) low-passed with
  τ = 20 ms (first order), at the request (*pre*) and at the settled instant (*post*).
* Torque hole: max(0, min(pre, post) - the lowest unfiltered wheel torque in the shift), in Nm
  and in % of min(pre, post) (% only above 50 Nm).  Torque surge: max(0, the highest wheel
  torque in the shift - max(pre, post)), in Nm and in % of max(pre, post).
* Jerk: d(accel)/dt of the Truth acceleration low-passed at 10 Hz (first order, τ = 15.9 ms),
  differentiated step to step; a shift's ``peak_jerk_mps3`` is the largest |jerk| in it.
* Slip energy: per clutch per shift, the increase of ``Truth.clutchN_energy_j`` from request to
  settled.
* Synchronisers: ``max_synchro_torque_nm`` is the largest |``Truth.synchro_torque_nm``| (the
  cones' push or drag on the wheels); ``max_preselect_jerk_mps3`` the largest |jerk| while a
  cone works outside every shift (a preselection felt by the driver).
* Launch (full definitions: scenarios/README.md "Launch metrics"): the run's first launch
  (``launch_time_s``) *locks* at the first sample with a clutch locked on a gear engaged on its
  shaft, and is *settled* as a shift is (50 ms of |jerk| <= 3 m/s³ after the lock, at most 1 s);
  a shift request before then ends it (locked: ``settled`` false; not locked: incomplete).
  ``launch_time_to_lock_s`` and ``launch_settle_s`` run from the launch; over launch to
  settled ``launch_peak_jerk_mps3`` is the largest |jerk| and ``launch_slip_energy_kj`` the
  increase of both clutches' energy; ``launch_lockup_step_nm`` is the largest |change of the
  wheel torque from one sample to the next| over the 20 ms after the lock (the clunk of a
  clutch that locks with slip rate left).
* ``gear_N_speed_kmh`` / ``gear_N_time_s``: speed and time when Truth's drive gear first became N.
* Clutch peak temperatures: maxima of ``Truth.clutchN_temp_c``.

Per-shift metrics for checks (``max_shift_duration_s``, ``max_shift_settle_s``,
``max_torque_hole_nm``, ``max_torque_hole_pct``, ``max_torque_surge_nm``,
``max_torque_surge_pct``, ``max_shift_jerk_mps3``, ``max_shift_slip_energy_kj``) are the worst
value over the completed shifts that match the check's ``shifts`` filter.
"""

from __future__ import annotations

import math
import re
from collections import deque
from dataclasses import dataclass
from typing import Any

from plant.interface import Truth

__all__ = [
    "METRICS",
    "LaunchRecord",
    "MetricInfo",
    "RunMetrics",
    "ShiftRecord",
    "metric_info",
    "shift_matches",
]


@dataclass(frozen=True)
class MetricInfo:
    name: str
    unit: str
    description: str
    per_shift: bool = False
    """Takes the worst value over shifts matching a check's ``shifts`` filter."""


def _m(name: str, unit: str, description: str, per_shift: bool = False) -> MetricInfo:
    return MetricInfo(name, unit, description, per_shift)


METRICS: dict[str, MetricInfo] = {
    m.name: m
    for m in (
        _m("t_0_100_kmh_s", "s", "time from the launch to 100 km/h"),
        _m("t_0_400_m_s", "s", "time from the launch to 400 m"),
        _m("t_0_1000_m_s", "s", "time from the launch to 1000 m"),
        _m("launch_time_s", "s", "when the launch (pedal > 5 % at rest) happened"),
        _m("launch_time_to_lock_s", "s", "launch to the launch clutch's lock"),
        _m("launch_settle_s", "s", "launch to the settled lock-up"),
        _m("launch_peak_jerk_mps3", "m/s3", "largest |jerk| from the launch to settled"),
        _m("launch_lockup_step_nm", "Nm", "wheel-torque step at the launch clutch's lock"),
        _m("launch_slip_energy_kj", "kJ", "slip energy of both clutches, launch to settled"),
        _m("vmax_kmh", "km/h", "highest vehicle speed"),
        _m("final_speed_kmh", "km/h", "vehicle speed at the end of the run"),
        _m("distance_m", "m", "distance travelled (signed, reverse negative)"),
        _m("peak_accel_mps2", "m/s2", "highest acceleration, 100 ms sliding mean"),
        _m("peak_decel_mps2", "m/s2", "highest deceleration (positive), 100 ms sliding mean"),
        _m("max_gear", "", "highest drive gear seen (Truth)"),
        _m("final_gear", "", "drive gear at the end (Truth; -1 reverse, 0 none)"),
        _m("shift_count", "", "shift requests between forward gears", per_shift=True),
        _m("upshift_count", "", "upshift requests"),
        _m("downshift_count", "", "downshift requests"),
        _m("incomplete_shift_count", "", "shifts superseded or unfinished", per_shift=True),
        _m("max_shift_duration_s", "s", "longest shift (request to on-coming lock)", True),
        _m("max_shift_settle_s", "s", "longest request to settled lock-up", per_shift=True),
        _m("max_torque_hole_nm", "Nm", "deepest torque hole", per_shift=True),
        _m("max_torque_hole_pct", "%", "deepest torque hole relative to the level", True),
        _m("max_torque_surge_nm", "Nm", "highest torque surge above the levels", True),
        _m("max_torque_surge_pct", "%", "highest torque surge relative to the level", True),
        _m("max_shift_jerk_mps3", "m/s3", "largest |jerk| during a shift", per_shift=True),
        _m("max_shift_slip_energy_kj", "kJ", "largest slip energy of one shift", per_shift=True),
        _m("max_synchro_torque_nm", "Nm", "largest synchroniser torque on the wheels"),
        _m("max_preselect_jerk_mps3", "m/s3", "largest |jerk| of a preselection outside shifts"),
        _m("clutch1_peak_temp_c", "degC", "clutch 1 peak temperature"),
        _m("clutch2_peak_temp_c", "degC", "clutch 2 peak temperature"),
        _m("clutch_peak_temp_c", "degC", "peak temperature of either clutch"),
        _m("clutch1_energy_kj", "kJ", "clutch 1 slip energy over the run"),
        _m("clutch2_energy_kj", "kJ", "clutch 2 slip energy over the run"),
    )
}
_GEAR_METRIC = re.compile(r"gear_([1-6])_(speed_kmh|time_s)\Z")
_SHIFT_FILTER = re.compile(r"(?:[1-6]-[1-6]|up|down|any)\Z")

LAUNCH_PEDAL_PCT = 5.0
REST_MPS = 0.5 / 3.6
ACCEL_WINDOW_S = 0.1
JERK_CUTOFF_HZ = 10.0
TORQUE_LEVEL_TAU_S = 0.020
SETTLE_HOLD_S = 0.050
SETTLE_JERK_MPS3 = 3.0
SETTLE_MAX_S = 1.0
HOLE_PCT_MIN_NM = 50.0
LOCKUP_STEP_S = 0.020
"""A launch's lock-up step is looked for over this long after the lock (the plant's lock
shows in the wheel torque of the sample after it)."""
SYNCHRO_ACTIVE_NM = 0.5
"""|synchro_torque_nm| above this: a cone is working."""


def metric_info(name: str) -> MetricInfo | None:
    """The catalog entry of ``name``, including ``gear_N_speed_kmh`` / ``gear_N_time_s``."""
    if name in METRICS:
        return METRICS[name]
    match = _GEAR_METRIC.match(name)
    if match:
        gear, what = match.groups()
        unit = "km/h" if what == "speed_kmh" else "s"
        return MetricInfo(name, unit, f"{what.split('_')[0]} when gear {gear} first drove")
    return None


def valid_shift_filter(text: str) -> bool:
    return bool(_SHIFT_FILTER.match(text))


def shift_matches(shift: ShiftRecord, selector: str | None) -> bool:
    """Whether ``shift`` matches a filter (``"1-2"``, ``"up"``, ``"down"``, ``"any"``/None)."""
    if selector is None or selector == "any":
        return True
    if selector == "up":
        return shift.to_gear > shift.from_gear
    if selector == "down":
        return shift.to_gear < shift.from_gear
    a, _, b = selector.partition("-")
    return shift.from_gear == int(a) and shift.to_gear == int(b)


@dataclass
class ShiftRecord:
    """One shift, filled in while it happens (request, lock, settled)."""

    from_gear: int
    to_gear: int
    start_s: float
    speed_kmh: float
    pre_level_nm: float
    energy0: tuple[float, float]
    end_s: float | None = None
    """Lock: the on-coming clutch locked with the target gear engaged."""
    settled_s: float | None = None
    settled: bool = False
    """False when the settle criterion was not met within SETTLE_MAX_S (settled_s is then
    the lock + SETTLE_MAX_S, or the end of the run)."""
    min_torque_nm: float = math.inf
    max_torque_nm: float = -math.inf
    post_level_nm: float | None = None
    peak_jerk: float = 0.0
    slip_energy_j: tuple[float, float] | None = None

    @property
    def duration_s(self) -> float | None:
        return None if self.end_s is None else self.end_s - self.start_s

    @property
    def settle_s(self) -> float | None:
        return None if self.settled_s is None else self.settled_s - self.start_s

    @property
    def torque_hole_nm(self) -> float | None:
        if self.post_level_nm is None or self.min_torque_nm == math.inf:
            return None
        return max(0.0, min(self.pre_level_nm, self.post_level_nm) - self.min_torque_nm)

    @property
    def torque_hole_pct(self) -> float | None:
        hole = self.torque_hole_nm
        if hole is None or self.post_level_nm is None:
            return None
        level = min(self.pre_level_nm, self.post_level_nm)
        return hole / level * 100.0 if level > HOLE_PCT_MIN_NM else None

    @property
    def torque_surge_nm(self) -> float | None:
        if self.post_level_nm is None or self.max_torque_nm == -math.inf:
            return None
        return max(0.0, self.max_torque_nm - max(self.pre_level_nm, self.post_level_nm))

    @property
    def torque_surge_pct(self) -> float | None:
        surge = self.torque_surge_nm
        if surge is None or self.post_level_nm is None:
            return None
        level = max(self.pre_level_nm, self.post_level_nm)
        return surge / level * 100.0 if level > HOLE_PCT_MIN_NM else None

    @property
    def slip_energy_kj(self) -> float | None:
        return None if self.slip_energy_j is None else sum(self.slip_energy_j) / 1000.0

    def as_record(self) -> dict[str, Any]:
        e = self.slip_energy_j
        done = self.settled_s is not None
        return {
            "from": self.from_gear,
            "to": self.to_gear,
            "start_s": _r(self.start_s),
            "duration_s": _r(self.duration_s),
            "settle_s": _r(self.settle_s),
            "settled": self.settled,
            "speed_kmh": _r(self.speed_kmh),
            "pre_level_nm": _r(self.pre_level_nm),
            "post_level_nm": _r(self.post_level_nm),
            "torque_hole_nm": _r(self.torque_hole_nm),
            "torque_hole_pct": _r(self.torque_hole_pct),
            "torque_surge_nm": _r(self.torque_surge_nm),
            "torque_surge_pct": _r(self.torque_surge_pct),
            "peak_jerk_mps3": _r(self.peak_jerk) if done else None,
            "clutch1_slip_energy_kj": None if e is None else _r(e[0] / 1000.0),
            "clutch2_slip_energy_kj": None if e is None else _r(e[1] / 1000.0),
        }


def _r(x: float | None) -> float | None:
    """Fixed rounding for reports: 6 decimals, so equal runs print equal bytes."""
    if x is None or math.isnan(x) or math.isinf(x):
        return None
    return round(x, 6) + 0.0  # + 0.0 turns -0.0 into 0.0


@dataclass
class LaunchRecord:
    """The run's first launch, filled in while it happens (pedal, lock, settled)."""

    start_s: float
    energy0: tuple[float, float]
    lock_s: float | None = None
    lockup_step_nm: float | None = None
    settled_s: float | None = None
    settled: bool = False
    peak_jerk: float = 0.0
    slip_energy_j: float | None = None


@dataclass(frozen=True)
class _End:
    """The last sample's state (what the run ended with), taken by :meth:`RunMetrics.finish`."""

    t: float
    v: float
    d: float
    gear: int
    energy: tuple[float, float]


class RunMetrics:
    """Streaming metrics: feed :meth:`sample` every step, :meth:`finish` once after the last,
    then read :meth:`results`.

    Memory is constant in run length except for the list of shifts (a few per minute).  A step
    does only what must be done every step (extremes, the sliding mean, the filters); the
    standing start is followed until its last crossing, a gear change or a new gear target is
    handled when it happens, the jerk is worked out only while a shift or a cone needs it, and
    what the run ended with is read once, from the last sample, by :meth:`finish`.
    """

    def __init__(self, step_s: float) -> None:
        self.step_s = step_s
        n = max(1, round(ACCEL_WINDOW_S / step_s))
        self._speeds: deque[float] = deque(maxlen=n)
        """The last ``n`` speeds (the sliding mean's window)."""
        self._accel_window_s = n * step_s
        tau = 1.0 / (2.0 * math.pi * JERK_CUTOFF_HZ)
        self._alpha_accel = step_s / (tau + step_s)
        self._alpha_torque = step_s / (TORQUE_LEVEL_TAU_S + step_s)
        self._last: Truth | None = None
        """The truth of the latest sample (None: no sample yet)."""
        self._end: _End | None = None
        self._accel_f = 0.0
        self._torque_f = 0.0
        self._wheel_prev = 0.0
        """The wheel torque of the previous sample while the launch is open (its lock-up step
        compares each sample with the one before; :meth:`_launch_sample` keeps it)."""
        self._standing_start_open = True
        """Until the 1000 m crossing: the launch and the crossings are looked for."""
        self._prev = (0.0, 0.0, 0.0)
        """(t, v, d) of the previous sample, while the standing start is open (crossings are
        interpolated from it)."""
        self._launch_t: float | None = None
        self._launch_d = 0.0
        self.t_0_100: float | None = None
        self.t_0_400: float | None = None
        self.t_0_1000: float | None = None
        self.vmax = -math.inf
        self.peak_accel = -math.inf
        self.peak_decel = -math.inf
        self._gear = 0
        """The drive gear of the previous sample (a change is handled by :meth:`_on_gear`)."""
        self.max_gear = 0
        self.temp_peak = [-math.inf, -math.inf]
        self._energy_start: tuple[float, float] | None = None
        self.gear_first: dict[int, tuple[float, float]] = {}
        self.shifts: list[ShiftRecord] = []
        self._target_seen = math.nan
        """The TCU's gear target of the last sample that had one (a change is handled by
        :meth:`_on_gear_target`)."""
        self._target: int | None = None
        self._active: ShiftRecord | None = None
        """The shift between request and settled (locked or not)."""
        self._quiet_since: float | None = None
        """Since when |jerk| has stayed within SETTLE_JERK_MPS3 after the lock."""
        self.synchro_peak = 0.0
        self.preselect_jerk = 0.0
        self._synchro_seen = False
        self.launch: LaunchRecord | None = None
        self._launch_open: LaunchRecord | None = None
        """The launch between pedal and settled."""
        self._launch_quiet: float | None = None
        self._jerk_hold = 0.0
        """The jerk of the largest magnitude since :meth:`take_jerk` last read it."""

    # ------------------------------------------------------------------ per step
    def sample(self, truth: Truth, pedal_pct: float, gear_target: float) -> None:
        """One step: ``truth`` after it, the driver's pedal and the TCU's gear target (NaN
        until the TCU's status is valid)."""
        if self._last is None:
            self._begin(truth)
        self._last = truth
        t = truth.time_s
        v = truth.vehicle_speed_mps
        if self._standing_start_open:
            self._standing_start(t, v, truth.distance_m, pedal_pct)
        if v > self.vmax:
            self.vmax = v
        self._sliding_mean(v)
        prev_accel_f = self._accel_f
        self._accel_f = prev_accel_f + self._alpha_accel * (truth.vehicle_accel_mps2 - prev_accel_f)
        wheel = truth.wheel_torque_nm
        self._torque_f += self._alpha_torque * (wheel - self._torque_f)
        if truth.gear != self._gear:
            self._on_gear(truth.gear, t, v)
        temp_peak = self.temp_peak
        if truth.clutch1_temp_c > temp_peak[0]:
            temp_peak[0] = truth.clutch1_temp_c
        if truth.clutch2_temp_c > temp_peak[1]:
            temp_peak[1] = truth.clutch2_temp_c
        if gear_target != self._target_seen and gear_target == gear_target:  # new, not NaN
            self._on_gear_target(gear_target, t, v, truth)
        synchro = truth.synchro_torque_nm
        cone = synchro > SYNCHRO_ACTIVE_NM or synchro < -SYNCHRO_ACTIVE_NM
        if cone:
            self._synchro_seen = True
            if abs(synchro) > self.synchro_peak:
                self.synchro_peak = abs(synchro)
        jerk = (self._accel_f - prev_accel_f) / self.step_s
        if abs(jerk) > abs(self._jerk_hold):
            self._jerk_hold = jerk
        shift = self._active
        launch = self._launch_open
        if shift is not None or cone or launch is not None:
            if launch is not None:
                self._launch_sample(launch, t, truth, wheel, jerk)
            if shift is not None:
                self._shift_sample(shift, t, truth, wheel, jerk)
            elif cone and abs(jerk) > self.preselect_jerk:
                self.preselect_jerk = abs(jerk)

    def take_jerk(self) -> float:
        """The jerk of the largest magnitude since the previous call (0.0: none), signed.

        The trace's ``jerk_mps3`` column: one row per ``trace_ms`` keeps the step the shifts'
        ``peak_jerk_mps3`` came from, so the plotted curve reaches the peak its title names (a
        jerk recomputed from 10 ms trace rows is another filter on other samples, and fell short).
        """
        jerk, self._jerk_hold = self._jerk_hold, 0.0
        return jerk

    def _begin(self, truth: Truth) -> None:
        """The first sample: the filters and the standing start start from its values."""
        self._prev = (truth.time_s, truth.vehicle_speed_mps, truth.distance_m)
        self._accel_f = truth.vehicle_accel_mps2
        self._torque_f = truth.wheel_torque_nm
        self._energy_start = (truth.clutch1_energy_j, truth.clutch2_energy_j)

    def _standing_start(self, t: float, v: float, d: float, pedal_pct: float) -> None:
        """The launch, then the crossings of 100 km/h, 400 m and 1000 m, interpolated between
        the previous sample and this one."""
        launch_t = self._launch_t
        if launch_t is None:
            if pedal_pct > LAUNCH_PEDAL_PCT and abs(v) < REST_MPS:
                self._launch_t, self._launch_d = t, d
                last = self._last
                assert last is not None
                self.launch = self._launch_open = LaunchRecord(
                    start_s=t,
                    energy0=(last.clutch1_energy_j, last.clutch2_energy_j),
                )
        else:
            t0, v0, d0 = self._prev
            if self.t_0_100 is None and v >= 100.0 / 3.6:
                self.t_0_100 = _cross(t0, v0, t, v, 100.0 / 3.6) - launch_t
            run = d - self._launch_d
            if self.t_0_400 is None and run >= 400.0:
                self.t_0_400 = _cross(t0, d0 - self._launch_d, t, run, 400.0) - launch_t
            if self.t_0_1000 is None and run >= 1000.0:
                self.t_0_1000 = _cross(t0, d0 - self._launch_d, t, run, 1000.0) - launch_t
            if None not in (self.t_0_100, self.t_0_400, self.t_0_1000):
                self._standing_start_open = False
        self._prev = (t, v, d)

    def _sliding_mean(self, v: float) -> None:
        """The acceleration averaged over the window (Δv over it) and its extremes."""
        speeds = self._speeds
        if len(speeds) == speeds.maxlen:
            a_mean = (v - speeds[0]) / self._accel_window_s
            if a_mean > self.peak_accel:
                self.peak_accel = a_mean
            if -a_mean > self.peak_decel:
                self.peak_decel = -a_mean
        speeds.append(v)

    def _on_gear(self, gear: int, t: float, v: float) -> None:
        self._gear = gear
        if gear > self.max_gear:
            self.max_gear = gear
        if gear > 0 and gear not in self.gear_first:
            self.gear_first[gear] = (t, v * 3.6)

    def _on_gear_target(self, gear_target: float, t: float, v: float, truth: Truth) -> None:
        self._target_seen = gear_target
        target = int(gear_target)
        if target != self._target:
            self._on_target(target, t, v, truth)

    def _shift_sample(
        self, shift: ShiftRecord, t: float, truth: Truth, wheel: float, jerk: float
    ) -> None:
        """One sample of the shift in progress: extremes, lock, settle."""
        if wheel < shift.min_torque_nm:
            shift.min_torque_nm = wheel
        if wheel > shift.max_torque_nm:
            shift.max_torque_nm = wheel
        if abs(jerk) > shift.peak_jerk:
            shift.peak_jerk = abs(jerk)
        if shift.end_s is None:
            odd = shift.to_gear % 2 == 1
            locked = truth.clutch1_locked if odd else truth.clutch2_locked
            engaged = truth.shaft1_gear if odd else truth.shaft2_gear
            if locked and engaged == shift.to_gear:
                shift.end_s = t
                self._quiet_since = None
            return
        if abs(jerk) <= SETTLE_JERK_MPS3:
            if self._quiet_since is None:
                self._quiet_since = t
        else:
            self._quiet_since = None
        # quiet for the hold (the samples after t - hold, the first of them after the lock)
        quiet = (
            self._quiet_since is not None
            and t - self._quiet_since >= SETTLE_HOLD_S - self.step_s * 0.5
            and t - shift.end_s >= SETTLE_HOLD_S - self.step_s * 0.5
        )
        if quiet or t - shift.end_s >= SETTLE_MAX_S - self.step_s * 0.5:
            self._settle(shift, t, truth, settled=quiet)

    def _launch_sample(
        self, launch: LaunchRecord, t: float, truth: Truth, wheel: float, jerk: float
    ) -> None:
        """One sample of the open launch: jerk, lock (and its torque step), settle."""
        if abs(jerk) > launch.peak_jerk:
            launch.peak_jerk = abs(jerk)
        lock_s = launch.lock_s
        wheel_prev, self._wheel_prev = self._wheel_prev, wheel  # every sample of the launch
        if lock_s is None:
            if (truth.clutch1_locked and truth.shaft1_gear != 0) or (
                truth.clutch2_locked and truth.shaft2_gear != 0
            ):
                launch.lock_s = t
                launch.lockup_step_nm = 0.0
                self._launch_quiet = None
            return
        if t - lock_s <= LOCKUP_STEP_S + self.step_s * 0.5:
            step = abs(wheel - wheel_prev)
            if launch.lockup_step_nm is not None and step > launch.lockup_step_nm:
                launch.lockup_step_nm = step
        if abs(jerk) <= SETTLE_JERK_MPS3:
            if self._launch_quiet is None:
                self._launch_quiet = t
        else:
            self._launch_quiet = None
        half = self.step_s * 0.5
        quiet = (
            self._launch_quiet is not None
            and t - self._launch_quiet >= SETTLE_HOLD_S - half
            and t - lock_s >= SETTLE_HOLD_S - half
        )
        if quiet or t - lock_s >= SETTLE_MAX_S - half:
            self._settle_launch(launch, t, truth, settled=quiet)

    def _settle_launch(
        self, launch: LaunchRecord, t: float, truth: Truth, *, settled: bool
    ) -> None:
        launch.settled_s = t
        launch.settled = settled
        launch.slip_energy_j = (
            truth.clutch1_energy_j - launch.energy0[0] + truth.clutch2_energy_j - launch.energy0[1]
        )
        self._launch_open = None

    def _settle(self, shift: ShiftRecord, t: float, truth: Truth, *, settled: bool) -> None:
        shift.settled_s = t
        shift.settled = settled
        shift.post_level_nm = self._torque_f
        shift.slip_energy_j = (
            truth.clutch1_energy_j - shift.energy0[0],
            truth.clutch2_energy_j - shift.energy0[1],
        )
        self._active = None

    def _on_target(self, target: int, t: float, v: float, truth: Truth) -> None:
        previous = self._target
        self._target = target
        launch = self._launch_open
        if launch is not None and previous is not None and 1 <= previous <= 6 and 1 <= target <= 6:
            # a shift before the launch settled ends it (unlocked: it stays incomplete)
            if launch.lock_s is not None:
                self._settle_launch(launch, t, truth, settled=False)
            self._launch_open = None
        active = self._active
        if active is not None and active.end_s is not None:
            # locked but not yet settled: the new request ends the old shift here
            self._settle(active, t, truth, settled=False)
        self._active = None  # a superseded (unlocked) shift stays incomplete
        if previous is not None and 1 <= previous <= 6 and 1 <= target <= 6:
            shift = ShiftRecord(
                from_gear=previous,
                to_gear=target,
                start_s=t,
                speed_kmh=v * 3.6,
                pre_level_nm=self._torque_f,
                energy0=(truth.clutch1_energy_j, truth.clutch2_energy_j),
            )
            self.shifts.append(shift)
            self._active = shift

    # ------------------------------------------------------------------ results
    def finish(self) -> None:
        """Close what is still open (call once after the last sample): take what the run
        ended with from the last sample; a locked shift is settled at the end of the run
        (``settled`` false), an unlocked one stays incomplete."""
        last = self._last
        if last is None:
            return
        end = self._end = _End(
            last.time_s,
            last.vehicle_speed_mps,
            last.distance_m,
            last.gear,
            (last.clutch1_energy_j, last.clutch2_energy_j),
        )
        launch = self._launch_open
        if launch is not None and launch.lock_s is not None:
            self._settle_launch(launch, end.t, last, settled=False)
        self._launch_open = None
        active = self._active
        if active is not None and active.end_s is not None:
            active.settled_s = end.t
            active.settled = False
            active.post_level_nm = self._torque_f
            active.slip_energy_j = (
                end.energy[0] - active.energy0[0],
                end.energy[1] - active.energy0[1],
            )
        self._active = None

    def value(self, name: str, shifts: str | None = None) -> float | None:
        """The value of metric ``name`` (None when the run never produced it)."""
        if name in _SCALARS:
            return _SCALARS[name](self)
        match = _GEAR_METRIC.match(name)
        if match:
            first = self.gear_first.get(int(match.group(1)))
            if first is None:
                return None
            return first[1] if match.group(2) == "speed_kmh" else first[0]
        chosen = [s for s in self.shifts if shift_matches(s, shifts)]
        if name == "shift_count":
            return float(len(chosen))
        if name == "incomplete_shift_count":
            return float(sum(1 for s in chosen if s.end_s is None))
        getter = _PER_SHIFT[name]
        values = [
            v for v in (getter(s) for s in chosen if s.settled_s is not None) if v is not None
        ]
        return max(values) if values else None

    def results(self) -> dict[str, Any]:
        """Every metric as plain data with fixed rounding (the summary's ``metrics``)."""
        out: dict[str, Any] = {}
        for name in METRICS:
            value = self.value(name)
            out[name] = int(value) if name in _INTEGERS and value is not None else _r(value)
        for gear in sorted(self.gear_first):
            t, v = self.gear_first[gear]
            out[f"gear_{gear}_time_s"] = _r(t)
            out[f"gear_{gear}_speed_kmh"] = _r(v)
        out["shifts"] = [s.as_record() for s in self.shifts]
        return out


_INTEGERS = frozenset(
    {
        "shift_count",
        "upshift_count",
        "downshift_count",
        "incomplete_shift_count",
        "max_gear",
        "final_gear",
    }
)


def _cross(t0: float, y0: float, t1: float, y1: float, level: float) -> float:
    """Time at which the line through (t0, y0), (t1, y1) reaches ``level``."""
    if y1 == y0:
        return t1
    return t0 + (level - y0) * (t1 - t0) / (y1 - y0)


def _finite(x: float) -> float | None:
    return None if math.isinf(x) else x


def _launch(m: RunMetrics, when: str) -> float | None:
    """Time from the launch to its ``lock_s`` or ``settled_s`` (None: not reached)."""
    launch = m.launch
    at = None if launch is None else getattr(launch, when)
    return None if launch is None or at is None else at - launch.start_s


def _energy(m: RunMetrics, i: int) -> float | None:
    if m._energy_start is None or m._end is None:
        return None
    return (m._end.energy[i] - m._energy_start[i]) / 1000.0


_SCALARS: dict[str, Any] = {
    "t_0_100_kmh_s": lambda m: m.t_0_100,
    "t_0_400_m_s": lambda m: m.t_0_400,
    "t_0_1000_m_s": lambda m: m.t_0_1000,
    "launch_time_s": lambda m: m._launch_t,
    "launch_time_to_lock_s": lambda m: _launch(m, "lock_s"),
    "launch_settle_s": lambda m: _launch(m, "settled_s"),
    "launch_peak_jerk_mps3": lambda m: m.launch.peak_jerk if _launch(m, "settled_s") else None,
    "launch_lockup_step_nm": lambda m: m.launch.lockup_step_nm if m.launch else None,
    "launch_slip_energy_kj": lambda m: (
        m.launch.slip_energy_j / 1000.0
        if m.launch is not None and m.launch.slip_energy_j is not None
        else None
    ),
    "vmax_kmh": lambda m: None if m.vmax == -math.inf else m.vmax * 3.6,
    "final_speed_kmh": lambda m: m._end.v * 3.6 if m._end else None,
    "distance_m": lambda m: m._end.d if m._end else None,
    "peak_accel_mps2": lambda m: _finite(m.peak_accel),
    "peak_decel_mps2": lambda m: None if m.peak_decel == -math.inf else max(0.0, m.peak_decel),
    "max_gear": lambda m: float(m.max_gear) if m._end else None,
    "final_gear": lambda m: float(m._end.gear) if m._end else None,
    "upshift_count": lambda m: float(sum(1 for s in m.shifts if s.to_gear > s.from_gear)),
    "downshift_count": lambda m: float(sum(1 for s in m.shifts if s.to_gear < s.from_gear)),
    "max_synchro_torque_nm": lambda m: m.synchro_peak if m._end else None,
    "max_preselect_jerk_mps3": lambda m: m.preselect_jerk if m._synchro_seen else None,
    "clutch1_peak_temp_c": lambda m: _finite(m.temp_peak[0]),
    "clutch2_peak_temp_c": lambda m: _finite(m.temp_peak[1]),
    "clutch_peak_temp_c": lambda m: _finite(max(m.temp_peak)),
    "clutch1_energy_kj": lambda m: _energy(m, 0),
    "clutch2_energy_kj": lambda m: _energy(m, 1),
}
_PER_SHIFT: dict[str, Any] = {
    "max_shift_duration_s": lambda s: s.duration_s,
    "max_shift_settle_s": lambda s: s.settle_s,
    "max_torque_hole_nm": lambda s: s.torque_hole_nm,
    "max_torque_hole_pct": lambda s: s.torque_hole_pct,
    "max_torque_surge_nm": lambda s: s.torque_surge_nm,
    "max_torque_surge_pct": lambda s: s.torque_surge_pct,
    "max_shift_jerk_mps3": lambda s: s.peak_jerk,
    "max_shift_slip_energy_kj": lambda s: s.slip_energy_kj,
}
