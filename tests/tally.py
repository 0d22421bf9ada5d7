"""`make test`'s last lines: each phase's counts from its JUnit XML, then the two added up.

`python -m tests.tally workers.xml alone.xml`: fails when a phase failed, or wrote no report
(its pytest stopped before it ran a test).
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

KINDS = ("passed", "failed", "skipped")


def counts(report: Path) -> dict[str, int]:
    """Passed, failed (errors too) and skipped in one pytest's JUnit XML."""
    suite = ET.parse(report).getroot()
    if suite.tag == "testsuites":
        suite = suite[0]
    tests, skipped = int(suite.get("tests", 0)), int(suite.get("skipped", 0))
    failed = int(suite.get("failures", 0)) + int(suite.get("errors", 0))
    return {"passed": tests - failed - skipped, "failed": failed, "skipped": skipped}


def line(numbers: dict[str, int]) -> str:
    return ", ".join(f"{numbers[kind]} {kind}" for kind in KINDS)


def main(reports: list[str]) -> int:
    total = dict.fromkeys(KINDS, 0)
    missing = False
    for name in reports:
        path = Path(name)
        if not path.is_file():
            print(f"{path.stem}: no report (its pytest stopped before running its tests)")
            missing = True
            continue
        numbers = counts(path)
        print(f"{path.stem}: {line(numbers)}")
        for kind in KINDS:
            total[kind] += numbers[kind]
    print(f"total: {line(total)}")
    return 1 if missing or total["failed"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
