"""``hil tcu``: run the reference TCU alone, on two CAN buses in real time until stopped, or
as a lock-step client of a bench (``--sil ADDR``) in the bench's virtual time.

The TCU sees only its buses (``vehicle`` and ``plant``), so a bench in another process (or a
real mechatronic unit) can drive it.  SIGINT and SIGTERM stop it cleanly: the loop ends, the
buses are shut down, and the exit code is 0.  ``--duration`` ends it after that many seconds
(for tests and scripted runs).

With ``--sil ADDR`` the same :class:`~hil.tcu.node.TcuNode` runs on lock-step buses and clock
(:mod:`hil.sil.adapters`): it connects to the bench at ``ADDR`` (retrying until the bench
listens, so either may start first), asks for the node's poll grid as its tick (10 ms with the
shipped map: the node does nothing between its cycles and sends, see
:attr:`~hil.tcu.node.TcuNode.poll_grid_ns`), steps as the bench grants it and exits 0 when the
bench ends the run; a bench that vanishes or refuses it is one error line, exit 2.
``--duration`` then counts virtual seconds (the run stops at the first grant at or after it).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from types import FrameType
from typing import Any

import can

from hil.can.channels import BusSpec, check_distinct_channels, open_bus, parse_bus_specs
from hil.can.codec import BusDatabase
from hil.clock import RealTimeClock
from hil.errors import BusSpecError, ConfigError, TcuError
from hil.resources import dbc_dir
from hil.signal_map import check_tcu_fields
from hil.startup_gc import release as release_startup_gc
from hil.tcu.calibration import load_calibration
from hil.tcu.node import TcuNode
from hil.tcu.signals import BUS_NAMES, read_tcu_map

__all__ = ["add_subparser", "run"]


def add_subparser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "tcu",
        help="run the reference TCU alone (real time, or lock-step with --sil)",
        description=(
            "Run the built-in reference TCU in real time on two CAN buses named vehicle and "
            "plant, until SIGINT/SIGTERM (exit 0); or, with --sil ADDR, as a lock-step client "
            "of a bench in virtual time until the bench ends the run (exit 0; a bench that "
            "vanishes or refuses it: one error line, exit 2).  It reads the engine, ESP, "
            "selector and mechatronic frames, and sends torque intervention, status, clutch "
            "and rail commands with E2E counters and CRCs."
        ),
        epilog=(
            "What it declares (DTCs, DIDs, services, capabilities) is the shipped TCU "
            "description builtin:reference (docs/tcu-description.md; hil describe "
            "builtin:reference): a bench judging it as an external TCU takes "
            "--tcu-description builtin:reference."
        ),
    )
    parser.add_argument(
        "--bus",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help=(
            "a bus as NAME=INTERFACE:CHANNEL[,key=value]... (repeat for vehicle and plant), "
            "e.g. vehicle=socketcan:vcan0 plant=udp_multicast:239.74.163.2,port=43114"
        ),
    )
    parser.add_argument(
        "--calibration",
        default="paper_dsg",
        metavar="FILE",
        help="calibration: a shipped name (default paper_dsg) or a YAML path",
    )
    parser.add_argument(
        "--tcu-map",
        type=Path,
        default=None,
        metavar="FILE",
        help="TCU signal map (YAML) tying controller inputs/outputs to DBC signals",
    )
    parser.add_argument("--vehicle-dbc", type=Path, default=None, help="vehicle bus DBC")
    parser.add_argument("--plant-dbc", type=Path, default=None, help="plant I/O bus DBC")
    parser.add_argument(
        "--sil",
        metavar="ADDR",
        default=None,
        help=(
            "run in lock-step with a bench listening on ADDR (unix:PATH or tcp:HOST:PORT, see "
            "docs/lockstep-protocol.md) instead of on CAN buses in real time"
        ),
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=60.0,
        metavar="SECONDS",
        help="with --sil: how long to keep retrying until the bench listens (default 60)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="SECONDS",
        help="stop after this many seconds (default: run until stopped)",
    )
    parser.set_defaults(func=run)


def _bus_specs(texts: list[str]) -> dict[str, BusSpec]:
    specs = parse_bus_specs(texts, allowed=BUS_NAMES)
    for name in BUS_NAMES:
        if name not in specs:
            raise BusSpecError(
                f"--bus {name}=INTERFACE:CHANNEL is required (e.g. {name}=socketcan:vcan0)"
            )
    check_distinct_channels(specs.values())
    return specs


def run(args: argparse.Namespace) -> int:
    """Open the buses, run the TCU until stopped, shut the buses down; exit code 0."""
    if args.duration is not None and not (0 < args.duration <= 1e9):  # 1e300 s: no int ns
        raise ConfigError(
            f"--duration {args.duration}: must be a positive number of seconds (at most 1e9)"
        )
    calibration = load_calibration(args.calibration)
    named = read_tcu_map(args.tcu_map).dbc_paths  # a TCU map may name its DBCs (dbc: per bus)
    dbcs = {
        "vehicle": args.vehicle_dbc or named.get("vehicle") or dbc_dir() / "vehicle.dbc",
        "plant": args.plant_dbc or named.get("plant") or dbc_dir() / "plant_io.dbc",
    }
    if args.sil is not None:
        if args.bus:
            raise BusSpecError("--bus and --sil exclude each other: --sil uses the bench's buses")
        return _run_lockstep(args, calibration, dbcs)
    specs = _bus_specs(list(args.bus))
    tcu_map = read_tcu_map(args.tcu_map)
    databases = {
        name: BusDatabase.load(
            Path(dbcs[name]),
            e2e=tcu_map.e2e,
            messages={},
            fd=tcu_map.frames[name].fd if name in tcu_map.frames else None,
        )
        for name in BUS_NAMES
    }
    buses: dict[str, can.BusABC] = {}
    stop = threading.Event()

    def _stop(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for name in BUS_NAMES:
            db = databases[name]
            buses[name] = open_bus(
                specs[name], bitrate=db.bitrate, fd=db.is_fd, data_bitrate=db.data_bitrate
            )
        node = TcuNode(
            buses,
            vehicle_dbc=Path(dbcs["vehicle"]),
            plant_dbc=Path(dbcs["plant"]),
            calibration=calibration,
            tcu_map=args.tcu_map,
        )
        check_tcu_fields(*node.field_bindings(), node.map_spec)
        clock = RealTimeClock(spin_margin_ns=300_000)
        until = int(args.duration * 1e9) if args.duration is not None else None
        print(
            f"hil tcu: running ({calibration.name}) on "
            + ", ".join(f"{n}={specs[n].interface}:{specs[n].channel}" for n in BUS_NAMES),
            file=sys.stderr,
            flush=True,
        )
        release_startup_gc()
        node.run(clock, stop, until_ns=until)
        counts = node.frame_counts
        print(
            "hil tcu: stopped; "
            + ", ".join(
                f"{n} sent {counts[n]['sent']} received {counts[n]['received']} "
                f"(unknown ids {_unknown(counts[n])})"
                for n in BUS_NAMES
            ),
            file=sys.stderr,
            flush=True,
        )
    finally:
        for bus in buses.values():
            bus.shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def _run_lockstep(args: argparse.Namespace, calibration: Any, dbcs: dict[str, Path]) -> int:
    """The reference TCU as a lock-step client: same node, lock-step buses and clock."""
    from hil.sil.adapters import LockstepBus, LockstepClock
    from hil.sil.client import LockstepClient, ProtocolError
    from hil.tcu.node import POLL_PERIOD_NS  # until the node says its grid

    if not (0 < args.connect_timeout <= 1e9):  # 1e300 s waited for ever, --duration's bound
        raise ConfigError(
            f"--connect-timeout {args.connect_timeout}: must be positive seconds (at most 1e9)"
        )
    try:
        client = LockstepClient(
            args.sil, name=f"hil tcu ({calibration.name})", tick_ns=POLL_PERIOD_NS, buses=BUS_NAMES
        )
    except ValueError as exc:
        raise ConfigError(f"--sil {exc}") from None
    stop = threading.Event()
    buses = {name: LockstepBus(client, name) for name in BUS_NAMES}
    try:
        node = TcuNode(
            buses,
            vehicle_dbc=Path(dbcs["vehicle"]),
            plant_dbc=Path(dbcs["plant"]),
            calibration=calibration,
            tcu_map=args.tcu_map,
        )
        check_tcu_fields(*node.field_bindings(), node.map_spec)
        # the node does nothing between its 10 ms cycles and sends: asking for that tick saves
        # nine round trips in ten and changes no byte of the run (tests/sil/test_lockstep_run.py)
        client.tick_ns = node.poll_grid_ns
        clock = LockstepClock(client, stop)
        until = int(args.duration * 1e9) if args.duration is not None else None
        try:
            welcome = client.connect(timeout_s=args.connect_timeout)
            print(
                f"hil tcu: lock-step with {welcome.info or 'a bench'} on {args.sil}",
                file=sys.stderr,
                flush=True,
            )
            if client.next_step():
                release_startup_gc()
                node.run(clock, stop, until_ns=until)
            if not stop.is_set():  # --duration reached before the bench ended the run
                client.bye(f"duration {args.duration:g} s reached")
        except ProtocolError as exc:
            at = f" at t = {client.now_ns / 1e9:.3f} s" if client.step is not None else ""
            raise TcuError(f"lock-step with the bench on {args.sil}{at}: {exc}") from None
        counts = node.frame_counts
        print(
            f"hil tcu: bench ended the run at t = {client.now_ns / 1e9:.3f} s; "
            + ", ".join(
                f"{n} sent {counts[n]['sent']} received {counts[n]['received']}" for n in BUS_NAMES
            ),
            file=sys.stderr,
            flush=True,
        )
    finally:
        client.close()
        for bus in buses.values():
            bus.shutdown()
    return 0


def _unknown(counts: dict[str, object]) -> int:
    """Frames of ids the TCU does not receive: on udp_multicast, its own frames looped back."""
    rejected = counts.get("rejected")
    return int(rejected.get("unknown_id", 0)) if isinstance(rejected, dict) else 0
