"""Vehicle files: the paper's car loads with Table 1-2 values; bad files give one clear line."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from plant import PlantConfigError, VehicleParams, available_vehicles, load_vehicle
from plant.loader import vehicle_path

SHIPPED = Path(__file__).resolve().parents[2] / "plant" / "vehicles" / "paper_dsg.yaml"


def test_paper_values_come_from_tables_1_and_2(paper: VehicleParams) -> None:
    b = paper.body
    assert (b.mass_kg, b.wheel_radius_m, b.drag_coefficient, b.frontal_area_m2) == (
        1316.0,
        0.3,
        0.32,
        2.22,
    )
    assert (b.rolling_f0, b.rolling_f1_h_per_km, b.rolling_f2_h2_per_km2) == (
        0.0161,
        -1.0002e-5,
        2.9152e-7,
    )
    assert (b.adhesion, b.rotating_mass_factor, b.drive_axle_load_coef) == (0.8, 1.02, 1.0)
    e = paper.engine
    assert (e.inertia_kgm2, e.max_rpm, e.idle_floor_rpm) == (0.15, 5000.0, 700.0)
    assert max(max(row) for row in e.torque_map.torque_nm) == pytest.approx(341.7)
    assert e.torque_map.torque_nm[0][0] == 10.0
    assert e.torque_map.torque_nm[-1][-1] == 153.0
    g = paper.gearbox
    assert g.gear_ratios == (3.462, 2.05, 1.3, 0.902, 0.914, 0.756)
    assert g.final_drives == (4.059,) * 4 + (3.136,) * 2
    assert g.efficiency == 0.92


def test_every_value_in_the_shipped_file_is_commented() -> None:
    for n, line in enumerate(SHIPPED.read_text().splitlines(), 1):
        stripped = line.strip()
        if ":" in stripped and not stripped.startswith(("#", "-")):
            _, _, value = stripped.partition(":")
            if value.strip() and not value.strip().startswith("#"):
                assert "#" in value, f"line {n} has no traceability comment: {line!r}"


def test_bare_name_resolves_inside_the_package() -> None:
    assert "paper_dsg" in available_vehicles()
    assert vehicle_path("paper_dsg").resolve() == SHIPPED
    assert load_vehicle(str(SHIPPED)).body == load_vehicle("paper_dsg").body


def test_overall_ratios_follow_the_dq250_layout(paper: VehicleParams) -> None:
    assert paper.overall_ratio(1) == pytest.approx(3.462 * 4.059)
    assert paper.overall_ratio(4) == pytest.approx(0.902 * 4.059)
    assert paper.overall_ratio(5) == pytest.approx(0.914 * 3.136)
    assert paper.overall_ratio(6) == pytest.approx(0.756 * 3.136)
    assert paper.overall_ratio(-1) == pytest.approx(-3.99 * 3.136)
    assert paper.gear_efficiency(3) == 0.92


Edit = Callable[[dict[str, Any]], Any]


def _write_variant(tmp_path: Path, edit: Edit) -> Path:
    data = yaml.safe_load(SHIPPED.read_text())
    edit(data)
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("edit", "key", "problem"),
    [
        (lambda d: d["vehicle"].pop("mass_kg"), "vehicle.mass_kg", "missing"),
        (lambda d: d["vehicle"].update(mass_kg="heavy"), "vehicle.mass_kg", "expected a number"),
        (lambda d: d["vehicle"].update(mass_kg=-5), "vehicle.mass_kg", "must be > 0"),
        (lambda d: d["vehicle"].update(mas_kg=1), "vehicle.mas_kg", "unknown key"),
        (lambda d: d["gearbox"].update(efficiency=1.2), "gearbox.efficiency", "(0, 1]"),
        (lambda d: d["gearbox"]["gear_ratios"].pop(), "gearbox.gear_ratios", "expected 6 values"),
        (
            lambda d: d["engine"]["torque_map"]["torque_nm"][3].pop(),
            "engine.torque_map.torque_nm[3]",
            "expected 11 values",
        ),
        (
            lambda d: d["engine"]["torque_map"]["speed_rpm"].__setitem__(2, 900),
            "engine.torque_map.speed_rpm[2]",
            "must increase",
        ),
        (lambda d: d.pop("brakes"), "brakes", "missing section"),
        (lambda d: d["vehicle"].update(driven_axle="middle"), "vehicle.driven_axle", "front"),
        (lambda d: d["vehicle"].update(rotating_mass_factor=0.9), "rotating_mass_factor", ">= 1"),
        (lambda d: d["synchronisers"].update(engaged_mm=2.0), "synchronisers", "sync_point_mm"),
        (lambda d: d["vehicle"].update(adhesion=True), "vehicle.adhesion", "expected a number"),
    ],
)
def test_a_bad_file_names_file_key_and_problem(
    tmp_path: Path, edit: Edit, key: str, problem: str
) -> None:
    path = _write_variant(tmp_path, edit)
    with pytest.raises(PlantConfigError) as info:
        load_vehicle(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert key in message
    assert problem in message


def test_unparsable_yaml_and_missing_files(tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text("vehicle: [1, 2\n")
    with pytest.raises(PlantConfigError, match=r"broken\.yaml: invalid YAML at line \d+"):
        load_vehicle(broken)
    with pytest.raises(PlantConfigError, match="vehicle file not found"):
        load_vehicle(tmp_path / "nope.yaml")
    with pytest.raises(PlantConfigError, match="no such shipped vehicle"):
        load_vehicle("no_such_car")
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n")
    with pytest.raises(PlantConfigError, match="expected a mapping"):
        load_vehicle(top)


def test_a_key_given_twice_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "twice.yaml"
    path.write_text("vehicle:\n  mass_kg: 1316\n  mass_kg: 1500\n")
    with pytest.raises(
        PlantConfigError, match=r"twice\.yaml: invalid YAML at line 3: key 'mass_kg' appears twice"
    ):
        load_vehicle(path)


def test_plant_config_error_is_a_value_error() -> None:
    assert issubclass(PlantConfigError, ValueError)


def test_optional_per_gear_efficiency(tmp_path: Path) -> None:
    path = _write_variant(
        tmp_path,
        lambda d: d["gearbox"].update(gear_efficiencies=[0.9, 0.91, 0.92, 0.93, 0.94, 0.95]),
    )
    params = load_vehicle(path)
    assert params.gear_efficiency(1) == 0.9
    assert params.gear_efficiency(6) == 0.95
    assert params.gear_efficiency(-1) == 0.92
