"""One variant = the base scenario with the parameter values written in, as files.

A variant is materialised as a standalone scenario folder: ``scenario.yaml`` (the base
scenario's data with the values set and its own seed), plus ``vehicle.yaml`` or
``calibration.yaml`` when a parameter addresses those files.  The worker loads it with the
normal scenario loader and runs it with the normal runner, and the same folder kept in the
campaign's output is what ``hil run`` reruns alone.
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .model import Campaign, Scalar
from .paths import PathError, set_value

__all__ = [
    "CALIBRATION_FILE",
    "SCENARIO_FILE",
    "VEHICLE_FILE",
    "VariantTask",
    "build_task",
    "variant_seed",
    "write_documents",
]

SCENARIO_FILE = "scenario.yaml"
VEHICLE_FILE = "vehicle.yaml"
CALIBRATION_FILE = "calibration.yaml"


def variant_seed(campaign_seed: int, index: int) -> int:
    """The seed of variant ``index``: numpy's SeedSequence of (campaign seed, index), 32 bits.

    It depends on nothing else (not the worker, not the order of completion), so a variant run
    alone with this seed gives the campaign's result.
    """
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class VariantTask:
    """Everything a worker needs to run one variant (plain, picklable data)."""

    index: int
    values: tuple[tuple[str, Scalar], ...]
    seed: int
    documents: tuple[tuple[str, str], ...]
    """(file name, YAML text) of the variant's files; scenario.yaml first."""
    keep: bool = False
    """Return the run folder (as zip bytes) even when the variant passes."""
    plots: bool = False

    @property
    def label(self) -> str:
        return f"v{self.index:04d}"

    @property
    def digest(self) -> str:
        """Short hash of the variant's files (a Dask key part; equal files, equal digest)."""
        h = hashlib.sha256()
        for name, text in self.documents:
            h.update(name.encode() + b"\0" + text.encode() + b"\0")
        return h.hexdigest()[:12]


class _Dumper(yaml.SafeDumper):
    """Safe YAML without anchors/aliases (the scenario loader refuses aliases)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _dump(data: Any) -> str:
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)


def build_task(
    campaign: Campaign, index: int, values: Mapping[str, Scalar], *, name_suffix: bool = True
) -> VariantTask:
    """The task of variant ``index`` with ``values`` (name -> value; a parameter left out keeps
    the base's value); PathError if a path does not fit the data."""
    scenario = copy.deepcopy(campaign.base_data)
    vehicle = copy.deepcopy(campaign.vehicle_data)
    calibration = copy.deepcopy(campaign.calibration_data)
    docs = {"scenario": scenario, "vehicle": vehicle, "calibration": calibration}
    for p in campaign.parameters:
        if p.name not in values:  # the loader tries one parameter at a time
            continue
        value = values[p.name]
        for path in p.paths:
            target = docs[path.document]
            if target is None:  # pragma: no cover - the loader reads every addressed file
                raise PathError(f"{path.text}: no {path.document} file")
            set_value(target, path, _plain(value))
    seed = variant_seed(campaign.seed, index)
    scenario["seed"] = seed
    if name_suffix:
        scenario["scenario"] = f"{campaign.name}-v{index:04d}"
    documents: list[tuple[str, str]] = []
    if vehicle is not None:
        scenario["vehicle"] = VEHICLE_FILE
    if calibration is not None:
        tcu = scenario.get("tcu")
        if not isinstance(tcu, dict):
            tcu = {"type": tcu} if isinstance(tcu, str) else {}
        tcu["calibration"] = CALIBRATION_FILE
        scenario["tcu"] = tcu
    header = (
        f"# Variant {index} of campaign {campaign.name} ({campaign.path.name}): "
        + ", ".join(f"{k} = {_text(v)}" for k, v in values.items())
        + "\n"
    )
    documents.append((SCENARIO_FILE, header + _dump(scenario)))
    if vehicle is not None:
        documents.append((VEHICLE_FILE, _dump(vehicle)))
    if calibration is not None:
        documents.append((CALIBRATION_FILE, _dump(calibration)))
    ordered = tuple((p.name, values[p.name]) for p in campaign.parameters if p.name in values)
    return VariantTask(index, ordered, seed, tuple(documents))


def write_documents(task: VariantTask, folder: Path) -> Path:
    """Write the variant's files into ``folder``; the scenario file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in task.documents:
        (folder / name).write_text(text, encoding="utf-8")
    return folder / SCENARIO_FILE


def _plain(value: Scalar) -> Scalar:
    """numpy scalars to Python ones (YAML's safe dumper knows only those)."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def _text(value: Scalar) -> str:
    return json.dumps(_plain(value)) if isinstance(value, str) else repr(_plain(value))
