"""``hil campaign``: exit codes, bad input, and a scheduler and worker started as separate
processes (``dask scheduler`` / ``dask worker`` on loopback)."""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hil.cli import main

from .conftest import GRID

_PASSING = GRID.replace("values: [0, 25]", "values: [0]").replace(
    "values: [10, 60]", "values: [60]"
)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_exit_0_when_every_variant_passed(
    write_campaign: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = main(
        [
            "campaign",
            str(write_campaign(_PASSING)),
            "--workers",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    assert "campaign pedal_grade: PASSED  (1 variants: 1 passed" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == [
        ".hil-campaign",
        "campaign.yaml",
        "report.html",
        "results.csv",
        "runs",
    ]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--workers", "0"], "error: --workers 0: must be at least 1"),
        (["--budget", "0"], "error: --budget 0: must be at least 1"),
        (
            ["--budget", "1000000000"],
            "error: --budget 1000000000: must be 1 to 1,000,000 variants\n",
        ),
        (["--workers", "1", "--scheduler", "tcp://127.0.0.1:9"], "error: --workers sets"),
        (["--scheduler", "tcp://127.0.0.1:9"], "error: --scheduler tcp://127.0.0.1:9: cannot"),
    ],
)
def test_bad_options_exit_2_with_one_line_and_no_folder(
    write_campaign: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    message: str,
) -> None:
    out = tmp_path / "out"
    code = main(["campaign", str(write_campaign()), "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith(message), err
    assert err.count("\n") == 1
    assert not out.exists()


def test_out_dot_in_a_folder_of_the_users_files_changes_nothing(
    campaign_dir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # the user's folder: the campaign file itself is campaign.yaml (equal to what a campaign
    # folder holds), beside a report.html and a runs/v0000 of their own
    (campaign_dir / "campaign.yaml").write_text(_PASSING, encoding="utf-8")
    (campaign_dir / "report.html").write_text("my report", encoding="utf-8")
    (campaign_dir / "runs" / "v0000").mkdir(parents=True)
    (campaign_dir / "runs" / "v0000" / "keep.txt").write_text("keep me", encoding="utf-8")
    before = {
        p.relative_to(campaign_dir): p.read_bytes() if p.is_file() else None
        for p in campaign_dir.rglob("*")
    }
    monkeypatch.chdir(campaign_dir)
    code = main(["campaign", "campaign.yaml", "--out", ".", "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert err == (
        "error: .: exists and is not a campaign folder (a campaign writes only into a folder "
        "it creates or one of its own earlier runs); choose another --out\n"
    )
    after = {
        p.relative_to(campaign_dir): p.read_bytes() if p.is_file() else None
        for p in campaign_dir.rglob("*")
    }
    assert after == before  # nothing written, replaced or deleted


def test_a_campaign_resumes_only_into_its_own_folder(
    write_campaign: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_campaign(_PASSING)
    out = tmp_path / "out"
    argv = ["campaign", str(path), "--workers", "1", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    assert (out / ".hil-campaign").read_text().startswith("dct-hil campaign folder; ")
    assert main(argv) == 0  # its own folder: resumed
    assert "1 resumed" in capsys.readouterr().out
    (out / ".hil-campaign").unlink()  # campaign.yaml alone does not make a folder the campaign's
    assert main(argv) == 2
    assert "is not a campaign folder" in capsys.readouterr().err


def test_a_bad_campaign_file_exits_2_without_a_folder(
    write_campaign: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_campaign(GRID.replace("road.grade_pct", "road.grade"))
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        f"error: {path}: line 11: parameters.grade.values: the value 0 makes "
        "an invalid scenario: variant scenario.yaml: line"
    )
    assert "unknown key 'grade'" in err
    assert not out.exists()


@pytest.fixture
def dask_processes(tmp_path: Path) -> Iterator[str]:
    """``dask scheduler`` and one ``dask worker`` as separate processes on 127.0.0.1; the
    scheduler's address is read from its log line ``Scheduler at: tcp://...``."""
    dask = shutil.which("dask", path=os.path.dirname(sys.executable)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    env = _env()
    env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = "1"
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    procs: list[subprocess.Popen[str]] = []
    drains: list[threading.Thread] = []

    def start(argv: list[str], log: Path) -> subprocess.Popen[str]:
        proc = subprocess.Popen(
            argv,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            cwd=tmp_path,
        )
        procs.append(proc)
        return proc

    def drain(proc: subprocess.Popen[str], log: Path) -> None:
        assert proc.stderr is not None
        with log.open("a", encoding="utf-8") as f:
            for line in proc.stderr:
                f.write(line)

    try:
        scheduler = start(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
            tmp_path / "scheduler.log",
        )
        assert scheduler.stderr is not None
        address = ""
        for line in scheduler.stderr:  # ends at EOF if the scheduler dies
            match = re.search(r"Scheduler at:\s+(tcp://\S+)", line)
            if match:
                address = match.group(1)
                break
        if not address:
            pytest.fail("dask scheduler did not start")
        worker = start(
            [
                dask,
                "worker",
                address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
                "--host",
                "127.0.0.1",
                "--memory-limit",
                "0",
            ],
            tmp_path / "worker.log",
        )
        for proc, name in ((scheduler, "scheduler.log"), (worker, "worker.log")):
            thread = threading.Thread(target=drain, args=(proc, tmp_path / name), daemon=True)
            thread.start()
            drains.append(thread)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
        for thread in drains:
            thread.join(timeout=10)


def test_campaign_on_a_separate_scheduler_and_worker(
    dask_processes: str, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "hil",
            "campaign",
            str(write_campaign()),
            "--scheduler",
            dask_processes,
            "--out",
            str(out),
            "--no-progress",
        ],
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 1, done.stderr[-2000:]  # the 25 % variants roll back
    assert "4 variants: 2 passed, 2 failed, 0 errors" in done.stdout
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["passed", "failed", "passed", "failed"]
    assert (out / "runs" / "v0001" / "summary.json").is_file()
