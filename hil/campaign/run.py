"""A whole campaign: prepare the output folder, run (or resume) the variants, keep the failed
and worst run folders, write results.csv and report.html.

The output folder (contract): ``campaign.yaml`` (the input, byte for byte), ``results.csv``,
``report.html`` and ``runs/vNNNN/`` for the failed and the worst variants (each a normal run
folder, its input files in ``input/``: ``hil run runs/vNNNN/input/scenario.yaml`` reruns it
alone), and ``.hil-campaign``, which marks the folder as the campaign's own.  Rerunning with
the same folder resumes: variants already in results.csv as passed or failed are not run again
(the campaign file must be the same).  A campaign never writes into a folder it did not make.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

from hil.errors import ConfigError

from .design import design_points
from .executor import Executor, Progress, worker_count
from .model import Campaign, Scalar
from .results import RESULTS_CSV, ResultsFile, format_value, read_results
from .search import objective, run_search
from .variants import VariantTask, build_task
from .worker import VariantOutcome, unzip_folder

__all__ = [
    "CAMPAIGN_COPY",
    "OWNER_MARK",
    "REPORT_HTML",
    "RUNS_DIR",
    "CampaignResult",
    "check_out",
    "run_campaign",
]

CAMPAIGN_COPY = "campaign.yaml"
OWNER_MARK = ".hil-campaign"
"""Marks a folder a campaign created (what it holds: see :func:`check_out`)."""
REPORT_HTML = "report.html"
RUNS_DIR = "runs"


@dataclass
class CampaignResult:
    campaign: Campaign
    out: Path
    outcomes: list[VariantOutcome]
    values: dict[int, dict[str, Scalar]]
    worst: list[int] = field(default_factory=list)
    resumed: int = 0
    wall_s: float = 0.0
    run_s: float = 0.0
    """Wall time of running the variants (without the worst variants' plot reruns and the
    report)."""
    workers: int = 0
    history: list[float] = field(default_factory=list)
    nondeterministic: list[int] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(o.passed for o in self.outcomes)

    def count(self, status: str) -> int:
        return sum(1 for o in self.outcomes if o.status == status)


def _owner_line(campaign: Campaign) -> str:
    """What the marker file holds: the campaign text's digest (a folder of the same file)."""
    digest = hashlib.sha256(campaign.text.encode("utf-8")).hexdigest()
    return f"dct-hil campaign folder; campaign.yaml sha256 {digest}\n"


def check_out(campaign: Campaign, out: Path) -> bool:
    """Whether ``out`` already holds this campaign (a resume); raises ConfigError when it is
    something else.  Writes nothing (the CLI calls it before starting a cluster).

    A campaign writes only into a folder it created (absent or empty before) or one a campaign
    of the same file created: that one holds the marker :data:`OWNER_MARK` with the digest of
    the campaign's text.  A folder of the user's files is never written into, even when one of
    them is a ``campaign.yaml`` equal to the campaign (``--out .`` beside the campaign file):
    a resume replaces ``runs/vNNNN`` and ``report.html``, which there are the user's.
    """
    if not out.exists():
        return False
    if not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a folder; choose another --out")
    mark = out / OWNER_MARK
    try:
        owner = mark.read_text(encoding="utf-8") if mark.is_file() else None
    except (OSError, UnicodeDecodeError):
        owner = ""
    if owner is not None:
        copy = out / CAMPAIGN_COPY
        same = (
            owner == _owner_line(campaign)
            and copy.is_file()
            and copy.read_text(encoding="utf-8") == campaign.text
        )
        if not same:
            raise ConfigError(
                f"{out}: holds another campaign (its campaign.yaml differs from "
                f"{campaign.path}); choose another --out"
            )
        _finished(campaign, out)  # a results.csv that does not read back: refused here too
        return True
    if any(out.iterdir()):
        raise ConfigError(
            f"{out}: exists and is not a campaign folder (a campaign writes only into a folder "
            "it creates or one of its own earlier runs); choose another --out"
        )
    return False


def prepare_out(campaign: Campaign, out: Path) -> None:
    """Create ``out`` with campaign.yaml and the marker, or check that it holds this campaign
    (resume).  The marker goes last: a folder without it is not resumed into."""
    if check_out(campaign, out):
        return
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name, text in ((CAMPAIGN_COPY, campaign.text), (OWNER_MARK, _owner_line(campaign))):
            tmp = out / f".{name.lstrip('.')}.tmp"
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, out / name)
    except OSError as exc:
        raise ConfigError(f"{out}: cannot create the campaign folder ({exc.strerror})") from None


def _finished(campaign: Campaign, out: Path) -> dict[int, tuple[VariantOutcome, dict[str, str]]]:
    """The variants an earlier run finished (results.csv), or ConfigError in one line."""
    try:
        return read_results(out / RESULTS_CSV, campaign)
    except ValueError as exc:
        raise ConfigError(f"{exc}; choose another --out") from None


def run_campaign(
    campaign: Campaign,
    out: Path,
    client: Any,
    *,
    stream: TextIO | None = None,
    progress: bool = True,
    command: str = "",
) -> CampaignResult:
    """Run ``campaign`` on ``client`` into ``out`` (created, or resumed) and write the report."""
    stream = stream if stream is not None else sys.stderr
    prepare_out(campaign, out)
    done = _finished(campaign, out)
    start = time.perf_counter()
    results = ResultsFile(out / RESULTS_CSV, campaign)
    outcomes: dict[int, VariantOutcome] = {}
    values_of: dict[int, dict[str, Scalar]] = {}
    total = campaign.design.count if campaign.design else campaign.search.budget  # type: ignore[union-attr]
    bar = Progress(total, 0, stream, force=False) if progress else None
    resumed = 0

    def finished(task: VariantTask, outcome: VariantOutcome) -> None:
        outcomes[task.index] = outcome
        results.append(outcome, values_of[task.index])
        if outcome.folder_zip is not None:
            _keep_folder(out, task, outcome.folder_zip)
        if bar is not None:
            bar.update(outcome.status)

    executor = Executor(client, finished)

    def evaluate(points: Sequence[Mapping[str, Scalar]], first_index: int) -> list[VariantOutcome]:
        nonlocal resumed
        todo: list[VariantTask] = []
        for i, values in enumerate(points):
            index = first_index + i
            values_of[index] = dict(values)
            earlier = done.get(index)
            if earlier is not None and earlier[1] == {
                k: format_value(v) for k, v in values.items()
            }:
                outcomes[index] = earlier[0]
                resumed += 1
                if bar is not None:
                    bar.update("resumed")
                continue
            todo.append(build_task(campaign, index, values))
        executor.run(todo)
        return [outcomes[first_index + i] for i in range(len(points))]

    history: list[float] = []
    try:
        if campaign.design is not None:
            evaluate(design_points(campaign), 0)
        else:
            counter = [0]

            def batch(points: list[dict[str, Scalar]]) -> list[VariantOutcome]:
                first = counter[0]
                counter[0] += len(points)
                return evaluate(points, first)

            history, _ = run_search(campaign, batch)
    finally:
        if bar is not None:
            bar.close()
        ordered = [(outcomes[i], values_of[i]) for i in sorted(outcomes)]
        results.rewrite_sorted(ordered)
    result = CampaignResult(
        campaign,
        out,
        [outcomes[i] for i in sorted(outcomes)],
        {i: values_of[i] for i in sorted(outcomes)},
        resumed=resumed,
        workers=worker_count(client),
        history=history,
    )
    result.run_s = time.perf_counter() - start
    result.worst = rank_worst(campaign, result.outcomes)[: campaign.report.worst]
    from .report import figure_sections, write_report

    # the report's charts need only the outcomes: drawn here while the workers rerun the
    # worst variants with plots (the client waited idle for them before)
    reruns = _start_worst(result, executor)
    figures = figure_sections(result)
    _finish_worst(result, reruns)
    result.wall_s = time.perf_counter() - start
    write_report(result, out / REPORT_HTML, command=command, figures=figures)
    return result


def _keep_folder(out: Path, task: VariantTask, data: bytes) -> None:
    """Unpack a variant's zipped run folder into runs/vNNNN (replacing an older copy)."""
    runs = out / RUNS_DIR
    runs.mkdir(exist_ok=True)
    target = runs / task.label
    tmp = runs / f".{task.label}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    unzip_folder(data, tmp)
    shutil.rmtree(target, ignore_errors=True)
    os.replace(tmp, target)


@dataclass
class _Reruns:
    """The worst variants' plot reruns in flight (see :func:`_start_worst`)."""

    executor: Executor
    futures: dict[Any, VariantTask]


def _start_worst(result: CampaignResult, executor: Executor) -> _Reruns | None:
    """Start rerunning the worst variants with plots (unless their folder has them from a
    resumed run), to keep their folders; :func:`_finish_worst` waits for them and checks that
    each rerun reproduced the first result (determinism)."""
    campaign = result.campaign
    tasks = []
    for index in result.worst:
        if (result.out / RUNS_DIR / f"v{index:04d}" / "vehicle.png").is_file():
            continue
        task = build_task(campaign, index, result.values[index])
        tasks.append(replace(task, keep=True, plots=True))
    if not tasks:
        return None
    first = {o.index: o for o in result.outcomes}

    def kept(task: VariantTask, outcome: VariantOutcome) -> None:
        if outcome.folder_zip is not None:
            _keep_folder(result.out, task, outcome.folder_zip)
        before = first[task.index]
        if outcome.status != before.status or dict(outcome.metrics) != {
            k: v for k, v in dict(before.metrics).items()
        }:
            result.nondeterministic.append(task.index)

    reruns = Executor(executor.client, kept, executor.token)
    return _Reruns(reruns, reruns.submit(tasks, suffix="-plots"))


def _finish_worst(result: CampaignResult, reruns: _Reruns | None) -> None:
    if reruns is not None:
        reruns.executor.gather(reruns.futures)


def rank_worst(campaign: Campaign, outcomes: Sequence[VariantOutcome]) -> list[int]:
    """Variant indices from worst to best (errors excluded: they have no run to show).

    Ranked by the report's ``rank`` (a check's margin, lowest first; a metric, highest or
    lowest first), else by the search's objective, else: failed first (most failed checks
    first), then by the margin of the check that failed most often (lowest first).
    """
    ran = [o for o in outcomes if o.status != "error"]
    spec = campaign.report
    search = campaign.search
    if spec.rank_kind != "default":
        goal = "min_margin" if spec.rank_kind == "margin" else spec.rank_kind
        from .model import Search

        probe = Search(goal, spec.rank_target, 1)
        return [o.index for o in sorted(ran, key=lambda o: (objective(probe, o), o.index))]
    if search is not None:
        return [o.index for o in sorted(ran, key=lambda o: (objective(search, o), o.index))]
    fails = {name: sum(1 for o in ran if _failed(o, name)) for name in campaign.check_names}
    tight = max(campaign.check_names, key=lambda n: fails[n], default=None)

    def key(o: VariantOutcome) -> tuple[int, int, float, int]:
        n_failed = sum(1 for c in o.checks if c.passed is False)
        check = o.check(tight) if tight is not None else None
        margin = check.margin if check is not None and check.margin is not None else -1e300
        return (0 if o.status == "failed" else 1, -n_failed, margin, o.index)

    return [o.index for o in sorted(ran, key=key)]


def _failed(o: VariantOutcome, name: str) -> bool:
    c = o.check(name)
    return c is not None and c.passed is False
