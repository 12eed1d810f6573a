"""The files a map names (bench signal maps, TCU maps): ``builtin:`` names and relative paths.

* ``builtin:NAME`` names a file the bench ships: a DBC or map in ``dbc/`` (``builtin:plant_io.dbc``,
  ``builtin:default_map.yaml``, ``builtin:foreign/mqb_vehicle.dbc``) or the reference TCU's map
  (``builtin:default_tcu_map.yaml``), and nothing else: no path out of those folders.
* a name without it is a path relative to the file that wrote it.

A map's ``extends:`` chain is read by :mod:`hil.config.map_file`, which resolves every file a map
names through :func:`resolve_file`.
"""

from __future__ import annotations

from pathlib import Path

from hil.resources import dbc_dir

__all__ = [
    "BUILTIN",
    "builtin_path",
    "resolve_file",
    "shipped_files",
]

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
