"""The TCU under test and how the bench reaches it: ``tcu:`` (with the ``--tcu``,
``--tcu-map`` and ``--tcu-description`` overrides), ``buses:``, ``fmus:`` and
``diagnostics:``."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Literal, cast

from hil.can.channels import BusSpec, parse_bus_spec, scenario_bus_problem
from hil.config.blocks import read_addressing
from hil.description.model import TcuDescription
from hil.errors import BusSpecError, DescriptionError, ScenarioError
from hil.fmi.spec import FmuNodeSpec
from hil.uds.addressing import UdsAddressing

from ..model import TcuSpec
from ..source import Node, require
from .context import Section

__all__ = ["read_buses", "read_diagnostics", "read_fmus", "read_tcu"]


@functools.cache
def _reference_description() -> TcuDescription:
    """``builtin:reference``, read once per process (every reference-TCU scenario uses it)."""
    from hil.description.loader import load_description

    return load_description("builtin:reference")


def read_tcu(
    node: Node | None,
    section: Section,
    *,
    tcu: str | None,
    tcu_map: str | None,
    description: Path | str | None,
) -> TcuSpec:
    """``tcu:`` with the command line's ``--tcu`` (``tcu``), ``--tcu-map`` and
    ``--tcu-description`` over it, and the description the run judges by resolved."""
    spec = _tcu(node, section)
    if tcu is not None and tcu.startswith("fmu:"):
        own = spec.description if spec.kind == "fmu" else None
        spec = replace(spec, kind="fmu", fmu=tcu.removeprefix("fmu:"), description=own)
    elif tcu is not None:
        if tcu not in ("reference", "external"):
            raise ScenarioError(f"--tcu must be 'reference', 'external' or 'fmu:PATH', not {tcu!r}")
        if tcu != spec.kind:  # the file's description describes the file's TCU
            spec = replace(spec, description=None)
        spec = replace(spec, kind=cast(Literal["reference", "external"], tcu))
    if tcu_map is not None:
        spec = replace(spec, tcu_map=tcu_map)
    return replace(spec, description=_description(spec, description))


def _tcu(node: Node | None, section: Section) -> TcuSpec:
    if node is None:
        return TcuSpec()
    if node.is_scalar:
        kind = node.choice(("reference", "external"))
        return TcuSpec(kind=cast(Literal["reference", "external"], kind))
    m = node.mapping(
        (
            "type",
            "calibration",
            "startup_timeout_s",
            "step_timeout_s",
            "connect_timeout_s",
            "tcu_map",
            "description",
            "fmu",
        )
    )
    kind = m["type"].choice(("reference", "external", "fmu")) if "type" in m else "reference"
    calibration = "paper_dsg"
    if "calibration" in m:
        calibration = m["calibration"].string()
        if calibration.endswith((".yaml", ".yml")) or "/" in calibration:
            calibration = str(section.relative(m["calibration"]))
        else:
            _check_calibration(m["calibration"], calibration)
    timeout = 2.0
    if "startup_timeout_s" in m:
        timeout = m["startup_timeout_s"].number(positive=True, maximum=60.0)
    defaults = TcuSpec()
    step_timeout, connect_timeout = (
        m[key].number(positive=True, maximum=3600.0) if key in m else default
        for key, default in (
            ("step_timeout_s", defaults.step_timeout_s),
            ("connect_timeout_s", defaults.connect_timeout_s),
        )
    )
    tcu_map: str | None = None
    if "tcu_map" in m:
        tcu_map = str(section.relative(m["tcu_map"]))
    description = None
    if "description" in m:
        description = _load_description(m["description"], section)
    fmu: str | None = None
    if kind == "fmu":
        fmu = str(section.relative(require(m, "fmu", node)))
    elif "fmu" in m:
        m["fmu"].fail("fmu: names the TCU's FMU; it needs type: fmu")
    return TcuSpec(
        kind=cast(Literal["reference", "external", "fmu"], kind),
        fmu=fmu,
        calibration=calibration,
        startup_timeout_s=timeout,
        step_timeout_s=step_timeout,
        connect_timeout_s=connect_timeout,
        tcu_map=tcu_map,
        description=description,
    )


def _load_description(node: Node, section: Section) -> TcuDescription:
    """``tcu.description``: ``builtin:NAME`` or a file next to the scenario."""
    from hil.description.loader import BUILTIN, load_description

    spec = node.string()
    if not spec.startswith(BUILTIN):
        spec = str(section.relative(node))
    try:
        return load_description(spec)
    except DescriptionError as exc:
        if spec.startswith(BUILTIN):
            node.fail(str(exc))
        raise


def _description(spec: TcuSpec, override: Path | str | None) -> TcuDescription | None:
    """The description the run judges by: the override, the file's, the reference's."""
    from hil.description.loader import load_description

    if override is not None:
        return load_description(override)
    if spec.description is not None:
        return spec.description
    return _reference_description() if spec.kind == "reference" else None


def _check_calibration(node: Node, name: str) -> None:
    from hil.tcu.calibration import CALIBRATIONS_DIR

    if not (CALIBRATIONS_DIR / f"{name}.yaml").is_file():
        shipped = ", ".join(sorted(p.stem for p in CALIBRATIONS_DIR.glob("*.yaml")))
        node.fail(f"no calibration named {name!r} (shipped: {shipped})")


def read_fmus(
    node: Node | None, section: Section, extra: Sequence[FmuNodeSpec]
) -> tuple[FmuNodeSpec, ...]:
    """``fmus:``, a list of ``{bus: NAME, fmu: PATH[, step_ms: MS][, terminal: NAME]}``
    (paths relative to the scenario), then the ``--fmu`` options."""
    specs: list[FmuNodeSpec] = []
    for entry in node.sequence() if node is not None else ():
        m = entry.mapping(("bus", "fmu", "step_ms", "terminal"))
        bus_node = require(m, "bus", entry)
        bus = bus_node.choice(tuple(section.map.buses))
        path = section.relative(require(m, "fmu", entry))
        step_ms = m["step_ms"].number(minimum=0.1, maximum=1000.0) if "step_ms" in m else None
        terminal = m["terminal"].string() if "terminal" in m else None
        specs.append(FmuNodeSpec(bus=bus, path=path, step_ms=step_ms, terminal=terminal))
    return (*specs, *extra)


def read_buses(
    node: Node | None, section: Section, overrides: Sequence[BusSpec]
) -> tuple[BusSpec, ...]:
    """``buses: {NAME: SPEC}`` for the map's buses, then the ``--bus`` options over them."""
    buses = section.map.buses
    specs: dict[str, BusSpec] = {}
    if node is not None:
        for bus, spec_node in node.mapping(tuple(buses)).items():
            try:
                specs[bus] = parse_bus_spec(f"{bus}={spec_node.string()}")
            except BusSpecError as exc:
                spec_node.fail(str(exc))
            problem = scenario_bus_problem(specs[bus])  # a scenario stays on this machine
            if problem is not None:
                spec_node.fail(problem)
            origin = f"{spec_node.file}: line {spec_node.line}: {spec_node.path}"
            specs[bus] = replace(specs[bus], origin=origin)  # named if it fails to open
    for spec in overrides:
        if spec.name not in buses:
            raise BusSpecError(
                f"--bus {spec.name}: no bus named {spec.name!r} in the signal map "
                f"{section.map.path} (it has {', '.join(sorted(buses))})"
            )
        specs[spec.name] = spec
    return tuple(specs[name] for name in sorted(specs))


def read_diagnostics(node: Node | None, section: Section) -> UdsAddressing | None:
    """The scenario's ``diagnostics:`` over the signal map's addressing."""
    base = section.map.diagnostics
    if node is None:
        return base
    addressing = read_addressing(node, base)
    if addressing is not None and addressing.bus not in section.map.buses:
        node.fail(f"no bus named {addressing.bus!r} in the signal map")
    return addressing
