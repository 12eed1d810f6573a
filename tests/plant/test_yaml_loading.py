"""plant.yaml_loading: the vehicle and configuration loaders on libyaml's events read every file
as the pure-Python loaders do, and a bad file gets the pure loader's own error."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from hil.config_yaml import YamlShapeError, _StrictLoader
from plant.input_numbers import NumberRangeError
from plant.loader import _UniqueKeyLoader
from plant.yaml_loading import load, on_libyaml

ROOT = Path(__file__).resolve().parents[2]
LOADERS = [_UniqueKeyLoader, _StrictLoader]
needs_libyaml = pytest.mark.skipif(
    not getattr(yaml, "__with_libyaml__", False), reason="PyYAML built without libyaml"
)


def _yaml_files() -> list[Path]:
    skip = {"runs", ".git", "site", "node_modules"}
    return sorted(p for p in ROOT.rglob("*.yaml") if not skip & set(p.relative_to(ROOT).parts))


def _typed(value: Any) -> Any:
    """``value`` with the type of every scalar and the order of every mapping kept."""
    if isinstance(value, dict):
        return ("dict", [(_typed(k), _typed(v)) for k, v in value.items()])
    if isinstance(value, list):
        return ("list", [_typed(v) for v in value])
    return (type(value).__name__, repr(value))


def _outcome(text: str, loader: type[yaml.SafeLoader]) -> Any:
    try:
        return _typed(yaml.load(text, Loader=loader))
    except (yaml.YAMLError, RecursionError, ValueError) as exc:
        return ("error", type(exc).__name__, str(exc))


@needs_libyaml
@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_every_file_of_the_project_reads_the_same_on_libyaml(loader: type) -> None:
    """Vehicles, calibrations, maps, scenarios, campaigns and the bad-input fixtures: the
    same values, of the same types, in the same order; for a bad one :func:`load` raises
    the pure loader's error word for word."""
    fast = on_libyaml(loader)
    assert fast is not None
    files = _yaml_files()
    assert len(files) > 50
    read = 0
    for path in files:
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
        pure = _outcome(text, loader)
        try:
            got = _typed(load(text, loader))
        except (yaml.YAMLError, RecursionError, ValueError) as exc:
            got = ("error", type(exc).__name__, str(exc))
        assert got == pure, path
        if pure[0] != "error":
            assert _outcome(text, fast) == pure, path  # libyaml's events alone give it
            read += 1
    assert read > 50


@needs_libyaml
def test_the_guards_of_the_loader_run_on_libyaml_events() -> None:
    """The composer is the loader's own (its alias and depth guards), the constructors too
    (duplicate keys, numbers out of range): the C composer of PyYAML would skip the first."""
    fast = on_libyaml(_StrictLoader)
    unique = on_libyaml(_UniqueKeyLoader)
    assert fast is not None and unique is not None
    with pytest.raises(YamlShapeError, match="aliases"):
        yaml.load("a: &x 1\nb: *x\n", Loader=fast)
    with pytest.raises(YamlShapeError, match="nested deeper"):
        yaml.load("[" * 100 + "]" * 100, Loader=fast)
    with pytest.raises(yaml.constructor.ConstructorError, match="appears twice"):
        yaml.load("a: 1\na: 2\n", Loader=fast)
    with pytest.raises(NumberRangeError, match="out of range"):
        yaml.load("a: 1.0e+300\n", Loader=unique)


@pytest.mark.parametrize(
    "text",
    [
        "a: 1\na: 2\n",  # duplicate key
        "a: {b: 1\n",  # libyaml words this one differently
        "a: &x 1\nb: *x\n",
        "a: .nan\n",
        "a: '\\x01'\nb: \"\x01\"\n",  # a character PyYAML's reader refuses
        "a: b: c\n",
    ],
)
def test_a_bad_text_gets_the_pure_loaders_error(text: str) -> None:
    pure = _outcome(text, _StrictLoader)
    assert pure[0] == "error"
    with pytest.raises(yaml.YAMLError) as caught:
        load(text, _StrictLoader)
    assert ("error", type(caught.value).__name__, str(caught.value)) == pure
