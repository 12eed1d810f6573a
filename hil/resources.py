"""Find the data files the bench ships (DBCs, signal maps, scenarios, campaigns).

In a source checkout they live at the top level (``dbc/``, ``scenarios/``); a wheel carries them
under ``hil/_data/``.  Looking in both places keeps editable and non-editable installs working
without copying files around.
"""

from __future__ import annotations

import functools
from pathlib import Path

__all__ = ["campaigns_dir", "data_dir", "dbc_dir", "package_version", "scenarios_dir"]

_PACKAGE_DIR = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """Return the directory holding the shipped data set ``name`` (``"dbc"``, ``"scenarios"``)."""
    installed = _PACKAGE_DIR / "_data" / name
    if installed.is_dir():
        return installed
    checkout = _PACKAGE_DIR.parent / name
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(
        f"shipped data folder {name!r} not found (looked in {installed} and {checkout})"
    )


def dbc_dir() -> Path:
    return data_dir("dbc")


def scenarios_dir() -> Path:
    return data_dir("scenarios")


def campaigns_dir() -> Path:
    return data_dir("campaigns")


@functools.cache
def package_version() -> str | None:
    """The installed dct-hil's version, None when run from a bare checkout.  Asked once per
    process: each ``importlib.metadata`` look-up searches every installed distribution (1-4 ms
    here), and a run asked three times (the reference TCU's DID 0xF195, summary.json twice)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dct-hil")
    except PackageNotFoundError:
        return None
