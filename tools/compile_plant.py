"""Build the compiled plant: this checkout's ``plant`` package with its step compiled by mypyc.

    python tools/compile_plant.py                 # into the cache hil run uses by default
    python tools/compile_plant.py --out DIR       # into a folder of its own, for PYTHONPATH
    PYTHONPATH=DIR hil run scenarios/paper_table3.yaml

Without ``--out`` (the install step) the build goes into the cache folder named by a digest of
the plant's sources (:mod:`hil.compiled_plant`), where every later ``hil run`` finds it as
long as the sources are the ones it was built from; ``hil run`` starts the same build in the
background when it finds none.  With ``--out`` it goes into a folder of its own, which a
process uses when the folder is first on ``PYTHONPATH`` (the benchmarks and tests that
compare the two plants run that way).

The pure-Python plant stays the reference: a build holds a copy of the sources beside the
compiled modules, the checkout itself is never touched (no ``.so`` that could go stale next to
a ``.py`` someone edits).  ``tests/plant/test_compiled_plant.py`` holds it to the pure plant bit
for bit.  Which modules: every module a plant step runs; ``plant.interface``, ``plant.loader``,
``plant.input_numbers`` and ``plant.yaml_loading`` stay Python
(:data:`hil.compiled_plant.PYTHON_MODULES`).

Needs mypyc (it comes with mypy, a dependency of dct-hil), a C compiler and the Python headers.  A
build that fails says so in one line (exit 2) and leaves no half-built folder behind.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # this checkout's hil and plant, wherever it is run from

from hil.compiled_plant import build, build_cached, toolchain_problem  # noqa: E402

SOURCE = REPO / "plant"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="folder to build into (default: the cache)")
    args = parser.parse_args(argv)
    problem = toolchain_problem()
    if problem is not None:
        print(f"compile_plant: {problem}", file=sys.stderr)
        return 2
    try:
        if args.out is None:
            folder = build_cached(SOURCE)
        else:
            build(args.out, SOURCE)
            folder = args.out
    except (RuntimeError, OSError) as exc:
        print(f"compile_plant: {args.out or 'cache'}: {exc}", file=sys.stderr)
        return 2
    if args.out is None:
        print(f"compiled plant in {folder}: hil run uses it while plant/ is unchanged")
    else:
        print(f"compiled plant in {folder}: run with PYTHONPATH={folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
