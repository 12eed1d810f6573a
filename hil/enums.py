"""The bench's enumerations by name, so a matrix with other codes maps by value-table name.

The plant, the reference TCU and the scenario library speak these codes (the default DBCs'
value tables).  A foreign DBC's value table names the same states with its own raw values (a
``D`` that is 8, an ``R`` that is 14); :func:`bind_enum` pairs each code with the DBC's raw value
by name (case, ``_`` and ``-`` ignored, a few common spellings accepted), or by the names a map
gives (``values: {D: Fahrstufe_D}``).  Pure data and logic: no DBC, no I/O.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

__all__ = [
    "ENUMS",
    "ENUM_KINDS",
    "REQUIRED_STATES",
    "SENT_STATES",
    "EnumBindingError",
    "bind_enum",
    "enum_kind",
    "label_lookup",
]

#: Kind -> {canonical name: code}.
ENUMS: dict[str, dict[str, int]] = {
    "selector": {"P": 0, "R": 1, "N": 2, "D": 3, "S": 4, "M": 5},
    "gear": {"N": 0, "1": 1, "2": 2, "3": 3, "4": 4, "5": 5, "6": 6, "R": 7},
    "display_gear": {"N": 0, "1": 1, "2": 2, "3": 3, "4": 4, "5": 5, "6": 6, "R": 7, "P": 8},
    "intervention": {"None": 0, "Limit": 1, "Raise": 2},
    "direction": {"Standstill": 0, "Forward": 1, "Reverse": 2, "Unknown": 3},
    "tcu_state": {"Init": 0, "Normal": 1, "Degraded": 2, "LimpHome": 3, "SafeState": 4},
}

#: Other spellings of a canonical name that value tables use (compared normalised).
_ALIASES: dict[str, dict[str, tuple[str, ...]]] = {
    "selector": {
        "P": ("park", "pos p"),
        "R": ("reverse", "pos r"),
        "N": ("neutral", "pos n"),
        "D": ("drive", "pos d"),
        "S": ("sport", "pos s"),
        "M": ("manual", "tip", "pos m"),
    },
    "gear": {
        **{
            str(g): (f"g{g}", f"gear {g}", f"gang {g}", f"{g}st", f"{g}nd", f"{g}rd", f"{g}th")
            for g in range(1, 7)
        },
        "N": ("neutral", "gear n"),
        "R": ("reverse", "gear r", "rueckwaerts"),
    },
    "intervention": {
        "None": ("no request", "no req", "off", "kein", "keine"),
        "Limit": (
            "reduce",
            "reduction",
            "torque reduction",
            "limit request",
            "begrenzung",
            "reduzierung",
        ),
        "Raise": ("increase", "torque increase", "raise request", "anhebung", "erhoehung"),
    },
    "direction": {
        "Standstill": ("stop", "stationary", "stillstand"),
        "Forward": ("fwd", "vorwaerts"),
        "Reverse": ("rev", "backward", "rueckwaerts"),
        "Unknown": ("sna", "undefined", "unbekannt"),
    },
    "tcu_state": {
        "Degraded": ("degradiert", "degradation"),
        "LimpHome": ("limp home", "notlauf"),
        "SafeState": ("safe state", "sicher", "sicherer zustand"),
    },
}
_ALIASES["display_gear"] = {**_ALIASES["gear"], "P": ("park",)}

#: Quantity, TCU field or observed name -> enumeration kind.
ENUM_KINDS: dict[str, str] = {
    "selector_lever": "selector",
    "selector": "selector",
    "selector_actual": "selector",
    "display_mode": "selector",
    "tcu_selector": "selector",
    "gear_actual": "gear",
    "gear_target": "gear",
    "tcu_gear_actual": "gear",
    "tcu_gear_target": "gear",
    "display_gear": "display_gear",
    "tcu_display_gear": "display_gear",
    "engine_intervention": "intervention",
    "driving_direction": "direction",
    "tcu_state": "tcu_state",
}


#: States a value table must name (or the map pair), per kind; the others may be absent.
REQUIRED_STATES: dict[str, tuple[str, ...]] = {
    "selector": ("P", "R", "N", "D"),
    "gear": ("N", "1", "2", "3", "4", "5", "6", "R"),
    "display_gear": (),
    "intervention": ("None", "Limit", "Raise"),
    "direction": ("Standstill", "Forward", "Reverse"),
    "tcu_state": ("Init", "Normal", "Degraded", "LimpHome", "SafeState"),
}


#: States the bench itself sends, per kind (a scenario's ``selector:``): a map must bind each,
#: or the state would go out as the signal's Error value.
SENT_STATES: dict[str, tuple[str, ...]] = {
    "selector": ("P", "R", "N", "D", "S"),
}


class EnumBindingError(ValueError):
    """A value table cannot be bound (the message says which names are missing)."""


def enum_kind(name: str) -> str | None:
    return ENUM_KINDS.get(name)


def _norm(label: object) -> str:
    return " ".join(str(label).replace("_", " ").replace("-", " ").lower().split())


def label_lookup(choices: Mapping[int, object]) -> Callable[[object], int | None]:
    """Name -> raw value of a value table (compared normalised), None for a name it lacks.

    A name the table gives to two raw values cannot be resolved: looking it up raises
    :class:`EnumBindingError` naming both (production tables repeat ``Reserved`` freely, so
    only a name actually looked up is refused)."""
    raws: dict[str, list[int]] = {}
    for raw, label in choices.items():
        raws.setdefault(_norm(label), []).append(int(raw))

    def lookup(name: object) -> int | None:
        found = raws.get(_norm(name))
        if found is None:
            return None
        if len(found) > 1:
            raise EnumBindingError(
                f"the value table names {str(name)!r} more than once (raw "
                f"{', '.join(str(r) for r in found)}): which one is meant cannot be told"
            )
        return found[0]

    return lookup


def bind_enum(
    kind: str, choices: Mapping[int, object], explicit: Mapping[str, str] | None = None
) -> dict[int, int] | None:
    """Code -> DBC raw value for enumeration ``kind`` on a signal with value table ``choices``.

    ``explicit`` (the map's ``values:``) pairs canonical names with the DBC's names and wins.
    None when the signal has no value table (codes are sent as they are).  Raises
    :class:`EnumBindingError` for an explicit name the table lacks, an unknown canonical name,
    or a table that names none of the kind's states.
    """
    table = ENUMS[kind]
    lookup = label_lookup(choices)
    out: dict[int, int] = {}
    for canonical, dbc_name in (explicit or {}).items():
        code = {_norm(k): v for k, v in table.items()}.get(_norm(canonical))
        if code is None:
            raise EnumBindingError(
                f"{canonical!r} is not a {kind} state (states: {', '.join(table)})"
            )
        if not choices:
            raise EnumBindingError(
                f"values: pairs {canonical!r} with {dbc_name!r}, but the signal has no value "
                "table (its codes are sent as they are)"
            )
        raw = lookup(dbc_name)
        if raw is None:
            raise EnumBindingError(
                f"the value table has no name {dbc_name!r} (it has "
                f"{', '.join(str(v) for v in choices.values())})"
            )
        out[code] = raw
    if not choices:
        return out or None
    aliases = _ALIASES.get(kind, {})
    for canonical, code in table.items():
        if code in out:
            continue
        for spelling in (canonical, *aliases.get(canonical, ())):
            raw = lookup(spelling)
            if raw is not None:
                out[code] = raw
                break
    missing = [n for n in REQUIRED_STATES.get(kind, ()) if table[n] not in out]
    if missing or not out:
        raise EnumBindingError(
            f"the value table ({', '.join(str(v) for v in choices.values())}) names no "
            f"{kind} state {', '.join(missing or list(table))}; pair them with values: "
            "{STATE: DBC_NAME} in the map"
        )
    return out
