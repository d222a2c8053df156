"""The course as a static book: the executed notebooks, the exercises, the teacher's guide and the report's tables.

    python -m rivernav book --profile quick --out build/quick     # what `make book PROFILE=quick` runs
    python -m rivernav book --notebooks build/test-notebooks --out build/test-book --profile test

Sphinx with MyST-NB (Jupyter Book 1.x's stack) and sphinx-book-theme, from PyPI: a table of contents,
previous/next links and search on every page. MathJax 3 is served from the `sphinx-mathjax-offline`
package's copy inside the book (`_static/mathjax/`), so every equation typesets with no network. The
notebooks are read as executed (nothing runs again); before Sphinx reads them, papermill's injected
parameters cell is shown as the profile's parameters (never the builder's `report_dir`), the absolute
paths of this checkout and of the venv are cut from every output, and each animation a notebook saved
into its report folder (08's `episode.gif`) is shown under the cell that saved it. Widget outputs are
kept with their state when a notebook carries it and the page loads the widget manager from the book
itself (`nb_ipywidgets_js` names only the book's own copy of @jupyter-widgets/html-manager, never a CDN).

The sources go to <out>/book/src/, the HTML to <out>/book/html/ (index.html).
"""

from __future__ import annotations

import ast
import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import nbformat

from rivernav.errors import RivernavError
from rivernav.resources import kit_root

ROOT = kit_root()  # the checkout, or the data an installed wheel carries (as rivernav.study.profiles.ROOT)

GUIDE = ROOT / "docs" / "teachers_guide"
EXERCISES = ROOT / "notebooks" / "exercises"
CLAIMS = ROOT / "data" / "paper" / "claims.json"
# Parameters papermill injects that only say where the builder wrote files: never shown in the book.
BUILDER_PARAMETERS = frozenset({"report_dir"})
INJECTED_TAG = "injected-parameters"  # papermill's tag on the cell it adds
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_NOTE = (":::{note}\nIn the book this widget shows the state it was saved in: its controls move, but only a "
               "running kernel redraws. Open the notebook in JupyterLab (`make lab`) to explore it.\n:::")
# The widget manager the book serves itself (make setup: `npm pack @jupyter-widgets/html-manager`, dist/ only).
WIDGET_MANAGER = Path(sys.prefix) / "share" / "rivernav" / "html-manager"
ANIMATIONS = ("*.gif",)  # what a notebook saves that the book shows as an animation (08's episode.gif)

CONF = '''\
# Written by rivernav.book for one build; edit rivernav/book.py instead.
project = "rivernav"
author = "rivernav"
copyright = "rivernav"
html_title = "rivernav: the course"
extensions = ["myst_nb", "sphinx-mathjax-offline"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_dmath_double_inline = True
myst_heading_anchors = 3
nb_execution_mode = "off"
nb_merge_streams = True
nb_render_markdown_format = "myst"
nb_ipywidgets_js = {widget_js}
html_static_path = {static}
html_theme = "sphinx_book_theme"
html_theme_options = {{
    "home_page_in_toc": True,
    "show_navbar_depth": 1,
    "use_download_button": False,
    "use_fullscreen_button": False,
    "show_toc_level": 2,
}}
html_copy_source = False
html_show_sourcelink = False
html_last_updated_fmt = None
exclude_patterns = ["_build", "**.ipynb_checkpoints", "jupyter_execute"]
suppress_warnings = ["myst.header", "myst.xref_missing", "mystnb.unknown_mime_type", "misc.highlighting_failure"]
'''


@dataclass(frozen=True)
class BookSources:
    """Where a book's parts come from: the executed section notebooks, their report folder (tables, animations;
    None: none), and the profile the notebooks ran with (named on every parameters cell and on the cover)."""

    notebooks: Path
    report: Path | None
    profile: str


def path_prefixes() -> list[str]:
    """Absolute prefixes cut from the book's text: this checkout, the venv, the home folder (longest first, so a
    venv inside the checkout is cut whole)."""
    prefixes = {str(ROOT), sys.prefix, str(Path.home())}
    return sorted((p.rstrip("/") + "/" for p in prefixes if len(p) > 1), key=len, reverse=True)


def scrub(text: str, prefixes: list[str]) -> str:
    """`text` with each absolute prefix cut: /work/main/build/x.png -> build/x.png."""
    for prefix in prefixes:
        text = text.replace(prefix, "")
    return text


def profile_cell_source(source: str, profile: str) -> str:
    """papermill's injected cell rewritten for a reader: the profile's name, then the parameters it set, without
    the ones that only tell the builder where to write (`report_dir`) or any absolute path."""
    shown = []
    for node in ast.parse(source).body:
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)):
            continue
        name = node.targets[0].id
        try:
            value = ast.literal_eval(node.value)
        except ValueError:
            continue
        if name in BUILDER_PARAMETERS or (isinstance(value, str) and value.startswith("/")):
            continue
        shown.append(f"{name} = {value!r}")
    head = f'# Parameters of the "{profile}" profile (set by `make reproduce PROFILE={profile}`)'
    return "\n".join([head, *shown]) if shown else head + ": only where to save figures"


def _scrub_output(output: dict, prefixes: list[str]) -> None:
    if "text" in output:
        output["text"] = scrub(output["text"], prefixes)
    for key in ("traceback",):
        if key in output:
            output[key] = [scrub(line, prefixes) for line in output[key]]
    for mime, value in output.get("data", {}).items():
        if mime.startswith("text/") and isinstance(value, str):
            output["data"][mime] = scrub(value, prefixes)


def shows_widget(cell) -> bool:
    return any(WIDGET_VIEW in output.get("data", {}) for output in cell.get("outputs", []))


def clean_notebook(nb, profile: str, prefixes: list[str]):
    """The executed notebook as a reader sees it: the injected cell shown as the profile, paths cut, and under
    each widget a note that in the book it shows the state it was saved in (JupyterLab redraws it)."""
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if cell.cell_type != "code":
            continue
        if INJECTED_TAG in cell.get("metadata", {}).get("tags", []):
            cell.source = profile_cell_source(cell.source, profile)
            cell.outputs = []
        for output in cell.get("outputs", []):
            _scrub_output(output, prefixes)
        if shows_widget(cell):
            cells.append(nbformat.v4.new_markdown_cell(WIDGET_NOTE))
    nb.cells = cells
    return nb


def show_animations(nb, report: Path | None, media: Path, link: str) -> list[Path]:
    """Copy each animation in `report` into `media` and show it under the code cell that names its file (at the
    end when none does). Returns the animations copied."""
    if report is None or not report.is_dir():
        return []
    found = sorted(p for pattern in ANIMATIONS for p in report.glob(pattern))
    for animation in found:
        media.mkdir(parents=True, exist_ok=True)
        shutil.copy2(animation, media / animation.name)
        image = nbformat.v4.new_markdown_cell(f"![The animation, {animation.stem}]({link}/{animation.name})")
        at = next((i + 1 for i, c in enumerate(nb.cells) if c.cell_type == "code" and animation.name in c.source),
                  len(nb.cells))
        nb.cells.insert(at, image)
    return found


def stage_notebooks(sources: BookSources, src: Path) -> list[str]:
    """The executed section notebooks, cleaned, into src/notebooks/; their docnames in order."""
    executed = sorted(sources.notebooks.glob("[0-9][0-9]_*.ipynb"))
    if not executed:
        raise RivernavError(f"no executed notebooks (NN_*.ipynb) in {sources.notebooks}; run `make reproduce` "
                            f"(or `make notebooks` for build/test-notebooks/) first, then `make book`")
    prefixes = path_prefixes()
    (src / "notebooks").mkdir(parents=True, exist_ok=True)
    names = []
    for path in executed:
        nb = clean_notebook(nbformat.read(path, as_version=4), sources.profile, prefixes)
        report = sources.report / path.stem if sources.report else None
        show_animations(nb, report, src / "notebooks" / "media" / path.stem, f"media/{path.stem}")
        nbformat.write(nb, src / "notebooks" / path.name)
        names.append(f"notebooks/{path.stem}")
    return names


def stage_exercises(src: Path) -> list[str]:
    """The exercise notebooks as shipped (the student runs them), paths cut, into src/exercises/."""
    (src / "exercises").mkdir(parents=True, exist_ok=True)
    prefixes, names = path_prefixes(), []
    for path in sorted(EXERCISES.glob("ex*.ipynb")):
        nb = clean_notebook(nbformat.read(path, as_version=4), "exercise", prefixes)
        nbformat.write(nb, src / "exercises" / path.name)
        names.append(f"exercises/{path.stem}")
    readme = EXERCISES / "README.md"
    if readme.is_file():
        shutil.copy2(readme, src / "exercises" / "index.md")
    return names


def stage_guide(src: Path) -> list[str]:
    """The teacher's guide's pages into src/guide/ (its README as the section's first page)."""
    guide = src / "guide"
    guide.mkdir(parents=True, exist_ok=True)
    names = []
    for path in sorted(GUIDE.glob("*.md")):
        target = "index.md" if path.name == "README.md" else path.name
        shutil.copy2(path, guide / target)
        if target != "index.md":
            names.append(f"guide/{path.stem}")
    return names


def _table_title(stem: str) -> str:
    return stem.replace("_", " ")


def claims_page(report: Path | None) -> str:
    """The paper's claims (data/paper/claims.json) and, when 09 ran with a report folder, its verdicts table."""
    lines = ["# The claims and their verdicts", "",
             "The paper's claims the kit tests (`data/paper/claims.json`), each with what the kit measures.", ""]
    if CLAIMS.is_file():
        lines += ["| claim | what the paper says | what the kit measures |", "|---|---|---|"]
        for claim in json.loads(CLAIMS.read_text())["claims"]:
            cells = [str(claim.get(k, "")).replace("|", "\\|").replace("\n", " ")
                     for k in ("id", "claim", "kit_measure")]
            lines.append("| " + " | ".join(cells) + " |")
    verdicts = report / "09_reproduction" / "verdicts.md" if report else None
    if verdicts and verdicts.is_file():
        lines += ["", "## Verdicts of this run", "",
                  "As notebook 09 computed them ([09 · Reproduction](../notebooks/09_reproduction.ipynb)).", "",
                  verdicts.read_text().strip()]
    else:
        lines += ["", "This build has no report folder, so no verdicts table: `make reproduce` writes it."]
    return "\n".join(lines) + "\n"


def tables_page(stem: str, folder: Path, src: Path) -> str:
    """One page with every table a notebook saved (Markdown as the page, the CSV to download)."""
    files = src / "results" / "tables" / stem
    files.mkdir(parents=True, exist_ok=True)
    lines = [f"# Tables of {stem}", "",
             f"Written by [{stem}](../notebooks/{stem}.ipynb) into its report folder (`report/{stem}/`).", ""]
    for table in sorted(folder.glob("*.md")):
        csv = table.with_suffix(".csv")
        lines += [f"## {_table_title(table.stem)}", ""]
        if csv.is_file():
            shutil.copy2(csv, files / csv.name)
            lines += [f"{{download}}`{csv.name} <tables/{stem}/{csv.name}>`", ""]
        lines += [table.read_text().strip(), ""]
    return "\n".join(lines)


def stage_results(sources: BookSources, src: Path) -> list[str]:
    """The claims page and one page of tables per notebook that saved any, into src/results/."""
    results = src / "results"
    results.mkdir(parents=True, exist_ok=True)
    (results / "claims.md").write_text(claims_page(sources.report))
    names = ["results/claims"]
    if sources.report is None or not sources.report.is_dir():
        return names
    for folder in sorted(p for p in sources.report.iterdir() if p.is_dir() and any(p.glob("*.md"))):
        (results / f"{folder.name}.md").write_text(tables_page(folder.name, folder, src))
        names.append(f"results/{folder.name}")
    return names


def _toctree(caption: str, names: list[str]) -> str:
    return "\n".join([f"```{{toctree}}\n:caption: {caption}\n:maxdepth: 1\n", *names, "```", ""])


def index_page(profile: str, parts: dict[str, list[str]]) -> str:
    """The cover: what the book holds and how it was built, then one table of contents per part."""
    text = [
        "# rivernav: the course", "",
        "Hybrid vessel path planning, section by section: the MEO-BIT\\* global planner on a real waterway, the",
        "DQN local avoider among traffic, the core scheduler, COLREGs, and the paper's claims against the kit's",
        f"measurements. The section notebooks are shown as they ran with the **{profile}** profile; the",
        "exercises are shown as shipped, to run in JupyterLab (`make lab`), where every widget moves.", "",
    ]
    return "\n".join(text + [_toctree(caption, names) for caption, names in parts.items() if names])


def widget_js(src: Path) -> dict:
    """The widget manager (@jupyter-widgets/html-manager's embed.js, which `make setup` unpacks from the npm
    registry into WIDGET_MANAGER) copied into the book's _static/, as MyST-NB's `nb_ipywidgets_js`. Without it
    an empty dict: no page asks a CDN for it, and each widget shows only the figures beside it."""
    if not (WIDGET_MANAGER / "embed.js").is_file():
        return {}
    shutil.copytree(WIDGET_MANAGER, src / "_static" / "html-manager", ignore=shutil.ignore_patterns("*.map"))
    return {"html-manager/embed.js": {}}


def stage(sources: BookSources, src: Path) -> Path:
    """Every source page of the book into `src` (emptied first), with conf.py and the cover."""
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    parts = {
        "Course": stage_notebooks(sources, src),
        "Exercises": ["exercises/index", *stage_exercises(src)],
        "Results": stage_results(sources, src),
        "Teacher's guide": ["guide/index", *stage_guide(src)],
    }
    (src / "index.md").write_text(index_page(sources.profile, parts))
    widgets = widget_js(src)
    (src / "conf.py").write_text(CONF.format(widget_js=repr(widgets), static=repr(["_static"] if widgets else [])))
    return src


def build_book(sources: BookSources, out: Path, quiet: bool = True) -> Path:
    """Stage the sources into <out>/src and run Sphinx into <out>/html; returns html/index.html."""
    from sphinx.cmd.build import build_main

    src, html = stage(sources, out / "src"), out / "html"
    if html.exists():
        shutil.rmtree(html)
    doctrees = out / "doctrees"
    shutil.rmtree(doctrees, ignore_errors=True)
    log = out / "sphinx-warnings.txt"
    args = ["-b", "html", "-d", str(doctrees), "-w", str(log), *(["-q"] if quiet else []), str(src), str(html)]
    if build_main(args) != 0:
        raise RivernavError(f"Sphinx could not build the book from {src}; its warnings are in {log}")
    return html / "index.html"


def sources_for(out_dir: Path, profile: str, notebooks: str | None = None) -> BookSources:
    """The sources `make reproduce` leaves in `out_dir` (<out>/notebooks, <out>/report), or `notebooks` given."""
    folder = Path(notebooks) if notebooks else out_dir / "notebooks"
    report = out_dir / "report"
    return BookSources(folder.resolve(), report.resolve() if report.is_dir() and not notebooks else None, profile)


def add_arguments(ap) -> None:
    ap.add_argument("--profile", default="paper", help="the profile the notebooks ran with (default: paper)")
    ap.add_argument("--out", default=str(ROOT / "build"),
                    help="the folder `make reproduce` wrote (default: build/); the book goes to <out>/book/")
    ap.add_argument("--notebooks", help="executed notebooks from elsewhere (e.g. build/test-notebooks), no report")


def run(args) -> int:
    """Build the course book from executed notebooks into <out>/book/html/."""
    out_dir = Path(args.out).resolve()
    start = time.perf_counter()
    index = build_book(sources_for(out_dir, args.profile, args.notebooks), out_dir / "book")
    print(f"book built in {time.perf_counter() - start:.0f} s: {index}")
    return 0


def add_book(sub) -> None:
    p = sub.add_parser("book", help="build the course book (Sphinx, offline MathJax) from executed notebooks",
                       description=run.__doc__)
    add_arguments(p)
    p.set_defaults(run=run)
