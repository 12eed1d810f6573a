"""pytest plugin ``dct_hil``: scenario files are test items, verdicts are pass/fail.

Collection rule: a ``.yaml``/``.yml`` file with a top-level ``scenario:`` line (see
:func:`hil.scenario.is_scenario_file`) is one test item named after the file, so
``pytest scenarios/`` runs the library and ``pytest scenarios/ -n 2`` (pytest-xdist) runs it in
parallel.  A scenario's ``tags`` become markers (``tags: [slow]`` -> ``-m "not slow"``); its
``xfail: REASON`` (a known failure, e.g. a TCU bug) makes the item a strict xfail.  To keep
YAML fixtures out of a test tree, list their folders in a conftest's ``collect_ignore``; run
folders (directories holding a ``summary.json``) are never collected.

Each item runs the scenario into a run folder under pytest's temporary directory, or under
``--hil-out DIR`` (``DIR/<scenario>``, replacing a previous run folder there); the folder is
recorded as the item's ``run_folder`` user property (JUnit XML).  A failed item names each
failed check with its value and limit; a bad scenario fails with its one-line error.  A check
that does not apply to the TCU under test (its description lacks what the check needs) is not
counted: it is listed in a "not applicable" report section and as a user property; an item none
of whose checks applies is skipped with the reasons; ``--hil-require-all-checks`` fails them.
``--hil-tcu`` and ``--hil-bus NAME=SPEC`` select the TCU and buses, so the same library runs
against external firmware; ``--hil-signal-map MAP --hil-tcu-map MAP`` run it on another
matrix; ``--hil-tcu-description FILE`` says what that TCU declares (docs/tcu-description.md;
without one an external TCU is judged only on what the bench observes); ``--hil-sil ADDR`` runs
it against external firmware in lock-step (one TCU connection per scenario: the firmware
reconnects for each).  Nothing heavy is imported until a scenario is
collected.

With pytest-html, ``pytest scenarios/ --html FILE`` writes one self-contained report (the
images inline, no assets folder): each scenario's verdict, its checks with value and limit,
the supervision's invalid periods, and its plots (drawn for the report even without
``--hil-plots``).
"""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import pytest

from hil.commands.run import tcu_choice  # the one --tcu/--hil-tcu parser (stdlib only)

__all__ = ["ScenarioFailed", "ScenarioFile", "ScenarioItem"]

_TAG = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("dct-hil", "dct-hil scenario runs")
    group.addoption(
        "--hil-tcu",
        type=tcu_choice,
        default=None,
        metavar="{reference,external,fmu:PATH}",
        help="run scenarios against the reference TCU, external firmware (real time) or a TCU "
        "FMU (fmu:PATH.fmu, virtual time)",
    )
    group.addoption(
        "--hil-bus",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="bus for scenario runs, NAME=INTERFACE:CHANNEL[,key=value] (repeatable)",
    )
    group.addoption(
        "--hil-sil",
        default=None,
        metavar="ADDR",
        help="run scenarios against an external TCU in lock-step (virtual time), listening on "
        "ADDR (unix:PATH or tcp:HOST:PORT); implies --hil-tcu external",
    )
    group.addoption(
        "--hil-out",
        default=None,
        metavar="DIR",
        help="keep scenario run folders in DIR/<scenario> (default: pytest's tmp path)",
    )
    group.addoption(
        "--hil-realtime", action="store_true", help="run scenarios paced to the wall clock"
    )
    group.addoption(
        "--hil-signal-map",
        default=None,
        metavar="MAP",
        help="run every scenario on another matrix: the bench's signal map",
    )
    group.addoption(
        "--hil-tcu-map",
        default=None,
        metavar="MAP",
        help="the reference TCU's map for that matrix",
    )
    group.addoption(
        "--hil-tcu-description",
        default=None,
        metavar="FILE",
        help="what the TCU under test declares (docs/tcu-description.md), a file or "
        "builtin:NAME; overrides each scenario's tcu.description",
    )
    group.addoption("--hil-plots", action="store_true", help="draw the PNG plots of each run")
    group.addoption(
        "--hil-log-format",
        choices=("blf", "mf4"),
        default="blf",
        help="each run folder's CAN log: can.blf (default) or can.mf4 (ASAM MDF 4)",
    )
    group.addoption(
        "--hil-trace-format",
        choices=("csv", "mf4"),
        default="csv",
        help="mf4: each run folder also holds trace.mf4 (ASAM MDF 4) beside trace.csv",
    )
    group.addoption(
        "--hil-require-all-checks",
        action="store_true",
        help="fail a check that does not apply to the TCU under test (default: reported as not "
        "applicable and not counted; a scenario none of whose checks applies is skipped)",
    )


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """``--html FILE`` means one file: pytest-html's self-contained mode (set before its
    ``pytest_configure`` picks the report kind)."""
    if getattr(config.option, "htmlpath", None):
        config.option.self_contained_html = True


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Attach a scenario's verdict, checks and plots to its report for pytest-html."""
    outcome = yield
    report = outcome.get_result()
    result = getattr(item, "hil_result", None)
    if report.when != "call" or result is None or not _html_wanted(item.config):
        return
    from hil.scenario.reports import html_extras

    report.extras = [*getattr(report, "extras", []), *html_extras(result)]


def _html_wanted(config: pytest.Config) -> bool:
    return bool(getattr(config.option, "htmlpath", None))


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Run folders (a directory holding summary.json) keep a copy of their scenario: skip them."""
    if collection_path.is_dir() and (collection_path / "summary.json").is_file():
        return True
    return None


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    if file_path.suffix not in (".yaml", ".yml"):
        return None
    from hil.scenario.loader import is_scenario_file

    if not is_scenario_file(file_path):
        return None
    return ScenarioFile.from_parent(parent, path=file_path)


class ScenarioFile(pytest.File):
    """A scenario file: one item."""

    def collect(self) -> list[pytest.Item]:
        item = ScenarioItem.from_parent(self, name=self.path.stem)
        tags, xfail = _read_markers(self.path)
        for tag in tags:
            item.add_marker(tag)
        if xfail:
            # strict: once the cause is fixed the XPASS fails, so the note gets removed
            item.add_marker(pytest.mark.xfail(reason=xfail, strict=True, raises=ScenarioFailed))
        return [item]


def _read_markers(path: Path) -> tuple[list[str], str]:
    """The scenario's ``tags`` and ``xfail`` reason (best effort: a broken file fails when it
    runs, not here)."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return [], ""
    if not isinstance(data, dict):
        return [], ""
    tags = data.get("tags")
    xfail = data.get("xfail")
    marks = (
        [t for t in tags if isinstance(t, str) and _TAG.match(t)] if isinstance(tags, list) else []
    )
    return marks, xfail if isinstance(xfail, str) else ""


class ScenarioFailed(Exception):
    """A scenario ran and at least one check failed."""

    def __init__(self, result: Any) -> None:
        unexpected = result.unexpected_count
        super().__init__(
            f"{len(result.failed_checks)} check(s) failed"
            + (f", {unexpected} undeclared invalid TCU message period(s)" if unexpected else "")
        )
        self.result = result


class ScenarioItem(pytest.Item):
    """Runs one scenario; passes when every check passes."""

    def runtest(self) -> None:
        from hil.can.channels import parse_bus_spec
        from hil.scenario import RunOptions, load_scenario, run_scenario

        config = self.config
        buses = [parse_bus_spec(text) for text in config.getoption("hil_bus")]
        sil = config.getoption("hil_sil")
        tcu = config.getoption("hil_tcu")
        if sil is not None and tcu is None:
            tcu = "external"
        scenario = load_scenario(
            self.path,
            tcu=tcu,
            buses=buses,
            signal_map=config.getoption("hil_signal_map"),
            tcu_map=config.getoption("hil_tcu_map"),
            tcu_description=config.getoption("hil_tcu_description"),
        )
        if scenario.tcu.kind != "reference" and scenario.tcu.description is None:
            from hil.commands.run import NO_DESCRIPTION

            self.add_report_section("setup", "tcu description", NO_DESCRIPTION)
        out = self._out_dir()
        options = RunOptions(
            realtime=bool(config.getoption("hil_realtime")),
            plots=bool(config.getoption("hil_plots")) or _html_wanted(config),
            sil=sil,
            require_all_checks=bool(config.getoption("hil_require_all_checks")),
            log_format=str(config.getoption("hil_log_format") or "blf"),
            trace_format=str(config.getoption("hil_trace_format") or "csv"),
        )
        result = run_scenario(scenario, out, options)
        self.hil_result = result
        self.user_properties.append(("run_folder", str(out)))
        if result.aborted is not None:
            from hil.errors import TcuError

            raise TcuError(f"{result.aborted}; run folder kept: {out}")
        if not result.passed:
            raise ScenarioFailed(result)
        self._not_applicable(result)

    def _not_applicable(self, result: Any) -> None:
        """A passed scenario's not-applicable checks: listed in the report (a section and a
        user property per check); when no check applied, the item is skipped with the reasons
        (nothing was judged, so it did not pass)."""
        skipped = result.not_applicable_checks
        if not skipped:
            return
        lines = [f"{m.name}: {m.detail}" for m in skipped]
        for m in skipped:
            self.user_properties.append((f"not_applicable: {m.name}", m.detail))
        self.add_report_section("call", "not applicable", "\n".join(lines))
        if result.status == "not_applicable":
            reasons = sorted({m.detail for m in skipped})
            pytest.skip(f"not applicable: {'; '.join(reasons)}")

    def _out_dir(self) -> Path:
        root = self.config.getoption("hil_out")
        if root is not None:
            out = Path(root) / self.path.stem
            if out.exists():
                if not (out / "summary.json").is_file():
                    from hil.errors import ConfigError

                    raise ConfigError(f"{out}: exists and is not a run folder; not replacing it")
                shutil.rmtree(out)
            return out
        factory = getattr(self.config, "_tmp_path_factory", None)
        base = (
            factory.mktemp(self.path.stem)
            if factory is not None
            else Path(tempfile.mkdtemp(prefix=f"hil-{self.path.stem}-"))
        )
        return base / "run"

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> Any:
        from hil.errors import HilError

        exc = excinfo.value
        if isinstance(exc, ScenarioFailed):
            from hil.scenario.reports import format_result, value_text

            failed = "\n".join(
                f"  check {m.name!r} failed: value {value_text(m)}, limit {m.limit}"
                + (f" ({m.detail})" if m.detail else "")
                for m in exc.result.failed_checks
            )
            failed += "".join(
                f"\n  supervision: {p.text()} not declared (a fault or allow: would)"
                for p in exc.result.unexpected_periods
            )
            return f"{failed}\n\n{format_result(exc.result)}"
        if isinstance(exc, HilError):
            return f"error: {' '.join(str(exc).split())}"
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, None, f"scenario {self.path.stem}"
