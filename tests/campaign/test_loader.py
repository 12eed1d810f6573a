"""Campaign files: the valid shape, and one `file: line N:` error for every mistake."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from hil.campaign import load_campaign
from hil.campaign.design import design_points
from hil.campaign.variants import build_task
from hil.errors import ConfigError

from .conftest import GRID


def test_grid_campaign_loads(write_campaign: Callable[..., Path]) -> None:
    c = load_campaign(write_campaign())
    assert c.name == "pedal_grade"
    assert c.parameter_names == ("pedal", "grade")
    assert c.check_names == ("moving", "no roll-back")
    assert c.design is not None and c.design.count == 4
    assert c.base_data["scenario"] == "short_launch"
    assert c.report.map_params == ("pedal", "grade")


def test_variant_documents_are_a_standalone_scenario(write_campaign: Callable[..., Path]) -> None:
    from hil.scenario import load_scenario

    c = load_campaign(write_campaign())
    points = design_points(c)
    task = build_task(c, 3, points[3])
    assert task.values == (("pedal", 60), ("grade", 25))
    folder = write_campaign().parent / "variant"
    folder.mkdir()
    from hil.campaign.variants import write_documents

    scenario = load_scenario(write_documents(task, folder))
    assert scenario.name == "pedal_grade-v0003"
    assert scenario.seed == task.seed
    assert dict(scenario.initial)["grade_pct"] == 25
    assert [ch.value for ch in scenario.changes if ch.channel == "pedal_pct"] == [60]


def test_vehicle_and_calibration_parameters(write_campaign: Callable[..., Path]) -> None:
    path = write_campaign(
        """\
        campaign: cal
        base: base.yaml
        parameters:
          mass:
            path: vehicle:vehicle.mass_kg
            values: [1200, 1500]
          upshift:
            path:
              - calibration:schedule.upshift_kmh.1-2[2]
              - calibration:schedule.upshift_kmh.1-2[3]
            range: [21, 22]
            count: 2
        design: grid
        """
    )
    c = load_campaign(path)
    assert c.vehicle_data is not None and c.calibration_data is not None
    task = build_task(c, 0, {"mass": 1500, "upshift": 22.0})
    files = dict(task.documents)
    assert set(files) == {"scenario.yaml", "vehicle.yaml", "calibration.yaml"}
    assert "mass_kg: 1500" in files["vehicle.yaml"]
    assert "calibration: calibration.yaml" in files["scenario.yaml"]


def test_budget_sizes_designs_and_grids(write_campaign: Callable[..., Path]) -> None:
    lhs = write_campaign(GRID.replace("design: grid", "design: {lhs: 5}"), "lhs.yaml")
    assert load_campaign(lhs).design.count == 5  # type: ignore[union-attr]
    assert load_campaign(lhs, budget=9).design.count == 9  # type: ignore[union-attr]
    grid = write_campaign(
        GRID.replace("values: [0, 25]", "range: [0, 20]\n    count: 2"), "grid.yaml"
    )
    assert load_campaign(grid).design.count == 4  # type: ignore[union-attr]
    big = load_campaign(grid, budget=11)  # pedal keeps its 2 values; grade gets 5 points
    assert big.design.count == 10  # type: ignore[union-attr]
    assert big.parameters[1].grid_values() == (0.0, 5.0, 10.0, 15.0, 20.0)


def test_random_and_lhs_are_seeded(write_campaign: Callable[..., Path]) -> None:
    text = GRID.replace("values: [0, 25]", "distribution: {uniform: [0, 20]}")
    for design in ("{random: 6}", "{lhs: 6}"):
        path = write_campaign(text.replace("design: grid", f"design: {design}"), "r.yaml")
        first, again = design_points(load_campaign(path)), design_points(load_campaign(path))
        assert first == again
        assert len(first) == 6
        assert all(0 <= p["grade"] <= 20 and p["pedal"] in (10, 60) for p in first)
    lhs = design_points(load_campaign(path))
    # a Latin hypercube puts one sample in each sixth of the range
    assert sorted(int(p["grade"] // (20 / 6)) for p in lhs) == [0, 1, 2, 3, 4, 5]
    reseeded = write_campaign(
        text.replace("seed: 7", "seed: 8").replace("design: grid", "design: {lhs: 6}")
    )
    assert design_points(load_campaign(reseeded)) != lhs


BAD = [
    ("campaign: x\n", "line 1: missing required key 'base'"),
    (GRID.replace("seed: 7", "sed: 7"), "line 4: unknown key 'sed' (did you mean 'seed'?)"),
    (GRID.replace("base.yaml", "nope.yaml"), "line 3: base: file"),
    (
        GRID.replace("timeline[2].pedal_pct", "timeline[9].pedal_pct"),
        "line 7: parameters.pedal: timeline[9].pedal_pct: timeline has 3 items, no [9]",
    ),
    (
        GRID.replace("values: [0, 25]", "values: [0, 55]"),
        "line 11: parameters.grade.values: the value 55 makes an invalid scenario: "
        "variant scenario.yaml: line",
    ),
    (
        GRID.replace("values: [0, 25]", "range: [0, 25]"),
        "line 12: design: a grid needs values or a range with count; parameter 'grade' has a "
        "range without count",
    ),
    (GRID.replace("design: grid", "design: {lhs: 0}"), "line 12: design.lhs: 0 is below"),
    (GRID.replace("design: grid\n", ""), "a campaign needs exactly one of 'design' or 'search'"),
    (
        GRID.replace("    values: [10, 60]", "    values: [10, 60]\n    range: [1, 2]"),
        "line 7: parameters.pedal: a parameter needs exactly one of values, range, distribution",
    ),
    (
        GRID + "search: {minimise_margin: moving, budget: 4}\n",
        "a campaign needs exactly one of 'design' or 'search'",
    ),
    (
        GRID.replace("design: grid", "search: {minimise_margin: movin, budget: 8}"),
        "line 12: search.minimise_margin: no check named 'movin'",
    ),
    (
        GRID.replace("design: grid", "search: {maximise: vmax, budget: 8}"),
        "line 12: search.maximise: unknown metric 'vmax'",
    ),
    (
        GRID.replace("  worst: 1", "  map: [pedal, pedal]"),
        "line 14: report.map: the map needs two different parameters",
    ),
    (GRID.replace("pedal:\n", "1pedal:\n"), "parameter name '1pedal' must be an identifier"),
    (GRID.replace("pedal:\n", "vmax_kmh:\n"), "parameter name 'vmax_kmh' is taken"),
    (GRID + "checks: [moving, flying]\n", "line 16: checks[1]: the base scenario has no check"),
    (
        GRID + "set: {duration_s: -1}\n",  # set: is to blame, not the parameter tried first
        "line 16: set: the base with these set: values is invalid: /",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_campaigns_name_file_and_line(
    write_campaign: Callable[..., Path], text: str, message: str
) -> None:
    path = write_campaign(text)
    with pytest.raises(ConfigError) as info:
        load_campaign(path)
    text_of = str(info.value)
    assert text_of.startswith(f"{path}: line "), text_of
    assert message in text_of, text_of
    assert "\n" not in text_of


def test_a_not_applicable_check_is_n_a_in_results_csv_and_reads_back(
    write_campaign: Callable[..., Path], tmp_path: Path
) -> None:
    """results.csv keeps the third outcome: ``n/a`` is neither passed nor failed, and a resumed
    campaign reads it back as not applicable (not as a failure)."""
    from hil.campaign.report import _check_cell
    from hil.campaign.results import ResultsFile, read_results
    from hil.campaign.worker import CheckOutcome, VariantOutcome

    c = load_campaign(write_campaign())
    moving, roll_back = c.check_names
    outcome = VariantOutcome(
        0,
        7,
        "passed",
        checks=(
            CheckOutcome(moving, True, 12.5, 11.5, ">= 1"),
            CheckOutcome(roll_back, None, None, None, "not applicable"),
        ),
    )
    path = tmp_path / "results.csv"
    results = ResultsFile(path, c)
    results.append(outcome, dict(build_task(c, 0, design_points(c)[0]).values))
    results.close()
    row = path.read_text().splitlines()[1].split(",")
    header = path.read_text().splitlines()[0].split(",")
    assert row[header.index(f"passed: {roll_back}")] == "n/a"
    assert row[header.index(f"passed: {moving}")] == "true"
    ((back, _),) = read_results(path, c).values()
    assert [ch.passed for ch in back.checks] == [True, None]
    assert "n/a" in _check_cell(None, None) and "cp" in _check_cell(True, 1.0)


def test_a_budget_is_bounded_before_anything_is_allocated(
    write_campaign: Callable[..., Path],
) -> None:
    grid = write_campaign(GRID.replace("values: [0, 25]", "range: [0, 20]\n    count: 2"))
    with pytest.raises(ConfigError) as info:
        load_campaign(grid, budget=1_000_000_000)
    assert str(info.value) == "--budget 1000000000: must be 1 to 1,000,000 variants"
    # the largest budget sizes a grid by a root, not by counting up to it (pedal keeps its two
    # values: grade gets 500,000 points)
    from hil.campaign.loader import MAX_VARIANTS, _fit_grid

    params = load_campaign(grid).parameters
    assert _fit_grid(params, MAX_VARIANTS)[1].count == 500_000
    three = (params[1], params[1], params[1])
    assert _fit_grid(three, MAX_VARIANTS)[0].count == 100  # 100**3 = 1,000,000
    assert _fit_grid(three, 999_999)[0].count == 99


VEHICLE_CAMPAIGN = """\
campaign: heavy
base: heavy_base.yaml
parameters:
  mass:
    path: vehicle:vehicle.mass_kg
    values: [1200, 1500]
design: grid
"""

ALIAS_BOMB = "".join(
    f"{a}: &{a} [{', '.join([f'*{b}'] * 9) if b else ', '.join(['1'] * 9)}]\n"
    for a, b in zip("abcdefgh", ["", *"abcdefg"], strict=True)
)


@pytest.mark.parametrize(
    ("vehicle", "problem"),
    [
        (ALIAS_BOMB, "line 2: invalid YAML: YAML aliases (*name) are not supported"),
        ("x: " + "[" * 5000 + "]" * 5000 + "\n", "line 1: invalid YAML: nested deeper than 64"),
    ],
    ids=["alias-bomb", "deep"],
)
def test_a_hostile_vehicle_file_is_one_line(
    write_campaign: Callable[..., Path], vehicle: str, problem: str
) -> None:
    """The vehicle file a campaign varies is read with the bounded reader ``hil run`` uses
    (a bare safe_load gave a RecursionError, and the alias bomb no answer in 20 s)."""
    from .conftest import BASE

    path = write_campaign(VEHICLE_CAMPAIGN)
    hostile = path.parent / "hostile.yaml"
    hostile.write_text(vehicle, encoding="utf-8")
    base = BASE.replace("duration_s: 2\n", "duration_s: 2\nvehicle: hostile.yaml\n")
    (path.parent / "heavy_base.yaml").write_text(base, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_campaign(path)
    assert str(info.value).startswith(f"{hostile}: {problem}"), str(info.value)
    assert "\n" not in str(info.value)


def test_a_vehicle_path_naming_no_key_is_blamed_on_the_path(
    write_campaign: Callable[..., Path],
) -> None:
    """A misspelt key in a ``vehicle:`` path is the path's fault, said on the path's line with
    the closest key (before: on the domain's line, of a file named 'variant vehicle.yaml')."""
    path = write_campaign(
        """\
        campaign: typo
        base: base.yaml
        parameters:
          mass:
            path: vehicle:vehicle.mass_kgg
            range: [1200, 1500]
            count: 2
        design: grid
        """
    )
    with pytest.raises(ConfigError) as info:
        load_campaign(path)
    message = str(info.value)
    assert message.startswith(
        f"{path}: line 5: parameters.mass.path: vehicle:vehicle.mass_kgg: the vehicle file has "
        "no key 'mass_kgg' (did you mean 'mass_kg'?) (expected "
    ), message
    assert "variant" not in message and "\n" not in message
