"""Campaigns on a Dask LocalCluster: results, kept run folders, worker independence, retries of
a killed worker's variant, resume."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cloudpickle
import pytest

from hil.campaign import dask_client, load_campaign, run_campaign, variant_seed
from hil.campaign.executor import Progress
from hil.cli import main

from . import killer


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def test_grid_campaign_writes_results_runs_and_report(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    path = write_campaign()
    out = tmp_path / "out"
    result = run_campaign(load_campaign(path), out, client, progress=False)
    assert (out / "campaign.yaml").read_text() == path.read_text()
    rows = _rows(out)
    assert [r["variant"] for r in rows] == ["0", "1", "2", "3"]
    assert [(r["pedal"], r["grade"]) for r in rows] == [
        ("10", "0"),
        ("10", "25"),
        ("60", "0"),
        ("60", "25"),
    ]
    assert [int(r["seed"]) for r in rows] == [variant_seed(7, i) for i in range(4)]
    # on 25 % the car rolls back: the roll-back check fails there, with a negative margin
    for r in rows:
        rolled = r["grade"] == "25"
        assert r["passed: no roll-back"] == ("false" if rolled else "true")
        margin = float(r["margin: no roll-back"])
        assert (margin < 0) == rolled
        assert margin == pytest.approx(float(r["value: no roll-back"]) + 0.5)
        assert float(r["margin: moving"]) == pytest.approx(float(r["vmax_kmh"]) - 2)
        assert r["status"] == ("failed" if rolled else "passed")
    assert not result.passed
    # failed variants keep their run folders, with the input files that rerun them alone
    kept = sorted(p.name for p in (out / "runs").iterdir())
    assert kept == ["v0001", "v0003"]
    for name in kept:
        folder = out / "runs" / name
        assert {"summary.json", "can.blf", "trace.csv", "junit.xml"} <= {
            p.name for p in folder.iterdir()
        }
        assert (folder / "input" / "scenario.yaml").is_file()
    # the worst variant (report.worst: 1) was rerun with plots, reproducing its result
    assert result.worst[0] in (1, 3)
    assert (out / "runs" / f"v{result.worst[0]:04d}" / "vehicle.png").is_file()
    assert result.nondeterministic == []
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Pass/fail map" in html and "Worst variants" in html
    assert "hil run " in html and "input/scenario.yaml" in html
    # self-contained: figures inline, nothing fetched, no scripts
    assert html.count("src='data:image/png;base64,") >= 4  # map, margins, vmax, worst plots
    assert "http://" not in html and "https://" not in html and "<script" not in html
    # a kept variant reruns alone (the report's command) with the same result
    kept = out / "runs" / "v0003"
    rerun = tmp_path / "rerun"
    code = main(["run", str(kept / "input" / "scenario.yaml"), "--out", str(rerun), "--no-plots"])
    assert code == 1  # v0003 rolls back
    first = json.loads((kept / "summary.json").read_text())
    again = json.loads((rerun / "summary.json").read_text())
    assert again["metrics"] == first["metrics"] and again["checks"] == first["checks"]
    assert (rerun / "can.blf").read_bytes() == (kept / "can.blf").read_bytes()


def test_results_do_not_depend_on_the_number_of_workers(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    campaign = load_campaign(write_campaign())
    run_campaign(campaign, tmp_path / "two", client, progress=False)
    with dask_client(workers=1) as one:
        run_campaign(campaign, tmp_path / "one", one, progress=False)
    assert (tmp_path / "one" / "results.csv").read_bytes() == (
        tmp_path / "two" / "results.csv"
    ).read_bytes()
    for variant in ("v0001", "v0003"):
        a = (tmp_path / "one" / "runs" / variant / "can.blf").read_bytes()
        b = (tmp_path / "two" / "runs" / variant / "can.blf").read_bytes()
        assert a == b


def test_resume_skips_finished_variants(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    campaign = load_campaign(write_campaign())
    out = tmp_path / "out"
    run_campaign(campaign, out, client, progress=False)
    complete = (out / "results.csv").read_bytes()
    # as if interrupted after two variants: their rows are there, the others are not
    lines = complete.decode().splitlines(keepends=True)
    (out / "results.csv").write_text("".join(lines[:3]), encoding="utf-8")
    result = run_campaign(campaign, out, client, progress=False)
    assert result.resumed == 2
    assert (out / "results.csv").read_bytes() == complete
    again = run_campaign(campaign, out, client, progress=False)
    assert again.resumed == 4


def test_an_output_folder_of_another_campaign_is_refused(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    from hil.errors import ConfigError

    out = tmp_path / "out"
    run_campaign(load_campaign(write_campaign()), out, client, progress=False)
    other = write_campaign(
        (tmp_path / "c.yaml").read_text().replace("seed: 7", "seed: 8"), "d.yaml"
    )
    with pytest.raises(ConfigError, match="holds another campaign"):
        run_campaign(load_campaign(other), out, client, progress=False)


@pytest.mark.parametrize(("times", "status"), [(1, "failed"), (2, "error")])
def test_a_killed_worker_costs_its_variant_one_retry(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path, times: int, status: str
) -> None:
    cloudpickle.register_pickle_by_value(killer)
    markers = tmp_path / "markers"
    markers.mkdir()
    plugin = killer.KillOnStart("v0003", str(markers), times)
    client.register_plugin(plugin)
    try:
        out = tmp_path / "out"
        result = run_campaign(load_campaign(write_campaign()), out, client, progress=False)
    finally:
        client.unregister_worker_plugin(plugin.name)
        cloudpickle.unregister_pickle_by_value(killer)
    assert len(list(markers.iterdir())) == times  # the worker died once, or twice
    by_index = {o.index: o for o in result.outcomes}
    assert by_index[3].status == status
    if status == "error":
        assert "died 2 times" in by_index[3].error
    # the campaign went on: every other variant ran normally
    assert [by_index[i].status for i in (0, 1, 2)] == ["passed", "failed", "passed"]
    assert _rows(out)[3]["status"] == status


def test_progress_bar_shows_count_and_eta() -> None:
    stream = io.StringIO()
    ticks = iter([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    bar = Progress(4, 0, stream, force=True, clock=lambda: next(ticks))
    for _ in range(2):
        bar.update("passed")
    bar.close()
    text = stream.getvalue()
    assert "2/4" in text and "<" in text  # tqdm's [elapsed<remaining] is the ETA
    plain = io.StringIO()
    ticks2 = iter([0.0, 11.0, 22.0])
    line = Progress(4, 0, plain, clock=lambda: next(ticks2))
    line.update("passed")
    assert plain.getvalue() == "1/4 variants, ETA 00:00:33\n"


SEARCH = """\
campaign: worst_grade
base: base.yaml
seed: 3
parameters:
  grade:
    path: road.grade_pct
    range: [0, 30]
  pedal:
    path: timeline[2].pedal_pct
    values: [20, 40, 60]
search:
  minimise_margin: no roll-back
  budget: 10
  population: 5
report:
  worst: 1
  metrics: [vmax_kmh]
"""


def test_search_hunts_the_lowest_margin_within_the_budget(
    client: Any, write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    from hil.campaign.search import objective

    campaign = load_campaign(write_campaign(SEARCH))
    out = tmp_path / "out"
    result = run_campaign(campaign, out, client, progress=False)
    rows = _rows(out)
    assert len(rows) == len(result.history) == 10  # population 5, one generation after it
    assert all(0 <= float(r["grade"]) <= 30 and r["pedal"] in ("20", "40", "60") for r in rows)
    margins = [float(r["margin: no roll-back"]) for r in rows]
    assert result.history == margins  # the objective is the margin
    # the worst variant is the one with the lowest margin, and it is a steep one
    assert result.worst == [margins.index(min(margins))]
    assert objective(campaign.search, result.outcomes[result.worst[0]]) == min(margins)  # type: ignore[arg-type]
    # deterministic: with the same seed the search asks for the same variants, so a rerun
    # into the same folder finds every one of them in results.csv
    resumed = run_campaign(campaign, out, client, progress=False)
    assert resumed.resumed == 10


def _distributed_handler_levels() -> list[int]:
    import logging

    return [h.level for h in logging.getLogger("distributed").handlers]


def test_dask_logs_nothing_at_error_level_in_the_workers(client: Any) -> None:
    """A worker's heartbeat that races the scheduler's close at shutdown is logged by Dask at
    ERROR with a traceback ("Failed to communicate with scheduler during heartbeat"); the local
    cluster keeps Dask's log handlers at CRITICAL in every worker, so a finished campaign ends
    on its own lines (a variant's problems are its error rows).  (Without it a worker's
    ``logger.exception`` prints its traceback on the campaign's stderr.)"""
    import logging

    levels = client.run(_distributed_handler_levels)
    assert levels and all(v and set(v) == {logging.CRITICAL} for v in levels.values()), levels
