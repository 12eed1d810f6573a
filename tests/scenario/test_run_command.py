"""``hil run``: exit codes, the run folder contract, determinism, no half-written folders."""

from __future__ import annotations

import io
import json
import struct
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import can
import pytest

from hil.cli import main
from hil.commands.run import ProgressLine
from hil.resources import scenarios_dir

from .conftest import BAD_DIR, DRIVE

BAD = sorted(BAD_DIR.glob("*.yaml"))


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.stem)
def test_bad_input_gives_exit_2_one_line_and_no_folder(
    path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    expected = path.read_text(encoding="utf-8").splitlines()[0].removeprefix("# expect: ")
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"error: {path}: line ")
    assert expected in lines[0]
    assert captured.out == ""
    assert not out.exists() and leftovers(tmp_path) == []


def test_there_are_at_least_fifteen_bad_files() -> None:
    assert len(BAD) >= 15


def test_a_bus_that_cannot_open_leaves_nothing(
    tmp_path: Path, write_scenario: Callable[..., Path], capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario("scenario: s\nduration_s: 1\n")
    out = tmp_path / "new" / "runs" / "run"
    rc = main(["run", str(path), "--out", str(out), "--bus", "vehicle=socketcan:nosuchcan9"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 2 and len(err) == 1 and "nosuchcan9" in err[0]
    assert not (tmp_path / "new").exists() and leftovers(tmp_path) == []


def test_existing_out_folder_is_refused(
    tmp_path: Path, write_scenario: Callable[..., Path]
) -> None:
    path = write_scenario("scenario: s\nduration_s: 1\n")
    (tmp_path / "run").mkdir()
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 2


SHORT = (
    "scenario: short\ndescription: d\nduration_s: 3\n"
    + DRIVE
    + """\
checks:
  - {metric: vmax_kmh, at_least: 5}
  - {name: no tie-up, never: clutch1_locked and clutch2_locked and shaft1_gear != shaft2_gear}
"""
)


def test_a_passing_run_writes_the_whole_folder(
    tmp_path: Path, write_scenario: Callable[..., Path], capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(SHORT)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out)]) == 0
    screen = capsys.readouterr().out
    assert "scenario short: PASSED" in screen and f"run folder: {out}" in screen
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [
            "summary.json",
            "can.blf",
            "trace.csv",
            "junit.xml",
            "events.csv",
            "scenario.yaml",
            "vehicle.png",
            "driveline.png",
            "shifts.png",  # one zoomed panel per shift (issue 13)
        ]
    )
    summary = json.loads((out / "summary.json").read_text())
    # the contract keys are all there (issue 13 adds keys, never removes or renames one)
    assert set(summary) >= {"scenario", "passed", "metrics", "checks", "timing", "frames"}
    assert summary["scenario"] == "short" and summary["passed"] is True
    for key in (
        "t_0_100_kmh_s",
        "t_0_400_m_s",
        "t_0_1000_m_s",
        "vmax_kmh",
        "peak_accel_mps2",
        "shifts",
    ):
        assert key in summary["metrics"]
    assert all(
        set(s) >= {"from", "to", "start_s", "duration_s", "speed_kmh"}
        for s in summary["metrics"]["shifts"]
    )
    keys = {"name", "passed", "value", "limit", "status", "reason"}
    assert [set(c) for c in summary["checks"]] == [keys] * 2
    timing = summary["timing"]
    assert timing["mode"] == "virtual" and timing["sim_time_s"] == 3.0
    # the factor is simulated over wall time (how much faster than real time is a benchmark's
    # figure, not a test's: a loaded runner may take longer than the 3 s simulated)
    assert timing["wall_time_s"] > 0
    assert timing["realtime_factor"] == pytest.approx(3.0 / timing["wall_time_s"], rel=0.02)
    assert set(summary["frames"]) == {"vehicle", "plant"}
    # the CAN log holds every logged frame, readable by python-can
    logged = sum(c["logged"] for c in summary["frames"].values())
    with can.BLFReader(str(out / "can.blf")) as reader:
        frames = list(reader)
    assert len(frames) == logged > 0
    assert {f.channel for f in frames} == {0, 1}
    # JUnit: one testcase per check, and the supervision verdict (issue 13)
    suite = ET.parse(out / "junit.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("tests") == "3" and suite.get("failures") == "0"
    assert [c.get("name") for c in suite.iter("testcase")][-1] == "supervision"
    header = (out / "trace.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "speed_kmh", "vehicle_accel_mps2"]
    assert {"tcu_gear_target", "clutch1_pressure_bar", "faults_active"} <= set(header)
    for png in ("vehicle.png", "driveline.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        width, height = struct.unpack(">II", (out / png).read_bytes()[16:24])
        assert width > 500 and height > 500


def test_a_failing_check_gives_exit_1_and_is_named(
    tmp_path: Path, write_scenario: Callable[..., Path], capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(
        "scenario: fails\nduration_s: 2\n"
        + DRIVE
        + "checks:\n  - {name: impossible top speed, metric: vmax_kmh, at_most: 1}\n"
        + "  - {name: fine, metric: vmax_kmh, at_least: 1}\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 1
    screen = capsys.readouterr().out
    assert "scenario fails: FAILED" in screen
    assert "FAIL  impossible top speed" in screen and "PASS  fine" in screen
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert [c["passed"] for c in summary["checks"]] == [False, True]
    failures = ET.parse(out / "junit.xml").getroot().iter("failure")
    assert [f.get("message", "").split(":")[0] for f in failures] == ["impossible top speed"]


def test_two_virtual_runs_are_byte_identical(
    tmp_path: Path, write_scenario: Callable[..., Path]
) -> None:
    path = write_scenario(
        "scenario: twice\nduration_s: 3\nseed: 4\n"
        + DRIVE
        + "faults:\n  - {can: drop, message: ENG_2, probability: 0.3, start_s: 1}\n"
        + "  - {sensor: noise, quantity: engine_speed_rpm, sigma: 30, start_s: 1}\n"
        + "checks:\n  - {metric: vmax_kmh, at_least: 1}\n"
    )
    runs = [tmp_path / "a", tmp_path / "b"]
    for out in runs:
        assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 0
    a, b = runs
    assert (a / "can.blf").read_bytes() == (b / "can.blf").read_bytes()
    assert (a / "trace.csv").read_bytes() == (b / "trace.csv").read_bytes()
    sa, sb = (json.loads((r / "summary.json").read_text()) for r in runs)
    assert sa["metrics"] == sb["metrics"] and sa["checks"] == sb["checks"]
    assert sa["frames"] == sb["frames"]
    # another seed changes what the random faults did
    other = tmp_path / "c"
    assert main(["run", str(path), "--out", str(other), "--no-plots", "--seed", "5"]) == 0
    assert (other / "can.blf").read_bytes() != (a / "can.blf").read_bytes()


def test_a_crash_while_writing_leaves_no_folder(
    tmp_path: Path, write_scenario: Callable[..., Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    import hil.scenario.reports as reports

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(reports, "write_junit", broken)
    path = write_scenario("scenario: s\nduration_s: 1\n")
    out = tmp_path / "run"
    with pytest.raises(RuntimeError, match="disk on fire"):
        main(["run", str(path), "--out", str(out)])
    assert not out.exists() and leftovers(tmp_path) == []


def test_paper_table3_passes_and_repeats_byte_for_byte(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = Path(scenarios_dir()) / "paper_table3.yaml"
    first, second = tmp_path / "table3", tmp_path / "again"
    rc = main(["run", str(path), "--out", str(first)])
    screen = capsys.readouterr().out
    assert rc == 0, screen
    assert main(["run", str(path), "--out", str(second), "--no-plots"]) == 0
    summaries = [json.loads((d / "summary.json").read_text()) for d in (first, second)]
    assert summaries[0]["metrics"] == summaries[1]["metrics"]
    assert (first / "can.blf").read_bytes() == (second / "can.blf").read_bytes()
    shifts = [(s["from"], s["to"]) for s in summaries[0]["metrics"]["shifts"]]
    assert shifts == [(1, 2), (2, 3), (3, 4), (4, 5), (5, 6)]


def _reference_tcu_outside_the_bench(specs: dict[str, str]) -> tuple[Any, list[can.BusABC]]:
    """The reference TCU on bus objects of its own: to the bench, an external TCU."""
    from hil.can.channels import open_bus, parse_bus_spec
    from hil.resources import dbc_dir
    from hil.tcu.calibration import load_calibration
    from hil.tcu.node import TcuNode

    buses = {n: open_bus(parse_bus_spec(f"{n}={s}")) for n, s in specs.items()}
    node = TcuNode(
        buses,
        vehicle_dbc=dbc_dir() / "vehicle.dbc",
        plant_dbc=dbc_dir() / "plant_io.dbc",
        calibration=load_calibration(),
    )
    return node, list(buses.values())


def test_external_tcu_runs_in_real_time(
    tmp_path: Path,
    write_scenario: Callable[..., Path],
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # ``--tcu external`` on virtual buses runs in real time: the bench starts no TCU and waits
    # for one on the buses.  The wall clock is scripted (tests/scripted_time.py) and the
    # external TCU runs while the bench sleeps, as a process of its own would: the run is the
    # same every time, whatever the machine's load (the real-time run across processes on a
    # real machine is benchmarks/bench_cross_process.py).
    from hil.clock import RealTimeClock
    from hil.scenario import runner
    from tests.scripted_time import ScriptedTime

    tag = uuid.uuid4().hex[:8]
    specs = {"vehicle": f"virtual:ext-veh-{tag}", "plant": f"virtual:ext-plant-{tag}"}
    path = write_scenario(
        "scenario: ext\nduration_s: 1.5\ntcu: {type: external, startup_timeout_s: 1.0}\n"
        + DRIVE.replace("1.0, pedal_pct: 40", "1.0, pedal_pct: 20")
        + "checks:\n  - {eventually: tcu_state == 1, within_ms: 1000}\n"
    )
    tcu, tcu_buses = _reference_tcu_outside_the_bench(specs)
    wall = ScriptedTime(overshoot_ns=60_000, meanwhile=(lambda: tcu.next_poll_ns, tcu.poll))
    clocks: list[RealTimeClock] = []

    def scripted_clock() -> RealTimeClock:
        clocks.append(RealTimeClock(clock_ns=wall.clock_ns, sleep=wall.sleep, timer_slack_ns=None))
        return clocks[-1]

    monkeypatch.setattr(runner, "RealTimeClock", scripted_clock)
    try:
        args = ["run", str(path), "--out", str(tmp_path / "run"), "--no-plots"]
        for name, spec in specs.items():
            args += ["--bus", f"{name}={spec}"]
        rc = main(args)
    finally:
        for bus in tcu_buses:
            bus.shutdown()
    assert rc == 0, capsys.readouterr().out
    assert clocks and wall.sleeps > 1000  # the bench waited on the scripted clock
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    timing = summary["timing"]
    assert timing["mode"] == "realtime" and timing["sim_time_s"] == 1.5
    assert {"lateness_p50_us", "lateness_p99_us", "lateness_max_us", "overruns"} <= set(timing)
    assert timing["overruns"] == 0
    # the external TCU drove the plant bus and no frame of it was refused or missed
    assert summary["frames"]["plant"]["received"] > 0
    assert all(c["rejected"] == 0 for c in summary["frames"].values())
    assert summary["passed"]  # the check, and no invalid period of a TCU message
    # the TCU kept its 10 ms cycle to the frame: the scripted wall clock has no stall
    plant = {m["name"]: m for m in summary["frames"]["plant"]["bus"]["messages"]}
    assert plant["TCU_CLUTCH_CMD"]["count"] == 150 == tcu.cycles
    assert plant["TCU_CLUTCH_CMD"]["cycle_ms_max"] == 10.0


def test_an_external_tcu_that_never_answers_is_bad_input(
    tmp_path: Path, write_scenario: Callable[..., Path], capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(
        "scenario: s\nduration_s: 2\ntcu: {type: external, startup_timeout_s: 0.3}\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "the TCU sent no valid TCU_ENG_REQ on bus 'vehicle'" in err[0]
    assert not out.exists() and leftovers(tmp_path) == []


def test_progress_line_on_a_pipe_and_on_a_terminal() -> None:
    now = {"t": 0.0}
    pipe = io.StringIO()
    line = ProgressLine(pipe, every_s=5.0, clock=lambda: now["t"])
    for t in (1.0, 4.0, 5.5, 7.0, 10.6):
        now["t"] = t
        line(t * 10, 100.0)
    assert pipe.getvalue().splitlines() == [
        "  55.0 / 100.0 s simulated, x10.0 real time",
        " 106.0 / 100.0 s simulated, x10.0 real time",
    ]

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Tty()
    line = ProgressLine(tty, clock=lambda: now["t"])
    now["t"] += 1.0
    line(3.0, 10.0)
    line.clear()
    assert tty.getvalue().startswith("\r   3.0 / 10.0 s simulated") and tty.getvalue().endswith(
        "\r"
    )
