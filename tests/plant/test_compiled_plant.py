"""The optional compiled plant (``tools/compile_plant.py``) against the pure-Python reference.

The compiled plant is built once into a temporary folder and run in subprocesses with that
folder first on ``PYTHONPATH``; the pure plant runs the same way without it.  Bit for bit means:
the same digest of every truth field and sensor reading over every step of ``bench_plant``'s
three cases (idle, cruise, and the launch with its six clutch-to-clutch upshifts), and the same
bytes in the run folder of whole scenarios (CAN log, trace, events and summary, less the
summary's wall-clock ``timing`` and its pid-tagged bus names), with actuator faults the bench
writes into the plant among them.  Skipped, saying why, where mypyc, a C compiler or the Python
headers are missing (CI has all three: mypy is in the ``dev`` extra).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hil.compiled_plant import toolchain_problem

ROOT = Path(__file__).resolve().parents[2]
BENCH_PLANT = ROOT / "benchmarks" / "bench_plant.py"
#: Whole scenarios: shifts and launch, a weak clutch, a synchroniser that never completes, a
#: line-pressure loss (faults the bench writes into the plant), and the 60 s paper run.
SCENARIOS = (
    "launch_and_shift.yaml",
    "faults/clutch2_weak.yaml",
    "faults/sync_fail_gear2.yaml",
    "faults/line_pressure_loss.yaml",
    "paper_table3.yaml",
)


@pytest.fixture(scope="module")
def compiled(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder holding the compiled plant (built once for this module)."""
    why = toolchain_problem()
    if why is not None:
        pytest.skip(why)
    out = tmp_path_factory.mktemp("compiled") / "build"
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "compile_plant.py"), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return out


def _env(plant_path: Path | None) -> dict[str, str]:
    """The environment of a subprocess: this checkout, behind the compiled plant if given."""
    paths = [str(ROOT)] if plant_path is None else [str(plant_path), str(ROOT)]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


def _python(args: list[str], plant_path: Path | None, cwd: Path) -> str:
    """Run Python; ``cwd`` is a folder with no ``plant/`` (``-c`` and ``-m`` put it first on
    ``sys.path``, before ``PYTHONPATH``)."""
    done = subprocess.run(
        [sys.executable, *args],
        env=_env(plant_path),
        cwd=cwd,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_compiled_plant_is_what_runs_from_its_folder(compiled: Path, tmp_path: Path) -> None:
    probe = "import plant, plant.model; print(plant.compiled(), plant.model.__file__)"
    flag, where = _python(["-c", probe], compiled, tmp_path).split()
    assert flag == "True" and where.startswith(str(compiled)) and not where.endswith(".py")
    flag, where = _python(["-c", probe], None, tmp_path).split()
    assert flag == "False" and where.endswith(".py")


def test_every_truth_and_sensor_field_is_bit_identical_on_every_step(
    compiled: Path, tmp_path: Path
) -> None:
    worker = [str(BENCH_PLANT), "--worker", "--digest"]
    fields = _python([*worker, "?"], None, tmp_path).splitlines()[-1]
    assert len(json.loads(fields)[0]) > 20  # the truth fields are there to compare

    def digests(plant_path: Path | None) -> dict[str, dict[str, str]]:
        args = [str(BENCH_PLANT), "--worker", "--seconds", "8", "--digest", fields]
        out = _python(args, plant_path, tmp_path).splitlines()[-1]
        result: dict[str, dict[str, str]] = json.loads(out)
        return result

    pure, fast = digests(None), digests(compiled)
    assert set(pure) == {"idle", "cruise", "launch"}
    for case, expected in pure.items():
        differ = [name for name, digest in expected.items() if fast[case][name] != digest]
        assert not differ, f"{case}: the compiled plant differs in {differ}"


def _run_folder(scenario: str | Path, out: Path, plant_path: Path | None) -> dict[str, str]:
    """Digest of each file of a ``hil run`` folder (the summary without its timing and bus
    names) and which plant ran (``scenario``: a library name, or a file's path)."""
    path = scenario if isinstance(scenario, Path) else ROOT / "scenarios" / scenario
    out.mkdir()
    args = ["-m", "hil", "run", str(path), "--out", "run", "--no-plots"]
    # the pure side asks for it: hil run would step a compiled plant found in the cache
    _python(args if plant_path is not None else [*args, "--pure-plant"], plant_path, out)
    out = out / "run"
    digests: dict[str, str] = {}
    summary = json.loads((out / "summary.json").read_text())
    digests["plant"] = summary["timing"].pop("plant")
    del summary["timing"], summary["buses"]  # wall-clock figures; channel names with the pid
    for f in sorted(out.iterdir()):
        data = f.read_bytes()
        if f.name == "summary.json":
            data = json.dumps(summary, sort_keys=True).encode()
        elif f.name == "junit.xml":  # wall-clock times and the host name
            continue
        digests[f.name] = hashlib.sha256(data).hexdigest()
    return digests


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_a_scenario_run_folder_is_byte_identical(
    compiled: Path, scenario: str, tmp_path: Path
) -> None:
    pure = _run_folder(scenario, tmp_path / "pure", None)
    fast = _run_folder(scenario, tmp_path / "compiled", compiled)
    assert (pure.pop("plant"), fast.pop("plant")) == ("python", "compiled")
    assert {"can.blf", "trace.csv", "events.csv", "summary.json"} <= set(pure)
    assert fast == pure


def test_the_options_run_byte_identical_too(compiled: Path, tmp_path: Path) -> None:
    """launch_and_shift on the paper's car with every plant option on (a compliant driveline,
    ISO 28580 rolling resistance, an ambient temperature, load transfer; the cone force
    profile is on in the shipped car): the code paths the shipped car does not take."""
    car = (ROOT / "plant" / "vehicles" / "paper_dsg.yaml").read_text(encoding="utf-8")
    for key, value in (
        ("halfshaft_stiffness_nm_per_rad", "15000"),
        ("halfshaft_damping_nm_s_per_rad", "150"),
        ("rolling_iso_cr_n_per_kn", "10.0"),
        ("rolling_iso_drum_radius_m", "1.0"),
        ("ambient_temp_c", "5.0"),
        ("cog_height_m", "0.55"),
        ("wheelbase_m", "2.578"),
    ):
        off = f"  {key}: null "
        assert off in car, key
        car = car.replace(off, f"  {key}: {value} ")
    car = car.replace("  rolling_model: paper ", "  rolling_model: iso28580 ")
    (tmp_path / "car.yaml").write_text(car, encoding="utf-8")
    text = (ROOT / "scenarios" / "launch_and_shift.yaml").read_text(encoding="utf-8")
    scenario = tmp_path / "options.yaml"
    # its checks are tuned for the shipped car: one that holds whatever the options do
    text = text.split("\nchecks:\n")[0] + "\nchecks:\n  - metric: shift_count\n    at_most: 10\n"
    scenario.write_text(text.replace("seed: 0\n", "seed: 0\nvehicle: car.yaml\n"), "utf-8")
    pure = _run_folder(scenario, tmp_path / "pure", None)
    fast = _run_folder(scenario, tmp_path / "compiled", compiled)
    assert (pure.pop("plant"), fast.pop("plant")) == ("python", "compiled")
    assert fast == pure


def test_a_failed_build_says_so_in_one_line_and_leaves_nothing(tmp_path: Path) -> None:
    """A build that cannot work (here: no mypyc on the interpreter's path) exits 2, one line."""
    out = tmp_path / "never"
    done = subprocess.run(
        [sys.executable, "-S", str(ROOT / "tools" / "compile_plant.py"), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "mypyc" in done.stderr
    assert not out.exists()
