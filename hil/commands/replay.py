"""``hil replay LOG``: feed a recorded CAN log back onto buses, in virtual or real time.

Typical use: replay only what the bench sent during a run (``--only tx``) onto the channels of a
TCU, to show it exactly what it saw then.  The log is read and checked before anything is sent;
at the end one line per bus says what went out (and, in real time, how late).
"""

from __future__ import annotations

import argparse
import math
import signal
import threading
from pathlib import Path
from types import FrameType
from typing import Any

import can

from hil.can.channels import BusSpec, open_bus, parse_bus_specs
from hil.clock import Clock, RealTimeClock, VirtualClock
from hil.errors import BusSpecError, ConfigError
from hil.replay import (
    DEFAULT_CHANNEL_MAP,
    Replayer,
    ReplayOptions,
    ReplayResult,
    parse_channel_map,
    read_log,
)
from hil.startup_gc import release as release_startup_gc

__all__ = ["add_subparser", "run"]


def add_subparser(subparsers: Any) -> None:
    default_map = ",".join(f"{k}={v}" for k, v in DEFAULT_CHANNEL_MAP.items())
    parser = subparsers.add_parser(
        "replay",
        help="replay a recorded CAN log (BLF/MF4/ASC) onto buses",
        description=(
            "Send the frames of a CAN log (any format python-can reads: BLF, MF4, ASC, ...) on "
            "the given buses at their recorded times, relative to the log's first frame.  Log "
            "channels map to bus names (a run folder's can.blf or can.mf4 has vehicle, then "
            "plant).  By default in virtual time (as fast as possible, in order); --realtime "
            "keeps the recorded timing."
        ),
    )
    parser.add_argument("log", type=Path, metavar="LOG", help="the CAN log file")
    parser.add_argument(
        "--bus",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help=(
            "a bus to replay onto as NAME=INTERFACE:CHANNEL[,key=value]... (repeatable), e.g. "
            "vehicle=socketcan:vcan0; frames of mapped buses without --bus are not sent"
        ),
    )
    parser.add_argument(
        "--realtime", action="store_true", help="send each frame at its recorded time"
    )
    parser.add_argument(
        "--only",
        choices=("tx", "rx"),
        default=None,
        help="only the frames the recording side sent (tx) or received (rx)",
    )
    parser.add_argument(
        "--channel-map",
        default=None,
        metavar="N=BUS,...",
        help=f"log channel (from 0) to bus name (default {default_map})",
    )
    parser.add_argument(
        "--offset",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="shift every frame by this much (negative: start part-way into the log)",
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=1.0,
        metavar="FACTOR",
        help="multiply recorded times by FACTOR (2 = half speed)",
    )
    parser.set_defaults(func=run)


def _bus_specs(texts: list[str]) -> dict[str, BusSpec]:
    if not texts:
        raise BusSpecError(
            "--bus NAME=INTERFACE:CHANNEL is required (e.g. vehicle=socketcan:vcan0)"
        )
    return parse_bus_specs(texts)


def _options(args: argparse.Namespace) -> ReplayOptions:
    channel_map = dict(DEFAULT_CHANNEL_MAP)
    if args.channel_map is not None:
        try:
            channel_map = parse_channel_map(args.channel_map)
        except ValueError as exc:
            raise ConfigError(f"--channel-map {args.channel_map!r}: {exc}") from None
    if not (1e-6 <= args.scale <= 1e6):  # 1e300 would overflow the integer ns it scales
        raise ConfigError(f"--scale {args.scale!r}: must be a number from 1e-6 to 1e6")
    if not math.isfinite(args.offset) or abs(args.offset) > 1e6:
        raise ConfigError(f"--offset {args.offset!r}: must be a finite number of seconds")
    return ReplayOptions(
        channel_map=channel_map, only=args.only, offset_s=args.offset, time_scale=args.scale
    )


def run(args: argparse.Namespace) -> int:
    """Read the log, open the buses, replay, report; exit 0 (1 if a frame could not be sent)."""
    options = _options(args)
    specs = _bus_specs(args.bus)
    log = read_log(args.log, options)
    mapped = set(options.channel_map.values())
    unknown = sorted(set(specs) - mapped)
    if unknown:
        raise BusSpecError(
            f"--bus {unknown[0]}: no log channel maps to bus {unknown[0]!r} "
            f"(channel map: {', '.join(f'{k}={v}' for k, v in options.channel_map.items())})"
        )
    buses: dict[str, can.BusABC] = {}
    stop = threading.Event()

    def _stop(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = signal.signal(signal.SIGINT, _stop)
    try:
        for name, spec in specs.items():  # a channel that carried FD frames is opened as FD
            fd = any(f.message.is_fd for f in log.frames if f.bus == name)
            buses[name] = open_bus(spec, fd=fd)
        clock: Clock = RealTimeClock() if args.realtime else VirtualClock()
        release_startup_gc()
        result = Replayer(log, buses, clock).run(should_stop=stop.is_set)
    finally:
        signal.signal(signal.SIGINT, previous)
        for bus in buses.values():
            bus.shutdown()
    print(_report(args.log, log.read, result, realtime=args.realtime))
    return 1 if any(result.failed.values()) else 0


def _report(path: Path, read: int, result: ReplayResult, *, realtime: bool) -> str:
    per_bus = ", ".join(
        f"{name} {result.sent[name]}"
        + (f" ({result.failed[name]} failed)" if result.failed[name] else "")
        for name in result.sent
    )
    text = f"{path}: replayed {sum(result.sent.values())} of {read} frames ({per_bus})"
    if result.unrouted:
        text += f"; {result.unrouted} for buses without --bus"
    # what the user waited, not the log's length (in virtual time the replay clock covers the
    # log's span in no time at all)
    text += f" ({result.duration_ns / 1e9:.3f} s of log) in {result.wall_ns / 1e9:.3f} s"
    if realtime:
        t = result.timing.as_dict()
        text += (
            f"; lateness p50 {t['lateness_p50_us']} us, p99 {t['lateness_p99_us']} us, "
            f"max {t['lateness_max_us']} us"
        )
    if result.stopped:
        text += " (stopped)"
    return text
