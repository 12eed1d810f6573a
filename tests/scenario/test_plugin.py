"""The pytest plugin: scenario files become items with named verdicts.

Each test runs pytest in a subprocess on a folder of scenario files, as a user would.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from fnmatch import fnmatch
from pathlib import Path

import pytest

from .conftest import DRIVE

PASSING = (
    "scenario: passing\ndescription: d\nduration_s: 2\ntags: [slow]\n"
    + DRIVE
    + "checks:\n  - {metric: vmax_kmh, at_least: 1}\n"
)
FAILING = (
    "scenario: failing\ndescription: d\nduration_s: 2\n"
    + DRIVE
    + "checks:\n  - {name: impossible top speed, metric: vmax_kmh, at_most: 1}\n"
)
BROKEN = "scenario: broken\nduration_s: -1\n"
NOT_A_SCENARIO = "version: 1\nbuses: {}\n"


class Outcome:
    def __init__(self, proc: subprocess.CompletedProcess[str]) -> None:
        self.ret = proc.returncode
        self.out = proc.stdout + proc.stderr
        self.lines = self.out.splitlines()

    def counts(self) -> dict[str, int]:
        found = re.findall(r"(\d+) (passed|failed|xfailed|xpassed|error|errors)", self.lines[-1])
        return {word: int(n) for n, word in found}

    def expect_lines(self, *patterns: str) -> None:
        """Each pattern matches some line, in order."""
        i = 0
        for pattern in patterns:
            while i < len(self.lines) and not fnmatch(self.lines[i], pattern):
                i += 1
            assert i < len(self.lines), f"no line matches {pattern!r} in:\n{self.out}"
            i += 1


def run_pytest(folder: Path, *args: str) -> Outcome:
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-p",
        "no:cacheprovider",
        "-p",
        "no:benchmark",
        "--rootdir",
        str(folder),
        str(folder),
        *args,
    ]
    return Outcome(
        subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=folder, check=False)
    )


@pytest.fixture
def library(tmp_path: Path) -> Path:
    folder = tmp_path / "lib"
    folder.mkdir()
    for name, text in (
        ("passing", PASSING),
        ("failing", FAILING),
        ("broken", BROKEN),
        ("signal_map", NOT_A_SCENARIO),
    ):
        (folder / f"{name}.yaml").write_text(text, encoding="utf-8")
    return folder


def test_scenarios_are_collected_by_their_top_level_key(library: Path) -> None:
    result = run_pytest(library, "--collect-only", "-q")
    result.expect_lines("broken.yaml::broken", "failing.yaml::failing", "passing.yaml::passing")
    assert "signal_map" not in result.out


def test_verdicts_name_the_failed_checks_and_keep_run_folders(library: Path) -> None:
    out = library.parent / "runs"
    junit = library.parent / "junit.xml"
    result = run_pytest(library, f"--hil-out={out}", f"--junitxml={junit}")
    assert result.counts() == {"passed": 1, "failed": 2}, result.out
    result.expect_lines(
        "*error: *broken.yaml: line 2: duration_s: must be greater than 0*",
        "*check 'impossible top speed' failed: value * km/h, limit <= 1 km/h*",
    )
    assert json.loads((out / "passing" / "summary.json").read_text())["passed"] is True
    assert json.loads((out / "failing" / "summary.json").read_text())["passed"] is False
    assert not (out / "broken").exists()
    props = {
        case.get("name"): {p.get("name"): p.get("value") for p in case.iter("property")}
        for case in ET.parse(junit).getroot().iter("testcase")
    }
    assert props["passing"]["run_folder"] == str(out / "passing")
    # run folders inside the tree are not collected again; a second session replaces them
    (library / "runs").symlink_to(out, target_is_directory=True)
    again = run_pytest(library, f"--hil-out={out}", "-k", "passing")
    assert again.counts() == {"passed": 1}, again.out


def test_tags_become_markers(library: Path) -> None:
    result = run_pytest(library, "-m", "not slow", "--collect-only", "-q")
    assert "passing" not in result.out and "failing.yaml::failing" in result.out


def test_bus_and_tcu_options_reach_the_run(library: Path) -> None:
    result = run_pytest(library, "-k", "passing", "--hil-bus", "vehicle=nonsense")
    assert result.counts() == {"failed": 1}, result.out
    result.expect_lines("*error: bus spec 'vehicle=nonsense'*")
    result = run_pytest(library, "-k", "passing", "--hil-tcu", "bogus")
    assert result.ret == 4  # usage error: the choices are reference and external


def test_a_known_failure_is_a_strict_xfail(tmp_path: Path) -> None:
    (tmp_path / "known.yaml").write_text("xfail: TCU bug 1\n" + FAILING.replace("failing", "k"))
    (tmp_path / "fixed.yaml").write_text("xfail: TCU bug 2\n" + PASSING.replace("passing", "f"))
    result = run_pytest(tmp_path)
    assert result.counts() == {"failed": 1, "xfailed": 1}, result.out  # XPASS(strict) fails
    result.expect_lines("*[[]XPASS(strict)[]] TCU bug 2*")


def test_the_library_runs_in_parallel_workers(library: Path) -> None:
    result = run_pytest(library, "-n", "2")
    assert result.counts() == {"passed": 1, "failed": 2}, result.out
    result.expect_lines("*2 workers*")
