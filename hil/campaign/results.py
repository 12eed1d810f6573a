"""results.csv: one row per variant, appended as variants finish, sorted at the end.

Columns (specified in docs/campaign-format.md): ``variant``, ``status``, ``passed``, ``seed``,
one column per parameter, one per scalar metric (the catalog of
:mod:`hil.scenario.metrics`), then per check ``value: NAME``, ``margin: NAME`` and
``passed: NAME`` (``true``, ``false``, or ``n/a`` for a check that did not apply to the TCU
under test), and ``error``.  Floats are written with ``repr`` (shortest text that reads
back to the same float), so a resumed campaign rewrites exactly the bytes an uninterrupted one
writes, and the file does not depend on the number of workers.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any

from hil.input_files import excerpt

from .model import Campaign, Scalar
from .worker import CheckOutcome, VariantOutcome

__all__ = ["ResultsFile", "columns", "format_value", "read_results"]

RESULTS_CSV = "results.csv"
_FIXED = ("variant", "status", "passed", "seed")
NOT_APPLICABLE = "n/a"
"""A check's ``passed: NAME`` cell when the check did not apply to the TCU under test."""
MAX_ERROR_CHARS = 2_000
"""The longest error text a row holds (a field the csv module reads back by default)."""


def columns(campaign: Campaign) -> list[str]:
    cols = [*_FIXED, *campaign.parameter_names, *campaign.metric_names]
    for name in campaign.check_names:
        cols += [f"value: {name}", f"margin: {name}", f"passed: {name}"]
    cols.append("error")
    return cols


def format_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse_number(text: str) -> float | int | None:
    if text == "":
        return None
    if text.lstrip("-").isdigit():
        return int(text)
    return float(text)


def row_of(campaign: Campaign, outcome: VariantOutcome, values: Mapping[str, Scalar]) -> list[str]:
    metrics = dict(outcome.metrics)
    row: dict[str, Any] = {
        "variant": outcome.index,
        "status": outcome.status,
        "passed": outcome.passed,
        "seed": outcome.seed,
        "error": excerpt(outcome.error, MAX_ERROR_CHARS),
    }
    row.update(values)
    for name in campaign.metric_names:
        row[name] = metrics.get(name)
    for c in outcome.checks:
        row[f"value: {c.name}"] = c.value
        row[f"margin: {c.name}"] = c.margin
        row[f"passed: {c.name}"] = NOT_APPLICABLE if c.passed is None else c.passed
    return [format_value(row.get(col)) for col in columns(campaign)]


class ResultsFile:
    """Appends rows as variants finish (flushed each time, so an interrupted campaign keeps
    every finished variant); :meth:`rewrite_sorted` leaves it in variant order."""

    def __init__(self, path: Path, campaign: Campaign) -> None:
        self.path = path
        self.campaign = campaign
        fresh = not path.exists() or path.stat().st_size == 0
        if not fresh and _last_line_cut(path):
            _drop_cut_line(path)  # a row cut by an interruption: appending would glue onto it
        self._file: IO[str] = path.open("a", encoding="utf-8", newline="")
        self._writer = csv.writer(self._file, lineterminator="\n")
        if fresh:
            self._writer.writerow(columns(campaign))
            self._file.flush()

    def append(self, outcome: VariantOutcome, values: Mapping[str, Scalar]) -> None:
        self._writer.writerow(row_of(self.campaign, outcome, values))
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def rewrite_sorted(
        self, outcomes: Iterable[tuple[VariantOutcome, Mapping[str, Scalar]]]
    ) -> None:
        """Replace the file by these rows in variant order (atomically)."""
        self.close()
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        with tmp.open("w", encoding="utf-8", newline="") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(columns(self.campaign))
            for outcome, values in sorted(outcomes, key=lambda ov: ov[0].index):
                writer.writerow(row_of(self.campaign, outcome, values))
        os.replace(tmp, self.path)


def read_results(
    path: Path, campaign: Campaign
) -> dict[int, tuple[VariantOutcome, dict[str, str]]]:
    """The finished variants (passed or failed) of an earlier run of the same campaign, by
    index, with their parameter values as written.  Error rows are not finished: they run
    again, and so does a row cut short by an interruption (a last line without its newline,
    or a row with fewer or more fields than the columns).  A file with other columns, or one
    the csv module cannot read (a field longer than any this writer writes, a NUL), is not
    this campaign's: ValueError, one line naming the file and line."""
    if not path.exists():
        return {}
    cut = _last_line_cut(path)
    out: dict[int, tuple[VariantOutcome, dict[str, str]]] = {}
    with path.open(encoding="utf-8", newline="", errors="replace") as f:
        reader = csv.DictReader(f)
        try:
            if reader.fieldnames is not None and list(reader.fieldnames) != columns(campaign):
                raise ValueError(f"{path}: its columns are not this campaign's")
            pending: dict[str, Any] | None = None
            for row in reader:
                if pending is not None:
                    _take(pending, campaign, out)
                pending = row
            if pending is not None and not cut:
                _take(pending, campaign, out)
        except csv.Error as exc:
            raise ValueError(
                f"{path}: line {reader.line_num + 1}: not a results file this campaign wrote "
                f"({exc})"
            ) from None
    return out


def _drop_cut_line(path: Path) -> None:
    """Truncate the file after its last newline."""
    with path.open("r+b") as f:
        end = f.seek(0, os.SEEK_END)
        pos = end
        while pos > 0:
            step = min(4096, pos)
            f.seek(pos - step)
            chunk = f.read(step)
            nl = chunk.rfind(b"\n")
            if nl >= 0:
                f.truncate(pos - step + nl + 1)
                return
            pos -= step
        f.truncate(0)


def _last_line_cut(path: Path) -> bool:
    """Whether the file's last line lacks its newline (the write was cut)."""
    with path.open("rb") as f:
        f.seek(0, os.SEEK_END)
        if f.tell() == 0:
            return False
        f.seek(-1, os.SEEK_END)
        return f.read(1) != b"\n"


def _take(
    row: dict[str, Any], campaign: Campaign, out: dict[int, tuple[VariantOutcome, dict[str, str]]]
) -> None:
    if None in row or None in row.values():  # more fields than columns, or fewer
        return
    if row.get("status") not in ("passed", "failed"):
        return
    try:
        index = int(row["variant"])
        outcome = _outcome(row, campaign, index)
    except (KeyError, ValueError, TypeError):
        return  # a row that does not read back: run the variant again
    out[index] = (outcome, {p: row[p] for p in campaign.parameter_names})


def _outcome(row: dict[str, str], campaign: Campaign, index: int) -> VariantOutcome:
    metrics = tuple((name, _parse_number(row[name])) for name in campaign.metric_names)
    checks = tuple(
        CheckOutcome(
            name,
            _passed(row[f"passed: {name}"]),
            _float(row[f"value: {name}"]),
            _float(row[f"margin: {name}"]),
            "",
        )
        for name in campaign.check_names
    )
    return VariantOutcome(
        index,
        int(row["seed"]),
        row["status"],
        metrics=tuple((k, v) for k, v in metrics if v is not None),
        checks=checks,
        error=row.get("error", ""),
    )


def _passed(text: str) -> bool | None:
    return None if text == NOT_APPLICABLE else text == "true"


def _float(text: str) -> float | None:
    return None if text == "" else float(text)
