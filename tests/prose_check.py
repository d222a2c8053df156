"""Prose the data cannot contradict: the numbers a notebook's Markdown states, against what its cells printed.

A notebook states results two ways. Computed prose (`display(Markdown(f"..."))`, a cell ending in
`Markdown(...)`) is written from the cells' values, so it cannot drift. Static prose (Markdown cells) can: a
sentence typed when the data said one thing stays when the data says another. So every number with a result's
unit (%, N, kN, kW, J, MJ, km, a "x" ratio) in a static Markdown cell must either be one of the numbers the
executed notebook printed (any output: tables, prints, computed prose; rounded to the stated precision, and
a percentage also matches a printed fraction) or be declared in `DECLARED` below, with what it is (a verdict
rule's threshold fixed before the data, a model constant): never a measured result.

Maths ($...$) and code (`...`) are not read: formulas and names, not results. tests/executed/test_prose.py runs
this on the notebooks `make notebooks` executed; tests/test_prose.py shows the drifts it catches.
"""

from __future__ import annotations

import re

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
    "10_colregs": {
        "1.2x": "the fairway traffic's top speed, FairwayTraffic.speed_ratio_range (0.3, 1.2) x own speed: a constant",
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


def printed(nb) -> str:
    """Everything the executed notebook showed: streams, results, displayed Markdown and HTML."""
    parts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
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


def stale_declarations(nb, name: str) -> list[str]:
    """Declared numbers that the notebook's prose no longer states."""
    prose = "\n".join(strip_code_and_maths(c.source) for c in nb.cells if c.cell_type == "markdown")
    return [text for text in DECLARED.get(name, {}) if text not in prose]
