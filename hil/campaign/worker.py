"""What a Dask worker does with one variant: write its files, load, run, measure, tidy up.

:func:`run_variant` is the only function the cluster executes.  It uses the normal scenario
loader and runner in virtual time, in a private temporary folder, so the result depends on the
variant's files and seed only (never on the worker, its other tasks or their order).  Any error
of the variant (bad input, a TCU that never starts, a bug) is returned as an ``error`` outcome
rather than raised, so one bad variant never stops a campaign; only a dying worker process is
left to Dask (which reschedules the task, see :mod:`hil.campaign.executor`).
"""

from __future__ import annotations

import io
import math
import tempfile
import traceback
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .margins import check_margin
from .variants import VariantTask, write_documents

__all__ = ["CheckOutcome", "VariantOutcome", "run_variant", "unzip_folder"]

RUN_FOLDER = "run"
INPUT_FOLDER = "input"


@dataclass(frozen=True)
class CheckOutcome:
    name: str
    passed: bool | None
    """None: the check did not apply to the TCU (results.csv writes ``n/a``)."""
    value: float | None
    margin: float | None
    limit: str


@dataclass(frozen=True)
class VariantOutcome:
    """One variant's result as plain data (what results.csv and the report are made of)."""

    index: int
    seed: int
    status: str
    """``passed``, ``failed`` (a check failed) or ``error`` (the variant could not run)."""
    metrics: tuple[tuple[str, float | int | None], ...] = ()
    checks: tuple[CheckOutcome, ...] = ()
    error: str = ""
    folder_zip: bytes | None = None
    """The run folder (and the variant's input files under ``input/``), zipped: for failed
    variants and for those asked to be kept."""

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def metric(self, name: str) -> float | None:
        value = dict(self.metrics).get(name)
        return None if value is None else float(value)

    def check(self, name: str) -> CheckOutcome | None:
        return next((c for c in self.checks if c.name == name), None)


def run_variant(task: VariantTask) -> VariantOutcome:
    """Run ``task`` to an outcome (never raises for a problem of the variant)."""
    from hil.errors import HilError
    from hil.scenario import RunOptions, load_scenario, run_scenario
    from plant import PlantConfigError

    with tempfile.TemporaryDirectory(prefix=f"hil-{task.label}-") as tmp:
        folder = Path(tmp)
        try:
            scenario_file = write_documents(task, folder / INPUT_FOLDER)
            scenario = load_scenario(scenario_file)
            result = run_scenario(scenario, folder / RUN_FOLDER, RunOptions(plots=task.plots))
        except (HilError, PlantConfigError) as exc:
            problem = " ".join(str(exc).replace(str(folder) + "/", "").split())
            return VariantOutcome(task.index, task.seed, "error", error=problem)
        except Exception as exc:  # a bug: keep the campaign going, say what happened
            last = traceback.format_exception_only(type(exc), exc)[-1].strip()
            return VariantOutcome(task.index, task.seed, "error", error=f"internal error: {last}")
        checks = tuple(
            CheckOutcome(m.name, m.passed, _finite(m.value), check_margin(c, m), m.limit)
            for c, m in zip(scenario.checks, result.checks, strict=True)
        )
        metrics = tuple(
            (k, v) for k, v in sorted(result.metrics.items()) if isinstance(v, (int, float))
        )
        status = "passed" if result.passed else "failed"
        keep = task.keep or not result.passed
        return VariantOutcome(
            task.index,
            task.seed,
            status,
            metrics=metrics,
            checks=checks,
            folder_zip=_zip_folder(folder) if keep else None,
        )


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else value


def _zip_folder(folder: Path) -> bytes:
    """``folder`` (run/ and input/) as deflated zip bytes, files in sorted order."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            z.write(path, path.relative_to(folder).as_posix())
    return buffer.getvalue()


def unzip_folder(data: bytes, target: Path) -> list[str]:
    """Unpack a variant's zip into ``target`` (run files at the top, inputs in ``input/``)."""
    names: list[str] = []
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        for info in z.infolist():
            name = info.filename
            rel = name.removeprefix(RUN_FOLDER + "/")
            if ".." in Path(rel).parts or Path(rel).is_absolute():
                continue
            out = target / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(z.read(info))
            names.append(rel)
    return names
