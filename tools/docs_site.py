"""The documentation site's pages that come from the code, and the pages that live outside docs/.

``mkdocs.yml`` names ``tools/mkdocs_hooks.py``, which calls :func:`generated_pages` on every
build, so the reference cannot go stale: the CLI pages are ``hil.cli.build_parser()``'s own help,
the key index is the key tuples the loaders accept (and, for the loaders built on
``hil.yaml_source``, every ``Node.mapping(allowed)`` call read from their source), the DTC and
DID tables are ``hil.tcu.dtc`` / ``hil.uds.description`` and the vocabulary is
``hil.description.vocabulary``.  Documents kept beside what they describe (scenarios/README.md,
the foreign matrices' READMEs, docker/README.md) are read from where they are
(:data:`EXTERNAL_PAGES`), so their authors edit one file and the site follows.
``tests/docs/test_site.py`` builds the site with ``--strict`` and holds these pages to the code.

    python tools/docs_site.py --out DIR   # write the generated pages into DIR to read them
"""

from __future__ import annotations

import argparse
import ast
import importlib
import io
import os
import sys
from collections.abc import Callable, Iterable, Mapping
from contextlib import redirect_stdout
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from a checkout: use this checkout's packages
    sys.path.insert(0, str(ROOT))

#: Repository file -> its page on the site (documents that live beside what they describe).
EXTERNAL_PAGES: Mapping[str, str] = {
    "scenarios/README.md": "reference/scenario-format.md",
    "dbc/foreign/README.md": "matrices/mqb.md",
    "dbc/foreign_hkmc/README.md": "matrices/hkmc.md",
    "dbc/foreign_fd/README.md": "matrices/fd-arxml.md",
    "docker/README.md": "howto/docker.md",
}

_HELP_COLUMNS = "100"  # argparse wraps to $COLUMNS: fixed, so the page does not follow a terminal


def _help(parser: argparse.ArgumentParser) -> str:
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = _HELP_COLUMNS
    try:
        out = io.StringIO()
        with redirect_stdout(out):
            parser.print_help()
        return out.getvalue().rstrip() + "\n"
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved


def subcommands() -> dict[str, argparse.ArgumentParser]:
    """``hil``'s subcommands, in the order ``hil --help`` lists them."""
    from hil.cli import build_parser

    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise RuntimeError("hil.cli.build_parser() has no subcommands")


def cli_page() -> str:
    """The command line: ``hil --help`` and every subcommand's ``--help``, verbatim."""
    from hil.cli import build_parser

    parts = [
        "# Command line reference\n",
        "Generated at build time from `hil.cli.build_parser()`: each block is exactly what the "
        "command's `--help` prints.  Exit codes: 0 every check passed, 1 a check failed, "
        "2 bad input (one line naming the file, entry and problem).\n",
        "## hil\n",
        f"```text\n{_help(build_parser())}```\n",
    ]
    for name, sub in subcommands().items():
        parts.append(f"## hil {name}\n")
        parts.append(f"```text\n{_help(sub)}```\n")
    return "\n".join(parts)


def _key_table(title: str, where: str, doc: str, keys: Iterable[str]) -> str:
    rows = "\n".join(f"| `{k}` | {title} | [{doc}](../{doc}) |" for k in keys)
    head = "| key | where | documented in |\n|---|---|---|"
    return f"### {title}\n\nAccepted by `{where}`.\n\n{head}\n{rows}\n"


#: File kinds whose keys are declared by a :mod:`hil.config.schema` table: (heading, the
#: table's module and name, the page that explains the file, the label of its rows).
SCHEMAS: tuple[tuple[str, str, str, str], ...] = (
    ("Signal map (the bench's)", "hil.config.signal_map:SIGNAL_MAP", "howto/own-dbc.md", "map"),
    ("TCU map (the reference TCU's)", "hil.config.tcu_map:TCU_MAP", "tcu-interface.md", "tcu map"),
    ("TCU description", "hil.config.description:DESCRIPTION", "tcu-description.md", "description"),
    ("Campaign file", "hil.config.campaign:CAMPAIGN", "campaign-format.md", "campaign"),
)


def schema_tables(spec: str) -> list[tuple[str, object]]:
    """(dotted path in the file, table) of every level of the schema ``module:NAME``."""
    from hil.config.schema import walk

    module_name, _, name = spec.partition(":")
    return list(walk(getattr(importlib.import_module(module_name), name)))


def key_sections() -> list[tuple[str, list[tuple[str, str, str, tuple[str, ...]]]]]:
    """(file kind, [(section, code that accepts it, page that explains it, keys)]) per kind."""
    from hil.scenario.loader import TOP_KEYS
    from hil.scenario.sections.checks import CHECK_KINDS, STATS
    from hil.scenario.sections.faults import (
        ACTUATOR_PARAMS,
        CAN_PARAMS,
        FAULT_COMMON,
        SENSOR_PARAMS,
    )
    from hil.scenario.sections.limits import VALIDATOR_KEYS
    from hil.scenario.sections.timeline import TIMELINE_KEYS
    from hil.scenario.sections.windows import CALIBRATED_KEYS, WINDOW_KEYS
    from hil.scenario.uds_actions import UDS_ACTION_KEYS

    sc = "reference/scenario-format.md"
    fault_tables = (CAN_PARAMS, SENSOR_PARAMS, ACTUATOR_PARAMS)
    faults = sorted(
        {
            *FAULT_COMMON,
            *(k for table in fault_tables for req, opt in table.values() for k in (*req, *opt)),
        }
    )
    kinds = sorted({kind for table in fault_tables for kind in table})
    checks = (*CHECK_KINDS, *VALIDATOR_KEYS, *WINDOW_KEYS, *CALIBRATED_KEYS, "name", "stat")
    schema_kinds = [
        (heading, [
            (f"{label}: {path or 'top level'}", spec.replace(":", "."), doc,
             tuple(k.name for k in table.keys if k.refused is None))  # type: ignore[attr-defined]
            for path, table in schema_tables(spec)
        ])
        for heading, spec, doc, label in SCHEMAS
    ]
    return [
        ("Scenario file", [
            ("scenario: top level", "hil.scenario.loader.TOP_KEYS", sc, TOP_KEYS),
            ("timeline: entry", "hil.scenario.sections.timeline.TIMELINE_KEYS", sc,
             TIMELINE_KEYS),
            ("timeline: uds action", "hil.scenario.uds_actions.UDS_ACTION_KEYS", sc,
             tuple(UDS_ACTION_KEYS)),
            ("faults: entry", "hil.scenario.sections.faults", sc, tuple(faults)),
            ("faults: kind", "hil.scenario.sections.faults", sc, tuple(kinds)),
            ("checks: entry", "hil.scenario.sections.checks", sc, tuple(dict.fromkeys(checks))),
            ("measure: statistic", "hil.scenario.sections.checks.STATS", sc, STATS),
        ]),
        *schema_kinds,
    ]


def schema_page_section(heading: str, spec: str, doc: str) -> str:
    """One file kind's reference from its schema: every level with each key's value, default
    and meaning (and the rules that tie keys together)."""
    from hil.config.schema import Table, markdown

    parts = [
        f"## {heading}\n",
        f"Generated from the schema `{spec.replace(':', '.')}` (hil.config), the one place the "
        f"file's keys are declared; explained in [{doc}](../{doc}).\n",
    ]
    for path, table in schema_tables(spec):
        assert isinstance(table, Table)
        parts.append(markdown(path, table))
    return "\n".join(parts)


#: Loaders whose keys are checked through ``hil.yaml_source.Node.mapping(allowed)``.
MAPPING_LOADERS = (
    "hil.scenario.loader",
    "hil.scenario.sections.header",
    "hil.scenario.sections.tcu",
    "hil.scenario.sections.timeline",
    "hil.scenario.sections.faults",
    "hil.scenario.sections.allow",
    "hil.scenario.sections.checks",
    "hil.scenario.sections.uds",
    "hil.scenario.sections.limits",
)


def accepted_keys(module_name: str) -> dict[str, tuple[str, ...]]:
    """Function -> the keys its ``.mapping(...)`` calls allow, read from the module's source.

    The complement of :func:`key_sections`' readable grouping: every call is found (the
    arguments are literal strings and the module's key tuples, ``*``-spread), so a key added
    to any level of a loader shows in the index without this file changing."""
    module = importlib.import_module(module_name)
    tree = ast.parse(Path(module.__file__ or "").read_text(encoding="utf-8"))
    found: dict[str, list[str]] = {}

    def values(node: ast.expr) -> list[str]:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return [node.value]
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return [v for element in node.elts for v in values(element)]
        if isinstance(node, ast.Starred):
            return values(node.value)
        if isinstance(node, ast.Name):
            value = getattr(module, node.id, None)
            if isinstance(value, (tuple, list, frozenset, set, dict)):
                return [str(v) for v in value]
        return []  # a local variable: its parts are module tuples listed elsewhere

    class Visit(ast.NodeVisitor):
        def __init__(self) -> None:
            self.where: list[str] = []

        def visit_FunctionDef(self, node: ast.FunctionDef) -> None:
            self.where.append(node.name)
            self.generic_visit(node)
            self.where.pop()

        visit_AsyncFunctionDef = visit_FunctionDef  # type: ignore[assignment]

        def visit_ClassDef(self, node: ast.ClassDef) -> None:
            self.where.append(node.name)
            self.generic_visit(node)
            self.where.pop()

        def visit_Call(self, node: ast.Call) -> None:
            func = node.func
            if isinstance(func, ast.Attribute) and func.attr == "mapping" and node.args:
                keys = found.setdefault(".".join(self.where) or "<module>", [])
                keys.extend(k for k in values(node.args[0]) if k not in keys)
            self.generic_visit(node)

    Visit().visit(tree)
    return {where: tuple(keys) for where, keys in found.items() if keys}


def _accepted_section() -> str:
    parts = [
        "## Every key, by the code that reads it\n",
        "The same keys grouped by the function of the loader that accepts them (read from "
        "each `Node.mapping(...)` call), so nothing a loader takes is missing above.\n",
    ]
    for module_name in MAPPING_LOADERS:
        parts.append(f"### {module_name}\n")
        parts.append("| section (function) | keys |\n|---|---|")
        for where, keys in accepted_keys(module_name).items():
            label = where.rsplit(".", 1)[-1].strip("_")
            keys_text = ", ".join(f"`{k}`" for k in keys)
            parts.append(f"| {label} (`{where}`) | {keys_text} |")
        parts.append("")
    return "\n".join(parts)


def keys_page() -> str:
    """Every key of every file kind, read from the schemas (hil.config) and the key tuples the
    other loaders check against."""
    parts = [
        "# Key index\n",
        "Every key a file may hold, generated at build time from the schemas the configuration "
        "files are read by (`hil.config`: each key with its value, default and meaning) and the "
        "key lists the other loaders accept.  An unknown key is refused in one line, "
        "`FILE: line N: path.to.key: problem`, naming the keys that are allowed.  Each section "
        "links the page that explains the file; the search box finds a key by name.\n",
    ]
    schema_headings = {heading: (spec, doc) for heading, spec, doc, _ in SCHEMAS}
    for kind, sections in key_sections():
        if kind in schema_headings:
            parts.append(schema_page_section(kind, *schema_headings[kind]))
            continue
        parts.append(f"## {kind}\n")
        for title, where, doc, keys in sections:
            parts.append(_key_table(title, where, doc, keys))
    parts.append(_accepted_section())
    return "\n".join(parts)


def diagnostics_page() -> str:
    """The reference TCU's DTCs and DIDs and the description vocabulary, from the code."""
    from hil.description import vocabulary
    from hil.tcu.dtc import dtc_table_markdown
    from hil.uds.description import did_table_markdown

    vocab = [
        ("FAULT_CLASSES", "fault class"),
        ("DID_NAMES", "DID name"),
        ("CAPABILITIES", "capability"),
        ("LIMP_HOME_KINDS", "limp_home"),
        ("STATUS_FIELDS", "status field"),
    ]
    parts = [
        "# DTCs, DIDs and the description vocabulary\n",
        "Generated at build time: the DTC table from `hil.tcu.dtc.DTC_TABLE`, the DID table "
        "from `hil.uds.description.DIDS` (the reference TCU), the vocabulary from "
        "`hil.description.vocabulary` (what a [TCU description](../tcu-description.md) may "
        "name).  How to read them over UDS: [Diagnostics](../howto/diagnostics.md).\n",
        "## Reference TCU: DTCs\n",
        dtc_table_markdown().rstrip() + "\n",
        "## Reference TCU: DIDs\n",
        did_table_markdown().rstrip() + "\n",
        "## Description vocabulary\n",
    ]
    for name, heading in vocab:
        parts.append(f"### {heading}\n")
        table = getattr(vocabulary, name)
        parts.append(vocabulary.vocabulary_table_markdown(table, heading).rstrip() + "\n")
    return "\n".join(parts)


def benchmark_outputs() -> list[Path]:
    """The kept benchmark outputs, newest first (their names carry the date)."""
    return sorted((ROOT / "docs").glob("benchmarks-*.txt"), reverse=True)


def benchmarks_page() -> str:
    """Every kept benchmark output, verbatim, newest first."""
    parts = [
        "# Benchmark outputs\n",
        "The outputs the [performance figures](../performance.md) are read from, verbatim "
        "(`docs/benchmarks-*.txt`, newest first; each says which commit and load it ran at).\n",
    ]
    for path in benchmark_outputs():
        text = path.read_text(encoding="utf-8").rstrip()
        parts.append(f"## {path.stem}\n")
        parts.append(f"````text\n{text}\n````\n")
    return "\n".join(parts)


#: Site path -> renderer of the page generated at build time.
GENERATED: Mapping[str, Callable[[], str]] = {
    "reference/cli.md": cli_page,
    "reference/keys.md": keys_page,
    "reference/diagnostics.md": diagnostics_page,
    "reference/benchmark-outputs.md": benchmarks_page,
}


def generated_pages() -> dict[str, str]:
    """Site path -> Markdown of every generated page."""
    return {uri: render() for uri, render in GENERATED.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder to write the pages into")
    args = parser.parse_args(argv)
    for uri, text in generated_pages().items():
        target = args.out / uri
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
        print(target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
