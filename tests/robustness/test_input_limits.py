"""Hostile input files: one ``error:`` line naming the file and the problem, exit 2, never a
traceback, a hang or a file's contents in the error."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.cli import main
from hil.errors import ConfigError
from hil.input_files import MAX_INPUT_BYTES, read_input_bytes

HEAD = "scenario: probe\nduration_s: 1\ntimeline:\n  - {at_s: 0.0, selector: D}\n"


def _run_error(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert not (tmp_path / "out").exists()
    return err[0]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        pytest.param(HEAD + "checks: " + "[" * 400 + "]" * 400 + "\n", "nested deeper", id="deep"),
        pytest.param(HEAD.replace("probe", "pro\0be"), "#x0000 is not allowed", id="nul"),
        pytest.param(
            HEAD + "  - {at_s: 0.5, pedal_pct: 5, ramp_s: 1.0e+300}\n", "out of range", id="1e300"
        ),
        pytest.param(
            HEAD + "  - {at_s: 0.5, pedal_pct: 5, ramp_s: 1.0e-300}\n", "out of range", id="1e-300"
        ),
        pytest.param(
            HEAD.replace("duration_s: 1", "duration_s: " + "9" * 400),
            "out of range",
            id="400-digits",
        ),
        pytest.param(HEAD + "seed: " + "9" * 5000 + "\n", "out of range", id="5000-digits"),
        pytest.param(HEAD + "? [a, b]\n: 1\n", "expected a plain value", id="unhashable-key"),
        pytest.param(
            HEAD + "checks:\n  - always: " + "(" * 250 + "speed_kmh" + ")" * 250 + " > 0\n",
            "cannot parse condition",
            id="parentheses",
        ),
        pytest.param(
            HEAD + "checks:\n  - always: " + "-" * 1500 + "speed_kmh > 0\n",
            "nested deeper than",
            id="deep-expression",
        ),
        pytest.param(
            HEAD + "checks:\n  - always: " + "1 + " * 1000 + "1 > 0\n",
            "characters long",
            id="long-expression",
        ),
        pytest.param(
            HEAD + 'checks:\n  - always: "speed_kmh > \\uDCFF"\n',
            "cannot parse condition",
            id="surrogate-expression",
        ),
        pytest.param(HEAD.replace("probe", "p" * 5000), "at most 100 characters", id="long-name"),
        pytest.param(
            HEAD + "signal_map: " + "a/" * 3000 + "x.yaml\n", "File name too long", id="long-path"
        ),
        pytest.param(HEAD + "trace_ms: 2.5\n", "whole number of steps", id="trace-ms"),
    ],
)
def test_a_hostile_scenario_is_one_error_line(
    text: str,
    expected: str,
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    line = _run_error(write_scenario(text), tmp_path, capsys)
    assert expected in line
    assert len(line) < 400


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "directory"])
def test_only_regular_files_are_read(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    if kind == "fifo":
        os.mkfifo(path)  # reading it would block forever
    elif kind == "directory":
        path.mkdir()
    else:
        path = Path("/dev/zero")  # reading it would never end
    line = _run_error(path, tmp_path, capsys)
    assert "not a regular file" in line


@pytest.mark.parametrize("key", ["signal_map", "vehicle"])
def test_a_fifo_named_by_a_scenario_is_refused(
    key: str,
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    os.mkfifo(tmp_path / "pipe.yaml")
    line = _run_error(write_scenario(HEAD + f"{key}: pipe.yaml\n"), tmp_path, capsys)
    assert "is not a regular file" in line


def test_a_fifo_dbc_map_or_calibration_is_refused(tmp_path: Path) -> None:
    from hil.can.codec import BusDatabase
    from hil.signal_map import load_signal_map
    from hil.tcu.calibration import load_calibration
    from hil.tcu.signals import read_tcu_map

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for load in (BusDatabase.load, load_signal_map, load_calibration, read_tcu_map):
        with pytest.raises(ConfigError, match="not a regular file"):
            load(fifo)  # type: ignore[operator]


def test_every_input_file_has_a_size_cap(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(MAX_INPUT_BYTES + 1)  # sparse: no disk used
    with pytest.raises(ConfigError, match="the limit is 16,777,216 bytes"):
        read_input_bytes(big)
    from plant import PlantConfigError, load_vehicle
    from plant.loader import MAX_VEHICLE_BYTES

    with big.open("wb") as f:
        f.truncate(MAX_VEHICLE_BYTES + 1)
    with pytest.raises(PlantConfigError, match="at most"):
        load_vehicle(big)


def test_a_dbc_naming_the_environment_never_prints_it(
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("DCT_HIL_SECRET", "hunter2-do-not-print")
    (tmp_path / "map.yaml").write_text("buses:\n  vehicle: {dbc: /proc/self/environ}\n")
    line = _run_error(write_scenario(HEAD + "signal_map: map.yaml\n"), tmp_path, capsys)
    assert "hunter2" not in line and "PATH=" not in line
    assert "environ" in line


def test_a_file_that_is_not_a_dbc_is_not_quoted(tmp_path: Path) -> None:
    from hil.can.codec import BusDatabase

    secret = tmp_path / "shadow"
    secret.write_text("root:$6$saltsalt$0123456789abcdefghijklmnopqrstuvwxyz:20228:0:99999:7:::\n")
    with pytest.raises(ConfigError) as info:
        BusDatabase.load(secret)
    assert "$6$" not in str(info.value) and "0123" not in str(info.value)
    assert "not a DBC file" in str(info.value)
    # a scenario that is a password file: it lacks the scenario key, and no line is quoted
    with pytest.raises(ConfigError) as info:
        from hil.scenario import load_scenario

        load_scenario(secret)
    assert "$6$" not in str(info.value)


def test_a_dbc_syntax_error_quotes_a_short_excerpt(tmp_path: Path) -> None:
    from hil.can.codec import BusDatabase

    dbc = tmp_path / "x.dbc"
    dbc.write_text('VERSION ""\n\nBU_: A\n\nBO_ 256 BROKEN' + "y" * 300 + " 8 A\n")
    with pytest.raises(ConfigError) as info:
        BusDatabase.load(dbc)
    assert "line 5" in str(info.value)
    assert "y" * 13 not in str(info.value)


def test_error_lines_hold_no_control_characters(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    line = _run_error(write_scenario(HEAD + '"\\e[2J\\e]0;owned\\a": 1\n'), tmp_path, capsys)
    assert "\x1b" not in line and "\x07" not in line
    assert "unknown key" in line


@pytest.mark.parametrize(
    ("loader", "text"),
    [
        ("calibration", "name: x\nname: y\n"),
        ("tcu_map", "version: 1\nversion: 1\n"),
    ],
)
def test_calibration_and_tcu_map_refuse_duplicate_keys(
    loader: str, text: str, tmp_path: Path
) -> None:
    from hil.tcu.calibration import load_calibration
    from hil.tcu.signals import read_tcu_map

    path = tmp_path / "f.yaml"
    path.write_text(text)
    load = load_calibration if loader == "calibration" else read_tcu_map
    duplicate = r"line 2: duplicate key 'version' \(first given on line 1\)"
    expected = "appears twice" if loader == "calibration" else duplicate
    with pytest.raises(ConfigError, match=expected):
        load(path)  # type: ignore[operator]


@pytest.mark.parametrize(
    "text",
    [
        "buses:\n  ? [a, b]\n  : 1\n",
        "a: " + "[" * 500 + "]" * 500 + "\n",
        "a: \0\n",
        "a: " + "9" * 5000 + "\n",
        "a: &x 1\nb: *x\n",
    ],
    ids=["unhashable-key", "deep", "nul", "5000-digits", "alias"],
)
def test_a_hostile_signal_map_is_one_error(text: str, tmp_path: Path) -> None:
    from hil.signal_map import load_signal_map

    path = tmp_path / "map.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_signal_map(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (
            [
                "tcu",
                "--bus",
                "vehicle=virtual:a",
                "--bus",
                "plant=virtual:b",
                "--duration",
                "1e300",
            ],
            "--duration 1e+300",
        ),
        (
            ["tcu", "--sil", "unix:/nonexistent/x.sock", "--connect-timeout", "1e300"],
            "--connect-timeout 1e+300: must be positive seconds (at most 1e9)",
        ),
        (
            [
                "replay",
                "LOG",
                "--bus",
                "vehicle=virtual:a",
                "--bus",
                "plant=virtual:b",
                "--scale",
                "1e300",
            ],
            "--scale 1e+300",
        ),
        (
            [
                "replay",
                "LOG",
                "--bus",
                "vehicle=virtual:a",
                "--bus",
                "plant=virtual:b",
                "--scale",
                "1e-300",
            ],
            "--scale 1e-300",
        ),
    ],
)
def test_huge_and_tiny_command_line_numbers_are_refused(
    argv: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hil.recorder import CanRecorder

    log = tmp_path / "x.blf"
    CanRecorder(log, ["vehicle", "plant"], start_epoch_s=0).close()
    assert main([str(log) if a == "LOG" else a for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err


def test_a_port_out_of_range_names_the_scenario_line(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(HEAD + "buses:\n  plant: udp_multicast:239.74.163.3,port=99999\n")
    line = _run_error(path, tmp_path, capsys)
    assert f"{path}: line 6: buses.plant" in line and "99999" in line


def test_a_scenario_file_is_at_most_4_mib(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hil.scenario.source import MAX_SCENARIO_BYTES

    path = tmp_path / "s.yaml"
    with path.open("wb") as f:
        f.write(HEAD.encode())
        f.truncate(MAX_SCENARIO_BYTES + 1)
    line = _run_error(path, tmp_path, capsys)
    assert "the limit is 4,194,304 bytes" in line
