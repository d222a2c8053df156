"""tests/prose_check.py catches prose that contradicts the printed data (the executed check is in tests/executed/)."""

import nbformat
from prose_check import backed, printed_numbers, stated, unbacked

from rivernav.resources import kit_root

TABLE = """ speed [m/s]  friction [N]  residual [N]  success
         4.0         795.8        2298.4    0.892"""


def _notebook(prose: str, output: str = TABLE):
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("print(table)")
    cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=output)]
    nb.cells = [nbformat.v4.new_markdown_cell(prose), cell]
    return nb


def test_numbers_with_units_are_read_outside_maths_and_code_with_their_precision():
    found = stated("At 4 m/s the residual is 2,298 N, $R = 796\\,N$, `9 %`, 89.2 % and 1.5x; 90-100 % succeed.")
    assert [(t, v, d) for t, v, d, _ in found] == [("2,298 N", 2298.0, 0), ("89.2 %", 89.2, 1), ("1.5x", 1.5, 1),
                                                   ("100 %", 100.0, 0), ("90-100 %", 90.0, 0)]


def test_a_number_the_cells_printed_passes_rounded_as_written_and_a_percentage_as_a_fraction():
    numbers = printed_numbers(TABLE)
    assert backed(2298.0, 0, "N", numbers) and backed(89.2, 1, "%", numbers)
    assert not backed(2310.0, 0, "N", numbers) and not backed(90.0, 0, "%", numbers)
    assert unbacked(_notebook("The residual is 2,298 N against 796 N of friction; 89.2 % succeed."), "x") == []


def test_issue_24s_drifts_are_caught():
    # 09 once said the navigators "succeed 90-100 %" beside a table of 89.2 %; 02 a ratio its table did not give
    assert unbacked(_notebook("There they succeed 90-100 % of the time."), "x") == ["x cell 0: '100 %'",
                                                                                  "x cell 0: '90-100 %'"]
    assert unbacked(_notebook("By 4 m/s the residual, 796 N, equals the friction."), "x") == []  # 796 -> 795.8
    assert unbacked(_notebook("By 4 m/s the residual is 1.0x the friction."), "x") == ["x cell 0: '1.0x'"]
    # a table that changes under the prose: the typed number no longer matches
    assert unbacked(_notebook("The residual is 2,298 N.", TABLE.replace("2298.4", "2310.2")), "x") == [
        "x cell 0: '2,298 N'"]


def test_the_notebooks_shipped_prose_moved_the_listed_claims_into_computed_cells():
    notebooks = kit_root() / "notebooks"
    cells = {path.stem: nbformat.read(path, as_version=4).cells for path in notebooks.glob("[0-9][0-9]_*.ipynb")}
    prose = {name: "\n".join(c.source for c in found if c.cell_type == "markdown") for name, found in cells.items()}
    assert "as much as the friction" not in prose["02_energy_model"]
    assert "90-100 %" not in prose["09_reproduction"]
    assert "93 / 81 / 87 %" not in prose["07_dqn_training"]
