"""results.csv read back for a resume: a row cut by an interruption is run again, a file the
campaign cannot have written is refused in one line (no AttributeError, no ``_csv.Error``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from hil.campaign import load_campaign
from hil.campaign.model import Campaign
from hil.campaign.results import ResultsFile, read_results
from hil.campaign.run import check_out, prepare_out
from hil.campaign.worker import CheckOutcome, VariantOutcome
from hil.cli import main
from hil.errors import ConfigError

VALUES = [{"pedal": 10, "grade": 0}, {"pedal": 10, "grade": 25}, {"pedal": 60, "grade": 0}]


def _outcome(index: int) -> VariantOutcome:
    return VariantOutcome(
        index,
        1000 + index,
        "passed",
        metrics=(("vmax_kmh", 12.5 + index),),
        checks=(
            CheckOutcome("moving", True, 12.5 + index, 10.5 + index, ""),
            CheckOutcome("no roll-back", True, 0.0, 0.5, ""),
        ),
    )


def _write(campaign: Campaign, path: Path, n: int) -> bytes:
    results = ResultsFile(path, campaign)
    for i in range(n):
        results.append(_outcome(i), VALUES[i])
    results.close()
    return path.read_bytes()


@pytest.fixture
def campaign(write_campaign: Callable[..., Path]) -> Campaign:
    return load_campaign(write_campaign())


def test_a_last_row_cut_short_is_run_again(campaign: Campaign, tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    full = _write(campaign, path, 3)
    lines = full.splitlines(keepends=True)
    for cut in (1, len(lines[3]) // 2, len(lines[3]) - 1):  # a few bytes, half, all but \n
        path.write_bytes(b"".join(lines[:3]) + lines[3][:cut])
        done = read_results(path, campaign)
        assert sorted(done) == [0, 1]  # variant 2 runs again
        assert done[1][0] == _outcome(1) and done[1][1] == {"pedal": "10", "grade": "25"}
        # appending after the cut does not glue the new row onto the cut one
        results = ResultsFile(path, campaign)
        results.append(_outcome(2), VALUES[2])
        results.close()
        assert path.read_bytes() == full


def test_a_row_with_missing_or_extra_fields_is_run_again(
    campaign: Campaign, tmp_path: Path
) -> None:
    path = tmp_path / "results.csv"
    lines = _write(campaign, path, 3).decode().splitlines(keepends=True)
    short = ",".join(lines[2].split(",")[:5]) + "\n"
    long = lines[3].rstrip("\n") + ",extra\n"
    path.write_text(lines[0] + lines[1] + short + long, encoding="utf-8")
    assert sorted(read_results(path, campaign)) == [0]


def test_a_field_of_200000_characters_is_one_line(campaign: Campaign, tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    lines = _write(campaign, path, 2).decode().splitlines(keepends=True)
    huge = lines[2].replace(",passed,", "," + "x" * 200_000 + ",", 1)
    path.write_text(lines[0] + lines[1] + huge, encoding="utf-8")
    with pytest.raises(ValueError) as info:
        read_results(path, campaign)
    assert str(info.value) == (
        f"{path}: line 3: not a results file this campaign wrote "
        "(field larger than field limit (131072))"
    )


def test_hil_campaign_refuses_it_before_a_cluster_starts(
    write_campaign: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_campaign()
    campaign = load_campaign(path)
    out = tmp_path / "out"
    prepare_out(campaign, out)  # the campaign's own folder, as an earlier run left it
    lines = _write(campaign, out / "results.csv", 2).decode().splitlines(keepends=True)
    (out / "results.csv").write_text(lines[0] + lines[1] + "1," + "y" * 200_000 + "\n")
    before = (out / "results.csv").read_bytes()
    with pytest.raises(ConfigError, match="line 3: not a results file"):
        check_out(campaign, out)
    # the CLI: one line, exit 2, the file untouched (check_out runs before the cluster starts)
    assert main(["campaign", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {out / 'results.csv'}: line 3: ")
    assert err.rstrip().endswith("; choose another --out")
    assert (out / "results.csv").read_bytes() == before


def test_an_error_text_is_bounded_when_written(campaign: Campaign, tmp_path: Path) -> None:
    path = tmp_path / "results.csv"
    results = ResultsFile(path, campaign)
    results.append(VariantOutcome(0, 1, "error", error="e" * 300_000), VALUES[0])
    results.close()
    assert read_results(path, campaign) == {}  # read back (an error row runs again)
    assert len(path.read_text()) < 5_000
