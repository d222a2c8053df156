"""The guide's class times have one home (docs/teachers_guide/class_times.csv): every page and the index agree."""

import shutil

import pytest

from rivernav import guide_times
from rivernav.errors import RivernavError


def test_every_page_and_the_index_agree_with_the_csv():
    assert guide_times.sync() == []


def test_every_section_notebook_and_exercise_of_the_index_has_its_times():
    pages = guide_times.load()
    index = (guide_times.GUIDE / guide_times.INDEX).read_text()
    listed = [line.split("`")[1] for line in index.splitlines() if line.startswith("| `")]
    assert listed and set(listed) <= set(pages)


@pytest.fixture
def guide(tmp_path):
    shutil.copytree(guide_times.GUIDE, tmp_path / "guide")
    return tmp_path / "guide"


def test_a_minute_changed_in_the_csv_shows_as_drift_in_the_page_and_the_index(guide):
    csv = guide / guide_times.TIMES
    csv.write_text(csv.read_text().replace("04_meo_bitstar,2 · Length- vs energy-optimal", "04_meo_bitstar,X", 1)
                   .replace("04_meo_bitstar,Questions for discussion,15", "04_meo_bitstar,Questions for discussion,25"))
    assert guide_times.sync(guide) == ["04_meo_bitstar.md", "README.md"]
    guide_times.sync(guide, write=True)
    assert "| **total** | **90-100** |" in (guide / "04_meo_bitstar.md").read_text()
    assert "| 90-100 min | [04_meo_bitstar.md]" in (guide / "README.md").read_text()
    assert guide_times.sync(guide) == []


def test_a_total_typed_into_a_page_or_the_index_is_caught(guide):
    page = guide / "08_hybrid_navigation.md"
    page.write_text(page.read_text().replace("| **total** | **100-110** |", "| **total** | **about 90** |"))
    index = guide / guide_times.INDEX
    index.write_text(index.read_text().replace("| 80-90 min | [04_meo", "| 70-75 min | [04_meo"))
    assert guide_times.sync(guide) == ["08_hybrid_navigation.md", "README.md"]


def test_bad_minutes_and_a_missing_block_are_refused(guide):
    with pytest.raises(RivernavError, match="whole number or a range"):
        guide_times.minutes("ten")
    page = guide / "02_energy_model.md"
    page.write_text(page.read_text().replace(guide_times.END, ""))
    with pytest.raises(RivernavError, match="02_energy_model needs exactly one class-times block"):
        guide_times.sync(guide)
