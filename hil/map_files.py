"""Reading map files (bench signal maps, TCU maps): ``builtin:`` names and ``extends:``.

* ``builtin:NAME`` names a file the bench ships: a DBC or map in ``dbc/`` (``builtin:plant_io.dbc``,
  ``builtin:default_map.yaml``, ``builtin:foreign/mqb_vehicle.dbc``) or the reference TCU's map
  (``builtin:default_tcu_map.yaml``), and nothing else: no path out of those folders.
* ``extends: FILE`` makes a map start from another one: each bus the extending map lists
  replaces that bus of the base as a whole; the buses it does not list are inherited; ``e2e`` is
  merged key by key; any other top-level key of the extending map wins.  Relative paths (a bus's
  ``dbc:``) stay relative to the file that wrote them.

Errors are one line naming the file (the caller's error class).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from hil.config_yaml import load_config_yaml
from hil.errors import ConfigError
from hil.resources import dbc_dir

__all__ = [
    "BUILTIN",
    "FD_KEYS",
    "BusFrameSettings",
    "builtin_path",
    "parse_fd_keys",
    "read_map_tree",
    "resolve_file",
    "shipped_files",
]

#: The keys of a map's bus section that say what kind of CAN bus it is.
FD_KEYS = ("fd", "data_bitrate")


@dataclass(frozen=True)
class BusFrameSettings:
    """A map's ``fd:`` (CAN FD bus or classic; None: as the database says) and
    ``data_bitrate:`` (the FD data phase's; None: the database's) of one bus."""

    fd: bool | None = None
    data_bitrate: int | None = None


def parse_fd_keys(
    section: Mapping[str, Any], where: str, fail: Callable[[str, str], NoReturn]
) -> BusFrameSettings:
    """The checked ``fd`` and ``data_bitrate`` of a bus section; ``fail(entry, problem)``."""
    fd = section.get("fd")
    if fd is not None and not isinstance(fd, bool):
        fail(f"{where}.fd", "must be true (a CAN FD bus) or false (classic CAN)")
    rate = section.get("data_bitrate")
    if rate is not None and (
        isinstance(rate, bool) or not isinstance(rate, int) or not 10_000 <= rate <= 20_000_000
    ):
        fail(f"{where}.data_bitrate", "must be a bitrate in bit/s (10000..20000000)")
    if rate is not None and fd is False:
        fail(f"{where}.data_bitrate", "a data bitrate belongs to a CAN FD bus (fd: false)")
    return BusFrameSettings(fd=fd, data_bitrate=rate)


BUILTIN = "builtin:"
_TCU_DIR = Path(__file__).resolve().parent / "tcu"


_SHIPPED_SUFFIXES = (".dbc", ".arxml", ".kcd", ".sym", ".yaml", ".yml")


def shipped_files() -> dict[str, Path]:
    """Every name ``builtin:`` accepts, with its file: the DBCs and maps of ``dbc/``
    (subfolders as ``foreign/mqb_vehicle.dbc``) and the reference TCU's maps."""
    dbc = dbc_dir()
    files = {
        p.relative_to(dbc).as_posix(): p
        for p in sorted(dbc.rglob("*"))
        if p.is_file() and p.suffix.lower() in _SHIPPED_SUFFIXES
    }
    for p in sorted(_TCU_DIR.glob("*_tcu_map.yaml")):
        files.setdefault(p.name, p)
    return files


def builtin_path(bare: str) -> Path:
    """The shipped file ``builtin:bare`` names; ValueError (one line) for anything else.

    Only what ships (:func:`shipped_files`), looked up by name: never a path that climbs out
    (``builtin:../../x.dbc``) or an absolute one (``builtin:/etc/x.dbc``), both of which
    ``folder / bare`` would follow."""
    files = shipped_files()
    if bare in files:
        return files[bare]
    shown = bare if len(bare) <= 60 else bare[:60] + "..."
    parts = bare.replace("\\", "/").split("/")
    climbs = bare.startswith(("/", "\\")) or ".." in parts or ":" in bare
    why = "builtin: names a shipped file, not a path" if climbs else "no such shipped file"
    known = ", ".join(n for n in files if "/" not in n)
    raise ValueError(f"builtin:{shown}: {why} (shipped: {known}, and those of dbc/'s folders)")


def resolve_file(name: str, relative_to: Path) -> Path:
    """``builtin:NAME`` -> the shipped file (ValueError when nothing ships by that name);
    otherwise ``name`` relative to ``relative_to``."""
    if name.startswith(BUILTIN):
        return builtin_path(name[len(BUILTIN) :])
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
        for bus_name, bus in buses.items():
            if isinstance(bus, dict) and isinstance(bus.get("dbc"), str) and bus["dbc"]:
                try:
                    bus["dbc"] = str(resolve_file(bus["dbc"], path))
                except ValueError as exc:
                    raise error(f"{path}: buses.{bus_name}.dbc: {exc}") from None
    base_name = data.pop("extends", None)
    if base_name is None:
        return data
    if not isinstance(base_name, str) or not base_name:
        raise error(f"{path}: extends: must name another {what} (a path or builtin:NAME)")
    try:
        base_path = resolve_file(base_name, path)
    except ValueError as exc:
        raise error(f"{path}: extends: {exc}") from None
    if not base_path.is_file():
        raise error(f"{path}: extends: {base_name!r} not found ({base_path})")
    base = read_map_tree(base_path, error, what, (*_seen, path.resolve()))
    merged = dict(base)
    for key, value in data.items():
        if key == "buses" and isinstance(value, dict) and isinstance(base.get("buses"), dict):
            _no_bus_emptied(path, value, base["buses"], error)
            merged["buses"] = {**base["buses"], **value}
        elif key == "e2e" and isinstance(value, dict) and isinstance(base.get("e2e"), dict):
            merged["e2e"] = {**base["e2e"], **value}
        else:
            merged[key] = value
    return merged


def _no_bus_emptied(
    path: Path, buses: Mapping[str, Any], base: Mapping[str, Any], error: type[ConfigError]
) -> None:
    """A bus the extending map lists replaces the base's bus as a whole; listed with no
    ``send:`` and no ``receive:`` (say only ``dbc:``, meant as "the same bus on my DBC") it
    would silently bind nothing where the base bound messages: the bench would send nothing on
    it and supervise nothing from it, and a run could still pass.  That is refused."""
    for name, bus in buses.items():
        old = base.get(name)
        if not (isinstance(bus, dict) and isinstance(old, dict)):
            continue
        if bus.get("send") or bus.get("receive"):
            continue
        if old.get("send") or old.get("receive"):
            raise error(
                f"{path}: buses.{name}: replaces the extended map's bus {name!r} as a whole "
                "(extends: merges buses whole) and binds no message: give its send: and "
                "receive: sections, or leave the bus out to inherit the base's"
            )
