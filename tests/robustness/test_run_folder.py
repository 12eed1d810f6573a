"""The run folder under attack: signals at chosen moments, an edited scenario, a dangling
``--out``, two runs into one folder, a full file system."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import can
import pytest
from can.io.blf import FILE_HEADER_STRUCT, BLFWriter

from hil.bench import Bench
from hil.cli import main
from hil.scenario import reports

from .conftest import ROOT

LAUNCH = ROOT / "scenarios" / "launch_and_shift.yaml"


def _run(scenario: Path, out: Path) -> int:
    return main(["run", str(scenario), "--out", str(out), "--no-plots"])


def _at_step(monkeypatch: pytest.MonkeyPatch, t_ns: int, action: Callable[[], None]) -> None:
    step_to = Bench.step_to

    def step(self: Bench, now_ns: int) -> None:
        if now_ns == t_ns:
            action()
        step_to(self, now_ns)

    monkeypatch.setattr(Bench, "step_to", step)


def _sigint() -> None:
    os.kill(os.getpid(), signal.SIGINT)


def _blf_frames(folder: Path) -> int:
    return sum(1 for _ in can.BLFReader(folder / "can.blf"))


def test_ctrl_c_while_the_reports_are_written_keeps_the_finished_run(
    write_scenario: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_junit = reports.write_junit

    def interrupted(*args: object) -> None:
        _sigint()
        write_junit(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(reports, "write_junit", interrupted)
    out = tmp_path / "run"
    assert _run(write_scenario(), out) == 0  # the verdict of the finished run
    assert {"summary.json", "junit.xml", "can.blf", "trace.csv", "scenario.yaml"} <= {
        p.name for p in out.iterdir()
    }


def test_a_second_ctrl_c_keeps_the_partial_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _at_step(monkeypatch, 500_000_000, _sigint)
    write_summary = reports.write_summary

    def second(*args: object) -> None:
        _sigint()  # the impatient second Ctrl-C, while the partial folder is being written
        write_summary(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(reports, "write_summary", second)
    out = tmp_path / "run"
    assert _run(LAUNCH, out) == 130
    assert "partial run folder" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["interrupted_at_s"] == pytest.approx(0.5)
    assert _blf_frames(out) == sum(c["logged"] for c in summary["frames"].values())
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_a_signal_inside_the_blf_writer_loses_no_container(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import zlib

    import can.io.blf as blf

    calls = {"n": 0}

    class _Zlib:
        """zlib as the BLF writer sees it: the 5th container's compression takes a SIGTERM
        (its frames are already out of the writer's buffer at that point)."""

        def __getattr__(self, name: str) -> object:
            return getattr(zlib, name)

        def compress(self, data: bytes, level: int = -1) -> bytes:
            calls["n"] += 1
            if calls["n"] == 5:
                os.kill(os.getpid(), signal.SIGTERM)
            return zlib.compress(data, level)

    monkeypatch.setattr(blf, "zlib", _Zlib())
    out = tmp_path / "run"
    assert _run(LAUNCH, out) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert _blf_frames(out) == sum(c["logged"] for c in summary["frames"].values())


def test_a_signal_between_header_and_seek_leaves_a_true_header(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_header = BLFWriter._write_header
    calls = {"n": 0}

    def header_with_signal(self: BLFWriter, filesize: int) -> None:
        write_header(self, filesize)
        calls["n"] += 1
        if calls["n"] == 3:
            _sigint()  # after the header, before the seek back to the end

    monkeypatch.setattr(BLFWriter, "_write_header", header_with_signal)
    out = tmp_path / "run"
    assert _run(LAUNCH, out) == 130
    data = (out / "can.blf").read_bytes()
    header = FILE_HEADER_STRUCT.unpack_from(data)
    assert header[10] == len(data)  # file_size
    assert _blf_frames(out) == header[12]  # object count


def test_the_scenario_is_copied_as_loaded(
    write_scenario: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = write_scenario()
    original = scenario.read_text()
    _at_step(monkeypatch, 500_000_000, scenario.unlink)  # deleted (or edited) during the run
    out = tmp_path / "run"
    assert _run(scenario, out) == 0
    assert (out / "scenario.yaml").read_text() == original


def test_a_dangling_symlink_as_out_is_refused(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    out.symlink_to(tmp_path / "nowhere")
    assert _run(write_scenario(), out) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert not (tmp_path / "nowhere").exists()


def test_a_second_run_into_the_same_out_is_refused_at_its_start(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    import fcntl

    held = os.open(tmp_path / ".run.lock", os.O_RDWR | os.O_CREAT)
    fcntl.flock(held, fcntl.LOCK_EX)  # what the first run holds while it runs
    try:
        assert _run(write_scenario(), out) == 2
        assert "another run is writing this folder" in capsys.readouterr().err
    finally:
        os.close(held)
    assert not out.exists()
    assert _run(write_scenario(), out) == 0  # a stale lock file (a killed run) blocks nothing
    assert not (tmp_path / ".run.lock").exists()


@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A 256 KiB tmpfs: the run's log and trace do not fit (root only; skips otherwise)."""
    mount = tmp_path / "small"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mount)],
        capture_output=True,
        check=False,
    )
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_file_system_is_one_error_and_everything_is_shut_down(
    full_disk: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from can.interfaces import virtual

    shutdowns: list[str] = []
    shutdown = virtual.VirtualBus.shutdown

    def counted(self: virtual.VirtualBus) -> None:
        shutdowns.append(str(self.channel_info))
        shutdown(self)

    monkeypatch.setattr(virtual.VirtualBus, "shutdown", counted)
    fds = len(os.listdir("/proc/self/fd"))
    assert _run(LAUNCH, full_disk / "run") == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "simulated" not in line]
    assert len(err) == 1 and "No space left on device" in err[0], err  # (progress lines aside)
    assert list(full_disk.iterdir()) == []  # nothing half-kept
    assert len(shutdowns) == 4  # the bench's two buses and the TCU's two
    assert len(os.listdir("/proc/self/fd")) == fds  # log and trace files closed


def test_ctrl_c_while_starting_up_stops_at_once_and_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Before the first step there is nothing to keep: a signal (a user tired of waiting for
    an external TCU to connect) stops the run there and then."""
    from hil.tcu import node

    init = node.TcuNode.__init__

    def interrupted_init(self: node.TcuNode, *args: object, **kwargs: object) -> None:
        _sigint()
        init(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(node.TcuNode, "__init__", interrupted_init)
    assert _run(LAUNCH, tmp_path / "run") == 130
    assert list(tmp_path.iterdir()) == []
