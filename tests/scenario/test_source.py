"""Safe YAML with line numbers (hil.scenario.source)."""

from __future__ import annotations

import pytest

from hil.errors import ScenarioError
from hil.scenario.source import load_yaml_text


def test_values_keep_their_lines_and_paths() -> None:
    root = load_yaml_text("a: 1\nb:\n  - x: 2.5\n    y: [1, 2]\n", "f.yaml")
    top = root.mapping()
    assert top["a"].value == 1 and top["a"].line == 1
    item = top["b"].sequence()[0].mapping()
    assert item["x"].line == 3 and item["x"].path == "b[0].x" and item["x"].value == 2.5
    assert item["y"].plain() == [1, 2]


def test_unknown_key_points_at_the_key_line_and_suggests() -> None:
    root = load_yaml_text("scenario: s\ntimline:\n  - 1\n", "f.yaml")
    with pytest.raises(
        ScenarioError, match=r"f.yaml: line 2: unknown key 'timline' \(did you mean 'timeline'\?\)"
    ):
        root.mapping(("scenario", "timeline"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: 1\na: 2\n", r"line 2: duplicate key 'a' \(first given on line 1\)"),
        ("a: &x 1\nb: *x\n", r"line 2: YAML aliases"),
        ("a: {<<: {b: 1}}\n", r"merge keys"),
        ("a: !!python/object/apply:os.system [ls]\n", r"line 1: a: the tag .* is not allowed"),
        ("a: !!python/name:os.system\n", r"line 1: a: could not determine a constructor"),
        ("a: 2024-01-01\n", r"unsupported value"),
        ("a: [1\n", r"invalid YAML"),
        ("", r"line 1: the file is empty"),
        ("a: 1\n---\nb: 2\n", r"line 3: one scenario per file"),
        ("? [1, 2]\n: x\n", r"expected a plain value"),
    ],
)
def test_unsafe_or_ambiguous_yaml_is_refused(text: str, message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        load_yaml_text(text, "f.yaml")


def test_typed_accessors_name_the_problem() -> None:
    m = load_yaml_text("n: '12'\nb: true\ni: 1.5\nx: 1e3\n", "f.yaml").mapping()
    with pytest.raises(ScenarioError, match=r"line 1: n: expected a number, got '12'"):
        m["n"].number()
    with pytest.raises(ScenarioError, match=r"expected a number, got true"):
        m["b"].number()
    with pytest.raises(ScenarioError, match=r"expected a whole number, got 1.5"):
        m["i"].integer()
    with pytest.raises(ScenarioError, match=r"with a '\.' and a sign: 1\.0e\+3, not 1e3"):
        m["x"].number()
    with pytest.raises(ScenarioError, match=r"1.5 is above the maximum 1"):
        m["i"].number(maximum=1)
