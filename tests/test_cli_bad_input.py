"""Bad command lines: exit 2 and one clear `error:` line, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / "scenarios" / "coast_down.yaml")
BUSES = ["--bus", "vehicle=virtual:cli-a", "--bus", "plant=virtual:cli-b"]


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["tcu", *BUSES, "--duration", "inf"], "--duration inf"),
        (["tcu", *BUSES, "--duration", "-1"], "--duration -1"),
        (["tcu", "--bus", "vehicle=nosuchiface:x", "--bus", "plant=virtual:b"], "nosuchiface"),
        (["run", SCENARIO, "--out", "/proc/dct-hil/x"], "cannot create the run folder"),
        (["run", SCENARIO, "--bus", "gearbox=virtual:x"], "gearbox"),
        (
            ["run", SCENARIO, "--bus", "vehicle=virtual:x", "--bus", "vehicle=virtual:y"],
            "bus 'vehicle' given twice",
        ),
        (["run", str(ROOT / "no_such.yaml")], "no such file"),
        (["run", SCENARIO, "--rt-slice", "100"], "apply to real time: add --realtime"),
        (["run", SCENARIO, "--realtime", "--rt-slice", "5"], "must be 100-100000"),
        (["replay", str(ROOT / "no_such.blf"), *BUSES], "no_such.blf"),
    ],
)
def test_bad_command_line(
    argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and expected in err[0], err


def test_replay_refuses_a_non_finite_offset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["run", SCENARIO, "--out", str(out), "--no-plots"]) in (0, 1)
    capsys.readouterr()
    assert main(["replay", str(out / "can.blf"), *BUSES, "--offset", "nan"]) == 2
    assert "--offset nan" in capsys.readouterr().err
