"""The executed notebooks' static prose states no number its cells did not print (tests/prose_check.py)."""

import nbformat
import pytest
from prose_check import DECLARED, computed, misrendered, stale_declarations, typed_in_templates, unbacked


def _executed(executed_dir):
    return sorted(executed_dir.glob("[0-9][0-9]_*.ipynb"))


def test_every_number_the_static_prose_states_was_printed_by_a_cell_or_is_declared(executed_dir):
    problems = [p for path in _executed(executed_dir)
                for p in unbacked(nbformat.read(path, as_version=4), path.stem)]
    assert not problems, ("static prose states numbers no cell printed (write them from the cells with "
                          "display(Markdown(f'...')), or declare a rule's threshold in tests/prose_check.py): "
                          + "; ".join(problems))


def test_every_computed_sentence_is_its_template_rendered_from_its_recorded_values(executed_dir):
    notebooks = [(path.stem, nbformat.read(path, as_version=4)) for path in _executed(executed_dir)]
    assert any(computed(nb) for _, nb in notebooks), "no sentence written by rivernav.teaching.prose.say"
    problems = [p for name, nb in notebooks for p in misrendered(nb, name)]
    assert not problems, "computed prose whose text is not its recorded values rendered: " + "; ".join(problems)


def test_no_say_template_types_in_a_result(executed_dir):
    problems = [p for path in _executed(executed_dir)
                for p in typed_in_templates(nbformat.read(path, as_version=4), path.stem)]
    assert not problems, ("say() templates state numbers no other output backs (pass them as named values, or "
                          "declare a rule's threshold in tests/prose_check.py): " + "; ".join(problems))


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_every_declared_number_is_still_stated(executed_dir, name):
    path = executed_dir / f"{name}.ipynb"
    if not path.is_file():
        pytest.skip(f"{name} was not executed")
    assert stale_declarations(nbformat.read(path, as_version=4), name) == []
