"""Build the optional compiled plant: this checkout's ``plant`` package with its step compiled
by mypyc, in a folder of its own that goes first on ``PYTHONPATH``.

    python tools/compile_plant.py [--out build/compiled-plant]
    PYTHONPATH=build/compiled-plant hil run scenarios/paper_table3.yaml

The pure-Python plant stays the reference: the folder holds a copy of the sources beside the
compiled modules, the checkout itself is never touched (no ``.so`` that could go stale next to a
``.py`` someone edits), and leaving the folder off ``PYTHONPATH`` runs the pure plant again.
``tests/plant/test_compiled_plant.py`` builds it and holds it to the pure plant bit for bit.

Which modules: every module a plant step runs.  ``plant.interface`` (the input, sensor, truth
and fault records users and the bench build and set), ``plant.loader`` (YAML, once per
run) and ``plant.input_numbers`` (the loader's number rule; its error class subclasses yaml's,
which mypyc refuses) stay Python, so those records behave exactly as the pure plant's do.

Needs mypyc (it comes with mypy: the ``dev`` extra), a C compiler and the Python headers.  A
build that fails says so in one line (exit 2) and leaves no half-built folder behind.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SOURCE = REPO / "plant"
DEFAULT_OUT = REPO / "build" / "compiled-plant"
#: Modules kept as Python (see the module docstring).
PYTHON_MODULES = frozenset({"__init__.py", "input_numbers.py", "interface.py", "loader.py"})


def compiled_modules(package: Path) -> list[Path]:
    """The package's modules that mypyc compiles, in name order."""
    return sorted(p for p in package.glob("*.py") if p.name not in PYTHON_MODULES)


def build(out: Path) -> None:
    """Copy ``plant/`` into ``out/plant`` and compile it there; ``out`` is replaced whole only
    once the build has succeeded."""
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}-") as tmp:
        work = Path(tmp)
        package = work / "plant"
        shutil.copytree(SOURCE, package, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
        modules = [str(p.relative_to(work)) for p in compiled_modules(package)]
        done = subprocess.run(
            [sys.executable, "-m", "mypyc", *modules],
            cwd=work,
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            lines = (done.stdout + done.stderr).strip().splitlines() or ["(no output)"]
            raise RuntimeError(f"mypyc failed (exit {done.returncode}): {lines[-1]}")
        shutil.rmtree(work / "build", ignore_errors=True)  # C sources and objects
        staging = work / "out"
        staging.mkdir()
        for item in work.iterdir():
            if item != staging:
                shutil.move(str(item), staging / item.name)
        if out.exists():
            shutil.rmtree(out)
        staging.rename(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder to build into")
    args = parser.parse_args(argv)
    try:
        import mypyc  # noqa: F401 - only to say clearly that it is missing
    except ImportError:
        print("compile_plant: mypyc is not installed (pip install mypy)", file=sys.stderr)
        return 2
    try:
        build(args.out)
    except (RuntimeError, OSError) as exc:
        print(f"compile_plant: {args.out}: {exc}", file=sys.stderr)
        return 2
    print(f"compiled plant in {args.out}: run with PYTHONPATH={args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
