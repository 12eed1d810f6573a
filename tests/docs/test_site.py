"""The documentation site builds with warnings as errors, and its reference is the code's.

The site is built once per module with ``mkdocs build --strict`` (the CI step) into a temporary
folder; the pages generated from the code (tools/docs_site.py) are then looked for in the built
HTML and in the search index, so a subcommand, an option or a key the code has and the site
lacks fails here.  Skipped when MkDocs is not installed (``pip install -e ".[docs]"``)."""

from __future__ import annotations

import html
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("mkdocs")
pytest.importorskip("material")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import docs_site  # noqa: E402


def _page(site: Path, uri: str) -> str:
    return (site / uri.removesuffix(".md") / "index.html").read_text(encoding="utf-8")


def _search_text(site: Path) -> str:
    index = json.loads((site / "search" / "search_index.json").read_text(encoding="utf-8"))
    return "\n".join(f"{d['title']}\n{d['text']}" for d in index["docs"])


def test_every_subcommand_and_option_is_on_the_cli_page_and_in_the_search(site: Path) -> None:
    page = _page(site, "reference/cli.md")
    search = _search_text(site)
    subs = docs_site.subcommands()
    assert {"run", "tcu", "replay", "campaign"} <= set(subs)
    for name, parser in subs.items():
        assert f"hil {name}" in page, name
        for action in parser._actions:
            for option in action.option_strings:
                assert html.escape(option) in page, f"hil {name} {option}"
                assert option in search, f"hil {name} {option} not in the search index"
        if parser.description:
            words = " ".join(parser.description.split()[:6])
            assert words in " ".join(html.unescape(page).split()), name


def test_every_key_of_every_file_kind_is_in_the_key_index_and_the_search(site: Path) -> None:
    page = html.unescape(_page(site, "reference/keys.md"))
    search = _search_text(site)
    from hil.campaign.loader import TOP_KEYS as CAMPAIGN_KEYS
    from hil.scenario.loader import TOP_KEYS as SCENARIO_KEYS

    listed = {k for _, sections in docs_site.key_sections() for *_, keys in sections for k in keys}
    for module_name in docs_site.MAPPING_LOADERS:
        accepted = docs_site.accepted_keys(module_name)
        assert accepted, module_name
        listed |= {k for keys in accepted.values() for k in keys}
    assert set(SCENARIO_KEYS) | set(CAMPAIGN_KEYS) <= listed
    for key in listed:
        assert f"<code>{key}</code>" in page, key
        assert key in search, key


def test_dtc_and_did_tables_are_the_codes(site: Path) -> None:
    from hil.tcu.dtc import UDS_NUMBERS, Dtc, iso_text
    from hil.uds.description import DIDS

    page = _page(site, "reference/diagnostics.md")
    for code in Dtc:
        assert code.name in page and iso_text(UDS_NUMBERS[code]) in page, code.name
    for did in DIDS:
        assert f"0x{did.did:04X}" in page, did.name


def test_every_benchmark_output_is_on_the_site_verbatim(site: Path) -> None:
    page = html.unescape(_page(site, "reference/benchmark-outputs.md"))
    outputs = docs_site.benchmark_outputs()
    assert outputs
    for path in outputs:
        first = next(line for line in path.read_text(encoding="utf-8").splitlines() if line.strip())
        assert first.strip() in page, path.name


def test_every_page_is_in_the_nav(site: Path) -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))

    def walk(items: list) -> list[str]:
        out: list[str] = []
        for item in items:
            for value in item.values() if isinstance(item, dict) else [item]:
                out.extend(walk(value) if isinstance(value, list) else [value])
        return out

    nav = set(walk(config["nav"]))
    pages = {*docs_site.GENERATED, *docs_site.EXTERNAL_PAGES.values()}
    pages |= {p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")}
    assert pages <= nav, f"pages not in mkdocs.yml's nav: {sorted(pages - nav)}"
    for uri in nav:
        assert (site / uri.removesuffix(".md")).is_dir() or uri == "index.md", uri


def test_readme_is_the_front_door() -> None:
    """At most 200 lines: what it is, the two quick-start commands, one picture, where next;
    every file it links exists, and the site's pages say the same two commands."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme.count("\n") <= 200
    commands = readme.split("## Quick start", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    assert "hil run scenarios/launch_and_shift.yaml" in commands and "pytest" in commands
    for page in ("index.md", "getting-started.md"):
        assert commands in (ROOT / "docs" / page).read_text(encoding="utf-8"), page
    assert readme.count("![") == 1
    targets = re.findall(r"\]\(([^)#\s]+)[^)]*\)", readme)
    assert "docs/getting-started.md" in targets
    for target in targets:
        if not re.match(r"^[a-z]+:", target):
            assert (ROOT / target).exists(), f"README.md links {target}, which does not exist"


def test_a_link_to_a_missing_file_fails_the_strict_build(tmp_path: Path) -> None:
    """--strict is what keeps the site honest: shown to fail on a page linking nothing."""
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "index.md").write_text("# x\n\n[gone](nothing-here.md)\n", encoding="utf-8")
    (tmp_path / "mkdocs.yml").write_text(
        "site_name: t\ntheme: {name: material}\nplugins: [search]\n", encoding="utf-8"
    )
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "s")],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )
    assert done.returncode != 0 and "nothing-here.md" in done.stderr


def test_the_hook_module_loads_without_mkdocs_running() -> None:
    hooks = ROOT / "tools" / "mkdocs_hooks.py"
    spec = importlib.util.spec_from_file_location("mkdocs_hooks", hooks)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(module.on_files) and callable(module.on_page_markdown)
