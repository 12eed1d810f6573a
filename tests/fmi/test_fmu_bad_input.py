"""Bad FMUs and bad FMU options: one ``error:`` line naming the file, exit 2, no run folder;
an FMU that fails mid-run: exit 2, one line, the run folder kept and marked."""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = str(ROOT / "scenarios" / "launch_and_shift.yaml")
CAN_MIME = "application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;"


def _rewrite(
    fmu: Path,
    out: Path,
    *,
    edit: dict[str, tuple[str, str]] | None = None,
    drop: tuple[str, ...] = (),
    add: dict[str, str] | None = None,
) -> Path:
    """A copy of ``fmu`` with members' text replaced, members dropped or added."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            if any(item.filename.startswith(d) for d in drop):
                continue
            data = src.read(item.filename)
            if edit and item.filename in edit:
                old, new = edit[item.filename]
                text = data.decode()
                assert old in text, (item.filename, old)
                data = text.replace(old, new).encode()
            dst.writestr(item, data)
        for name, text in (add or {}).items():
            dst.writestr(name, text)
    return out


def _expect_error(argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and expected in err[0], err
    return err[0]


MD = "modelDescription.xml"
TI = "terminalsAndIcons/terminalsAndIcons.xml"
CASES: dict[str, tuple[dict[str, object], str]] = {
    "no_description": ({"drop": (MD,)}, "not an FMU (no modelDescription.xml"),
    "rejected": (
        {"edit": {MD: ("<ModelVariables>", "<ModelVariables><Nonsense/>")}},
        "FMPy rejects",
    ),
    "broken_xml": ({"edit": {MD: ("</fmiModelDescription>", "")}}, "FMPy rejects"),
    "no_cosimulation": (
        {"edit": {MD: ("<CoSimulation modelIdentifier", "<ModelExchange modelIdentifier")}},
        "no co-simulation interface",
    ),
    "not_can": (
        {"edit": {MD: (CAN_MIME, "application/org.fmi-standard.fmi-ls-bus.lin")}},
        "is not a CAN terminal",
    ),
    "no_binary": ({"drop": ("binaries/",)}, "no binary for this platform"),
    "no_terminal": ({"drop": (TI,)}, "no FMI-LS-BUS Bus Terminal"),
    "missing_variable": (
        {"edit": {TI: ('variableName="CanChannel.Rx_Data"', 'variableName="CanChannel.Nope"')}},
        "'CanChannel.Nope', not a variable of the FMU",
    ),
    "wrong_type": (
        {"edit": {TI: ('variableName="CanChannel.Rx_Data"', 'variableName="BusNotifications"')}},
        "is Boolean, not Binary",
    ),
    "wrong_causality": (
        {
            "edit": {
                TI: (
                    'variableName="CanChannel.Rx_Data" memberName',
                    'variableName="CanChannel.Tx_Data" memberName',
                )
            }
        },
        "has causality 'output', not 'input'",
    ),
    # a member written outside the extraction folder (FMPy raised a bare Exception: traceback)
    "member_absolute": ({"add": {"/tmp/dct-hil-evil.txt": "x"}}, "leaves the FMU's folder"),
    "member_climbs": ({"add": {"resources/../../evil.txt": "x"}}, "leaves the FMU's folder"),
    "not_fmi3": (
        {"edit": {MD: ('fmiVersion="3.0"', 'fmiVersion="2.0"')}},
        "FMPy rejects",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_bad_fmu_is_one_line_and_no_run_folder(
    case: str,
    node_fmu: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    kwargs, expected = CASES[case]
    bad = _rewrite(node_fmu(), tmp_path / f"{case}.fmu", **kwargs)  # type: ignore[arg-type]
    out = tmp_path / "run"
    line = _expect_error(
        ["run", SCENARIO, "--out", str(out), "--fmu", f"vehicle={bad}"], expected, capsys
    )
    assert f"{case}.fmu" in line
    assert not out.exists()
    assert not list(tmp_path.glob(".run.tmp-*"))


def test_not_an_fmu_at_all(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("fmpy")
    text = tmp_path / "notes.fmu"
    text.write_text("not a zip\n")
    out = tmp_path / "run"
    _expect_error(
        ["run", SCENARIO, "--out", str(out), "--fmu", f"vehicle={text}"],
        "notes.fmu: not an FMU (not a zip archive)",
        capsys,
    )
    _expect_error(
        ["run", SCENARIO, "--out", str(out), "--fmu", f"vehicle={tmp_path / 'none.fmu'}"],
        "no such FMU file",
        capsys,
    )
    assert not out.exists()


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_an_fmu_that_is_no_regular_file_is_refused_unread(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A FIFO would block the zip reader; it was "no such FMU file"."""
    import os

    fmu = tmp_path / "t.fmu"
    if kind == "fifo":
        os.mkfifo(fmu)
    else:
        fmu.symlink_to("/dev/zero")
    what = "a FIFO" if kind == "fifo" else "a character device"
    out = tmp_path / "run"
    _expect_error(
        ["run", SCENARIO, "--out", str(out), "--plant-fmu", str(fmu)],
        f"t.fmu: cannot read the plant FMU: {what}, not a regular file",
        capsys,
    )
    assert not out.exists()


def test_sources_that_do_not_compile(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = node_fmu("src", source_only=True)
    bad = _rewrite(
        src,
        tmp_path / "bad_src.fmu",
        edit={"sources/can_node.c": ("#include <math.h>", "#error broken on purpose")},
    )
    _expect_error(
        ["run", SCENARIO, "--out", str(tmp_path / "r"), "--fmu", f"vehicle={bad}"],
        "its sources do not compile",
        capsys,
    )


@pytest.mark.parametrize(
    ("option", "expected"),
    [
        ("gearbox=x.fmu", "no bus named 'gearbox'"),
        ("vehicle", "expected BUS=PATH"),
        ("=x.fmu", "expected BUS=PATH"),
    ],
)
def test_bad_fmu_options(
    option: str,
    expected: str,
    node_fmu: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    _expect_error(
        ["run", SCENARIO, "--out", str(tmp_path / "r"), "--fmu", option], expected, capsys
    )


def test_fmus_run_in_virtual_time_only(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [
        "run",
        SCENARIO,
        "--out",
        str(tmp_path / "r"),
        "--fmu",
        f"vehicle={node_fmu()}",
        "--realtime",
    ]
    _expect_error(argv, "FMUs run in virtual time", capsys)


@pytest.mark.parametrize(("status", "label"), [("fmi3Error", "error"), ("fmi3Discard", "discard")])
def test_an_fmu_failing_mid_run_ends_it_with_the_folder_kept(
    status: str,
    label: str,
    node_fmu: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    fmu = node_fmu("fail", defines=["FAIL_AT=2.0", f"FAIL_STATUS={status}"])
    out = tmp_path / "run"
    line = _expect_error(
        ["run", SCENARIO, "--out", str(out), "--no-plots", "--fmu", f"vehicle={fmu}"],
        f"fmi3DoStep returned {label} at t = 2.000 s (failing at t = 2.000 s as built",
        capsys,
    )
    assert "run folder kept" in line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False
    assert "fmi3DoStep returned" in summary["timing"]["aborted"]
    assert summary["timing"]["aborted_at_s"] == 2.0
    assert (out / "can.blf").is_file()


def test_an_fmu_that_crashes_ends_the_run_with_the_folder_kept(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # each LS-BUS FMU runs in a worker process: its segmentation fault is an end of file here
    fmu = node_fmu("crash", defines=["CRASH_AT=2.0"])
    out = tmp_path / "run"
    line = _expect_error(
        ["run", SCENARIO, "--out", str(out), "--no-plots", "--fmu", f"vehicle={fmu}"],
        "FMU crash.fmu crashed at t = 2.000 s (SIGSEGV); run folder kept",
        capsys,
    )
    assert str(out) in line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] is False and summary["timing"]["aborted_at_s"] == 2.0
    assert "crashed" in summary["timing"]["aborted"]


def test_in_process_fmus_give_the_same_run(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu("echo", defines=["ECHO"])
    a, b = tmp_path / "worker", tmp_path / "in_process"
    base = ["run", SCENARIO, "--no-plots", "--fmu", f"vehicle={fmu}"]
    assert main([*base, "--out", str(a)]) == 0
    assert main([*base, "--out", str(b), "--fmu-in-process"]) == 0
    capsys.readouterr()
    assert (a / "can.blf").read_bytes() == (b / "can.blf").read_bytes()
