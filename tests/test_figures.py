"""The docs' figures are not stale: each figure's runs still give the numbers it was made from
(docs/figures.json, written by tools/make_figures.py; :mod:`hair.regression.stamps`)."""

import json
from pathlib import Path

import pytest

from hair.regression.stamps import FIGURES, run_digest, stale, write_stamps

pytestmark = pytest.mark.docs

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.mark.slow
def test_every_figure_of_the_docs_shows_what_its_runs_give_today():
    moved = stale(DOCS / "figures.json")
    assert not moved, "remake them with python tools/make_figures.py:\n" + "\n".join(moved)


@pytest.mark.slow
def test_a_figure_whose_run_moved_is_named(tmp_path):
    path = tmp_path / "figures.json"
    stamps = write_stamps(path, ["workcell.png"])
    assert stamps["workcell.png"]["runs"] == {"yield_random@hair": run_digest("yield_random", "hair")}
    stamps["workcell.png"]["runs"]["yield_random@hair"] = "0" * 16  # as if the code had changed since
    path.write_text(json.dumps(stamps))
    moved = stale(path)
    assert any(line.startswith("workcell.png: yield_random@hair gives other numbers") for line in moved)
    assert {line.split(":")[0] for line in moved} == set(FIGURES)  # the others were never stamped there
