"""Fill the vocabulary tables of ``docs/tcu-description.md`` from :mod:`hil.description.vocabulary`.

The document is written by hand except for the regions between

    <!-- BEGIN GENERATED NAME -->
    <!-- END GENERATED NAME -->

where NAME is a table of the vocabulary (FAULT_CLASSES, DID_NAMES, CAPABILITIES,
LIMP_HOME_KINDS, STATUS_FIELDS).  ``tests/docs/test_tcu_description_doc.py`` regenerates them
and fails on any difference.

    python tools/gen_tcu_description_doc.py           # rewrite the regions in place
    python tools/gen_tcu_description_doc.py --check   # exit 1 and name the stale regions
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from a checkout: use this checkout's packages
    sys.path.insert(0, str(ROOT))

from hil.description import vocabulary  # noqa: E402

DOC = ROOT / "docs" / "tcu-description.md"
_HEADINGS = {
    "FAULT_CLASSES": "fault class",
    "DID_NAMES": "DID name",
    "CAPABILITIES": "capability",
    "LIMP_HOME_KINDS": "limp_home",
    "STATUS_FIELDS": "status field",
}
_REGION = re.compile(
    r"(<!-- BEGIN GENERATED (\w+) -->\n)(.*?)(<!-- END GENERATED \2 -->)", re.DOTALL
)


def render(text: str) -> str:
    """``text`` with every generated region filled from the vocabulary."""

    def fill(match: re.Match[str]) -> str:
        name = match.group(2)
        table = getattr(vocabulary, name)
        body = vocabulary.vocabulary_table_markdown(table, _HEADINGS[name])
        return match.group(1) + body + match.group(4)

    return _REGION.sub(fill, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the document is stale")
    args = parser.parse_args(argv)
    text = DOC.read_text(encoding="utf-8")
    new = render(text)
    if args.check:
        if new != text:
            print(f"{DOC}: generated vocabulary tables are stale", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
