"""``hil describe FILE``: read a TCU description and say what the library can judge with it.

A firmware engineer writing a description (``docs/tcu-description.md``) wants to know, before
running the library, that the file is right and what it leaves out: every fault class, library
DID, capability and status field it does not declare is a check that will be *not applicable*.
Exit 0 and the summary; a bad description is exit 2 with its one line (as ``hil run`` gives it).
``--json`` prints the same as one JSON object.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

__all__ = ["add_subparser", "describe", "summary"]


def add_subparser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "describe",
        help="check a TCU description and list what it leaves the library unable to judge",
        description=(
            "Read a TCU description (docs/tcu-description.md; a file or builtin:NAME, e.g. "
            "builtin:reference) and print what it declares and what it does not: every fault "
            "class, library DID, capability and status field left out makes the checks that "
            "need it not applicable.  Exit 0, or 2 with one error line for a bad description."
        ),
        epilog="Example: hil describe examples/c_tcu/tcu_description.yaml",
    )
    parser.add_argument("description", metavar="FILE", help="the description (or builtin:NAME)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead")
    parser.set_defaults(func=describe)


def summary(spec: str) -> dict[str, Any]:
    """What the description at ``spec`` declares and leaves out, as plain data."""
    from hil.description import (
        CAPABILITIES,
        DID_NAMES,
        FAULT_CLASSES,
        STATUS_FIELDS,
        load_description,
    )
    from hil.description.model import service_name

    d = load_description(spec)
    diag = d.diagnostics
    out: dict[str, Any] = {
        "name": d.name,
        "source": d.source,
        "capabilities": sorted(d.capabilities),
        "limp_home": d.limp_home,
        "status_fields": sorted(d.status_fields),
        "diagnostics": None,
        "not_declared": {
            "capabilities": [c for c in CAPABILITIES if c not in d.capabilities],
            "status_fields": [f for f in STATUS_FIELDS if f not in d.status_fields],
            "fault_classes": [c for c in FAULT_CLASSES if not d.dtcs_for(c)],
            "dids": [n for n in DID_NAMES if d.did(n) is None],
        },
    }
    calibration = d.did("calibration")
    if diag is not None:
        out["diagnostics"] = {
            "services": {
                service_name(sid): [f"0x{s:02X}" for s in sorted(subs)]
                for sid, subs in sorted(diag.services.items())
            },
            "sessions": [f"0x{s:02X}" for s in sorted(diag.sessions)],
            "timing_ms": {"p2": diag.p2_ms, "p2_star": diag.p2_star_ms, "s3": diag.s3_ms},
            "aging_cycles": diag.aging_cycles,
            "dtcs": [
                {"number": f"0x{e.number:06X}", "class": e.fault_class, "name": e.name}
                for e in diag.dtcs
            ],
            "dids": [
                {
                    "name": e.name,
                    "did": f"0x{e.did:04X}",
                    "bytes": e.size,
                    "role": e.role,
                    "fields": [f.name for f in e.fields],
                }
                for e in diag.dids
            ],
            "snapshots": {
                f"0x{r:02X}": [f"0x{n:04X}" for n in dids] for r, dids in diag.snapshots.items()
            },
            "calibration_did": calibration.name if calibration is not None else None,
        }
        if calibration is None:
            out["not_declared"]["dids"].append("calibration (role)")
    return out


def describe(args: argparse.Namespace) -> int:
    data = summary(args.description)
    if args.json:
        print(json.dumps(data, indent=2))
        return 0
    print(_text(data), end="")
    return 0


def _text(data: dict[str, Any]) -> str:
    lines = [f"TCU description {data['name']!r} ({data['source']})"]
    diag = data["diagnostics"]
    if diag is None:
        lines.append("  diagnostics: none (every UDS check is not applicable)")
    else:
        classes = {e["class"] for e in diag["dtcs"]}
        lines.append(f"  DTCs: {len(diag['dtcs'])} in {len(classes)} fault classes")
        dids = ", ".join(f"{e['name']} {e['did']}" for e in diag["dids"]) or "none"
        lines.append(f"  DIDs: {dids}")
        services = "; ".join(
            f"{name} {' '.join(subs)}".rstrip() for name, subs in diag["services"].items()
        )
        lines.append(f"  services: {services or 'none'}")
        t = diag["timing_ms"]
        s3 = "none" if t["s3"] is None else f"{t['s3']:g} ms"
        lines.append(
            f"  sessions {' '.join(diag['sessions'])}; P2 {t['p2']:g} ms, P2* {t['p2_star']:g} "
            f"ms, S3 {s3}; aging {diag['aging_cycles'] or 'not declared'}"
        )
        snapshots = "; ".join(f"{r}: {' '.join(n)}" for r, n in diag["snapshots"].items())
        lines.append(f"  snapshots: {snapshots or 'none'}")
    lines.append(f"  capabilities: {' '.join(data['capabilities']) or 'none'}")
    lines.append(f"  limp home: {data['limp_home'] or 'not declared'}")
    lines.append(f"  status fields: {' '.join(data['status_fields']) or 'none'}")
    missing = data["not_declared"]
    lines.append("not declared (the checks that need these are not applicable):")
    for key, label in (
        ("fault_classes", "fault classes"),
        ("dids", "DIDs"),
        ("capabilities", "capabilities"),
        ("status_fields", "status fields"),
    ):
        lines.append(f"  {label}: {' '.join(missing[key]) or '-'}")
    return "\n".join(lines) + "\n"
