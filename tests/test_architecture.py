"""The package's shape, read from the source (AST): private names stay inside their package, and the
subpackages import one another without cycles.

An *area* is a subpackage of `rivernav` (`rivernav.planning`, `rivernav.env`, ...) or a top-level module
(`rivernav.hybrid`, `rivernav.flow`, ...). A leading-underscore name is its area's own business: another
area may neither import it (`from rivernav.x import _y`) nor read it through a module or class it
imported (`mod._y`, `Class._y`). The areas' import graph (every import, lazy ones inside functions too;
`if TYPE_CHECKING:` blocks aside) has no cycle, so each area can be read and tested on top of the ones it
uses. That `import rivernav` registers the Gymnasium env is tested in a fresh interpreter in test_env.py.
"""

from __future__ import annotations

import ast
import json
import re
import warnings
from functools import cache
from pathlib import Path

import pandas as pd
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rivernav"
ROOT = "rivernav"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str) -> bool:
    """True if the dotted name is a module or package of rivernav (not a name defined inside one)."""
    path = PACKAGE.parent.joinpath(*name.split("."))
    return path.is_dir() or path.with_suffix(".py").is_file()


def area(name: str) -> str | None:
    """The subpackage or top-level module a rivernav name lives in; None outside rivernav or for `rivernav`."""
    parts = name.split(".")
    return ".".join(parts[:2]) if parts[0] == ROOT and len(parts) > 1 else None


@cache
def sources() -> dict[str, tuple[Path, ast.Module]]:
    return {module_name(p): (p, ast.parse(p.read_text(), str(p))) for p in sorted(PACKAGE.rglob("*.py"))}


def type_checking_nodes(tree: ast.Module) -> set[int]:
    """ids of the nodes inside `if TYPE_CHECKING:` blocks (imports for annotations only)."""
    inside = set()
    for node in ast.walk(tree):
        test = getattr(node, "test", None)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(test):
            inside.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return inside


def absolute(module: str, node: ast.ImportFrom) -> str:
    """The module an ImportFrom names, relative imports resolved against `module`."""
    if not node.level:
        return node.module
    package = module.split(".") if sources()[module][0].name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def imports(module: str):
    """(target dotted name, bound alias, node) for each import in the module; target is a module or a
    `module.name` for `from module import name`."""
    tree = sources()[module][1]
    skip = type_checking_nodes(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                yield (a.name, a.asname, node) if a.asname else (top, top, node)
                if not a.asname and a.name != a.name.split(".")[0]:
                    yield a.name, "", node  # `import a.b.c` uses a.b.c (bound as a)
        elif isinstance(node, ast.ImportFrom):
            base = absolute(module, node)
            for a in node.names:
                yield f"{base}.{a.name}", a.asname or a.name, node


def dotted(node: ast.expr) -> list[str] | None:
    """['a', 'b', 'c'] for the expression a.b.c; None if it is not a plain dotted name."""
    names = []
    while isinstance(node, ast.Attribute):
        names.append(node.attr)
        node = node.value
    return [node.id, *reversed(names)] if isinstance(node, ast.Name) else None


def private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def foreign_private_reads(module: str) -> list[str]:
    path, tree = sources()[module]
    own = area(module) or module
    found, aliases = [], {}
    for target, alias, node in imports(module):
        if alias:
            aliases[alias] = target
        *owner, name = target.split(".")
        owner = ".".join(owner)
        if isinstance(node, ast.ImportFrom) and private(name) and area(owner) not in (None, own):
            found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: from {owner} import {name}")
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and private(node.attr)):
            continue
        chain = dotted(node.value)
        if not chain or chain[0] not in aliases:
            continue
        target = ".".join([aliases[chain[0]], *chain[1:]])
        if area(target) not in (None, own):
            found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: {'.'.join(chain)}.{node.attr} "
                         f"({target} is outside {own})")
    return found


def import_sites() -> dict[tuple[str, str], list[str]]:
    """(area, other area) -> the `file:line`s where the first imports the second (`rivernav/__init__.py`, the
    package's front door, left out)."""
    sites: dict[tuple[str, str], list[str]] = {}
    for module, (path, _) in sources().items():
        here = area(module)
        if here is None:
            continue
        for target, _, node in imports(module):
            parts = target.split(".")
            while parts and not is_module(".".join(parts)):
                parts.pop()  # `from rivernav.env import RiverEnv` -> rivernav.env
            there = area(".".join(parts)) if parts else None
            if there and there != here:
                sites.setdefault((here, there), []).append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    return sites


def area_graph() -> dict[str, set[str]]:
    """area -> the other areas it imports."""
    graph: dict[str, set[str]] = {}
    for here, there in import_sites():
        graph.setdefault(here, set()).add(there)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component of more than one node (Tarjan), as a node list."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_module_reads_another_packages_private_names():
    found = [line for module in sources() for line in foreign_private_reads(module)]
    assert not found, "private names read outside their package (give the owner a public name):\n" + "\n".join(found)


def test_the_subpackages_import_one_another_without_cycles():
    graph, sites = area_graph(), import_sites()
    found = [f"{a} -> {b} at {', '.join(sorted(set(sites[a, b]))[:3])}"
             for c in cycles(graph) for a in c for b in sorted(graph[a] & set(c))]
    assert not found, "import cycles between areas (each edge in a cycle, where it is imported):\n" + "\n".join(found)


def test_the_checks_see_what_they_look_for():
    """The checks themselves: a foreign private read, an own-package one, and a cycle."""
    assert area("rivernav.planning.bitstar") == "rivernav.planning" and area("rivernav.hybrid") == "rivernav.hybrid"
    assert area("rivernav") is None and area("numpy.linalg") is None
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    assert is_module("rivernav.planning.bitstar") and not is_module("rivernav.planning.BITStar")
    assert {"rivernav.env", "rivernav.planning"} <= area_graph()["rivernav.hybrid"]


@pytest.mark.parametrize("code, expected", [
    ("from rivernav.dqn.agent import _helper", ["from rivernav.dqn.agent import _helper"]),
    ("from rivernav.dqn import agent\nagent._helper()", ["agent._helper"]),
    ("from rivernav.dqn.agent import DQNAgent\nDQNAgent._decay(1)", ["DQNAgent._decay"]),
    ("import rivernav.dqn.agent\nrivernav.dqn.agent._helper", ["rivernav.dqn.agent._helper"]),
    ("from rivernav.planning.base import _x\nfrom rivernav.planning import bitstar\nbitstar._y", []),
    ("import numpy as np\nnp._NoValue\nfrom rivernav.dqn.agent import DQNAgent\nDQNAgent.__init__", []),
])
def test_private_reads_are_found_from_another_package_only(code, expected, monkeypatch):
    """A made-up module of rivernav.planning: reads into rivernav.dqn are foreign, into planning its own."""
    fake = "rivernav.planning._probe"
    monkeypatch.setitem(sources(), fake, (PACKAGE / "planning" / "_probe.py", ast.parse(code)))
    found = foreign_private_reads(fake)
    assert len(found) == len(expected) and all(e in f for e, f in zip(expected, found, strict=True)), found


# ----- navigator names: every one in use is in the registry, an unknown one is refused everywhere ------
NOTEBOOKS = PACKAGE.parent / "notebooks"
# A string that looks like a navigator's name: "hybrid", or a hyphenated name of a layer ("planner-only",
# "DQN-route", "rule-aware ..."), or such a name with " hybrid" after it ("rule-aware hybrid").
NAME_LIKE = re.compile(r"^(hybrid|(hybrid|planner|DQN|rule-aware)(-[A-Za-z]+)+|[A-Za-z-]+ hybrid)$")


def notebook_trees() -> dict[str, ast.Module]:
    """'<notebook> cell <i>' -> the cell's code (IPython's % and ! lines left out), for every notebook."""
    trees = {}
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        for i, cell in enumerate(json.loads(path.read_text())["cells"]):
            if cell["cell_type"] == "code":
                lines = "".join(cell["source"]).splitlines()
                code = "\n".join(line for line in lines if not line.lstrip().startswith(("%", "!")))
                with warnings.catch_warnings():  # a cell's regex or LaTeX text is not this test's business
                    warnings.simplefilter("ignore", SyntaxWarning)
                    warnings.simplefilter("ignore", DeprecationWarning)
                    trees[f"{path.name} cell {i}"] = ast.parse(code)
    return trees


def navigator_names_used(tree: ast.Module) -> set[str]:
    """The navigator names a module uses: every plain string literal that looks like one (`NAME_LIKE`; the
    text pieces of f-strings aside), and any string given as a `navigator` (a dict key's value, a keyword
    argument, a list of them)."""
    pieces = {id(v) for node in ast.walk(tree) if isinstance(node, ast.JoinedStr) for v in node.values}
    found = {node.value for node in ast.walk(tree) if isinstance(node, ast.Constant) and isinstance(node.value, str)
             and id(node) not in pieces and NAME_LIKE.match(node.value)}
    given = [v for node in ast.walk(tree) if isinstance(node, ast.Dict)
             for k, v in zip(node.keys, node.values) if isinstance(k, ast.Constant) and k.value == "navigator"]
    given += [kw.value for node in ast.walk(tree) if isinstance(node, ast.Call) for kw in node.keywords
              if kw.arg == "navigator"]
    for value in given:
        items = value.elts if isinstance(value, (ast.List, ast.Tuple)) else [value]
        found |= {e.value for e in items if isinstance(e, ast.Constant) and isinstance(e.value, str)}
    return found


def test_every_navigator_name_in_the_package_and_notebooks_is_in_the_registry():
    from rivernav.navigation import NAVIGATORS

    known = {name for entry in NAVIGATORS.values() for name in (entry.key, entry.name)}
    places = {**{module: tree for module, (_, tree) in sources().items()}, **notebook_trees()}
    used = {name: place for place, tree in places.items() for name in navigator_names_used(tree)}
    unknown = {name: place for name, place in used.items() if name not in known}
    assert not unknown, f"navigator names missing from rivernav.navigation.NAVIGATORS: {unknown}"
    assert {"hybrid", "planner-only", "DQN-only", "planner-shielded", "rule-aware hybrid"} <= set(used)


@pytest.mark.parametrize("code, expected", [
    ('grid = {"navigator": ["hybrid", "planner-unshielded"]}', {"hybrid", "planner-unshielded"}),
    ('run(navigator="zig-zag")', {"zig-zag"}),
    ('navs["velocity-obstacle hybrid"]', {"velocity-obstacle hybrid"}),
    ('label = "DQN-fused"\ntitle = f"hybrid {x}"\ncolumn = "hybrid only"', {"DQN-fused"}),
])
def test_the_name_scan_finds_names_in_literals_and_navigator_settings(code, expected):
    assert navigator_names_used(ast.parse(code)) == expected


def test_an_unknown_navigator_is_one_error_naming_the_known_ones_in_every_entry_point(capsys):
    from rivernav.__main__ import main
    from rivernav.errors import RivernavError
    from rivernav.navigation import make_navigator
    from rivernav.study.compare import compare_against
    from rivernav.study.episode_sweeps import EpisodeSweep, episode_task
    from rivernav.study.navigation_runs import navigators

    known = "hybrid, planner-only, DQN-only, hybrid-unshielded, planner-shielded, DQN-route, rule-aware"
    refused = [
        lambda: make_navigator("hybird"),
        lambda: EpisodeSweep("typo", grid={"navigator": ["hybrid", "hybird"]}, episodes=1),
        lambda: episode_task({"navigator": "hybird"}, (0,), agent="no-such-agent.pt"),  # before any agent loads
        lambda: navigators(None, names=["hybird"]),
        lambda: compare_against(pd.DataFrame({"navigator": ["hybrid"], "success": [True]}), [], a="hybird"),
    ]
    for call in refused:
        with pytest.raises(RivernavError, match=f"unknown navigator 'hybird'; choose one of {known}"):
            call()
    with pytest.raises(SystemExit) as exit:
        main(["navigate", "--navigator", "hybird"])
    err = capsys.readouterr().err
    assert exit.value.code == 2 and "invalid choice: 'hybird'" in err and "'rule-aware'" in err


# ----- notebooks only show: no definitions, and computed prose only through `say` ---------------------------
# Every notebook under notebooks/ (the section notebooks and notebooks/exercises/; notebooks/profiles/ holds only
# papermill parameter files, JSON) calls the package: a function, class or named lambda lives in rivernav/ with a
# docstring and a test. The exception is an exercise's answer cell, where the student writes the functions the task
# asks for: it carries the cell tag ANSWER_TAG (the tag the exercise tests already fill), and only exercises have it.
ANSWER_TAG = "exercise-answer"
EXERCISES_DIR = NOTEBOOKS / "exercises"


def code_cells(paths):
    """(notebook name, cell index, cell, parsed code) of every code cell (IPython's % and ! lines left out)."""
    for path in paths:
        for i, cell in enumerate(json.loads(path.read_text())["cells"]):
            if cell["cell_type"] != "code":
                continue
            lines = "".join(cell["source"]).splitlines()
            code = "\n".join(line for line in lines if not line.lstrip().startswith(("%", "!")))
            with warnings.catch_warnings():  # a cell's regex or LaTeX text is not this test's business
                warnings.simplefilter("ignore", SyntaxWarning)
                warnings.simplefilter("ignore", DeprecationWarning)
                yield path.name, i, cell, ast.parse(code)


def definitions(tree: ast.Module) -> list[str]:
    """The functions, classes and named lambdas the code defines (a lambda passed as an argument is not named)."""
    found = [node.name for node in ast.walk(tree)
             if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    for node in ast.walk(tree):
        if isinstance(node, (ast.Assign, ast.AnnAssign, ast.NamedExpr)) and isinstance(node.value, ast.Lambda):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            found += [ast.unparse(t) for t in targets]
    return found


def markdown_calls(tree: ast.Module) -> int:
    """How many times the code calls IPython's `Markdown(...)` (by name or as `display.Markdown(...)`)."""
    return sum(isinstance(node, ast.Call) and (dotted(node.func) or [""])[-1] == "Markdown" for node in ast.walk(tree))


def all_notebooks() -> list[Path]:
    return sorted(NOTEBOOKS.glob("*.ipynb")) + sorted(EXERCISES_DIR.glob("*.ipynb"))


def test_no_notebook_defines_a_function_class_or_named_lambda():
    found = [f"{name} cell {i}: {', '.join(defined)}" for name, i, cell, tree in code_cells(all_notebooks())
             if (defined := definitions(tree)) and ANSWER_TAG not in cell.get("metadata", {}).get("tags", [])]
    assert not found, ("notebooks define code (move it into rivernav/, e.g. rivernav/teaching/, with a docstring "
                       "and a test, and call it):\n" + "\n".join(found))
    assert len(all_notebooks()) >= 20 and not list(NOTEBOOKS.glob("profiles/**/*.ipynb"))


def test_only_an_exercise_has_an_answer_cell_and_each_has_one():
    tagged = {}
    for name, i, cell, _ in code_cells(all_notebooks()):
        if ANSWER_TAG in cell.get("metadata", {}).get("tags", []):
            tagged.setdefault(name, []).append(i)
    exercises = {p.name for p in EXERCISES_DIR.glob("*.ipynb")}
    assert set(tagged) == exercises and all(len(cells) == 1 for cells in tagged.values()), tagged


# Section notebooks whose computed prose still uses Markdown(...), with why: this list only shrinks.
PROSE_PENDING: dict[str, str] = {}  # notebook -> why its Markdown(...) prose has not moved to say() yet


def test_computed_prose_comes_from_say_in_every_section_notebook():
    """A sentence built from computed values goes through `rivernav.teaching.prose.say`, which records its values
    for the prose check (tests/prose_check.py); no cell builds one with IPython's `Markdown(f"...")`."""
    found = [f"{name} cell {i}" for name, i, _, tree in code_cells(sorted(NOTEBOOKS.glob("*.ipynb")))
             if markdown_calls(tree) and name not in PROSE_PENDING]
    assert not found, ("cells that build prose with Markdown(...) instead of say(template, **values): "
                       + ", ".join(found))
    still = {name for name, _, _, tree in code_cells(sorted(NOTEBOOKS.glob("*.ipynb"))) if markdown_calls(tree)}
    assert set(PROSE_PENDING) <= still, f"done, drop from PROSE_PENDING: {sorted(set(PROSE_PENDING) - still)}"


@pytest.mark.parametrize("code, expected", [
    ("def f(x):\n    return x", ["f"]),
    ("class Shape:\n    pass", ["Shape"]),
    ("async def g():\n    pass", ["g"]),
    ("square = lambda x: x * x", ["square"]),
    ("make: object = lambda: 1", ["make"]),
    ("cached('n', {}, 'off', lambda: run(1))\nrows.sort(key=lambda r: r[0])", []),
    ("if True:\n    def inner():\n        pass", ["inner"]),
])
def test_the_definition_scan_finds_defs_classes_and_named_lambdas_only(code, expected):
    assert definitions(ast.parse(code)) == expected


def test_the_prose_scan_finds_markdown_calls_by_name_and_attribute():
    assert markdown_calls(ast.parse('display(Markdown(f"{x}"))\nipd.Markdown("y")')) == 2
    assert markdown_calls(ast.parse('display(say("{x}", x=1))\nfrom IPython.display import Markdown')) == 0
# ----- size: no module over 500 lines, no function with more than 10 parameters (compiled kernels aside) ------
MAX_MODULE_LINES = 500  # the house standard (helper rules): a module a reader can hold in mind at once
MAX_PARAMETERS = 10  # the house standard: more is a sign the function wants a named tuple or a config
# numba's decorators: a compiled kernel takes its arrays one by one (numba types plain arguments fastest).
COMPILED = {"njit", "jit", "vectorize", "guvectorize", "cfunc"}


def compiled(node: ast.FunctionDef) -> bool:
    """Whether a function is a numba kernel: decorated `@njit`, `@numba.njit(...)`, `@jit(...)` and the like."""
    for decorator in node.decorator_list:
        target = decorator.func if isinstance(decorator, ast.Call) else decorator
        chain = dotted(target)
        if chain and chain[-1] in COMPILED:
            return True
    return False


def parameter_count(node: ast.FunctionDef) -> int:
    """A function's parameters, `self` and `cls` aside, `*args` and `**kwargs` one each."""
    a = node.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return len([n for n in names if n not in ("self", "cls")]) + (a.vararg is not None) + (a.kwarg is not None)


def long_signatures(tree: ast.Module) -> list[tuple[str, int, int]]:
    """(name, line, parameters) of every function with more than `MAX_PARAMETERS`, compiled kernels aside."""
    return [(node.name, node.lineno, parameter_count(node)) for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not compiled(node)
            and parameter_count(node) > MAX_PARAMETERS]


def test_no_module_is_over_500_lines():
    long = {str(path.relative_to(PACKAGE.parent)): n for path, _ in sources().values()
            if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines (split them by concept): {long}"


def test_no_function_outside_the_compiled_kernels_takes_more_than_10_parameters():
    found = [f"{path.relative_to(PACKAGE.parent)}:{line}: {name} ({n})" for path, tree in sources().values()
             for name, line, n in long_signatures(tree)]
    assert not found, (f"functions with more than {MAX_PARAMETERS} parameters (group them in a named tuple or a "
                       "config):\n" + "\n".join(found))


@pytest.mark.parametrize("code, expected", [
    ("def f(a, b, c, d, e, f, g, h, i, j, k): pass", [("f", 1, 11)]),
    ("class A:\n    def m(self, a, b, c, d, e, f, g, h, i, j): pass", []),  # self aside: 10
    ("def f(a, b, c, d, e, f, g, h, i, *rest, key=1, **more): pass", [("f", 1, 12)]),
    ("@njit(cache=True)\ndef f(a, b, c, d, e, f, g, h, i, j, k): pass", []),
    ("import numba\n@numba.njit\ndef f(a, b, c, d, e, f, g, h, i, j, k): pass", []),
    ("@functools.cache\ndef f(a, b, c, d, e, f, g, h, i, j, k): pass", [("f", 2, 11)]),
])
def test_the_signature_check_counts_parameters_and_spares_compiled_kernels(code, expected):
    assert long_signatures(ast.parse(code)) == expected
