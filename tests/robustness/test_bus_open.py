"""A bus that cannot be opened is one error line naming where it was given: the scenario file
and line of its ``buses:`` entry, or the ``--bus`` option; exit 2, no traceback, no run folder."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from hil.can.channels import BusSpec, open_bus, parse_bus_spec, parse_bus_specs
from hil.cli import main
from hil.errors import BusSpecError

from .conftest import scenario_text

# udp_multicast groups of this file: 239.74.163.9x, ports 4319x (nothing else here uses them)


def _with_bus(spec: str) -> str:
    """The tiny scenario with ``buses: {vehicle: SPEC}`` on line 4."""
    head, _, rest = scenario_text().partition("timeline:")
    text = f'{head}buses:\n  vehicle: "{spec}"\ntimeline:{rest}'
    assert text.splitlines()[3] == f'  vehicle: "{spec}"'
    return text


def _run_error(argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    code = main([*argv, "--out", str(out), "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err  # python-can's warnings too
    assert not out.exists()
    return err[0]


@pytest.mark.parametrize(
    ("spec", "reason"),
    [
        pytest.param("socketcan:nosuchcan0", "", id="no-such-device"),
        pytest.param("udp_multicast:1.2.3.4,port=43191", "could not", id="not-a-group"),
        pytest.param(
            "udp_multicast:239.74.163.92,port=43192,receive_own_messages=true",
            "receiving own messages",
            id="refused-option",
        ),
    ],
)
def test_a_scenario_bus_that_does_not_open_names_the_file_and_line(
    spec: str,
    reason: str,
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = write_scenario(_with_bus(spec))
    interface_channel = spec.split(",")[0]
    line = _run_error(["run", str(path)], tmp_path / "out", capsys)
    assert line.startswith(
        f"error: {path}: line 4: buses.vehicle: cannot open {interface_channel}: "
    )
    assert reason in line


def test_an_unknown_interface_in_a_scenario_names_the_file_and_line(
    write_scenario: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_scenario(_with_bus("nosuchcan:0"))
    line = _run_error(["run", str(path)], tmp_path / "out", capsys)
    assert line.startswith(f"error: {path}: line 4: buses.vehicle: ")
    assert "unknown interface 'nosuchcan'" in line


@pytest.mark.parametrize(
    ("bus", "reason"),
    [
        pytest.param("plant=udp_multicast:239.74.163.93,port=99999", "port", id="port"),
        pytest.param("vehicle=udp_multicast:1.2.3.4,port=43194", "could not", id="not-a-group"),
        pytest.param("vehicle=socketcan:nosuchcan0", "", id="no-such-device"),
    ],
)
def test_a_command_line_bus_that_does_not_open_names_the_option(
    bus: str,
    reason: str,
    write_scenario: Callable[..., Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    name, _, spec = bus.partition("=")
    argv = ["run", str(write_scenario()), "--bus", bus]
    line = _run_error(argv, tmp_path / "out", capsys)
    assert line.startswith(f"error: --bus {name}: cannot open {spec.split(',')[0]}: "), line
    assert reason in line


def test_the_origin_is_where_the_spec_was_written_not_what_it_opens() -> None:
    given = parse_bus_specs(["vehicle=socketcan:nosuchcan0"])["vehicle"]
    assert given.origin == "--bus vehicle"
    assert given == parse_bus_spec("vehicle=socketcan:nosuchcan0")  # equal whatever the origin
    with pytest.raises(BusSpecError, match=r"^bus 'x' \(socketcan:nosuchcan0\): \S"):
        open_bus(BusSpec(name="x", interface="socketcan", channel="nosuchcan0"))
