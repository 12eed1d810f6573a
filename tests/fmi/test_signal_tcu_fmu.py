"""A signal-level TCU FMU (no LS-BUS terminal: FMI 2.0 scalars named after the TCU's fields):
the bench packs and unpacks its frames through the TCU map, counters and CRCs included, and it
drives launch_and_shift as the reference TCU does."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = str(ROOT / "scenarios" / "launch_and_shift.yaml")
SLAVE = Path(__file__).resolve().parent / "signal_tcu" / "signal_tcu.py"


@pytest.fixture(scope="module")
def signal_tcu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("fmpy")
    pythonfmu = pytest.importorskip("pythonfmu.builder")
    out = tmp_path_factory.mktemp("signal_tcu") / "signal_tcu.fmu"
    pythonfmu.FmuBuilder.build_FMU(SLAVE, dest=out)
    return out


def test_a_signal_level_tcu_fmu_drives_launch_and_shift(
    signal_tcu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    # the reference TCU's controller inside: it is described by the reference's description
    run = ["run", LAUNCH, "--tcu", f"fmu:{signal_tcu}", "--no-plots"]
    run += ["--tcu-description", "builtin:reference"]
    assert main([*run, "--out", str(a)]) == 0
    assert main([*run, "--out", str(b)]) == 0
    capsys.readouterr()
    summary = json.loads((a / "summary.json").read_text())
    assert summary["passed"] is True
    from hil.scenario import load_scenario

    assert len(summary["checks"]) == len(load_scenario(LAUNCH).checks)
    assert all(c["passed"] is True for c in summary["checks"])  # none not applicable
    assert [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]] == [(1, 2), (2, 3)]
    (node,) = summary["timing"]["fmu"]
    assert node["level"] == "signal" and node["communication_step_ms"] == 10.0
    assert node["steps"] == 1000
    # every frame the bench packed for it was valid: counters, CRCs, lengths, cycle times
    assert summary["frames"]["vehicle"]["rejected"] == 0
    assert summary["frames"]["plant"]["rejected"] == 0
    assert (a / "can.blf").read_bytes() == (b / "can.blf").read_bytes()


def _edit(fmu: Path, out: Path, old: str, new: str) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert old in text
                data = text.replace(old, new, 1).encode()
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            'name="gear_actual"',
            'name="gear_actual_x"',
            "the TCU map sends 'gear_actual', which the FMU has no variable for",
        ),
        (
            'name="gear_target" valueReference="{vr}" causality="output"',
            'name="gear_target" valueReference="{vr}" causality="local"',
            "variable 'gear_target' has causality 'local', not 'output'",
        ),
    ],
)
def test_a_signal_tcu_fmu_that_does_not_fit_the_map(
    old: str,
    new: str,
    expected: str,
    signal_tcu: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from fmpy import read_model_description

    vrs = {v.name: v.valueReference for v in read_model_description(str(signal_tcu)).modelVariables}
    vr = vrs["gear_target"]
    bad = _edit(signal_tcu, tmp_path / "bad_tcu.fmu", old.format(vr=vr), new.format(vr=vr))
    out = tmp_path / "run"
    assert main(["run", LAUNCH, "--tcu", f"fmu:{bad}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and expected in err[-1] and "bad_tcu.fmu" in err[-1], err
    assert not out.exists()


def test_a_signal_level_tcu_fmu_is_held_to_the_tcu_maps_signal_ranges(
    signal_tcu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The TCU map binds the FMU's engine speed (0-6000 rpm) to the pedal signal: refused in
    one line before the run, as for the in-process reference TCU."""
    text = (ROOT / "hil" / "tcu" / "default_tcu_map.yaml").read_text()
    old = "        EngineSpeed: engine_speed_rpm\n        EngineTorqueActual: engine_torque_nm\n"
    old += "        AcceleratorPedal: pedal_pct\n"
    assert old in text
    text = text.replace(
        old,
        "        EngineSpeed: pedal_pct\n        EngineTorqueActual: engine_torque_nm\n"
        "        AcceleratorPedal: engine_speed_rpm\n",
    )
    tcu_map = tmp_path / "tcu_map.yaml"
    tcu_map.write_text(text)
    out = tmp_path / "run"
    run = ["run", LAUNCH, "--tcu", f"fmu:{signal_tcu}", "--tcu-map", str(tcu_map)]
    assert main([*run, "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"{tcu_map}: line 26: buses.vehicle.receive.ENG_1.AcceleratorPedal: " in err[0], err
    assert not out.exists()
