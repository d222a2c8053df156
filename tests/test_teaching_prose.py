"""rivernav.teaching.prose: a sentence from named values, recorded beside the text for the prose check."""

import numpy as np
import pytest
from IPython.core.formatters import DisplayFormatter

from rivernav.errors import RivernavError
from rivernav.teaching.prose import METADATA_KEY, code_listing, literal_text, placeholders, say, spread


def test_say_renders_the_template_and_records_template_and_values_beside_the_text():
    prose = say("The hybrid passed {passed} of {cases} ({share:.0%}), {closest_m:,.1f} m at closest.",
                passed=np.int64(9), cases=10, share=np.float64(0.9), closest_m=1234.56)
    data, metadata = DisplayFormatter().format(prose)
    assert data["text/markdown"] == "The hybrid passed 9 of 10 (90%), 1,234.6 m at closest." == repr(prose)
    record = metadata["text/markdown"][METADATA_KEY]
    assert record == {"template": prose.template, "values": {"passed": 9, "cases": 10, "share": 0.9,
                                                               "closest_m": 1234.56}}
    assert type(record["values"]["passed"]) is int  # a JSON number, not numpy's


def test_recorded_values_are_json_numbers_strings_bools_and_non_finite_floats_by_name():
    prose = say("{a} {b} {c} {d} {e}", a=np.bool_(True), b=float("nan"), c=-np.inf, d="x", e=None)
    assert prose.values == {"a": True, "b": "nan", "c": "-inf", "d": "x", "e": None}
    assert prose.text == "True nan -inf x None"


@pytest.mark.parametrize("template, values, message", [
    ("{rate:.0%} of {n}", {"rate": 0.5}, r"missing \['n'\]"),
    ("{rate:.0%}", {"rate": 0.5, "n": 3}, r"unused \['n'\]"),
    ("{row.success:.0%}", {"row": 1}, "not a plain name"),
    ("{rates[0]}", {"rates": [1]}, "not a plain name"),
    ("{name!r}", {"name": "x"}, "not a plain name"),
    ("{names}", {"names": ["a", "b"]}, "not a number or a string"),
])
def test_bad_templates_and_values_are_one_clear_error(template, values, message):
    with pytest.raises(RivernavError, match=message):
        say(template, **values)


def test_placeholders_keep_repeats_and_the_literal_text_leaves_them_out():
    template = "from {a:.0f}° to {b:.0f}°, or {a:.0f}° to {c}; $V^{{{n:.1f}}}$"
    assert placeholders(template) == ["a", "b", "a", "c", "n"]
    assert literal_text(template) == "from  ° to  °, or  ° to  ; $V^{ }$"
    assert say(template, a=5, b=30, c="port", n=2.04).text == "from 5° to 30°, or 5° to port; $V^{2.0}$"


def test_spread_is_a_range_of_whole_numbers_or_one_number():
    assert spread([0.12, 0.3], 100) == "12-30"
    assert spread([20, 20.4]) == "20"
    assert spread([99.6, 100.4]) == "100"


def test_code_listing_shows_the_package_source():
    listing = code_listing(spread)
    assert listing.data.startswith("```python\ndef spread(") and listing.data.endswith("```")
