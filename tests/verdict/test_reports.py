"""Reports worth looking at (issue 13, points 5 and 6): summary.json says what ran against
what, the plots are titled with the verdict and shade what went wrong, and
``pytest scenarios/ --html FILE`` writes one self-contained report."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from hil.scenario.loader import load_scenario
from hil.scenario.reports import plot_info
from hil.scenario.runner import run_scenario

SCENARIO = """\
scenario: short
duration_s: 1.5
seed: 7
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
faults:
  - {can: stop, message: TCU_STATUS, start_s: 1.0, duration_s: 0.2, label: status lost}
checks:
  - {name: never fast, never: speed_kmh > 100}
  - {name: impossible, eventually: speed_kmh > 100}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    folder = tmp_path_factory.mktemp("reports")
    path = folder / "short.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    result = run_scenario(load_scenario(path), folder / "run")
    return path, result


def test_summary_says_what_ran_against_what(run: tuple[Path, object]) -> None:
    path, result = run
    folder = result.folder  # type: ignore[attr-defined]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["seed"] == 7
    assert summary["tcu"]["type"] == "reference" and summary["tcu"]["name"]
    assert summary["tcu"]["version"] == summary["dct_hil_version"] != ""
    assert summary["tcu"]["calibration"] == "paper_dsg"
    assert summary["scenario_path"] == str(path)
    assert summary["scenario_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert set(summary["buses"]) == {"vehicle", "plant"}
    assert all(spec.startswith(f"{n}=virtual:") for n, spec in summary["buses"].items())
    # the contract keys stay
    assert {"scenario", "passed", "metrics", "checks", "timing", "frames"} <= set(summary)


def test_the_plots_name_the_verdict_and_shade_faults_and_invalid_periods(
    run: tuple[Path, object],
) -> None:
    _, result = run
    info = plot_info(result)  # type: ignore[arg-type]
    assert info.verdict == "FAILED" and "impossible" in info.failed
    assert "FAILED" in info.title() and "impossible" in info.title()
    assert info.fault_windows == ((1.0, 1.2, "status lost"),)
    assert [m for *_, m in info.invalid_periods] == ["TCU_STATUS"]  # expected, still shaded
    folder = result.folder  # type: ignore[attr-defined]
    for png in ("vehicle.png", "driveline.png"):
        assert (folder / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pytest_html_writes_one_self_contained_report(tmp_path: Path) -> None:
    (tmp_path / "short.yaml").write_text(SCENARIO, encoding="utf-8")
    report = tmp_path / "out" / "report.html"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", str(tmp_path / "short.yaml"), "--html", str(report),
         "-q", "-p", "no:cacheprovider", "--basetemp", str(tmp_path / "base")],
        capture_output=True, text=True, cwd=tmp_path, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stdout + proc.stderr  # the scenario fails a check
    assert sorted(p.name for p in report.parent.iterdir()) == ["report.html"]  # no assets
    html = report.read_text(encoding="utf-8")
    assert html.count("data:image/png;base64") >= 2  # vehicle and driveline plots inline
    for text in ("short: FAILED", "impossible", "never fast", "TCU_STATUS"):
        assert text in html, text
