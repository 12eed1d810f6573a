"""Find the data files the bench ships (DBCs, signal maps, scenarios, campaigns).

In a source checkout they live at the top level (``dbc/``, ``scenarios/``); a wheel carries them
under ``hil/_data/``.  Looking in both places keeps editable and non-editable installs working
without copying files around.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["campaigns_dir", "data_dir", "dbc_dir", "scenarios_dir"]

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
