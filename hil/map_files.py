"""Reading map files (bench signal maps, TCU maps): ``builtin:`` names and ``extends:``.

* ``builtin:NAME`` names a file the bench ships: a DBC or map in ``dbc/`` (``builtin:plant_io.dbc``,
  ``builtin:default_map.yaml``) or the reference TCU's map (``builtin:default_tcu_map.yaml``).
* ``extends: FILE`` makes a map start from another one: each bus the extending map lists
  replaces that bus of the base as a whole; the buses it does not list are inherited; ``e2e`` is
  merged key by key; any other top-level key of the extending map wins.  Relative paths (a bus's
  ``dbc:``) stay relative to the file that wrote them.

Errors are one line naming the file (the caller's error class).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hil.config_yaml import load_config_yaml
from hil.errors import ConfigError
from hil.resources import dbc_dir

__all__ = ["BUILTIN", "read_map_tree", "resolve_file"]

BUILTIN = "builtin:"
_TCU_DIR = Path(__file__).resolve().parent / "tcu"


def resolve_file(name: str, relative_to: Path) -> Path:
    """``builtin:NAME`` -> the shipped file; otherwise ``name`` relative to ``relative_to``."""
    if name.startswith(BUILTIN):
        bare = name[len(BUILTIN) :]
        for folder in (dbc_dir(), _TCU_DIR):
            if (folder / bare).is_file():
                return folder / bare
        return dbc_dir() / bare  # reported as missing by whoever opens it
    return (relative_to.parent / name).resolve()


def read_map_tree(
    path: Path, error: type[ConfigError], what: str, _seen: tuple[Path, ...] = ()
) -> dict[str, Any]:
    """The map at ``path`` with its ``extends:`` chain merged in and every bus ``dbc:`` made an
    absolute path."""
    path = Path(path)
    if path.resolve() in _seen:
        raise error(f"{path}: extends: the chain comes back to this file")
    data = load_config_yaml(path, error, what)
    if not isinstance(data, dict):
        raise error(f"{path}: a {what} must be a YAML mapping with 'buses'")
    buses = data.get("buses")
    if isinstance(buses, dict):
        for bus in buses.values():
            if isinstance(bus, dict) and isinstance(bus.get("dbc"), str) and bus["dbc"]:
                bus["dbc"] = str(resolve_file(bus["dbc"], path))
    base_name = data.pop("extends", None)
    if base_name is None:
        return data
    if not isinstance(base_name, str) or not base_name:
        raise error(f"{path}: extends: must name another {what} (a path or builtin:NAME)")
    base_path = resolve_file(base_name, path)
    if not base_path.is_file():
        raise error(f"{path}: extends: {base_name!r} not found ({base_path})")
    base = read_map_tree(base_path, error, what, (*_seen, path.resolve()))
    merged = dict(base)
    for key, value in data.items():
        if key == "buses" and isinstance(value, dict) and isinstance(base.get("buses"), dict):
            merged["buses"] = {**base["buses"], **value}
        elif key == "e2e" and isinstance(value, dict) and isinstance(base.get("e2e"), dict):
            merged["e2e"] = {**base["e2e"], **value}
        else:
            merged[key] = value
    return merged
