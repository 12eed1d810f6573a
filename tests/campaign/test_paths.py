"""Parameter paths: parsing and writing into scenario data."""

from __future__ import annotations

import pytest

from hil.campaign.paths import PathError, parse_path, set_value


def test_parse_documents_keys_indices_and_selectors() -> None:
    p = parse_path("faults[label=clutch lost].start_s")
    assert p.document == "scenario"
    assert p.steps == ("faults", ("label", "clutch lost"), "start_s")
    assert parse_path("vehicle:vehicle.mass_kg").document == "vehicle"
    c = parse_path("calibration:schedule.upshift_kmh.1-2[6]")
    assert c.document == "calibration"
    assert c.steps == ("schedule", "upshift_kmh", "1-2", 6)
    assert parse_path("engine.torque_map.torque_nm[3][10]").steps[-2:] == (3, 10)


@pytest.mark.parametrize(
    "text", ["", "vehicle:", "[0].x", "a..b", ".a", "timeline[1]pedal", "faults[label=x]", "a[x"]
)
def test_bad_paths_are_refused(text: str) -> None:
    with pytest.raises(PathError):
        parse_path(text)


def test_set_value_writes_creates_and_selects() -> None:
    data = {
        "timeline": [{"at_s": 0.0}, {"at_s": 1.0, "pedal_pct": 10}],
        "faults": [{"label": "a", "start_s": 1.0}, {"label": "b", "start_s": 2.0}],
    }
    set_value(data, parse_path("timeline[1].pedal_pct"), 55)
    set_value(data, parse_path("faults[label=b].duration_s"), 0.5)
    set_value(data, parse_path("road.adhesion"), 0.3)  # creates road:
    assert data["timeline"][1]["pedal_pct"] == 55
    assert data["faults"][1] == {"label": "b", "start_s": 2.0, "duration_s": 0.5}
    assert data["road"] == {"adhesion": 0.3}


@pytest.mark.parametrize(
    ("path", "problem"),
    [
        ("timeline[5].at_s", "has 2 items, no [5]"),
        ("faults[label=zz].start_s", "no item with label = 'zz'"),
        ("timeline.at_s", "is not a mapping"),
        ("road[0]", "is not a list"),
    ],
)
def test_set_value_explains_misfits(path: str, problem: str) -> None:
    data = {"timeline": [{"at_s": 0.0}, {"at_s": 1.0}], "faults": [], "road": {"grade_pct": 1}}
    with pytest.raises(PathError, match=problem.replace("[", r"\[").replace("]", r"\]")):
        set_value(data, parse_path(path), 1)
