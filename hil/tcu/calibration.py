"""The reference TCU's calibration: what a production TCU's data set holds, loaded from YAML.

A calibration is station data, not code: one file per vehicle (``calibrations/<name>.yaml``)
holds the gearbox geometry, the clutch characteristic, the rail positions, the shift maps and the
launch, shift and diagnostic tuning.  Every section is a frozen dataclass whose fields are the
YAML keys, so the loader checks each key generically from the dataclass's type hints and a bad
file gives one :class:`~hil.errors.ConfigError` line naming the file, the key and the problem.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hil.config_yaml import load_config_yaml
from hil.errors import ConfigError
from hil.yaml_source import quoted_number_hint

__all__ = [
    "CALIBRATIONS_DIR",
    "ClutchCal",
    "DiagnosticsCal",
    "EngineCal",
    "GearboxCal",
    "LaunchCal",
    "PreselectCal",
    "RailsCal",
    "ScheduleCal",
    "ShiftCal",
    "TcuCalibration",
    "TimeoutsCal",
    "TractionCal",
    "load_calibration",
]

CALIBRATIONS_DIR = Path(__file__).resolve().parent / "calibrations"

#: Gear codes of the gearbox: 1-6 forward, -1 reverse (0 is neutral).
FORWARD_GEARS = (1, 2, 3, 4, 5, 6)
REVERSE = -1


def _gear_key(gear: int) -> str:
    return "R" if gear == REVERSE else str(gear)


@dataclass(frozen=True)
class GearboxCal:
    ratios: dict[str, float]
    """Gear ratios by gear name ("1".."6", "R")."""
    final_drives: dict[str, float]
    """Final drive of the output shaft each gear runs on (4.059 for 1-4, 3.136 for 5, 6, R)."""
    wheel_radius_m: float

    def overall_ratio(self, gear: int) -> float:
        """Input-shaft speed / differential speed in ``gear``; negative for reverse."""
        key = _gear_key(gear)
        ratio = self.ratios[key] * self.final_drives[key]
        return -ratio if gear == REVERSE else ratio

    def overall_ratios(self) -> dict[int, float]:
        """:meth:`overall_ratio` of every gear, 0.0 for neutral (0): a table built once."""
        ratios = {gear: self.overall_ratio(gear) for gear in (1, 2, 3, 4, 5, 6, REVERSE)}
        ratios[0] = 0.0
        return ratios


@dataclass(frozen=True)
class EngineCal:
    idle_rpm: float
    max_rpm: float
    inertia_kgm2: float
    stall_guard_rpm: float
    open_limit_rpm: float = 3000.0
    """With both clutches open (neutral, safe state, limp home with the drive lost) the TCU
    limits the engine to about this speed by a torque limit request, so a driver on the pedal
    does not hold the engine on its fuel cut."""
    open_limit_gain_nm_per_rpm: float = 0.2


@dataclass(frozen=True)
class ClutchCal:
    kiss_point_bar: float
    torque_per_bar_nm: float
    max_pressure_bar: float
    lock_margin_factor: float
    lock_margin_nm: float
    prefill_bar: float


@dataclass(frozen=True)
class RailsCal:
    engaged_mm: float
    engaged_threshold_mm: float
    neutral_band_mm: float
    sync_point_mm: float


@dataclass(frozen=True)
class LaunchCal:
    pedal_pct: tuple[float, ...]
    target_rpm: tuple[float, ...]
    active_pedal_pct: float
    creep_torque_nm: float
    creep_brake_torque_nm: float
    speed_gain_nm_per_rpm: float
    target_rate_rpm_per_s: float
    target_tau_ms: float
    lockup_slip_rpm: float
    lockup_ms: float
    lockup_tau_ms: float
    lockup_rate_rpm_s: float
    lockup_jerk_rpm_s2: float
    lock_slip_rpm: float
    min_lock_rpm: float
    max_clutch_torque_nm: float


@dataclass(frozen=True)
class TractionCal:
    slip_target_kmh: float
    activate_slip_kmh: float
    kp_nm_per_kmh: float
    ki_nm_per_kmh_s: float
    kd_nm_per_kmh_s: float
    start_fraction: float
    release_rate_nm_per_s: float
    min_torque_nm: float


@dataclass(frozen=True)
class ScheduleCal:
    pedal_pct: tuple[float, ...]
    upshift_kmh: dict[str, tuple[float, ...]]
    """Upshift lines "g-(g+1)": vehicle speed per pedal breakpoint."""
    downshift_kmh: dict[str, tuple[float, ...]]
    """Downshift lines "g-(g-1)"."""
    kickdown_pedal_pct: float
    kickdown_kmh: dict[str, float]
    sport_factor: float
    manual_timeout_s: float
    manual_max_rpm: float
    manual_min_rpm: float
    reverse_max_kmh: float


@dataclass(frozen=True)
class ShiftCal:
    power_on_threshold_nm: float
    fill_ms: float
    torque_phase_ms: float
    release_ms: float
    inertia_ms_per_1000rpm: float
    min_inertia_ms: float
    max_inertia_ms: float
    lock_ms: float
    sync_slip_rpm: float
    downshift_overshoot_rpm: float
    speed_gain_nm_per_rpm: float
    intervention_max_fraction: float
    timeout_ms: float
    max_blip_nm: float
    actuator_lead_ms: float
    """How far clutch and engine torque lag their commands (valve dead time plus pressure lag,
    the engine's torque response): the power-on shifts command their plan this much ahead, and
    an upshift holds the hand-over this long before the inertia phase starts."""
    max_pull_factor: float
    """Power-on upshift: the on-coming clutch's peak torque beyond the engine's during the
    inertia phase, as a multiple of the driver's torque (part load stretches the phase)."""
    lockup_tau_ms: float = 30.0
    """Power-on upshift: the slip's approach to the new gear's speed, slip rate = slip / tau +
    ``lockup_rate_rpm_s`` (at most what the deceleration budget gives), so the rate, and with
    it the inertia torque the on-coming clutch carries, fades out before the lock."""
    lockup_rate_rpm_s: float = 200.0
    """Slip rate left at the lock (the clutch locks in finite time, with a small step)."""
    inertia_pull_fraction: float = 0.3
    """Power-on upshift with intervention: the on-coming clutch's pull beyond the driver's
    torque, at most this share of it (the intervention does the rest of the deceleration)."""
    inertia_pull_rate_nm_s: float = 500.0
    """How fast the on-coming clutch's torque may change in the inertia phase (the wheels feel
    it: 500 Nm/s is about 9 m/s³ in 2nd)."""


@dataclass(frozen=True)
class PreselectCal:
    max_shaft_rpm: float
    min_shaft_rpm: float
    decel_threshold_mps2: float


@dataclass(frozen=True)
class TimeoutsCal:
    sync_ms: float
    sync_retries: int
    neutral_ms: float
    first_inputs_ms: float


@dataclass(frozen=True)
class DiagnosticsCal:
    pressure_min_cmd_bar: float
    pressure_tolerance_bar: float
    pressure_fault_ms: float
    slip_fault_rpm: float
    slip_fault_ms: float
    line_pressure_min_bar: float
    line_pressure_fault_ms: float
    speed_tolerance_kmh: float
    speed_tolerance_fraction: float
    speed_fault_ms: float
    shaft_tolerance_rpm: float
    intervention_tolerance_nm: float
    intervention_grace_ms: float
    intervention_fault_ms: float
    clutch_overtemp_c: float
    heal_ms: float
    # -- fault memory and UDS server (defaults keep older calibration files loading)
    enable_delay_ms: float = 0.0
    """Monitoring starts this long after the operation cycle began (ignition on)."""
    comm_fault_ms: float = 0.0
    """A message-lost code needs its message invalid this long (debounce)."""
    confirm_cycles: int = 1
    """Operation cycles with a failure before confirmedDTC is set."""
    aging_cycles: int = 40
    """Operation cycles completed without failure before a confirmed DTC is erased."""
    p2_ms: float = 50.0
    """P2server_max: the server answers (or sends 0x78) within this."""
    p2_star_ms: float = 5000.0
    """P2*server_max: after a 0x78, the final answer comes within this."""
    s3_ms: float = 5000.0
    """S3server: a non-default session without a request for this long ends."""
    nv_write_ms: float = 120.0
    """Time an EEPROM write takes (0x14, 0x2E answer 0x78 first when it exceeds P2)."""


@dataclass(frozen=True)
class TcuCalibration:
    """One vehicle's TCU calibration (all sections required)."""

    name: str
    gearbox: GearboxCal
    engine: EngineCal
    clutch: ClutchCal
    rails: RailsCal
    launch: LaunchCal
    traction: TractionCal
    schedule: ScheduleCal
    shift: ShiftCal
    preselect: PreselectCal
    timeouts: TimeoutsCal
    diagnostics: DiagnosticsCal
    source: str = ""
    """Where the calibration was loaded from (for messages); not a YAML key."""


# --------------------------------------------------------------------------------------------
# Generic, type-driven loading


class _Bad(Exception):
    """A problem at a dotted key; turned into a ConfigError naming the file."""

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key}: {problem}")


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Bad(key, f"expected a number, got {value!r}{quoted_number_hint(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise _Bad(key, f"expected a finite number, got {value!r}")
    return number


def _convert(value: Any, hint: Any, key: str) -> Any:
    origin = typing.get_origin(hint)
    if hint is float:
        return _number(value, key)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Bad(key, f"expected an integer, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise _Bad(key, f"expected a string, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, list) or not value:
            raise _Bad(key, f"expected a non-empty list of numbers, got {value!r}")
        return tuple(_number(item, f"{key}[{i}]") for i, item in enumerate(value))
    if origin is dict:
        if not isinstance(value, Mapping) or not value:
            raise _Bad(key, f"expected a mapping, got {value!r}")
        item_hint = typing.get_args(hint)[1]
        return {str(k): _convert(v, item_hint, f"{key}.{k}") for k, v in value.items()}
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, key)
    raise TypeError(f"unsupported calibration type {hint!r} at {key}")  # a bug, not user input


def _build(cls: Any, data: Any, where: str) -> Any:
    if not isinstance(data, Mapping):
        raise _Bad(where or "top level", f"expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    prefix = f"{where}." if where else ""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(str(k) for k in data if k not in names)
    if unknown:
        raise _Bad(f"{prefix}{unknown[0]}", "unknown key")
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        key = f"{prefix}{f.name}"
        if f.name not in data:
            if f.default is not dataclasses.MISSING:
                continue
            raise _Bad(key, "missing")
        values[f.name] = _convert(data[f.name], hints[f.name], key)
    return cls(**values)


def _check(cal: TcuCalibration) -> None:
    """Cross-key checks that types alone cannot express."""
    for table in ("ratios", "final_drives"):
        entries = getattr(cal.gearbox, table)
        for gear in (*FORWARD_GEARS, REVERSE):
            value = entries.get(_gear_key(gear))
            if value is None:
                raise _Bad(f"gearbox.{table}.{_gear_key(gear)}", "missing")
            if value <= 0.0:
                raise _Bad(f"gearbox.{table}.{_gear_key(gear)}", f"must be > 0, got {value}")
    if cal.gearbox.wheel_radius_m <= 0.0:
        raise _Bad("gearbox.wheel_radius_m", "must be > 0")
    for gear in FORWARD_GEARS[:-1]:
        if cal.gearbox.overall_ratio(gear) <= cal.gearbox.overall_ratio(gear + 1):
            raise _Bad(f"gearbox.ratios.{gear + 1}", "overall ratios must fall from gear to gear")
    if len(cal.launch.pedal_pct) != len(cal.launch.target_rpm):
        raise _Bad("launch.target_rpm", "needs one value per launch.pedal_pct breakpoint")
    _check_rising(cal.launch.pedal_pct, "launch.pedal_pct")
    sched = cal.schedule
    _check_rising(sched.pedal_pct, "schedule.pedal_pct")
    for gear in FORWARD_GEARS[:-1]:
        up_key, down_key = f"{gear}-{gear + 1}", f"{gear + 1}-{gear}"
        up = sched.upshift_kmh.get(up_key)
        down = sched.downshift_kmh.get(down_key)
        if up is None:
            raise _Bad(f"schedule.upshift_kmh.{up_key}", "missing")
        if down is None:
            raise _Bad(f"schedule.downshift_kmh.{down_key}", "missing")
        if down_key not in sched.kickdown_kmh:
            raise _Bad(f"schedule.kickdown_kmh.{down_key}", "missing")
        for name, line in ((f"upshift_kmh.{up_key}", up), (f"downshift_kmh.{down_key}", down)):
            if len(line) != len(sched.pedal_pct):
                raise _Bad(f"schedule.{name}", "needs one value per schedule.pedal_pct breakpoint")
        for i, (u, d) in enumerate(zip(up, down, strict=True)):
            if d >= u:
                raise _Bad(
                    f"schedule.downshift_kmh.{down_key}[{i}]",
                    f"{d} km/h must lie below the upshift line {up_key} ({u} km/h): no hysteresis",
                )
        if sched.kickdown_kmh[down_key] >= up[-1]:
            raise _Bad(f"schedule.kickdown_kmh.{down_key}", "must lie below the full-load upshift")
    rails = cal.rails
    if not 0.0 < rails.neutral_band_mm < rails.sync_point_mm < rails.engaged_threshold_mm:
        raise _Bad("rails", "need 0 < neutral_band_mm < sync_point_mm < engaged_threshold_mm")
    if rails.engaged_threshold_mm >= rails.engaged_mm:
        raise _Bad("rails.engaged_threshold_mm", "must be below engaged_mm")
    if (
        cal.clutch.torque_per_bar_nm <= 0.0
        or cal.clutch.max_pressure_bar <= cal.clutch.kiss_point_bar
    ):
        raise _Bad("clutch", "need torque_per_bar_nm > 0 and max_pressure_bar > kiss_point_bar")
    if cal.engine.inertia_kgm2 <= 0.0:
        raise _Bad("engine.inertia_kgm2", "must be > 0")
    diag = cal.diagnostics
    for key in ("confirm_cycles", "aging_cycles"):
        if not 1 <= getattr(diag, key) <= 255:
            raise _Bad(f"diagnostics.{key}", "must be 1-255 operation cycles")
    for key in ("enable_delay_ms", "comm_fault_ms", "nv_write_ms"):
        if getattr(diag, key) < 0.0:
            raise _Bad(f"diagnostics.{key}", "must be >= 0")
    if not 0.0 < diag.p2_ms < diag.p2_star_ms <= 655_350.0 or diag.p2_ms > 65_535.0:
        raise _Bad("diagnostics.p2_ms", "need 0 < p2_ms <= 65535 and p2_ms < p2_star_ms <= 655350")
    if diag.s3_ms <= 0.0:
        raise _Bad("diagnostics.s3_ms", "must be > 0")


def _check_rising(values: tuple[float, ...], key: str) -> None:
    for i in range(1, len(values)):
        if values[i] <= values[i - 1]:
            raise _Bad(f"{key}[{i}]", "breakpoints must rise strictly")


def _resolve(name_or_path: str | Path) -> Path:
    text = str(name_or_path)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or path.parent != Path("."):
        return path
    return CALIBRATIONS_DIR / f"{text}.yaml"


def load_calibration(name_or_path: str | Path = "paper_dsg") -> TcuCalibration:
    """Load a calibration by bare name (shipped in ``hil/tcu/calibrations/``) or by path."""
    path = _resolve(name_or_path)
    if not path.exists():
        shipped = ", ".join(sorted(p.stem for p in CALIBRATIONS_DIR.glob("*.yaml")))
        raise ConfigError(f"{path}: calibration file not found (shipped: {shipped})")
    # strict YAML as for every configuration file: a key given twice is an error, not the
    # last one silently winning; regular files under the size limit only
    data = load_config_yaml(path, ConfigError, "calibration")
    try:
        cal = _build(TcuCalibration, data, "")
        _check(cal)
    except _Bad as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return dataclasses.replace(cal, source=str(path))
