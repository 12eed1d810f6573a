"""The scenario reader's old home: :mod:`hil.yaml_source` (safe YAML with line numbers), which
now sits below the scenario package so TCU descriptions are read with it too."""

from hil.yaml_source import (
    MAX_SCENARIO_BYTES,
    Node,
    excerpt,
    load_yaml_file,
    load_yaml_text,
    read_scenario_text,
    require,
)

__all__ = [
    "MAX_SCENARIO_BYTES",
    "Node",
    "excerpt",
    "load_yaml_file",
    "load_yaml_text",
    "read_scenario_text",
    "require",
]
