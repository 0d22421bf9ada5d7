"""The README's settings and commands say what the code does (issue 34, item 8)."""

from __future__ import annotations

import re

from app.learning.registry import CLASSIFIERS, DEFAULT
from app.settings import ROOT, SessionSettings

README = (ROOT / "README.md").read_text()


def test_the_classifier_setting_names_the_codes_default_and_every_learner() -> None:
    (row,) = [
        line for line in README.splitlines() if line.startswith("| `APP_SESSION__CLASSIFIER`")
    ]
    default = row.split("|")[2].strip()
    assert default == f"`{SessionSettings().classifier}`" == f"`{DEFAULT}`"  # main said `knn`
    for name in CLASSIFIERS:
        assert f"`{name}`" in row, name


def test_the_learner_options_of_the_commands_list_every_learner() -> None:
    offered = re.findall(r"--learner ([A-Za-z|]+)\]", README)
    assert len(offered) >= 2  # insitu simulate and insitu replay
    for names in offered:
        # PLUGIN: any `insitu.learners` entry point (issue 32, item 5)
        assert set(names.split("|")) - {"PLUGIN"} == set(CLASSIFIERS), names


def test_status_says_what_completed_and_aborted_mean() -> None:
    from app.research.export import DATASETS

    status = DATASETS["sessions"].columns["status"]
    assert "completed (it ran to its end" in status and "aborted (it ended early" in status
