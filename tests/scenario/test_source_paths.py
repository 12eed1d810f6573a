"""The two parser paths of :func:`hil.scenario.source.load_yaml_text` are one behaviour.

Scenarios are parsed by libyaml when it is installed and by PyYAML's pure-Python parser
otherwise (and whenever libyaml refuses a file); one composer holds the guards for both.  These
tests hold the paths to the same accepted files, the same trees (values, lines, paths) and the
same error lines, and check that a big timeline loads whole.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from hil.errors import ScenarioError
from hil.scenario.loader import load_scenario_text
from hil.scenario.source import Node, load_yaml_text

ROOT = Path(__file__).resolve().parents[2]
HAS_LIBYAML = getattr(yaml, "__with_libyaml__", False)
needs_libyaml = pytest.mark.skipif(not HAS_LIBYAML, reason="PyYAML built without libyaml")


def _shape(node: Node) -> object:
    """Everything a tree says: each value with its line, key line and path."""
    if isinstance(node.value, dict):
        inner: object = {k: _shape(v) for k, v in node.value.items()}
    elif isinstance(node.value, list):
        inner = [_shape(v) for v in node.value]
    else:
        inner = (type(node.value).__name__, node.value)
    return (inner, node.line, node.key_line, node.path, node.file)


def _outcome(text: str, libyaml: bool) -> object:
    try:
        return _shape(load_yaml_text(text, "f.yaml", libyaml=libyaml))
    except ScenarioError as exc:
        return ("error", str(exc))


MALFORMED = [
    ("a: [1\n", "line 2: invalid YAML"),
    ("a: 1\n b: 2\n", "invalid YAML"),
    ("a: 'open\n", "invalid YAML"),
    ("- a\nb: 1\n", "invalid YAML"),
    ("a: 1\na: 2\n", "line 2: duplicate key 'a' (first given on line 1)"),
    ("t:\n  - {x: 1, x: 2}\n", "line 2: t[0]: duplicate key 'x'"),
    ("a: &x 1\nb: *x\n", "line 2: YAML aliases"),
    ("a: &x 1\nb: &x 2\n", "line 2: invalid YAML: second occurrence"),
    ("a: {<<: {b: 1}}\n", "merge keys"),
    ("a: !!python/object/apply:os.system [ls]\n", "the tag"),
    ("a: !!python/name:os.system\n", "could not determine a constructor"),
    ("a: !!binary '%%%'\n", "unsupported value"),
    ("a: 2024-01-01\n", "unsupported value"),
    ("", "line 1: the file is empty"),
    ("# only a comment\n", "line 1: the file is empty"),
    ("a: 1\n---\nb: 2\n", "line 3: one scenario per file"),
    ("? [1, 2]\n: x\n", "expected a plain value"),
    ("1: x\n", "keys must be names, got 1"),
    ("a: 1.0e+300\n", "out of range"),
    ("a: " + "9" * 5000 + "\n", "out of range"),
    ("a: b\0c\n", "line 1: the character #x0000 is not allowed"),
    ("x: " + "[" * 100_000 + "]" * 100_000 + "\n", "line 1: nested deeper than 64 levels"),
    ("x:\n" + "".join("  " * i + "- \n" for i in range(1, 80)), "nested deeper than 64"),
    ("a: [1, 2]\nb: *nope\n---\n", "line 2: YAML aliases"),  # guards come first, in order
    ("a: 1\na: 2\n---\nb: 1\n", "line 4: one scenario per file"),  # documents before values
]


@pytest.mark.parametrize(("text", "message"), MALFORMED)
def test_malformed_yaml_is_the_same_error_line_on_both_paths(text: str, message: str) -> None:
    fast, pure = _outcome(text, libyaml=True), _outcome(text, libyaml=False)
    assert fast == pure
    assert isinstance(pure, tuple) and pure[0] == "error", pure
    assert str(pure[1]).startswith("f.yaml: line "), pure
    assert message in str(pure[1])
    assert "\n" not in str(pure[1])


def _shipped_yaml() -> list[Path]:
    files = [
        p
        for folder in ("scenarios", "campaigns", "tests", "examples", "dbc")
        for p in sorted((ROOT / folder).rglob("*.y*ml"))
        if p.suffix in (".yaml", ".yml")
    ]
    assert len(files) > 20
    return files


def test_every_yaml_file_of_the_project_is_the_same_tree_on_both_paths() -> None:
    for path in _shipped_yaml():
        text = path.read_text(encoding="utf-8")
        assert _outcome(text, libyaml=True) == _outcome(text, libyaml=False), path


_names = st.text(
    alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=0, max_size=6
)
_leaves = st.none() | st.booleans() | st.integers(-(10**6), 10**6) | st.floats(-1e6, 1e6) | _names
_trees = st.recursive(
    _leaves,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_names, inner, max_size=4),
    max_leaves=12,
)


@settings(max_examples=150, deadline=None)
@given(tree=_trees, flow=st.sampled_from([None, True, False]), width=st.sampled_from([20, 80]))
def test_any_dumped_document_is_the_same_tree_on_both_paths(
    tree: object, flow: bool | None, width: int
) -> None:
    text = yaml.safe_dump({"doc": tree}, default_flow_style=flow, width=width, allow_unicode=True)
    assert _outcome(text, libyaml=True) == _outcome(text, libyaml=False)


@needs_libyaml
def test_a_lone_surrogate_escape_libyaml_refuses_is_read_by_the_pure_parser() -> None:
    text = 'checks:\n  - name: "odd \\udc80 name"\n'
    with pytest.raises(yaml.YAMLError):  # the reason for the fallback
        yaml.load(text, Loader=yaml.CSafeLoader)
    node = load_yaml_text(text, "f.yaml")
    name = node.mapping()["checks"].sequence()[0].mapping()["name"]
    assert name.value == "odd \udc80 name" and name.line == 2 and name.path == "checks[0].name"
    assert _outcome(text, libyaml=True) == _outcome(text, libyaml=False)


def test_a_big_timeline_loads_every_entry() -> None:
    entries = 30_000
    lines = ["scenario: big", f"duration_s: {entries // 100 + 1}", "timeline:"]
    lines += [f"  - {{at_s: {i / 100:.2f}, pedal_pct: {i % 100}}}" for i in range(entries)]
    scenario = load_scenario_text("\n".join(lines) + "\n", "big.yaml")
    assert len(scenario.changes) == entries
    assert [c.value for c in scenario.changes[:3]] == [0.0, 1.0, 2.0]
    assert scenario.changes[-1].at_ns == (entries - 1) * 10_000_000
