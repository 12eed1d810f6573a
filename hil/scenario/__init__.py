"""Scenarios: a YAML format for driver inputs, road, faults and checks; a runner; reports.

>>> from hil.scenario import load_scenario, run_scenario
>>> result = run_scenario(load_scenario("scenarios/launch_and_shift.yaml"), Path("out"))

The format is documented in ``scenarios/README.md``; metric definitions in
:mod:`hil.scenario.metrics`.
"""

from hil.scenario.loader import is_scenario_file, load_scenario, load_scenario_text
from hil.scenario.measurements import Measurement
from hil.scenario.model import Scenario
from hil.scenario.reports import format_result, summary_text
from hil.scenario.runner import RunOptions, RunResult, default_out_dir, run_scenario

__all__ = [
    "Measurement",
    "RunOptions",
    "RunResult",
    "Scenario",
    "default_out_dir",
    "format_result",
    "is_scenario_file",
    "load_scenario",
    "load_scenario_text",
    "run_scenario",
    "summary_text",
]
