"""Which cells of a notebook draw a figure: one rule for the executed-notebook and the browser checks."""

import re

DRAWS = re.compile(r"plt\.show\(|display\(\s*fig")


def drawing_cells(nb) -> list[int]:
    """Indices of code cells that draw a figure at top level (not inside a widget callback)."""
    cells = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code" or not DRAWS.search(cell.source):
            continue
        if "interact" in cell.source or "observe(" in cell.source:
            continue  # a widget's figure lives in the widget's own output area
        cells.append(i)
    return cells
