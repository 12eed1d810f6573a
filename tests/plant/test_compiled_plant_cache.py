"""The compiled plant by default (hil.compiled_plant): ``hil run`` steps the cached build when it
was built from the plant's sources in use, else the pure plant; never a stale build, never two
plants mixed, the same run folder either way.

The build goes into a cache of this test's own (``XDG_CACHE_HOME``), built once for the
module by ``tools/compile_plant.py`` as the install step does it.  Skipped, saying why, where
mypyc, a C compiler or the Python headers are missing.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hil.compiled_plant import (
    BUILT,
    build_key,
    cache_root,
    start_background_build,
    toolchain_problem,
)

ROOT = Path(__file__).resolve().parents[2]
PROBE = (
    "from hil.compiled_plant import use_compiled_plant\n"
    "import plant\n"
    "print(use_compiled_plant(), plant.compiled())\n"
)


def _env(cache: Path, *paths: Path) -> dict[str, str]:
    return {
        **os.environ,
        "XDG_CACHE_HOME": str(cache),
        "PYTHONPATH": os.pathsep.join(str(p) for p in (*paths, ROOT)),
    }


def _python(args: list[str], env: dict[str, str], cwd: Path) -> str:
    done = subprocess.run([sys.executable, *args], env=env, cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An ``XDG_CACHE_HOME`` holding the compiled plant of this checkout."""
    why = toolchain_problem()
    if why is not None:
        pytest.skip(why)
    cache = tmp_path_factory.mktemp("xdg")
    out = _python([str(ROOT / "tools" / "compile_plant.py")], _env(cache), cache)
    folder = cache / "dct-hil" / "compiled-plant" / build_key(ROOT / "plant")
    assert str(folder) in out and (folder / BUILT).is_file()
    # only the compiled modules: the package, the Python modules and the data are the sources'
    assert all(p.suffix == ".so" for p in (folder / "plant").iterdir())
    return cache


def _run(scenario: str, cache: Path, cwd: Path, *extra: str) -> tuple[str, dict[str, str]]:
    """Which plant ran and the digest of each file of the run folder (the summary without its
    wall-clock timing and pid-tagged bus names; junit.xml holds wall-clock times)."""
    out = cwd / "run"
    cwd.mkdir()
    args = ["-m", "hil", "run", str(ROOT / "scenarios" / scenario), "--out", str(out)]
    _python([*args, "--no-plots", *extra], _env(cache), cwd)
    summary = json.loads((out / "summary.json").read_text())
    plant = summary["timing"]["plant"]
    del summary["timing"], summary["buses"]
    digests = {}
    for f in sorted(out.iterdir()):
        if f.name != "junit.xml":
            data = f.read_bytes()
            if f.name == "summary.json":
                data = json.dumps(summary, sort_keys=True).encode()
            digests[f.name] = hashlib.sha256(data).hexdigest()
    return plant, digests


def test_hil_run_steps_the_cached_build_and_the_pure_plant_gives_the_same_folder(
    cache: Path, tmp_path: Path
) -> None:
    fast_plant, fast = _run("launch_and_shift.yaml", cache, tmp_path / "default")
    pure_plant, pure = _run("launch_and_shift.yaml", cache, tmp_path / "pure", "--pure-plant")
    assert (fast_plant, pure_plant) == ("compiled", "python")
    assert {"can.blf", "trace.csv", "events.csv", "summary.json"} <= set(pure)
    assert fast == pure


def test_a_build_of_other_sources_is_never_used(cache: Path, tmp_path: Path) -> None:
    edited = tmp_path / "src"
    shutil.copytree(ROOT / "plant", edited / "plant", ignore=shutil.ignore_patterns("__pycache__"))
    model = edited / "plant" / "model.py"
    model.write_text(model.read_text() + "\n# one edited line\n")
    assert _python(["-c", PROBE], _env(cache), tmp_path) == "True True\n"
    assert _python(["-c", PROBE], _env(cache, edited), tmp_path) == "False False\n"
    assert build_key(edited / "plant") != build_key(ROOT / "plant")


def test_an_incomplete_build_is_not_used(cache: Path, tmp_path: Path) -> None:
    """A build whose files were removed by hand (a cleaner, a full disk) is not loaded."""
    broken = tmp_path / "xdg"
    shutil.copytree(cache, broken)
    folder = broken / "dct-hil" / "compiled-plant" / build_key(ROOT / "plant")
    next((folder / "plant").glob("driveline*")).unlink()
    assert _python(["-c", PROBE], _env(broken), tmp_path) == "False False\n"


def test_plants_are_never_mixed(cache: Path, tmp_path: Path) -> None:
    """Once a module the build compiles was imported from the sources, the pure plant stays."""
    code = "import plant.driveline\n" + PROBE
    assert _python(["-c", code], _env(cache), tmp_path) == "False False\n"


def test_no_build_no_compiled_plant(tmp_path: Path) -> None:
    assert _python(["-c", PROBE], _env(tmp_path / "empty"), tmp_path) == "False False\n"


@pytest.mark.parametrize(("home", "xdg"), [("", ""), ("/", ""), ("relative", "also-relative")])
def test_the_cache_is_never_a_relative_or_root_folder(
    home: str, xdg: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HOME", home)
    monkeypatch.setenv("XDG_CACHE_HOME", xdg)
    with pytest.raises(RuntimeError, match="no home folder"):
        cache_root()
    assert start_background_build() is False  # nothing started, nothing written


def test_the_cache_follows_xdg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_root() == tmp_path / "dct-hil" / "compiled-plant"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative")  # ignored, as XDG says
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_root() == tmp_path / "home" / ".cache" / "dct-hil" / "compiled-plant"
