"""Scale: campaigns, the cost of a variant on N workers against running it alone.

Part 1, ``hil campaign`` on Dask (issue 27, target 5): the variants of a campaign file (default
``campaigns/hill_start.yaml``, all 56; ``--variants N`` cuts it by ``--budget``) run each alone
by ``hil run VARIANT --no-plots`` (a process per variant, as a shell loop would: the peer) and
by ``hil campaign --workers N`` for each N (a LocalCluster: start-up, the worst variants' plot
reruns and the report included), in turn ``--repeats`` times so both sides share the machine's
load.  The per-variant cost on N workers is the campaign's whole-command wall time x N / the
variants (the worker-seconds a variant takes); the target is <= 1.2x the mean wall time of
``hil run --no-plots`` alone, from process start to exit.  Beside it: the same from the
campaign's own "s running variants" figure (without cluster start-up, plot reruns and report),
and CPU seconds (user + sys of the command and every process it waited for: scheduler,
nannies, workers), which a shared machine disturbs less than wall time.

Part 2, the scenario library as a pytest-xdist campaign, scenarios per minute at -n 1 / -n 2.

Each scenario YAML under ``scenarios/`` is one pytest item through ``hil.pytest_plugin``
(virtual time, reference TCU, run folders in pytest's tmp dir).  The campaign is run with
``pytest scenarios/ -n N`` for each N in ``--workers`` (default 1 and 2; 0 means without
xdist), ``--repeats`` times each; the table gives the median wall time (start-up included), the
items run and their verdicts, and scenarios per minute.  Verdicts are the scenarios' own (a
failing check is a result, not a benchmark error).  The load average is printed because the
machine is shared.

    python benchmarks/bench_campaign.py [--variants N] [--campaign FILE] [--skip-library]
        [--workers 1 2] [--repeats 1] [-- extra pytest args]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import resource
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


_CPUACCT = Path("/sys/fs/cgroup/cpuacct")


class CpuMeter:
    """CPU seconds of a command and every process it starts, however they are parented.

    ``hil campaign``'s workers are forked by multiprocessing's fork server, which nobody waits
    for, so ``RUSAGE_CHILDREN`` misses them; a cgroup (v1 ``cpuacct``, root) of its own counts
    them all.  Without one, the rusage of the processes waited for (workers not counted).
    """

    def __init__(self) -> None:
        self.group: Path | None = None
        if os.geteuid() == 0 and (_CPUACCT / "cpuacct.usage").is_file():
            group = _CPUACCT / f"bench-campaign-{os.getpid()}"
            try:
                group.mkdir(exist_ok=True)
                self.group = group
            except OSError:
                self.group = None

    @property
    def complete(self) -> bool:
        return self.group is not None

    def preexec(self) -> None:
        if self.group is not None:
            (self.group / "cgroup.procs").write_text(str(os.getpid()))

    def read(self) -> float:
        if self.group is not None:
            return int((self.group / "cpuacct.usage").read_text()) / 1e9
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    def close(self) -> None:
        if self.group is not None:
            with contextlib.suppress(OSError):
                self.group.rmdir()


def _timed(argv: list[str], meter: CpuMeter) -> tuple[float, float, float | None]:
    """Wall seconds, CPU seconds (user + sys of the command and everything it started: the
    campaign's scheduler, nannies and workers included), and the campaign's own "s running
    variants" figure when it prints one."""
    before = meter.read()
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, preexec_fn=meter.preexec)
    wall = time.perf_counter() - start
    cpu = meter.read() - before
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed: {done.stderr.strip()[-300:]}")
    match = re.search(r"([\d.]+) s running variants", done.stdout)
    return wall, cpu, float(match.group(1)) if match else None


def bench_variants(
    campaign_file: Path, variants: int | None, worker_counts: list[int], repeats: int
) -> bool:
    """Part 1: each variant alone by ``hil run --no-plots``, then by ``hil campaign``; True when
    the target held for every worker count."""
    from hil.campaign import load_campaign
    from hil.campaign.design import design_points
    from hil.campaign.variants import build_task, write_documents

    campaign = load_campaign(campaign_file, budget=variants)
    points = design_points(campaign) if campaign.design is not None else []
    if not points:
        raise SystemExit(f"{campaign_file}: part 1 needs a design (not a search)")
    n = len(points)
    budget = ["--budget", str(variants)] if variants is not None else []
    hil = [sys.executable, "-m", "hil"]
    alone: list[tuple[float, float]] = []
    runs: dict[int, list[tuple[float, float, float]]] = {w: [] for w in worker_counts}
    loads = [os.getloadavg()[0]]
    meter = CpuMeter()
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        folder = Path(tmp)
        scenarios = []
        for i, values in enumerate(points):
            task = build_task(campaign, i, values)
            scenarios.append((task.label, write_documents(task, folder / "variants" / task.label)))
        for repeat in range(repeats):  # alone and on N workers in turn, so they share the load
            for label, scenario in scenarios:
                out = folder / "runs" / f"{label}-{repeat}"
                argv = [*hil, "run", str(scenario), "--out", str(out), "--no-plots"]
                wall, cpu, _ = _timed(argv, meter)
                alone.append((wall, cpu))
            loads.append(os.getloadavg()[0])
            for w in worker_counts:
                out = folder / f"campaign-{w}-{repeat}"
                argv = [*hil, "campaign", str(campaign_file), *budget, "--workers", str(w)]
                wall, cpu, running = _timed([*argv, "--out", str(out), "--no-progress"], meter)
                runs[w].append((wall, cpu, running if running is not None else float("nan")))
                loads.append(os.getloadavg()[0])
    meter.close()
    alone_wall = statistics.fmean(w for w, _ in alone)
    alone_cpu = statistics.fmean(c for _, c in alone)
    print(
        f"campaign benchmark, part 1: {n} variants of {campaign_file.name} "
        f"({campaign.base.name}, virtual time), {repeats} repeat(s), each variant alone and on "
        f"N workers in turn; load average (1 min) {min(loads):.2f}-{max(loads):.2f} "
        f"({os.cpu_count()} cores)"
    )
    print(
        f"  hil run --no-plots of each variant alone: {alone_wall:.3f} s per variant (wall, "
        f"process start to exit; median {statistics.median(w for w, _ in alone):.3f}), "
        f"{alone_cpu:.3f} CPU s"
    )
    if not meter.complete:
        print("  (no cpuacct cgroup: the campaigns' CPU counts only the processes waited for)")
    print(
        f"{'':30s}{'wall s':>8s}{'running s':>10s}{'CPU s':>8s}"
        f"{'per variant x N (whole / running)':>36s}{'ratio to alone':>18s}{'CPU/variant':>13s}"
    )
    met = True
    for w in worker_counts:
        wall = statistics.median(r[0] for r in runs[w])
        cpu = statistics.median(r[1] for r in runs[w])
        running = statistics.median(r[2] for r in runs[w])
        whole_cost, running_cost = wall * w / n, running * w / n
        ratio = whole_cost / alone_wall
        met = met and ratio <= 1.2
        print(
            f"{'hil campaign --workers ' + str(w):30s}{wall:8.1f}{running:10.1f}{cpu:8.1f}"
            f"{whole_cost:>24.3f} / {running_cost:.3f} s"
            f"{ratio:>11.2f}x / {running_cost / alone_wall:.2f}x{cpu / n:>9.3f} s"
        )
    for w in worker_counts:
        wall = statistics.median(r[0] for r in runs[w])
        ratio = wall * w / n / alone_wall
        print(
            f"target: per-variant cost on {w} worker(s) (whole command x {w} / {n}) <= 1.2x "
            f"hil run --no-plots alone: {ratio:.2f}x, {'met' if ratio <= 1.2 else 'NOT met'}"
        )
    return met


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument(
        "--variants",
        type=int,
        help="variants of part 1: the campaign cut by --budget (default: all of its design)",
    )
    parser.add_argument(
        "--campaign",
        type=Path,
        default=ROOT / "campaigns" / "hill_start.yaml",
        help="the campaign of part 1 (a design; cut to --variants by --budget)",
    )
    parser.add_argument("--skip-library", action="store_true", help="part 1 only")
    parser.add_argument("extra", nargs="*", help="extra pytest arguments (after --)")
    args = parser.parse_args()
    bench_variants(args.campaign, args.variants, [n for n in args.workers if n > 0], args.repeats)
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
