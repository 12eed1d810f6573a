"""Errors that name the right thing (issue 24 item 8): each problem is said as what it is, in
one line naming the file (and the line or entry)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.codec import BusDatabase, MessageSettings
from hil.can.e2e import E2EConfig
from hil.cli import main
from hil.errors import DbcError

ROOT = Path(__file__).resolve().parents[2]
PROTECTED = (
    'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: A\n\nBO_ 256 M: 8 A\n'
    ' SG_ M_CRC : 0|8@1+ (1,0) [0|255] "" A\n'
    ' SG_ M_Counter : 8|4@1+ (1,0) [0|15] "" A\n'
    ' SG_ Speed : 16|16@1+ (1,0) [0|65535] "" A\n'
)


@pytest.mark.parametrize("profile", ["vw_crc8_h2f", "autosar_p02"])
def test_a_profile_that_needs_a_data_id_list_asks_for_it(profile: str, tmp_path: Path) -> None:
    path = tmp_path / "m.dbc"
    path.write_text(PROTECTED)
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"M": MessageSettings(e2e=E2EConfig(profile=profile))})
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}: message M: signal M_CRC: ")
    assert f"profile {profile} needs the message's DataIDList" in text
    assert "e2e.data_id_list" in text and "give e2e.data_id for" not in text


def test_a_profile_with_a_data_id_asks_for_the_data_id(tmp_path: Path) -> None:
    path = tmp_path / "m.dbc"
    path.write_text(PROTECTED)
    with pytest.raises(DbcError, match=r"no data ID for its CRC .* give e2e.data_id"):
        BusDatabase.load(path, messages={"M": MessageSettings(e2e=E2EConfig())})


def test_a_check_naming_an_unknown_uds_label_names_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "scenario: labels\nduration_s: 1\ntimeline:\n  - {at_s: 0.0, selector: D}\n"
        "  - {at_s: 0.5, uds: read_dtcs, label: dtcs}\nchecks:\n"
        "  - {name: answered, uds_response: dtc, positive: true}\n"
    )
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and not out.exists(), err
    assert err[0].startswith(f"error: {path}: line 7: checks[0].uds_response: "), err
    assert "no timeline UDS request labelled 'dtc' (labels: 'dtcs')" in err[0]


def test_a_campaign_set_that_breaks_the_base_is_blamed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """set: duration_s: 2 cuts the base before its fault: the error names set:, not the
    parameter that happens to be tried first."""
    campaign = tmp_path / "c.yaml"
    base = ROOT / "scenarios" / "faults" / "clutch_cmd_stop.yaml"
    campaign.write_text(
        f"campaign: cut\nbase: {base}\nset:\n  duration_s: 2\n"
        "parameters:\n  pedal:\n    path: timeline[2].pedal_pct\n    values: [20, 30]\n"
        "design: grid\n"
    )
    out = tmp_path / "out"
    assert main(["campaign", str(campaign), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and not out.exists(), err
    assert err[0].startswith(f"error: {campaign}: line 4: set: "), err
    assert "the base with these set: values is invalid" in err[0] and "pedal" not in err[0]
    # the base scenario file is named by its own path, not as the temporary variant copy
    assert f"invalid: {base}: faults[0].start_s: " in err[0], err
    assert "variant scenario.yaml" not in err[0], err
