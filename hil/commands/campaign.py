"""``hil campaign FILE.yaml``: run variants of a scenario on Dask and write the campaign folder.

Exit codes: 0 every variant passed, 1 a variant failed (or could not run), 2 bad input (the
campaign file, its base scenario, a parameter value that makes a scenario invalid, an
unreachable scheduler, an output folder of another campaign): one ``error: ...`` line, nothing
written.  Interrupted (Ctrl-C): the finished variants are in results.csv; the same command
resumes.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["add_subparser", "campaign"]


def add_subparser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "campaign",
        help="run variants of a scenario (sweeps, worst-case search) on Dask",
        description=(
            "Run a campaign (YAML: a base scenario, parameters over any scenario, vehicle or "
            "calibration value, a design - grid, random, lhs - or a differential-evolution "
            "search) on Dask distributed: a local cluster of worker processes, or any "
            "scheduler.  DIR gets campaign.yaml, results.csv (a row per variant), report.html "
            "and the run folders of the failed and worst variants.  Exit 0 when every variant "
            "passed, 1 when any failed, 2 on bad input.  The same --out resumes."
        ),
        epilog="Format: docs/campaign-format.md.  Example: hil campaign campaigns/hill_start.yaml "
        "--workers 2 --out runs/hill",
    )
    parser.add_argument("file", type=Path, metavar="FILE.yaml", help="the campaign file")
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: the machine's cores)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="use a running Dask scheduler instead of a local cluster, e.g. tcp://127.0.0.1:8786",
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="campaign folder (default runs/<campaign>-<UTC timestamp>; an existing one of the "
        "same campaign is resumed)",
    )
    parser.add_argument(
        "--budget",
        type=int,
        metavar="N",
        help="size knob: the variant count of a random/lhs design, the runs of a search, at "
        "most N variants of a grid (ranges get fewer or more points)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=campaign)


def campaign(args: argparse.Namespace) -> int:
    from hil.campaign import dask_client, load_campaign, run_campaign
    from hil.campaign.loader import check_budget
    from hil.campaign.run import check_out
    from hil.errors import ConfigError

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: must be at least 1")
    if args.workers is not None and args.scheduler is not None:
        raise ConfigError(
            "--workers sets the local cluster; with --scheduler the cluster's "
            "own workers run the variants"
        )
    if args.budget is not None and args.budget < 1:
        raise ConfigError(f"--budget {args.budget}: must be at least 1")
    check_budget(args.budget)  # bounded before the file is read or anything allocated
    loaded = load_campaign(args.file, budget=args.budget)
    out = args.out if args.out is not None else _default_out(loaded.name)
    command = (
        shlex.join(["hil", "campaign", *sys.argv[2:]])
        if sys.argv[1:2] == ["campaign"]
        else f"hil campaign {args.file}"
    )
    check_out(loaded, out)  # another campaign's folder: refused before a cluster starts
    with dask_client(args.workers, args.scheduler) as client:
        try:
            result = run_campaign(
                loaded, out, client, progress=not args.no_progress, command=command
            )
        except KeyboardInterrupt:
            print(
                f"interrupted: finished variants are in {out / 'results.csv'}; rerun with "
                f"--out {out} to resume",
                file=sys.stderr,
            )
            return 130
    total = len(result.outcomes)
    print(
        f"campaign {loaded.name}: {'PASSED' if result.passed else 'FAILED'}  ({total} variants: "
        f"{result.count('passed')} passed, {result.count('failed')} failed, "
        f"{result.count('error')} errors; {result.resumed} resumed; {result.workers} workers, "
        f"{result.wall_s:.1f} s, {result.run_s:.1f} s running variants)"
    )
    for index in result.worst:
        o = next(x for x in result.outcomes if x.index == index)
        values = ", ".join(f"{k}={v}" for k, v in result.values[index].items())
        print(f"  worst v{index:04d} {o.status}: {values}")
    for o in result.outcomes:
        if o.status == "error":
            print(f"  error v{o.index:04d}: {o.error}")
    print(f"  report: {out / 'report.html'}")
    return 0 if result.passed else 1


def _default_out(name: str) -> Path:
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    candidate = Path("runs") / f"{name}-{stamp}"
    n = 2
    while candidate.exists():
        candidate = Path("runs") / f"{name}-{stamp}-{n}"
        n += 1
    return candidate
