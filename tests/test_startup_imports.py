"""What a process of the ``hil`` command imports: only what its subcommand uses (issue 27).

Startup is part of every command's time (a campaign runs thousands), so the heavy libraries
(matplotlib, numpy, Dask, SciPy, pandas, asammdf, FMPy, odxtools) are imported where they are
used, and ``hil tcu`` (the reference TCU alone, e.g. as a lock-step client) does not build the
plant it never steps: :mod:`plant` loads its names on first use.  Each check runs in a fresh
interpreter, since this test process has imported everything already.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("matplotlib", "numpy", "dask", "scipy", "pandas", "asammdf", "fmpy", "odxtools", "PIL")


def _modules_after(code: str) -> tuple[str, set[str]]:
    """(the line ``code`` printed last, the modules loaded) of ``code`` run alone."""
    script = code + "\nimport sys\nprint('--modules--')\nprint('\\n'.join(sorted(sys.modules)))\n"
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    marker = lines.index("--modules--")
    return (lines[marker - 1] if marker else ""), set(lines[marker + 1 :])


def _tops(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


def test_building_the_cli_imports_no_heavy_library() -> None:
    """As the ``hil`` process does it (:func:`hil.cli.console_main`: python-can without the
    asammdf its MF4 module would import)."""
    code = (
        "from hil.python_can_import import import_python_can_without_mf4\n"
        "import_python_can_without_mf4()\n"
        "from hil.cli import build_parser\n"
        "build_parser()"
    )
    _, modules = _modules_after(code)
    assert _tops(modules) & set(HEAVY) == set()


def test_the_tcu_command_imports_neither_the_plant_nor_the_bench(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from hil.cli import console_main\n"
        f"sys.argv = ['hil', 'tcu', '--sil', 'unix:{tmp_path / 'none.sock'}',"
        " '--connect-timeout', '0.01']\n"
        "print(console_main())"  # exit 2: nothing listens; the node was built before connecting
    )
    exit_code, modules = _modules_after(code)
    assert exit_code == "2"
    assert "hil.tcu.node" in modules and "hil.sil.client" in modules
    assert _tops(modules) & set(HEAVY) == set()
    loaded = {m for m in modules if m.startswith(("plant.", "hil.scenario", "hil.bench"))}
    plant_readers = {"plant.input_numbers", "plant.yaml_loading"}  # the calibration's reading
    assert loaded <= {*plant_readers, "plant.interface", "plant.errors"}, loaded
    commands = {m for m in modules if m.startswith("hil.commands.")}
    assert commands == {"hil.commands.tcu"}  # only the subcommand that runs
    assert "hil.replay" not in modules


def test_help_and_an_unknown_command_still_list_every_subcommand() -> None:
    from hil.cli import build_parser

    def commands(parser: argparse.ArgumentParser) -> list[str]:
        (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        return list(action.choices)

    every = ["run", "tcu", "replay", "campaign", "export-fmu", "describe"]
    assert commands(build_parser()) == commands(build_parser("no-such-command")) == every
    assert commands(build_parser("tcu")) == ["tcu"]


def test_the_plant_package_gives_its_names_on_first_use() -> None:
    code = (
        "import sys\n"
        "import plant\n"
        "before = 'plant.model' in sys.modules\n"
        "from plant import Plant, load_vehicle\n"
        "p = Plant(load_vehicle('paper_dsg'), dt_s=0.001)\n"
        "print(before, type(p).__module__, 'compiled' in dir(plant))"
    )
    first, _ = _modules_after(code)
    assert first == "False plant.model True"
    proc = subprocess.run(
        [sys.executable, "-c", "import plant; plant.no_such_name"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 1 and "has no attribute 'no_such_name'" in proc.stderr


def test_a_run_without_fmus_imports_no_fmu_machinery(tmp_path: Path) -> None:
    """``hil run`` of a scenario with no FMU: of :mod:`hil.fmi` only the node record
    (:mod:`hil.fmi.spec`), and of the commands only ``run``."""
    code = (
        "import sys\n"
        "from hil.cli import console_main\n"
        f"sys.argv = ['hil', 'run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r},"
        f" '--no-plots', '--out', {str(tmp_path / 'run')!r}]\n"
        "print(console_main())"
    )
    exit_code, modules = _modules_after(code)
    assert exit_code == "0"
    assert {m for m in modules if m.startswith("hil.fmi")} == {"hil.fmi", "hil.fmi.spec"}
    assert {m for m in modules if m.startswith("hil.commands.")} == {"hil.commands.run"}


def test_the_hil_process_leaves_its_objects_to_the_exit(tmp_path: Path) -> None:
    """After a command :func:`hil.cli.console_main` freezes the process's objects
    (:func:`gc.freeze`: the interpreter's final collections walked them all, 0.02-0.04 s after
    a run); the atexit handlers still run, and the run folder is whole.  :func:`hil.cli.main`,
    which a library or a test calls in its own process, does not freeze anything."""
    out = tmp_path / "run"
    code = (
        "import atexit, gc, sys\n"
        "from hil.cli import console_main\n"
        "atexit.register(lambda: print('atexit ran'))\n"
        f"sys.argv = ['hil', 'run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r},"
        f" '--no-plots', '--out', {str(out)!r}]\n"
        "code = console_main()\n"
        "print(gc.get_freeze_count() > 0, code)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-2:] == ["True 0", "atexit ran"]
    assert (out / "summary.json").is_file() and (out / "can.blf").is_file()
    code = (
        "import gc\n"
        "from hil.cli import main\n"
        f"code = main(['run', {str(ROOT / 'scenarios/launch_and_shift.yaml')!r}, '--no-plots',"
        f" '--out', {str(tmp_path / 'second')!r}])\n"
        "print(gc.get_freeze_count(), code)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert proc.stdout.splitlines()[-1] == "0 0", proc.stderr
