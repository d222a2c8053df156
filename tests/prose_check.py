"""Prose the data cannot contradict: the numbers a notebook's Markdown states, against what its cells printed.

A notebook states results two ways. Computed prose (`display(Markdown(f"..."))`, a cell ending in
`Markdown(...)`) is written from the cells' values, so it cannot drift. Static prose (Markdown cells) can: a
sentence typed when the data said one thing stays when the data says another. So every number with a result's
unit (%, N, kN, kW, J, MJ, km, a "x" ratio) in a static Markdown cell must either be one of the numbers the
executed notebook printed (any output: tables, prints, computed prose; rounded to the stated precision, and
a percentage also matches a printed fraction) or be declared in `DECLARED` below, with what it is (a verdict
rule's threshold fixed before the data, a model constant): never a measured result.

Computed prose comes from one function, `rivernav.teaching.prose.say(template, **values)`, which records the
template and its named values beside the text in the output's metadata. So the check reads that too: each such
sentence's text must be its template rendered from its recorded values (every number it states is a value a
cell computed), and the template's own text, like static prose, states no number with a result's unit that
another output does not back or `DECLARED` does not cover (a result typed into a template is a drift too).

Maths ($...$) and code (`...`) are not read: formulas and names, not results. tests/executed/test_prose.py runs
this on the notebooks `make notebooks` executed; tests/test_prose.py shows the drifts it catches.
"""

from __future__ import annotations

import re

from rivernav.teaching.prose import METADATA_KEY, literal_text

UNITS = r"%|kN|N|kW|W|MJ|kJ|J|km|x|×"
STATED = re.compile(rf"(?<![\w.,$\\])(\d{{1,3}}(?:,\d{{3}})+|\d+)(\.\d+)?\s?({UNITS})(?![\w])")
NUMBER = re.compile(r"(?<![\w.])-?\d{1,3}(?:,\d{3})+(?:\.\d+)?|-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
RANGE = re.compile(r"(\d+(?:\.\d+)?)\s?[-–]\s?$")  # "90-" before "100 %": a range's low end states the unit too

# Numbers static prose may state that no cell prints: {notebook: {stated text: what it is}}. Each entry must
# still occur in its notebook's prose (a stale entry fails), so this list cannot hide a drift for long.
DECLARED = {
    "09_reproduction": {
        "1.5x": "claim 2's verdict threshold, fixed before the data (the rule in the markdown and the cell)",
        "0.3x": "the paper's traffic speed, TrafficConfig.obstacle_speed_ratio (the paper's obstacle model)",
        "80 %": "the power of the resolvable-difference calculation, and claim 4's threshold (rules)",
        "95 %": "the confidence level of every interval (a convention)",
        "100 %": "the Wilson interval's teaching example (10 of 10 successes), not a result",
        "90 %": "a discussion question's hypothetical threshold",
    },
    "08_hybrid_navigation": {
        "95 %": "the confidence level of the unseen waterways' success intervals (a convention)",
    },
    "10_colregs": {
        "1.2x": "the fairway traffic's top speed, FairwayTraffic.speed_ratio_range (0.3, 1.2) x own speed: a constant",
        "95 %": "the confidence level of the fairway traffic's success intervals (a convention)",
    },
}


def strip_code_and_maths(text: str) -> str:
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"\$[^$\n]*\$", " ", text)
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    return re.sub(r"`[^`\n]*`", " ", text)


def stated(markdown: str) -> list[tuple[str, float, int, str]]:
    """(as written, value, decimals, unit) of every number with a result's unit, ranges' low ends included."""
    text = strip_code_and_maths(markdown)
    found = []
    for m in STATED.finditer(text):
        whole, frac, unit = m.group(1).replace(",", ""), m.group(2) or "", m.group(3)
        found.append((m.group(0), float(whole + frac), max(len(frac) - 1, 0), unit))
        low = RANGE.search(text[: m.start()])
        if low:
            digits = low.group(1)
            found.append((f"{digits}-{m.group(0)}", float(digits), len(digits.partition(".")[2]), unit))
    return found


def recorded_prose(out) -> dict | None:
    """{"template": ..., "values": ...} of an output `say` wrote, else None."""
    return out.get("metadata", {}).get("text/markdown", {}).get(METADATA_KEY)


def printed(nb, prose: bool = True) -> str:
    """Everything the executed notebook showed: streams, results, displayed Markdown and HTML (`prose=False`:
    leaving out the sentences `say` wrote)."""
    parts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if not prose and recorded_prose(out) is not None:
                continue
            parts.append("".join(out.get("text", "")))
            for mime, data in out.get("data", {}).items():
                if mime.startswith("text/"):
                    parts.append(data if isinstance(data, str) else "".join(data))
    return "\n".join(parts)


def printed_numbers(text: str) -> set[float]:
    return {float(n.replace(",", "")) for n in NUMBER.findall(text)}


def backed(value: float, decimals: int, unit: str, numbers: set[float]) -> bool:
    """Whether some printed number, rounded as the prose rounds, is `value` (a fraction counts for a %)."""
    scales = (1.0, 100.0) if unit == "%" else (1.0,)
    return any(round(x * s, decimals) == value for x in numbers for s in scales)


def unbacked(nb, name: str) -> list[str]:
    """The static prose's numbers that no output backs and no declaration covers: 'cell N: text'."""
    numbers = printed_numbers(printed(nb))
    declared = DECLARED.get(name, {})
    problems = []
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "markdown":
            continue
        for text, value, decimals, unit in stated(cell.source):
            if text in declared:
                continue
            if not backed(value, decimals, unit, numbers):
                problems.append(f"{name} cell {index}: {text!r}")
    return problems


def computed(nb) -> list[tuple[int, str, dict, str]]:
    """(cell index, template, values, text shown) of every sentence `say` wrote in the executed notebook."""
    found = []
    for index, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            record = recorded_prose(out)
            if record is not None:
                text = out["data"]["text/markdown"]
                found.append((index, record["template"], record["values"], text if isinstance(text, str) else
                              "".join(text)))
    return found


NON_FINITE = {"nan", "inf", "-inf"}  # how `rivernav.teaching.prose.recorded` keeps a non-finite float


def rendered(template: str, values: dict) -> str:
    """The template rendered from recorded values (non-finite floats read back as floats)."""
    return template.format(**{k: float(v) if isinstance(v, str) and v in NON_FINITE else v
                              for k, v in values.items()})


def misrendered(nb, name: str) -> list[str]:
    """The computed sentences whose text is not their template rendered from their recorded values."""
    return [f"{name} cell {index}: {text[:80]!r}" for index, template, values, text in computed(nb)
            if rendered(template, values) != text]


def typed_in_templates(nb, name: str) -> list[str]:
    """Numbers with a result's unit typed into a `say` template that no other output backs and no declaration
    covers: 'cell N: text'."""
    numbers = printed_numbers(printed(nb, prose=False))
    declared = DECLARED.get(name, {})
    return [f"{name} cell {index}: {text!r}" for index, template, _, _ in computed(nb)
            for text, value, decimals, unit in stated(literal_text(template))
            if text not in declared and not backed(value, decimals, unit, numbers)]


def stale_declarations(nb, name: str) -> list[str]:
    """Declared numbers that the notebook's prose (Markdown cells and `say` templates) no longer states."""
    texts = [c.source for c in nb.cells if c.cell_type == "markdown"]
    texts += [literal_text(template) for _, template, _, _ in computed(nb)]
    prose = "\n".join(strip_code_and_maths(t) for t in texts)
    return [text for text in DECLARED.get(name, {}) if text not in prose]
