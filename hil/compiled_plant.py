"""The compiled plant by default: built once per version of the plant's sources, used only when
it was built from exactly the sources in use.

The plant is pure Python and stays the reference; compiled by mypyc (``plant/``'s step modules
as C extensions) it is the same code, bit for bit the same results
(``tests/plant/test_compiled_plant.py``), about 2.5x faster per step.  A build lives in a
cache folder named by a digest of every file of the ``plant`` package in use (and of the
interpreter it was built for): editing one line of the plant changes the digest, so a build of
other sources is never found, never loaded, and the pure plant runs until the new sources are
built.  Nothing is ever written beside the sources.

* **where**: ``$XDG_CACHE_HOME/dct-hil/compiled-plant/<digest>`` (``~/.cache/...`` by default);
  a build appears there whole (built in a temporary folder, renamed into place) with a
  ``BUILT`` marker last, and a build that failed leaves a ``FAILED`` note for that digest so
  it is not retried on every run; older digests are pruned.
* **when**: ``python tools/compile_plant.py`` builds it now (the install step, docs/design.md);
  otherwise the first ``hil run`` at a terminal that finds none starts one in the background
  (a detached, niced process; one at a time, under a lock) and runs on the pure plant, and the
  runs after it finish use it (a run from a script or a test suite never starts a compiler
  behind its caller's back: there the install step builds it).  Without mypyc (it comes with
  mypy, one of dct-hil's dependencies), a C compiler or the Python headers nothing is built and
  the pure plant runs.
* **how it is used**: :func:`use_compiled_plant`, called by the ``hil`` process before any
  plant module that mypyc compiles is imported, puts the build's ``plant`` folder first on the
  ``plant`` package's ``__path__`` (its compiled modules are found before the sources; the
  modules kept as Python, ``plant.interface`` and the loader among them, stay the sources') and
  the build folder on ``sys.path`` for mypyc's shared library.  ``plant.compiled()`` says which
  plant steps.  Library users who import the plant themselves get the pure plant unless they
  call it too.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

__all__ = [
    "PYTHON_MODULES",
    "build",
    "build_cached",
    "build_key",
    "cache_root",
    "dask_setup",
    "find_build",
    "plant_sources",
    "start_background_build",
    "toolchain_problem",
    "use_compiled_plant",
]

#: Modules kept as Python: the records users and the bench build and set (``interface``), the
#: YAML loader (once per run), the input-number rule (its error class subclasses yaml's, which
#: mypyc refuses), the libyaml loading (its loaders derive from PyYAML's C parser type) and the
#: package itself, so those behave exactly as the pure plant's do.
PYTHON_MODULES = frozenset(
    {"__init__.py", "input_numbers.py", "interface.py", "loader.py", "yaml_loading.py"}
)
BUILT = "BUILT"
FAILED = "FAILED"
_KEEP_BUILDS = 3
"""Builds of other digests kept (the newest), so switching between branches does not rebuild."""


def plant_sources() -> Path:
    """The folder of the ``plant`` package in use (its sources, wherever it is installed)."""
    import plant

    return Path(plant.__file__ or "").resolve().parent


def _source_files(source: Path) -> list[Path]:
    """The package's modules (what a build compiles or is compiled against)."""
    with os.scandir(source) as entries:
        return sorted(Path(e.path) for e in entries if e.name.endswith(".py") and e.is_file())


def build_key(source: Path | None = None) -> str:
    """The digest a build of ``source`` (default: the plant in use) is filed under: every
    module of the package, by name and content, and the interpreter's version and ABI."""
    source = plant_sources() if source is None else source
    digest = hashlib.sha256()
    digest.update(f"{sys.version}\0{EXTENSION_SUFFIXES[0]}\0".encode())
    for path in _source_files(source):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:32]


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/dct-hil/compiled-plant`` (``~/.cache`` when it is not set or not an
    absolute path, as the XDG specification says); RuntimeError without a home folder."""
    base = Path(os.environ.get("XDG_CACHE_HOME", ""))
    if not base.is_absolute():
        home = Path(os.environ.get("HOME", "") or Path.home())
        if not home.is_absolute() or home == Path(home.anchor):
            raise RuntimeError("no home folder to keep the compiled plant's cache in")
        base = home / ".cache"
    return base / "dct-hil" / "compiled-plant"


def find_build(key: str | None = None) -> Path | None:
    """The complete build of the plant in use (of ``key``), or None."""
    folder = cache_root() / (build_key() if key is None else key)
    return folder if (folder / BUILT).is_file() else None


def _compiled_names(build_dir: Path) -> set[str]:
    suffix = EXTENSION_SUFFIXES[0]
    return {f"plant.{p.name[: -len(suffix)]}" for p in (build_dir / "plant").glob(f"*{suffix}")}


def use_compiled_plant() -> bool:
    """Step the compiled plant from here on if an up-to-date build exists; whether the
    compiled plant is the one in use.  A no-op once any module it compiles has been imported
    from the sources (mixing the two would give two copies of a class): then False."""
    import importlib.util

    import plant

    spec = importlib.util.find_spec("plant.model")  # found, not imported
    if spec is not None and not (spec.origin or "").endswith(".py"):
        return True  # already compiled (a build first on PYTHONPATH, or called before)
    try:
        build_dir = find_build()
    except (OSError, RuntimeError):  # an unreadable plant, no home folder to hold a cache
        return False
    if build_dir is None:
        return False
    names = _compiled_names(build_dir)
    expected = {f"plant.{p.stem}" for p in compiled_modules(plant_sources())}
    if names != expected or not any(build_dir.glob(f"*__mypyc{EXTENSION_SUFFIXES[0]}")):
        return False  # an incomplete build (files removed by hand): the pure plant
    if names & set(sys.modules):
        return False
    sys.path.append(str(build_dir))  # mypyc's shared library is a top-level module
    plant.__path__.insert(0, str(build_dir / "plant"))
    return True


def dask_setup(worker: object) -> None:
    """Dask's worker preload hook (``distributed.worker.preload``): a local campaign's workers
    step the compiled plant when the ``hil campaign`` process does (hil.campaign.executor asks
    for it then), chosen before a task brings in any plant module."""
    use_compiled_plant()


def toolchain_problem() -> str | None:
    """Why no compiled plant can be built here (None: mypyc, a C compiler and the headers)."""
    import importlib.util
    import shutil
    import sysconfig

    if importlib.util.find_spec("mypyc") is None:
        return "mypyc is not installed (pip install mypy)"
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        return f"no C compiler ({compiler})"
    if not (Path(sysconfig.get_paths()["include"]) / "Python.h").exists():
        return "no Python headers"
    return None


def compiled_modules(package: Path) -> list[Path]:
    """The package's modules that mypyc compiles, in name order."""
    return sorted(p for p in package.glob("*.py") if p.name not in PYTHON_MODULES)


def build(out: Path, source: Path | None = None) -> None:
    """Copy ``source`` (default: the plant in use) into ``out/plant`` and compile it there;
    ``out`` is replaced whole only once the build has succeeded (RuntimeError otherwise)."""
    import shutil
    import subprocess
    import tempfile

    source = plant_sources() if source is None else source
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}-") as tmp:
        work = Path(tmp)
        package = work / "plant"
        shutil.copytree(source, package, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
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
        shutil.rmtree(work / ".mypy_cache", ignore_errors=True)
        staging = work / "out"
        staging.mkdir()
        for item in work.iterdir():
            if item != staging:
                shutil.move(str(item), staging / item.name)
        if out.exists():
            shutil.rmtree(out)
        staging.rename(out)


def build_cached(source: Path | None = None) -> Path:
    """Build the plant in use into the cache (unless it is there already) and prune builds of
    other sources; the build's folder.  RuntimeError or OSError when it cannot be built (a
    ``FAILED`` note is left for the digest)."""
    import fcntl

    source = plant_sources() if source is None else source
    key = build_key(source)
    root = cache_root()
    root.mkdir(parents=True, exist_ok=True)
    with open(root / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one build at a time; a second waits, then finds it
        folder = root / key
        if not (folder / BUILT).is_file():
            try:
                build(folder, source)
                _keep_only_compiled(folder / "plant")
            except (RuntimeError, OSError) as exc:
                with contextlib.suppress(OSError):
                    (root / f"{key}.{FAILED}").write_text(f"{exc}\n")
                raise
            (folder / BUILT).write_text(f"{source}\n")
            with contextlib.suppress(OSError):
                (root / f"{key}.{FAILED}").unlink()
        _prune(root, key)
    return folder


def _keep_only_compiled(package: Path) -> None:
    """A cached build holds only the compiled modules: the package, the modules kept as Python
    and the data (the vehicles) come from the sources in use, never from a copy."""
    import shutil

    suffix = EXTENSION_SUFFIXES[0]
    for item in package.iterdir():
        if not item.name.endswith(suffix):
            if item.is_dir():
                shutil.rmtree(item)
            else:
                item.unlink()


def _prune(root: Path, keep: str) -> None:
    import shutil

    others = sorted(
        (p for p in root.iterdir() if p.is_dir() and p.name != keep and not p.name.startswith(".")),
        key=lambda p: p.stat().st_mtime,
        reverse=True,
    )
    for old in others[_KEEP_BUILDS - 1 :]:
        shutil.rmtree(old, ignore_errors=True)


def start_background_build() -> bool:
    """Start building the plant in use into the cache in a detached, niced process when there
    is no build, no failed attempt and no build running, and a toolchain; whether one started.
    Never raises: the run goes on with the pure plant either way."""
    import subprocess

    try:
        key = build_key()
        root = cache_root()
        if (root / key / BUILT).is_file() or (root / f"{key}.{FAILED}").exists():
            return False
        if toolchain_problem() is not None:
            return False
        root.mkdir(parents=True, exist_ok=True)
        import fcntl

        with open(root / ".lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return False  # a build is running
        log = open(root / ".build.log", "w")  # noqa: SIM115 - the child's, closed below
        with log:
            subprocess.Popen(
                [sys.executable, "-m", "hil.compiled_plant"],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=log,
                start_new_session=True,  # not ended with the run, nor by its Ctrl-C
                preexec_fn=lambda: os.nice(10),
                env={**os.environ, "PYTHONPATH": os.pathsep.join(_import_path())},
            )
        return True
    except (OSError, RuntimeError, ValueError, subprocess.SubprocessError):
        return False


def _import_path() -> list[str]:
    """Where this process found ``hil`` and ``plant``, for the build process to find the same."""
    import hil

    here = {str(Path(hil.__file__ or "").resolve().parents[1]), str(plant_sources().parent)}
    return [*sorted(here), *os.environ.get("PYTHONPATH", "").split(os.pathsep)]


def main() -> int:
    """``python -m hil.compiled_plant``: build the plant in use into the cache now."""
    problem = toolchain_problem()
    if problem is not None:
        print(f"compiled plant: not built: {problem}", file=sys.stderr)
        return 2
    try:
        folder = build_cached()
    except (RuntimeError, OSError) as exc:
        print(f"compiled plant: build failed: {exc}", file=sys.stderr)
        return 2
    print(f"compiled plant in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
