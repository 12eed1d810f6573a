"""Scale: campaigns, in variants (or scenarios) per minute at 1 and 2 workers.

Part 1, ``hil campaign`` on Dask: the variants of a campaign file (default
``campaigns/hill_start.yaml`` cut to ``--variants`` by ``--budget``) run three ways in the same
run: plain sequential ``hil run`` processes of the same variant files (the peer: what a shell
loop would do), ``hil campaign --workers 1`` and ``hil campaign --workers 2`` (a LocalCluster;
start-up, report and the worst variants' plot reruns included).  The table gives wall time and
variants per minute, and for the campaigns the time spent running the variants alone (their
own "s running variants" figure: without cluster start-up, plot reruns and report).

Part 2, the scenario library as a pytest-xdist campaign, scenarios per minute at -n 1 / -n 2.

Each scenario YAML under ``scenarios/`` is one pytest item through ``hil.pytest_plugin``
(virtual time, reference TCU, run folders in pytest's tmp dir).  The campaign is run with
``pytest scenarios/ -n N`` for each N in ``--workers`` (default 1 and 2; 0 means without
xdist), ``--repeats`` times each; the table gives the median wall time (start-up included), the
items run and their verdicts, and scenarios per minute.  Verdicts are the scenarios' own (a
failing check is a result, not a benchmark error).  The load average is printed because the
machine is shared.

    python benchmarks/bench_campaign.py [--variants 8] [--campaign FILE] [--skip-library]
        [--workers 1 2] [--repeats 1] [-- extra pytest args]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_OUTCOME = re.compile(r"(\d+) (passed|failed|xfailed|xpassed|skipped|error|errors)\b")


def run_campaign(workers: int, extra: list[str]) -> tuple[float, dict[str, int], str]:
    """Wall seconds, outcome counts and the summary line of one ``pytest scenarios/`` run."""
    argv = [sys.executable, "-m", "pytest", "scenarios/", "-q", "-p", "no:cacheprovider"]
    if workers:
        argv += ["-n", str(workers)]
    start = time.perf_counter()
    done = subprocess.run(argv + extra, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    lines = [line for line in done.stdout.splitlines() if line.strip()]
    summary = lines[-1] if lines else done.stderr.strip()[-200:]
    counts: dict[str, int] = {}
    for n, outcome in _OUTCOME.findall(summary):
        counts[outcome] = counts.get(outcome, 0) + int(n)
    if not counts:
        raise SystemExit(f"pytest -n {workers} ran nothing: {summary}")
    return wall, counts, summary


def _timed(argv: list[str]) -> tuple[float, float | None]:
    """Wall seconds, and the campaign's own "s running variants" figure when it prints one."""
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True)
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed: {done.stderr.strip()[-300:]}")
    match = re.search(r"([\d.]+) s running variants", done.stdout)
    return time.perf_counter() - start, float(match.group(1)) if match else None


def bench_variants(campaign_file: Path, variants: int, worker_counts: list[int]) -> None:
    """Part 1: the same variants by sequential ``hil run`` and by ``hil campaign``."""
    from hil.campaign import load_campaign
    from hil.campaign.design import design_points
    from hil.campaign.variants import build_task, write_documents

    campaign = load_campaign(campaign_file, budget=variants)
    points = design_points(campaign) if campaign.design is not None else []
    if not points:
        raise SystemExit(f"{campaign_file}: part 1 needs a design (not a search)")
    hil = [sys.executable, "-m", "hil"]
    rows = []
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        folder = Path(tmp)
        start = time.perf_counter()
        for i, values in enumerate(points):
            task = build_task(campaign, i, values)
            scenario = write_documents(task, folder / "variants" / task.label)
            _timed(
                [
                    *hil,
                    "run",
                    str(scenario),
                    "--out",
                    str(folder / "runs" / task.label),
                    "--no-plots",
                ]
            )
        rows.append(("sequential hil run", time.perf_counter() - start, None))
        for n in worker_counts:
            wall, running = _timed(
                [
                    *hil,
                    "campaign",
                    str(campaign_file),
                    "--budget",
                    str(variants),
                    "--workers",
                    str(n),
                    "--out",
                    str(folder / f"campaign-{n}"),
                    "--no-progress",
                ]
            )
            rows.append((f"hil campaign --workers {n}", wall, running))
    load1 = os.getloadavg()
    print(
        f"campaign benchmark, part 1: {len(points)} variants of {campaign_file.name} "
        f"({campaign.base.name}, virtual time); load average {load0[0]:.2f} before, "
        f"{load1[0]:.2f} after ({os.cpu_count()} cores)"
    )
    print(f"{'how':>28s}{'wall s':>9s}{'variants/min':>14s}   running the variants only")
    base = None
    for label, wall, running in rows:
        rate = len(points) / wall * 60
        base = base or rate
        alone = ""
        if running:
            alone = f"{running:.1f} s, {len(points) / running * 60:.1f}/min"
        print(f"{label:>28s}{wall:9.1f}{rate:14.1f}  (x{rate / base:.2f})   {alone}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--variants", type=int, default=8, help="variants of part 1")
    parser.add_argument(
        "--campaign",
        type=Path,
        default=ROOT / "campaigns" / "hill_start.yaml",
        help="the campaign of part 1 (a design; cut to --variants by --budget)",
    )
    parser.add_argument("--skip-library", action="store_true", help="part 1 only")
    parser.add_argument("extra", nargs="*", help="extra pytest arguments (after --)")
    args = parser.parse_args()
    bench_variants(args.campaign, args.variants, [n for n in args.workers if n > 0])
    if args.skip_library:
        return
    rows = []
    load0 = os.getloadavg()
    for workers in args.workers:
        walls = []
        counts: dict[str, int] = {}
        summary = ""
        for _ in range(args.repeats):
            wall, counts, summary = run_campaign(workers, args.extra)
            walls.append(wall)
        rows.append((workers, statistics.median(walls), counts, summary))
    load1 = os.getloadavg()
    print(
        f"campaign benchmark, part 2: pytest scenarios/ (hil.pytest_plugin, virtual time), "
        f"median of "
        f"{args.repeats}; load average {load0[0]:.2f} before, {load1[0]:.2f} after (2 cores)"
    )
    print(f"{'workers':>8s}{'wall s':>9s}{'items':>7s}{'scenarios/min':>15s}  verdicts")
    base = None
    for workers, wall, counts, summary in rows:
        items = sum(counts.values()) - counts.get("skipped", 0)
        rate = items / wall * 60
        base = base or rate
        label = f"-n {workers}" if workers else "no xdist"
        verdicts = summary.strip("= ").split(" in ")[0]
        print(f"{label:>8s}{wall:9.1f}{items:7d}{rate:15.1f}  {verdicts}  (x{rate / base:.2f})")


if __name__ == "__main__":
    main()
