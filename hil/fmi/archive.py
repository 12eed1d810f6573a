"""Open and check an FMU before a run: every problem is one line naming the file, exit 2.

:func:`open_fmu` reads the model description through FMPy (schema and all, a description FMPy
rejects is refused), requires the co-simulation interface, extracts the archive into a
temporary folder and finds the shared library for this platform.  A source-code FMU (no
binary, a ``sources/`` folder with its ``buildDescription.xml``, as the FMI-LS-BUS demo FMUs
ship) is compiled there with the C compiler (``cc``; the FMI headers come with FMPy).
:func:`bus_terminals` reads the FMI-LS-BUS Bus Terminals of ``terminalsAndIcons.xml`` and checks
each member variable's type, causality and MIME type against the standard.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hil.input_files import file_kind

from .lsbus import MIME_TYPE_PREFIX
from .spec import FmuError

__all__ = ["BusTerminal", "FmuArchive", "FmuError", "bus_terminals", "open_fmu"]

NETWORK_TERMINAL = "org.fmi-ls-bus.network-terminal"
CONFIGURATION_TERMINAL = "org.fmi-ls-bus.network-terminal.configuration"
WAIT_FOR_BUS_NOTIFICATION = "org.fmi_standard.fmi_ls_bus.WaitForBusNotification"
_MEMBERS = ("Rx_Data", "Tx_Data", "Rx_Clock", "Tx_Clock")


@dataclass(frozen=True)
class BusTerminal:
    """One FMI-LS-BUS CAN Bus Terminal: the value references of its four members."""

    name: str
    rx_data: int
    tx_data: int
    rx_clock: int
    tx_clock: int
    tx_clock_triggered: bool
    """A triggered output Tx_Clock (ticks when a step returns with eventHandlingNeeded), or a
    time-based input one (the bench ticks it at every communication point)."""
    rx_max_size: int | None = None
    """Rx_Data's maxSize: the most bytes one delivery may hold (None: no limit declared)."""
    notification: int | None = None
    """The value reference of the Boolean that tells the FMU to rely on bus notifications
    (the standard's WaitForBusNotification, or the Configuration Terminal's member)."""
    notification_structural: bool = False


@dataclass
class FmuArchive:
    """An opened FMU: its model description (FMPy's) and where it was extracted."""

    path: Path
    model: Any
    """fmpy.model_description.ModelDescription"""
    unzip_dir: Path
    variables: dict[str, Any]
    attributes: dict[str, dict[str, str]] = field(default_factory=dict)
    """Each variable's XML attributes by name (FMPy does not keep them all, e.g. mimeType)."""

    @property
    def fmi_version(self) -> str:
        return str(self.model.fmiVersion)

    @property
    def identifier(self) -> str:
        return str(self.model.coSimulation.modelIdentifier)

    @property
    def step_s(self) -> float | None:
        """The DefaultExperiment's stepSize, if the FMU gives one."""
        experiment = self.model.defaultExperiment
        if experiment is None or experiment.stepSize in (None, ""):
            return None
        return float(experiment.stepSize)

    def fail(self, problem: str) -> FmuError:
        return FmuError(f"{self.path}: {problem}")

    def close(self) -> None:
        shutil.rmtree(self.unzip_dir, ignore_errors=True)


def _platform_dir(fmi_version: str) -> str:
    import fmpy

    return str(fmpy.platform_tuple if fmi_version.startswith("3") else fmpy.platform)


def open_fmu(path: Path | str, *, what: str = "FMU") -> FmuArchive:
    """Check and extract ``path``; raises :class:`FmuError` (one line) for anything unusable."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except OSError:
        raise FmuError(f"{path}: no such {what} file") from None
    if not stat.S_ISREG(mode):  # a FIFO would block the zip reader, /dev/zero never ends
        raise FmuError(f"{path}: cannot read the {what}: {file_kind(mode)}, not a regular file")
    if not zipfile.is_zipfile(path):
        raise FmuError(f"{path}: not an FMU (not a zip archive)")
    try:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
    except (zipfile.BadZipFile, OSError) as exc:
        raise FmuError(f"{path}: not an FMU ({exc})") from None
    if "modelDescription.xml" not in names:
        raise FmuError(f"{path}: not an FMU (no modelDescription.xml in the archive)")
    for name in sorted(names):
        if _climbs_out(name):
            raise FmuError(
                f"{path}: not an FMU: archive member {name[:100]!r} is a path that leaves the "
                "FMU's folder (absolute, a drive, or '..')"
            )
    from fmpy import extract, read_model_description

    try:
        model = read_model_description(str(path), validate=True)
    except Exception as exc:  # FMPy raises plain Exceptions and lxml errors for a bad file
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise FmuError(f"{path}: FMPy rejects its model description: {text[:300]}") from None
    if model.coSimulation is None:
        raise FmuError(
            f"{path}: no co-simulation interface (model exchange only); the bench steps "
            "co-simulation FMUs"
        )
    unzip = Path(tempfile.mkdtemp(prefix="dct-hil-fmu-"))
    try:
        try:
            extract(str(path), str(unzip))
        except Exception as exc:  # FMPy raises bare Exceptions, zipfile BadZipFile, OSError
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise FmuError(f"{path}: cannot extract the FMU: {text[:300]}") from None
        archive = FmuArchive(
            path=path,
            model=model,
            unzip_dir=unzip,
            variables={v.name: v for v in model.modelVariables},
        )
        archive.attributes = _variable_attributes(unzip / "modelDescription.xml")
        _ensure_binary(archive)
    except BaseException:
        shutil.rmtree(unzip, ignore_errors=True)
        raise
    return archive


def _climbs_out(name: str) -> bool:
    """A zip member that would be written outside the extraction folder (FMPy's ``extract``
    raised a bare Exception with a traceback for a leading slash)."""
    parts = name.replace("\\", "/").split("/")
    return name.startswith(("/", "\\")) or ":" in parts[0] or ".." in parts


def _variable_attributes(description: Path) -> dict[str, dict[str, str]]:
    variables = ET.parse(description).getroot().find("ModelVariables")
    if variables is None:
        return {}
    return {v.get("name", ""): dict(v.attrib) for v in variables}


def _ensure_binary(archive: FmuArchive) -> None:
    """The shared library for this platform, compiled from ``sources/`` when it has none."""
    import fmpy

    platform = _platform_dir(archive.fmi_version)
    library = (
        archive.unzip_dir
        / "binaries"
        / platform
        / (archive.identifier + fmpy.sharedLibraryExtension)
    )
    if library.is_file():
        return
    sources = archive.unzip_dir / "sources"
    if not sources.is_dir():
        present = sorted(p.name for p in (archive.unzip_dir / "binaries").glob("*") if p.is_dir())
        raise archive.fail(
            f"no binary for this platform ({platform}/{library.name}); it has "
            + (", ".join(present) if present else "no binaries and no sources")
        )
    _compile(archive, sources, library)


def _compile(archive: FmuArchive, sources: Path, library: Path) -> None:
    """Build a source-code FMU per its buildDescription.xml (FMI 3) or every C file."""
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        raise archive.fail(
            f"no binary for this platform ({library.parent.name}) and no C compiler to build "
            "its sources"
        )
    files, includes, defines, std = _build_description(archive, sources)
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    library.parent.mkdir(parents=True, exist_ok=True)
    command = [
        compiler,
        "-shared",
        "-fPIC",
        "-O2",
        f"-std={std}",
        f"-I{sources}",
        *(f"-I{sources / inc}" for inc in includes),
        f"-I{headers}",
        *(f"-D{d}" for d in defines),
        *(str(sources / f) for f in files),
        "-o",
        str(library),
        "-lm",
    ]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise archive.fail(f"its sources could not be compiled ({exc})") from None
    if done.returncode != 0 or not library.is_file():
        first = next((ln for ln in done.stderr.splitlines() if "error" in ln), done.stderr.strip())
        raise archive.fail(
            f"no binary for this platform ({library.parent.name}) and its sources do not "
            f"compile: {' '.join(first.split())[:300]}"
        )


def _build_description(
    archive: FmuArchive, sources: Path
) -> tuple[list[str], list[str], list[str], str]:
    described = sources / "buildDescription.xml"
    if not described.is_file():
        every = sorted(p.name for p in sources.glob("*.c"))
        if not every:
            raise archive.fail("no binary for this platform and no C sources")
        return every, [], [], "gnu11"
    try:
        root = ET.parse(described).getroot()
    except ET.ParseError as exc:
        raise archive.fail(f"sources/buildDescription.xml: {exc}") from None
    for config in root.iter("BuildConfiguration"):
        if config.get("modelIdentifier") not in (None, archive.identifier):
            continue
        files: list[str] = []
        includes: list[str] = []
        defines: list[str] = []
        std = "gnu11"
        for fileset in config.iter("SourceFileSet"):
            language = (fileset.get("language") or "").upper()
            if language == "C99":
                std = "gnu99"
            files += [s.get("name", "") for s in fileset.iter("SourceFile")]
            includes += [i.get("name", "") for i in fileset.iter("IncludeDirectory")]
            for d in fileset.iter("PreprocessorDefinition"):
                value = d.get("value")
                defines.append(d.get("name", "") + ("" if value is None else f"={value}"))
        if files:
            return files, includes, defines, std
    raise archive.fail(
        f"sources/buildDescription.xml has no source files for {archive.identifier!r}"
    )


# ------------------------------------------------------------------ FMI-LS-BUS terminals
def _terminals_root(archive: FmuArchive) -> ET.Element | None:
    for rel in ("terminalsAndIcons/terminalsAndIcons.xml", "icons/terminalsAndIcons.xml"):
        file = archive.unzip_dir / rel
        if file.is_file():
            try:
                return ET.parse(file).getroot()
            except ET.ParseError as exc:
                raise archive.fail(f"{rel}: {exc}") from None
    return None


def bus_terminals(archive: FmuArchive) -> list[BusTerminal]:
    """The FMU's CAN Bus Terminals, each checked against the standard; [] when it has none."""
    root = _terminals_root(archive)
    if root is None:
        return []
    terminals = root.find("Terminals")
    if terminals is None:
        return []
    found: list[BusTerminal] = []
    for term in terminals.findall("Terminal"):
        if term.get("terminalKind") != NETWORK_TERMINAL:
            continue
        found.append(_bus_terminal(archive, term))
    return found


def _bus_terminal(archive: FmuArchive, term: ET.Element) -> BusTerminal:
    name = term.get("name") or "?"
    where = f"Bus Terminal {name!r}"
    members: dict[str, str] = {}
    for element in term.findall("TerminalMemberVariable"):
        members[element.get("memberName", "")] = element.get("variableName", "")
    missing = [m for m in _MEMBERS if m not in members]
    if missing:
        raise archive.fail(f"{where} lacks the member(s) {', '.join(missing)}")
    variables = {}
    for member in _MEMBERS:
        var = archive.variables.get(members[member])
        if var is None:
            raise archive.fail(
                f"{where}: {member} names {members[member]!r}, not a variable of the FMU"
            )
        variables[member] = var
    for member in ("Rx_Data", "Tx_Data"):
        var = variables[member]
        if var.type != "Binary":
            raise archive.fail(f"{where}: {member} {var.name!r} is {var.type}, not Binary")
        mime = archive.attributes.get(var.name, {}).get("mimeType", "")
        if not mime.startswith(MIME_TYPE_PREFIX):
            raise archive.fail(
                f"{where} is not a CAN terminal: {member} {var.name!r} has MIME type "
                f"{mime or 'none'!r} (the bench simulates {MIME_TYPE_PREFIX})"
            )
    for member in ("Rx_Clock", "Tx_Clock"):
        if variables[member].type != "Clock":
            raise archive.fail(
                f"{where}: {member} {variables[member].name!r} is "
                f"{variables[member].type}, not Clock"
            )
    expect = {"Rx_Data": "input", "Tx_Data": "output", "Rx_Clock": "input"}
    for member, causality in expect.items():
        if variables[member].causality != causality:
            raise archive.fail(
                f"{where}: {member} {variables[member].name!r} has causality "
                f"{variables[member].causality!r}, not {causality!r}"
            )
    tx_clock = variables["Tx_Clock"]
    triggered = tx_clock.causality == "output"
    if not triggered and tx_clock.causality != "input":
        raise archive.fail(
            f"{where}: Tx_Clock {tx_clock.name!r} has causality {tx_clock.causality!r}"
        )
    notification: Any = None
    config = next(
        (t for t in term.findall("Terminal") if t.get("terminalKind") == CONFIGURATION_TERMINAL),
        None,
    )
    if config is not None:
        for element in config.findall("TerminalMemberVariable"):
            var = archive.variables.get(element.get("variableName", ""))
            if var is not None and var.type == "Boolean":
                notification = var
                break
    if notification is None:
        notification = archive.variables.get(WAIT_FOR_BUS_NOTIFICATION)
    max_size = archive.attributes.get(variables["Rx_Data"].name, {}).get("maxSize")
    try:
        rx_max = int(max_size) if max_size not in (None, "") else None
    except ValueError:
        raise archive.fail(f"{where}: Rx_Data maxSize {max_size!r} is not a number") from None
    return BusTerminal(
        name=name,
        rx_max_size=rx_max,
        rx_data=variables["Rx_Data"].valueReference,
        tx_data=variables["Tx_Data"].valueReference,
        rx_clock=variables["Rx_Clock"].valueReference,
        tx_clock=tx_clock.valueReference,
        tx_clock_triggered=triggered,
        notification=None if notification is None else notification.valueReference,
        notification_structural=notification is not None
        and notification.causality == "structuralParameter",
    )
