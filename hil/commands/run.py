"""``hil run SCENARIO.yaml``: run one scenario and write its run folder.

Exit codes: 0 every applicable check passed (a check that does not apply to the TCU under test
is reported as such and not counted, unless ``--require-all-checks``), 1 a check failed, 2 bad
input (the scenario, a bus spec, the signal map, a calibration, an external TCU that never
answers): one ``error: ...`` line on stderr, no run folder.  ``--debug`` shows the traceback
instead (handled by :mod:`hil.cli`).

The run folder (default ``runs/<scenario>-<UTC timestamp>``) holds ``summary.json``,
``can.blf``, ``trace.csv``, ``junit.xml``, ``events.csv``, a copy of the scenario and the plots.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from hil.clock import ProcessPriority

__all__ = ["NO_DESCRIPTION", "add_subparser", "run"]

NO_DESCRIPTION = (
    "hil run: no TCU description (--tcu-description): the TCU is judged only on what the "
    "bench observes (vehicle behaviour, safe states, message validity)"
)
"""The one line an external TCU without a description gets at the start of its run."""


def add_subparser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "run",
        help="run one scenario and write its run folder",
        description=(
            "Run a scenario (YAML: driver timeline, road, faults, checks) against the reference "
            "TCU in virtual time, or against external firmware (in lock-step virtual time with "
            "--sil, else in real time on the buses), or an FMU, and write the run folder: "
            "summary.json, can.blf (all frames), trace.csv, junit.xml, events.csv and "
            "PNG plots.  Exit 0 when every check passed, 1 when a check failed, 2 on bad input."
        ),
        epilog=(
            "Example: hil run scenarios/paper_table3.yaml --out runs/table3.  "
            "External firmware in lock-step (virtual time): hil run S.yaml --tcu external "
            "--sil unix:/tmp/tcu.sock, then hil tcu --sil unix:/tmp/tcu.sock or "
            "examples/c_tcu/tcu --sil unix:/tmp/tcu.sock.  "
            "In real time on buses: hil run S.yaml --tcu external --bus vehicle=socketcan:vcan0 "
            "--bus plant=socketcan:vcan1"
        ),
    )
    for add_group in _ARGUMENT_GROUPS:  # in this order: ``hil run --help`` lists them so
        add_group(parser)
    parser.set_defaults(func=run)


def _add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """What to run and where its run folder goes."""
    parser.add_argument("scenario", type=Path, metavar="SCENARIO.yaml", help="the scenario file")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="run folder to create (must not exist; default runs/<scenario>-<UTC timestamp>)",
    )


def _add_node_arguments(parser: argparse.ArgumentParser) -> None:
    """What runs on the bench: the TCU, the plant, FMU nodes."""
    parser.add_argument(
        "--tcu",
        type=tcu_choice,
        metavar="{reference,external,fmu:PATH}",
        help="override the scenario's TCU: the built-in reference TCU, external firmware "
        "(with --sil ADDR in lock-step, in virtual time; else on the buses, in real time), or "
        "an FMU (fmu:PATH.fmu: FMI 3.0 with "
        "an FMI-LS-BUS CAN terminal named after each bus, in virtual time; docs/fmi.md)",
    )
    parser.add_argument(
        "--fmu-in-process",
        action="store_true",
        help="run FMI-LS-BUS FMUs inside the bench's process (faster; by default each runs "
        "in a worker process, so one that crashes ends the run with its folder kept)",
    )
    parser.add_argument(
        "--plant-fmu",
        type=Path,
        metavar="PATH.fmu",
        help="replace the built-in plant by a co-simulation FMU (FMI 2.0 or 3.0; one written "
        "by hil export-fmu needs no map; docs/fmi.md)",
    )
    parser.add_argument(
        "--plant-map",
        type=Path,
        metavar="MAP",
        help="with --plant-fmu: the YAML map binding the plant interface to its variables",
    )
    parser.add_argument(
        "--fmu",
        action="append",
        default=[],
        metavar="BUS=PATH.fmu",
        help="put an FMI 3.0 co-simulation FMU with an FMI-LS-BUS CAN terminal on bus BUS as "
        "a node (repeatable; virtual time; the bench is its bus simulation, docs/fmi.md)",
    )


def _add_bus_arguments(parser: argparse.ArgumentParser) -> None:
    """The buses and how time runs on them (virtual, lock-step, real time)."""
    parser.add_argument(
        "--bus",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="a bus as NAME=INTERFACE:CHANNEL[,key=value]... (repeatable), e.g. "
        "vehicle=socketcan:vcan0 or plant=udp_multicast:239.74.163.2,port=43114",
    )
    parser.add_argument(
        "--sil",
        metavar="ADDR",
        default=None,
        help="run the external TCU in lock-step, in virtual time: listen on ADDR "
        "(unix:PATH, tcp:HOST:PORT or tcp:PORT; TCP binds loopback unless HOST says otherwise) "
        "for a client of docs/lockstep-protocol.md; implies --tcu external",
    )
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="pace the plant to the wall clock (default: virtual time, as fast as possible)",
    )


def _add_matrix_arguments(parser: argparse.ArgumentParser) -> None:
    """The matrix the run is on and what the TCU under test declares."""
    parser.add_argument(
        "--signal-map",
        type=Path,
        metavar="MAP",
        help="run on another matrix: the bench's signal map (overrides the scenario's "
        "signal_map; its faults and valid.NAME find this map's messages)",
    )
    parser.add_argument(
        "--tcu-map",
        type=Path,
        metavar="MAP",
        help="the reference TCU's map for that matrix (overrides the scenario's tcu.tcu_map)",
    )
    parser.add_argument(
        "--tcu-description",
        metavar="FILE",
        help="what the TCU under test declares (docs/tcu-description.md: its DTCs by fault "
        "class, DIDs, services, capabilities): a file or builtin:NAME; overrides the "
        "scenario's tcu.description (default: builtin:reference for the reference TCU, none "
        "for an external one)",
    )


def _add_priority_arguments(parser: argparse.ArgumentParser) -> None:
    """The process's real-time standing (with --realtime; :func:`_process_priority`)."""
    parser.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="with --realtime: run under SCHED_FIFO at priority N (1-99; needs the privilege)",
    )
    parser.add_argument(
        "--mlock",
        action="store_true",
        help="with --realtime: lock the process's memory (mlockall; needs the privilege)",
    )
    parser.add_argument(
        "--cpus",
        metavar="LIST",
        help="with --realtime: pin the process to these CPUs, e.g. 1 or 0,1",
    )
    parser.add_argument(
        "--rt-slice",
        type=int,
        metavar="US",
        help="with --realtime: ask Linux's fair scheduler (EEVDF, kernel 6.12+) for a US µs "
        "time slice (100-100000), so a waking bench preempts CPU-bound processes sooner; no "
        "privilege needed (default: 100, asked for by the real-time clock)",
    )


def _add_verdict_and_output_arguments(parser: argparse.ArgumentParser) -> None:
    """How the verdict counts, what the run folder holds, and the seed."""
    parser.add_argument(
        "--require-all-checks",
        action="store_true",
        help="fail a check that does not apply to the TCU under test (by default it is "
        "reported as not applicable, with the declaration it lacks, and not counted)",
    )
    parser.add_argument(
        "--log-format",
        choices=("blf", "mf4"),
        default="blf",
        help="the CAN log of the run folder: can.blf (default; CANoe, python-can, asammdf) or "
        "can.mf4 (ASAM MDF 4 bus logging, through python-can's MF4 writer and asammdf)",
    )
    parser.add_argument(
        "--trace-format",
        choices=("csv", "mf4"),
        default="csv",
        help="mf4: also write the signal trace as trace.mf4 (ASAM MDF 4, through asammdf) "
        "beside trace.csv",
    )
    parser.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")


_ARGUMENT_GROUPS: tuple[Callable[[argparse.ArgumentParser], None], ...] = (
    _add_scenario_arguments,
    _add_node_arguments,
    _add_bus_arguments,
    _add_matrix_arguments,
    _add_priority_arguments,
    _add_verdict_and_output_arguments,
)
"""``hil run``'s options by topic, in the order its ``--help`` lists them (plain functions, not
argparse argument groups: those would add headings to the help that the CLI page prints)."""


def run(args: argparse.Namespace) -> int:
    """The ``run`` subcommand: 0 passed, 1 a check failed; bad input raises a HilError."""
    from hil.can.channels import parse_bus_specs
    from hil.errors import ConfigError
    from hil.scenario import (
        RunOptions,
        default_out_dir,
        format_result,
        load_scenario,
        run_scenario,
    )

    if args.seed is not None and not 0 <= args.seed < 2**32:
        raise ConfigError(f"--seed {args.seed}: must be between 0 and 2**32 - 1")
    priority = _process_priority(args)
    buses = list(parse_bus_specs(args.bus).values())
    tcu = args.tcu
    if args.plant_map is not None and args.plant_fmu is None:
        raise ConfigError("--plant-map binds a plant FMU: use it with --plant-fmu")
    if args.sil is not None:
        if tcu == "reference":
            raise ConfigError("--sil runs an external TCU: it cannot be used with --tcu reference")
        tcu = "external"
    from hil.fmi.spec import parse_fmu_option

    fmu_nodes = [parse_fmu_option(text) for text in args.fmu]
    scenario = load_scenario(
        args.scenario,
        tcu=tcu,
        fmu_nodes=fmu_nodes,
        buses=buses,
        seed=args.seed,
        signal_map=args.signal_map,
        tcu_map=args.tcu_map,
        tcu_description=args.tcu_description,
    )
    if scenario.tcu.kind != "reference" and scenario.tcu.description is None:
        print(NO_DESCRIPTION, flush=True)  # stdout: stderr keeps its one line for errors
    out = args.out if args.out is not None else default_out_dir(scenario)
    progress = ProgressLine(sys.stderr, companion=sys.stdout)
    if priority.any:
        from hil.clock import apply_process_priority

        for line in apply_process_priority(priority):
            print(line, file=sys.stderr)
    try:
        result = run_scenario(
            scenario,
            out,
            RunOptions(
                realtime=args.realtime,
                plots=not args.no_plots,
                progress=progress,
                sil=args.sil,
                plant_fmu=args.plant_fmu,
                plant_map=args.plant_map,
                fmu_in_process=args.fmu_in_process,
                on_listening=_say_listening if args.sil is not None else None,
                require_all_checks=args.require_all_checks,
                log_format=args.log_format,
                trace_format=args.trace_format,
            ),
        )
    finally:
        progress.clear()
    # flushed now: a pipe or file buffers stdout, and the stderr lines that follow must come
    # after the summary in a combined log (2>&1), not before it
    print(format_result(result), flush=True)
    if result.interrupted:
        print(
            f"interrupted at {result.timing['interrupted_at_s']:g} s of "
            f"{scenario.duration_ns / 1e9:g} s: partial run folder {result.folder}",
            file=sys.stderr,
        )
        return 130
    if result.aborted is not None:
        print(f"error: {result.aborted}; run folder kept: {result.folder}", file=sys.stderr)
        return 2
    return 0 if result.passed else 1


def tcu_choice(text: str) -> str:
    """``--tcu``: reference, external or fmu:PATH."""
    if text in ("reference", "external") or (text.startswith("fmu:") and len(text) > 4):
        return text
    raise argparse.ArgumentTypeError(
        f"invalid choice: {text!r} (choose reference, external or fmu:PATH.fmu)"
    )


def _say_listening(address: str) -> None:
    print(f"hil run: waiting for the external TCU on {address}", file=sys.stderr, flush=True)


def _process_priority(args: argparse.Namespace) -> ProcessPriority:
    """``--rt-priority``, ``--mlock``, ``--cpus`` and ``--rt-slice`` as a checked
    ProcessPriority."""
    from hil.clock import ProcessPriority
    from hil.errors import ConfigError

    cpus = None
    if args.cpus is not None:
        try:
            cpus = tuple(int(c) for c in args.cpus.split(","))
        except ValueError:
            raise ConfigError(f"--cpus {args.cpus}: expected CPU numbers like 1 or 0,1") from None
    try:
        priority = ProcessPriority(args.rt_priority, args.mlock, cpus, args.rt_slice)
    except ValueError as exc:
        raise ConfigError(f"--rt-priority/--cpus/--rt-slice: {exc}") from None
    if priority.any and not args.realtime:
        raise ConfigError(
            "--rt-priority, --mlock, --cpus and --rt-slice apply to real time: add --realtime"
        )
    return priority


class ProgressLine:
    """A progress line on stderr: redrawn in place when stderr and stdout (``companion``) are
    both a terminal, else one whole line every 5 s.  A line redrawn with carriage returns is
    only safe where nothing else writes: with stdout on a pipe or file the summary would land
    in the middle of it.  Before each whole line the companion is flushed, so a combined log
    keeps the order in which things were written."""

    def __init__(
        self,
        stream: TextIO,
        *,
        every_s: float = 5.0,
        clock: Callable[[], float] = time.monotonic,
        companion: TextIO | None = None,
    ) -> None:
        self.stream = stream
        self.companion = companion
        self.tty = _is_tty(stream) and (companion is None or _is_tty(companion))
        self.every_s = every_s
        self.clock = clock
        self.start = clock()
        self.next_line = self.start + every_s
        self.drawn = False

    def __call__(self, sim_s: float, duration_s: float) -> None:
        now = self.clock()
        wall = now - self.start
        factor = f", x{sim_s / wall:.1f} real time" if wall > 0 else ""
        text = f"{sim_s:6.1f} / {duration_s:.1f} s simulated{factor}"
        if self.tty:
            self.stream.write("\r" + text + " " * 8)
            self.stream.flush()
            self.drawn = True
        elif now >= self.next_line:
            self.next_line = now + self.every_s
            if self.companion is not None:
                self.companion.flush()
            self.stream.write(text + "\n")
            self.stream.flush()

    def clear(self) -> None:
        if self.drawn:
            self.stream.write("\r" + " " * 60 + "\r")
            self.stream.flush()
            self.drawn = False


def _is_tty(stream: TextIO) -> bool:
    return bool(getattr(stream, "isatty", lambda: False)())
