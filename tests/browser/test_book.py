"""The course book as a student opens it with no network: headless Chromium whose resolver knows only 127.0.0.1.

The book is built (rivernav.book) from the executed notebooks given by `--book-notebooks` (make test:
build/test-notebooks/) and served from a loopback http server. On every page: MathJax typeset every
formula (no `$`, `\\(` or `\\[` left in the text outside code, no MathJax error), every image decoded
(naturalWidth > 0), the table of contents lists every page, previous/next links are there, nothing was
asked of another host, and no absolute path of the builder shows. Screenshots of a few pages go to
<browser-out>/book_*.png.
"""

from __future__ import annotations

import functools
import os
import threading
import time
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from conftest import CHROMEDRIVER, CHROMIUM, _require_chromium

from rivernav.book import BookSources, build_book, path_prefixes

# One worker builds the book and reads it when `make browser` runs the notebooks in JupyterLab on the other.
pytestmark = pytest.mark.xdist_group("book")

# Only loopback resolves: a page that asks a CDN for MathJax (or anything else) gets nothing.
OFFLINE = '--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1'
SCREENSHOTS = ("index", "notebooks/02_energy_model", "notebooks/07_dqn_training", "notebooks/08_hybrid_navigation",
               "results/claims", "guide/index", "guide/ex8_cpa")
PAGE_TIMEOUT = float(os.environ.get("RIVERNAV_BROWSER_TIMEOUT", 60))

# Text left raw where MathJax did not typeset: outside code, scripts and MathJax's own output.
RAW_MATH_JS = """
const body = document.querySelector('article') || document.body;
const copy = body.cloneNode(true);
copy.querySelectorAll('pre, code, script, style, mjx-container, .highlight, .MathJax').forEach(e => e.remove());
const text = copy.textContent;
const found = [];
for (const mark of ['$', '\\\\(', '\\\\[']) {
  let at = text.indexOf(mark);
  if (at >= 0) found.push(mark + ' in: ' + text.slice(Math.max(0, at - 60), at + 60).replace(/\\s+/g, ' '));
}
return found;
"""

WAIT_MATHJAX_JS = """
const done = arguments[arguments.length - 1];
if (!document.querySelector('script[src*="mathjax"]')) { done('none'); return; }
const wait = () => (window.MathJax && MathJax.startup && MathJax.startup.promise)
  ? MathJax.startup.promise.then(() => done('typeset'), e => done('error ' + e)) : setTimeout(wait, 100);
wait();
"""

# The widgets the page embeds, once the book's own widget manager has drawn them (none without it).
WAIT_WIDGETS_JS = """
const done = arguments[arguments.length - 1];
const views = document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]').length;
const managed = !!document.querySelector('script[src*="html-manager/embed.js"]');
const start = Date.now();
const wait = () => {
  const drawn = document.querySelectorAll('.widget-subarea').length;
  if (!views || !managed || drawn >= views || Date.now() - start > 20000) done({views, managed, drawn});
  else setTimeout(wait, 100);
};
wait();
"""

IMAGES_JS = """
const done = arguments[arguments.length - 1];
const imgs = [...document.querySelectorAll('article img, .bd-article img')];
imgs.forEach(i => { i.loading = 'eager'; });
Promise.all(imgs.map(i => i.decode().catch(() => null))).then(() =>
  done(imgs.map(i => ({src: i.getAttribute('src'), w: i.naturalWidth}))));
"""

PAGE_JS = """
return {
  toc: [...document.querySelectorAll('.bd-sidebar-primary nav a.reference.internal')].map(a => a.getAttribute('href')),
  next: (document.querySelector('a.right-next') || {}).href || null,
  prev: (document.querySelector('a.left-prev') || {}).href || null,
  mathErrors: document.querySelectorAll('mjx-merror').length,
  hosts: performance.getEntriesByType('resource').map(e => new URL(e.name).host),
  text: document.body.innerText,
};
"""


@pytest.fixture(scope="module")
def book(request, out_dir) -> Path:
    """The book's html folder, built from --book-notebooks."""
    notebooks = request.config.getoption("--book-notebooks")
    if not notebooks:
        pytest.skip("no --book-notebooks: `make browser` builds the book from build/test-notebooks/")
    folder = Path(notebooks).resolve()
    if not any(folder.glob("[0-9][0-9]_*.ipynb")):
        message = f"no executed notebooks in {folder}: run `make notebooks` first"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    start = time.perf_counter()
    index = build_book(BookSources(folder, None, "quick"), out_dir / "book")
    print(f"book built in {time.perf_counter() - start:.1f} s")
    return index.parent


@pytest.fixture(scope="module")
def server(book):
    """A loopback http server on the book; yields its base URL."""
    handler = functools.partial(QuietHandler, directory=str(book))
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()


class QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):  # one line per file would bury pytest's output
        pass


@pytest.fixture(scope="module")
def offline_browser():
    _require_chromium()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-sync",
                 "--disable-background-networking", "--disable-component-update", "--disable-dev-shm-usage",
                 "--window-size=1400,1000", OFFLINE):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(PAGE_TIMEOUT)
    driver.set_script_timeout(PAGE_TIMEOUT)
    try:
        yield driver
    finally:
        driver.quit()


def pages(book: Path) -> list[str]:
    """Every page of the book but Sphinx's own (search, index of terms), as paths without .html."""
    own = {"search", "genindex"}
    return sorted(str(p.relative_to(book).with_suffix("")) for p in book.rglob("*.html")
                  if not p.name.startswith("_") and "_static" not in p.parts and str(p.stem) not in own)


def problems_on(driver, base: str, page: str, n_pages: int) -> list[str]:
    """What a student would see wrong on one page (empty: nothing)."""
    driver.get(f"{base}/{page}.html")
    found = []
    state = driver.execute_async_script(WAIT_MATHJAX_JS)
    if state.startswith("error"):
        found.append(f"MathJax failed: {state}")
    found += [f"raw math: {raw}" for raw in driver.execute_script(RAW_MATH_JS)]
    widgets = driver.execute_async_script(WAIT_WIDGETS_JS)
    if widgets["managed"] and widgets["drawn"] < widgets["views"]:
        found.append(f"{widgets['views'] - widgets['drawn']} of {widgets['views']} widgets not drawn")
    found += [f"image not decoded: {i['src']}" for i in driver.execute_async_script(IMAGES_JS) if i["w"] <= 0]
    info = driver.execute_script(PAGE_JS)
    if info["mathErrors"]:
        found.append(f"{info['mathErrors']} MathJax errors")
    if len(set(info["toc"])) < n_pages - 1:
        found.append(f"the table of contents lists {len(set(info['toc']))} pages of {n_pages}")
    if page != "index" and not info["prev"]:
        found.append("no previous link")
    found += [f"asked another host: {h}" for h in set(info["hosts"]) if not h.startswith("127.0.0.1")]
    found += [f"builder path shown: {p}" for p in path_prefixes() if p in info["text"]]
    return found


# What a student looks at on a page besides its top: the first display formula, figure and widget.
LOOK_AT = {"math": "mjx-container[display]", "figure": "article img", "widget": ".jupyter-widgets.widget-slider"}


def screenshots(driver, stem: Path):
    driver.save_screenshot(f"{stem}.png")
    for what, selector in LOOK_AT.items():
        found = driver.find_elements("css selector", selector)
        if found:
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", found[0])
            time.sleep(0.3)
            driver.save_screenshot(f"{stem}_{what}.png")


def test_every_page_of_the_book_reads_offline(book, server, offline_browser, out_dir):
    everything = pages(book)
    assert {"index", "notebooks/00_quickstart", "results/claims", "guide/index", "exercises/index"} <= set(everything)
    report, nexts = {}, 0
    for page in everything:
        start = time.perf_counter()
        problems = problems_on(offline_browser, server, page, len(everything))
        print(f"{page}: {time.perf_counter() - start:.1f} s")
        nexts += bool(offline_browser.execute_script("return !!document.querySelector('a.right-next')"))
        if page in SCREENSHOTS:
            screenshots(offline_browser, out_dir / f"book_{page.replace('/', '_')}")
        if problems:
            report[page] = problems
    assert not report, "pages a student would see wrong:\n" + "\n".join(f"{p}: {v}" for p, v in report.items())
    assert nexts == len(everything) - 1, f"{len(everything) - nexts} pages without a next link (only the last may)"


def test_the_offline_rule_blocks_other_hosts(offline_browser):
    """The check above means something only if the browser cannot reach the outside."""
    from selenium.common.exceptions import WebDriverException

    try:
        offline_browser.get("http://example.org/")
    except WebDriverException as err:
        assert "ERR_NAME_NOT_RESOLVED" in str(err)
    else:
        assert "ERR_NAME_NOT_RESOLVED" in offline_browser.page_source


def test_search_finds_a_section_offline(book, server, offline_browser, out_dir):
    offline_browser.get(f"{server}/search.html?q=MEO-BIT")
    deadline = time.monotonic() + PAGE_TIMEOUT
    hits = []
    while time.monotonic() < deadline and not hits:
        hits = offline_browser.execute_script(
            "return [...document.querySelectorAll('#search-results li a')].map(a => a.getAttribute('href'))")
        time.sleep(0.2)
    offline_browser.save_screenshot(str(out_dir / "book_search.png"))
    assert any("04_meo_bitstar" in h for h in hits), f"searching MEO-BIT found {hits}"
