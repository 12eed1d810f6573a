"""An error about a file names what the file is: a campaign is not "the scenario", a TCU
description's alias is not refused "in scenarios".

The campaign loader read its file through the scenario reader (a FIFO was "cannot read the
scenario", a 15 MB campaign "the scenario is 14,889,031 bytes") and then read it a second time
without the input limits; the YAML composer's alias line named scenarios for every file.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hil.cli import main

ALIASES = "a: &x [1, 2]\nb: *x\n"


def _one_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_campaign_that_is_a_fifo_is_called_a_campaign(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fifo = tmp_path / "c.yaml"
    os.mkfifo(fifo)
    out = tmp_path / "out"
    line = _one_error(["campaign", str(fifo), "--out", str(out)], capsys)
    assert line == f"error: {fifo}: cannot read the campaign: a FIFO, not a regular file"
    assert not out.exists()


def test_a_campaign_too_large_is_called_a_campaign(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    big = tmp_path / "c.yaml"
    big.write_text("campaign: c\n" + "# padding\n" * 500_000)
    out = tmp_path / "out"
    line = _one_error(["campaign", str(big), "--out", str(out)], capsys)
    assert line.startswith(f"error: {big}: the campaign is ") and "the limit is" in line
    assert not out.exists()


def test_an_alias_in_a_tcu_description_does_not_name_scenarios(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    desc = tmp_path / "d.yaml"
    desc.write_text(ALIASES)
    line = _one_error(["describe", str(desc)], capsys)
    assert (
        line
        == f"error: {desc}: line 2: YAML aliases (*name) are not supported; write the value out"
    )


def test_a_pdx_that_is_a_fifo_is_named_for_what_it_is(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """It was "no PDX file" for a FIFO that is there (and a FIFO must never be opened)."""
    shipped = Path(__file__).resolve().parents[2] / "hil" / "tcu" / "tcu_description_odx.yaml"
    fifo = tmp_path / "tcu.pdx"
    os.mkfifo(fifo)
    desc = tmp_path / "d.yaml"
    text = shipped.read_text()
    assert "pdx: reference.pdx" in text
    desc.write_text(text.replace("pdx: reference.pdx", f"pdx: {fifo}"))
    line = _one_error(["describe", str(desc)], capsys)
    assert line.endswith(f"cannot read PDX file {fifo}: a FIFO, not a regular file"), line
    assert f"{desc}: line " in line


@pytest.mark.parametrize("written", ["1e3", "1.0e3"])
def test_the_exponent_hint_says_what_yaml_reads_as_a_number(
    written: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The hint said "YAML needs a '.' in 1.0e3", and 1.0e3 is text to YAML too."""
    import yaml

    assert isinstance(yaml.safe_load(written), str)
    assert yaml.safe_load("1.0e+3") == 1000.0
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        f"scenario: s\nduration_s: {written}\ntimeline:\n  - {{at_s: 0.0, selector: P}}\n"
    )
    line = _one_error(["run", str(scenario), "--out", str(tmp_path / "run")], capsys)
    assert f"duration_s: expected a number, got '{written}'" in line, line
    assert "1.0e+3, not 1e3 or 1.0e3" in line
    assert not (tmp_path / "run").exists()
