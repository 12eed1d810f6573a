"""What a signal map or a TCU map says is what the bench does, or the map is refused in one
line naming the file and the entry (exit 2, nothing written): E2E name patterns, E2E signals
the message does not have, value tables, constants, ranges, builtin: names."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "coast_down.yaml"
SIGNAL_MAP = (ROOT / "dbc" / "default_map.yaml").read_text()
TCU_MAP = (ROOT / "hil" / "tcu" / "default_tcu_map.yaml").read_text()


def _builtin(text: str) -> str:
    """A copy of a shipped map that works from anywhere (its DBCs named builtin:)."""
    return re.sub(r"dbc: (\w+\.dbc)", r"dbc: builtin:\1", text)


def _refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], *, signal_map: str = "", tcu_map: str = ""
) -> str:
    argv = ["run", str(SCENARIO), "--out", str(tmp_path / "out"), "--no-plots"]
    for option, text, name in (
        ("--signal-map", signal_map, "map.yaml"),
        ("--tcu-map", tcu_map, "tcu_map.yaml"),
    ):
        if text:
            (tmp_path / name).write_text(text)
            argv += [option, str(tmp_path / name)]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert not (tmp_path / "out").exists()
    return err[0]


PATTERNS = [
    ("{message.nope}", "unknown field {message.nope}"),
    ("{message:10000000000}", "unknown field {message:10000000000}"),
    ("{message!r}_CRC", "unknown field {message!r}"),
    ("{0}_CRC", "unknown field {0}"),
    ("{}_CRC", "unknown field {}"),
    ("{msg}_CRC", "unknown field {msg}"),
    ("{message_CRC", "expected '}'"),
]


@pytest.mark.parametrize(("pattern", "expected"), PATTERNS)
@pytest.mark.parametrize("which", ["signal map", "tcu map"])
def test_an_e2e_pattern_knows_only_message(
    pattern: str, expected: str, which: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = SIGNAL_MAP if which == "signal map" else TCU_MAP
    old = '  crc_signal: "{message}_CRC"\n'
    assert old in base
    text = _builtin(base).replace(old, f'  crc_signal: "{pattern}"\n')
    name = "map.yaml" if which == "signal map" else "tcu_map.yaml"
    err = (
        _refused(tmp_path, capsys, signal_map=text)
        if which == "signal map"
        else _refused(tmp_path, capsys, tcu_map=text)
    )
    assert str(tmp_path / name) in err and "e2e.crc_signal" in err, err
    assert expected in err and "the only field is {message}" in err, err
    assert len(err) < 300


def test_literal_braces_and_message_expand() -> None:
    from hil.can.e2e import expand_pattern

    assert expand_pattern("{message}_CRC", "ENG_1") == "ENG_1_CRC"
    assert expand_pattern("{{x}}{message}{message}", "M") == "{x}MM"
    assert expand_pattern("CHECKSUM", "M") == "CHECKSUM"


def _climbing(tmp_path: Path, name: str) -> str:
    """A real file outside the shipped folders, named by a path that climbs out of dbc/."""
    import os

    from hil.resources import dbc_dir

    source = ROOT / "dbc" / ("vehicle.dbc" if name.endswith(".dbc") else "default_map.yaml")
    (tmp_path / name).write_bytes(source.read_bytes())
    return os.path.relpath(tmp_path / name, dbc_dir())


@pytest.mark.parametrize("form", ["climbing", "absolute"])
@pytest.mark.parametrize("where", ["dbc", "extends"])
def test_builtin_names_only_what_ships(
    form: str, where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = "outside.dbc" if where == "dbc" else "outside.yaml"
    name = _climbing(tmp_path, target) if form == "climbing" else str(tmp_path / target)
    if form == "absolute":
        _climbing(tmp_path, target)
    assert (tmp_path / target).is_file()  # the file is there: only the name is refused
    if where == "dbc":
        text = _builtin(SIGNAL_MAP).replace("dbc: builtin:vehicle.dbc", f'dbc: "builtin:{name}"', 1)
        entry = "buses.vehicle.dbc: "
    else:
        text = f'extends: "builtin:{name}"\n'
        entry = "extends: "
    err = _refused(tmp_path, capsys, signal_map=text)
    assert err.startswith(f"error: {tmp_path / 'map.yaml'}: {entry}builtin:"), err
    assert "builtin: names a shipped file, not a path" in err


def test_builtin_names_a_shipped_file_in_a_subfolder(tmp_path: Path) -> None:
    from hil.map_files import builtin_path, shipped_files
    from hil.resources import dbc_dir

    assert builtin_path("foreign/mqb_vehicle.dbc") == dbc_dir() / "foreign" / "mqb_vehicle.dbc"
    assert builtin_path("default_tcu_map.yaml").name == "default_tcu_map.yaml"
    assert all(not n.startswith("/") and ".." not in n.split("/") for n in shipped_files())
    with pytest.raises(ValueError, match="no such shipped file"):
        builtin_path("nope.dbc")
    with pytest.raises(ValueError, match="not a path"):
        builtin_path("foreign/../vehicle.dbc")
