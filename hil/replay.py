"""Log replay: feed a recorded CAN log (BLF, ASC, ... anything python-can reads) back onto buses.

Reproduces what a TCU saw: every selected frame goes out on the bus its log channel maps to, at
its recorded time relative to the log's first frame, on the injected clock.  In virtual time the
frames follow each other at once with exact bench timestamps; in real time each frame waits for
its instant and its lateness is recorded (:class:`~hil.clock.TimingStats`).

The log is read and checked completely before the first frame is sent (:func:`read_log`), so a
broken file fails with one line naming it (:class:`LogFileError`) and reading never delays a
frame.  Log times are kept to the microsecond: that is what BLF/ASC files hold reliably once a
reader has added them to an epoch start time as a float.

Channels: the recorder (:class:`hil.recorder.CanRecorder`) writes its buses as channels 1..n in
order (``vehicle``, ``plant``), which python-can's readers report as 0..n-1; that is the default
map.  ``only="tx"`` replays only the frames the recording side sent (the bench's sensor frames:
enough to drive a TCU alone), ``only="rx"`` only those it received.
"""

from __future__ import annotations

import gc
import stat
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

import can

from hil.clock import Clock, TimingStats
from hil.errors import ConfigError
from hil.input_files import file_kind
from plant.input_numbers import number_problem

__all__ = [
    "DEFAULT_CHANNEL_MAP",
    "LogFileError",
    "LogFrame",
    "Pollable",
    "ReplayLog",
    "ReplayOptions",
    "ReplayResult",
    "Replayer",
    "parse_channel_map",
    "read_log",
]

_NS = 1_000_000_000
_US = 1_000

#: Log channel (as python-can's readers number them, from 0) -> bus name, as the recorder writes.
DEFAULT_CHANNEL_MAP: Mapping[int, str] = {0: "vehicle", 1: "plant"}

Direction = Literal["tx", "rx"]


class Pollable(Protocol):
    """An in-process node fed by the replay (the reference TCU): polled on the replay's clock."""

    def poll(self, now_ns: int) -> None: ...


class LogFileError(ConfigError):
    """A CAN log cannot be read, or holds nothing to replay."""


@dataclass(frozen=True)
class ReplayOptions:
    """What to replay from a log and when.

    A frame recorded ``t`` seconds after the log's first frame is sent at
    ``t * time_scale + offset_s`` (``time_scale`` 2 replays at half speed); frames that land
    before 0 are skipped, so a negative offset starts part-way into the log.
    """

    channel_map: Mapping[int, str] = field(default_factory=lambda: dict(DEFAULT_CHANNEL_MAP))
    only: Direction | None = None
    offset_s: float = 0.0
    time_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.only not in (None, "tx", "rx"):
            raise ValueError(f"only must be 'tx', 'rx' or None, not {self.only!r}")
        if not self.time_scale > 0:
            raise ValueError(f"time_scale must be > 0, not {self.time_scale!r}")


@dataclass(frozen=True)
class LogFrame:
    """One frame to replay: when (ns from the replay's start), where, and the frame itself."""

    time_ns: int
    bus: str
    message: can.Message


@dataclass
class ReplayLog:
    """The frames selected from one log file, in log order, and what was left out."""

    path: Path
    frames: list[LogFrame]
    read: int = 0
    skipped: dict[str, int] = field(default_factory=dict)
    """Left out, by reason: ``direction``, ``channel`` (not in the map), ``error_frame``,
    ``before_start`` (a negative offset)."""


def parse_channel_map(text: str) -> dict[int, str]:
    """``"0=vehicle,1=plant"`` -> ``{0: "vehicle", 1: "plant"}``; ``ValueError`` if malformed."""
    out: dict[int, str] = {}
    for item in text.split(","):
        number, sep, name = item.partition("=")
        number, name = number.strip(), name.strip()
        if not sep or not number.isdigit() or not name.isidentifier():
            raise ValueError(
                f"channel map entry {item.strip()!r} must be CHANNEL=BUS, e.g. 0=vehicle"
            )
        if int(number) in out:
            raise ValueError(f"channel {number} mapped twice")
        out[int(number)] = name
    return out


def read_log(path: Path | str, options: ReplayOptions = ReplayOptions()) -> ReplayLog:
    """Read the whole log at ``path`` and select the frames to replay.

    :class:`LogFileError` ``"<file>: <problem>"`` when the file is missing, of a format
    python-can does not read, damaged, or yields no frame to replay.
    """
    path = Path(path)
    try:
        info = path.stat()
    except OSError:
        raise LogFileError(f"{path}: CAN log not found") from None
    if not stat.S_ISREG(info.st_mode):  # a FIFO would block the reader, /dev/zero never ends
        raise LogFileError(
            f"{path}: cannot read the CAN log: {file_kind(info.st_mode)}, not a regular file"
        )
    messages: list[can.Message] = []
    if path.suffix.lower() == ".mf4":  # the hil command imports python-can with asammdf hidden
        from hil.python_can_import import python_can_mf4

        python_can_mf4()
    failure, header_size = _read_messages(path, messages)
    if failure is not None:
        raise LogFileError(f"{path}: {failure}")
    if header_size > info.st_size:  # python-can stops quietly at the cut: refuse a part log
        raise LogFileError(
            f"{path}: the CAN log is cut short: its header says {header_size:,} bytes, the file "
            f"holds {info.st_size:,} (a copy or a recording cut off); {len(messages)} frames "
            "could be read"
        )
    log = ReplayLog(path=path, frames=[], read=len(messages))
    if not messages:
        raise LogFileError(f"{path}: the CAN log holds no frames")
    for index, msg in enumerate(messages):  # a NaN or 1e300 s timestamp cannot become ns
        problem = number_problem(msg.timestamp)
        if problem is not None:
            raise LogFileError(f"{path}: frame {index + 1}: timestamp: {problem}")
    t0_us = round(messages[0].timestamp * 1_000_000)
    scale, offset_ns = options.time_scale, round(options.offset_s * _NS)
    only, channels = options.only, options.channel_map
    skipped = log.skipped
    for msg in messages:
        if msg.is_error_frame:
            reason = "error_frame"
        elif only is not None and (only == "rx") != bool(msg.is_rx):
            reason = "direction"
        elif not isinstance(msg.channel, int) or msg.channel not in channels:
            reason = "channel"
        else:
            rel_ns = (round(msg.timestamp * 1_000_000) - t0_us) * _US
            time_ns = (rel_ns if scale == 1.0 else round(rel_ns * scale)) + offset_ns
            if time_ns < 0:
                reason = "before_start"
            else:
                log.frames.append(LogFrame(time_ns, channels[msg.channel], _fresh(msg)))
                continue
        skipped[reason] = skipped.get(reason, 0) + 1
    if not log.frames:
        raise LogFileError(f"{path}: no frame to replay ({_describe(log.skipped)} left out)")
    log.frames.sort(key=lambda f: f.time_ns)  # stable: log order within one instant
    return log


def _read_messages(path: Path, messages: list[can.Message]) -> tuple[str | None, int]:
    """Read every frame of ``path`` into ``messages``: (the problem or None, the size a BLF
    header says the file has, else 0).

    A reader a damaged file leaves half-built (asammdf's MDF4 on a cut MF4) complains from its
    ``__del__`` when it is collected ("Exception ignored ... AttributeError"), after the bench's
    one line; so the reader's exception is dropped here, under a silenced unraisable hook, and
    only its text goes on (no ``__context__`` keeps the reader alive till exit)."""
    hook = sys.unraisablehook
    sys.unraisablehook = _ignore_unraisable
    try:
        try:
            with can.LogReader(path) as reader:
                for msg in reader:
                    messages.append(msg)
                size = reader.file_size if isinstance(reader, can.BLFReader) else 0
            return None, size
        except ValueError as exc:
            text = _one_line(exc)
            if "unknown file type" in text.lower() or "no read support" in text.lower():
                text = f"not a CAN log python-can reads ({text})"
            else:  # asammdf on a cut MF4: "seek out of range" alone names no CAN log
                text = f"cannot read the CAN log: {text}"
            return text, 0
        except Exception as exc:  # readers raise struct.error, BLFParseError, zlib.error ...
            return f"cannot read the CAN log: {_one_line(exc)}", 0
    finally:
        gc.collect()
        sys.unraisablehook = hook


def _ignore_unraisable(_unraisable: object) -> None:
    """Drop what a broken reader's ``__del__`` raises (see :func:`_read_messages`)."""


def _fresh(msg: can.Message) -> can.Message:
    """The frame as it goes on the bus again (no channel, direction or old timestamp)."""
    return can.Message(
        arbitration_id=msg.arbitration_id,
        is_extended_id=msg.is_extended_id,
        is_remote_frame=msg.is_remote_frame,
        is_fd=msg.is_fd,
        bitrate_switch=msg.bitrate_switch,
        error_state_indicator=msg.error_state_indicator,
        dlc=msg.dlc,
        data=bytes(msg.data),
        check=False,
    )


def _describe(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{n} {reason}" for reason, n in sorted(counts.items())) or "nothing"


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


@dataclass
class ReplayResult:
    """What a replay did: frames sent and failed per bus, frames not routed (no bus open for
    their mapped name), and in real time the lateness of each send."""

    sent: dict[str, int]
    failed: dict[str, int]
    unrouted: int
    timing: TimingStats
    duration_ns: int
    """Replay time covered (on the replay clock: in virtual time, the log's span)."""
    stopped: bool = False
    wall_ns: int = 0
    """Wall-clock time the replay took (what a user waited), from the injected wall clock."""

    def as_dict(self) -> dict[str, object]:
        return {
            "sent": dict(self.sent),
            "failed": dict(self.failed),
            "unrouted": self.unrouted,
            "duration_s": self.duration_ns / _NS,
            "wall_time_s": self.wall_ns / _NS,
            "stopped": self.stopped,
            "timing": self.timing.as_dict(),
        }


class Replayer:
    """Sends the frames of a :class:`ReplayLog` on ``buses`` at their times on ``clock``.

    Frames for a bus name not in ``buses`` are counted as unrouted and not sent.  Each frame's
    timestamp is its replay time in seconds (what a virtual bus opened with
    ``preserve_timestamps=True`` hands to its listeners).

    ``nodes`` (an in-process TCU listening on the other end of the buses) are polled every
    ``poll_ns`` from the first frame's time on, each poll after the frames of its instant, as the
    bench polls its nodes after a step: so a deterministic TCU fed a replayed log of its inputs
    sees exactly what it saw when the log was recorded.
    """

    def __init__(
        self,
        log: ReplayLog,
        buses: Mapping[str, can.BusABC],
        clock: Clock,
        *,
        nodes: Sequence[Pollable] = (),
        poll_ns: int = 1_000_000,
        wall_ns: Callable[[], int] = time.perf_counter_ns,
    ) -> None:
        if poll_ns <= 0:
            raise ValueError("poll_ns must be > 0")
        self.wall_ns = wall_ns
        """The wall clock the replay's own duration is read from (injected for tests)."""
        self.log = log
        self.buses = dict(buses)
        self.clock = clock
        self.nodes = tuple(nodes)
        self.poll_ns = poll_ns

    def run(self, *, should_stop: Callable[[], bool] | None = None) -> ReplayResult:
        """Replay every frame once, in order; ``should_stop()`` is asked before each frame."""
        clock = self.clock
        virtual = clock.is_virtual
        buses = self.buses
        nodes, poll_ns = self.nodes, self.poll_ns
        frames = self.log.frames
        timing = TimingStats(step_ns=1_000_000)
        sent = dict.fromkeys(buses, 0)
        failed = dict.fromkeys(buses, 0)
        unrouted = 0
        start = clock.now_ns()
        wall0 = self.wall_ns()
        next_poll = frames[0].time_ns if frames else 0
        stopped = False
        for frame in frames:
            if should_stop is not None and should_stop():
                stopped = True
                break
            if nodes:
                while next_poll < frame.time_ns:  # polls of earlier instants come first
                    clock.wait_until(start + next_poll)
                    for node in nodes:
                        node.poll(next_poll)
                    next_poll += poll_ns
            bus = buses.get(frame.bus)
            if bus is None:
                unrouted += 1
                continue
            lateness = clock.wait_until(start + frame.time_ns)
            if not virtual:
                timing.record(lateness)
            msg = frame.message
            msg.timestamp = frame.time_ns / _NS
            try:
                bus.send(msg)
            except can.CanError:
                failed[frame.bus] += 1
                continue
            sent[frame.bus] += 1
        if nodes and frames and not stopped:
            while next_poll <= frames[-1].time_ns:  # the last instant's poll
                clock.wait_until(start + next_poll)
                for node in nodes:
                    node.poll(next_poll)
                next_poll += poll_ns
        return ReplayResult(
            sent=sent,
            failed=failed,
            unrouted=unrouted,
            timing=timing,
            duration_ns=clock.now_ns() - start,
            stopped=stopped,
            wall_ns=self.wall_ns() - wall0,
        )
