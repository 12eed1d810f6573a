"""docs/design.md's "Where each part lives" against the tree: each package's table names every
module the package holds and nothing it does not, so a newcomer's map cannot go stale when a
module is split, moved or added."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "docs" / "design.md"
#: Heading of each table -> the package folder it maps.
PACKAGES = {
    "A run (`hil/scenario/`)": "hil/scenario",
    "The scenario file (`hil/scenario/sections/`)": "hil/scenario/sections",
    "The bench (`hil/bench/`)": "hil/bench",
    "The configuration (`hil/config/`)": "hil/config",
    "The reference TCU (`hil/tcu/`)": "hil/tcu",
}


def _tables() -> dict[str, str]:
    """Heading -> the text of its subsection (to the next heading)."""
    text = DESIGN.read_text(encoding="utf-8")
    parts = re.split(r"^### (.+)$", text, flags=re.MULTILINE)
    return {parts[i].strip(): parts[i + 1].split("\n## ")[0] for i in range(1, len(parts), 2)}


def _named(section: str) -> set[str]:
    """The modules named in the first column of a section's table."""
    names: set[str] = set()
    for line in section.splitlines():
        if line.startswith("| `"):
            first = line.split("|")[1]
            names.update(re.findall(r"`([\w/]+\.py)`", first))
    return names


@pytest.mark.parametrize("heading", list(PACKAGES))
def test_each_package_table_names_exactly_its_modules(heading: str) -> None:
    tables = _tables()
    assert heading in tables, f"docs/design.md has no section '### {heading}'"
    folder = ROOT / PACKAGES[heading]
    modules = {p.name for p in folder.glob("*.py") if p.name != "__init__.py"}
    named = _named(tables[heading])
    assert not named - modules, f"{heading} names modules that are not there: {named - modules}"
    assert not modules - named, f"{heading} leaves out {sorted(modules - named)}"


def test_the_other_modules_named_exist() -> None:
    named = _named(_tables()["Elsewhere"])
    assert named and all((ROOT / name).is_file() for name in named), named
