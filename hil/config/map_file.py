"""Reading a map file (a bench signal map or a TCU map) with its ``extends:`` chain.

``extends: FILE`` makes a map start from another one: each bus the extending map lists replaces
that bus of the base as a whole; the buses it does not list are inherited; ``e2e`` is merged key
by key; any other top-level key of the extending map wins.  The merged tree is made of the
files' own :class:`~hil.yaml_source.Node` values, so every value still names the file and the
line it was written on (a bus inherited from the base names the base), and a relative path (a
bus's ``dbc:``) is read relative to the file that wrote it.
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

from hil.config.schema import errors_as
from hil.errors import ConfigError
from hil.input_files import read_input_text
from hil.map_files import resolve_file
from hil.yaml_source import Node, load_yaml_text

__all__ = ["read_map", "relative_file"]


def read_map(path: Path, error: type[ConfigError], what: str) -> Node:
    """The top mapping of the map at ``path``, its ``extends:`` chain merged in (``extends``
    itself taken out); any problem one ``error`` line naming the file and the line."""
    with errors_as(error):
        return _read(Path(path), error, what, ())


def relative_file(node: Node) -> Path:
    """The file a ``dbc:`` or ``extends:`` value names: ``builtin:NAME`` or a path relative to
    the file that wrote it (its one-line error at the node)."""
    try:
        return resolve_file(node.string(), Path(node.file))
    except ValueError as exc:
        node.fail(str(exc))


def _read(path: Path, error: type[ConfigError], what: str, seen: tuple[Path, ...]) -> Node:
    text = read_input_text(
        path, what=what, error=error, missing=f"cannot read {what}: no such file"
    )
    root = load_yaml_text(text, str(path), what=what)
    top = root.value
    if not isinstance(top, dict):
        root.fail(f"a {what} must be a YAML mapping with 'buses'")
    extends = top.get("extends")
    if extends is None:
        return root
    base_path = relative_file(extends)
    if not base_path.is_file():
        extends.fail(f"{extends.value!r} not found ({base_path})")
    if base_path.resolve() in (*seen, path.resolve()):
        extends.fail("the chain comes back to this file")
    base = _read(base_path, error, what, (*seen, path.resolve()))
    base_top = cast(dict[str, Node], base.value)
    merged: dict[str, Node] = {k: v for k, v in base_top.items() if k != "extends"}
    for key, value in top.items():
        if key == "extends":
            continue
        old = merged.get(key)
        mergeable = old is not None and isinstance(old.value, dict)
        if key in ("buses", "e2e") and mergeable and isinstance(value.value, dict):
            assert old is not None and isinstance(old.value, dict)
            if key == "buses":
                _no_bus_emptied(value, old, error)
            value = value.replaced({**old.value, **value.value})
        merged[key] = value
    return root.replaced(merged)


def _no_bus_emptied(buses: Node, base: Node, error: type[ConfigError]) -> None:
    """A bus the extending map lists replaces the base's bus as a whole; listed with no
    ``send:`` and no ``receive:`` (say only ``dbc:``, meant as "the same bus on my DBC") it
    would silently bind nothing where the base bound messages: the bench would send nothing on
    it and supervise nothing from it, and a run could still pass.  That is refused."""
    for name, bus in cast(dict[str, Node], buses.value).items():
        old = cast(dict[str, Node], base.value).get(name)
        if not (isinstance(bus.value, dict) and old is not None and isinstance(old.value, dict)):
            continue
        if _binds(bus) or not _binds(old):
            continue
        line = bus.key_line if bus.key_line is not None else bus.line
        raise error(
            f"{bus.file}: line {line}: {bus.path}: replaces the extended map's bus {name!r} as a "
            "whole (extends: merges buses whole) and binds no message: give its send: and "
            "receive: sections, or leave the bus out to inherit the base's"
        )


def _binds(bus: Node) -> bool:
    items = bus.value
    assert isinstance(items, dict)
    return any(k in items and items[k].value for k in ("send", "receive"))
