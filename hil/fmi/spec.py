"""An FMU node as a run names it (``--fmu BUS=PATH`` or a scenario's ``fmus:`` entry), before
any FMU is opened.

Kept apart from :mod:`hil.fmi.nodes`, which builds the nodes (the FMU archive, FMPy, the
FMI-LS-BUS codec and driver): the scenario model, its loader and ``hil run``'s ``--fmu``
parsing need only this record and its error, and a run without FMUs should import none of the
rest (issue 27: nine modules and 17 dataclasses and enums
of every ``hil run``'s start).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hil.errors import ConfigError

__all__ = ["FmuError", "FmuNodeSpec", "parse_fmu_option"]


class FmuError(ConfigError):
    """An FMU that cannot be used: not an FMU, rejected, no co-simulation, no binary, a
    terminal or variable map that does not fit (or a ``--fmu`` that names none)."""


@dataclass(frozen=True)
class FmuNodeSpec:
    """One ``--fmu BUS=PATH`` (or scenario ``fmus:`` entry)."""

    bus: str
    path: Path
    step_ms: float | None = None
    terminal: str | None = None
    """The Bus Terminal to connect, when the FMU has more than one."""


def parse_fmu_option(text: str) -> FmuNodeSpec:
    """``BUS=PATH`` as given to ``--fmu``."""
    bus, sep, path = text.partition("=")
    if not sep or not bus.strip() or not path.strip():
        raise FmuError(f"--fmu {text!r}: expected BUS=PATH.fmu, e.g. vehicle=node.fmu")
    return FmuNodeSpec(bus=bus.strip(), path=Path(path.strip()))
