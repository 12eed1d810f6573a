"""The C example TCU as an FMI 3.0 + FMI-LS-BUS FMU (``make -C examples/c_tcu fmu``): it passes
launch_and_shift with a can.blf byte-identical to the same firmware in lock-step over the
socket protocol, and reruns are byte-identical."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
C_TCU = ROOT / "examples" / "c_tcu"
LAUNCH = str(ROOT / "scenarios" / "launch_and_shift.yaml")
DESCRIPTION = ["--tcu-description", str(C_TCU / "tcu_description.yaml")]


@pytest.fixture(scope="module")
def tcu_builds(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """``make -C examples/c_tcu fmu`` (into a folder of this test's: test workers build side
    by side) and the same firmware's lock-step binary."""
    if shutil.which("make") is None or shutil.which("cc") is None:
        pytest.skip("no make/cc on this machine")
    pytest.importorskip("fmpy")
    out = tmp_path_factory.mktemp("c_tcu")
    fmu = out / "tcu.fmu"
    built = subprocess.run(
        [
            "make",
            "-s",
            "-C",
            str(C_TCU),
            "fmu",
            f"PYTHON={sys.executable}",
            f"FMU_OUT={fmu}",
            f"FMU_BUILD={out / 'build'}",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert built.returncode == 0, built.stderr
    binary = out / "tcu"
    sources = ["tcu.c", "tcu_ctrl.c", "uds.c", "sil_client.c"]
    compiled = subprocess.run(
        ["cc", "-std=c99", "-O2", "-o", str(binary), *(str(C_TCU / f) for f in sources), "-lm"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert compiled.returncode == 0, compiled.stderr
    return binary, fmu


def test_the_fmu_is_valid_for_fmpy(tcu_builds: tuple[Path, Path]) -> None:
    from fmpy.validation import validate_fmu

    _, fmu = tcu_builds
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as zf:
        assert "binaries/x86_64-linux/tcu.so" in zf.namelist()


def test_launch_and_shift_as_an_fmu_is_byte_identical_to_lock_step(
    tcu_builds: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    binary, fmu = tcu_builds
    a, b, ls = tmp_path / "fmu_a", tmp_path / "fmu_b", tmp_path / "lockstep"
    run = ["run", LAUNCH, "--tcu", f"fmu:{fmu}", "--no-plots", *DESCRIPTION]
    assert main([*run, "--out", str(a)]) == 0
    assert main([*run, "--out", str(b)]) == 0
    sock = Path(tempfile.mkdtemp(prefix="fmi-", dir="/tmp")) / "tcu.sock"
    tcu = subprocess.Popen(
        [str(binary), "--sil", f"unix:{sock}"], stderr=subprocess.PIPE, text=True
    )
    try:
        argv = ["run", LAUNCH, "--tcu", "external", "--sil", f"unix:{sock}", *DESCRIPTION]
        assert main([*argv, "--out", str(ls), "--no-plots"]) == 0
        _, err = tcu.communicate(timeout=60)
    finally:
        if tcu.poll() is None:
            tcu.kill()
            tcu.communicate()
        shutil.rmtree(sock.parent, ignore_errors=True)
    assert tcu.returncode == 0, err
    capsys.readouterr()
    assert (a / "can.blf").read_bytes() == (ls / "can.blf").read_bytes()
    assert (a / "can.blf").read_bytes() == (b / "can.blf").read_bytes()
    assert (a / "trace.csv").read_bytes() == (ls / "trace.csv").read_bytes()
    summary = json.loads((a / "summary.json").read_text())
    assert summary["passed"] is True
    from hil.scenario import load_scenario

    assert len(summary["checks"]) == len(load_scenario(LAUNCH).checks)
    assert all(c["passed"] is True for c in summary["checks"])  # none not applicable
    assert summary["tcu"]["type"] == "fmu" and summary["tcu"]["fmu"] == "tcu.fmu"
    assert tcu.args[0] == str(binary)
    (node,) = summary["timing"]["fmu"]
    assert node["role"] == "tcu" and node["communication_step_ms"] == 10.0
    assert node["communication_points"] == 1000
    assert [t["terminal"] for t in node["terminals"]] == ["vehicle", "plant"]
    assert [s["from"] for s in summary["metrics"]["shifts"]] == [1, 2]


def test_a_tcu_fmu_whose_terminals_match_no_bus(
    tcu_builds: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, fmu = tcu_builds
    bad = tmp_path / "renamed.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename.endswith("terminalsAndIcons.xml"):
                data = data.replace(b'name="plant"', b'name="io"')
            dst.writestr(item, data)
    out = tmp_path / "run"
    assert main(["run", LAUNCH, "--tcu", f"fmu:{bad}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and "Bus Terminal 'io' matches no bus" in err[-1]
    assert "renamed.fmu" in err[-1] and not out.exists()


def test_the_pytest_plugin_takes_a_tcu_fmu(tcu_builds: tuple[Path, Path], tmp_path: Path) -> None:
    # pytest --hil-tcu fmu:PATH runs the scenario library against the FMU
    _, fmu = tcu_builds
    library = tmp_path / "lib"
    library.mkdir()
    (library / "launch_and_shift.yaml").write_text(Path(LAUNCH).read_text())
    cmd = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--rootdir", str(library)]
    cmd += [str(library), "--hil-tcu", f"fmu:{fmu}", "--hil-out", str(tmp_path / "runs"), "-q"]
    cmd += ["--hil-tcu-description", str(C_TCU / "tcu_description.yaml")]
    done = subprocess.run(
        cmd, capture_output=True, text=True, timeout=300, cwd=library, check=False
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 passed" in done.stdout
    summary = json.loads((tmp_path / "runs" / "launch_and_shift" / "summary.json").read_text())
    assert summary["tcu"]["type"] == "fmu"
