"""tests/prose_check.py catches prose that contradicts the printed data (the executed check is in tests/executed/)."""

import nbformat
from IPython.core.formatters import DisplayFormatter
from prose_check import (
    backed,
    computed,
    misrendered,
    printed_numbers,
    stale_declarations,
    stated,
    typed_in_templates,
    unbacked,
)

from rivernav.resources import kit_root
from rivernav.teaching.prose import say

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


def _computed_notebook(prose, output: str = TABLE):
    """A notebook whose second cell printed `output` and whose third showed `prose` (a `say` result) as Jupyter
    stores it: the Markdown text, and the template and values in the output's metadata."""
    nb = _notebook("", output)
    data, metadata = DisplayFormatter().format(prose)
    cell = nbformat.v4.new_code_cell("say(...)")
    cell.outputs = [nbformat.v4.new_output("display_data", data=data, metadata=metadata)]
    nb.cells.append(cell)
    return nb


def test_a_computed_sentence_is_read_with_its_template_and_values():
    prose = say("The residual is {residual:,.0f} N; {share:.1%} succeed.", residual=2298.4, share=0.892)
    nb = _computed_notebook(prose)
    assert computed(nb) == [(2, "The residual is {residual:,.0f} N; {share:.1%} succeed.",
                             {"residual": 2298.4, "share": 0.892}, "The residual is 2,298 N; 89.2% succeed.")]
    assert misrendered(nb, "x") == [] and typed_in_templates(nb, "x") == []


def test_a_sentence_whose_text_is_not_its_values_rendered_is_caught():
    nb = _computed_notebook(say("The residual is {residual:,.0f} N.", residual=2298.4))
    nb.cells[2].outputs[0].data["text/markdown"] = "The residual is 2,310 N."  # an output edited by hand
    assert misrendered(nb, "x") == ["x cell 2: 'The residual is 2,310 N.'"]
    nb = _computed_notebook(say("The residual is {residual:,.0f} N.", residual=2298.4))
    nb.cells[2].outputs[0].metadata["text/markdown"]["rivernav.prose"]["values"]["residual"] = 2310.2
    assert misrendered(nb, "x") == ["x cell 2: 'The residual is 2,298 N.'"]


def test_a_result_typed_into_a_template_is_caught_unless_another_output_backs_it():
    typed = say("The four navigators succeed 90-100 % of the time; the hybrid {rate:.1%}.", rate=0.892)
    assert typed_in_templates(_computed_notebook(typed), "x") == ["x cell 2: '100 %'", "x cell 2: '90-100 %'"]
    # the sentence's own text does not back what its template typed; a table another cell printed does
    backed_by_table = say("At 4 m/s the residual, 2,298 N, is {ratio:.1f} times the friction.", ratio=2.9)
    assert typed_in_templates(_computed_notebook(backed_by_table), "x") == []
    assert typed_in_templates(_computed_notebook(backed_by_table, TABLE.replace("2298.4", "2310.2")), "x") == [
        "x cell 2: '2,298 N'"]


def test_a_declared_number_in_a_template_is_not_stale():
    nb = _computed_notebook(say("Over {n} episodes (95 % interval {lo:.0%}-{hi:.0%}).", n=2, lo=0.2, hi=1.0))
    assert typed_in_templates(nb, "10_colregs") == [] and "95 %" not in stale_declarations(nb, "10_colregs")
