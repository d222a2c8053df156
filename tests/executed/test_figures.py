"""Every figure a notebook draws is in its executed copy, so it shows in the HTML report too.

A cell that calls `plt.show()` or `display(fig...)` must carry an image output after execution; a
notebook that draws figures must carry at least as many images as cells that draw. The failure this
catches: a non-inline matplotlib backend (such as `MPLBACKEND=Agg`) leaves every notebook without images.
"""

import re
from pathlib import Path

import nbformat
import pytest
from notebook_cells import drawing_cells

SOURCE = Path(__file__).resolve().parents[2] / "notebooks"
IMAGE_TYPES = ("image/png", "image/jpeg", "image/svg+xml")


def images(cell) -> int:
    return sum(any(t in out.get("data", {}) for t in IMAGE_TYPES) for out in cell.get("outputs", []))


def section_notebooks():
    return sorted(SOURCE.glob("[0-9][0-9]_*.ipynb"))


@pytest.mark.parametrize("source", section_notebooks(), ids=lambda p: p.stem)
def test_every_drawing_cell_shows_its_figure(source, executed_dir):
    executed = executed_dir / source.name
    assert executed.exists(), f"{source.name} was not executed into {executed_dir}"
    nb = nbformat.read(executed, as_version=4)
    drawing = drawing_cells(nb)
    total = sum(images(c) for c in nb.cells if c.cell_type == "code")
    assert total > 0, f"{source.name}: the executed notebook holds no image at all"
    blank = [i for i in drawing if images(nb.cells[i]) == 0]
    assert not blank, f"{source.name}: cells {blank} draw a figure but their executed output has no image"
    assert total >= len(drawing)


def test_html_report_embeds_every_image(executed_dir, tmp_path):
    """The report's HTML pages (reproduce.export_html) carry the executed notebooks' images inline."""
    import shutil

    from rivernav.study.reproduce import export_html

    name = "00_quickstart.ipynb"
    (tmp_path / "notebooks").mkdir()
    shutil.copy(executed_dir / name, tmp_path / "notebooks" / name)
    (tmp_path / "notebooks" / "00_quickstart.done").write_text("finished")  # the report shows finished ones only
    export_html(tmp_path, {})
    page = (tmp_path / "report" / "html" / "00_quickstart.html").read_text()
    nb = nbformat.read(executed_dir / name, as_version=4)
    expected = sum(images(c) for c in nb.cells if c.cell_type == "code")
    assert expected > 0
    assert len(re.findall(r'<img[^>]*src="data:image/', page)) >= expected
