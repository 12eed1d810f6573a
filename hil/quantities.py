"""What each plant quantity is, so a signal map can be checked against a DBC.

The plant's interface field names carry their unit as a suffix (``_rpm``, ``_nm``, ``_bar`` ...).
A DBC signal that a map binds to a quantity must use a compatible unit (when the DBC names one)
and a physical range that holds the quantity's working range; otherwise real values would be
clipped on the bus, which is the kind of mistake that costs a day on a real bench.
"""

from __future__ import annotations

from dataclasses import dataclass

from plant.interface import PlantInputs, Sensors, field_names

__all__ = [
    "INPUT_QUANTITIES",
    "SENSOR_QUANTITIES",
    "Quantity",
    "quantity",
    "units_compatible",
]


@dataclass(frozen=True)
class Quantity:
    """A plant quantity: its canonical unit and the range it must be representable in."""

    name: str
    unit: str
    minimum: float
    maximum: float


# Canonical unit per name suffix, and the spellings of it a DBC may use.
_SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_rpm", "rpm"),
    ("_nm", "Nm"),
    ("_pct", "%"),
    ("_kmh", "km/h"),
    ("_mps2", "m/s2"),
    ("_bar", "bar"),
    ("_mm", "mm"),
    ("_c", "degC"),
)
_UNIT_ALIASES: dict[str, frozenset[str]] = {
    "rpm": frozenset(
        {"rpm", "1/min", "min-1", "min^-1", "u/min", "upm", "r/min", "unit_minutinver", "tr/min"}
    ),
    "Nm": frozenset({"nm", "n.m", "n*m", "n m", "unit_newtomete", "unit_newtometer"}),
    "%": frozenset({"%", "pct", "percent", "unit_percent"}),
    "km/h": frozenset(
        {"km/h", "kmh", "kph", "km/hr", "unit_kilometerperhour", "unit_kilomperhour"}
    ),
    "m/s2": frozenset(
        {
            "m/s2",
            "m/s^2",
            "m/s²",
            "m/s/s",
            "m/s**2",
            "unit_meterperseconsquar",
            "unit_metepersecosqua",
        }
    ),
    "bar": frozenset({"bar", "unit_bar"}),
    "mm": frozenset({"mm", "unit_millimeter", "unit_millimete"}),
    "degC": frozenset(
        {
            "degc",
            "°c",
            "c",
            "deg c",
            "celsius",
            "deg_c",
            "℃",
            "unit_degrecelsi",
            "unit_degreecelsius",
        }
    ),
    "": frozenset({""}),
}

# Working ranges a bus signal must be able to carry (beyond them the plant saturates anyway).
_RANGES: dict[str, tuple[float, float]] = {
    "engine_speed_rpm": (0.0, 6000.0),
    "engine_torque_nm": (-60.0, 350.0),
    "engine_torque_demand_nm": (-60.0, 350.0),
    "engine_torque_max_nm": (0.0, 350.0),
    "engine_torque_drag_nm": (-60.0, 0.0),
    "engine_torque_request_nm": (-60.0, 350.0),
    "shaft1_speed_rpm": (0.0, 6000.0),
    "shaft2_speed_rpm": (0.0, 6000.0),
    "output_speed_rpm": (-500.0, 2000.0),
    "vehicle_speed_kmh": (0.0, 230.0),
    "wheel_speed_fl_kmh": (0.0, 230.0),
    "wheel_speed_fr_kmh": (0.0, 230.0),
    "wheel_speed_rl_kmh": (0.0, 230.0),
    "wheel_speed_rr_kmh": (0.0, 230.0),
    "longitudinal_accel_mps2": (-10.0, 10.0),
    "pedal_pct": (0.0, 100.0),
    "brake_pressure_bar": (0.0, 150.0),
    "coolant_temp_c": (-30.0, 120.0),
    "oil_temp_c": (-30.0, 150.0),
    "clutch1_temp_c": (-30.0, 300.0),
    "clutch2_temp_c": (-30.0, 300.0),
}
_BY_SUFFIX_RANGE: dict[str, tuple[float, float]] = {
    "_bar": (0.0, 20.0),
    "_mm": (-8.5, 8.5),
}


def _unit_of(name: str) -> str:
    for suffix, unit in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def _range_of(name: str, unit: str) -> tuple[float, float]:
    if name in _RANGES:
        return _RANGES[name]
    for suffix, rng in _BY_SUFFIX_RANGE.items():
        if name.endswith(suffix):
            return rng
    return (0.0, 1.0) if unit == "" else (0.0, 0.0)


def _catalog(names: tuple[str, ...]) -> dict[str, Quantity]:
    out: dict[str, Quantity] = {}
    for name in names:
        unit = _unit_of(name)
        lo, hi = _range_of(name, unit)
        out[name] = Quantity(name, unit, lo, hi)
    return out


SENSOR_QUANTITIES: dict[str, Quantity] = _catalog(field_names(Sensors))
INPUT_QUANTITIES: dict[str, Quantity] = _catalog(field_names(PlantInputs))

# Enumerations whose range is wider than 0..1.
for _name, _hi in (("selector_lever", 4.0), ("driving_direction", 2.0)):
    SENSOR_QUANTITIES[_name] = Quantity(_name, "", 0.0, _hi)
INPUT_QUANTITIES["engine_intervention"] = Quantity("engine_intervention", "", 0.0, 2.0)
INPUT_QUANTITIES["selector"] = Quantity("selector", "", 0.0, 4.0)


def quantity(name: str, *, sensor: bool) -> Quantity | None:
    """The catalog entry of a sensor (``sensor=True``) or input quantity, or None if unknown."""
    return (SENSOR_QUANTITIES if sensor else INPUT_QUANTITIES).get(name)


def units_compatible(quantity_unit: str, dbc_unit: str) -> bool:
    """True when a DBC unit string names the quantity's unit (an empty DBC unit always fits).

    Spellings of real house styles are accepted (VW's ``Unit_MinutInver``, ``Unit_NewtoMeter``,
    ``Unit_DegreCelsi`` ...); a map's per-signal ``unit:`` covers the rest."""
    if not dbc_unit.strip():
        return True
    return dbc_unit.strip().lower() in _UNIT_ALIASES.get(quantity_unit, frozenset())
