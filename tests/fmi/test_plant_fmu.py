"""The built-in plant as an FMU (``hil export-fmu``) and a plant FMU in its place
(``hil run --plant-fmu``): FMPy validates and simulates the export, and paper_table3 on it
reproduces the built-in plant's metrics (and its CAN log)."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
TABLE3 = str(ROOT / "scenarios" / "paper_table3.yaml")
LAUNCH = str(ROOT / "scenarios" / "launch_and_shift.yaml")


@pytest.fixture(scope="module")
def plant_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("fmpy")
    pytest.importorskip("pythonfmu")
    out = tmp_path_factory.mktemp("export") / "dct_plant.fmu"
    assert main(["export-fmu", str(out), "--vehicle", "paper_dsg"]) == 0
    return out


def test_the_export_validates_and_simulates_in_fmpy_alone(plant_fmu: Path) -> None:
    from fmpy import read_model_description, simulate_fmu
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(plant_fmu)) == []
    model = read_model_description(str(plant_fmu))
    assert model.fmiVersion == "2.0" and model.coSimulation is not None
    variables = {v.name: v for v in model.modelVariables}
    assert variables["pedal_pct"].causality == "input" and variables["pedal_pct"].unit == "%"
    assert variables["sensors.engine_speed_rpm"].causality == "output"
    assert variables["sensors.engine_speed_rpm"].unit == "rpm"
    assert variables["truth.vehicle_speed_mps"].unit == "m/s"
    assert variables["selector"].type == "Integer"
    assert float(variables["adhesion"].start) == pytest.approx(0.8)
    with zipfile.ZipFile(plant_fmu) as zf:
        names = zf.namelist()
    assert "resources/plant/model.py" in names and "resources/vehicle.yaml" in names
    result = simulate_fmu(
        str(plant_fmu),
        stop_time=1.0,
        output_interval=0.5,
        start_values={"pedal_pct": 50.0, "selector": 2},
        output=["sensors.engine_speed_rpm", "truth.vehicle_speed_mps"],
    )
    # neutral, pedal half down: the engine revs up, the car does not move
    assert result["sensors.engine_speed_rpm"][0] == pytest.approx(750, abs=50)
    assert result["sensors.engine_speed_rpm"][-1] > 2000
    assert abs(result["truth.vehicle_speed_mps"][-1]) < 0.01


def test_paper_table3_on_the_exported_plant_matches_the_built_in_one(
    plant_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    built_in, on_fmu = tmp_path / "built_in", tmp_path / "fmu"
    assert main(["run", TABLE3, "--out", str(built_in), "--no-plots"]) == 0
    assert (
        main(["run", TABLE3, "--plant-fmu", str(plant_fmu), "--out", str(on_fmu), "--no-plots"])
        == 0
    )
    capsys.readouterr()
    a = json.loads((built_in / "summary.json").read_text())
    b = json.loads((on_fmu / "summary.json").read_text())
    assert b["timing"]["plant"] == "fmu"
    from plant.interface import ActuatorFaults, PlantInputs, Sensors, Truth, field_names

    every = {
        "inputs": len(field_names(PlantInputs)),
        "faults": len(field_names(ActuatorFaults)) - 1 + 4,  # the rail set as four booleans
        "sensors": len(field_names(Sensors)),
        "truth": len(field_names(Truth)),
    }
    assert b["timing"]["plant_fmu"]["bound"] == every
    for key in ("t_0_100_kmh_s", "t_0_400_m_s", "t_0_1000_m_s", "vmax_kmh", "peak_accel_mps2"):
        assert math.isclose(a["metrics"][key], b["metrics"][key], abs_tol=1e-6), key
    assert [s["to"] for s in a["metrics"]["shifts"]] == [s["to"] for s in b["metrics"]["shifts"]]
    for x, y in zip(a["metrics"]["shifts"], b["metrics"]["shifts"], strict=True):
        assert math.isclose(x["start_s"], y["start_s"], abs_tol=1e-6)
        assert math.isclose(x["speed_kmh"], y["speed_kmh"], abs_tol=1e-6)
    assert (built_in / "can.blf").read_bytes() == (on_fmu / "can.blf").read_bytes()


def test_a_plant_map_binds_other_names(
    plant_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the export bound by an explicit map, on a 2 ms FMU step (outputs held in between)
    from fmpy import read_model_description

    names = [v.name for v in read_model_description(str(plant_fmu)).modelVariables]
    lines = ["step_ms: 2", "adhesion: 0.8"]
    for side, prefix in (("inputs", ""), ("sensors", "sensors."), ("truth", "truth.")):
        lines.append(f"{side}:")
        for name in names:
            if side == "inputs" and "." not in name and name != "dt_s":
                lines.append(f"  {name}: {name}")
            elif side != "inputs" and name.startswith(prefix):
                lines.append(f"  {name.removeprefix(prefix)}: {name}")
    plant_map = tmp_path / "plant_map.yaml"
    plant_map.write_text("\n".join(lines) + "\n")
    out = tmp_path / "run"
    argv = ["run", LAUNCH, "--plant-fmu", str(plant_fmu), "--plant-map", str(plant_map)]
    assert main([*argv, "--out", str(out), "--no-plots"]) in (0, 1)
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["plant_fmu"]["communication_step_ms"] == 2.0
    assert summary["timing"]["plant_fmu"]["bound"]["faults"] == 0
    assert [s["to"] for s in summary["metrics"]["shifts"]] == [2, 3]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "inputs: {pedal_pct: NoSuchVariable}\n",
            "inputs.pedal_pct: the FMU has no variable 'NoSuchVariable'",
        ),
        ("sensors: {engine_speed_rpm: pedal_pct}\n", "has causality 'input', not 'output'"),
        ("inputs: {pedal_pct: sensors.pedal_pct}\n", "has causality 'output', not 'input'"),
        ("inputs: {warp_drive: pedal_pct}\n", "inputs.warp_drive: not a plant input name"),
        ("gears: {}\n", "unknown key 'gears'"),
        ("step_ms: 1.5\n", "step 1.5 ms is not a whole number of bench steps"),
        ("[1, 2]\n", "a plant map is a mapping"),
    ],
)
def test_a_bad_plant_map_is_one_line(
    text: str, expected: str, plant_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plant_map = tmp_path / "bad_map.yaml"
    plant_map.write_text(text)
    out = tmp_path / "run"
    argv = [
        "run",
        LAUNCH,
        "--plant-fmu",
        str(plant_fmu),
        "--plant-map",
        str(plant_map),
        "--out",
        str(out),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and expected in err[0], err
    assert not out.exists()


def test_a_plant_fmu_of_the_wrong_kind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], node_fmu: object
) -> None:
    # an LS-BUS node is no plant: without a map nothing binds; with one, its Binary is no number
    node = node_fmu()  # type: ignore[operator]
    out = tmp_path / "run"
    assert main(["run", LAUNCH, "--plant-fmu", str(node), "--out", str(out)]) == 2
    assert "give a --plant-map" in capsys.readouterr().err
    plant_map = tmp_path / "map.yaml"
    plant_map.write_text("inputs: {pedal_pct: CanChannel.Rx_Data}\n")
    argv = [
        "run",
        LAUNCH,
        "--plant-fmu",
        str(node),
        "--plant-map",
        str(plant_map),
        "--out",
        str(out),
    ]
    assert main(argv) == 2
    assert "is Binary, not a number" in capsys.readouterr().err
    assert main(["run", LAUNCH, "--plant-map", str(plant_map), "--out", str(out)]) == 2
    assert "use it with --plant-fmu" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["export-fmu", "plant.zip"], "must end in .fmu"),
        (["export-fmu", "/no/such/folder/p.fmu"], "no folder"),
        (["export-fmu", "p.fmu", "--vehicle", "no_such_car"], "--vehicle no_such_car"),
    ],
)
def test_bad_export_arguments(
    argv: list[str],
    expected: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_an_fmi2_fmu_is_no_ls_bus_node(
    plant_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", LAUNCH, "--fmu", f"vehicle={plant_fmu}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "FMI 2.0: an FMI-LS-BUS node needs FMI 3.0" in err[0], err
    assert not out.exists()


def test_a_fixed_step_plant_fmu_is_stepped_at_its_own_step(
    plant_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fixed = tmp_path / "fixed_step.fmu"
    with zipfile.ZipFile(plant_fmu) as src, zipfile.ZipFile(fixed, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                text = text.replace(
                    'canHandleVariableCommunicationStepSize="true"',
                    'canHandleVariableCommunicationStepSize="false"',
                )
                text = text.replace('stepSize="0.001"', 'stepSize="0.002"')
                data = text.encode()
            dst.writestr(item, data)
    out = tmp_path / "run"
    assert main(["run", LAUNCH, "--plant-fmu", str(fixed), "--out", str(out), "--no-plots"]) in (
        0,
        1,
    )
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["plant_fmu"]["communication_step_ms"] == 2.0
    assert [s["to"] for s in summary["metrics"]["shifts"]] == [2, 3]


def test_an_fmi3_plant_with_other_names_bound_by_a_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("fmpy")
    builder = pytest.importorskip("pythonfmu3.builder")
    script = Path(__file__).parent / "fmi3_plant" / "toy_plant.py"
    fmu = Path(builder.FmuBuilder.build_FMU(script, dest=tmp_path))
    plant_map = tmp_path / "toy_map.yaml"
    plant_map.write_text(
        "inputs: {pedal_pct: Driver.Pedal}\n"
        "sensors: {engine_speed_rpm: Engine.n}\n"
        "truth: {vehicle_speed_mps: Body.v, distance_m: Body.s, gear: Gbx.gear}\n"
    )
    scenario = tmp_path / "toy.yaml"
    scenario.write_text(
        "scenario: toy\nduration_s: 2\ntimeline:\n  - {at_s: 0.0, selector: D, pedal_pct: 50}\n"
        "checks:\n  - {name: moving, metric: vmax_kmh, at_least: 1}\n"
    )
    out = tmp_path / "run"
    argv = ["run", str(scenario), "--plant-fmu", str(fmu), "--plant-map", str(plant_map)]
    assert main([*argv, "--out", str(out), "--no-plots"]) in (0, 1)
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["plant_fmu"]["fmi_version"] == "3.0"
    assert summary["timing"]["plant_fmu"]["bound"] == {
        "inputs": 1,
        "faults": 0,
        "sensors": 1,
        "truth": 3,
    }
    # 0.1 m/s2 per % at 50 %: 5 m/s2 from the first step on (the pedal is set at t = 0)
    assert summary["metrics"]["vmax_kmh"] == pytest.approx(5.0 * 2.0 * 3.6, rel=1e-3)


def test_an_fmi3_plant_is_read_and_written_with_each_variable_s_own_accessors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The pedal (an input), the engine speed and the distance are Float32 variables of the FMU,
    the speed a Float64, the selector a UInt8 input and the gear an Enumeration output: each
    goes through its own typed accessor (getFloat32, setUInt8, getInt64 for the enumeration; the
    FMU answers another type's accessor with an error, as FMI 3.0 says)."""
    pytest.importorskip("fmpy")
    from tests.fmi.fmu_build import build_float32_plant_fmu, compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    fmu = build_float32_plant_fmu(tmp_path / "float32_plant.fmu")
    plant_map = tmp_path / "float32_map.yaml"
    plant_map.write_text(
        "inputs: {pedal_pct: Driver.Pedal, selector: Driver.Selector}\n"
        "sensors: {engine_speed_rpm: Engine.n}\n"
        "truth: {vehicle_speed_mps: Body.v, distance_m: Body.s, engine_speed_rpm: Engine.n,\n"
        "        gear: Gbx.gear}\n"
    )
    scenario = tmp_path / "float32.yaml"
    scenario.write_text(
        "scenario: float32\nduration_s: 2\ntimeline:\n  - {at_s: 0.0, selector: D, pedal_pct: 50}\n"
        "checks:\n  - {name: moving, metric: vmax_kmh, at_least: 1}\n"
    )
    out = tmp_path / "run"
    argv = ["run", str(scenario), "--plant-fmu", str(fmu), "--plant-map", str(plant_map)]
    assert main([*argv, "--out", str(out), "--no-plots"]) in (0, 1)
    err = capsys.readouterr().err
    assert "returned error" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["plant_fmu"]["bound"] == {
        "inputs": 2,
        "faults": 0,
        "sensors": 1,
        "truth": 4,
    }
    # the pedal reached the FMU through setFloat32 and D through setUInt8: 0.1 m/s2 per % at
    # 50 % from the start
    assert summary["metrics"]["vmax_kmh"] == pytest.approx(5.0 * 2.0 * 3.6, rel=1e-3)
    # the distance, a Float32 output, is the integral of the speed (0.5 * 5 m/s2 * (2 s)^2)
    assert summary["metrics"]["distance_m"] == pytest.approx(10.0, rel=1e-3)
    rows = [row.split(",") for row in (out / "trace.csv").read_text().splitlines()]
    header = rows[0]
    at_1s = next(r for r in rows[1:] if float(r[0]) >= 0.99)
    # the engine speed came back through getFloat32: 800 + 40 rpm per % of pedal
    assert float(rows[-1][header.index("engine_speed_rpm")]) == 2800.0
    # the gear, an Enumeration, through getInt64: 1st below 5 m/s (reached at 1 s), then 2nd
    assert at_1s[header.index("gear")] == "1" and rows[-1][header.index("gear")] == "2"
