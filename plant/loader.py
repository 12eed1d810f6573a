"""Load and validate a vehicle parameter file (YAML) into :class:`~plant.params.VehicleParams`.

A bad file raises :class:`~plant.errors.PlantConfigError` with one line naming the file, the key
and the problem (``paper.yaml: engine.torque_map.torque_nm[3]: expected 11 values, got 10``), so a
user can fix it without a traceback.  The rules for each value live in the field metadata of
:mod:`plant.params`; this module only walks them and adds the checks that span several values.

``load_vehicle("paper_dsg")`` resolves a bare name inside the installed package
(``plant/vehicles/``) through :mod:`importlib.resources`, so it works from a wheel too.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import MISSING, fields, is_dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from plant.errors import PlantConfigError
from plant.input_numbers import NumberRangeError, bound_numbers, number_problem
from plant.params import (
    BodyParams,
    BrakeParams,
    ClutchParams,
    EngineParams,
    GearboxParams,
    SensorParams,
    SynchroParams,
    ThermalParams,
    TorqueMapParams,
    VehicleParams,
)
from plant.yaml_loading import load as load_yaml

__all__ = ["available_vehicles", "load_vehicle", "vehicle_path"]

#: Top-level YAML section -> dataclass (and the VehicleParams field it fills).
_SECTIONS: dict[str, tuple[str, type]] = {
    "vehicle": ("body", BodyParams),
    "engine": ("engine", EngineParams),
    "clutches": ("clutches", ClutchParams),
    "gearbox": ("gearbox", GearboxParams),
    "synchronisers": ("synchronisers", SynchroParams),
    "brakes": ("brakes", BrakeParams),
    "thermal": ("thermal", ThermalParams),
    "sensors": ("sensors", SensorParams),
}
_NESTED: dict[str, type] = {"torque_map": TorqueMapParams}


def available_vehicles() -> list[str]:
    """Bare names of the vehicle files shipped inside the package."""
    folder = resources.files("plant").joinpath("vehicles")
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def vehicle_path(name_or_path: str | Path) -> Path:
    """Resolve a bare vehicle name (``"paper_dsg"``) or a file path to an existing path."""
    text = str(name_or_path)
    is_bare = (
        not isinstance(name_or_path, Path)
        and "/" not in text
        and "\\" not in text
        and not text.endswith((".yaml", ".yml"))
    )
    if is_bare:
        shipped = resources.files("plant").joinpath("vehicles").joinpath(f"{text}.yaml")
        if not shipped.is_file():
            known = ", ".join(available_vehicles()) or "none"
            raise PlantConfigError(f"{text}: no such shipped vehicle (known: {known})")
        return Path(str(shipped))
    path = Path(text)
    try:
        found, exists = path.is_file(), path.exists()
    except (OSError, ValueError) as exc:  # a name too long for the OS, a NUL in the path
        raise PlantConfigError(f"{text[:80]}: cannot use as a vehicle file: {exc}") from None
    if not found:
        what = "is not a regular file" if exists else "vehicle file not found"
        raise PlantConfigError(f"{path}: {what}")
    return path


MAX_VEHICLE_BYTES = 1 << 20
"""The largest vehicle file read (a real one is a few KiB)."""


def _read_vehicle_text(path: Path) -> str:
    """The file's text: a regular file only (a FIFO would block, /dev/zero never ends), at most
    :data:`MAX_VEHICLE_BYTES`, and no more than its own size (a /proc file reads as empty)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise PlantConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise PlantConfigError(f"{path}: not a regular file")
        if info.st_size > MAX_VEHICLE_BYTES:
            raise PlantConfigError(
                f"{path}: {info.st_size:,} bytes; a vehicle file is at most "
                f"{MAX_VEHICLE_BYTES:,} bytes"
            )
        data = os.read(fd, info.st_size) if info.st_size else b""
    except OSError as exc:
        raise PlantConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlantConfigError(f"{path}: not UTF-8 text ({exc.reason})") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML that refuses a key given twice (the last one would silently win)."""


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        if not isinstance(key, (str, int, float, bool)) and key is not None:
            raise yaml.constructor.ConstructorError(
                problem="a key must be a plain value", problem_mark=key_node.start_mark
            )
        if key in seen:
            raise yaml.constructor.ConstructorError(
                problem=f"key {key!r} appears twice", problem_mark=key_node.start_mark
            )
        seen.add(key)
    loader.flatten_mapping(node)
    return dict(loader.construct_pairs(node))


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
bound_numbers(_UniqueKeyLoader)


def load_vehicle(name_or_path: str | Path) -> VehicleParams:
    """Load, validate and freeze one vehicle file; raises :class:`PlantConfigError` if bad."""
    path = vehicle_path(name_or_path)
    text = _read_vehicle_text(path)
    try:
        data = load_yaml(text, _UniqueKeyLoader)  # libyaml's events when PyYAML has it
    except NumberRangeError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise PlantConfigError(f"{path}: {where}{exc.problem}") from None
    except RecursionError:
        raise PlantConfigError(f"{path}: invalid YAML: nested too deeply") from None
    except ValueError:  # an integer of thousands of digits
        raise PlantConfigError(f"{path}: invalid YAML: a number too long to read") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "cannot parse"
        raise PlantConfigError(f"{path}: invalid YAML{where}: {problem}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PlantConfigError(f"{path}: cannot read: {exc}") from None
    return parse_vehicle(data, source=str(path), default_name=path.stem)


def parse_vehicle(data: Any, *, source: str, default_name: str) -> VehicleParams:
    """Validate already-parsed YAML data (a mapping) into :class:`VehicleParams`."""
    if not isinstance(data, dict):
        raise PlantConfigError(f"{source}: expected a mapping of sections at the top level")
    allowed = {"name", *_SECTIONS}
    for key in data:
        if key not in allowed:
            raise PlantConfigError(
                f"{source}: {key}: unknown section (expected {', '.join(sorted(allowed))})"
            )
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise PlantConfigError(f"{source}: name: expected a non-empty string")
    built: dict[str, Any] = {}
    for section, (attr, cls) in _SECTIONS.items():
        if section not in data:
            raise PlantConfigError(f"{source}: {section}: missing section")
        built[attr] = _build(cls, data[section], section, source)
    params = VehicleParams(name=name, source=source, **built)
    _cross_check(params, source)
    return params


def _build(cls: type, data: Any, where: str, source: str) -> Any:
    if not isinstance(data, dict):
        raise PlantConfigError(f"{source}: {where}: expected a mapping")
    names = {f.name for f in fields(cls)}
    for key in data:
        if key not in names:
            raise PlantConfigError(
                f"{source}: {where}.{key}: unknown key (expected {', '.join(sorted(names))})"
            )
    values: dict[str, Any] = {}
    for f in fields(cls):
        key = f"{where}.{f.name}"
        meta = f.metadata
        optional = bool(meta.get("optional"))
        if f.name not in data or (optional and data[f.name] is None):
            if optional or f.default is not MISSING:
                continue
            raise PlantConfigError(f"{source}: {key}: missing")
        raw = data[f.name]
        kind = meta.get("kind")
        if kind == "section":
            values[f.name] = _build(_NESTED[f.name], raw, key, source)
        elif kind == "float":
            values[f.name] = _number(raw, key, source, meta)
        elif kind == "floats":
            values[f.name] = _numbers(raw, key, source, meta)
        elif kind == "table":
            if not isinstance(raw, list) or not raw:
                raise PlantConfigError(f"{source}: {key}: expected a list of rows")
            values[f.name] = tuple(
                _numbers(row, f"{key}[{i}]", source, meta) for i, row in enumerate(raw)
            )
        elif kind == "str":
            choices = meta["choices"]
            if raw not in choices:
                raise PlantConfigError(
                    f"{source}: {key}: expected one of {', '.join(choices)}, got {raw!r}"
                )
            values[f.name] = raw
        else:  # pragma: no cover - a params.py field without metadata is a programming error
            raise TypeError(f"{cls.__name__}.{f.name} has no loader metadata")
    assert is_dataclass(cls)
    return cls(**values)


def _number(raw: Any, key: str, source: str, meta: Any) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise PlantConfigError(f"{source}: {key}: expected a number, got {raw!r}")
    problem = number_problem(raw)  # parse_vehicle takes data from elsewhere too (campaigns)
    if problem is not None:
        raise PlantConfigError(f"{source}: {key}: {problem}")
    value = float(raw)
    if not math.isfinite(value):
        raise PlantConfigError(f"{source}: {key}: expected a finite number, got {raw!r}")
    check = meta.get("check", "any")
    if check == "positive" and value <= 0.0:
        raise PlantConfigError(f"{source}: {key}: must be > 0, got {raw!r}")
    if check == "nonneg" and value < 0.0:
        raise PlantConfigError(f"{source}: {key}: must be >= 0, got {raw!r}")
    if check == "fraction" and not 0.0 < value <= 1.0:
        raise PlantConfigError(f"{source}: {key}: must be in (0, 1], got {raw!r}")
    minimum = meta.get("minimum")
    if minimum is not None and value < minimum:
        raise PlantConfigError(f"{source}: {key}: must be >= {minimum}, got {raw!r}")
    return value


def _numbers(raw: Any, key: str, source: str, meta: Any) -> tuple[float, ...]:
    if not isinstance(raw, list) or not raw:
        raise PlantConfigError(f"{source}: {key}: expected a list of numbers")
    length = meta.get("length")
    if length is not None and len(raw) != length:
        raise PlantConfigError(f"{source}: {key}: expected {length} values, got {len(raw)}")
    return tuple(_number(v, f"{key}[{i}]", source, meta) for i, v in enumerate(raw))


def _cross_check(p: VehicleParams, source: str) -> None:
    """Rules that span several values (axes increasing, table shape, travel order)."""

    def fail(key: str, problem: str) -> None:
        raise PlantConfigError(f"{source}: {key}: {problem}")

    tm = p.engine.torque_map
    where = "engine.torque_map"
    for axis_name, axis in (("speed_rpm", tm.speed_rpm), ("load", tm.load)):
        if len(axis) < 2:
            fail(f"{where}.{axis_name}", "needs at least 2 values")
        for i in range(1, len(axis)):
            if axis[i] <= axis[i - 1]:
                fail(f"{where}.{axis_name}[{i}]", f"must increase ({axis[i]} after {axis[i - 1]})")
    if len(tm.torque_nm) != len(tm.speed_rpm):
        fail(
            f"{where}.torque_nm",
            f"expected {len(tm.speed_rpm)} rows (one per speed), got {len(tm.torque_nm)}",
        )
    for i, row in enumerate(tm.torque_nm):
        if len(row) != len(tm.load):
            fail(
                f"{where}.torque_nm[{i}]",
                f"expected {len(tm.load)} values (one per load), got {len(row)}",
            )
    e = p.engine
    if not e.stall_rpm < e.idle_floor_rpm <= e.idle_rpm < e.max_rpm:
        fail("engine", "need stall_rpm < idle_floor_rpm <= idle_rpm < max_rpm")
    s = p.synchronisers
    if not s.neutral_band_mm < s.sync_point_mm < s.engaged_mm < s.end_stop_mm:
        fail("synchronisers", "need neutral_band_mm < sync_point_mm < engaged_mm < end_stop_mm")
    if (s.cone_rise_nm_per_s is None) != (s.cone_release_nm_per_s is None):
        fail("synchronisers", "cone_rise_nm_per_s and cone_release_nm_per_s go together")
    b = p.body
    if (b.cog_height_m is None) != (b.wheelbase_m is None):
        fail("vehicle", "cog_height_m and wheelbase_m go together")
    if b.rolling_model == "iso28580" and (
        b.rolling_iso_cr_n_per_kn is None or b.rolling_iso_drum_radius_m is None
    ):
        fail(
            "vehicle.rolling_model",
            "iso28580 needs rolling_iso_cr_n_per_kn and rolling_iso_drum_radius_m",
        )
    if b.halfshaft_damping_nm_s_per_rad is not None and b.halfshaft_stiffness_nm_per_rad is None:
        fail("vehicle.halfshaft_damping_nm_s_per_rad", "needs halfshaft_stiffness_nm_per_rad")
    c = p.clutches
    if c.kiss_pressure_bar >= c.line_pressure_bar:
        fail("clutches.kiss_pressure_bar", "must be below line_pressure_bar")
