"""``hil export-fmu OUT.fmu [--vehicle V]``: the built-in plant as a co-simulation FMU.

The route is pythonfmu (FMI 2.0 co-simulation): the plant is pure Python, so the FMU carries
the ``plant`` package, the vehicle file and a pythonfmu slave (:mod:`hil.fmi.plant_slave`) and
runs the very code the bench runs (a compiled FMU would be a second implementation of the
physics to keep equal).  FMI 2.0 because every FMU importer takes it (FMI 3.0 adds nothing a
plant of scalar inputs and outputs needs); the FMU needs a Python 3 with PyYAML where it runs
(``needsExecutionTool="true"``).  Every variable carries its unit and start value; the FMU is
checked with FMPy's validation before it is moved into place (nothing is written on failure).
"""

from __future__ import annotations

import argparse
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

__all__ = ["add_subparser", "export_plant_fmu", "run"]

SLAVE = Path(__file__).resolve().parents[1] / "fmi" / "plant_slave.py"

# unit of a quantity by its name's suffix: (name, {base unit exponents}, factor, offset)
_UNITS: tuple[tuple[str, str, dict[str, int], float, float], ...] = (
    ("_rpm", "rpm", {"s": -1, "rad": 1}, 0.10471975511965977, 0.0),
    ("_nm", "N.m", {"kg": 1, "m": 2, "s": -2}, 1.0, 0.0),
    ("_bar", "bar", {"kg": 1, "m": -1, "s": -2}, 1e5, 0.0),
    ("_mm", "mm", {"m": 1}, 1e-3, 0.0),
    ("_kmh", "km/h", {"m": 1, "s": -1}, 1 / 3.6, 0.0),
    ("_mps2", "m/s2", {"m": 1, "s": -2}, 1.0, 0.0),
    ("_mps", "m/s", {"m": 1, "s": -1}, 1.0, 0.0),
    ("_pct", "%", {}, 0.01, 0.0),
    ("_c", "degC", {"K": 1}, 1.0, 273.15),
    ("_s", "s", {"s": 1}, 1.0, 0.0),
    ("_m", "m", {"m": 1}, 1.0, 0.0),
    ("_j", "J", {"kg": 1, "m": 2, "s": -2}, 1.0, 0.0),
    ("_w", "W", {"kg": 1, "m": 2, "s": -3}, 1.0, 0.0),
    ("_n", "N", {"kg": 1, "m": 1, "s": -2}, 1.0, 0.0),
    ("_rad", "rad", {"rad": 1}, 1.0, 0.0),
)


def add_subparser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "export-fmu",
        help="write the built-in plant as an FMI 2.0 co-simulation FMU",
        description=(
            "Write the built-in vehicle plant as an FMI 2.0 co-simulation FMU (pythonfmu: the "
            "FMU runs the bench's own plant code, with the vehicle file inside): inputs are the "
            "plant interface's inputs and actuator faults, outputs its sensors and truth "
            "(truth.NAME), with units and start values; checked with FMPy's validation.  "
            "docs/fmi.md lists the variables."
        ),
        epilog="Example: hil export-fmu dct_plant.fmu --vehicle paper_dsg",
    )
    parser.add_argument("out", type=Path, metavar="OUT.fmu", help="the FMU to write")
    parser.add_argument(
        "--vehicle",
        default="paper_dsg",
        metavar="V",
        help="a shipped vehicle name or a vehicle YAML file (default paper_dsg)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    path = export_plant_fmu(args.out, args.vehicle)
    print(f"hil export-fmu: wrote {path} (FMI 2.0 co-simulation, vehicle {args.vehicle})")
    return 0


def _unit(name: str) -> tuple[str, dict[str, int], float, float] | None:
    base = name.rsplit(".", 1)[-1]
    for suffix, unit, exponents, factor, offset in _UNITS:
        if base.endswith(suffix):
            return unit, exponents, factor, offset
    return None


def _add_units(description: bytes) -> bytes:
    """The pythonfmu description with a unit on every Real whose name says it, the
    UnitDefinitions they need (FMPy checks that each unit is defined), and the outputs listed
    as initial unknowns too (pythonfmu lists them only as outputs)."""
    root = ET.fromstring(description)
    used: dict[str, tuple[dict[str, int], float, float]] = {}
    for var in root.iter("ScalarVariable"):
        real = var.find("Real")
        found = _unit(var.get("name", ""))
        if real is None or found is None:
            continue
        unit, exponents, factor, offset = found
        real.set("unit", unit)
        used[unit] = (exponents, factor, offset)
    if used:
        units = ET.Element("UnitDefinitions")
        for unit, (exponents, factor, offset) in sorted(used.items()):
            element = ET.SubElement(units, "Unit", name=unit)
            attrib = {k: str(v) for k, v in exponents.items()}
            if factor != 1.0:
                attrib["factor"] = repr(factor)
            if offset:
                attrib["offset"] = repr(offset)
            ET.SubElement(element, "BaseUnit", attrib)
        # FMI 2.0 order: after CoSimulation/ModelExchange, before LogCategories
        children = list(root)
        at = next(
            (i for i, c in enumerate(children) if c.tag not in ("ModelExchange", "CoSimulation")),
            len(children),
        )
        root.insert(at, units)
    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs") if structure is not None else None
    if structure is not None and outputs is not None and structure.find("InitialUnknowns") is None:
        # every output is calculated from the start values: an initial unknown (FMI 2.0 2.2.8)
        initial = ET.SubElement(structure, "InitialUnknowns")
        for unknown in outputs.findall("Unknown"):
            ET.SubElement(initial, "Unknown", index=unknown.get("index", ""))
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def _rewrite_description(fmu: Path) -> None:
    staged = fmu.with_suffix(".units.fmu")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(staged, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _add_units(data)
            dst.writestr(item, data)
    staged.replace(fmu)


def export_plant_fmu(out: Path, vehicle: str = "paper_dsg") -> Path:
    """Build the plant FMU at ``out``; a :class:`~hil.errors.ConfigError` (one line) for a bad
    vehicle or destination, nothing written then."""
    from hil.errors import ConfigError
    from plant.errors import PlantConfigError
    from plant.loader import load_vehicle, vehicle_path

    out = Path(out)
    if out.suffix != ".fmu":
        raise ConfigError(f"{out}: the FMU's file name must end in .fmu")
    if not out.parent.is_dir():
        raise ConfigError(f"{out}: no folder {out.parent}")
    try:
        source = vehicle_path(vehicle)
        load_vehicle(source)
    except PlantConfigError as exc:
        raise ConfigError(f"--vehicle {vehicle}: {exc}") from None
    try:
        from pythonfmu.builder import FmuBuilder
    except ImportError:
        raise ConfigError("hil export-fmu needs pythonfmu (pip install pythonfmu)") from None
    from fmpy.validation import validate_fmu

    import plant

    plant_dir = Path(plant.__file__).resolve().parent  # the installed package, wherever it is
    with tempfile.TemporaryDirectory(prefix="dct-hil-export-") as tmp:
        work = Path(tmp)
        script = work / "dct_plant.py"
        shutil.copy2(SLAVE, script)
        plant_copy = work / "plant"
        shutil.copytree(
            plant_dir, plant_copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.so")
        )
        (work / "vehicle.yaml").write_bytes(Path(source).read_bytes())
        built = work / "out" / out.name
        built.parent.mkdir()
        try:
            FmuBuilder.build_FMU(
                script,
                dest=built,
                project_files=[plant_copy, work / "vehicle.yaml"],
            )
        except Exception as exc:  # pythonfmu reports what it could not build
            raise ConfigError(f"{out}: pythonfmu could not build the FMU ({exc})") from None
        _rewrite_description(built)
        problems = validate_fmu(str(built))
        if problems:
            first = re.sub(r"\s+", " ", problems[0])
            raise ConfigError(f"{out}: the exported FMU fails FMPy's validation: {first}")
        try:
            shutil.move(str(built), str(out))
        except OSError as exc:
            raise ConfigError(f"{out}: cannot write ({exc.strerror or exc})") from None
    return out
