"""Prose from computed values: the one way a notebook writes a sentence that states its results.

`say("The hybrid passed {passed} of {cases} ({share:.0%}).", passed=9, cases=10, share=0.9)` renders the
template with `str.format` and shows it as Markdown. Every value has a name, and the output records the
template and the values beside the text (in the output's metadata, under `METADATA_KEY`), so a check can
read an executed notebook and compare each number the sentence states with the value it came from
(`tests/prose_check.py`): the placeholders are the computed numbers, and the template's own text states
none that no cell printed.

A placeholder is a plain name with an optional format spec (`{share:.0%}`): no attribute access, indexing
or conversion inside the braces, so every number in the text is one recorded value. Braces that are text
are doubled, as in an f-string (`$V^{{{exponent:.1f}}}$`).
"""

from __future__ import annotations

import inspect
import math
import string
from collections.abc import Iterable
from numbers import Integral, Real

import numpy as np
from IPython.display import Markdown

from rivernav.errors import RivernavError

METADATA_KEY = "rivernav.prose"  # where the output's metadata records the template and its values


def placeholders(template: str) -> list[str]:
    """The names the template's placeholders read, in order (repeats kept)."""
    names = []
    for _, field, _, conversion in string.Formatter().parse(template):
        if field is None:
            continue
        if not field.isidentifier() or conversion:
            raise RivernavError(f"prose placeholder {{{field}{'!' + conversion if conversion else ''}}} is not a "
                                "plain name: compute the value first and pass it by name, e.g. say('{rate:.0%}', "
                                "rate=table.success.mean())")
        names.append(field)
    return names


def literal_text(template: str) -> str:
    """The template's own text, placeholders left out (what a check reads for typed-in numbers)."""
    return "".join(text + (" " if field is not None else "") for text, field, *_ in string.Formatter().parse(template))


def recorded(value):
    """A value as the output's metadata records it: a JSON number, string, bool or None (a non-finite float
    as its name)."""
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        number = float(value)
        return number if math.isfinite(number) else str(number)  # "nan", "inf", "-inf": JSON has no such numbers
    raise RivernavError(f"prose value {value!r} ({type(value).__name__}) is not a number or a string: pass the "
                        "number itself, or join a list into a string before say()")


class Prose:
    """Rendered prose that shows as Markdown and records its template and values in the output's metadata."""

    def __init__(self, template: str, values: dict):
        self.template, self.values = template, {name: recorded(v) for name, v in values.items()}
        self.text = template.format(**values)

    def _repr_markdown_(self):
        return self.text, {METADATA_KEY: {"template": self.template, "values": self.values}}

    def __repr__(self) -> str:
        return self.text


def say(template: str, **values) -> Prose:
    """The template rendered from the named values, shown as Markdown (end a cell with it, or `display` it)."""
    names = placeholders(template)
    missing, unused = sorted(set(names) - set(values)), sorted(set(values) - set(names))
    if missing or unused:
        raise RivernavError(f"prose template and values do not match: missing {missing or 'none'}, unused "
                            f"{unused or 'none'}; give each placeholder one value and each value a placeholder")
    return Prose(template, values)


def spread(values: Iterable[float], scale: float = 1.0) -> str:
    """'low-high' of the values times `scale`, rounded to whole numbers; one number if both round alike."""
    values = list(values)
    low, high = (f"{scale * v:.0f}" for v in (min(values), max(values)))
    return low if low == high else f"{low}-{high}"


def code_listing(*functions) -> Markdown:
    """The functions' source as a Markdown code listing (read from the package, never copied)."""
    text = "\n\n".join(inspect.getsource(f).rstrip() for f in functions)
    return Markdown(f"```python\n{text}\n```")
