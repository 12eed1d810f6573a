"""Two buses on one channel are an error (issue 13, Why bullet 6).

Both buses on one udp_multicast group and port were accepted: every frame appeared on both
channels, thousands were rejected, and the run PASSED.  The same goes for one vcan device or one
virtual channel named twice, and for two udp groups on one port (python-can binds the port on
every address, so they hear each other).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.channels import check_distinct_channels, parse_bus_spec
from hil.cli import main
from hil.errors import BusSpecError
from hil.resources import scenarios_dir

CLASHES = [
    ("udp_multicast:239.74.163.2,port=43114", "udp_multicast:239.74.163.2,port=43114"),
    ("udp_multicast:239.74.163.2,port=43114", "udp_multicast:239.74.163.9,port=43114"),
    ("udp_multicast:239.74.163.2", "udp_multicast:239.74.163.3"),
    ("socketcan:vcan0", "socketcan:vcan0"),
    ("virtual:same", "virtual:same"),
]


@pytest.mark.parametrize(("vehicle", "plant"), CLASHES)
def test_hil_run_refuses_two_buses_on_one_channel(
    vehicle: str, plant: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    scenario = scenarios_dir() / "launch_and_shift.yaml"
    rc = main(
        ["run", str(scenario), "--out", str(out), "--bus", f"vehicle={vehicle}",
         "--bus", f"plant={plant}", "--no-plots"]
    )  # fmt: skip
    err = capsys.readouterr().err.splitlines()
    assert rc == 2, err
    assert len(err) == 1 and "'vehicle' and 'plant' are on the same channel" in err[0]
    assert not out.exists()


@pytest.mark.parametrize(("vehicle", "plant"), CLASHES)
def test_hil_tcu_refuses_two_buses_on_one_channel(
    vehicle: str, plant: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["tcu", "--bus", f"vehicle={vehicle}", "--bus", f"plant={plant}"])
    err = capsys.readouterr().err.splitlines()
    assert rc == 2 and len(err) == 1 and "same channel" in err[0]


@pytest.mark.parametrize(
    ("vehicle", "plant"),
    [
        ("udp_multicast:239.74.163.2,port=43114", "udp_multicast:239.74.163.2,port=43115"),
        ("udp_multicast:239.74.163.2", "udp_multicast:ff15:7079:7468:6f6e:6465:6d6f:6d63:6173"),
        ("socketcan:vcan0", "socketcan:vcan1"),
        ("virtual:a", "virtual:b"),
        ("virtual:vcan0", "socketcan:vcan0"),
    ],
)
def test_distinct_channels_are_accepted(vehicle: str, plant: str) -> None:
    check_distinct_channels(
        [parse_bus_spec(f"vehicle={vehicle}"), parse_bus_spec(f"plant={plant}")]
    )


def test_the_error_says_why_for_udp() -> None:
    specs = [
        parse_bus_spec("a=udp_multicast:239.1.1.1"),
        parse_bus_spec("b=udp_multicast:239.1.1.2"),
    ]
    with pytest.raises(BusSpecError, match=r"port 43113.*own port"):
        check_distinct_channels(specs)
