"""Reading configuration YAML (signal maps, calibrations, TCU maps) strictly.

PyYAML's ``safe_load`` lets a repeated key silently replace the first one, which in a signal map
means a signal quietly bound twice with the last binding winning.  Configuration files are read
here instead: safe YAML only, duplicate keys refused, numbers held to the input files' range
(:mod:`plant.input_numbers`: finite, 0 or 1e-15..1e15 in magnitude), and every problem one
line naming the file and the line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from hil.errors import ConfigError
from hil.input_files import excerpt, read_input_text
from plant.input_numbers import NumberRangeError, bound_numbers
from plant.yaml_loading import load as load_yaml

__all__ = [
    "MAX_DEPTH",
    "GuardedSafeLoader",
    "YamlShapeError",
    "load_config_yaml",
]


MAX_DEPTH = 64
"""Deepest nesting of mappings and lists in a configuration file."""


class YamlShapeError(yaml.MarkedYAMLError):
    """A YAML construct the bench's inputs refuse (an alias, nesting too deep), at its mark."""


class GuardedSafeLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing aliases (a few lines of them expand to gigabytes) where
    they are written and nesting deeper than :data:`MAX_DEPTH` (PyYAML composes recursively: a
    few hundred levels overflow the stack).  Configuration files are read through a subclass
    of it here; scenarios, campaigns and TCU descriptions through :mod:`hil.yaml_source`, which
    holds the same guards (this :data:`MAX_DEPTH`) on the event stream, without recursion and on
    libyaml."""

    alias_problem = "YAML aliases (*name) are not supported; write the value out"
    _depth = 0

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        if self.check_event(yaml.AliasEvent):
            raise YamlShapeError(
                problem=self.alias_problem, problem_mark=self.peek_event().start_mark
            )
        if self._depth >= MAX_DEPTH:
            raise YamlShapeError(
                problem=f"nested deeper than {MAX_DEPTH} levels",
                problem_mark=self.peek_event().start_mark,
            )
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _StrictLoader(GuardedSafeLoader):
    """The guarded loader that also refuses a key given twice in one mapping."""


def _mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if not isinstance(key, (str, int, float, bool)) and key is not None:
            raise yaml.constructor.ConstructorError(
                problem="a key must be a plain value (a name or a number), not a list or mapping",
                problem_mark=key_node.start_mark,
            )
        if key in seen:
            raise yaml.constructor.ConstructorError(
                problem=f"key {key!r} appears twice (first on line {seen[key] + 1})",
                problem_mark=key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    loader.flatten_mapping(node)
    return dict(loader.construct_pairs(node, deep=deep))


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


bound_numbers(_StrictLoader)


def load_config_yaml(path: Path, error: type[ConfigError] = ConfigError, what: str = "file") -> Any:
    """The data of YAML file ``path``; ``error`` with one line ``"<path>: ..."`` on any problem."""
    text = read_input_text(
        path, what=what, error=error, missing=f"cannot read {what}: no such file"
    )
    try:
        data = load_yaml(text, _StrictLoader)  # libyaml's events when PyYAML has it
    except yaml.reader.ReaderError as exc:  # a NUL or another character YAML does not allow
        at = text.count("\n", 0, exc.position) + 1
        raise error(f"{path}: line {at}: a character YAML does not allow") from None
    except NumberRangeError as exc:
        mark = exc.problem_mark
        line = f"line {mark.line + 1}: " if mark is not None else ""
        raise error(f"{path}: {line}{exc.problem}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f"line {mark.line + 1}: " if mark is not None else ""
        problem = excerpt(exc.problem or exc.context or "malformed YAML", 120)
        raise error(f"{path}: {line}invalid YAML: {problem}") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: invalid YAML: {excerpt(str(exc).splitlines()[0], 120)}") from None
    except RecursionError:
        raise error(f"{path}: nested too deeply") from None
    except ValueError:  # an integer of thousands of digits (Python's conversion limit)
        raise error(f"{path}: a number too long to read") from None
    if isinstance(data, str):  # the whole file one string: not a file of this kind; never
        raise error(f"{path}: not a YAML {what} (the file is a single string)")  # quote it
    return data
