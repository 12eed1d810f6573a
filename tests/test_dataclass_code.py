"""hil.dataclass_code: the ``hil`` process takes the dataclasses' generated code from a cache
that earlier processes filled, and the classes are exactly the ones the decorator builds."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hil import dataclass_code

ROOT = Path(__file__).resolve().parents[1]

_DESCRIBE = """
import dataclasses, json, sys
import hil.scenario.model, hil.tcu.calibration, plant.params, hil.sil.client
rows = {}
METHODS = ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__")
for name in ("hil.scenario.model", "hil.tcu.calibration", "plant.params", "hil.sil.client"):
    for cls in vars(sys.modules[name]).values():
        if isinstance(cls, type) and dataclasses.is_dataclass(cls) and cls.__module__ == name:
            for attr in METHODS:
                code = getattr(vars(cls).get(attr), "__code__", None)
                if code is not None:
                    rows[f"{cls.__qualname__}.{attr}"] = [
                        code.co_code.hex(), repr(code.co_consts), code.co_names, code.co_varnames,
                        code.co_freevars, code.co_flags, code.co_filename, code.co_qualname,
                        code.co_firstlineno, code.co_argcount, code.co_kwonlyargcount,
                    ]
"""


def _python(code: str, cache_home: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, XDG_CACHE_HOME=str(cache_home), PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=300
    )


def _hil_tcu(tmp_path: Path) -> str:
    """A short ``hil`` process (``hil tcu`` finding nobody to connect to: exit 2) that prints
    how many dataclass texts it found in the cache and compiled."""
    return (
        "import sys\n"
        "from hil import dataclass_code\n"
        "from hil.cli import console_main\n"
        f"sys.argv = ['hil', 'tcu', '--sil', 'unix:{tmp_path / 'none.sock'}',"
        " '--connect-timeout', '0.01']\n"
        "code = console_main()\n"
        "cache = dataclass_code.installed()\n"
        "print(code, cache.found, cache.compiled)\n"
    )


def test_a_second_hil_process_compiles_no_dataclass_text(tmp_path: Path) -> None:
    home = tmp_path / "cache"
    first = _python(_hil_tcu(tmp_path), home)
    code, found, compiled = map(int, first.stdout.split())
    assert code == 2 and compiled > 50, first.stderr  # found: texts repeated in the process
    (cache_file,) = (home / "dct-hil" / "dataclass-code").iterdir()
    assert cache_file.name.startswith(sys.implementation.cache_tag)
    second = _python(_hil_tcu(tmp_path), home)
    assert list(map(int, second.stdout.split())) == [2, found + compiled, 0], second.stderr


def test_the_classes_are_the_ones_the_decorator_builds(tmp_path: Path) -> None:
    """Every generated method of hil's and plant's dataclasses, built from a warm cache, has
    the code the decorator compiles itself: same bytecode, constants, names, flags."""
    home = tmp_path / "cache"
    plain = _python(_DESCRIBE + "print(json.dumps(rows))", home)
    assert plain.returncode == 0, plain.stderr
    fill = (
        "from hil import dataclass_code\n"
        "cache = dataclass_code.install()\n" + _DESCRIBE + "cache.save()\n"
    )
    assert _python(fill, home).returncode == 0
    warm = _python(
        "from hil import dataclass_code\n"
        "cache = dataclass_code.install()\n"
        + _DESCRIBE
        + "print(json.dumps(rows)); print(cache.found, cache.compiled)",
        home,
    )
    assert warm.returncode == 0, warm.stderr
    rows, counts = warm.stdout.splitlines()
    found, compiled = map(int, counts.split())
    assert found > 100 and compiled == 0
    expected = json.loads(plain.stdout)
    assert len(expected) > 150
    assert json.loads(rows) == expected


def test_a_damaged_or_foreign_cache_file_is_an_empty_cache(tmp_path: Path) -> None:
    path = tmp_path / "cache.marshal"
    for junk in (b"", b"\x00garbage", b"\xe3" * 40):
        path.write_bytes(junk)
        cache = dataclass_code.CodeCache(path)
        assert cache.blobs == {}
    namespace: dict[str, object] = {}
    cache.exec("def f(x):\n    return x + 1\n", namespace)
    cache.save()
    again = dataclass_code.CodeCache(path)
    assert len(again.blobs) == 1
    again.exec("def f(x):\n    return x + 1\n", namespace)
    assert (again.found, again.compiled) == (1, 0)
    assert namespace["f"](1) == 2  # type: ignore[operator]


def test_the_cache_keeps_at_most_max_entries(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Beyond MAX_ENTRIES texts a save keeps only the ones its process used."""
    path = tmp_path / "cache.marshal"
    monkeypatch.setattr(dataclass_code, "MAX_ENTRIES", 3)
    first = dataclass_code.CodeCache(path)
    for n in range(3):
        first.exec(f"x = {n}\n", {})
    first.save()
    second = dataclass_code.CodeCache(path)
    second.exec("x = 0\n", {})
    second.exec("x = 99\n", {})
    second.save()
    assert len(dataclass_code.CodeCache(path).blobs) == 2


def test_a_cache_folder_that_cannot_be_written_is_no_error(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    cache = dataclass_code.CodeCache(blocked / "sub" / "cache.marshal")
    cache.exec("x = 1\n", {})
    cache.save()  # nothing written, nothing raised
    assert not (blocked / "sub").exists()


def test_a_damaged_entry_is_compiled_again(tmp_path: Path) -> None:
    path = tmp_path / "cache.marshal"
    cache = dataclass_code.CodeCache(path)
    cache.exec("x = 1\n", {})
    cache.save()
    again = dataclass_code.CodeCache(path)
    (key,) = again.blobs
    again.blobs[key] = b"\x00not marshal"
    namespace: dict[str, object] = {}
    again.exec("x = 1\n", namespace)
    assert (again.found, again.compiled, namespace["x"]) == (0, 1, 1)
