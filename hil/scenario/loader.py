"""Read a scenario file into a validated :class:`~hil.scenario.model.Scenario`.

Everything that can be checked without running is checked here, against the signal map the
scenario uses (messages, signals and observed names exist; a fault's message is one the bench
sends or receives on that bus), so a bad file fails in milliseconds with one line
``<file>: line N: <where>: <problem>`` and nothing has been opened or written.  The format is
documented in ``scenarios/README.md``.

Each section is read by its own module in :mod:`hil.scenario.sections`; this module
composes them in the order the sections depend on each other.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from hil.can.channels import BusSpec
from hil.fmi.spec import FmuNodeSpec
from hil.signal_map import load_signal_map

from .model import Scenario
from .sections.allow import read_allow
from .sections.checks import read_checks
from .sections.context import Section, relative
from .sections.faults import read_faults
from .sections.header import read_header, read_labels
from .sections.scope import CheckScope
from .sections.tcu import read_buses, read_diagnostics, read_fmus, read_tcu
from .sections.timeline import read_road, read_timeline
from .sections.uds import check_uds_labels
from .signals import SignalNames
from .source import Node, load_yaml_text, read_scenario_text

__all__ = ["is_scenario_file", "load_scenario", "load_scenario_text"]

_SCENARIO_MARK = re.compile(r"^scenario\s*:", re.MULTILINE)

TOP_KEYS = (
    "scenario",
    "description",
    "duration_s",
    "seed",
    "step_ms",
    "trace_ms",
    "vehicle",
    "signal_map",
    "tcu",
    "buses",
    "road",
    "timeline",
    "faults",
    "checks",
    "allow",
    "tags",
    "requires",
    "xfail",
    "diagnostics",
    "fmus",
)


def is_scenario_file(path: Path) -> bool:
    """The collection rule: a ``.yaml``/``.yml`` file with a top-level ``scenario:`` line.

    Textual on purpose, so a scenario whose YAML is broken is still collected (and reported)
    rather than silently skipped; signal maps and calibrations have no such key.
    """
    if path.suffix not in (".yaml", ".yml"):
        return False
    try:
        head = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
    return bool(_SCENARIO_MARK.search(head))


def load_scenario(
    path: Path | str,
    *,
    tcu: str | None = None,
    buses: Sequence[BusSpec] = (),
    seed: int | None = None,
    signal_map: Path | str | None = None,
    tcu_map: Path | str | None = None,
    tcu_description: Path | str | None = None,
    fmu_nodes: Sequence[FmuNodeSpec] = (),
) -> Scenario:
    """Load and validate ``path``; ``tcu``, ``buses``, ``seed`` override the file (CLI options),
    as do ``signal_map`` and ``tcu_map`` (``--signal-map/--tcu-map``: the scenario runs on
    another matrix, its faults and ``valid.NAME`` resolved to that map's messages), and
    ``tcu_description`` (``--tcu-description``: a path from the working folder or
    ``builtin:NAME``) the scenario's ``tcu.description``.

    Raises :class:`~hil.errors.ScenarioError` (or another :class:`~hil.errors.ConfigError` for a
    broken signal map, calibration or bus spec) with one line naming the file and the problem.
    """
    path = Path(path)
    text = read_scenario_text(path)  # read once: the run folder's copy is what was loaded
    options = _Options(
        tcu=tcu,
        buses=buses,
        seed=seed,
        signal_map=Path(signal_map) if signal_map is not None else None,
        tcu_map=str(tcu_map) if tcu_map is not None else None,
        tcu_description=tcu_description,
        fmu_nodes=fmu_nodes,
    )
    return replace(_parse(path, load_yaml_text(text, str(path)), options), source=text)


def load_scenario_text(text: str, path: Path | str = "<scenario>") -> Scenario:
    """Like :func:`load_scenario` from text (tests; relative paths resolve against cwd)."""
    path = Path(path)
    return _parse(path, load_yaml_text(text, str(path)), _Options())


@dataclass(frozen=True)
class _Options:
    """What the command line sets over the file (``hil run``'s and the pytest plugin's
    options): see :func:`load_scenario`."""

    tcu: str | None = None
    buses: Sequence[BusSpec] = ()
    seed: int | None = None
    signal_map: Path | None = None
    tcu_map: str | None = None
    tcu_description: Path | str | None = None
    fmu_nodes: Sequence[FmuNodeSpec] = ()


def _parse(path: Path, root: Node, options: _Options) -> Scenario:
    """Read the sections in the order they depend on each other (and the order their errors
    are reported in): header, signal map, TCU, buses, FMUs, labels, road, timeline, faults,
    checks, allow, diagnostics."""
    if "scenario" not in root.mapping():  # before naming unknown keys: another kind
        root.fail("missing 'scenario: NAME' (the top-level key that makes a scenario)")
    top = root.mapping(TOP_KEYS)
    header = read_header(top, root, path)
    signal_map = relative(path, top["signal_map"]) if "signal_map" in top else None
    if options.signal_map is not None:
        signal_map = options.signal_map
    bench_map = load_signal_map(signal_map)
    names = SignalNames(bench_map.observed_names(), bench_map.received_names())
    section = Section(path, header.duration_ns, bench_map, names)
    tcu = read_tcu(
        top.get("tcu"),
        section,
        tcu=options.tcu,
        tcu_map=options.tcu_map,
        description=options.tcu_description,
    )
    bus_specs = read_buses(top.get("buses"), section, options.buses)
    fmus = read_fmus(top.get("fmus"), section, options.fmu_nodes)
    labels = read_labels(top)
    initial = read_road(top.get("road"))
    changes, uds_actions = read_timeline(top.get("timeline"), section)
    ignition_offs = tuple(c.at_ns for c in changes if c.channel == "ignition" and c.value == 0.0)
    faults, fault_refs = read_faults(top.get("faults"), section)
    scope = CheckScope(section, fault_refs, ignition_offs, uds_actions)
    checks = read_checks(top.get("checks"), scope)
    allow = read_allow(top.get("allow"), section)
    diagnostics = read_diagnostics(top.get("diagnostics"), section)
    check_uds_labels(path, uds_actions, checks.checks)
    return Scenario(
        name=header.name,
        path=path,
        duration_ns=header.duration_ns,
        description=header.description,
        seed=header.seed if options.seed is None else options.seed,
        step_ns=header.step_ns,
        trace_ns=header.trace_ns,
        vehicle=header.vehicle,
        signal_map=signal_map,
        tcu=tcu,
        buses=bus_specs,
        fmus=fmus,
        initial=initial,
        changes=changes,
        faults=faults,
        checks=checks.checks,
        allow=allow,
        tags=labels.tags,
        requires=labels.requires,
        check_requires=checks.requires,
        unobserved=checks.unobserved,
        xfail=labels.xfail,
        uds_actions=uds_actions,
        diagnostics=diagnostics,
    )
