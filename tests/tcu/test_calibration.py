"""Calibration loading: values, bare names and paths, and one-line errors naming file and key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from hil.errors import ConfigError
from hil.tcu.calibration import CALIBRATIONS_DIR, load_calibration

SHIPPED = CALIBRATIONS_DIR / "paper_dsg.yaml"


def test_paper_calibration_values() -> None:
    cal = load_calibration("paper_dsg")
    gb = cal.gearbox
    assert [gb.ratios[g] for g in "123456R"] == [3.462, 2.05, 1.3, 0.902, 0.914, 0.756, 3.99]
    assert [gb.final_drives[g] for g in "123456R"] == [4.059] * 4 + [3.136] * 3
    assert gb.overall_ratio(-1) == pytest.approx(-3.99 * 3.136)
    assert (cal.clutch.kiss_point_bar, cal.clutch.torque_per_bar_nm) == (0.8, 60.0)
    r = cal.rails
    assert (r.engaged_mm, r.engaged_threshold_mm, r.neutral_band_mm, r.sync_point_mm) == (
        8,
        6,
        1,
        3,
    )


def test_bare_name_and_path_give_the_same(tmp_path: Path) -> None:
    copy = tmp_path / "mine.yaml"
    copy.write_text(SHIPPED.read_text())
    a, b = load_calibration("paper_dsg"), load_calibration(copy)
    assert a.source != b.source
    assert a.schedule == b.schedule and a.gearbox == b.gearbox


def _broken(tmp_path: Path, edit) -> Path:  # type: ignore[no-untyped-def]
    data = yaml.safe_load(SHIPPED.read_text())
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["clutch"].pop("kiss_point_bar"), r"clutch\.kiss_point_bar: missing"),
        (
            lambda d: d["launch"].update(creep_torque_nm="lots"),
            r"launch\.creep_torque_nm: expected a number",
        ),
        (
            lambda d: d["shift"].update(fill_ms=math.inf),
            r"line \d+: inf is not a finite number",  # refused where YAML reads it
        ),
        (lambda d: d["rails"].update(extra=1), r"rails\.extra: unknown key"),
        (lambda d: d["gearbox"]["ratios"].pop("R"), r"gearbox\.ratios\.R: missing"),
        (
            lambda d: d["gearbox"]["ratios"].update({"3": 2.5}),
            r"gearbox\.ratios\.3: overall ratios",
        ),
        (
            lambda d: d["schedule"]["downshift_kmh"]["2-1"].__setitem__(6, 30.0),
            r"downshift_kmh\.2-1\[6\].*no hysteresis",
        ),
        (
            lambda d: d["schedule"]["upshift_kmh"]["1-2"].pop(),
            r"upshift_kmh\.1-2: needs one value per",
        ),
        (
            lambda d: d["timeouts"].update(sync_retries=2.5),
            r"timeouts\.sync_retries: expected an integer",
        ),
        (
            lambda d: d["launch"].update(pedal_pct=[0, 50, 40, 60, 100]),
            r"launch\.pedal_pct\[2\]: breakpoints",
        ),
    ],
)
def test_errors_name_file_and_key(tmp_path: Path, edit, message: str) -> None:  # type: ignore[no-untyped-def]
    path = _broken(tmp_path, edit)
    with pytest.raises(ConfigError, match=message) as info:
        load_calibration(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text


def test_missing_file_and_bad_yaml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"not found .*shipped: paper_dsg"):
        load_calibration("no_such_car")
    bad = tmp_path / "x.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match=r"x\.yaml: line \d"):
        load_calibration(bad)
