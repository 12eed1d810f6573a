"""The configuration layer's one schema mechanism (hil.config.schema): declared keys, one error
style ``FILE: line N: path.to.key: problem``, and the reference generated from the same tables.

Small tables built here, read from YAML text, each error compared whole: the file, the line, the
dotted path, the value as written and the hint are all part of the promise."""

from __future__ import annotations

import pytest

from hil.config.schema import (
    Choice,
    Either,
    Flag,
    Integer,
    Key,
    ListOf,
    MapOf,
    Null,
    Number,
    Off,
    Raw,
    Rule,
    Scalar,
    Section,
    Table,
    Text,
    Where,
    errors_as,
    markdown,
    names,
    walk,
)
from hil.errors import MapError, ScenarioError
from hil.yaml_source import load_yaml_text


def _exactly_one(s: Section) -> tuple[str | None, str] | None:
    if (s["input"] is None) == (s["observe"] is None):
        return None, "needs exactly one of 'input' or 'observe'"
    return None


SIGNAL = Table(
    "signal",
    (
        Key("input", Text("a quantity"), "what it drives"),
        Key("observe", Text("a name", identifier=True), "what it is recorded as"),
        Key("safe", Either((Null(), Number(minimum=0, maximum=10))), "its safe value"),
    ),
    rules=(Rule("Exactly one of `input` and `observe`.", _exactly_one),),
)
MESSAGE = Table(
    "message",
    (
        Key("cycle_ms", Number(positive=True, maximum=60000), "its cycle", default=10.0),
        Key("mode", Choice(("safe", "hold")), "what happens when invalid", default="hold"),
        Key("signals", MapOf(SIGNAL, name="SIGNAL", min_items=1), "its signals", required=True),
        Key("extra", MapOf(Raw()), "anything", nullable=True),
    ),
)
TOP = Table(
    "top",
    (
        Key("version", Choice((1,)), "the version", default=1),
        Key("id", Integer(0, 0x7FF, text=True), "an id"),
        Key("fd", Flag(), "a flag"),
        Key("messages", MapOf(MESSAGE, name="MESSAGE"), "the messages", required=True),
        Key("tags", ListOf(Scalar(), unique=repr), "tags"),
    ),
    "A small file kind.",
)


def _read(text: str) -> Section:
    return TOP.read(load_yaml_text(text, "f.yaml", what="test file"))


def _error(text: str) -> str:
    with pytest.raises(ScenarioError) as info:
        _read(text)
    return str(info.value)


GOOD = """\
id: "0x7E1"
messages:
  M1:
    signals:
      A: {input: torque, safe: 2}
      B: {observe: gear}
tags: [1, x, true]
"""


def test_a_good_file_reads_into_checked_values_with_their_places() -> None:
    top = _read(GOOD)
    assert top["version"] == 1 and not top.given("version")  # a default, not written
    assert top["id"] == 0x7E1 and top["fd"] is None
    message = top["messages"]["M1"]
    assert message["cycle_ms"] == 10.0 and message["mode"] == "hold"
    assert message["signals"]["A"]["safe"] == 2.0 and message["signals"]["B"]["safe"] is None
    assert top["tags"] == (1, "x", True)  # scalars as written: the integer stays an integer
    assert isinstance(top["tags"][0], int)
    assert message["signals"].where("B") == Where("f.yaml", 6, "messages.M1.signals.B")
    assert message.where("cycle_ms") == Where("f.yaml", 3, "messages.M1.cycle_ms")  # not given


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "      B: {observe: gear}",
            "      B: {obsreve: gear}",
            "line 6: messages.M1.signals.B: unknown key 'obsreve' (did you mean 'observe'?); "
            "expected one of input, observe, safe",
        ),
        (
            "messages:\n",
            "version: 2\nmessages:\n",
            "line 2: version: 2 is not supported (expected 1)",
        ),
        ('id: "0x7E1"', 'id: "0x800"', "line 1: id: 0x800 is above the maximum 2047"),
        (
            'id: "0x7E1"',
            'id: "seven"',
            "line 1: id: expected a whole number such as 0x7E1, got 'seven'",
        ),
        ('id: "0x7E1"', "id: 1.5", "line 1: id: expected a whole number, got 1.5"),
        ("safe: 2}", "safe: 11}", "line 5: messages.M1.signals.A.safe: 11 is above the maximum 10"),
        ("safe: 2}", "safe: x}", "line 5: messages.M1.signals.A.safe: expected a number, got 'x'"),
        (
            "{observe: gear}",
            "{observe: gear, input: x}",
            "line 6: messages.M1.signals.B: needs exactly one of 'input' or 'observe'",
        ),
        (
            "{observe: gear}",
            "{observe: 'a b'}",
            "line 6: messages.M1.signals.B.observe: 'a b' must be an identifier "
            "(letters, digits, _)",
        ),
        (
            "    signals:\n",
            "    mode: maybe\n    signals:\n",
            "line 4: messages.M1.mode: 'maybe' is not one of safe, hold",
        ),
        (
            "tags: [1, x, true]",
            "tags: [1, x, 1]",
            "line 7: tags[2]: 1 given twice (first on line 7)",
        ),
        (
            "tags: [1, x, true]",
            "tags: [1, [x]]",
            "line 7: tags[1]: expected a number, a string or true/false",
        ),
        (
            "  M1:\n",
            "  M1:\n    cycle_ms: 0\n",
            "line 4: messages.M1.cycle_ms: must be greater than 0, got 0",
        ),
    ],
)
def test_each_mistake_is_one_line_naming_file_line_key_and_value(
    old: str, new: str, expected: str
) -> None:
    assert old in GOOD
    error = _error(GOOD.replace(old, new, 1))
    assert error == f"f.yaml: {expected}"


PLAN = Table(
    "plan",
    (
        Key(
            "design",
            Either((Choice(("grid",)), Table("design", (Key("random", Integer(1, 99), "N"),)))),
            "a word or a mapping",
        ),
        Key("link", Either((Off(), Table("link", (Key("bus", Text(), "its bus"),)))), "or none"),
    ),
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("design: random", "design: expected grid or a mapping (random), got 'random'"),
        (
            "design: gird",
            "design: expected grid or a mapping (random), got 'gird' (did you mean 'grid'?)",
        ),
        ("link: nonee", "link: expected none or a mapping (bus), got 'nonee'"),
    ],
)
def test_a_word_that_may_also_be_a_mapping_names_every_form(text: str, expected: str) -> None:
    """``design: random`` is wrong because random takes a count: the error names the mapping
    form beside the words, not the words alone (``'random' is not one of grid``)."""
    with pytest.raises(ScenarioError) as info:
        PLAN.read(load_yaml_text(text + "\n", "f.yaml", what="test file"))
    assert str(info.value) == f"f.yaml: line 1: {expected}"
    assert PLAN.read(load_yaml_text("design: {random: 3}\nlink: none\n", "f.yaml"))["link"] is None


def test_a_required_key_and_an_empty_mapping() -> None:
    assert _error("id: 1\n") == "f.yaml: line 1: missing required key 'messages'"
    empty = "messages:\n  M1:\n    signals: {}\n"
    assert _error(empty) == (
        "f.yaml: line 3: messages.M1.signals: expected a mapping of SIGNAL to mapping (signal), "
        "got none"
    )


def test_a_nullable_key_written_empty_is_left_out_and_raw_values_are_their_nodes() -> None:
    top = _read(
        GOOD.replace("      B: {observe: gear}\n", "      B: {observe: gear}\n    extra:\n")
    )
    assert top["messages"]["M1"]["extra"] is None
    top = _read(
        GOOD.replace(
            "      B: {observe: gear}\n", "      B: {observe: gear}\n    extra: {k: [1, 2]}\n"
        )
    )
    node = top["messages"]["M1"]["extra"]["k"]
    assert node.plain() == [1, 2] and node.line == 7


def test_early_rules_come_before_the_values_and_after_the_required_keys() -> None:
    def not_both(s: Section) -> tuple[str | None, str] | None:
        return (None, "a or b, not both") if s.given("a") and s.given("b") else None

    table = Table(
        "t",
        (Key("need", Text(), "", required=True), Key("a", Integer(), ""), Key("b", Integer(), "")),
        rules=(Rule("not both", not_both, early=True),),
    )
    with pytest.raises(ScenarioError, match="line 1: missing required key 'need'"):
        table.read(load_yaml_text("a: x\nb: 1\n", "t.yaml"))
    with pytest.raises(ScenarioError, match="line 1: a or b, not both"):  # a's bad value later
        table.read(load_yaml_text("need: n\na: x\nb: 1\n", "t.yaml"))


def test_a_refused_key_says_why_and_errors_take_the_file_kinds_class() -> None:
    table = Table("t", (Key("data_id", Integer(), "", refused="a data ID belongs to one message"),))
    with pytest.raises(
        MapError, match=r"^t.yaml: line 1: data_id: a data ID belongs to one message$"
    ), errors_as(MapError):
        table.read(load_yaml_text("data_id: 5\n", "t.yaml"))
    with pytest.raises(MapError, match="line 7: x: bad"), errors_as(MapError):
        Where("t.yaml", 7, "x").fail("bad")


def test_the_reference_is_generated_from_the_same_tables() -> None:
    paths = [path for path, _ in walk(TOP)]
    assert paths == ["", "messages.MESSAGE", "messages.MESSAGE.signals.SIGNAL"]
    assert names(TOP) == (
        "cycle_ms",
        "extra",
        "fd",
        "id",
        "input",
        "messages",
        "mode",
        "observe",
        "safe",
        "signals",
        "tags",
        "version",
    )
    page = markdown("messages.MESSAGE", MESSAGE)
    assert "### `messages.MESSAGE`: message" in page
    assert "| `cycle_ms` | number > 0 <= 60000 | `10.0` | its cycle |" in page
    assert "| `signals` | mapping of SIGNAL to mapping (signal) | required | its signals |" in page
    assert "- Exactly one of `input` and `observe`." in markdown("s", SIGNAL)


def test_every_shipped_kind_declares_a_doc_for_every_key() -> None:
    from hil.config.campaign import CAMPAIGN
    from hil.config.description import DESCRIPTION
    from hil.config.signal_map import SIGNAL_MAP
    from hil.config.tcu_map import TCU_MAP

    for kind in (SIGNAL_MAP, TCU_MAP, DESCRIPTION, CAMPAIGN):
        for path, table in walk(kind):
            for key in table.keys:
                assert key.doc.strip(), (kind.name, path, key.name)
