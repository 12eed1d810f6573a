"""Reading configuration YAML (signal maps, calibrations, TCU maps) strictly.

PyYAML's ``safe_load`` lets a repeated key silently replace the first one, which in a signal map
means a signal quietly bound twice with the last binding winning.  Configuration files are read
here instead: safe YAML only, duplicate keys refused, and every problem one line naming the file
and the line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from hil.errors import ConfigError

__all__ = ["load_config_yaml"]


class _StrictLoader(yaml.SafeLoader):
    """Safe loader that refuses a key given twice in one mapping."""


def _mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                problem=f"key {key!r} appears twice (first on line {seen[key] + 1})",
                problem_mark=key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    loader.flatten_mapping(node)
    return dict(loader.construct_pairs(node, deep=deep))


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def load_config_yaml(path: Path, error: type[ConfigError] = ConfigError, what: str = "file") -> Any:
    """The data of YAML file ``path``; ``error`` with one line ``"<path>: ..."`` on any problem."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise error(f"{path}: cannot read {what}: {exc.strerror or exc}") from None
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f"line {mark.line + 1}: " if mark is not None else ""
        problem = exc.problem or exc.context or "malformed YAML"
        raise error(f"{path}: {line}invalid YAML: {problem}") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: invalid YAML: {str(exc).splitlines()[0]}") from None
