"""Scale: the scenario library as a pytest-xdist campaign, scenarios per minute at -n 1 / -n 2.

Each scenario YAML under ``scenarios/`` is one pytest item through ``hil.pytest_plugin``
(virtual time, reference TCU, run folders in pytest's tmp dir).  The campaign is run with
``pytest scenarios/ -n N`` for each N in ``--workers`` (default 1 and 2; 0 means without
xdist), ``--repeats`` times each; the table gives the median wall time (start-up included), the
items run and their verdicts, and scenarios per minute.  Verdicts are the scenarios' own (a
failing check is a result, not a benchmark error).  The load average is printed because the
machine is shared.

    python benchmarks/bench_campaign.py [--workers 1 2] [--repeats 1] [-- extra pytest args]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("extra", nargs="*", help="extra pytest arguments (after --)")
    args = parser.parse_args()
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
        f"campaign benchmark: pytest scenarios/ (hil.pytest_plugin, virtual time), median of "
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
