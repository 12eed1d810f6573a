"""Builds the test FMUs of tests/fmi from their C sources with the C compiler (gcc/cc).

The FMI 3.0 headers are FMPy's (``fmpy/c-code``); the LS-BUS helpers and the FMI frame are
dct-hil's (examples/lsbus_fmu).  Tests that need an FMU skip cleanly where no compiler is.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NODE_DIR = Path(__file__).resolve().parent / "can_node"
FRAME_DIR = ROOT / "examples" / "lsbus_fmu"


def compiler() -> str | None:
    return shutil.which("cc") or shutil.which("gcc")


def fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def build_node_fmu(
    out: Path,
    *,
    defines: Sequence[str] = (),
    step: str = "0.001",
    terminal: str = "CanChannel",
    source_only: bool = False,
    mime: str | None = None,
    rx_max_size: int = 65536,
) -> Path:
    """The test node as ``out`` (an .fmu): compiled for this platform, or sources only."""
    import fmpy

    cc = compiler()
    assert cc is not None
    description = (NODE_DIR / "modelDescription.xml").read_text().replace("@STEP@", step)
    description = description.replace('maxSize="65536"', f'maxSize="{rx_max_size}"')
    if mime is not None:
        description = description.replace(
            "application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;", mime
        )
    terminals = (NODE_DIR / "terminalsAndIcons.xml").read_text().replace("@TERMINAL@", terminal)
    sources = [NODE_DIR / "can_node.c", FRAME_DIR / "fmi3_cs.c"]
    headers = [FRAME_DIR / "fmi3_cs.h", FRAME_DIR / "lsbus_can.h"]
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", description)
        zf.writestr("terminalsAndIcons/terminalsAndIcons.xml", terminals)
        if source_only:
            for f in (*sources, *headers):
                zf.write(f, f"sources/{f.name}")
            listed = "".join(f'<SourceFile name="{f.name}"/>' for f in sources)
            defs = "".join(
                f'<PreprocessorDefinition name="{d.partition("=")[0]}"'
                + (f' value="{d.partition("=")[2]}"' if "=" in d else "")
                + "/>"
                for d in defines
            )
            zf.writestr(
                "sources/buildDescription.xml",
                '<?xml version="1.0" encoding="UTF-8"?><fmiBuildDescription fmiVersion="3.0">'
                '<BuildConfiguration modelIdentifier="can_node"><SourceFileSet language="C99">'
                f"{listed}{defs}</SourceFileSet></BuildConfiguration></fmiBuildDescription>",
            )
        else:
            library = out.with_suffix(".so")
            subprocess.run(
                [
                    cc,
                    "-shared",
                    "-fPIC",
                    "-O1",
                    "-std=c99",
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    f"-I{FRAME_DIR}",
                    f"-I{fmi_headers()}",
                    *(f"-D{d}" for d in defines),
                    *map(str, sources),
                    "-o",
                    str(library),
                    "-lm",
                ],
                check=True,
                capture_output=True,
                text=True,
            )
            zf.write(library, f"binaries/{fmpy.platform_tuple}/can_node.so")
            library.unlink()
    return out


FLOAT32_PLANT_DIR = Path(__file__).resolve().parent / "float32_plant"


def build_float32_plant_fmu(out: Path) -> Path:
    """The Float32 toy plant (tests/fmi/float32_plant) as ``out``, compiled for this platform."""
    import fmpy

    cc = compiler()
    assert cc is not None
    out.parent.mkdir(parents=True, exist_ok=True)
    library = out.with_suffix(".so")
    subprocess.run(
        [
            cc,
            "-shared",
            "-fPIC",
            "-O1",
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{fmi_headers()}",
            str(FLOAT32_PLANT_DIR / "float32_plant.c"),
            str(FLOAT32_PLANT_DIR / "unsupported.c"),
            "-o",
            str(library),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(FLOAT32_PLANT_DIR / "modelDescription.xml", "modelDescription.xml")
        zf.write(library, f"binaries/{fmpy.platform_tuple}/float32_plant.so")
    library.unlink()
    return out
