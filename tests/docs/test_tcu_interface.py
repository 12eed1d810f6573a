"""docs/tcu-interface.md and the Scenarios how-to's smoke test (docs/howto/scenarios.md) stay
what the DBCs, map, vehicle file and the reference runs say: every generated region is rendered
afresh and compared, and the generator is shown to notice a changed source (so the comparison
can fail)."""

from __future__ import annotations

import importlib.util
import re
import shutil
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]
GENERATOR = ROOT / "tools" / "gen_tcu_interface.py"
REGENERATE = "run `python tools/gen_tcu_interface.py` and commit the result"


def _load_generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_tcu_interface", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


gen = _load_generator()


@pytest.fixture(scope="module")
def ctx():
    """The shipped sources; the two reference runs are made once for the module."""
    return gen.Context()


@pytest.mark.parametrize("document", ["docs/tcu-interface.md", "docs/howto/scenarios.md"])
def test_every_generated_region_is_current(ctx, document: str) -> None:
    path = ROOT / document
    stale = gen.stale_regions(path, ctx)
    assert not stale, f"{document}: generated regions out of date: {', '.join(stale)}; {REGENERATE}"


def test_the_document_uses_every_renderer_and_only_known_regions() -> None:
    used = set(gen.regions((ROOT / "docs" / "tcu-interface.md").read_text(encoding="utf-8")))
    used |= set(gen.regions(gen.SCENARIOS_PAGE.read_text(encoding="utf-8")))
    assert used == set(gen.RENDERERS)


def test_the_smoke_test_shown_is_the_shipped_launch_and_shift_file() -> None:
    readme = gen.SCENARIOS_PAGE.read_text(encoding="utf-8")
    body = gen.regions(readme)["smoke-test"]
    match = re.fullmatch(r"```yaml\n(.*)```\n", body, re.DOTALL)
    assert match is not None
    shipped = (ROOT / "scenarios" / "launch_and_shift.yaml").read_text(encoding="utf-8")
    assert match.group(1) == shipped


def test_test_your_own_tcu_links_the_document() -> None:
    page = (ROOT / "docs" / "howto" / "own-tcu.md").read_text(encoding="utf-8")
    chapter = page.split("\n## ", 1)[0]
    assert "(../tcu-interface.md)" in chapter


def test_a_changed_dbc_shows_in_the_message_table(tmp_path: Path) -> None:
    dbc = tmp_path / "dbc"
    shutil.copytree(ROOT / "dbc", dbc)
    plant = dbc / "plant_io.dbc"
    text = plant.read_text(encoding="utf-8")
    assert 'BA_ "GenMsgCycleTime" BO_ 640 10;' in text
    plant.write_text(
        text.replace('BA_ "GenMsgCycleTime" BO_ 640 10;', 'BA_ "GenMsgCycleTime" BO_ 640 20;')
    )
    changed = gen.Context(gen.Sources(signal_map=dbc / "default_map.yaml"))
    shipped = gen.Context()
    row = next(
        line for line in gen.render_messages(changed).splitlines() if "`TCU_CLUTCH_CMD`" in line
    )
    assert "| 20 ms |" in row and "60 ms (3 cycles)" in row
    assert gen.render_messages(changed) != gen.render_messages(shipped)


def test_a_changed_vehicle_file_shows_in_the_dynamics_table(tmp_path: Path) -> None:
    vehicle = tmp_path / "car.yaml"
    text = (ROOT / "plant" / "vehicles" / "paper_dsg.yaml").read_text(encoding="utf-8")
    vehicle.write_text(text.replace("dead_time_s: 0.010", "dead_time_s: 0.020"), encoding="utf-8")
    rendered = gen.render_dynamics(gen.Context(gen.Sources(vehicle=vehicle)))
    assert "| `clutches.dead_time_s` | 0.02 | s |" in rendered
    assert (
        "| clutch pressure command → pressure (and capacity) | 20 ms | 50 ms | 110 ms |" in rendered
    )


def test_an_unknown_region_is_an_error(ctx) -> None:
    text = "<!-- BEGIN GENERATED no-such-table -->\n<!-- END GENERATED no-such-table -->\n"
    with pytest.raises(gen.GenerationError, match="no-such-table"):
        gen.regenerate(text, ctx, where="x.md")


def test_output_speed_is_wheel_rpm_as_the_dbc_says(ctx) -> None:
    """The DBC comment's 8.842 x km/h, against what the bench really sends."""
    run = ctx.reference_run
    speed = run.column("speed_kmh")
    for t, values in run.signal_frames(0x300)[::200]:
        kmh = speed[run.index_at(t)]
        if kmh > 5.0:
            assert values["OutputSpeed"] == pytest.approx(8.842 * kmh, abs=0.5)


def test_one_bad_crc_opens_the_clutch_command_for_two_frames(ctx) -> None:
    """The document's "what one bad frame does": invalid at once, 20 ms of zero command."""
    run = ctx.bad_crc_run
    events = [e for e in run.events if e["message"] == "TCU_CLUTCH_CMD"]
    assert [(e["valid"], e["reason"]) for e in events[-2:]] == [("0", "bad_crc"), ("1", "ok")]
    assert float(events[-1]["time_s"]) - float(events[-2]["time_s"]) == pytest.approx(0.020)
    rendered = gen.render_bad_frame(ctx)
    assert "invalid for 20 ms" in rendered and "20 ms at 0" in rendered


def test_main_check_reports_a_stale_region(tmp_path: Path, monkeypatch, capsys) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text(
        "text\n<!-- BEGIN GENERATED buses -->\nold\n<!-- END GENERATED buses -->\n",
        encoding="utf-8",
    )
    monkeypatch.setattr(gen, "DOCUMENT", doc)
    monkeypatch.setattr(gen, "SCENARIOS_PAGE", doc)
    monkeypatch.setattr(gen, "ROOT", tmp_path)
    assert gen.main(["--check"]) == 1
    assert "stale generated regions: buses" in capsys.readouterr().out
    assert gen.main([]) == 0
    assert gen.main(["--check"]) == 0
    assert "| `vehicle` | `dbc/vehicle.dbc` | 500 kbit/s |" in doc.read_text(encoding="utf-8")
